//! Figures: pictures of a scalar field over the lattice (the velocity magnitude, the
//! dissipation density) with axes in mm, a scale bar and a colour bar, solids in grey and
//! the grains outlined with their velocity arrows (the paper's Figs 3 and 11); and line
//! plots of panels (time series, laws). Drawn with plotters, as PNG or SVG
//! ([`FigureFormat`], `output.figure_format`). Text uses the embedded DejaVu Sans font in
//! PNGs, so no system font is needed; an SVG names the font family and leaves it to the
//! viewer.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::atomic::write_atomic;

static FONT: Once = Once::new();

/// Registers the embedded font under plotters' "sans-serif" family (once per process).
pub fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// The file format of the figures: PNG (raster, the default) or SVG (vector lines and
/// text, for papers; a field picture's colour map is embedded in it as a PNG image).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureFormat {
    #[default]
    Png,
    Svg,
}

impl FigureFormat {
    /// The file name extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            FigureFormat::Png => "png",
            FigureFormat::Svg => "svg",
        }
    }
}

impl std::str::FromStr for FigureFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "png" => Ok(FigureFormat::Png),
            "svg" => Ok(FigureFormat::Svg),
            other => Err(format!("figure format {other:?}: allowed are png, svg")),
        }
    }
}

/// A figure of a known size in pixels that draws itself on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static;
}

/// Draws `figure` and writes it atomically to `path` with the extension of `format`
/// (whatever extension `path` had); returns the path written.
fn write_figure(
    path: &Path,
    format: FigureFormat,
    figure: &impl Figure,
) -> anyhow::Result<PathBuf> {
    register_font();
    let path = path.with_extension(format.extension());
    let (w, h) = figure.size();
    let bytes = match format {
        FigureFormat::Png => {
            let mut buf = vec![0u8; (w * h * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
                root.fill(&WHITE)?;
                figure.draw(&root)?;
                root.present()?;
            }
            encode_png(w, h, buf)?
        }
        FigureFormat::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
                root.fill(&WHITE)?;
                figure.draw(&root)?;
                root.present()?;
            }
            // plotters-svg 0.3.7 labels an embedded bitmap `data:png`, which browsers
            // refuse; the MIME type is image/png.
            text.replace("href=\"data:png;base64,", "href=\"data:image/png;base64,")
                .into_bytes()
        }
    };
    write_atomic(&path, |f| Ok(f.write_all(&bytes)?))?;
    Ok(path)
}

/// Encodes an RGB buffer as PNG bytes.
fn encode_png(w: u32, h: u32, buf: Vec<u8>) -> anyhow::Result<Vec<u8>> {
    let img =
        image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow::anyhow!("bad image buffer"))?;
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

use std::io::Write;

/// A tick label for `v` on an axis spanning [`lo`, `hi`]: plain decimals where the axis's
/// magnitude allows (0.001 to 10 000), scientific notation otherwise, with as many digits
/// as the tick spacing (about a tenth of the span) needs to tell the ticks apart; no
/// negative zero.
pub fn tick_label(v: f64, lo: f64, hi: f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let step = span / 10.0;
    let v = if v.abs() < 1e-9 * span { 0.0 } else { v };
    let magnitude = lo.abs().max(hi.abs());
    if (1e-3..1e4).contains(&magnitude) {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        // Mantissa digits: enough for the step relative to the largest value.
        let digits = ((magnitude / step).log10().ceil()).clamp(1.0, 6.0) as usize;
        let text = format!("{v:.digits$e}");
        if v == 0.0 {
            "0".into()
        } else {
            text
        }
    }
}

#[cfg(test)]
mod tick_tests {
    use super::tick_label;

    /// Ticks every tenth of the span, as plotters places them at most.
    fn ticks(lo: f64, hi: f64) -> Vec<String> {
        (0..=10)
            .map(|k| tick_label(lo + (hi - lo) * k as f64 / 10.0, lo, hi))
            .collect()
    }

    /// Distinct ticks get distinct labels on axes of every magnitude (a fixed number of
    /// decimals labels every tick of a 1e-7 axis "0.0"); zero is "0" or "0.0…" and never
    /// negative.
    #[test]
    fn tick_labels_tell_ticks_apart() {
        for (lo, hi) in [
            (0.0, 1e-7),
            (0.0, 2.5e-22),
            (-3e-4, 3e-4),
            (0.0, 1.0),
            (0.4, 0.6),
            (100.0, 5000.0),
            (0.0, 3e6),
            (1.0, 1.0 + 1e-6),
            (-2.12e-22, 5e-20),
        ] {
            let t = ticks(lo, hi);
            let mut unique = t.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), t.len(), "[{lo}, {hi}]: {t:?}");
            assert!(
                t.iter()
                    .all(|s| !s.starts_with("-0") || s.len() > 2 && s != "-0.0"),
                "{t:?}"
            );
        }
        assert_eq!(tick_label(0.5, 0.0, 1.0), "0.5");
        assert_eq!(tick_label(-1e-30, -1.0, 1.0), "0.0");
        assert!(!tick_label(-2.12e-22, -2.12e-22, 1e-9).starts_with('-'));
    }
}

mod field;
mod panels;

pub use field::{write_field_picture, FieldFrame, GrainOverlay, PictureField};
pub use panels::{write_panels, Panel};
