//! Plots of a run and the self-contained report.html (docs/cli.md, "The output folder").
//!
//! Every plot is one [`Chart`], drawn by the same code twice: as SVG with `plotters`' SVG
//! backend (text drawn by the viewer) and as PNG with its bitmap backend, whose text is drawn
//! with DejaVu Sans shipped in the program (report/assets/fonts/, font.rs), so no system
//! font is needed. The time axis is seconds from the first estimate.

mod barometer;
mod calibration;
mod chart;
mod errors;
mod font;
mod html;
mod montecarlo;
mod noise_scale;
mod raster;
mod scans;
mod trajectory;

pub use barometer::barometer_plot;
pub use calibration::extrinsics_plot;
pub use chart::{Band, Chart, Panel, Series};
pub use errors::{nees_plot, position_error_plot};
pub use html::report_html;
pub use montecarlo::{montecarlo_nees_plot, MONTECARLO_NEES_FILE};
pub use noise_scale::{noise_scale_plot, MONTECARLO_NOISE_SCALE_FILE};
/// The colour type of [`Series`] (plotters'), re-exported so a caller needs no plotters dependency.
pub use plotters::style::RGBColor;
pub use scans::scans_plot;
pub use trajectory::{position_plot, top_view_plot};

use eskf::Time;
use rayon::prelude::*;
use rio_batch::run::RunOutput;
use sensors::{Extrinsics, StampedPose};
use std::path::{Path, PathBuf};

/// The report's HTML file in the output folder.
pub const REPORT_FILE: &str = "report.html";

/// What the plots are made from.
#[derive(Clone, Copy)]
pub struct PlotInputs<'a> {
    pub run: &'a RunOutput,
    /// Ground-truth poses (empty when there is none), time-ordered.
    pub truth: &'a [StampedPose],
    pub true_extrinsics: Option<Extrinsics>,
}

impl PlotInputs<'_> {
    /// The time origin of every plot: the first estimate, else the first truth pose or scan.
    pub fn t0(&self) -> Time {
        self.run
            .estimates
            .first()
            .map(|e| e.t)
            .or_else(|| self.truth.first().map(|p| p.t))
            .or_else(|| self.run.scans.first().map(|s| s.t))
            .unwrap_or(Time::ZERO)
    }
}

/// One plot: its SVG file name in the output folder, its title, the SVG text and the chart
/// it is drawn from (for the PNG).
#[derive(Clone, Debug)]
pub struct Plot {
    pub file: &'static str,
    pub title: String,
    pub svg: String,
    pub chart: Chart,
}

impl Plot {
    /// Draws the SVG of `chart`, saved as `file` (`*.svg`).
    pub fn new(file: &'static str, chart: Chart) -> Self {
        Plot { file, title: chart.title.clone(), svg: chart.svg(), chart }
    }

    /// The file name without `.svg`: the HTML anchor, and the PNG's name with `.png`.
    pub fn stem(&self) -> &str {
        self.file.strip_suffix(".svg").unwrap_or(self.file)
    }

    /// The PNG's file name in the output folder.
    pub fn png_file(&self) -> String {
        format!("{}.png", self.stem())
    }

    /// The plot as a PNG file.
    pub fn png(&self) -> std::io::Result<Vec<u8>> {
        self.chart.png()
    }
}

/// Every plot the inputs allow (the error and NEES plots need ground truth, the barometer's
/// a barometer).
pub fn plots(inputs: &PlotInputs) -> Vec<Plot> {
    let mut out = vec![top_view_plot(inputs), position_plot(inputs)];
    if !inputs.truth.is_empty() {
        out.push(position_error_plot(inputs));
        out.push(nees_plot(inputs));
    }
    out.push(extrinsics_plot(inputs));
    out.push(scans_plot(inputs));
    out.extend(barometer_plot(inputs));
    out
}

/// Writes every plot as SVG and as PNG, and report.html, into `out_dir`; returns the files
/// written.
pub fn write_report(
    out_dir: &Path,
    inputs: &PlotInputs,
    summary: &str,
    metrics: Option<&rio_eval::Metrics>,
) -> std::io::Result<Vec<PathBuf>> {
    let plots = plots(inputs);
    // The PNGs take most of the time (rasterising); draw them on every core.
    let pngs: Vec<std::io::Result<Vec<u8>>> = plots.par_iter().map(Plot::png).collect();
    let mut written = Vec::new();
    for (p, png) in plots.iter().zip(pngs) {
        let path = out_dir.join(p.file);
        std::fs::write(&path, &p.svg)?;
        written.push(path);
        let path = out_dir.join(p.png_file());
        std::fs::write(&path, png?)?;
        written.push(path);
    }
    let path = out_dir.join(REPORT_FILE);
    std::fs::write(&path, report_html(summary, metrics, &plots))?;
    written.push(path);
    Ok(written)
}

/// At most `max` evenly spaced items of `items` (always keeping the last), so that long
/// runs at IMU rate give SVGs of a reasonable size.
pub fn decimate<T: Copy>(items: &[T], max: usize) -> Vec<T> {
    if items.len() <= max || max < 2 {
        return items.to_vec();
    }
    let step = items.len().div_ceil(max - 1);
    let mut out: Vec<T> = items.iter().step_by(step).copied().collect();
    if let Some(last) = items.last() {
        if !(items.len() - 1).is_multiple_of(step) {
            out.push(*last);
        }
    }
    out
}

/// Points kept per curve.
pub(crate) const MAX_POINTS: usize = 2500;
