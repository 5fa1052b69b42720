//! Pictures of a scalar field over the lattice (the velocity magnitude, the dissipation
//! density) with axes in mm, a scale bar and a colour bar, solids in grey and the grains
//! outlined with their velocity arrows (the paper's Figs 3 and 11).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use super::{tick_label, write_figure, Figure, FigureFormat};
use crate::dem::Grains;
use crate::lbm::macroscopic::Fields;
use crate::units::Units;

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
        self.draw_scale_bar(root, xr.end, pw, x1 - x0)?;
        self.draw_colour_bar(root, (xr.end, yr.start, yr.end), ph)
    }
}

impl FieldPicture<'_> {
    /// The scale bar, above the field's right end (`right`, px; `pw` px for `width_mm`):
    /// 1, 2 or 5 × 10^k mm, about a sixth of the width.
    fn draw_scale_bar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        right: i32,
        pw: u32,
        width_mm: f64,
    ) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let bar_mm = nice_length(width_mm / 6.0);
        let bar_px = (bar_mm / width_mm * pw as f64).round() as i32;
        let (bx1, by) = (right, FIELD_TOP as i32 - 12);
        root.draw(&Rectangle::new(
            [(bx1 - bar_px, by - 3), (bx1, by + 1)],
            BLACK.filled(),
        ))?;
        root.draw(&Text::new(
            format!("{bar_mm} mm"),
            (bx1 - bar_px, by - 20),
            ("sans-serif", 13).into_font(),
        ))?;
        Ok(())
    }

    /// The colour bar beside the field (`right`, `top`, `bottom`: the field's pixel edges,
    /// `ph` its height in px) with its label and five ticks.
    fn draw_colour_bar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        (right, top, bottom): (i32, i32, i32),
        ph: u32,
    ) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let font = ("sans-serif", 13).into_font();
        let cmap = ViridisRGB;
        let bx = right + 18;
        let bar: Vec<u8> = (0..ph)
            .flat_map(|py| {
                let c = cmap.get_color(1.0 - py as f32 / (ph.max(2) - 1) as f32);
                [c.0, c.1, c.2].repeat(18)
            })
            .collect();
        root.draw(
            &BitMapElement::with_owned_buffer((bx, top), (18, ph), bar)
                .ok_or_else(|| anyhow::anyhow!("bad colour bar raster"))?,
        )?;
        root.draw(&Text::new(
            self.label.to_string(),
            (bx - 4, top - 18),
            font.clone(),
        ))?;
        if self.vmax <= 0.0 {
            root.draw(&Text::new(
                "0 everywhere".to_string(),
                (bx + 24, bottom - 8),
                font,
            ))?;
            return Ok(());
        }
        for k in 0..=4 {
            let frac = k as f64 / 4.0;
            let py = top + ((1.0 - frac) * (ph as f64 - 1.0)) as i32;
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
