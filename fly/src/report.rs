//! The output folder of `rio fly`: per mission the flight log (flight.csv) and the
//! estimated and true trajectories (TUM), the plots of the estimated, true and commanded
//! trajectories (the paper's figures 2 and 3: top view and against time), and one
//! report.html with the table of every mission.

use super::flight::FlightResult;
use super::metrics::{format_table, MissionMetrics};
use plotters::style::RGBColor;
use rio_report::{Chart, Panel, Series};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const COMMANDED: RGBColor = RGBColor(255, 127, 14);
const TRUE: RGBColor = RGBColor(40, 40, 40);
const ESTIMATED: RGBColor = RGBColor(31, 119, 180);
/// Points kept per curve (the log is at IMU rate).
const MAX_POINTS: usize = 3000;

/// One figure: its SVG file name, title, SVG text and the chart (for the PNG).
pub struct Figure {
    pub file: String,
    pub title: String,
    pub svg: String,
    pub chart: Chart,
}

impl Figure {
    fn new(file: String, chart: Chart) -> Self {
        Figure { file, title: chart.title.clone(), svg: chart.svg(), chart }
    }
}

/// At most `MAX_POINTS` evenly spaced items (the report's own decimation).
fn every<T: Copy>(items: &[T]) -> Vec<T> {
    rio_report::decimate(items, MAX_POINTS)
}

/// The three curves of one quantity: commanded, true, estimated.
fn curves(f: &FlightResult, pick: impl Fn(&super::flight::LogRow, u8) -> Option<(f64, f64)>) -> Vec<Series> {
    let get = |which: u8| every(&f.log.iter().filter_map(|r| pick(r, which)).collect::<Vec<_>>());
    vec![
        Series::dashed("commanded", COMMANDED, get(0)),
        Series::solid("true", TRUE, get(1)),
        Series::solid("estimated", ESTIMATED, get(2)),
    ]
}

/// Top view (figure 2) and x, y, z against time (figure 3) of mission `index` (1-based).
pub fn figures(f: &FlightResult, index: usize) -> Vec<Figure> {
    let top = curves(f, |r, which| match which {
        0 => Some((r.setpoint.p.x, r.setpoint.p.y)),
        1 => Some((r.true_p.x, r.true_p.y)),
        _ => r.estimate.map(|e| (e.state.p.x, e.state.p.y)),
    });
    let title = format!("Mission {index} (seed {}): top view", f.seed);
    let panel = Panel { y_label: "y [m]".into(), series: top, equal_aspect: true, ..Panel::default() };
    let top_view =
        Figure::new(format!("mission{index}_top_view.svg"), Chart::new(title, "x [m]", vec![panel], (800, 560)));
    let panels = (0..3)
        .map(|k| Panel {
            y_label: format!("{} [m]", ["x", "y", "z"][k]),
            series: curves(f, |r, which| match which {
                0 => Some((r.t, r.setpoint.p[k])),
                1 => Some((r.t, r.true_p[k])),
                _ => r.estimate.map(|e| (r.t, e.state.p[k])),
            }),
            ..Panel::default()
        })
        .collect();
    let title = format!("Mission {index} (seed {}): position against time", f.seed);
    let position = Figure::new(format!("mission{index}_position.svg"), Chart::new(title, "time [s]", panels, (900, 0)));
    let err = |pick: &dyn Fn(&super::flight::LogRow) -> Option<f64>| {
        every(&f.log.iter().filter_map(|r| pick(r).map(|e| (r.t, e))).collect::<Vec<_>>())
    };
    let errors = Panel {
        y_label: "error [m]".into(),
        series: vec![
            Series::solid("estimate − true", ESTIMATED, err(&|r| r.estimate.map(|e| (e.state.p - r.true_p).norm()))),
            Series::solid("true − commanded", TRUE, err(&|r| Some((r.true_p - r.setpoint.p).norm()))),
            Series::dashed(
                "estimate − commanded",
                COMMANDED,
                err(&|r| r.estimate.map(|e| (e.state.p - r.setpoint.p).norm())),
            ),
        ],
        ..Panel::default()
    };
    let title = format!("Mission {index} (seed {}): position errors", f.seed);
    let error =
        Figure::new(format!("mission{index}_errors.svg"), Chart::new(title, "time [s]", vec![errors], (900, 360)));
    vec![top_view, position, error]
}

/// flight.csv: one row per IMU sample.
pub fn flight_csv(f: &FlightResult) -> String {
    let mut s = String::from(
        "t,phase,true_x,true_y,true_z,true_vx,true_vy,true_vz,est_x,est_y,est_z,est_vx,est_vy,est_vz,cmd_x,cmd_y,cmd_z,cmd_yaw,thrust_n\n",
    );
    for r in &f.log {
        let (p, v) = r.estimate.map_or(([f64::NAN; 3], [f64::NAN; 3]), |e| (e.state.p.into(), e.state.v.into()));
        let _ = writeln!(
            s,
            "{:.4},{:?},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4}",
            r.t,
            r.phase,
            r.true_p.x,
            r.true_p.y,
            r.true_p.z,
            r.true_v.x,
            r.true_v.y,
            r.true_v.z,
            p[0],
            p[1],
            p[2],
            v[0],
            v[1],
            v[2],
            r.setpoint.p.x,
            r.setpoint.p.y,
            r.setpoint.p.z,
            r.setpoint.yaw,
            r.thrust
        );
    }
    s
}

fn tum(rows: impl Iterator<Item = (f64, nalgebra::Vector3<f64>, nalgebra::UnitQuaternion<f64>)>) -> String {
    let mut s = String::new();
    for (t, p, q) in rows {
        let c = q.coords;
        let _ = writeln!(s, "{t:.6} {:.6} {:.6} {:.6} {:.9} {:.9} {:.9} {:.9}", p.x, p.y, p.z, c.x, c.y, c.z, c.w);
    }
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// report.html: the table, each mission's figures, the settings.
pub fn report_html(rows: &[MissionMetrics], figures: &[Figure], command: &str) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>rio fly report</title>\n<style>\n\
         body { font-family: sans-serif; margin: 2em auto; max-width: 960px; color: #222; }\n\
         pre { background: #f6f6f6; padding: 1em; overflow-x: auto; font-size: 13px; }\n\
         figure { margin: 1.5em 0; } svg { max-width: 100%; height: auto; }\n\
         </style>\n</head>\n<body>\n<h1>rio fly: closed-loop missions</h1>\n",
    );
    let _ = write!(
        s,
        "<p>The controller sees only the estimator's output; the IMU and the radar measure the true state. \
         Command: <code>{}</code>. Definitions: docs/fly.md.</p>\n<pre>{}</pre>\n",
        escape(command),
        escape(&format_table(rows))
    );
    for fig in figures {
        let _ = write!(
            s,
            "<figure>\n<h2>{}</h2>\n{}\n<figcaption>{}</figcaption>\n</figure>\n",
            escape(&fig.title),
            fig.svg.trim_start_matches(|c: char| c != '<').trim(),
            escape(&fig.file)
        );
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// Writes mission `index`'s files into `dir/mission<index>/` and its figures into `dir`;
/// returns the figures for the HTML page.
pub fn write_mission(dir: &Path, f: &FlightResult, index: usize) -> std::io::Result<Vec<Figure>> {
    let sub = dir.join(format!("mission{index}"));
    std::fs::create_dir_all(&sub)?;
    write_file(&sub.join("flight.csv"), &flight_csv(f))?;
    let est = f.log.iter().filter_map(|r| r.estimate.map(|e| (r.t, e.state.p, e.state.q)));
    write_file(&sub.join("trajectory.tum"), &tum(est))?;
    let truth = f.log.iter().filter(|r| r.estimate.is_some()).map(|r| (r.t, r.true_p, r.true_q));
    write_file(&sub.join("groundtruth.tum"), &tum(truth))?;
    let figs = figures(f, index);
    for fig in &figs {
        write_file(&dir.join(&fig.file), &fig.svg)?;
        // The same chart as PNG, for documents that cannot show SVG.
        let png = dir.join(fig.file.replace(".svg", ".png"));
        std::fs::write(&png, fig.chart.png()?)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", png.display())))?;
    }
    Ok(figs)
}

/// Writes `text` to `path`, naming the file in the error.
pub fn write_file(path: &PathBuf, text: &str) -> std::io::Result<()> {
    let mut file =
        std::fs::File::create(path).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    file.write_all(text.as_bytes()).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}
