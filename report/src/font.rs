//! The plots' font, shipped with the program: DejaVu Sans (report/assets/fonts/, Bitstream Vera
//! licence), registered with plotters as "sans-serif". The PNGs draw their text with it, so
//! they need no system font; the SVGs name "sans-serif" for the viewer, and plotters lays out
//! both with its metrics.

use ab_glyph::FontRef;
use std::sync::OnceLock;

/// The name every chart asks for.
pub(crate) const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

fn unparsable() -> std::io::Error {
    std::io::Error::other("the embedded font report/assets/fonts/DejaVuSans.ttf cannot be parsed")
}

/// Registers the font with plotters once; later calls return the first call's outcome.
pub(crate) fn register() -> std::io::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(unparsable())
    }
}

/// The parsed font, for drawing glyphs (report/src/raster.rs).
pub(crate) fn face() -> std::io::Result<&'static FontRef<'static>> {
    static FACE: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FACE.get_or_init(|| FontRef::try_from_slice(DEJAVU_SANS).ok()).as_ref().ok_or_else(unparsable)
}
