//! How the cost of a radar scan grows with the points per scan and with the landmarks in
//! the state: the estimator's own time per scan (`ScanReport::processing_s`, every stage)
//! over the first seconds of the simulated mission, in rooms from the default density to
//! 32 times it (a radar reporting up to 1000 points), and with a landmark pool of 100 filled
//! early. Writes scan_scaling.csv and the plots scan_scaling_points and scan_scaling_landmarks (.svg, .png), and prints the exponent of a
//! log-log fit of time against points (docs/performance.md, "Scaling").
//!
//! ```sh
//! cargo run --release --example scan_scaling                  # about a minute
//! cargo run --release --example scan_scaling -- --seconds 15 --out /tmp/scaling
//! ```

use clap::Parser;
use rio::RioConfig;
use rio_batch::run::{run, Start};
use rio_report::{Chart, Panel, Series};
use rio_sim::{simulate, SimConfig, Simulation};
use sensors::Record;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Parser)]
#[command(about = "Cost per radar scan against points per scan and landmarks in the state")]
struct Args {
    /// Seconds of the mission to run for each case (from its start, rest included).
    #[arg(long, default_value_t = 25.0)]
    seconds: f64,
    /// Room densities (scatterers per m² of floor, walls and boxes), times the default.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4,8,16,32")]
    densities: Vec<f64>,
    /// Output folder.
    #[arg(long, default_value = "rio-scaling")]
    out: PathBuf,
}

type Error = Box<dyn std::error::Error>;

/// One scan: its points in, the landmarks in the state after it, the estimator's time.
struct ScanCost {
    points: f64,
    landmarks: f64,
    ms: f64,
}

/// One case: the median points per scan and the estimator's median time per scan.
struct Case {
    points: f64,
    scan_ms: f64,
}

fn main() -> Result<(), Error> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)?;
    let mut csv = String::from("case,density,points_median,landmarks_median,scan_ms_median\n");
    let mut cases = Vec::new();
    for &density in &args.densities {
        let sim = simulate(&dense(density))?;
        let reports = scans(&sim, &RioConfig::default(), args.seconds)?;
        let case =
            Case { points: median(reports.iter().map(|r| r.points)), scan_ms: median(reports.iter().map(|r| r.ms)) };
        let landmarks = median(reports.iter().map(|r| r.landmarks));
        println!("density x{density:<4} {:>6.0} points  {:>7.3} ms per scan (medians)", case.points, case.scan_ms);
        writeln!(csv, "points,{density},{},{landmarks},{}", case.points, case.scan_ms)?;
        cases.push(case);
    }
    let exponent = loglog_slope(&cases);
    println!("time ~ points^{exponent:.2} (log-log fit over the densities)");
    let by_landmarks = landmark_sweep(f64::INFINITY)?;
    for (landmarks, ms) in &by_landmarks {
        println!("{landmarks:>4.0} landmarks  {ms:>7.3} ms per scan (median)");
        writeln!(csv, "landmarks,1,,{landmarks},{ms}")?;
    }
    std::fs::write(args.out.join("scan_scaling.csv"), csv)?;
    for (name, chart) in charts(&cases, &by_landmarks, exponent) {
        std::fs::write(args.out.join(format!("{name}.svg")), chart.svg())?;
        std::fs::write(args.out.join(format!("{name}.png")), chart.png()?)?;
    }
    println!("output: {}", args.out.display());
    Ok(())
}

/// The mission in a room `factor` times as dense, with a radar that reports up to 1000 points.
fn dense(factor: f64) -> SimConfig {
    let mut cfg = SimConfig::default();
    cfg.world.floor_density_per_m2 *= factor;
    cfg.world.wall_density_per_m2 *= factor;
    cfg.world.ceiling_density_per_m2 *= factor;
    cfg.world.box_density_per_m2 *= factor;
    cfg.radar.max_points = 1000;
    cfg
}

/// Every scan in the first `seconds` of `sim`, the estimator started from the rest before
/// take-off.
fn scans(sim: &Simulation, config: &RioConfig, seconds: f64) -> Result<Vec<ScanCost>, Error> {
    let records: Vec<Record> = sim
        .records()
        .into_iter()
        .filter(|r| !matches!(r, Record::GroundTruth(_)) && r.time().seconds_since(sim.start) <= seconds)
        .collect();
    let out = run(&records, config, &sim.extrinsics, Start::Rest { reference: sim.ground_truth.first().copied() })?;
    Ok(out
        .scans
        .iter()
        .map(|s| ScanCost {
            points: s.points_in as f64,
            landmarks: s.value("landmarks").unwrap_or(0.0),
            ms: s.processing_s * 1e3,
        })
        .collect())
}

/// Median time per scan against the landmarks in the state: a pool of 100, trails promoted
/// after 3 scans, the whole default mission; scans binned by landmark count (10 per bin).
fn landmark_sweep(seconds: f64) -> Result<Vec<(f64, f64)>, Error> {
    let mut config = RioConfig::default();
    config.landmarks.capacity = 100;
    config.trails.promote_after = 3;
    let sim = simulate(&SimConfig::default())?;
    let reports = scans(&sim, &config, seconds)?;
    let mut bins: Vec<(f64, f64)> = Vec::new();
    for lo in (0..=100).step_by(10) {
        let inside: Vec<&ScanCost> =
            reports.iter().filter(|r| r.landmarks >= lo as f64 && r.landmarks < (lo + 10) as f64).collect();
        if inside.len() >= 5 {
            bins.push((median(inside.iter().map(|r| r.landmarks)), median(inside.iter().map(|r| r.ms))));
        }
    }
    Ok(bins)
}

fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The least-squares slope of ln(time) against ln(points).
fn loglog_slope(cases: &[Case]) -> f64 {
    let xy: Vec<(f64, f64)> = cases.iter().map(|c| (c.points.ln(), c.scan_ms.ln())).collect();
    let n = xy.len() as f64;
    let (mx, my) = (xy.iter().map(|p| p.0).sum::<f64>() / n, xy.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The two plots: time per scan against points, and against landmarks.
fn charts(cases: &[Case], by_landmarks: &[(f64, f64)], exponent: f64) -> [(&'static str, Chart); 2] {
    use rio_report::RGBColor;
    let (blue, red) = (RGBColor(31, 119, 180), RGBColor(214, 39, 40));
    let points: Vec<(f64, f64)> = cases.iter().map(|c| (c.points, c.scan_ms)).collect();
    let panel = |name: String, color, data: Vec<(f64, f64)>| Panel {
        y_label: "ms per scan (median)".into(),
        series: vec![Series::solid(name, color, data).with_markers()],
        legend_upper_left: true,
        ..Panel::default()
    };
    let against_points = panel(format!("time ~ points^{exponent:.2}"), blue, points);
    let against_landmarks = panel("pool of 100, promoted after 3 scans".into(), red, by_landmarks.to_vec());
    [
        (
            "scan_scaling_points",
            Chart::new("Cost per radar scan against points", "points per scan", vec![against_points], (900, 0)),
        ),
        (
            "scan_scaling_landmarks",
            Chart::new(
                "Cost per radar scan against landmarks",
                "landmarks in the state",
                vec![against_landmarks],
                (900, 0),
            ),
        ),
    ]
}
