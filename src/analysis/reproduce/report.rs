//! The reproduction report (`out/reproduce/report.md`): each campaign's table next to the
//! paper's values, its ensemble figures, the law on the replicate means, the Mach number.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{
    ensemble_curves, law_on_means, load_campaign_runs, paper, EnsembleCurve, RunData, CAMPAIGNS,
    CURVE_COLUMNS,
};
use crate::analysis::ensemble::{same_value, stat, Stat};
use crate::analysis::fit;
use crate::analysis::runs::RunRow;
use crate::io::atomic::write_string_atomic;
use crate::io::figure::{write_panels, FigureFormat, Panel};

/// "m ± h" with 3 significant digits, "m" alone with one replicate.
fn pm(s: Stat) -> String {
    if !s.mean.is_finite() {
        "–".into()
    } else if s.ci95.is_finite() {
        format!("{:.3e} ± {:.2e}", s.mean, s.ci95)
    } else {
        format!("{:.3e}", s.mean)
    }
}

/// "m ± h (n)" for ratios in [0, 1].
fn pm_ratio(s: Option<Stat>) -> String {
    match s {
        Some(s) if s.mean.is_finite() => {
            if s.ci95.is_finite() {
                format!("{:.3} ± {:.3} (n = {})", s.mean, s.ci95, s.n)
            } else {
                format!("{:.3} (n = {})", s.mean, s.n)
            }
        }
        _ => "–".into(),
    }
}

/// The paper's ΔP of a reduced run: the protocol applies ΔP_paper/3 (docs/reproduction.md).
fn paper_dp(dp: f64, scale: f64) -> String {
    format!("{:.3} ({:.3})", dp * scale, dp)
}

/// Writes the figures and `report.md` of the protocol from the campaign folders under
/// `root` (`root/<campaign>`); `dp_scales[i]` is ΔP_paper/ΔP applied in campaign
/// `CAMPAIGNS[i]` (3 on the reduced domain, 1 at paper scale). Returns the files written.
pub fn write_report(root: &Path, dp_scales: &[f64]) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut md = String::from(
        "# Reproduction report\n\nWritten by `erosim reproduce` from the runs under this folder \
         (docs/reproduction.md explains the protocol and reads these numbers). Every figure is \
         the mean ± the 95 % confidence half-width over the replicates (Student t; n = the \
         replicates that finished), next to the paper's value (Sibille et al. 2015). ΔP is \
         given as the paper's pressure drop, with the one applied on the reduced domain in \
         brackets.\n",
    );
    let mut all_mach: Vec<f64> = Vec::new();
    for (name, &dp_scale) in CAMPAIGNS.iter().zip(dp_scales) {
        let dir = root.join(name);
        let _ = write!(md, "\n## {name}\n\n");
        let runs = match dir.exists().then(|| load_campaign_runs(&dir)) {
            Some(Ok(r)) if !r.is_empty() => r,
            Some(Err(e)) => {
                let _ = writeln!(md, "Not readable: {e:#}.");
                continue;
            }
            _ => {
                let _ = writeln!(md, "No runs yet (`{}`).", dir.display());
                continue;
            }
        };
        let unfinished: Vec<&str> = runs
            .iter()
            .filter(|r| !r.row.finished())
            .map(|r| r.row.run.as_str())
            .collect();
        if !unfinished.is_empty() {
            let _ = writeln!(
                md,
                "Left out (not finished): {} ({}).\n",
                unfinished.join(", "),
                runs.iter()
                    .filter(|r| !r.row.finished())
                    .map(|r| r.row.outcome.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        all_mach.extend(runs.iter().map(|r| r.summary_number("max_mach")));
        // (`ensemble_curves.csv` of these curves is written by the campaign's collect.)
        let curves = ensemble_curves(&runs);
        section(&mut md, name, &runs, &curves, dp_scale);
        for (file, panels) in curve_plots(name, &curves, &runs, dp_scale) {
            let path = write_panels(&dir.join(&file), FigureFormat::Png, name, &panels)?;
            let _ = writeln!(md, "\n![{file}]({name}/{file})");
            files.push(path);
        }
    }
    let ma = all_mach
        .iter()
        .copied()
        .filter(|m| m.is_finite())
        .fold(f64::NAN, f64::max);
    let _ = write!(
        md,
        "\n## Mach number\n\nLargest over all runs: Ma = |u|/c_s = {ma:.4} (erosim's \
         definition, c_s = c/√3); in the paper engine's u/c, c = h/Δt: {:.4}. Paper: up to \
         {} (its engine's definition).\n",
        ma / 3f64.sqrt(),
        paper::MACH_ENGINE
    );
    let path = root.join("report.md");
    write_string_atomic(&path, &md)?;
    files.push(path);
    Ok(files)
}

/// The report's section of campaign `name`.
fn section(md: &mut String, name: &str, runs: &[RunData], curves: &[EnsembleCurve], dp_scale: f64) {
    match name {
        "fig8_mechanism" => section_fig8(md, runs, curves, dp_scale),
        "fig4_6_laws" => section_laws(md, runs, curves, dp_scale),
        "fig10_energy" | "no_erosion" => section_energy(md, name, runs, curves, dp_scale),
        _ => {}
    }
}

/// Fig 8: N_cφ/N_c at 1 s per cohesion, near the hole and in the bulk.
fn section_fig8(md: &mut String, runs: &[RunData], curves: &[EnsembleCurve], dp_scale: f64) {
    let _ = writeln!(
        md,
        "The paper's Fig 8: N_cφ/N_c at 1 s (paper: ≈ {} at C/d = 0.152 N/m, below {} at \
         1.27 N/m; bulk water-hammer breakage at C/d ≤ 0.253, progressive near the hole \
         above).\n\n| C/d (N/m) | ΔP paper (applied), Pa | N_cφ/N_c at 1 s | near the hole | bulk | bonds broken near the hole | in the bulk | first bulk failure (s) |\n|---|---|---|---|---|---|---|---|",
        paper::FRICTIONAL_RATIO_BRITTLE,
        paper::FRICTIONAL_RATIO_STRONG_MAX
    );
    for e in curves {
        let first = stat(
            runs.iter()
                .filter(|r| same_point(r, e))
                .map(|r| r.summary_number("erosion.first_bulk_failure_s")),
        );
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            e.cohesion_n_over_d_n_m,
            paper_dp(e.pressure_drop_pa, dp_scale),
            pm_ratio(e.at("frictional_ratio", 1.0)),
            pm_ratio(e.at("frictional_ratio_near_hole", 1.0)),
            pm_ratio(e.at("frictional_ratio_bulk", 1.0)),
            pm_count(e.at("broken_bonds_near_hole", 1.0)),
            pm_count(e.at("broken_bonds_bulk", 1.0)),
            if first.n == 0 {
                "none".into()
            } else {
                format!("{} ({} of {} runs)", pm(first), first.n, e.runs)
            },
        );
    }
}

/// Figs 4, 6 and 7: the eroded fraction, rate and τ_s per ΔP, and the law.
fn section_laws(md: &mut String, runs: &[RunData], curves: &[EnsembleCurve], dp_scale: f64) {
    let _ = writeln!(
        md,
        "The paper's Figs 4, 6 and 7 at C/d = 0.506 N/m: M_e/M_0 at the end (paper: a \
         plateau near {} at the highest ΔP), the eroded-mass rate and τ_s over the active \
         window, and the law ε̇ = k_d (τ_s − τ_c) (paper: τ_c = {:e} Pa, k_d = {} s/m).\n\n| ΔP paper (applied), Pa | runs | in the fits: runs / eroding (≥ 5 removals) | M_e/M_0 at the end | spread (min–max) | ε̇ (kg/(m²·s)) | τ_s (Pa) | N_cφ/N_c at the end |\n|---|---|---|---|---|---|---|---|",
        paper::PLATEAU,
        paper::CRITICAL_STRESS_PA,
        paper::EROSION_COEFFICIENT_S_M
    );
    let rows: Vec<RunRow> = runs.iter().map(|r| r.row.clone()).collect();
    let ens = crate::analysis::ensemble::ensembles(&rows);
    for e in curves {
        let fr: Vec<f64> = runs
            .iter()
            .filter(|r| same_point(r, e))
            .map(|r| r.row.eroded_fraction)
            .collect();
        let lo = fr.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = fr.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let en = ens
            .iter()
            .find(|x| same_value(x.pressure_drop_pa, e.pressure_drop_pa));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3}–{:.3} | {} | {} | {} |",
            paper_dp(e.pressure_drop_pa, dp_scale),
            e.runs,
            en.map_or("0 / 0".to_string(), |x| format!(
                "{} / {}",
                x.runs, x.eroding_runs
            )),
            pm_ratio(e.last("eroded_fraction")),
            lo,
            hi,
            en.map_or("–".into(), |x| pm(x.erosion_rate_per_area_kg_m2_s)),
            en.map_or("–".into(), |x| pm(x.shear_stress_pa)),
            pm_ratio(e.last("frictional_ratio")),
        );
    }
    let laws = crate::analysis::runs::fit_laws(&rows);
    let (means, bound) = law_on_means(&ens);
    let _ = writeln!(
        md,
        "\nThe law, fitted on the replicate means (τ_s and ε̇ of each ΔP):"
    );
    let _ = writeln!(md, "{}", law_line(means.as_ref(), bound));
    if let Some(c) = laws.per_cohesion.first() {
        let _ = writeln!(
            md,
            "\nFitted run by run ({} runs, {} eroding):",
            c.runs, c.eroding_runs
        );
        let _ = writeln!(
            md,
            "{}",
            law_line(c.shear_law.as_ref(), c.critical_stress_lower_bound_pa)
        );
    }
}

/// Fig 10 and the no-erosion check: the energy budget per point.
fn section_energy(
    md: &mut String,
    name: &str,
    runs: &[RunData],
    curves: &[EnsembleCurve],
    dp_scale: f64,
) {
    let _ = writeln!(
        md,
        "{}\n\n| C/d (N/m) | ΔP paper (applied), Pa | runs | M_e/M_0 at the end | I_G/P_F | balance error, paper's form | complete | bonds broken |\n|---|---|---|---|---|---|---|---|",
        if name == "fig10_energy" {
            format!(
                "The paper's Fig 10: the energy budget (paper: I_G/P_F ≈ 1/2000 at C/d = \
                 2.53 N/m, up to {} at 0.253; balance error < {} ‰ at high cohesion, ≤ {} ‰ \
                 at the lowest).",
                paper::IG_OVER_PF_WEAK_MAX,
                paper::BALANCE_STRONG * 1e3,
                paper::BALANCE_WEAK * 1e3
            )
        } else {
            "No erosion at C/d = 12.7 N/m and the highest pressure drop (the paper: none, \
             not even at 0.5 Pa)."
                .to_string()
        }
    );
    for e in curves {
        let pick =
            |f: &dyn Fn(&RunData) -> f64| stat(runs.iter().filter(|r| same_point(r, e)).map(f));
        let broken = pick(&|r| {
            r.column("broken_bonds")
                .and_then(|c| c.last().copied())
                .unwrap_or(f64::NAN)
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            e.cohesion_n_over_d_n_m,
            paper_dp(e.pressure_drop_pa, dp_scale),
            e.runs,
            pm_ratio(e.last("eroded_fraction")),
            pm(pick(
                &|r| r.summary_number("energy.fluid_to_solid_over_flow_power")
            )),
            pm(pick(&|r| r.summary_number("energy.balance_error"))),
            pm(pick(&|r| r.summary_number("energy.complete_balance_error"))),
            pm_count(Some(broken)),
        );
    }
}

fn same_point(r: &RunData, e: &EnsembleCurve) -> bool {
    r.row.finished()
        && same_value(r.row.cohesion_n_over_d_n_m, e.cohesion_n_over_d_n_m)
        && same_value(r.row.pressure_drop_pa, e.pressure_drop_pa)
}

/// "m ± h" for counts.
fn pm_count(s: Option<Stat>) -> String {
    match s {
        Some(s) if s.mean.is_finite() => {
            if s.ci95.is_finite() {
                format!("{:.1} ± {:.1}", s.mean, s.ci95)
            } else {
                format!("{:.0}", s.mean)
            }
        }
        _ => "–".into(),
    }
}

/// The law as a line of the report: its values with their standard errors and the factors
/// to the paper's, or why there is none.
fn law_line(law: Option<&fit::LinearThresholdFit>, bound: Option<f64>) -> String {
    let bound = bound.map_or(String::new(), |b| {
        format!(" τ_c is above {b:.3e} Pa (the largest τ_s of a point that did not erode).")
    });
    match law {
        Some(l) if l.is_law() => format!(
            "τ_c = {:.3e} ± {:.1e} Pa ({:.2}× the paper's), k_d = {:.3} ± {:.2} s/m ({:.2}× the paper's), R² = {:.3} over {} points.{bound}",
            l.threshold,
            l.threshold_err,
            l.threshold / paper::CRITICAL_STRESS_PA,
            l.slope,
            l.slope_err,
            l.slope / paper::EROSION_COEFFICIENT_S_M,
            l.r2,
            l.n
        ),
        Some(l) => format!(
            "Not a law ({}): τ_c = {:.3e} Pa, k_d = {:.3} s/m over {} points.{bound}",
            l.flags.join(", "),
            l.threshold,
            l.slope,
            l.n
        ),
        None => format!("No fit: fewer than two eroding points.{bound}"),
    }
}

/// The range a curve column's quantity can take: fractions in [0, 1], counts ≥ 0, the
/// rest unbounded.
fn physical_range(column: &str) -> (f64, f64) {
    match column {
        "eroded_fraction"
        | "frictional_ratio"
        | "frictional_ratio_near_hole"
        | "frictional_ratio_bulk" => (0.0, 1.0),
        "broken_bonds_near_hole" | "broken_bonds_bulk" => (0.0, f64::INFINITY),
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

/// The ensemble plots of campaign `name`: (file, panels).
fn curve_plots(
    name: &str,
    curves: &[EnsembleCurve],
    runs: &[RunData],
    dp_scale: f64,
) -> Vec<(String, Vec<Panel>)> {
    let panel = |title: &str, y: &str, column: &str, label: &dyn Fn(&EnsembleCurve) -> String| {
        ensemble_panel(curves, runs, column, label, title, y)
    };
    let by_cohesion = |e: &EnsembleCurve| format!("C/d {}", e.cohesion_n_over_d_n_m);
    let by_dp = |e: &EnsembleCurve| format!("ΔP {:.2} Pa", e.pressure_drop_pa * dp_scale);
    match name {
        "fig8_mechanism" => vec![(
            "frictional_ratio.png".into(),
            vec![
                panel(
                    "N_cφ/N_c (Fig 8)",
                    "N_cφ/N_c",
                    "frictional_ratio",
                    &by_cohesion,
                ),
                panel(
                    "near the hole",
                    "N_cφ/N_c",
                    "frictional_ratio_near_hole",
                    &by_cohesion,
                ),
                panel("bulk", "N_cφ/N_c", "frictional_ratio_bulk", &by_cohesion),
            ],
        )],
        "fig4_6_laws" => vec![(
            "eroded_fraction.png".into(),
            vec![
                panel("M_e/M_0 (Fig 4)", "M_e/M_0", "eroded_fraction", &by_dp),
                panel("N_cφ/N_c", "N_cφ/N_c", "frictional_ratio", &by_dp),
            ],
        )],
        "fig10_energy" => vec![(
            "energy_balance.png".into(),
            vec![
                panel(
                    "balance error, paper's form",
                    "error",
                    "energy_balance_error",
                    &by_cohesion,
                ),
                panel(
                    "complete balance error",
                    "error",
                    "complete_energy_balance_error",
                    &by_cohesion,
                ),
            ],
        )],
        _ => Vec::new(),
    }
}

/// The points (t, f(stat)) of `column` of `e`, finite ones only.
fn stat_points(e: &EnsembleCurve, column: &str, f: &dyn Fn(Stat) -> f64) -> Vec<(f64, f64)> {
    let c = CURVE_COLUMNS
        .iter()
        .position(|&n| n == column)
        .expect("a curve column");
    e.time_s
        .iter()
        .zip(&e.stats[c])
        .map(|(&t, &s)| (t, f(s)))
        .filter(|p| p.1.is_finite())
        .collect()
}

/// One panel of `column` against time: each curve's mean as a line (named by `label`) over
/// its shaded 95 % interval (`ensemble_curves.csv` has them all), its replicates as thin
/// lines under it.
fn ensemble_panel(
    curves: &[EnsembleCurve],
    runs: &[RunData],
    column: &str,
    label: &dyn Fn(&EnsembleCurve) -> String,
    title: &str,
    y: &str,
) -> Panel {
    Panel {
        title: title.into(),
        x_label: "t (s)".into(),
        y_label: y.into(),
        series: curves
            .iter()
            .map(|e| (label(e), stat_points(e, column, &|s| s.mean)))
            .collect(),
        // Band k under line k, clipped to what the quantity can be (a Student interval
        // of 3 replicates with outcomes 0, ½ and 1 reaches far outside [0, 1]); none
        // for a single run.
        bands: curves
            .iter()
            .map(|e| {
                let (min, max) = physical_range(column);
                let lo = stat_points(e, column, &|s| (s.mean - s.ci95).clamp(min, max));
                let hi = stat_points(e, column, &|s| (s.mean + s.ci95).clamp(min, max));
                if e.runs > 1 && lo.len() == hi.len() {
                    lo.iter().zip(&hi).map(|(l, h)| (l.0, l.1, h.1)).collect()
                } else {
                    Vec::new()
                }
            })
            .collect(),
        // Each replicate as a thin line under its mean (none for a single run).
        replicates: curves
            .iter()
            .map(|e| replicate_lines(runs, e, column))
            .collect(),
        ..Panel::default()
    }
}

/// The (t, value) lines of `column` of each replicate of `e` (none for a single run).
fn replicate_lines(runs: &[RunData], e: &EnsembleCurve, column: &str) -> Vec<Vec<(f64, f64)>> {
    let members: Vec<&RunData> = runs.iter().filter(|r| same_point(r, e)).collect();
    if members.len() < 2 {
        return Vec::new();
    }
    members
        .iter()
        .filter_map(|r| {
            let (t, v) = (r.column("time_s")?, r.column(column)?);
            Some(t.into_iter().zip(v).filter(|p| p.1.is_finite()).collect())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::ensemble::stat;

    /// Three replicates ending at M_e/M_0 = 0, ½ and 1 give a Student interval of ±1.24
    /// about ½: the drawn band stays in [0, 1], while an unbounded quantity's band is the
    /// interval itself.
    #[test]
    fn bands_stay_inside_what_the_quantity_can_be() {
        let s = stat([0.0, 0.5, 1.0]);
        assert!(s.mean - s.ci95 < -0.5 && s.mean + s.ci95 > 1.5, "{s:?}");
        let curve = EnsembleCurve {
            cohesion_n_over_d_n_m: 0.506,
            pressure_drop_pa: 0.15,
            runs: 3,
            time_s: vec![0.0, 1.0],
            stats: vec![vec![s, s]; CURVE_COLUMNS.len()],
        };
        for (name, column) in [
            ("fig4_6_laws", "eroded_fraction"),
            ("fig10_energy", "energy_balance_error"),
        ] {
            let plots = curve_plots(name, std::slice::from_ref(&curve), &[], 1.0);
            let band = &plots[0].1[0].bands[0];
            let (lo, hi) = (band[0].1, band[0].2);
            if column == "eroded_fraction" {
                assert_eq!((lo, hi), (0.0, 1.0));
            } else {
                assert_eq!((lo, hi), (s.mean - s.ci95, s.mean + s.ci95));
            }
        }
    }

    /// Each replicate of an ensemble is drawn as its own thin line under the mean, with
    /// its own values (two runs ending at M_e/M_0 = 0 and 1 show as two lines, not only as
    /// a mean of ½); a single run has none.
    #[test]
    fn replicates_are_drawn_under_their_mean() {
        let run = |end: f64| RunData {
            row: crate::analysis::runs::RunRow {
                outcome: crate::run::files::RunStatus::FINISHED.to_string(),
                cohesion_n_over_d_n_m: 0.506,
                pressure_drop_pa: 0.15,
                ..Default::default()
            },
            header: vec!["time_s".into(), "eroded_fraction".into()],
            rows: vec![vec![0.0, 0.0], vec![1.0, end]],
            summary: None,
        };
        let runs = [run(0.0), run(1.0)];
        let curves = ensemble_curves(&runs);
        let plots = curve_plots("fig4_6_laws", &curves, &runs, 1.0);
        let panel = &plots[0].1[0];
        assert_eq!(panel.series[0].1, vec![(0.0, 0.0), (1.0, 0.5)]);
        assert_eq!(
            panel.replicates[0],
            vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(0.0, 0.0), (1.0, 1.0)]]
        );
        let one = curve_plots("fig4_6_laws", &ensemble_curves(&runs[..1]), &runs[..1], 1.0);
        assert!(one[0].1[0].replicates[0].is_empty());
    }
}
