//! PNG picture of a scalar field over the lattice (the velocity magnitude, by default) with
//! a colour bar, drawn with plotters; solids in grey, grains outlined with their velocity
//! arrows (the paper's Fig 3). Text uses the embedded DejaVu Sans font, so no system font
//! is needed.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use super::atomic::write_atomic;
use crate::dem::Grains;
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

/// Grains to draw over the field: outlines at their radius and velocity arrows, the
/// fastest grain's arrow one mean diameter long (the scale is printed).
pub struct GrainOverlay<'a> {
    pub grains: &'a Grains,
    /// SI position of lattice node (0, 0), m.
    pub first_node_m: [f64; 2],
    /// The bonds broken so far: contact point (m) and whether near the hole; drawn as dots,
    /// orange near the hole, red in the bulk (docs/outputs.md, "Where bonds break").
    pub bond_breaks: &'a [([f64; 2], bool)],
}

/// Draws |u| (m/s) with a colour bar, and the grains if given, and writes it to `path`.
pub fn write_speed_png(
    path: &Path,
    fields: &Fields,
    units: &Units,
    title: &str,
    grains: Option<GrainOverlay<'_>>,
) -> anyhow::Result<()> {
    let speed: Vec<f64> = fields
        .ux
        .iter()
        .zip(&fields.uy)
        .map(|(a, b)| units.velocity_to_si(a.hypot(*b)))
        .collect();
    let picture = FieldPicture {
        values: &speed,
        label: "|u| (m/s)",
        log_decades: None,
    };
    write_field_png(path, fields, &picture, units, title, grains)
}

/// Draws the viscous dissipation density (W/m³, `Fields::dissipation`) on a logarithmic colour scale
/// over four decades below its maximum (the paper's Fig 11), with the grains if given.
pub fn write_dissipation_png(
    path: &Path,
    fields: &Fields,
    units: &Units,
    title: &str,
    grains: Option<GrainOverlay<'_>>,
) -> anyhow::Result<()> {
    let density: Vec<f64> = fields
        .dissipation
        .iter()
        .map(|d| units.power_density_to_si(*d))
        .collect();
    let picture = FieldPicture {
        values: &density,
        label: "dissipation (W/m³)",
        log_decades: Some(4.0),
    };
    write_field_png(path, fields, &picture, units, title, grains)
}

/// A scalar field to draw: one value per interior node (SI), its label, and the colour
/// scale (linear from 0 to the maximum, or logarithmic over `log_decades` decades below
/// the maximum).
struct FieldPicture<'a> {
    values: &'a [f64],
    label: &'a str,
    log_decades: Option<f64>,
}

impl FieldPicture<'_> {
    /// Position on the colour scale, in [0, 1].
    fn level(&self, v: f64, vmax: f64) -> f32 {
        if vmax <= 0.0 {
            return 0.0;
        }
        let l = match self.log_decades {
            None => v / vmax,
            Some(dec) if v > 0.0 => 1.0 + (v / vmax).log10() / dec,
            Some(_) => 0.0,
        };
        (l as f32).clamp(0.0, 1.0)
    }

    /// The value at position `frac` of the colour scale.
    fn value_at(&self, frac: f64, vmax: f64) -> f64 {
        match self.log_decades {
            None => frac * vmax,
            Some(dec) => vmax * 10f64.powf((frac - 1.0) * dec),
        }
    }
}

fn write_field_png(
    path: &Path,
    fields: &Fields,
    picture: &FieldPicture<'_>,
    units: &Units,
    title: &str,
    grains: Option<GrainOverlay<'_>>,
) -> anyhow::Result<()> {
    register_font();
    let values = picture.values;
    let vmax = values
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
                    cmap.get_color(picture.level(values[k], vmax))
                } else {
                    grey
                };
                root.draw_pixel(((margin + px) as i32, (top + py) as i32), &c)?;
            }
        }
        if let Some(overlay) = &grains {
            draw_grains(&root, overlay, units, s, (margin, top, h))?;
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
                format!("{:.3e}", picture.value_at(frac, vmax)),
                (bx + 24, py - 6),
                font.clone(),
            ))?;
        }
        root.draw(&Text::new(
            picture.label.to_string(),
            (bx - 4, top as i32 - 24),
            font,
        ))?;
        root.present()?;
    }
    let img = image_rgb(img_w, img_h, buf)?;
    write_atomic(path, |w| Ok(w.write_all(&img)?))
}

/// Outlines and velocity arrows of the grains; `frame` = (left margin, top margin, field
/// height) in pixels, `s` pixels per lattice spacing.
fn draw_grains<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    overlay: &GrainOverlay<'_>,
    units: &Units,
    s: f64,
    frame: (u32, u32, u32),
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let g = overlay.grains;
    if g.is_empty() {
        return Ok(());
    }
    let (margin, top, h) = frame;
    let pixel = |p: [f64; 2]| {
        let x = (p[0] - overlay.first_node_m[0]) / units.h + 0.5;
        let y = (p[1] - overlay.first_node_m[1]) / units.h + 0.5;
        (margin as f64 + x * s, top as f64 + h as f64 - y * s)
    };
    for &(p, near_hole) in overlay.bond_breaks {
        let (x, y) = pixel(p);
        let colour = if near_hole {
            RGBColor(255, 160, 0)
        } else {
            RGBColor(220, 0, 0)
        };
        root.draw(&Circle::new((x as i32, y as i32), 2, colour.filled()))?;
    }
    let d_mean = 2.0 * g.radius.iter().sum::<f64>() / g.len() as f64;
    let v_max = g.vel.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
    let outline = RGBColor(40, 40, 40);
    for k in 0..g.len() {
        let (cx, cy) = pixel(g.pos[k]);
        let r = (g.radius[k] / units.h * s).max(1.0);
        root.draw(&Circle::new(
            (cx as i32, cy as i32),
            r as i32,
            outline.stroke_width(1),
        ))?;
    }
    if v_max > 0.0 {
        // The fastest grain's arrow is one mean diameter long.
        let px_per_mps = d_mean / units.h * s / v_max;
        let arrow = WHITE.stroke_width(1);
        for k in 0..g.len() {
            let v = g.vel[k];
            let len = v[0].hypot(v[1]) * px_per_mps;
            if len < 2.0 {
                continue;
            }
            let (x0, y0) = pixel(g.pos[k]);
            let (x1, y1) = (x0 + v[0] * px_per_mps, y0 - v[1] * px_per_mps);
            root.draw(&PathElement::new(
                vec![(x0 as i32, y0 as i32), (x1 as i32, y1 as i32)],
                arrow,
            ))?;
            // Head: two strokes at ±25° from the shaft, a third of its length.
            let (ux, uy) = ((x1 - x0) / len, (y1 - y0) / len);
            let head = (len / 3.0).min(8.0);
            for a in [0.44f64, -0.44] {
                let (c, sn) = (a.cos(), a.sin());
                let (hx, hy) = (ux * c - uy * sn, ux * sn + uy * c);
                root.draw(&PathElement::new(
                    vec![
                        (x1 as i32, y1 as i32),
                        ((x1 - head * hx) as i32, (y1 - head * hy) as i32),
                    ],
                    arrow,
                ))?;
            }
        }
        root.draw(&Text::new(
            format!("grain arrows: one mean diameter = {v_max:.3e} m/s"),
            (margin as i32, 32),
            ("sans-serif", 13).into_font(),
        ))?;
    }
    Ok(())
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

/// One panel of a line plot: a title, axis labels (with units) and named series of (x, y)
/// points.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Lines.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    /// Points drawn as markers (data; the lines are usually fits).
    pub points: Vec<(String, Vec<(f64, f64)>)>,
    /// Logarithmic axes: both coordinates are drawn as log₁₀ (points ≤ 0 are left out) and
    /// the axis labels say so.
    pub log: bool,
}

/// Draws `panels` on a grid of two columns (one for a single panel) and writes the PNG to
/// `path`.
pub fn write_panels_png(path: &Path, title: &str, panels: &[Panel]) -> anyhow::Result<()> {
    register_font();
    let cols = (panels.len() as u32).clamp(1, 2);
    let rows = (panels.len() as u32).div_ceil(cols).max(1);
    let (pw, ph, top) = (520u32, 360u32, 40u32);
    let (img_w, img_h) = (pw * cols, ph * rows + top);
    let mut buf = vec![0u8; (img_w * img_h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (img_w, img_h)).into_drawing_area();
        root.fill(&WHITE)?;
        root.draw(&Text::new(
            title.to_string(),
            (12, 10),
            ("sans-serif", 18).into_font(),
        ))?;
        let body = root.margin(top, 0, 0, 0);
        let areas = body.split_evenly((rows as usize, cols as usize));
        let colours = [BLUE, RED, GREEN, MAGENTA];
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let map = |v: &Vec<(f64, f64)>| -> Vec<(f64, f64)> {
                v.iter()
                    .filter(|p| !panel.log || (p.0 > 0.0 && p.1 > 0.0))
                    .map(|&(x, y)| {
                        if panel.log {
                            (x.log10(), y.log10())
                        } else {
                            (x, y)
                        }
                    })
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect()
            };
            let lines: Vec<(&String, Vec<(f64, f64)>)> =
                panel.series.iter().map(|(n, v)| (n, map(v))).collect();
            let marks: Vec<(&String, Vec<(f64, f64)>)> =
                panel.points.iter().map(|(n, v)| (n, map(v))).collect();
            let points = lines.iter().chain(&marks).flat_map(|s| s.1.iter());
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for &(x, y) in points.filter(|p| p.0.is_finite() && p.1.is_finite()) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
            if x0 > x1 {
                (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
            }
            if x1 <= x0 {
                x1 = x0 + 1.0;
            }
            if y1 <= y0 {
                y1 = y0 + y0.abs().max(1e-30);
            }
            let pad = 0.05 * (y1 - y0);
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 15))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
            let (xd, yd) = if panel.log {
                (
                    format!("log₁₀ {}", panel.x_label),
                    format!("log₁₀ {}", panel.y_label),
                )
            } else {
                (panel.x_label.clone(), panel.y_label.clone())
            };
            chart
                .configure_mesh()
                .x_desc(xd)
                .y_desc(yd)
                .x_label_formatter(&|v| tick_label(*v, x0, x1))
                .y_label_formatter(&|v| tick_label(*v, y0 - pad, y1 + pad))
                .label_style(("sans-serif", 11))
                .draw()?;
            for (k, (name, pts)) in lines.iter().enumerate() {
                let c = colours[k % colours.len()];
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
            }
            for (k, (name, pts)) in marks.iter().enumerate() {
                let c = colours[k % colours.len()];
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?
                    .label(name.as_str())
                    .legend(move |(x, y)| Circle::new((x + 9, y), 4, c.filled()));
            }
            if lines.len() + marks.len() > 1 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 11))
                    .draw()?;
            }
        }
        root.present()?;
    }
    let img = image_rgb(img_w, img_h, buf)?;
    write_atomic(path, |w| Ok(w.write_all(&img)?))
}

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

    /// Issue 21: the law plots labelled every x tick "0.0". Distinct ticks get distinct
    /// labels on axes of every magnitude, zero is "0" or "0.0…" and never negative.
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
