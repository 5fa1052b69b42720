//! The campaign's report over its runs (`erosim analyze`, `erosim campaign`): `runs.csv`,
//! `ensembles.csv`, `laws.json` and `laws.md`, and the figures of the laws fitted across
//! runs ([`super::runs`]).

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::fit::{LinearThresholdFit, PowerLawFit};
use super::runs::{CohesionLaws, Laws, RunRow};
use crate::io::atomic::write_string_atomic;
use crate::io::figure::{write_panels, FigureFormat, Panel};

/// A column of the table over runs: name, unit, and the cell of a row.
type TableColumn = (&'static str, &'static str, fn(&RunRow) -> String);

fn sci(v: f64) -> String {
    format!("{v:.6e}")
}

/// The columns of `runs.csv` and `runs.md`, each bound to its cell.
#[rustfmt::skip]
const TABLE: &[TableColumn] = &[
    ("run", "-", |r| r.run.clone()),
    ("outcome", "-", |r| r.outcome.clone()),
    ("cohesion_n_over_d_n_m", "N/m", |r| sci(r.cohesion_n_over_d_n_m)),
    ("pressure_drop_pa", "Pa", |r| sci(r.pressure_drop_pa)),
    ("eroded", "-", |r| r.eroded.to_string()),
    ("eroded_fraction", "-", |r| sci(r.eroded_fraction)),
    ("window_start_s", "s", |r| sci(r.window_start_s)),
    ("window_end_s", "s", |r| sci(r.window_end_s)),
    ("removals", "-", |r| r.removals.to_string()),
    ("valid_shear_fraction", "-", |r| sci(r.valid_shear_fraction)),
    ("erosion_rate_kg_m_s", "kg/(m·s)", |r| sci(r.erosion_rate_kg_m_s)),
    ("erosion_rate_err_kg_m_s", "kg/(m·s)", |r| sci(r.erosion_rate_err_kg_m_s)),
    ("erosion_rate_per_area_kg_m2_s", "kg/(m²·s)", |r| sci(r.erosion_rate_per_area_kg_m2_s)),
    ("erosion_rate_per_area_err_kg_m2_s", "kg/(m²·s)", |r| sci(r.erosion_rate_per_area_err_kg_m2_s)),
    ("shear_stress_lower_pa", "Pa", |r| sci(r.shear_stress_lower_pa)),
    ("shear_stress_upper_pa", "Pa", |r| sci(r.shear_stress_upper_pa)),
    ("shear_stress_pa", "Pa", |r| sci(r.shear_stress_pa)),
    ("shear_stress_err_pa", "Pa", |r| sci(r.shear_stress_err_pa)),
    ("flow_power_w_m", "W/m", |r| sci(r.flow_power_w_m)),
    ("boundary_dissipation_w_m", "W/m", |r| sci(r.boundary_dissipation_w_m)),
    ("fluid_to_solid_power_w_m", "W/m", |r| sci(r.fluid_to_solid_power_w_m)),
    ("fluid_to_solid_over_flow_power", "-", |r| sci(r.fluid_to_solid_over_flow_power)),
    ("energy_balance_error", "-", |r| sci(r.energy_balance_error)),
];

fn cells(r: &RunRow) -> Vec<String> {
    TABLE.iter().map(|(_, _, cell)| cell(r)).collect()
}

/// Writes `runs.csv` and `runs.md` (the table), `laws.json` and `laws.md` (the fits) and the
/// plots into `out`; returns the files written.
pub fn write_report(
    rows: &[RunRow],
    laws: &Laws,
    out: &Path,
    format: FigureFormat,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut files = Vec::new();
    let mut csv = TABLE.iter().map(|c| c.0).collect::<Vec<_>>().join(",");
    csv.push('\n');
    let mut md = format!(
        "| {} |\n|{}\n",
        TABLE
            .iter()
            .map(|(n, u, _)| format!("{n} ({u})"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(TABLE.len())
    );
    for r in rows {
        let c = cells(r);
        csv.push_str(&c.join(","));
        csv.push('\n');
        md.push_str(&format!("| {} |\n", c.join(" | ")));
    }
    for (name, text) in [("runs.csv", csv), ("runs.md", md)] {
        write_string_atomic(&out.join(name), &text)?;
        files.push(out.join(name));
    }
    let ensembles = super::ensemble::ensembles(rows);
    let mut pairs =
        String::from("run,time_s,shear_stress_pa,erosion_rate_per_area_kg_m2_s,removals\n");
    for r in rows.iter().filter(|r| r.fittable()) {
        for p in &r.pairs {
            pairs.push_str(&format!(
                "{},{:e},{:e},{:e},{}\n",
                r.run, p.time_s, p.shear_stress_pa, p.erosion_rate_per_area_kg_m2_s, p.removals
            ));
        }
    }
    for (name, text) in [
        ("laws.json", serde_json::to_string_pretty(laws)?),
        ("laws.md", laws_markdown(laws, &ensembles)),
        ("ensembles.csv", super::ensemble::ensembles_csv(&ensembles)),
        ("shear_rate_pairs.csv", pairs),
    ] {
        write_string_atomic(&out.join(name), &text)?;
        files.push(out.join(name));
    }
    for (name, panels) in plots(rows, laws) {
        let path = out.join(name);
        files.push(write_panels(
            &path,
            format,
            name.trim_end_matches(".png"),
            &panels,
        )?);
    }
    Ok(files)
}

/// Why the laws of one cohesion that could not be fitted are missing: what each fit needs
/// and what the cohesion has (the table's cells and `analyze`'s report say it).
pub fn missing_law_reasons(c: &CohesionLaws) -> Vec<String> {
    let mut out = Vec::new();
    if c.shear_law.is_none() {
        out.push(format!(
            "shear-stress law: needs ≥ 2 eroding runs with a valid τ_s at distinct τ_s; C/d = {} has {} eroding of {} finished runs",
            c.cohesion_n_over_d_n_m, c.eroding_runs, c.runs
        ));
    }
    for (name, fit) in [
        ("flow-power law", &c.flow_power_law),
        ("boundary-dissipation law", &c.boundary_dissipation_law),
    ] {
        if fit.is_none() {
            out.push(format!(
                "{name}: needs ≥ 4 finished runs, ≥ 3 of them eroding; C/d = {} has {} finished, {} eroding",
                c.cohesion_n_over_d_n_m, c.runs, c.eroding_runs
            ));
        }
    }
    out
}

fn laws_markdown(laws: &Laws, ensembles: &[super::ensemble::Ensemble]) -> String {
    let mut s = String::from("# Erosion laws\n\nPer cohesion C/d (N/m). Shear-stress law ε̇ = k_d (τ_s − τ_c) over the eroding runs (ε̇ in kg/(m²·s), τ in Pa); runs that did not erode bound τ_c from below. Power laws ṁ = a (P − P*)^α (ṁ in kg/(m·s), P in W/m). ± one standard error.\n\n| C/d | runs | eroding | k_d | τ_c | τ_c > | R² | P_F* | α_F | R² | P_V^FB* | α_V | R² |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let pm = |v: f64, e: f64| format!("{v:.3e} ± {e:.1e}");
    for c in &laws.per_cohesion {
        // A fit outside its physical range is flagged, not printed as a law.
        let not_a_law = |flags: &[String]| format!("not a law ({})", flags.join(", "));
        let (kd, tc, r2) = match &c.shear_law {
            None => (
                format!("– (needs ≥ 2 eroding runs, has {})", c.eroding_runs),
                "–".into(),
                "–".into(),
            ),
            Some(f) if !f.is_law() => ("–".into(), not_a_law(&f.flags), format!("{:.3}", f.r2)),
            Some(f) => (
                pm(f.slope, f.slope_err),
                pm(f.threshold, f.threshold_err),
                format!("{:.3}", f.r2),
            ),
        };
        let power = |f: &Option<PowerLawFit>| match f {
            None => (
                format!(
                    "– (needs ≥ 4 runs, ≥ 3 eroding; has {}, {})",
                    c.runs, c.eroding_runs
                ),
                "–".into(),
                "–".into(),
            ),
            Some(f) if !f.is_law() => (not_a_law(&f.flags), "–".into(), format!("{:.3}", f.r2)),
            Some(f) => (
                pm(f.threshold, f.threshold_err),
                format!("{:.3} ± {:.2}", f.exponent, f.exponent_err),
                format!("{:.3}", f.r2),
            ),
        };
        let (pf, af, rf) = power(&c.flow_power_law);
        let (pv, av, rv) = power(&c.boundary_dissipation_law);
        s.push_str(&format!(
            "| {:.4} | {} | {} | {kd} | {tc} | {} | {r2} | {pf} | {af} | {rf} | {pv} | {av} | {rv} |\n",
            c.cohesion_n_over_d_n_m,
            c.runs,
            c.eroding_runs,
            c.critical_stress_lower_bound_pa
                .map_or("–".into(), |b| format!("{b:.3e}")),
        ));
    }
    // With replicates, the shear-stress law again on each point's means (as the
    // reproduction report fits it): the replicates' scatter averages out before the fit.
    let mut means = String::new();
    for c in &laws.per_cohesion {
        let points: Vec<_> = ensembles
            .iter()
            .filter(|e| {
                super::ensemble::same_value(e.cohesion_n_over_d_n_m, c.cohesion_n_over_d_n_m)
            })
            .cloned()
            .collect();
        if points.iter().all(|e| e.runs < 2) {
            continue;
        }
        let (fit, bound) = super::ensemble::law_on_means(&points);
        let law = match &fit {
            Some(f) if f.is_law() => format!(
                "{} | {} | {:.3} | {}",
                pm(f.slope, f.slope_err),
                pm(f.threshold, f.threshold_err),
                f.r2,
                f.n
            ),
            Some(f) => format!(
                "– | not a law ({}) | {:.3} | {}",
                f.flags.join(", "),
                f.r2,
                f.n
            ),
            None => "– | – (fewer than two eroding points) | – | –".into(),
        };
        means.push_str(&format!(
            "| {:.4} | {law} | {} |\n",
            c.cohesion_n_over_d_n_m,
            bound.map_or("–".into(), |b| format!("{b:.3e}"))
        ));
    }
    if !means.is_empty() {
        s.push_str("\nOn the replicate means (τ_s and ε̇ of each ΔP's replicates, `ensembles.csv`; a point none of whose replicates eroded bounds τ_c):\n\n| C/d | k_d | τ_c | R² | points | τ_c > |\n|---|---|---|---|---|---|\n");
        s.push_str(&means);
    }
    s
}

/// The paper's Figs 4/6 (ε̇ against τ_s with the fitted lines), 7 (τ_c and k_d against C)
/// and 14–15 (ṁ against P_F and P_V^FB, linear and log axes).
fn plots(rows: &[RunRow], laws: &Laws) -> Vec<(&'static str, Vec<Panel>)> {
    let [a, b] = power_panels(rows, laws);
    let mut logs = [a.clone(), b.clone()];
    for p in &mut logs {
        p.log = true;
        p.title.push_str(", log");
    }
    let [c, d] = logs;
    vec![
        ("erosion_law_shear.png", vec![shear_panel(rows, laws)]),
        ("erosion_law_cohesion.png", cohesion_panels(laws)),
        ("erosion_law_power.png", vec![a, b, c, d]),
    ]
}

/// The legend of a cohesion's points.
fn cohesion_label(c: f64) -> String {
    format!("C/d = {c:.3} N/m")
}

/// The runs at cohesion `c`.
fn runs_at(rows: &[RunRow], c: f64) -> Vec<&RunRow> {
    rows.iter()
        .filter(|r| (r.cohesion_n_over_d_n_m - c).abs() <= 1e-9 * c.abs().max(1e-300))
        .collect()
}

/// `f` sampled at 51 points over [x0, x1].
fn fit_line(x0: f64, x1: f64, f: &dyn Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=50)
        .map(|k| {
            let x = x0 + (x1 - x0) * k as f64 / 50.0;
            (x, f(x))
        })
        .collect()
}

/// ε̇ against τ_s per cohesion, with the fitted linear laws (the paper's Figs 4, 6).
fn shear_panel(rows: &[RunRow], laws: &Laws) -> Panel {
    let mut shear = Panel {
        title: "erosion rate vs shear stress (Figs 4, 6)".into(),
        x_label: "τ_s (Pa)".into(),
        y_label: "ε̇ (kg/(m²·s))".into(),
        ..Default::default()
    };
    for c in &laws.per_cohesion {
        let g = runs_at(rows, c.cohesion_n_over_d_n_m);
        shear.points.push((
            cohesion_label(c.cohesion_n_over_d_n_m),
            g.iter()
                .map(|r| {
                    let rate = if r.eroded {
                        r.erosion_rate_per_area_kg_m2_s
                    } else {
                        0.0
                    };
                    (r.shear_stress_pa, rate)
                })
                .collect(),
        ));
        let xmax = g.iter().map(|r| r.shear_stress_pa).fold(0.0, f64::max);
        if let Some(f) = c.shear_law.as_ref().filter(|f| f.is_law()) {
            shear.series.push((
                format!("fit {}", cohesion_label(c.cohesion_n_over_d_n_m)),
                fit_line(f.threshold, xmax.max(f.threshold), &|x| {
                    f.slope * (x - f.threshold)
                }),
            ));
        }
    }
    shear
}

/// A figure of a run, read off its row.
type RunFigure = fn(&RunRow) -> f64;

/// ṁ against P_F and against P_V^FB per cohesion, with the fitted power laws (the paper's
/// Figs 14, 15).
fn power_panels(rows: &[RunRow], laws: &Laws) -> [Panel; 2] {
    let mut panels = [
        ("ṁ vs P_F (Fig 14)", "P_F (W/m)"),
        ("ṁ vs P_V^FB (Fig 15)", "P_V^FB (W/m)"),
    ]
    .map(|(t, x)| Panel {
        title: t.into(),
        x_label: x.into(),
        y_label: "ṁ (kg/(m·s))".into(),
        ..Default::default()
    });
    for c in &laws.per_cohesion {
        let g = runs_at(rows, c.cohesion_n_over_d_n_m);
        let power: [(&Option<PowerLawFit>, RunFigure); 2] = [
            (&c.flow_power_law, |r| r.flow_power_w_m),
            (&c.boundary_dissipation_law, |r| r.boundary_dissipation_w_m),
        ];
        for (p, (law, x_of)) in panels.iter_mut().zip(power) {
            let x: Vec<f64> = g.iter().map(|r| x_of(r)).collect();
            p.points.push((
                cohesion_label(c.cohesion_n_over_d_n_m),
                x.iter()
                    .zip(&g)
                    .map(|(&x, r)| (x, if r.eroded { r.erosion_rate_kg_m_s } else { 0.0 }))
                    .collect(),
            ));
            if let Some(f) = law.as_ref().filter(|f| f.is_law()) {
                let x1 = x.iter().copied().fold(0.0, f64::max);
                p.series.push((
                    format!("fit {}", cohesion_label(c.cohesion_n_over_d_n_m)),
                    fit_line(f.threshold, x1.max(f.threshold), &|x| f.eval(x)),
                ));
            }
        }
    }
    panels
}

/// τ_c and k_d of the fitted shear laws against the cohesion (the paper's Fig 7).
fn cohesion_panels(laws: &Laws) -> Vec<Panel> {
    let fitted: Vec<(f64, &LinearThresholdFit)> = laws
        .per_cohesion
        .iter()
        .filter_map(|c| Some((c.cohesion_n_over_d_n_m, c.shear_law.as_ref()?)))
        .filter(|(_, f)| f.is_law())
        .collect();
    let panel =
        |title: &str, y_label: &str, name: &str, value: fn(&LinearThresholdFit) -> f64| Panel {
            title: title.into(),
            x_label: "C/d (N/m)".into(),
            y_label: y_label.into(),
            points: vec![(
                name.into(),
                fitted.iter().map(|(c, f)| (*c, value(f))).collect(),
            )],
            ..Default::default()
        };
    vec![
        panel(
            "critical shear stress vs cohesion (Fig 7)",
            "τ_c (Pa)",
            "τ_c",
            |f| f.threshold,
        ),
        panel(
            "erosion coefficient vs cohesion (Fig 7)",
            "k_d (s/m)",
            "k_d",
            |f| f.slope,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::runs::{fit_laws, MIN_REMOVALS};
    use crate::run::files::RunStatus;

    /// laws.md fits the law again on the replicate means: three ΔP, two replicates each
    /// scattered about ε̇ = 2 (τ_s − 0.1) by ±0.05 in the rate, so the means lie on the law
    /// exactly (k_d = 2, τ_c = 0.1), whatever the run-by-run fit makes of the scatter.
    #[test]
    fn laws_md_fits_the_replicate_means() {
        let run = |dp: f64, tau: f64, scatter: f64| RunRow {
            outcome: RunStatus::FINISHED.into(),
            cohesion_n_over_d_n_m: 0.506,
            pressure_drop_pa: dp,
            eroded: true,
            removals: MIN_REMOVALS,
            shear_stress_pa: tau,
            erosion_rate_per_area_kg_m2_s: 2.0 * (tau - 0.1) + scatter,
            ..Default::default()
        };
        let rows: Vec<RunRow> = [(0.1, 0.2), (0.2, 0.3), (0.3, 0.5)]
            .iter()
            .flat_map(|&(dp, tau)| [run(dp, tau, 0.05), run(dp, tau, -0.05)])
            .collect();
        let md = laws_markdown(&fit_laws(&rows), &super::super::ensemble::ensembles(&rows));
        let means = md.split("On the replicate means").nth(1).expect(&md);
        assert!(
            means.contains("| 0.5060 | 2.000e0 ± 0.0e0 | 1.000e-1 ± 0.0e0 | 1.000 | 3 | – |"),
            "{means}"
        );
    }
}
