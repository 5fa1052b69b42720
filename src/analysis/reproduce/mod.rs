//! The reproduction protocol (docs/reproduction.md): the campaigns of
//! `scenarios/reproduce/`, each run with replicates, read back as ensemble curves over time
//! (mean ± 95 % CI at each sample) and as one report that puts each figure next to the
//! paper's value.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;

pub use super::ensemble::law_on_means;
use super::ensemble::{group_by_point, stat, Stat};
use super::runs::{analyze_run, RunRow};
use crate::io::atomic::write_string_atomic;
use crate::run::files::RunDir;

mod report;
pub use report::write_report;

/// The protocol's campaigns, in the order they run (the cheap mechanism runs first).
pub const CAMPAIGNS: [&str; 4] = [
    "fig8_mechanism",
    "no_erosion",
    "fig10_energy",
    "fig4_6_laws",
];

/// Time-series columns the ensemble curves follow; `shear_stress_pa` is the mean of the
/// lower and upper τ_s where `hole_boundary_valid` (NaN elsewhere, so left out of the
/// statistics).
pub const CURVE_COLUMNS: [&str; 12] = [
    "eroded_fraction",
    "shear_stress_pa",
    "flow_power_w_m",
    "fluid_to_solid_power_w_m",
    "frictional_ratio",
    "frictional_ratio_near_hole",
    "frictional_ratio_bulk",
    "broken_bonds_near_hole",
    "broken_bonds_bulk",
    "erosion_rate_per_area_kg_m2_s",
    "energy_balance_error",
    "complete_energy_balance_error",
];

/// The paper's values the report compares with (Sibille et al. 2015; docs/science.md).
pub mod paper {
    /// Fig 8: N_cφ/N_c after the first second at C/d = 0.152 N/m (≈ 0.9) and the bound at
    /// 1.27 N/m (< 0.2).
    pub const FRICTIONAL_RATIO_BRITTLE: f64 = 0.9;
    pub const FRICTIONAL_RATIO_STRONG_MAX: f64 = 0.2;
    /// Fig 7 at C/d = 0.506 N/m: τ_c (Pa) and k_d (s/m).
    pub const CRITICAL_STRESS_PA: f64 = 6.78e-4;
    pub const EROSION_COEFFICIENT_S_M: f64 = 9.07;
    /// Fig 4: the plateau of M_e/M_0 at the highest pressure drops.
    pub const PLATEAU: f64 = 0.9;
    /// Fig 10: I_G/P_F ≈ 1/2000 at 2.53 N/m, up to 1/5 at 0.253 N/m.
    pub const IG_OVER_PF_STRONG: f64 = 1.0 / 2000.0;
    pub const IG_OVER_PF_WEAK_MAX: f64 = 0.2;
    /// The energy balance error bounds: < 2.5 ‰ at high cohesion, ≤ 12 ‰ at the lowest.
    pub const BALANCE_STRONG: f64 = 2.5e-3;
    pub const BALANCE_WEAK: f64 = 12e-3;
    /// The largest Mach number the paper reports (its engine's u/c, c = h/Δt).
    pub const MACH_ENGINE: f64 = 0.035;
}

/// One finished run of a campaign: its row and its time series.
pub struct RunData {
    pub row: RunRow,
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    /// `summary.json` (finished runs).
    pub summary: Option<serde_json::Value>,
}

impl RunData {
    /// The run in `dir`, if it has a time series.
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let run = RunDir::new(dir);
        let (header, rows) = run.read_time_series()?;
        Ok(RunData {
            row: analyze_run(dir)?,
            header,
            rows,
            summary: run.read_summary_json(),
        })
    }

    fn column(&self, name: &str) -> Option<Vec<f64>> {
        let col = |n: &str| crate::diagnostics::summary::column(&self.header, &self.rows, n);
        if name == "shear_stress_pa" {
            let (lo, up, ok) = (
                col("shear_stress_lower_pa")?,
                col("shear_stress_upper_pa")?,
                col("hole_boundary_valid")?,
            );
            return Some(
                (0..lo.len())
                    .map(|k| {
                        if ok[k] == 1.0 {
                            0.5 * (lo[k] + up[k])
                        } else {
                            f64::NAN
                        }
                    })
                    .collect(),
            );
        }
        col(name)
    }

    /// A number of `summary.json` at the dotted `path`.
    fn summary_number(&self, path: &str) -> f64 {
        let mut v = self.summary.as_ref();
        for p in path.split('.') {
            v = v.and_then(|x| x.get(p));
        }
        v.and_then(|x| x.as_f64()).unwrap_or(f64::NAN)
    }
}

/// Mean ± 95 % CI of the curve columns over the replicates of one (cohesion, ΔP) point, at
/// each sample the replicates share (the same schedule: sample k at the same time).
#[derive(Clone, Debug, PartialEq)]
pub struct EnsembleCurve {
    pub cohesion_n_over_d_n_m: f64,
    pub pressure_drop_pa: f64,
    pub runs: usize,
    pub time_s: Vec<f64>,
    /// Per column of [`CURVE_COLUMNS`], per sample.
    pub stats: Vec<Vec<Stat>>,
}

impl EnsembleCurve {
    /// The statistic of `column` at the first sample at or after `t` (s).
    pub fn at(&self, column: &str, t: f64) -> Option<Stat> {
        let c = CURVE_COLUMNS.iter().position(|&n| n == column)?;
        let k = self.time_s.iter().position(|&x| x >= t - 1e-9)?;
        Some(self.stats[c][k])
    }

    /// The statistic of `column` at the last shared sample.
    pub fn last(&self, column: &str) -> Option<Stat> {
        let c = CURVE_COLUMNS.iter().position(|&n| n == column)?;
        self.stats[c].last().copied()
    }
}

/// Groups finished runs by (cohesion, ΔP) as `ensemble::ensembles` does and follows each
/// column over the samples all replicates of a point have.
pub fn ensemble_curves(runs: &[RunData]) -> Vec<EnsembleCurve> {
    let groups = group_by_point(runs.iter().filter(|r| r.row.finished()), |r| {
        (r.row.cohesion_n_over_d_n_m, r.row.pressure_drop_pa)
    });
    groups
        .into_iter()
        .map(|((c, dp), rs)| {
            let len = rs.iter().map(|r| r.rows.len()).min().unwrap_or(0);
            let time_s = rs[0].column("time_s").unwrap_or_default()[..len].to_vec();
            let stats = CURVE_COLUMNS
                .iter()
                .map(|name| {
                    let cols: Vec<Vec<f64>> = rs
                        .iter()
                        .map(|r| r.column(name).unwrap_or_default())
                        .collect();
                    (0..len)
                        .map(|k| {
                            stat(
                                cols.iter()
                                    .map(|col| col.get(k).copied().unwrap_or(f64::NAN)),
                            )
                        })
                        .collect()
                })
                .collect();
            EnsembleCurve {
                cohesion_n_over_d_n_m: c,
                pressure_drop_pa: dp,
                runs: rs.len(),
                time_s,
                stats,
            }
        })
        .collect()
}

/// `ensemble_curves.csv`: long format, one row per (point, sample), each column as mean and
/// 95 % half-width (NaN with one replicate).
pub fn ensemble_curves_csv(curves: &[EnsembleCurve]) -> String {
    let mut s = String::from("cohesion_n_over_d_n_m,pressure_drop_pa,runs,time_s");
    for c in CURVE_COLUMNS {
        let _ = write!(s, ",{c},{c}_ci95");
    }
    s.push('\n');
    for e in curves {
        for (k, t) in e.time_s.iter().enumerate() {
            let _ = write!(
                s,
                "{:e},{:e},{},{:e}",
                e.cohesion_n_over_d_n_m, e.pressure_drop_pa, e.runs, t
            );
            for col in &e.stats {
                let _ = write!(s, ",{:e},{:e}", col[k].mean, col[k].ci95);
            }
            s.push('\n');
        }
    }
    s
}

/// Writes `ensemble_curves.csv` into `out` for the runs in `dirs` (those with a time
/// series; the finished ones enter the curves). Returns the file.
pub fn write_ensemble_curves(dirs: &[PathBuf], out: &Path) -> anyhow::Result<PathBuf> {
    let runs = dirs
        .iter()
        .filter(|d| d.join(crate::run::files::TIME_SERIES).exists())
        .map(|d| RunData::load(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let path = out.join("ensemble_curves.csv");
    write_string_atomic(&path, &ensemble_curves_csv(&ensemble_curves(&runs)))?;
    Ok(path)
}

/// The runs of campaign folder `out` (`run_XXX` folders holding a run).
pub fn load_campaign_runs(out: &Path) -> anyhow::Result<Vec<RunData>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(out)
        .with_context(|| format!("cannot read {}", out.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("run_"))
                && p.join(crate::run::files::TIME_SERIES).exists()
        })
        .collect();
    dirs.sort();
    dirs.iter()
        .map(|d| {
            let mut r = RunData::load(d)?;
            r.row.run = d
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            Ok(r)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(c: f64, dp: f64, fr: &[f64]) -> RunData {
        let header: Vec<String> = ["time_s", "frictional_ratio"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        RunData {
            row: RunRow {
                outcome: "finished".into(),
                cohesion_n_over_d_n_m: c,
                pressure_drop_pa: dp,
                ..Default::default()
            },
            header,
            rows: fr
                .iter()
                .enumerate()
                .map(|(k, &f)| vec![0.5 * k as f64, f])
                .collect(),
            summary: None,
        }
    }

    /// Replicates are grouped by (cohesion, ΔP) and followed sample by sample over the samples
    /// all of them have: three replicates 0.2, 0.4, 0.6 at t = 1 s give 0.4 ± t₀.₉₇₅(2)·0.2/√3
    /// = 0.4 ± 0.2484; a stopped run stays out; columns a run lacks are NaN.
    #[test]
    fn ensemble_curves_average_replicates_sample_by_sample() {
        let mut stopped = run(0.506, 0.1, &[0.0, 0.9, 0.9]);
        stopped.row.outcome = "mach_limit".into();
        let runs = vec![
            run(0.506, 0.1, &[0.0, 0.1, 0.2]),
            run(1.27, 0.1, &[0.0, 0.0]),
            run(0.506, 0.1, &[0.0, 0.2, 0.4, 0.5]),
            run(0.506, 0.1, &[0.0, 0.3, 0.6]),
            stopped,
        ];
        let curves = ensemble_curves(&runs);
        assert_eq!(curves.len(), 2);
        let e = &curves[0];
        assert_eq!(
            (e.cohesion_n_over_d_n_m, e.runs, e.time_s.len()),
            (0.506, 3, 3)
        );
        let s = e.at("frictional_ratio", 1.0).unwrap();
        assert!((s.mean - 0.4).abs() < 1e-12, "{s:?}");
        assert!((s.ci95 - 4.303 * 0.2 / 3f64.sqrt()).abs() < 1e-3, "{s:?}");
        assert_eq!(e.last("frictional_ratio").unwrap().n, 3);
        assert!(e.at("eroded_fraction", 0.0).unwrap().mean.is_nan());
        assert_eq!(curves[1].runs, 1);
        assert!(curves[1].at("frictional_ratio", 0.5).unwrap().ci95.is_nan());
        let csv = ensemble_curves_csv(&curves);
        assert_eq!(csv.lines().count(), 1 + 3 + 2);
    }

    /// τ_s enters the curves only where the hole boundary is valid: lower 1, upper 3 (mean 2)
    /// at the valid sample, NaN where `hole_boundary_valid` = 0.
    #[test]
    fn shear_stress_curve_leaves_out_invalid_samples() {
        let mut r = run(0.506, 0.1, &[0.0, 0.0]);
        r.header.extend(
            [
                "shear_stress_lower_pa",
                "shear_stress_upper_pa",
                "hole_boundary_valid",
            ]
            .map(String::from),
        );
        r.rows[0].extend([1.0, 3.0, 1.0]);
        r.rows[1].extend([5.0, 7.0, 0.0]);
        let e = &ensemble_curves(&[r])[0];
        assert_eq!(e.at("shear_stress_pa", 0.0).unwrap().mean, 2.0);
        let late = e.at("shear_stress_pa", 0.5).unwrap();
        assert!(late.mean.is_nan() && late.n == 0, "{late:?}");
    }
}
