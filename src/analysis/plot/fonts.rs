//! The font that figure text needs, found once at run time: the file named by the
//! `NOSECAP_FONT` environment variable, else DejaVu Sans (Debian's and Ubuntu's
//! `fonts-dejavu-core`, present on the project's machines and installed by `.ci/run`), else
//! Liberation Sans or a few other system paths. The one place where plotting reads a file.

use plotters::style::FontStyle;
use std::sync::OnceLock;

/// Font files tried, in order, after `NOSECAP_FONT`.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The font registered for figure text, if one was found (the path).
pub fn font() -> Option<&'static str> {
    static FONT: OnceLock<Option<String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let from_env = std::env::var("NOSECAP_FONT").ok().filter(|s| !s.is_empty());
        let candidates = from_env
            .iter()
            .map(String::as_str)
            .chain(FONT_CANDIDATES.iter().copied());
        for path in candidates {
            let Ok(bytes) = std::fs::read(path) else {
                continue;
            };
            // The font lives as long as the program (plotters keeps a 'static reference).
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return Some(path.to_string());
            }
        }
        tracing::warn!(
            "no font found (set NOSECAP_FONT to a .ttf file, or install fonts-dejavu-core): \
             figures are drawn without text"
        );
        None
    })
    .as_deref()
}

/// Whether text can be drawn: a font was found.
pub(super) fn text_available() -> bool {
    font().is_some()
}
