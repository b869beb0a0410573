//! Every plot function on small synthetic data: no panic with no scans, no estimates or no
//! ground truth, NaN-free SVG, titles and axis labels present; the PNGs decode, have the
//! chart's size, and show the curves and the text (drawn with the shipped font).

use eskf::Time;
use nalgebra::{UnitQuaternion, Vector3};
use rio_batch::run::{Estimate, RunOutput};
use rio_eval::PoseCovariance;
use rio_report::RGBColor;
use rio_report::{Chart, Panel, Plot, PlotInputs, Series};
use sensors::imu::ImuState;
use sensors::{Extrinsics, StampedPose};

fn estimate(k: usize, sigma: f64) -> Estimate {
    let t = Time(1_000_000_000 + k as i64 * 10_000_000);
    let a = k as f64 * 0.05;
    Estimate {
        t,
        state: ImuState {
            p: Vector3::new(a.cos(), a.sin(), 0.1 * a),
            q: UnitQuaternion::from_euler_angles(0.0, 0.0, a),
            v: Vector3::zeros(),
            b_a: Vector3::zeros(),
            b_g: Vector3::zeros(),
        },
        covariance: PoseCovariance::from_sigmas([sigma; 3], [0.01; 3]),
        imu_variance: [sigma * sigma; 15],
        extrinsics: Extrinsics {
            translation: Vector3::new(0.1, 0.0, -0.02 * a),
            rotation: UnitQuaternion::from_euler_angles(0.01 * a, 0.0, 0.0),
        },
    }
}

fn run(n: usize, sigma: f64) -> RunOutput {
    RunOutput {
        estimates: (0..n).map(|k| estimate(k, sigma)).collect(),
        imu_steps: n,
        ..RunOutput::starting_at(Extrinsics::identity())
    }
}

fn truth(r: &RunOutput) -> Vec<StampedPose> {
    r.estimates
        .iter()
        .map(|e| StampedPose { t: e.t, position: e.state.p + Vector3::new(0.01, -0.02, 0.0), orientation: e.state.q })
        .collect()
}

fn check(svg: &str, title: &str, labels: &[&str]) {
    assert!(svg.starts_with("<svg"), "{title}");
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(!svg.contains("NaN") && !svg.contains("inf"), "{title}: non-finite value in the SVG");
    assert!(svg.contains(title), "no title {title}");
    for l in labels {
        assert!(svg.contains(l), "{title}: no label {l}");
    }
}

/// Decodes `bytes` as an 8-bit RGB PNG: (width, height, pixels).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<[u8; 3]>) {
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "no PNG signature");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().expect("a valid PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a sane PNG size")];
    let info = reader.next_frame(&mut buf).expect("valid PNG data");
    assert_eq!((info.color_type, info.bit_depth), (png::ColorType::Rgb, png::BitDepth::Eight));
    let pixels = buf[..info.buffer_size()].chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width, info.height, pixels)
}

/// The plot's PNG: the chart's size, a white background, not blank, curves in `colors` and
/// dark text in the title band (the top 40 rows). Returns the PNG's size in bytes.
fn check_png(p: &Plot, colors: &[[u8; 3]]) -> usize {
    let bytes = p.png().unwrap_or_else(|e| panic!("{}: {e}", p.title));
    let (w, h, px) = decode_png(&bytes);
    assert_eq!((w, h), p.chart.size, "{}", p.title);
    let white = px.iter().filter(|c| **c == [255, 255, 255]).count();
    // The ±3σ bands cover much of the error plot; the rest is white background.
    assert!(white > px.len() / 4, "{}: the background is not white ({white} of {})", p.title, px.len());
    assert!(white < px.len() * 99 / 100, "{}: blank ({white} of {} white)", p.title, px.len());
    for c in colors {
        let n = px.iter().filter(|q| *q == c).count();
        assert!(n > 200, "{}: {n} pixels of the curve colour {c:?}", p.title);
    }
    let dark = |c: &[u8; 3]| c.iter().all(|v| *v < 90);
    let title_ink = px[..40 * w as usize].iter().filter(|c| dark(c)).count();
    assert!(title_ink > 100, "{}: no title text in the PNG ({title_ink} dark pixels)", p.title);
    bytes.len()
}

#[test]
fn each_plot_with_truth_and_no_scans() {
    let r = run(200, 0.05);
    let gt = truth(&r);
    let inputs = PlotInputs { run: &r, truth: &gt, true_extrinsics: Some(Extrinsics::identity()) };
    let p = rio_report::top_view_plot(&inputs);
    check(&p.svg, &p.title, &["x [m]", "y [m]", "ground truth", "estimate"]);
    let p = rio_report::position_plot(&inputs);
    check(&p.svg, &p.title, &["time [s]", "z [m]", "ground truth"]);
    let p = rio_report::position_error_plot(&inputs);
    check(&p.svg, &p.title, &["error x [m]", "±3σ"]);
    let p = rio_report::nees_plot(&inputs);
    check(&p.svg, &p.title, &["95 % bounds", "position NEES"]);
    let p = rio_report::extrinsics_plot(&inputs);
    check(&p.svg, &p.title, &["translation x [cm]", "rotation error [deg]", "truth"]);
    let p = rio_report::scans_plot(&inputs);
    check(&p.svg, &p.title, &["points in", "RANSAC inliers", "time per scan [ms]"]);
    assert_eq!(rio_report::plots(&inputs).len(), 6);
}

// The curve colours of report/src/chart.rs.
const TRUTH: [u8; 3] = [40, 40, 40];
const C_X: [u8; 3] = [214, 39, 40];
const C_Y: [u8; 3] = [44, 160, 44];
const C_Z: [u8; 3] = [31, 119, 180];
const C_5: [u8; 3] = [148, 103, 189];

#[test]
fn pngs_show_the_curves_and_the_text() {
    let r = run(200, 0.05);
    let gt = truth(&r);
    let inputs = PlotInputs { run: &r, truth: &gt, true_extrinsics: Some(Extrinsics::identity()) };
    let xyz = [C_X, C_Y, C_Z];
    check_png(&rio_report::top_view_plot(&inputs), &[C_Z, TRUTH]);
    check_png(&rio_report::position_plot(&inputs), &[C_X, C_Y, C_Z, TRUTH]);
    check_png(&rio_report::position_error_plot(&inputs), &xyz);
    check_png(&rio_report::nees_plot(&inputs), &[C_Z]);
    check_png(&rio_report::extrinsics_plot(&inputs), &[C_X, C_Y, C_Z, C_5]);
    // No scans: empty panels, still axes, labels and the title.
    let bytes = check_png(&rio_report::scans_plot(&inputs), &[]);
    assert!((2_000..2_000_000).contains(&bytes), "{bytes} bytes");
}

#[test]
fn png_curves_stay_inside_the_chart() {
    // A zigzag with sharp turns: mitred joins of a 2 px line would spike far out of the
    // plot area, into the title band and below the x axis.
    let points = (0..800).map(|k| (k as f64, if k % 2 == 0 { 0.0 } else { 10.0 + (k % 7) as f64 })).collect();
    let panel = Panel {
        y_label: "y".into(),
        series: vec![Series::solid("zigzag", RGBColor(C_Z[0], C_Z[1], C_Z[2]), points)],
        ..Panel::default()
    };
    let chart = Chart::new("Zigzag", "x", vec![panel], (600, 400));
    let (w, h, px) = decode_png(&chart.png().unwrap());
    let at = |x: u32, y: u32| px[(y * w + x) as usize];
    let curve: Vec<(u32, u32)> =
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| at(x, y) == C_Z).collect();
    assert!(curve.len() > 5_000, "{} curve pixels", curve.len());
    let (top, bottom) = (curve.iter().map(|p| p.1).min().unwrap(), curve.iter().map(|p| p.1).max().unwrap());
    // The title band is about 30 px, the x labels 45 px plus the 8 px margin.
    assert!(top > 30 && bottom < h - 45, "curve pixels from row {top} to {bottom} of {h}");
}

#[test]
fn write_report_writes_a_png_beside_every_svg() {
    let r = run(100, 0.05);
    let gt = truth(&r);
    let inputs = PlotInputs { run: &r, truth: &gt, true_extrinsics: None };
    let dir = std::env::temp_dir().join(format!("rio-report-plots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let written = rio_report::write_report(&dir, &inputs, "summary", None).unwrap();
    let plots = rio_report::plots(&inputs);
    assert_eq!(written.len(), 2 * plots.len() + 1, "{written:?}");
    let html = std::fs::read_to_string(dir.join(rio_report::REPORT_FILE)).unwrap();
    for p in &plots {
        let svg = std::fs::read_to_string(dir.join(p.file)).unwrap();
        assert_eq!(svg, p.svg);
        let png = std::fs::read(dir.join(p.png_file())).unwrap();
        let (w, h, px) = decode_png(&png);
        assert_eq!((w, h), p.chart.size, "{}", p.png_file());
        assert!(px.iter().filter(|c| **c != [255, 255, 255]).count() > 5_000, "{}: blank", p.png_file());
        assert!(html.contains(&format!("<a href=\"{}\">", p.png_file())), "report.html links {}", p.png_file());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_ground_truth_leaves_out_the_error_plots() {
    let r = run(50, 0.05);
    let inputs = PlotInputs { run: &r, truth: &[], true_extrinsics: None };
    let plots = rio_report::plots(&inputs);
    let files: Vec<&str> = plots.iter().map(|p| p.file).collect();
    assert_eq!(files, ["top_view.svg", "position.svg", "extrinsics.svg", "scans.svg"]);
    for p in &plots {
        check(&p.svg, &p.title, &[]);
    }
    assert!(rio_report::extrinsics_plot(&inputs).svg.contains("rotation change [deg]"));
    let html = rio_report::report_html("summary <text>", None, &plots);
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("summary &lt;text&gt;"));
    assert!(html.contains("No ground truth"));
}

#[test]
fn empty_runs_and_zero_sigmas_do_not_panic() {
    let empty = run(0, 0.0);
    let inputs = PlotInputs { run: &empty, truth: &[], true_extrinsics: None };
    for p in rio_report::plots(&inputs) {
        check(&p.svg, &p.title, &[]);
        check_png(&p, &[]);
    }
    // Zero sigmas (NEES undefined) and a single estimate.
    let one = run(1, 0.0);
    let gt = truth(&one);
    let inputs = PlotInputs { run: &one, truth: &gt, true_extrinsics: Some(Extrinsics::identity()) };
    for p in rio_report::plots(&inputs) {
        check(&p.svg, &p.title, &[]);
        check_png(&p, &[]);
    }
}

#[test]
fn long_runs_are_decimated() {
    // 20 000 points per axis undecimated; at most 2 500 are drawn.
    let r = run(20_000, 0.05);
    let inputs = PlotInputs { run: &r, truth: &[], true_extrinsics: None };
    let p = rio_report::position_plot(&inputs);
    assert!(p.svg.len() < 400_000, "{} bytes", p.svg.len());
}
