//! The end-of-run summary (`summary.json` and the short report on stdout), computed from
//! the time series the run wrote, so `erosim` can recompute it from any run folder.

use serde::Serialize;

/// Main figures of a run (SI, per metre of depth).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    pub steps: u64,
    pub simulated_s: f64,
    pub wall_s: f64,
    /// Million fluid-node updates per second over the run, outputs included.
    pub mlups: f64,
    /// Largest sampled Mach number.
    pub max_mach: f64,
    /// Reynolds number Q/ν from the mean outlet flow rate over the run (= U d_h/ν with the
    /// mean velocity U = Q/d_h in a hole of width d_h).
    pub reynolds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub erosion: Option<ErosionSummary>,
}

/// The erosion figures (runs with `[erosion]`).
#[derive(Clone, Debug, Default, Serialize)]
pub struct ErosionSummary {
    /// Final M_e/M_0.
    pub eroded_fraction: f64,
    pub eroded_grains: u64,
    /// Active window [start, end], s: from the first removal to the time M_e first reaches
    /// 90 % of its final value (the end of a run, where the finite number of grains slows
    /// erosion, is left out). Absent when nothing eroded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub active_window_s: Option<[f64; 2]>,
    /// Mean ṁ over the active window, kg/(m·s) (0 when nothing eroded).
    pub mean_erosion_rate_kg_m_s: f64,
    /// Mean ε̇ = ṁ/A over the active window, kg/(m²·s).
    pub mean_erosion_rate_per_area_kg_m2_s: f64,
    /// Mean τ_s over the active window (the whole run when nothing eroded), Pa.
    pub mean_shear_stress_lower_pa: f64,
    pub mean_shear_stress_upper_pa: f64,
}

/// Column `name` of the rows.
pub fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Option<Vec<f64>> {
    let k = header.iter().position(|h| h == name)?;
    Some(rows.iter().map(|r| r[k]).collect())
}

fn mean(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        0.0
    } else {
        f.iter().sum::<f64>() / f.len() as f64
    }
}

/// The summary of a time series (`header`, `rows`), given the run's totals, the fluid's
/// kinematic viscosity (m²/s) and the eroded surface A (m², erosion runs).
pub fn summarize(
    header: &[String],
    rows: &[Vec<f64>],
    totals: (u64, f64, f64, f64),
    nu: f64,
    hole_surface_m2: Option<f64>,
) -> Summary {
    let (steps, simulated_s, wall_s, mlups) = totals;
    let col = |name: &str| column(header, rows, name).unwrap_or_default();
    let max_mach = col("max_mach").iter().copied().fold(0.0, f64::max);
    let reynolds = mean(&col("flow_rate_out_m2_s")).abs() / nu;
    let erosion = hole_surface_m2.map(|area| {
        let (t, me) = (col("time_s"), col("eroded_mass_kg_m"));
        let frac = col("eroded_fraction");
        let grains = col("eroded_grains");
        let (lower, upper) = (col("shear_stress_lower_pa"), col("shear_stress_upper_pa"));
        let final_me = me.last().copied().unwrap_or(0.0);
        let mut s = ErosionSummary {
            eroded_fraction: frac.last().copied().unwrap_or(0.0),
            eroded_grains: grains.last().copied().unwrap_or(0.0) as u64,
            ..Default::default()
        };
        let window = if final_me > 0.0 {
            let first = me.iter().position(|&m| m > 0.0);
            let end = me.iter().position(|&m| m >= 0.9 * final_me);
            match (first, end) {
                // The sample before the first removal bounds its time from below.
                (Some(a), Some(b)) => Some((a.saturating_sub(1), b)),
                _ => None,
            }
        } else {
            None
        };
        match window {
            Some((a, b)) if t[b] > t[a] => {
                s.active_window_s = Some([t[a], t[b]]);
                s.mean_erosion_rate_kg_m_s = (me[b] - me[a]) / (t[b] - t[a]);
                s.mean_erosion_rate_per_area_kg_m2_s = s.mean_erosion_rate_kg_m_s / area;
                s.mean_shear_stress_lower_pa = mean(&lower[a..=b]);
                s.mean_shear_stress_upper_pa = mean(&upper[a..=b]);
            }
            _ => {
                s.mean_shear_stress_lower_pa = mean(&lower);
                s.mean_shear_stress_upper_pa = mean(&upper);
            }
        }
        s
    });
    Summary {
        steps,
        simulated_s,
        wall_s,
        mlups,
        max_mach,
        reynolds,
        erosion,
    }
}

impl Summary {
    /// The short human-readable report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "summary: {} steps, {:.4} s simulated in {:.1} s ({:.0} MLUPS); max Ma {:.3}, Re = Q/ν = {:.2}",
            self.steps, self.simulated_s, self.wall_s, self.mlups, self.max_mach, self.reynolds
        );
        if let Some(e) = &self.erosion {
            s.push_str(&format!(
                "\n  erosion: M_e/M_0 = {:.4} ({} grains); mean ṁ = {:.3e} kg/(m·s), ε̇ = {:.3e} kg/(m²·s){}; mean τ_s lower {:.3e} Pa, upper {:.3e} Pa",
                e.eroded_fraction,
                e.eroded_grains,
                e.mean_erosion_rate_kg_m_s,
                e.mean_erosion_rate_per_area_kg_m2_s,
                e.active_window_s
                    .map(|w| format!(" over [{:.3}, {:.3}] s", w[0], w[1]))
                    .unwrap_or_default(),
                e.mean_shear_stress_lower_pa,
                e.mean_shear_stress_upper_pa
            ));
        }
        s
    }
}
