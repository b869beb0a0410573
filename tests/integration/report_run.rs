//! `rio run` writes the plots and report.html: a short simulated flight, run from its
//! dataset directory (no true extrinsics) and as the built-in mission's code path.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RIO: &str = env!("CARGO_BIN_EXE_rio");
const SHORT_FLIGHT: &str = "scenario = \"random\"\n[random_flight]\nflight_s = 8\n";
const PLOTS: [(&str, &str); 7] = [
    ("top_view.svg", "Top view"),
    ("position.svg", "Position against time"),
    ("position_error.svg", "Position error with ±3σ envelope"),
    ("nees.svg", "Position NEES (3 DOF)"),
    ("extrinsics.svg", "Radar-to-IMU extrinsics against time"),
    ("scans.svg", "Per-scan statistics"),
    // The simulated flight has a barometer.
    ("barometer.svg", "Barometer: height and innovation"),
];

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rio-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rio(args: &[&str], cwd: &Path) -> Output {
    let o = Command::new(RIO).args(args).current_dir(cwd).output().expect("the rio binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn run_writes_svg_and_png_plots_and_a_self_contained_report() {
    let dir = temp_dir("run");
    std::fs::write(dir.join("short.toml"), SHORT_FLIGHT).unwrap();
    rio(&["simulate", "--out", "sim", "--config", "short.toml"], &dir);
    rio(&["run", "sim", "--out", "out"], &dir);
    let out = dir.join("out");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for (file, title) in PLOTS {
        let svg = std::fs::read_to_string(out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(svg.trim_start().starts_with("<svg"), "{file}");
        assert!(svg.trim_end().ends_with("</svg>"), "{file}");
        assert!(svg.contains(title), "{file} has no title {title}");
        assert!(svg.contains("[s]") || file == "top_view.svg", "{file}: time axis label");
        assert!(!svg.contains("NaN"), "{file} has NaN");
        // The same plot as PNG, beside it.
        let png_file = file.replace(".svg", ".png");
        let bytes = std::fs::read(out.join(&png_file)).unwrap_or_else(|e| panic!("{png_file}: {e}"));
        let mut png = png::Decoder::new(std::io::Cursor::new(&bytes[..])).read_info().expect("a PNG header");
        let mut rgb = vec![0; png.output_buffer_size().unwrap()];
        let info = png.next_frame(&mut rgb).expect("PNG data");
        assert!((800..=900).contains(&info.width) && (400..=1200).contains(&info.height), "{png_file}: {info:?}");
        let ink = rgb[..info.buffer_size()].chunks_exact(3).filter(|c| c != &[255, 255, 255]).count();
        assert!(ink > 10_000, "{png_file}: {ink} non-white pixels");
        assert!(html.contains(&format!("href=\"{png_file}\"")), "report.html links {png_file}");
    }
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));
    assert_eq!(html.matches("<svg").count(), PLOTS.len(), "every plot inline");
    assert!(!html.contains("<script") && !html.contains("src=\"http") && !html.contains("<link"));
    for (_, title) in PLOTS {
        assert!(html.contains(title), "report.html lacks {title}");
    }
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for key in ["ate_rmse_m", "mae_norm_m", "final_error_m"] {
        let v = metrics[key].as_f64().unwrap();
        assert!(html.contains(&format!("<td>{key}</td><td>{v:.4}</td>")), "report.html lacks {key} = {v:.4}");
    }
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    let first = summary.lines().find(|l| !l.trim().is_empty()).unwrap();
    assert!(html.contains(&first.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")));
    let _ = std::fs::remove_dir_all(&dir);
}
