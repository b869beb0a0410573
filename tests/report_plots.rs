//! Every plot function on small synthetic data: no panic with no scans, no estimates or no
//! ground truth, NaN-free SVG, titles and axis labels present.

use eskf::Time;
use nalgebra::{UnitQuaternion, Vector3};
use rio_cli::report::{self, PlotInputs};
use rio_cli::run::{Estimate, RunOutput};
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
        position_sigma: [sigma; 3],
        orientation_sigma: [0.01; 3],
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
        scans: Vec::new(),
        final_extrinsics: Extrinsics::identity(),
        imu_steps: n,
        wall_s: 0.0,
        warnings: Vec::new(),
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

#[test]
fn each_plot_with_truth_and_no_scans() {
    let r = run(200, 0.05);
    let gt = truth(&r);
    let inputs = PlotInputs { run: &r, truth: &gt, true_extrinsics: Some(Extrinsics::identity()) };
    let p = report::top_view_plot(&inputs);
    check(&p.svg, &p.title, &["x [m]", "y [m]", "ground truth", "estimate"]);
    let p = report::position_plot(&inputs);
    check(&p.svg, &p.title, &["time [s]", "z [m]", "ground truth"]);
    let p = report::position_error_plot(&inputs);
    check(&p.svg, &p.title, &["error x [m]", "±3σ"]);
    let p = report::nees_plot(&inputs);
    check(&p.svg, &p.title, &["95 % bounds", "position NEES"]);
    let p = report::extrinsics_plot(&inputs);
    check(&p.svg, &p.title, &["translation x [cm]", "rotation error [deg]", "truth"]);
    let p = report::scans_plot(&inputs);
    check(&p.svg, &p.title, &["points in", "RANSAC inliers", "time per scan [ms]"]);
    assert_eq!(report::plots(&inputs).len(), 6);
}

#[test]
fn no_ground_truth_leaves_out_the_error_plots() {
    let r = run(50, 0.05);
    let inputs = PlotInputs { run: &r, truth: &[], true_extrinsics: None };
    let plots = report::plots(&inputs);
    let files: Vec<&str> = plots.iter().map(|p| p.file).collect();
    assert_eq!(files, ["top_view.svg", "position.svg", "extrinsics.svg", "scans.svg"]);
    for p in &plots {
        check(&p.svg, &p.title, &[]);
    }
    assert!(report::extrinsics_plot(&inputs).svg.contains("rotation change [deg]"));
    let html = report::report_html("summary <text>", None, &plots);
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("summary &lt;text&gt;"));
    assert!(html.contains("No ground truth"));
}

#[test]
fn empty_runs_and_zero_sigmas_do_not_panic() {
    let empty = run(0, 0.0);
    let inputs = PlotInputs { run: &empty, truth: &[], true_extrinsics: None };
    for p in report::plots(&inputs) {
        check(&p.svg, &p.title, &[]);
    }
    // Zero sigmas (NEES undefined) and a single estimate.
    let one = run(1, 0.0);
    let gt = truth(&one);
    let inputs = PlotInputs { run: &one, truth: &gt, true_extrinsics: Some(Extrinsics::identity()) };
    for p in report::plots(&inputs) {
        check(&p.svg, &p.title, &[]);
    }
}

#[test]
fn long_runs_are_decimated() {
    // 20 000 points per axis undecimated; at most 2 500 are drawn.
    let r = run(20_000, 0.05);
    let inputs = PlotInputs { run: &r, truth: &[], true_extrinsics: None };
    let p = report::position_plot(&inputs);
    assert!(p.svg.len() < 400_000, "{} bytes", p.svg.len());
}
