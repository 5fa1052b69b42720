//! Per-run figures (`erosim analyze`) and the laws fitted across runs.
//!
//! For each run folder: the active erosion window (the rule of
//! [`crate::diagnostics::summary::active_window`]: from the sample before the first removal
//! to the first sample where M_e reaches 90 % of its final value; the whole run when
//! nothing eroded); over it the mean erosion rate ṁ = ΔM_e/Δt and ε̇ = ṁ/A, the mean
//! shear stresses, and the time averages of P_F, P_V^FB and I_G from the cumulative
//! energies. Uncertainties are block estimates: the window is cut into four equal blocks of
//! samples and the standard error is the spread of the four block values over √4 (the
//! samples within a block are correlated, so their own scatter would understate it).

use std::path::Path;

use serde::Serialize;

use super::fit::{self, LinearThresholdFit, PowerLawFit};
use crate::diagnostics::summary::active_window;
use crate::run::files::{RunDir, RunStatus};

/// The figures of one run (a row of the table), SI per metre of depth.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunRow {
    /// The run folder.
    pub run: String,
    /// How the run ended (`status.json`: `finished`, `stopped`, `mach_limit`, `diverged`,
    /// `grain_displacement_limit`, `failed`; `unfinished` without a status or a summary).
    /// Only finished runs enter the fits.
    pub outcome: String,
    /// C/d of the contact law (normal cohesion over mean diameter), N/m; NaN without grains.
    pub cohesion_n_over_d_n_m: f64,
    /// ΔP between the open sides, Pa.
    pub pressure_drop_pa: f64,
    /// Whether any grain was eroded.
    pub eroded: bool,
    pub eroded_fraction: f64,
    pub window_start_s: f64,
    pub window_end_s: f64,
    /// Grains removed within the window: a rate made of fewer than [`MIN_REMOVALS`] is not
    /// fitted.
    pub removals: u64,
    /// The time-resolved (τ_s, ε̇) pairs of the window (`shear_rate_pairs.csv`).
    #[serde(skip)]
    pub pairs: Vec<ShearRatePair>,
    /// Share of the window's samples whose hole boundary lies inside the channel
    /// (`hole_boundary_valid`); τ_s is averaged over those only, and a run with less than
    /// half enters no shear-stress fit.
    pub valid_shear_fraction: f64,
    /// ṁ over the window, kg/(m·s), and its standard error.
    pub erosion_rate_kg_m_s: f64,
    pub erosion_rate_err_kg_m_s: f64,
    /// ε̇ = ṁ/A, kg/(m²·s).
    pub erosion_rate_per_area_kg_m2_s: f64,
    pub erosion_rate_per_area_err_kg_m2_s: f64,
    /// Mean τ_s of the lower and upper hole boundaries and of both, Pa.
    pub shear_stress_lower_pa: f64,
    pub shear_stress_upper_pa: f64,
    pub shear_stress_pa: f64,
    pub shear_stress_err_pa: f64,
    /// Time averages over the window, W/m.
    pub flow_power_w_m: f64,
    pub boundary_dissipation_w_m: f64,
    pub fluid_to_solid_power_w_m: f64,
    pub fluid_to_solid_over_flow_power: f64,
    /// The run's final energy balance error.
    pub energy_balance_error: f64,
}

/// Mean and block standard error (four blocks) of a per-block statistic over rows a..=b.
fn block_stat(a: usize, b: usize, stat: impl Fn(usize, usize) -> f64) -> f64 {
    let n = b - a;
    if n < 4 {
        return f64::NAN;
    }
    let edges: Vec<usize> = (0..=4).map(|k| a + k * n / 4).collect();
    let values: Vec<f64> = edges.windows(2).map(|w| stat(w[0], w[1])).collect();
    let mean = values.iter().sum::<f64>() / 4.0;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 3.0;
    (var / 4.0).sqrt()
}

/// The figures of the run in `dir` (needs `time_series.csv`, `scenario.toml` and, for ε̇,
/// `summary.json`).
/// Why the folder `dir` cannot enter an analysis of runs, if it cannot: it holds no run, its
/// scenario is unreadable or has no grains (nothing erodes), its time series is unreadable
/// or its times are not finite and increasing, or it says it finished but its summary is
/// unreadable.
pub fn unusable(dir: &Path) -> Option<String> {
    let run = RunDir::new(dir);
    if !run.holds_run() {
        return Some(format!(
            "no run here ({} missing)",
            crate::run::files::TIME_SERIES
        ));
    }
    match run.read_scenario() {
        Err(e) => return Some(format!("its scenario.toml is unreadable: {e:#}")),
        Ok(sc) if sc.grains.is_none() => {
            return Some("a run without grains: nothing erodes".into())
        }
        Ok(_) => {}
    }
    let (header, rows) = match run.read_time_series() {
        Ok(t) => t,
        Err(e) => return Some(format!("its time series is unreadable: {e:#}")),
    };
    let t = crate::diagnostics::summary::column(&header, &rows, "time_s").unwrap_or_default();
    if t.len() != rows.len()
        || t.iter().any(|v| !v.is_finite())
        || t.windows(2).any(|w| w[1] <= w[0])
    {
        return Some("its time_series.csv has missing, non-finite or non-increasing times".into());
    }
    let finished = run.read_status().is_some_and(|s| s.finished());
    if finished && run.read_summary_json().is_none() {
        return Some(format!(
            "it finished, but its {} is missing or unreadable",
            crate::run::files::SUMMARY
        ));
    }
    None
}

pub fn analyze_run(dir: &Path) -> anyhow::Result<RunRow> {
    let run = RunDir::new(dir);
    let (header, rows) = run.read_time_series()?;
    let outcome = run
        .read_status()
        .map_or_else(|| "unfinished".to_string(), |st| st.outcome);
    let sc = run.read_scenario()?;
    let cohesion = sc
        .grains
        .as_ref()
        .map_or(f64::NAN, |g| g.contact.cohesion_n_over_d_n_m);
    let pressure_drop = sc.boundaries.pressure_drop_pa().unwrap_or(f64::NAN);
    if rows.len() < 2 {
        if outcome == RunStatus::FINISHED {
            anyhow::bail!("{}: the time series has fewer than two rows", dir.display());
        }
        // A run stopped at its first sample: in the table with its outcome, no figures.
        return Ok(RunRow {
            run: dir.display().to_string(),
            outcome,
            cohesion_n_over_d_n_m: cohesion,
            pressure_drop_pa: pressure_drop,
            ..RunRow::unknown()
        });
    }
    let col = |name: &str| -> Vec<f64> {
        crate::diagnostics::summary::column(&header, &rows, name).unwrap_or_default()
    };
    // The eroded surface A: from the summary, else (a run that did not finish) from the
    // time series' ṁ and ε̇ = ṁ/A.
    let area = run
        .read_summary_json()
        .and_then(|v| v["erosion"]["hole_surface_m2"].as_f64())
        .or_else(|| {
            let (m, e) = (
                col("erosion_rate_kg_m_s"),
                col("erosion_rate_per_area_kg_m2_s"),
            );
            m.iter()
                .zip(&e)
                .find(|(m, e)| **m > 0.0 && **e > 0.0)
                .map(|(m, e)| m / e)
        });
    let t = col("time_s");
    let me = col("eroded_mass_kg_m");
    let last = rows.len() - 1;
    let window = if me.is_empty() {
        None
    } else {
        active_window(&t, &me)
    };
    let (a, b) = window.unwrap_or((0, last));
    let dt = t[b] - t[a];
    let mut row = RunRow {
        run: dir.display().to_string(),
        outcome,
        cohesion_n_over_d_n_m: cohesion,
        pressure_drop_pa: pressure_drop,
        eroded: me.last().is_some_and(|&m| m > 0.0),
        eroded_fraction: col("eroded_fraction").last().copied().unwrap_or(0.0),
        window_start_s: t[a],
        window_end_s: t[b],
        energy_balance_error: col("energy_balance_error")
            .last()
            .copied()
            .unwrap_or(f64::NAN),
        ..Default::default()
    };
    let removed = col("eroded_grains");
    if !removed.is_empty() {
        row.removals = (removed[b] - removed[a]).max(0.0) as u64;
    }
    if window.is_some() {
        row.erosion_rate_kg_m_s = (me[b] - me[a]) / (t[b] - t[a]);
        row.erosion_rate_err_kg_m_s = block_stat(a, b, |i, j| (me[j] - me[i]) / (t[j] - t[i]));
    }
    // ε̇ unknown (NaN) where A is.
    let area = area.filter(|&x| x > 0.0).unwrap_or(f64::NAN);
    row.erosion_rate_per_area_kg_m2_s = row.erosion_rate_kg_m_s / area;
    row.erosion_rate_per_area_err_kg_m2_s = row.erosion_rate_err_kg_m_s / area;
    shear_stress_figures(&mut row, &col, &t, rows.len(), (a, b), sc.erosion.as_ref());
    if dt > 0.0 {
        energy_rates(&mut row, &col, (a, b), dt);
    }
    Ok(row)
}

/// τ_s on the lower and upper hole walls over the active window (a, b) of `row`, its
/// block error, the share of samples with a valid hole boundary, and the time-resolved
/// (τ_s, ε̇) pairs when the run has `[erosion]`.
fn shear_stress_figures(
    row: &mut RunRow,
    col: &dyn Fn(&str) -> Vec<f64>,
    t: &[f64],
    n_rows: usize,
    (a, b): (usize, usize),
    erosion: Option<&crate::scenario::config::ErosionSpec>,
) {
    let (lower, upper) = (col("shear_stress_lower_pa"), col("shear_stress_upper_pa"));
    // Samples whose hole boundary lies inside the channel (all, in a time series written
    // before the flag existed).
    let valid: Vec<bool> = match col("hole_boundary_valid") {
        v if v.len() == n_rows => v.iter().map(|&x| x == 1.0).collect(),
        _ => vec![true; n_rows],
    };
    row.valid_shear_fraction =
        valid[a..=b].iter().filter(|&&v| v).count() as f64 / (b - a + 1) as f64;
    if !lower.is_empty() {
        let mean = |v: &[f64], i: usize, j: usize| {
            let s: Vec<f64> = (i..=j)
                .filter(|&k| valid[k] && v[k].is_finite())
                .map(|k| v[k])
                .collect();
            if s.is_empty() {
                return f64::NAN;
            }
            s.iter().sum::<f64>() / s.len() as f64
        };
        let both = |i: usize, j: usize| 0.5 * (mean(&lower, i, j) + mean(&upper, i, j));
        row.shear_stress_lower_pa = mean(&lower, a, b);
        row.shear_stress_upper_pa = mean(&upper, a, b);
        row.shear_stress_pa = both(a, b);
        row.shear_stress_err_pa = block_stat(a, b, both);
        let (rate, removed) = (col("erosion_rate_per_area_kg_m2_s"), col("eroded_grains"));
        if let (Some(e), false, false) = (erosion, rate.is_empty(), removed.is_empty()) {
            row.pairs = time_resolved_pairs(
                t,
                (&lower, &upper),
                &rate,
                &removed,
                &valid,
                e.rate_window_s,
                a..=b,
            );
        }
    }
}

/// The flow power, the boundary dissipation and I_G over the window (a, b) of length dt.
fn energy_rates(row: &mut RunRow, col: &dyn Fn(&str) -> Vec<f64>, (a, b): (usize, usize), dt: f64) {
    let rate = |name: &str| {
        let c = col(name);
        if c.is_empty() {
            0.0
        } else {
            (c[b] - c[a]) / dt
        }
    };
    row.flow_power_w_m = rate("flow_energy_j_m");
    row.boundary_dissipation_w_m = rate("boundary_viscous_energy_j_m");
    row.fluid_to_solid_power_w_m = rate("fluid_to_solid_energy_j_m");
    if row.flow_power_w_m != 0.0 {
        row.fluid_to_solid_over_flow_power = row.fluid_to_solid_power_w_m / row.flow_power_w_m;
    }
}

/// The laws fitted on a table of runs.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Laws {
    /// Per cohesion (C/d, N/m): ε̇ = k_d (τ_s − τ_c), the censored bound, and the power laws
    /// ṁ = a (P − P*)^α for P = P_F and P = P_V^FB.
    pub per_cohesion: Vec<CohesionLaws>,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct CohesionLaws {
    pub cohesion_n_over_d_n_m: f64,
    pub runs: usize,
    pub eroding_runs: usize,
    /// ε̇ against τ_s (None with fewer than two eroding runs).
    pub shear_law: Option<LinearThresholdFit>,
    /// τ_c is above this when some runs did not erode (Pa).
    pub critical_stress_lower_bound_pa: Option<f64>,
    pub flow_power_law: Option<PowerLawFit>,
    pub boundary_dissipation_law: Option<PowerLawFit>,
}

/// Groups the rows by cohesion (equal to 1e-9 relative) and fits each group.
pub fn fit_laws(rows: &[RunRow]) -> Laws {
    let mut groups: Vec<(f64, Vec<&RunRow>)> = Vec::new();
    // A run that did not reach its end (stopped by the physics or by the user) says
    // nothing reliable about its rate: it is neither an eroding point nor a bound; nor does
    // a rate made of fewer than MIN_REMOVALS removals.
    for r in rows.iter().filter(|r| r.fittable()) {
        match groups
            .iter_mut()
            .find(|(c, _)| (c - r.cohesion_n_over_d_n_m).abs() <= 1e-9 * c.abs().max(1e-300))
        {
            Some(g) => g.1.push(r),
            None => groups.push((r.cohesion_n_over_d_n_m, vec![r])),
        }
    }
    groups.sort_by(|a, b| a.0.total_cmp(&b.0));
    let per_cohesion = groups
        .into_iter()
        .map(|(c, rs)| {
            let rate = |r: &RunRow| {
                if r.eroded {
                    r.erosion_rate_per_area_kg_m2_s
                } else {
                    0.0
                }
            };
            // τ_s only where the hole boundary stayed inside the channel for most of the
            // window.
            let shear: Vec<(f64, f64)> = rs
                .iter()
                .filter(|r| r.valid_shear_fraction >= 0.5 && r.shear_stress_pa.is_finite())
                .map(|r| (r.shear_stress_pa, rate(r)))
                .collect();
            let mdot = |r: &RunRow| if r.eroded { r.erosion_rate_kg_m_s } else { 0.0 };
            let pf: Vec<(f64, f64)> = rs.iter().map(|r| (r.flow_power_w_m, mdot(r))).collect();
            let pv: Vec<(f64, f64)> = rs
                .iter()
                .map(|r| (r.boundary_dissipation_w_m, mdot(r)))
                .collect();
            CohesionLaws {
                cohesion_n_over_d_n_m: c,
                runs: rs.len(),
                eroding_runs: rs.iter().filter(|r| r.eroded).count(),
                shear_law: fit::linear_threshold(&shear),
                critical_stress_lower_bound_pa: fit::censored_bound(&shear),
                flow_power_law: fit::power_law_threshold(&pf),
                boundary_dissipation_law: fit::power_law_threshold(&pv),
            }
        })
        .collect();
    Laws { per_cohesion }
}

/// One time-resolved point: at `time_s`, the mean τ_s of the two hole boundaries and ε̇ over
/// the rate window ending there, made of `removals` removals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ShearRatePair {
    pub time_s: f64,
    pub shear_stress_pa: f64,
    pub erosion_rate_per_area_kg_m2_s: f64,
    pub removals: u64,
}

/// The samples of `range` (indices into the time series `t`) whose hole boundary is valid
/// and whose rate window (`window` s, ending at the sample) holds at least
/// [`MIN_REMOVALS`] removals (`removed`: cumulative eroded grains), as (τ_s, ε̇) pairs;
/// `lower`, `upper` the two τ_s, `rate` ε̇.
pub fn time_resolved_pairs(
    t: &[f64],
    (lower, upper): (&[f64], &[f64]),
    rate: &[f64],
    removed: &[f64],
    valid: &[bool],
    window: f64,
    range: std::ops::RangeInclusive<usize>,
) -> Vec<ShearRatePair> {
    range
        .filter(|&k| valid[k])
        .filter_map(|k| {
            // The last sample at or before the window's start (the first sample if none).
            let start = t[..=k]
                .iter()
                .rposition(|&s| s <= t[k] - window)
                .unwrap_or(0);
            let removals = (removed[k] - removed[start]).max(0.0) as u64;
            let tau = 0.5 * (lower[k] + upper[k]);
            (removals >= MIN_REMOVALS && tau.is_finite() && rate[k].is_finite()).then_some(
                ShearRatePair {
                    time_s: t[k],
                    shear_stress_pa: tau,
                    erosion_rate_per_area_kg_m2_s: rate[k],
                    removals,
                },
            )
        })
        .collect()
}

/// Fewest removals in an active window for its rate to enter a fit: a rate made of one or
/// two removals is one random draw (a window with a single removal gave ε̇ = 2.45
/// kg/(m²·s), ten times its neighbours).
pub const MIN_REMOVALS: u64 = 5;

impl RunRow {
    /// A row whose figures are all unknown (NaN).
    fn unknown() -> Self {
        let n = f64::NAN;
        RunRow {
            eroded_fraction: n,
            window_start_s: n,
            window_end_s: n,
            erosion_rate_kg_m_s: n,
            erosion_rate_err_kg_m_s: n,
            erosion_rate_per_area_kg_m2_s: n,
            erosion_rate_per_area_err_kg_m2_s: n,
            shear_stress_lower_pa: n,
            shear_stress_upper_pa: n,
            shear_stress_pa: n,
            shear_stress_err_pa: n,
            flow_power_w_m: n,
            boundary_dissipation_w_m: n,
            fluid_to_solid_power_w_m: n,
            fluid_to_solid_over_flow_power: n,
            energy_balance_error: n,
            valid_shear_fraction: n,
            ..Default::default()
        }
    }

    /// Whether the run enters the fits: it finished, and it either did not erode (a bound)
    /// or its rate is made of at least [`MIN_REMOVALS`] removals.
    pub fn fittable(&self) -> bool {
        self.finished() && (!self.eroded || self.removals >= MIN_REMOVALS)
    }

    /// Whether the run reached its end.
    pub fn finished(&self) -> bool {
        self.outcome == RunStatus::FINISHED
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A finished eroding run on ε̇ = 2 (τ − 0.5), made of `removals` removals, with the
    /// hole boundary inside the channel for `valid` of its window.
    fn row(tau: f64, removals: u64, valid: f64, outcome: &str) -> RunRow {
        RunRow {
            run: format!("τ = {tau}"),
            outcome: outcome.into(),
            cohesion_n_over_d_n_m: 0.506,
            eroded: true,
            removals,
            valid_shear_fraction: valid,
            shear_stress_pa: tau,
            erosion_rate_per_area_kg_m2_s: 2.0 * (tau - 0.5),
            erosion_rate_kg_m_s: 2.0 * (tau - 0.5),
            flow_power_w_m: tau,
            ..Default::default()
        }
    }

    /// Only finished runs with enough removals enter the fits, and the shear-stress fit
    /// only those whose hole boundary stayed inside the channel: four good runs on the law,
    /// plus a run stopped at the Mach limit, one made of two removals and one whose
    /// boundary reached the walls, each far off the law. The fit is the law's exactly.
    #[test]
    fn fits_use_finished_runs_with_enough_removals_and_a_valid_hole() {
        let mut rows: Vec<RunRow> = [0.6, 0.8, 1.0, 1.2]
            .iter()
            .map(|&t| row(t, MIN_REMOVALS, 1.0, RunStatus::FINISHED))
            .collect();
        let mut off = |mut r: RunRow| {
            r.erosion_rate_per_area_kg_m2_s *= 10.0;
            r.erosion_rate_kg_m_s *= 10.0;
            rows.push(r);
        };
        off(row(0.7, 50, 1.0, "mach_limit"));
        off(row(0.9, MIN_REMOVALS - 3, 1.0, RunStatus::FINISHED));
        let mut walls = row(1.1, 50, 0.2, RunStatus::FINISHED);
        walls.shear_stress_pa = 3.0;
        rows.push(walls);
        let laws = fit_laws(&rows);
        let c = &laws.per_cohesion[0];
        assert_eq!(
            c.runs, 5,
            "the Mach-stopped and the two-removal runs are left out"
        );
        let f = c.shear_law.as_ref().unwrap();
        assert_eq!(
            f.n, 4,
            "the run whose boundary reached the walls is left out"
        );
        assert!(
            (f.slope - 2.0).abs() < 1e-12 && (f.threshold - 0.5).abs() < 1e-12,
            "{f:?}"
        );
        assert!(!rows[4].fittable() && !rows[5].fittable() && rows[6].fittable());
    }

    /// Time-resolved pairs: samples every 0.1 s, one removal per 0.1 s; a rate window of
    /// 0.35 s reaches back to the sample 4 before (4 removals: too few), one of 0.45 s to the
    /// sample 5 before (5); only valid samples count.
    #[test]
    fn time_resolved_pairs_need_a_valid_boundary_and_enough_removals() {
        let t: Vec<f64> = (0..20).map(|k| 0.1 * k as f64).collect();
        let removed: Vec<f64> = (0..20).map(|k| k as f64).collect();
        let tau = vec![1.0; 20];
        let rate = vec![2.0; 20];
        let mut valid = vec![true; 20];
        valid[10] = false;
        let short = time_resolved_pairs(&t, (&tau, &tau), &rate, &removed, &valid, 0.35, 0..=19);
        assert!(short.is_empty(), "4 removals per window are too few");
        let long = time_resolved_pairs(&t, (&tau, &tau), &rate, &removed, &valid, 0.45, 0..=19);
        // Samples 5 … 19 have 5 removals in their window, less the invalid one.
        assert_eq!(long.len(), 14, "{long:?}");
        assert!(long
            .iter()
            .all(|p| p.removals >= MIN_REMOVALS && p.time_s != t[10]));
        assert_eq!(long[0].shear_stress_pa, 1.0);
    }
}
