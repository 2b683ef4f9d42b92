//! Pictures, drawn with plotters' pure-Rust SVG and bitmap backends.
//!
//! Text needs a font (plotters lays out SVG text with it too); DejaVu Sans is shipped in `assets/` and registered once, so
//! nothing is needed from the system. Every picture is drawn to a temporary file and renamed
//! into place when complete.

pub mod boxes;
pub mod ir;
pub mod layout;
pub mod study;
pub mod trajectory;

use std::path::{Path, PathBuf};

static FONT: std::sync::Once = std::sync::Once::new();

/// Registers the shipped font (idempotent).
pub fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        // A shipped, known-good font: failure would be a packaging bug, reported once.
        if plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes).is_err() {
            eprintln!("warning: the shipped font could not be registered; PNG text may be missing");
        }
    });
}

/// A plotters error as anyhow.
pub fn pe<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing failed: {e:?}")
}

/// Temporary path beside `path` that keeps its extension (the bitmap backend picks the image
/// format from it).
pub fn tmp_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{stem}.{}.tmp.{ext}", std::process::id()))
}

/// Draws `$body` (a block using `$root`, a `&DrawingArea`) into `$path`, as PNG if the
/// extension is `png`, else SVG; atomically. The block is expanded once per backend, so it may
/// use the backend generically without a generic function.
#[macro_export]
macro_rules! draw_to {
    ($path:expr, $size:expr, |$root:ident| $body:block) => {{
        use plotters::prelude::IntoDrawingArea;
        let final_path: &std::path::Path = $path;
        let tmp = $crate::plot::tmp_path(final_path);
        let is_png = final_path.extension().is_some_and(|e| e == "png");
        $crate::plot::register_font();
        let result: anyhow::Result<()> = (|| {
            if is_png {
                let area = plotters::prelude::BitMapBackend::new(&tmp, $size).into_drawing_area();
                {
                    let $root = &area;
                    $body
                }
                area.present().map_err($crate::plot::pe)?;
            } else {
                let area = plotters::prelude::SVGBackend::new(&tmp, $size).into_drawing_area();
                {
                    let $root = &area;
                    $body
                }
                area.present().map_err($crate::plot::pe)?;
            }
            Ok(())
        })();
        match result {
            Ok(()) => std::fs::rename(&tmp, final_path).map_err(|e| anyhow::anyhow!("{}: {e}", final_path.display())),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e.context(format!("{}", final_path.display())))
            }
        }
    }};
}

/// Draws a picture twice, as `path` with the extension `svg` and with `png`: every picture is
/// offered both ways (SVG to zoom, PNG to paste).
pub fn svg_and_png(path: &Path, draw: impl Fn(&Path) -> anyhow::Result<()>) -> anyhow::Result<()> {
    draw(&path.with_extension("svg"))?;
    draw(&path.with_extension("png"))
}

/// Draws the chart's legend at `position` on a translucent white box with a black border.
pub fn legend<'a, DB, CT>(
    chart: &mut plotters::chart::ChartContext<'a, DB, CT>,
    position: plotters::chart::SeriesLabelPosition,
) -> anyhow::Result<()>
where
    DB: plotters::prelude::DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    use plotters::style::{BLACK, Color, WHITE};
    chart.configure_series_labels().position(position).background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(pe)?;
    Ok(())
}

/// The colour of series `i` (a fixed, colour-blind-friendly palette).
pub fn colour(i: usize) -> plotters::style::RGBColor {
    const P: [(u8, u8, u8); 6] = [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (86, 86, 86), (230, 159, 0)];
    let (r, g, b) = P[i % P.len()];
    plotters::style::RGBColor(r, g, b)
}
