//! The estimator on the third-party recordings in shared/data (an independent
//! simulator): on the noise-free flight it must track the truth to centimetres, on the
//! noisy one its errors must stay mostly inside its 3-sigma envelope.

use rio::{RioConfig, RioEstimator};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::io::{DatasetReadOptions, DatasetReader};
use sensors::{Record, StampedPose};
use std::path::PathBuf;

struct Run {
    /// (time, position error norm, 3-sigma bound of the largest axis) at IMU rate.
    errors: Vec<(f64, f64, [f64; 3], [f64; 3])>,
    final_error: f64,
    distance: f64,
    scans: usize,
}

fn data(name: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data").join(name);
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("skipped: {} not found", dir.display());
        None
    }
}

fn run(dir: &PathBuf, config: RioConfig) -> Run {
    let mut reader =
        DatasetReader::open(dir, &DatasetReadOptions { ground_truth: true, ..Default::default() }).unwrap();
    let records: Vec<Record> = reader.by_ref().collect::<Result<_, _>>().unwrap();
    let extrinsics = reader.extrinsics().expect("calibration.toml");
    let truth: Vec<StampedPose> =
        records.iter().filter_map(|r| if let Record::GroundTruth(p) = r { Some(*p) } else { None }).collect();
    let first_imu = records.iter().find_map(|r| if let Record::Imu(s) = r { Some(*s) } else { None }).unwrap();
    let t0 = truth.iter().min_by_key(|p| (p.t.0 - first_imu.t.0).abs()).unwrap();
    let state = ImuState {
        p: t0.position,
        q: t0.orientation,
        v: Default::default(),
        b_a: Default::default(),
        b_g: Default::default(),
    };
    let init = init_from_state(first_imu.t, state, &InitSigmas::default());
    let mut est = RioEstimator::new(config, &init, first_imu, &extrinsics).unwrap();
    let mut errors = Vec::new();
    let mut gt = truth.iter().peekable();
    let mut scans = 0;
    for r in records {
        match r {
            Record::Imu(s) if s.t > first_imu.t => {
                scans += est.push_imu(s).unwrap().len();
                while gt.peek().is_some_and(|g| g.t < s.t) {
                    gt.next();
                }
                if let Some(g) = gt.peek() {
                    if (g.t.0 - s.t.0).abs() < 2_000_000 {
                        let e = est.imu_state().p - g.position;
                        let cov = est.imu_covariance();
                        let sig = [cov[(0, 0)].sqrt() * 3.0, cov[(1, 1)].sqrt() * 3.0, cov[(2, 2)].sqrt() * 3.0];
                        errors.push((s.t.seconds_since(first_imu.t), e.norm(), [e.x, e.y, e.z], sig));
                    }
                }
            }
            Record::Radar(scan) => est.push_scan(scan),
            _ => {}
        }
    }
    let distance = truth.windows(2).map(|w| (w[1].position - w[0].position).norm()).sum();
    let final_error = errors.last().map(|e| e.1).unwrap_or(f64::NAN);
    Run { errors, final_error, distance, scans }
}

#[test]
fn noise_free_flight_is_tracked_to_centimetres() {
    let Some(dir) = data("flight-a-noiseless") else { return };
    let r = run(&dir, exact_radar());
    let max = r.errors.iter().map(|e| e.1).fold(0.0, f64::max);
    let rmse = (r.errors.iter().map(|e| e.1 * e.1).sum::<f64>() / r.errors.len() as f64).sqrt();
    println!(
        "noise-free: {} scans, {:.1} m, final {:.3} m, max {:.3} m, rmse {:.3} m",
        r.scans, r.distance, r.final_error, max, rmse
    );
    // Measured: 2 mm (with the default radar noise, which this data does not have: 0.3 m).
    assert!(max < 0.01, "max error {max}");
}

/// The estimator told what the noise-free recording's radar is: exact directions and
/// Dopplers (a little Doppler noise is kept so that the clutter, which the noise-free
/// recording still has, meets a tight gate). With the default 1.5° and 3° the Doppler
/// update would predict an errors-in-variables attenuation that exact directions do not
/// have, and drift by decimetres.
fn exact_radar() -> RioConfig {
    let mut config = RioConfig::default();
    config.radar.azimuth_sigma_deg = 0.0;
    config.radar.elevation_sigma_deg = 0.0;
    config.radar.doppler_sigma_m_s = 0.005;
    config
}

#[test]
fn noisy_flight_errors_stay_inside_three_sigma() {
    let Some(dir) = data("flight-a") else { return };
    let r = run(&dir, RioConfig::default());
    let inside =
        r.errors.iter().filter(|e| (0..3).all(|i| e.2[i].abs() <= e.3[i])).count() as f64 / r.errors.len() as f64;
    let rmse = (r.errors.iter().map(|e| e.1 * e.1).sum::<f64>() / r.errors.len() as f64).sqrt();
    println!(
        "noisy: {} scans, {:.1} m, final {:.3} m ({:.2} %), rmse {:.3} m, inside 3-sigma {:.1} %",
        r.scans,
        r.distance,
        r.final_error,
        100.0 * r.final_error / r.distance,
        rmse,
        100.0 * inside
    );
    // A consistent filter would have ~99 % of samples inside on all three axes at once;
    // this one is overconfident (docs/rio.md, "Consistency"), so the test asks for
    // "mostly" and fails if consistency gets worse than half the time.
    assert!(inside > 0.5, "inside 3 sigma {inside}");
    assert!(r.final_error / r.distance < 0.03, "final drift {} m over {} m", r.final_error, r.distance);
}

#[test]
#[ignore = "diagnostic: prints the ablations on the noise-free flight"]
fn ablations_on_noise_free_flight() {
    let name = std::env::var("FLIGHT").unwrap_or_else(|_| "flight-a-noiseless".into());
    let Some(dir) = data(&name) else { return };
    for ab in [
        rio::Ablation::Full,
        rio::Ablation::DopplerOnly,
        rio::Ablation::NoLandmarks,
        rio::Ablation::NoTrails,
        rio::Ablation::FixedCalibration,
    ] {
        let config = if name.contains("noiseless") { exact_radar() } else { RioConfig::default() };
        let r = run(&dir, config.ablation(ab));
        let max = r.errors.iter().map(|e| e.1).fold(0.0, f64::max);
        println!("{ab:?}: final {:.3} m, max {:.3} m", r.final_error, max);
    }
}
