//! The PNG backend: plotters' bitmap backend, with two of its drawings replaced.
//!
//! - Text: plotters 0.3.7 draws ab_glyph text without the glyphs' side bearings and rounds
//!   each glyph's baseline on its own, so letters sit unevenly ("err or", raised decimal
//!   points); here every glyph is placed at its pen position and bearing on one baseline, in
//!   the same box plotters lays out.
//! - Paths wider than 1 px: plotters fills them as one polygon with mitred joins, whose spikes
//!   shoot far out of the chart on noisy data (plotters issue #549); here each segment is its
//!   own quad, as plotters draws a single wide line.

use super::font;
use ab_glyph::{point, Font, ScaleFont};
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind};

/// Everything but text is drawn by the wrapped backend.
pub(crate) struct Raster<'a>(pub BitMapBackend<'a>);

type Error<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Raster<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), Error<'a>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), Error<'a>> {
        self.0.present()
    }
    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), Error<'a>> {
        self.0.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(&mut self, from: BackendCoord, to: BackendCoord, style: &S) -> Result<(), Error<'a>> {
        self.0.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), Error<'a>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), Error<'a>> {
        let mut points = path.into_iter();
        let Some(mut from) = points.next() else { return Ok(()) };
        for to in points {
            self.0.draw_line(from, to, style)?;
            from = to;
        }
        Ok(())
    }
    fn blit_bitmap(&mut self, pos: BackendCoord, (w, h): (u32, u32), src: &[u8]) -> Result<(), Error<'a>> {
        self.0.blit_bitmap(pos, (w, h), src)
    }

    fn draw_text<S: BackendTextStyle>(&mut self, text: &str, style: &S, pos: BackendCoord) -> Result<(), Error<'a>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let face = font::face().map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let size = style.size() as f32;
        let scaled = face.as_scaled(size);
        // The box plotters sizes labels and legends with (its ab_glyph layout): the sum of
        // advances and kerning wide, size / 1.24 high.
        let (w, h) = style
            .layout_box(text)
            .map(|((x0, y0), (x1, y1))| (x1 - x0, y1 - y0))
            .map_err(|e| DrawingErrorKind::FontError(Box::new(std::io::Error::other(format!("text layout: {e}")))))?;
        // Capitals centred in the box.
        let cap = scaled.outline_glyph(scaled.scaled_glyph('H')).map_or(0.63 * size, |g| -g.px_bounds().min.y);
        let baseline = 0.5 * (h as f32 + cap);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let transform = style.transform();
        let (width, height) = self.get_size();
        let (mut pen, mut prev) = (0.0f32, None);
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(scaled.scale(), point(pen, baseline));
            pen += scaled.h_advance(id);
            let Some(outline) = scaled.outline_glyph(glyph) else { continue };
            let bounds = outline.px_bounds();
            let mut result = Ok(());
            outline.draw(|x, y, coverage| {
                let (x, y) =
                    transform.transform(bounds.min.x as i32 + x as i32 + dx, bounds.min.y as i32 + y as i32 + dy);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if result.is_ok() && x >= 0 && y >= 0 && x < width as i32 && y < height as i32 {
                    result = self.0.draw_pixel((x, y), color.mix(coverage.min(1.0) as f64));
                }
            });
            result?;
        }
        Ok(())
    }
}
