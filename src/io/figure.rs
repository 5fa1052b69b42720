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
use plotters::style::colors::colormaps::ViridisRGB;
use serde::{Deserialize, Serialize};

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

/// Pixels per lattice node: up to 4, at most ~1000 px across.
fn scale(nx: usize, ny: usize) -> f64 {
    let s = (1000.0 / nx as f64).min(700.0 / ny as f64);
    s.min(4.0)
}

/// Grains to draw over the field: outlines at their radius and velocity arrows, the
/// fastest grain's arrow one mean diameter long (the scale is printed).
pub struct GrainOverlay<'a> {
    pub grains: &'a Grains,
    /// r_h/r: the fluid sees a grain as the nodes inside r_h (the grey disk), the outline
    /// is its radius r (the legend says so).
    pub hydrodynamic_radius_ratio: f64,
    /// The bonds broken so far: contact point (m) and whether near the hole; drawn as dots,
    /// orange near the hole, red in the bulk (docs/outputs.md, "Where bonds break").
    pub bond_breaks: &'a [([f64; 2], bool)],
}

/// Where the lattice sits and what the picture is called.
pub struct FieldFrame<'a> {
    pub units: &'a Units,
    /// SI position of lattice node (0, 0), m.
    pub first_node_m: [f64; 2],
    pub title: &'a str,
    pub format: FigureFormat,
}

/// The fields a picture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureField {
    /// |u| (m/s) on a linear colour scale from 0 to its maximum.
    Speed,
    /// The viscous dissipation density (W/m³, `Fields::dissipation`) on a logarithmic
    /// colour scale over four decades below its maximum (the paper's Fig 11).
    Dissipation,
}

/// Draws `field` with a colour bar, and the grains if given, and writes it to `path`
/// (extension set by the format); returns the path written.
pub fn write_field_picture(
    path: &Path,
    field: PictureField,
    fields: &Fields,
    frame: &FieldFrame<'_>,
    grains: Option<GrainOverlay<'_>>,
) -> anyhow::Result<PathBuf> {
    let u = frame.units;
    let (values, label, log_decades): (Vec<f64>, _, _) = match field {
        PictureField::Speed => (
            fields
                .ux
                .iter()
                .zip(&fields.uy)
                .map(|(a, b)| u.velocity_to_si(a.hypot(*b)))
                .collect(),
            "|u| (m/s)",
            None,
        ),
        PictureField::Dissipation => (
            fields
                .dissipation
                .iter()
                .map(|d| u.power_density_to_si(*d))
                .collect(),
            "dissipation (W/m³)",
            Some(4.0),
        ),
    };
    let picture = FieldPicture::new(fields, &values, label, log_decades, frame, grains);
    write_figure(path, frame.format, &picture)
}

/// A scalar field to draw: one value per interior node (SI), its label, and the colour
/// scale (linear from 0 to the maximum, or logarithmic over `log_decades` decades below
/// the maximum).
struct FieldPicture<'a> {
    fields: &'a Fields,
    values: &'a [f64],
    label: &'a str,
    log_decades: Option<f64>,
    frame: &'a FieldFrame<'a>,
    grains: Option<GrainOverlay<'a>>,
    /// The largest value over the fluid nodes.
    vmax: f64,
    /// The field's size in pixels.
    w: u32,
    h: u32,
}

/// The picture's layout in pixels: the band above the field (title, arrow scale, legend),
/// the axis label areas left and below, and the colour bar's column on the right.
const FIELD_TOP: u32 = 86;
const FIELD_LEFT: u32 = 66;
const FIELD_BOTTOM: u32 = 44;
const FIELD_RIGHT: u32 = 150;

impl<'a> FieldPicture<'a> {
    fn new(
        fields: &'a Fields,
        values: &'a [f64],
        label: &'a str,
        log_decades: Option<f64>,
        frame: &'a FieldFrame<'a>,
        grains: Option<GrainOverlay<'a>>,
    ) -> Self {
        let vmax = values
            .iter()
            .zip(&fields.fluid)
            .filter(|(_, f)| **f)
            .map(|(v, _)| *v)
            .fold(0.0, f64::max);
        let s = scale(fields.nx, fields.ny);
        FieldPicture {
            fields,
            values,
            label,
            log_decades,
            frame,
            grains,
            vmax,
            w: ((fields.nx as f64 * s).round() as u32).max(1),
            h: ((fields.ny as f64 * s).round() as u32).max(1),
        }
    }

    /// Position on the colour scale, in [0, 1].
    fn level(&self, v: f64) -> f32 {
        if self.vmax <= 0.0 {
            return 0.0;
        }
        let l = match self.log_decades {
            None => v / self.vmax,
            Some(dec) if v > 0.0 => 1.0 + (v / self.vmax).log10() / dec,
            Some(_) => 0.0,
        };
        (l as f32).clamp(0.0, 1.0)
    }

    /// The value at position `frac` of the colour scale.
    fn value_at(&self, frac: f64) -> f64 {
        match self.log_decades {
            None => frac * self.vmax,
            Some(dec) => self.vmax * 10f64.powf((frac - 1.0) * dec),
        }
    }

    /// The field as RGB pixels, `w` × `h`, image rows going down (y goes up); solids grey.
    fn raster(&self, w: u32, h: u32) -> Vec<u8> {
        let f = self.fields;
        let (sx, sy) = (w as f64 / f.nx as f64, h as f64 / f.ny as f64);
        let cmap = ViridisRGB;
        let mut buf = Vec::with_capacity((w * h * 3) as usize);
        for py in 0..h {
            let y = (((h - 1 - py) as f64 + 0.5) / sy) as usize;
            for px in 0..w {
                let x = ((px as f64 + 0.5) / sx) as usize;
                let k = y.min(f.ny - 1) * f.nx + x.min(f.nx - 1);
                let c = if f.fluid[k] {
                    cmap.get_color(self.level(self.values[k]))
                } else {
                    RGBColor(150, 150, 150)
                };
                buf.extend_from_slice(&[c.0, c.1, c.2]);
            }
        }
        buf
    }

    /// The x and y ranges of the picture, mm: the lattice's cells, node (0, 0) at the
    /// centre of the first one.
    fn extent_mm(&self) -> ([f64; 2], [f64; 2]) {
        let (h, o) = (self.frame.units.h, self.frame.first_node_m);
        let x0 = o[0] - 0.5 * h;
        let y0 = o[1] - 0.5 * h;
        (
            [x0 * 1e3, (x0 + self.fields.nx as f64 * h) * 1e3],
            [y0 * 1e3, (y0 + self.fields.ny as f64 * h) * 1e3],
        )
    }
}

impl Figure for FieldPicture<'_> {
    fn size(&self) -> (u32, u32) {
        (
            FIELD_LEFT + self.w + FIELD_RIGHT,
            FIELD_TOP + self.h + FIELD_BOTTOM,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let font = ("sans-serif", 13).into_font();
        root.draw(&Text::new(
            self.frame.title.to_string(),
            (12, 8),
            ("sans-serif", 18).into_font(),
        ))?;
        let ([x0, x1], [y0, y1]) = self.extent_mm();
        let area = root.margin(FIELD_TOP, 0, 0, FIELD_RIGHT);
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(FIELD_BOTTOM)
            .y_label_area_size(FIELD_LEFT)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (mm)")
            .y_desc("y (mm)")
            .x_label_formatter(&|v| tick_label(*v, x0, x1))
            .y_label_formatter(&|v| tick_label(*v, y0, y1))
            .label_style(("sans-serif", 12))
            .draw()?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let (pw, ph) = (
            (xr.end - xr.start).max(1) as u32,
            (yr.end - yr.start).max(1) as u32,
        );
        let origin = (xr.start, yr.start);
        root.draw(
            &BitMapElement::with_owned_buffer(origin, (pw, ph), self.raster(pw, ph))
                .ok_or_else(|| anyhow::anyhow!("bad field raster"))?,
        )?;
        // Pixels per lattice spacing as drawn (the chart may round the field's size).
        let s = pw as f64 / self.fields.nx as f64;
        if let Some(overlay) = &self.grains {
            draw_grains(
                root,
                overlay,
                self.frame,
                s,
                (origin.0, origin.1 + ph as i32),
            )?;
            draw_circle_legend(root, overlay, (12, 58))?;
        } else if self.fields.fluid.iter().any(|f| !f) {
            root.draw(&Circle::new((18, 64), 6, RGBColor(150, 150, 150).filled()))?;
            root.draw(&Text::new(
                "grey: solid nodes (obstacles)".to_string(),
                (30, 58),
                ("sans-serif", 12).into_font(),
            ))?;
        }
        // Scale bar, above the field's right end: 1, 2 or 5 × 10^k mm, about a sixth of
        // the width.
        let width_mm = x1 - x0;
        let bar_mm = nice_length(width_mm / 6.0);
        let bar_px = (bar_mm / width_mm * pw as f64).round() as i32;
        let (bx1, by) = (xr.end, FIELD_TOP as i32 - 12);
        root.draw(&Rectangle::new(
            [(bx1 - bar_px, by - 3), (bx1, by + 1)],
            BLACK.filled(),
        ))?;
        root.draw(&Text::new(
            format!("{bar_mm} mm"),
            (bx1 - bar_px, by - 20),
            font.clone(),
        ))?;
        // Colour bar, beside the field.
        let cmap = ViridisRGB;
        let bx = xr.end + 18;
        let bar: Vec<u8> = (0..ph)
            .flat_map(|py| {
                let c = cmap.get_color(1.0 - py as f32 / (ph.max(2) - 1) as f32);
                [c.0, c.1, c.2].repeat(18)
            })
            .collect();
        root.draw(
            &BitMapElement::with_owned_buffer((bx, yr.start), (18, ph), bar)
                .ok_or_else(|| anyhow::anyhow!("bad colour bar raster"))?,
        )?;
        root.draw(&Text::new(
            self.label.to_string(),
            (bx - 4, yr.start - 18),
            font.clone(),
        ))?;
        if self.vmax <= 0.0 {
            root.draw(&Text::new(
                "0 everywhere".to_string(),
                (bx + 24, yr.end - 8),
                font,
            ))?;
            return Ok(());
        }
        for k in 0..=4 {
            let frac = k as f64 / 4.0;
            let py = yr.start + ((1.0 - frac) * (ph as f64 - 1.0)) as i32;
            let v = self.value_at(frac);
            let text = match self.log_decades {
                None => tick_label(v, 0.0, self.vmax),
                Some(_) => format!("{v:.2e}"),
            };
            root.draw(&Text::new(text, (bx + 24, py - 6), font.clone()))?;
        }
        Ok(())
    }
}

/// The nearest of 1, 2, 5 × 10^k to `x` from below (x > 0).
fn nice_length(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|v| *v <= x)
        .unwrap_or(p)
}

/// The legend of the two circles (and of the bond-break dots, when there are any) at
/// `at`, in one line.
fn draw_circle_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    overlay: &GrainOverlay<'_>,
    at: (i32, i32),
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 12).into_font();
    let (mut x, y) = at;
    let mut item = |root: &DrawingArea<DB, Shift>,
                    text: String,
                    swatch: &dyn Fn(i32, i32) -> anyhow::Result<()>|
     -> anyhow::Result<()> {
        swatch(x + 6, y + 6)?;
        root.draw(&Text::new(text.clone(), (x + 18, y), font.clone()))?;
        x += 18 + (text.chars().count() as i32) * 11 / 2 + 20;
        Ok(())
    };
    let grey = RGBColor(150, 150, 150);
    item(
        root,
        format!(
            "grey: solid nodes (a grain's disk of r_h = {} r, walls)",
            tick_label(overlay.hydrodynamic_radius_ratio, 0.0, 1.0)
        ),
        &|cx, cy| Ok(root.draw(&Circle::new((cx, cy), 6, grey.filled()))?),
    )?;
    item(root, "outline: grain radius r".into(), &|cx, cy| {
        Ok(root.draw(&Circle::new(
            (cx, cy),
            6,
            RGBColor(40, 40, 40).stroke_width(1),
        ))?)
    })?;
    if !overlay.bond_breaks.is_empty() {
        item(root, "broken bond near the hole".into(), &|cx, cy| {
            Ok(root.draw(&Circle::new((cx, cy), 3, RGBColor(255, 160, 0).filled()))?)
        })?;
        item(root, "in the bulk".into(), &|cx, cy| {
            Ok(root.draw(&Circle::new((cx, cy), 3, RGBColor(220, 0, 0).filled()))?)
        })?;
    }
    Ok(())
}

/// Outlines and velocity arrows of the grains; `s` pixels per lattice spacing,
/// `bottom_left` the pixel of the field's lower-left corner.
fn draw_grains<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    overlay: &GrainOverlay<'_>,
    frame: &FieldFrame<'_>,
    s: f64,
    bottom_left: (i32, i32),
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let g = overlay.grains;
    if g.is_empty() {
        return Ok(());
    }
    let (h, o) = (frame.units.h, frame.first_node_m);
    let pixel = |p: [f64; 2]| {
        let x = (p[0] - o[0]) / h + 0.5;
        let y = (p[1] - o[1]) / h + 0.5;
        (bottom_left.0 as f64 + x * s, bottom_left.1 as f64 - y * s)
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
        let r = (g.radius[k] / h * s).max(1.0);
        root.draw(&Circle::new(
            (cx as i32, cy as i32),
            r as i32,
            outline.stroke_width(1),
        ))?;
    }
    if v_max > 0.0 {
        // The fastest grain's arrow is one mean diameter long.
        let px_per_mps = d_mean / h * s / v_max;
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
            format!(
                "white arrows: grain velocity, one mean diameter = {} m/s",
                format_args!("{v_max:.3e}")
            ),
            (12, 34),
            ("sans-serif", 13).into_font(),
        ))?;
    }
    Ok(())
}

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
    /// Shaded bands under the lines, `bands[k]` under line k in its colour: (x, low, high)
    /// (a confidence interval about a mean). Where a panel has bands, its lines are told
    /// apart by their dashes too, so that coinciding lines stay visible.
    pub bands: Vec<Vec<(f64, f64, f64)>>,
    /// Logarithmic axes: both coordinates are drawn as log₁₀ (points ≤ 0 are left out) and
    /// the axis labels say so.
    pub log: bool,
}

const PANEL_COLOURS: [RGBColor; 4] = [BLUE, RED, GREEN, MAGENTA];
type Named<'a> = Vec<(&'a String, Vec<(f64, f64)>)>;

/// The dashes of line k in a panel with bands, (dash, gap) in pixels; None: solid.
fn dashes(k: usize) -> Option<(u32, u32)> {
    [
        None,
        Some((10, 5)),
        Some((3, 4)),
        Some((14, 4)),
        Some((6, 3)),
    ][k % 5]
}

impl Panel {
    /// The lines and the point series as drawn: on log axes as log₁₀ of the positive
    /// points; non-finite points left out.
    fn drawable(&self) -> (Named<'_>, Named<'_>) {
        (
            self.series
                .iter()
                .map(|(n, v)| (n, self.mapped(v)))
                .collect(),
            self.points
                .iter()
                .map(|(n, v)| (n, self.mapped(v)))
                .collect(),
        )
    }

    /// Points as drawn: on log axes log₁₀ of the positive ones; non-finite ones left out.
    fn mapped(&self, v: &[(f64, f64)]) -> Vec<(f64, f64)> {
        v.iter()
            .filter(|p| !self.log || (p.0 > 0.0 && p.1 > 0.0))
            .map(|&(x, y)| {
                if self.log {
                    (x.log10(), y.log10())
                } else {
                    (x, y)
                }
            })
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect()
    }

    /// The bands as drawn, each as the outline of its polygon (the upper edge forward, the
    /// lower edge back), in the coordinates of [`Self::drawable`].
    fn drawable_bands(&self) -> Vec<Vec<(f64, f64)>> {
        self.bands
            .iter()
            .map(|b| {
                let edge = |pick: fn(&(f64, f64, f64)) -> f64| -> Vec<(f64, f64)> {
                    let pts: Vec<(f64, f64)> = b.iter().map(|p| (p.0, pick(p))).collect();
                    self.mapped(&pts)
                };
                let (hi, lo) = (edge(|p| p.2), edge(|p| p.1));
                // Both edges must keep the same x (a point left out on log axes drops both).
                if hi.len() != lo.len() {
                    return Vec::new();
                }
                hi.into_iter().chain(lo.into_iter().rev()).collect()
            })
            .collect()
    }

    /// Whether the panel has anything to draw.
    fn is_empty(&self) -> bool {
        let (lines, marks) = self.drawable();
        lines.iter().chain(&marks).all(|s| s.1.is_empty())
            && self.drawable_bands().iter().all(Vec::is_empty)
    }
}

/// Pixel height of one line of a legend, and the approximate width of a character.
const LEGEND_LINE: u32 = 18;
const LEGEND_CHAR: u32 = 7;

/// Draws `panels` on a grid of two columns (one for a single panel) and writes the figure
/// to `path` (extension set by `format`); returns the path written. Panels without a point
/// are left out; when none has one, the figure says that there is nothing to plot.
pub fn write_panels(
    path: &Path,
    format: FigureFormat,
    title: &str,
    panels: &[Panel],
) -> anyhow::Result<PathBuf> {
    let panels: Vec<&Panel> = panels.iter().filter(|p| !p.is_empty()).collect();
    write_figure(path, format, &Panels { title, panels })
}

struct Panels<'a> {
    title: &'a str,
    panels: Vec<&'a Panel>,
}

const PANEL_W: u32 = 520;
const PANEL_H: u32 = 360;
const PANELS_TOP: u32 = 40;

impl Panels<'_> {
    fn grid(&self) -> (u32, u32) {
        let cols = (self.panels.len() as u32).clamp(1, 2);
        (cols, (self.panels.len() as u32).div_ceil(cols).max(1))
    }
}

impl Figure for Panels<'_> {
    fn size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        (PANEL_W * cols, PANEL_H * rows + PANELS_TOP)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.draw(&Text::new(
            self.title.to_string(),
            (12, 10),
            ("sans-serif", 18).into_font(),
        ))?;
        if self.panels.is_empty() {
            root.draw(&Text::new(
                "nothing to plot: no panel has a point (the report says why)".to_string(),
                (40, (PANELS_TOP + PANEL_H / 2) as i32),
                ("sans-serif", 15).into_font(),
            ))?;
            return Ok(());
        }
        let (cols, rows) = self.grid();
        let body = root.margin(PANELS_TOP, 0, 0, 0);
        let areas = body.split_evenly((rows as usize, cols as usize));
        for (panel, area) in self.panels.iter().copied().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        Ok(())
    }
}

/// The legend's entries, (name, colour, whether a marker), laid out in lines of at most
/// `width` pixels; returns the lines.
fn legend_lines<'a>(
    entries: &[(&'a str, RGBColor, bool)],
    width: u32,
) -> Vec<Vec<(&'a str, RGBColor, bool)>> {
    let mut lines: Vec<Vec<(&str, RGBColor, bool)>> = vec![Vec::new()];
    let mut used = 0;
    for &e in entries {
        let w = 30 + LEGEND_CHAR * e.0.chars().count() as u32;
        if used > 0 && used + w > width {
            lines.push(Vec::new());
            used = 0;
        }
        used += w;
        lines.last_mut().expect("one line at least").push(e);
    }
    lines
}

/// One panel: the chart, and below it, outside the data, the legend when there are
/// several series. Both axes get 4 % of their span as padding so that no point sits on
/// the frame.
fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let (lines, marks) = panel.drawable();
    let bands = panel.drawable_bands();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in lines
        .iter()
        .chain(&marks)
        .flat_map(|s| s.1.iter())
        .chain(bands.iter().flatten())
    {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    // A degenerate axis (every value equal) is centred on its value; all zero (nothing
    // eroded, no bond broken: quantities ≥ 0) spans [0, 1].
    let widen = |lo: f64, hi: f64| {
        if hi > lo {
            (lo, hi)
        } else if lo == 0.0 {
            (0.0, 1.0)
        } else {
            (lo - 0.1 * lo.abs(), hi + 0.1 * hi.abs())
        }
    };
    let (x0, x1) = widen(x0, x1);
    let (y0, y1) = widen(y0, y1);
    let (xp, yp) = (0.04 * (x1 - x0), 0.04 * (y1 - y0));
    let (x0, x1, y0, y1) = (x0 - xp, x1 + xp, y0 - yp, y1 + yp);
    let mut entries: Vec<(&str, RGBColor, bool)> = Vec::new();
    for (k, (name, _)) in lines.iter().enumerate() {
        entries.push((name.as_str(), PANEL_COLOURS[k % PANEL_COLOURS.len()], false));
    }
    // Line k's legend sample carries its dashes where the panel has bands (the entries
    // list the lines first).
    let n_lines = lines.len();
    let legend_dashes =
        |entry: usize| dashes(entry).filter(|_| entry < n_lines && !panel.bands.is_empty());
    for (k, (name, _)) in marks.iter().enumerate() {
        entries.push((name.as_str(), PANEL_COLOURS[k % PANEL_COLOURS.len()], true));
    }
    let (aw, _) = area.dim_in_pixel();
    let legend = if entries.len() > 1 {
        legend_lines(&entries, aw.saturating_sub(80))
    } else {
        Vec::new()
    };
    let legend_h = LEGEND_LINE * legend.len() as u32;
    let (chart_area, legend_area) = area.split_vertically(area.dim_in_pixel().1 - legend_h);
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(&panel.title, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let (xd, yd) = if panel.log {
        (
            format!("log₁₀ {}", panel.x_label),
            format!("log₁₀ {}", panel.y_label),
        )
    } else {
        (panel.x_label.clone(), panel.y_label.clone())
    };
    // Six x labels: scientific labels of a narrow range need the room.
    chart
        .configure_mesh()
        .x_labels(6)
        .x_desc(xd)
        .y_desc(yd)
        .x_label_formatter(&|v| tick_label(*v, x0, x1))
        .y_label_formatter(&|v| tick_label(*v, y0, y1))
        .label_style(("sans-serif", 11))
        .draw()?;
    for (k, band) in bands.iter().enumerate().filter(|(_, b)| !b.is_empty()) {
        let c = PANEL_COLOURS[k % PANEL_COLOURS.len()];
        chart.draw_series(std::iter::once(Polygon::new(
            band.clone(),
            c.mix(0.18).filled(),
        )))?;
    }
    let dashed = !bands.is_empty();
    for (k, (_, pts)) in lines.iter().enumerate() {
        let c = PANEL_COLOURS[k % PANEL_COLOURS.len()];
        match dashes(k).filter(|_| dashed) {
            Some((dash, gap)) => {
                chart.draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    dash,
                    gap,
                    c.stroke_width(2),
                ))?;
            }
            None => {
                chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
            }
        }
    }
    for (k, (_, pts)) in marks.iter().enumerate() {
        let c = PANEL_COLOURS[k % PANEL_COLOURS.len()];
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
    }
    let font = ("sans-serif", 11).into_font();
    let mut entry = 0;
    for (row, line) in legend.iter().enumerate() {
        let y = (row as u32 * LEGEND_LINE) as i32 + 4;
        let mut x = 80;
        for &(name, c, marker) in line {
            if marker {
                legend_area.draw(&Circle::new((x + 9, y + 6), 4, c.filled()))?;
            } else {
                // An 18-pixel sample of the line, cut into its dashes.
                let (dash, gap) = legend_dashes(entry).unwrap_or((18, 0));
                let mut from = 0;
                while from < 18 {
                    let to = (from + dash as i32).min(18);
                    legend_area.draw(&PathElement::new(
                        vec![(x + from, y + 6), (x + to, y + 6)],
                        c.stroke_width(2),
                    ))?;
                    from = to + gap as i32;
                }
            }
            entry += 1;
            legend_area.draw(&Text::new(name.to_string(), (x + 24, y), font.clone()))?;
            x += 30 + (LEGEND_CHAR * name.chars().count() as u32) as i32;
        }
    }
    Ok(())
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
