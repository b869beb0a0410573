//! The one chart every plot is drawn with: vertically stacked panels sharing an x axis,
//! each with line series (solid or dashed), shaded bands and a legend.

use super::font::{self, FAMILY};
use super::raster::Raster;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub color: RGBColor,
    pub dashed: bool,
    /// A dot at every point: for curves of a few measured points (a sweep), not time series.
    pub markers: bool,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn solid(name: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.into(), color, dashed: false, markers: false, points }
    }
    pub fn dashed(name: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.into(), color, dashed: true, markers: false, points }
    }
    /// The same curve with a dot at every point.
    pub fn with_markers(self) -> Self {
        Series { markers: true, ..self }
    }
}

/// A shaded region between `lower` and `upper` (x, y_low, y_high).
#[derive(Clone, Debug)]
pub struct Band {
    pub name: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64, f64)>,
}

/// One panel of a chart.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
    /// Horizontal reference lines (y, label).
    pub hlines: Vec<(f64, String)>,
    /// A fixed y range; else the range of the data.
    pub y_range: Option<(f64, f64)>,
    /// Same scale on both axes (top views).
    pub equal_aspect: bool,
    /// The legend in the upper left corner (curves that rise to the right), else upper right.
    pub legend_upper_left: bool,
}

pub const TRUTH: RGBColor = RGBColor(40, 40, 40);
pub const C_X: RGBColor = RGBColor(214, 39, 40);
pub const C_Y: RGBColor = RGBColor(44, 160, 44);
pub const C_Z: RGBColor = RGBColor(31, 119, 180);
pub const C_4: RGBColor = RGBColor(255, 127, 14);
pub const C_5: RGBColor = RGBColor(148, 103, 189);
pub const EST: RGBColor = C_Z;
pub const AXES: [RGBColor; 3] = [C_X, C_Y, C_Z];

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Pads a range by 5 % each side, and widens an empty or degenerate one.
fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1.0) {
        let d = (lo.abs() * 0.1).max(1e-3);
        return (lo - d, hi + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

fn x_range(panels: &[Panel]) -> (f64, f64) {
    let xs = panels.iter().flat_map(|p| {
        p.series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.0))
            .chain(p.bands.iter().flat_map(|b| b.points.iter().map(|q| q.0)))
            .collect::<Vec<_>>()
    });
    finite_range(xs).unwrap_or((0.0, 1.0))
}

fn y_range(p: &Panel) -> (f64, f64) {
    if let Some(r) = p.y_range {
        return r;
    }
    let ys = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .chain(p.bands.iter().flat_map(|b| b.points.iter().flat_map(|q| [q.1, q.2])))
        .chain(p.hlines.iter().map(|h| h.0));
    padded(finite_range(ys).unwrap_or((0.0, 1.0)))
}

fn finite2(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + '_ {
    points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// A chart: panels stacked under a title, sharing the x axis. [`Chart::svg`] and
/// [`Chart::png`] draw it with the same code, one backend each.
#[derive(Clone, Debug)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub panels: Vec<Panel>,
    /// Width and height in pixels.
    pub size: (u32, u32),
}

impl Chart {
    /// A chart of `size` pixels; when `size.1` is 0 the height is 60 px plus 260 px per panel.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, panels: Vec<Panel>, size: (u32, u32)) -> Self {
        let size = if size.1 == 0 { (size.0, 60 + 260 * panels.len().max(1) as u32) } else { size };
        Chart { title: title.into(), x_label: x_label.into(), panels, size }
    }

    /// The chart as SVG text (its text drawn by the viewer, in its sans-serif font).
    pub fn svg(&self) -> String {
        // plotters lays out text with the registered font's metrics, also for SVG. The font is
        // embedded and parsed by the tests, so this cannot fail; `png` would report it.
        let _ = font::register();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, self.size).into_drawing_area();
            // Drawing into a string cannot fail but for a plotters bug; errors are ignored
            // for the same reason.
            let _ = draw(&root, self);
            let _ = root.present();
        }
        svg
    }

    /// The chart as a PNG file (8-bit RGB), its text drawn with the shipped font.
    pub fn png(&self) -> std::io::Result<Vec<u8>> {
        font::register()?;
        let (w, h) = self.size;
        let failed =
            |e: &dyn std::fmt::Display| std::io::Error::other(format!("{}: cannot draw the PNG: {e}", self.title));
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        {
            let root = Raster(BitMapBackend::with_buffer(&mut rgb, (w, h))).into_drawing_area();
            draw(&root, self).map_err(|e| failed(&e))?;
            root.present().map_err(|e| failed(&e))?;
        }
        let mut out = Vec::with_capacity(rgb.len() / 16);
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Plots are flat colours: the fast (fdeflate) mode compresses them nearly as well as
        // the default at a fraction of its time, which was most of the time writing plots.
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header().map_err(|e| failed(&e))?;
        writer.write_image_data(&rgb).map_err(|e| failed(&e))?;
        writer.finish().map_err(|e| failed(&e))?;
        Ok(out)
    }
}

/// Draws `c` on any backend (SVG and bitmap).
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Chart) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let (title, x_label, panels) = (c.title.as_str(), c.x_label.as_str(), c.panels.as_slice());
    root.fill(&WHITE)?;
    let area = root.titled(title, (FAMILY, 22).into_font())?;
    if panels.is_empty() {
        area.draw(&Text::new("no data", (20, 20), (FAMILY, 16).into_font()))?;
        return Ok(());
    }
    let xr = padded(x_range(panels));
    let n = panels.len();
    let cells = area.split_evenly((n, 1));
    for (i, (panel, cell)) in panels.iter().zip(cells.iter()).enumerate() {
        let (mut x0, mut x1) = xr;
        let (mut y0, mut y1) = y_range(panel);
        if panel.equal_aspect {
            // Widen one axis so a metre is as long on both (plot area about w-90 by h-70).
            let (w, h) = cell.dim_in_pixel();
            let (pw, ph) = ((w as f64 - 90.0).max(10.0), (h as f64 - 70.0).max(10.0));
            let (sx, sy) = ((x1 - x0) / pw, (y1 - y0) / ph);
            if sx > sy {
                let c = 0.5 * (y0 + y1);
                y0 = c - 0.5 * sx * ph;
                y1 = c + 0.5 * sx * ph;
            } else {
                let c = 0.5 * (x0 + x1);
                x0 = c - 0.5 * sy * pw;
                x1 = c + 0.5 * sy * pw;
            }
        }
        let last = i + 1 == n;
        let mut chart = ChartBuilder::on(cell)
            .margin(8)
            .margin_right(20)
            .x_label_area_size(if last { 45 } else { 25 })
            .y_label_area_size(75)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(210, 210, 210))
            .y_desc(panel.y_label.as_str())
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 15))
            .x_labels(10)
            .y_labels(6);
        if last || panel.equal_aspect {
            mesh.x_desc(x_label);
        }
        mesh.draw()?;

        for b in &panel.bands {
            let pts: Vec<(f64, f64, f64)> =
                b.points.iter().copied().filter(|(x, l, h)| x.is_finite() && l.is_finite() && h.is_finite()).collect();
            if pts.len() < 2 {
                continue;
            }
            let mut poly: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.2)).collect();
            poly.extend(pts.iter().rev().map(|p| (p.0, p.1)));
            let color = b.color;
            chart
                .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.18).filled())))?
                .label(b.name.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.3).filled()));
        }
        for (y, label) in &panel.hlines {
            let (y, grey) = (*y, RGBColor(120, 120, 120));
            let drawn = chart.draw_series(DashedLineSeries::new([(x0, y), (x1, y)], 6, 4, grey.stroke_width(1)))?;
            if !label.is_empty() {
                drawn.label(label.as_str()).legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey));
            }
        }
        for s in &panel.series {
            let color = s.color;
            let style = color.stroke_width(2);
            let pts: Vec<(f64, f64)> = finite2(&s.points).collect();
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 7, 4, style))?
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style))?
            };
            let dashed = s.dashed;
            drawn.label(s.name.as_str()).legend(move |(x, y)| {
                if dashed {
                    PathElement::new([(x, y), (x + 8, y)], color.stroke_width(2))
                } else {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                }
            });
            if s.markers {
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
            }
        }
        let labelled = !panel.series.is_empty() || !panel.bands.is_empty() || !panel.hlines.is_empty();
        if labelled {
            chart
                .configure_series_labels()
                .position(if panel.legend_upper_left {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::UpperRight
                })
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font((FAMILY, 13))
                .draw()?;
        }
    }
    Ok(())
}
