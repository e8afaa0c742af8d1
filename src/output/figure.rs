//! Figures (`compare --plot`, the sweep's plots) as SVG or PNG, chosen by the file's
//! extension, drawn by plotters with the DejaVu Sans font bundled in the program (so that
//! a PNG's text needs no system font). A figure is drawn into `NAME.tmp.EXT` beside its
//! place and renamed over it when whole, so an interrupted plot never leaves half a file.

use std::path::{Path, PathBuf};
use std::sync::Once;

use crate::error::{Error, Result};

/// The two formats a figure is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (`.svg`).
    Svg,
    /// Portable network graphics (`.png`), 8-bit RGB.
    Png,
}

/// The format a path's extension names, or an error naming the path and the extensions
/// understood.
pub fn format_of(path: &Path) -> Result<Format> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(Error::Input(format!("{}: a figure is written as .svg or .png (from the file name's extension)", path.display()))),
    }
}

/// Register the bundled DejaVu Sans as plotters' "sans-serif" (once per process); every
/// figure calls it before it lays out text.
pub fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        use plotters::style::FontStyle;
        for (style, bytes) in [
            (FontStyle::Normal, dejavu::sans::regular()),
            (FontStyle::Bold, dejavu::sans::bold()),
            (FontStyle::Oblique, dejavu::sans::oblique()),
            (FontStyle::Italic, dejavu::sans::oblique()),
        ] {
            // the bundled font is valid: a failure here is a broken build
            plotters::style::register_font("sans-serif", style, bytes).unwrap_or_else(|_| panic!("the bundled DejaVu Sans font does not load"));
        }
    });
}

/// Where a figure is drawn before it is renamed to `path`: `NAME.tmp.EXT` (the
/// extension stays last: plotters picks the PNG encoder from it).
pub fn temporary(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let ext = path.extension().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    path.with_file_name(format!("{stem}.tmp.{ext}"))
}

/// Rename the drawn figure into place.
pub fn finish(path: &Path) -> Result<()> {
    std::fs::rename(temporary(path), path).map_err(|e| Error::Io(format!("writing {}", path.display()), e))
}

/// Draw a figure into `$path` (`.svg` or `.png`) of `$size` pixels: `$body` is run with
/// `$root` bound to the plotters drawing area of the format's backend and returns a
/// [`Result`]; errors name the file.
///
/// ```text
/// figure!(&path, (900, 600), |root| draw_it(&root, &data));
/// ```
#[macro_export]
macro_rules! figure {
    ($path:expr, $size:expr, |$root:ident| $body:expr) => {{
        use plotters::prelude::IntoDrawingArea as _;
        let path: &std::path::Path = $path;
        $crate::output::figure::fonts();
        let tmp = $crate::output::figure::temporary(path);
        let drawn: $crate::error::Result<()> = match $crate::output::figure::format_of(path)? {
            $crate::output::figure::Format::Svg => {
                let $root = plotters::prelude::SVGBackend::new(&tmp, $size).into_drawing_area();
                $body
            }
            $crate::output::figure::Format::Png => {
                let $root = plotters::prelude::BitMapBackend::new(&tmp, $size).into_drawing_area();
                $body
            }
        };
        match drawn {
            Ok(()) => $crate::output::figure::finish(path),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        }
    }};
}

/// Plotters' drawing errors as this program's, naming the file.
pub fn drawing_error(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |e| Error::Output(format!("{}: {e}", path.display()))
}
