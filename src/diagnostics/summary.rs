//! The end-of-run summary (`summary.json` and the short report on stdout), computed from
//! the time series the run wrote, so `erosim` can recompute it from any run folder.

use serde::Serialize;

use crate::counters::TimeBreakdown;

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
    pub energy: EnergySummary,
    /// Where the wall time went, s (this process's share of a resumed run).
    pub time_breakdown_s: TimeBreakdown,
}

/// The energy figures (diagnostics::energy), per metre of depth.
#[derive(Clone, Debug, Default, Serialize)]
pub struct EnergySummary {
    /// Cumulative energies at the end, J/m: E_F, E_ext, E_G, E_V, E_V^FB, ΔE_k.
    pub flow_energy_j_m: f64,
    pub external_energy_j_m: f64,
    pub fluid_to_solid_energy_j_m: f64,
    pub viscous_energy_j_m: f64,
    pub boundary_viscous_energy_j_m: f64,
    pub kinetic_energy_change_j_m: f64,
    /// (E_F + E_ext + E_R − E_G − E_V − ΔE_k)/(E_F + E_ext + E_R) at the end (the paper's
    /// balance, with the energy E_R left by removed grains).
    pub balance_error: f64,
    /// The complete balance at the end, with the kinetic and compression energy the
    /// equilibrium carries in through the open sides and the equilibrium's energy stored
    /// (`complete_energy_balance_error`).
    pub complete_balance_error: f64,
    /// Time averages over the averaging window (the active erosion window, else the whole
    /// run) from the cumulative energies, W/m: P_F, P_V, P_V^FB, I_G; and I_G/P_F.
    pub averaging_window_s: [f64; 2],
    pub mean_flow_power_w_m: f64,
    pub mean_viscous_dissipation_w_m: f64,
    pub mean_boundary_dissipation_w_m: f64,
    pub mean_fluid_to_solid_power_w_m: f64,
    pub fluid_to_solid_over_flow_power: f64,
    /// Near-grain dissipation (runs with coupled grains): the fraction of P_V within
    /// d_mean/3 and within d_mean of a grain boundary, averaged over the saved times.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near_grain_fraction_third_d: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near_grain_fraction_d: Option<f64>,
    /// The lattice's own energy balance (`lattice_*` columns); absent where no step was
    /// measured (the engine-compatible coupling, runs written before it existed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lattice: Option<LatticeEnergySummary>,
}

/// The lattice energy balance over a run: its largest error, and the means of its terms
/// over the averaging window (the samples' values), W/m.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LatticeEnergySummary {
    /// Largest |lattice_energy_balance_error| over the samples.
    pub max_abs_balance_error: f64,
    pub mean_collision_loss_w_m: f64,
    pub mean_collision_return_w_m: f64,
    pub mean_open_flux_w_m: f64,
    pub mean_link_work_w_m: f64,
    pub mean_wall_work_w_m: f64,
    pub mean_remap_w_m: f64,
    pub mean_energy_rate_w_m: f64,
    pub mean_rounding_w_m: f64,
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
    /// A, the eroded surface of ε̇ = ṁ/A (both hole walls × hole length × 1 m), m².
    pub hole_surface_m2: f64,
    /// Bonds broken by the end near the hole and in the bulk (`broken_bonds_near_hole`,
    /// `broken_bonds_bulk`).
    pub broken_bonds_near_hole: u64,
    pub broken_bonds_bulk: u64,
    /// N_cφ/N_c at the first sample at or after 1 s (the paper's Fig 8 reads it over the
    /// first second), overall, near the hole and in the bulk; absent for shorter runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frictional_ratio_at_1s: Option<[f64; 3]>,
    /// Time of the first bond broken in the bulk, s; absent when none broke there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_bulk_failure_s: Option<f64>,
}

/// The active erosion window as rows (first, last) of a time series with times `t` and
/// eroded masses `me`: from the sample before the first removal to the first sample where
/// M_e reaches 90 % of its final value (the end of a run, where the finite number of grains
/// slows erosion, is left out). None when nothing eroded or the window is empty.
pub fn active_window(t: &[f64], me: &[f64]) -> Option<(usize, usize)> {
    let final_me = me.last().copied().unwrap_or(0.0);
    if final_me <= 0.0 {
        return None;
    }
    let first = me.iter().position(|&m| m > 0.0)?;
    let end = me.iter().position(|&m| m >= 0.9 * final_me)?;
    let a = first.saturating_sub(1);
    (t[end] > t[a]).then_some((a, end))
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
    let mut window_rows = None;
    let erosion = hole_surface_m2.map(|area| {
        let (t, me) = (col("time_s"), col("eroded_mass_kg_m"));
        let frac = col("eroded_fraction");
        let grains = col("eroded_grains");
        let (lower, upper) = (col("shear_stress_lower_pa"), col("shear_stress_upper_pa"));
        let last = |name: &str| col(name).last().copied().unwrap_or(0.0);
        let at_1s = t.iter().position(|&x| x >= 1.0 - 1e-9).and_then(|k| {
            let at = |name: &str| col(name).get(k).copied();
            Some([
                at("frictional_ratio")?,
                at("frictional_ratio_near_hole")?,
                at("frictional_ratio_bulk")?,
            ])
        });
        let mut s = ErosionSummary {
            eroded_fraction: frac.last().copied().unwrap_or(0.0),
            eroded_grains: grains.last().copied().unwrap_or(0.0) as u64,
            hole_surface_m2: area,
            broken_bonds_near_hole: last("broken_bonds_near_hole") as u64,
            broken_bonds_bulk: last("broken_bonds_bulk") as u64,
            frictional_ratio_at_1s: at_1s,
            ..Default::default()
        };
        match active_window(&t, &me) {
            Some((a, b)) => {
                window_rows = Some((a, b));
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
    let energy = energy_summary(header, rows, window_rows);
    Summary {
        steps,
        simulated_s,
        wall_s,
        mlups,
        max_mach,
        reynolds,
        erosion,
        energy,
        time_breakdown_s: TimeBreakdown::default(),
    }
}

/// The energy figures of the time series; `window` = (first, last) row of the averaging
/// window, the whole run if None.
fn energy_summary(
    header: &[String],
    rows: &[Vec<f64>],
    window: Option<(usize, usize)>,
) -> EnergySummary {
    let col = |name: &str| column(header, rows, name).unwrap_or_default();
    let last = |name: &str| col(name).last().copied().unwrap_or(0.0);
    let t = col("time_s");
    let mut e = EnergySummary {
        flow_energy_j_m: last("flow_energy_j_m"),
        external_energy_j_m: last("external_energy_j_m"),
        fluid_to_solid_energy_j_m: last("fluid_to_solid_energy_j_m"),
        viscous_energy_j_m: last("viscous_energy_j_m"),
        boundary_viscous_energy_j_m: last("boundary_viscous_energy_j_m"),
        kinetic_energy_change_j_m: last("kinetic_energy_change_j_m"),
        balance_error: last("energy_balance_error"),
        complete_balance_error: last("complete_energy_balance_error"),
        ..Default::default()
    };
    if t.len() < 2 {
        return e;
    }
    let (a, b) = window.unwrap_or((0, t.len() - 1));
    let dt = t[b] - t[a];
    if dt <= 0.0 {
        return e;
    }
    let rate = |name: &str| {
        let c = col(name);
        (c[b] - c[a]) / dt
    };
    e.averaging_window_s = [t[a], t[b]];
    e.lattice = lattice_summary(&col, (a, b));
    e.mean_flow_power_w_m = rate("flow_energy_j_m");
    e.mean_viscous_dissipation_w_m = rate("viscous_energy_j_m");
    e.mean_boundary_dissipation_w_m = rate("boundary_viscous_energy_j_m");
    e.mean_fluid_to_solid_power_w_m = rate("fluid_to_solid_energy_j_m");
    if e.mean_flow_power_w_m != 0.0 {
        e.fluid_to_solid_over_flow_power = e.mean_fluid_to_solid_power_w_m / e.mean_flow_power_w_m;
    }
    e
}

/// The lattice energy summary over rows `a..=b` (see [`LatticeEnergySummary`]); None
/// without a measured sample.
fn lattice_summary(
    col: &dyn Fn(&str) -> Vec<f64>,
    (a, b): (usize, usize),
) -> Option<LatticeEnergySummary> {
    let error = col("lattice_energy_balance_error");
    if !error.iter().any(|v| v.is_finite()) {
        return None;
    }
    let window_mean = |name: &str| {
        let c = col(name);
        mean(c.get(a..=b).unwrap_or(&[]))
    };
    Some(LatticeEnergySummary {
        max_abs_balance_error: error
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0, |m, v| m.max(v.abs())),
        mean_collision_loss_w_m: window_mean("lattice_collision_loss_w_m"),
        mean_collision_return_w_m: window_mean("lattice_collision_return_w_m"),
        mean_open_flux_w_m: window_mean("lattice_open_flux_w_m"),
        mean_link_work_w_m: window_mean("lattice_link_work_w_m"),
        mean_wall_work_w_m: window_mean("lattice_wall_work_w_m"),
        mean_remap_w_m: window_mean("lattice_remap_w_m"),
        mean_energy_rate_w_m: window_mean("lattice_energy_rate_w_m"),
        mean_rounding_w_m: window_mean("lattice_rounding_w_m"),
    })
}

impl Summary {
    /// The short human-readable report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "summary: {} steps, {:.4} s simulated in {:.1} s ({:.0} MLUPS); max Ma {:.3}, Re = Q/ν = {:.2}",
            self.steps, self.simulated_s, self.wall_s, self.mlups, self.max_mach, self.reynolds
        );
        let g = &self.energy;
        s.push_str(&format!(
            "\n  energy: E_F = {:.3e} J/m, E_V = {:.3e} J/m, E_G = {:.3e} J/m, ΔE_k = {:.3e} J/m, balance error {:.2e} (complete {:.2e}); over [{:.3}, {:.3}] s: P_F = {:.3e} W/m, P_V^FB = {:.3e} W/m, I_G/P_F = {:.2e}",
            g.flow_energy_j_m,
            g.viscous_energy_j_m,
            g.fluid_to_solid_energy_j_m,
            g.kinetic_energy_change_j_m,
            g.balance_error,
            g.complete_balance_error,
            g.averaging_window_s[0],
            g.averaging_window_s[1],
            g.mean_flow_power_w_m,
            g.mean_boundary_dissipation_w_m,
            g.fluid_to_solid_over_flow_power
        ));
        if let Some(l) = &g.lattice {
            s.push_str(&format!(
                "; lattice balance error ≤ {:.1e}",
                l.max_abs_balance_error
            ));
        }
        if let (Some(a), Some(b)) = (g.near_grain_fraction_third_d, g.near_grain_fraction_d) {
            s.push_str(&format!(
                "; P_V within d/3 of a grain {:.1} %, within d {:.1} %",
                100.0 * a,
                100.0 * b
            ));
        }
        let (b, f, g) = (
            &self.time_breakdown_s,
            &self.time_breakdown_s.fluid,
            &self.time_breakdown_s.stages,
        );
        if self.wall_s > 0.0 && f.stream_collide_s > 0.0 {
            let pc = |x: f64| 100.0 * x / self.wall_s;
            s.push_str(&format!(
                "\n  wall time: fluid kernel and bounce-back {:.0} %, open sides and force sums {:.0} %, remap {:.0} %, forces {:.0} %, DEM {:.0} %, energy terms {:.0} %, outputs {:.0} %",
                pc(f.stream_collide_s),
                pc(f.boundaries_s),
                pc(g.remap_s),
                pc(g.forces_s),
                pc(g.dem_s),
                pc(g.diagnostics_s),
                pc(b.outputs_s)
            ));
        }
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
            s.push_str(&format!(
                "\n  bonds broken: {} near the hole, {} in the bulk (first at {}){}",
                e.broken_bonds_near_hole,
                e.broken_bonds_bulk,
                e.first_bulk_failure_s
                    .map_or("–".to_string(), |t| format!("{t:.4} s")),
                e.frictional_ratio_at_1s
                    .map(|r| format!(
                        "; N_cφ/N_c at 1 s {:.3} (near the hole {:.3}, bulk {:.3})",
                        r[0], r[1], r[2]
                    ))
                    .unwrap_or_default()
            ));
        }
        s
    }
}
