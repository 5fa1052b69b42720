//! Line plots of panels (time series, laws, ensemble curves with their intervals).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{tick_label, write_figure, Figure, FigureFormat};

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
    /// Thin lines under line k in its colour, `replicates[k]`: the single runs whose mean
    /// line k is (each replicate of an ensemble), so that a bimodal ensemble shows as such.
    pub replicates: Vec<Vec<Vec<(f64, f64)>>>,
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

    /// The replicates' lines as drawn, `[k][run]`, in the coordinates of [`Self::drawable`].
    fn drawable_replicates(&self) -> Vec<Vec<Vec<(f64, f64)>>> {
        self.replicates
            .iter()
            .map(|runs| runs.iter().map(|v| self.mapped(v)).collect())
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

/// The axes' ranges (x0, x1, y0, y1) over `points`, with 4 % of each span as padding so
/// that no point sits on the frame.
fn axis_ranges<'a>(points: impl Iterator<Item = &'a (f64, f64)>) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in points {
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
    (x0 - xp, x1 + xp, y0 - yp, y1 + yp)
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
    let replicates = panel.drawable_replicates();
    let (x0, x1, y0, y1) = axis_ranges(
        lines
            .iter()
            .chain(&marks)
            .flat_map(|s| s.1.iter())
            .chain(bands.iter().flatten())
            .chain(replicates.iter().flatten().flatten()),
    );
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
        .caption(&panel.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(84)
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
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, band) in bands.iter().enumerate().filter(|(_, b)| !b.is_empty()) {
        let c = PANEL_COLOURS[k % PANEL_COLOURS.len()];
        chart.draw_series(std::iter::once(Polygon::new(
            band.clone(),
            c.mix(0.18).filled(),
        )))?;
    }
    for (k, runs) in replicates.iter().enumerate() {
        let c = PANEL_COLOURS[k % PANEL_COLOURS.len()];
        for pts in runs.iter().filter(|p| !p.is_empty()) {
            chart.draw_series(LineSeries::new(
                pts.iter().copied(),
                c.mix(0.45).stroke_width(1),
            ))?;
        }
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
    draw_legend(&legend_area, &legend, legend_dashes)
}

/// The legend's lines under a panel: a marker or an 18-pixel sample of each line (with
/// `dashes(entry)` where it has them), then its name.
fn draw_legend<DB: DrawingBackend>(
    legend_area: &DrawingArea<DB, Shift>,
    legend: &[Vec<(&str, RGBColor, bool)>],
    legend_dashes: impl Fn(usize) -> Option<(u32, u32)>,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 14).into_font();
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
