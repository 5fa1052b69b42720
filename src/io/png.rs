//! PNG picture of a scalar field over the lattice (the velocity magnitude, by default) with
//! a colour bar, drawn with plotters; solids in grey. Text uses the embedded DejaVu Sans
//! font, so no system font is needed.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use super::atomic::write_atomic;
use crate::lbm::macroscopic::Fields;
use crate::units::Units;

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

/// Pixels per lattice node: up to 4, at most ~1000 px across.
fn scale(nx: usize, ny: usize) -> f64 {
    let s = (1000.0 / nx as f64).min(700.0 / ny as f64);
    s.min(4.0)
}

/// Draws |u| (m/s) with a colour bar and writes it to `path`.
pub fn write_speed_png(
    path: &Path,
    fields: &Fields,
    units: &Units,
    title: &str,
) -> anyhow::Result<()> {
    register_font();
    let speed: Vec<f64> = fields
        .ux
        .iter()
        .zip(&fields.uy)
        .map(|(a, b)| units.velocity_to_si(a.hypot(*b)))
        .collect();
    let vmax = speed
        .iter()
        .zip(&fields.fluid)
        .filter(|(_, f)| **f)
        .map(|(v, _)| *v)
        .fold(0.0, f64::max);
    let s = scale(fields.nx, fields.ny);
    let (w, h) = (
        ((fields.nx as f64 * s).ceil() as u32).max(1),
        ((fields.ny as f64 * s).ceil() as u32).max(1),
    );
    let (margin, top, bar_w) = (20u32, 56u32, 130u32);
    let (img_w, img_h) = (w + 2 * margin + bar_w, h + top + margin);
    let mut buf = vec![0u8; (img_w * img_h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (img_w, img_h)).into_drawing_area();
        root.fill(&WHITE)?;
        root.draw(&Text::new(
            title.to_string(),
            (margin as i32, 10),
            ("sans-serif", 18).into_font(),
        ))?;
        let cmap = ViridisRGB;
        let grey = RGBColor(150, 150, 150);
        for py in 0..h {
            // Image rows go down, y goes up.
            let y = (((h - 1 - py) as f64 + 0.5) / s) as usize;
            for px in 0..w {
                let x = ((px as f64 + 0.5) / s) as usize;
                let k = y.min(fields.ny - 1) * fields.nx + x.min(fields.nx - 1);
                let c = if fields.fluid[k] {
                    let v = if vmax > 0.0 {
                        (speed[k] / vmax) as f32
                    } else {
                        0.0
                    };
                    cmap.get_color(v.clamp(0.0, 1.0))
                } else {
                    grey
                };
                root.draw_pixel(((margin + px) as i32, (top + py) as i32), &c)?;
            }
        }
        // Colour bar.
        let bx = (margin + w + 15) as i32;
        for py in 0..h {
            let v = 1.0 - py as f32 / (h.max(2) - 1) as f32;
            let c = cmap.get_color(v);
            root.draw(&Rectangle::new(
                [(bx, (top + py) as i32), (bx + 18, (top + py) as i32 + 1)],
                c.filled(),
            ))?;
        }
        let font = ("sans-serif", 13).into_font();
        for k in 0..=4 {
            let frac = k as f64 / 4.0;
            let py = top as i32 + ((1.0 - frac) * (h as f64 - 1.0)) as i32;
            root.draw(&Text::new(
                format!("{:.3e}", frac * vmax),
                (bx + 24, py - 6),
                font.clone(),
            ))?;
        }
        root.draw(&Text::new(
            "|u| (m/s)".to_string(),
            (bx - 4, top as i32 - 24),
            font,
        ))?;
        root.present()?;
    }
    let img = image_rgb(img_w, img_h, buf)?;
    write_atomic(path, |w| Ok(w.write_all(&img)?))
}

/// Encodes an RGB buffer as PNG bytes.
fn image_rgb(w: u32, h: u32, buf: Vec<u8>) -> anyhow::Result<Vec<u8>> {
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
