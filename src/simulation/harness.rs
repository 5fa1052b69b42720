//! The YADE harness's runs replayed on its export (`../shared/yade/hole_erosion.py`): the
//! engine-compatible coupling ([`crate::coupling::yade_lbm`]) and erosim's DEM built from
//! the export's discs, bonds and keys, the held ramp and the free coupled run on the
//! harness's schedule. Above both the coupling and `io::yade`, which it joins.

use crate::coupling::yade_lbm::{
    lb_step_at, lb_steps_before, ramp_runner, DiscState, EngineCoupling,
};
use crate::dem::{ContactLaw, Dem, Grains, ListedBond, Wall};
use crate::io::yade::{BondEnd, HeldForce, YadeExport};
use crate::lbm::shell::{ShellLattice, ShellRules};

impl DiscState {
    /// The discs of an export as they start, at rest.
    pub fn of_export(e: &YadeExport) -> Vec<DiscState> {
        e.discs
            .iter()
            .map(|d| DiscState {
                id: d.id,
                pos: d.pos,
                radius: d.radius,
                ..Default::default()
            })
            .collect()
    }
}

impl EngineCoupling {
    /// The engine's lattice of an export (at rest), with `rules`.
    pub fn from_export(e: &YadeExport, rules: ShellRules) -> anyhow::Result<Self> {
        let tau = e.param("TAU")?;
        let nu = e.param("NU")?;
        let rho_f = e.param("RHOF")?;
        // The engine's walls: boxes of half thickness t/4 centred at t/4 and t + H + t/4,
        // solid where j ≤ (y_centre + t/4)/h and j ≥ (y_centre − t/4)/h; `halfWallthickness`
        // is the smallest box extent, t/4.
        let (t, h) = (e.t_wall, e.height);
        let wall_rows = [t / e.dx, (t + h) / e.dx];
        let dt = (tau - 0.5) / 3.0 * e.dx * e.dx / nu;
        if ((dt - e.dt_lb) / e.dt_lb).abs() > 1e-5 {
            anyhow::bail!(
                "{}: the LB step from TAU, NU and dx ({dt:e} s) is not the engine's ({:e} s)",
                e.dir.display(),
                e.dt_lb
            );
        }
        Ok(EngineCoupling::new(
            ShellLattice::new(e.nx, e.ny, tau, wall_rows, rules),
            [e.dx, dt, rho_f],
            e.rad_factor()?,
            [0.0; 2],
        ))
    }
}

/// What a held ramp of the harness gives: the forces after it, and the flow rate at the
/// engine's save.
pub struct HeldRamp {
    pub forces: Vec<HeldForce>,
    /// LB steps run (ramp + 1).
    pub lb_steps: u64,
    /// Flow rate through each column (m²/s) at LB step `flow_step`.
    pub flow_rate: Vec<f64>,
    pub flow_step: u64,
    /// Wall time of the LB steps, s.
    pub wall_s: f64,
}

/// The harness's held ramp on its export: ΔP from 0 to `DP` over `RAMP` LB steps, the
/// discs held, then one DEM iteration; the flow rate is taken after LB step `flow_step`.
pub fn held_ramp(
    e: &YadeExport,
    rules: ShellRules,
    two_step_mean: bool,
    flow_step: u64,
) -> anyhow::Result<HeldRamp> {
    let mut cpl = EngineCoupling::from_export(e, rules)?;
    cpl.two_step_mean = two_step_mean;
    let ramp = e.ramp_lb_steps()?;
    let dp_full = e.param("DP")?;
    let r = e.ratio;
    let discs = DiscState::of_export(e);
    // The harness: dP = 0 at the first LB step (iteration 0), then its ramp runner; the ramp
    // ends once RAMP + 1 LB steps ran, and one more DEM iteration (no LB step: it is ≡ 1
    // mod ratio) gives the held forces.
    let mut dp = if ramp > 0 { 0.0 } else { dp_full };
    let last_iter = 1 + (ramp + 1) * r;
    let mut flow_rate = Vec::new();
    let t0 = std::time::Instant::now();
    for iter in 0..=last_iter {
        if lb_step_at(iter, r) {
            cpl.lb_step(&discs, dp);
            if cpl.lattice.steps() == flow_step {
                flow_rate = (0..e.nx).map(|i| cpl.column_flow_rate(i)).collect();
            }
        }
        if let Some(p) = ramp_runner(iter, r, ramp, dp_full) {
            dp = p;
        }
    }
    let forces = e
        .discs
        .iter()
        .enumerate()
        .map(|(k, d)| HeldForce {
            id: d.id,
            force: cpl.force[k],
            torque: cpl.torque[k],
        })
        .collect();
    Ok(HeldRamp {
        forces,
        lb_steps: cpl.lattice.steps(),
        flow_rate,
        flow_step,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The DEM of an export: its discs (density `RHOS`), the walls the harness's discs touch
/// (bottom y = t, top y = t + H, inlet x = t: walls 0, 1, 2), the contact law of its keys
/// (`KND`, `KSKN`, `FRIC`), the harness's damping and bond moment ([`YadeExport::dem_rules`]),
/// exactly its bonds.
pub fn dem_of_export(e: &YadeExport) -> anyhow::Result<Dem> {
    let mut grains = Grains::new();
    let rho_s = e.param("RHOS")?;
    for (k, d) in e.discs.iter().enumerate() {
        if d.id as usize != k {
            anyhow::bail!(
                "{}: assembly.csv ids must be 0, 1, 2, … in order (row {} has id {})",
                e.dir.display(),
                k + 1,
                d.id
            );
        }
        grains.push(d.pos, d.radius, rho_s, false);
    }
    let t = e.t_wall;
    let walls = vec![
        Wall::new([0.0, t], [0.0, 1.0]),
        Wall::new([0.0, t + e.height], [0.0, -1.0]),
        Wall::new([t, 0.0], [1.0, 0.0]),
    ];
    let rules = e.dem_rules()?;
    let law = ContactLaw {
        kn_per_d: e.param("KND")?,
        ks_over_kn: e.param("KSKN")?,
        tan_friction: e.param("FRIC")?.to_radians().tan(),
        cohesion_n_per_d: 0.0,
        cohesion_s_per_d: 0.0,
        damping_ratio: 0.0,
        bond_rolling_ratio: rules.bond_rolling_ratio,
        bond_rolling_strength: None,
        bond_rolling_eta: rules.bond_rolling_eta,
        wall_cohesion_per_d: None,
    };
    let r_max = e.discs.iter().map(|d| d.radius).fold(0.0, f64::max);
    let mut dem = Dem::new(grains, walls, law);
    dem.dt = e.dem_dt;
    dem.local_damping = rules.local_damping;
    let listed: Vec<ListedBond> = e
        .bonds
        .iter()
        .map(|b| {
            let (other, wall) = match b.b {
                BondEnd::Disc(id) => (id, false),
                BondEnd::BottomWall => (0, true),
                BondEnd::TopWall => (1, true),
            };
            ListedBond {
                a: b.a,
                b: other,
                wall,
                cohesion: b.cohesion_n,
            }
        })
        .collect();
    // The harness bonds pairs with a gap below 10⁻³ (r₁ + r₂).
    let missing = dem.bond_listed(&listed, 2e-3 * r_max * 1.01);
    if !missing.is_empty() {
        anyhow::bail!(
            "{}: {} bonds of bonds.csv join discs that are not within the harness's gap (first: {:?})",
            e.dir.display(),
            missing.len(),
            missing[0]
        );
    }
    Ok(dem)
}

/// One sample of a free run, as the harness's `eroded_mass.csv` has it.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct FreeSample {
    pub lb_step: u64,
    pub time_s: f64,
    /// Time since the discs were released, s.
    pub time_since_release_s: f64,
    pub dp_pa: f64,
    pub n_eroded: usize,
    pub me_over_m0: f64,
    pub intact_bonds: usize,
    /// Active contacts N_c (bonded or frictional) and frictional ones N_cφ (paper Fig 8:
    /// N_cφ/N_c).
    pub contacts: usize,
    pub frictional_contacts: usize,
    pub max_speed_m_s: f64,
    /// Largest |u|/c_s over the fluid nodes of the last LB step before the sample (the
    /// engine's own "Mach" is |u|/c, √3 times smaller).
    pub max_mach: f64,
    /// Flow rate through the removal line (the middle of the particle-free buffer), m²/s
    /// (m³/s per metre of depth).
    pub flow_rate_m2_s: f64,
    /// Reynolds numbers Q/ν and u_max·d_h/ν (u_max the largest fluid speed, d_h the
    /// clear hole's initial width).
    pub reynolds_q: f64,
    pub reynolds_umax_dh: f64,
}

/// The harness's coupled run on its export (`RAMP`, `HOLD`, `LBSTEPS`, `SAMPLES`,
/// `ERODE_EVERY`, `DP` from `setup.json`, `lb_steps` overriding `LBSTEPS` when given), with
/// erosim's DEM under the engine-compatible coupling: the ramp (discs held with `HOLD` = 1),
/// then the free phase; discs past the removal line are removed every `ERODE_EVERY` LB
/// steps. Returns a sample at the end of the ramp and every `LBSTEPS/SAMPLES` LB steps.
pub fn free_run(
    e: &YadeExport,
    rules: ShellRules,
    two_step_mean: bool,
    lb_steps: Option<u64>,
    mut progress: impl FnMut(&FreeSample),
) -> anyhow::Result<Vec<FreeSample>> {
    let mut cpl = EngineCoupling::from_export(e, rules)?;
    cpl.two_step_mean = two_step_mean;
    let mut dem = dem_of_export(e)?;
    let ramp = e.ramp_lb_steps()?;
    let hold = e.param("HOLD")? != 0.0;
    let free_steps = match lb_steps {
        Some(n) => n,
        None => e.param("LBSTEPS")? as u64,
    };
    let samples = (e.param("SAMPLES")? as u64).max(1);
    let erode_every = e.param("ERODE_EVERY")? as u64 * e.ratio;
    let dp_full = e.param("DP")?;
    let r = e.ratio;
    let mass0 = e.mass0_kg_per_m;
    let mut dp = if ramp > 0 { 0.0 } else { dp_full };
    let mut eroded = (0usize, 0.0f64);
    let mut out = Vec::new();
    let chunk = (free_steps / samples).max(1);
    let mut release: Option<(u64, f64)> = if ramp == 0 { Some((0, 0.0)) } else { None };
    let mut next_sample = if ramp == 0 { chunk } else { ramp + 1 };
    let end = if ramp > 0 { ramp + 1 } else { 0 } + free_steps;
    let mut iter = 0u64;
    let mut discs: Vec<DiscState> = Vec::new();
    let dem_dt = e.dem_dt;
    let i_removal = ((e.removal_x / e.dx).round() as usize).min(e.nx - 1);
    let nu = e.param("NU")?;
    let d_h = e.hole_y[1] - e.hole_y[0];
    loop {
        let lb_done = lb_steps_before(iter, r);
        if lb_done >= next_sample.min(end) {
            let t = iter as f64 * dem_dt;
            let g = &dem.grains;
            let counts = dem.contact_counts();
            let s = FreeSample {
                lb_step: lb_done,
                time_s: t,
                time_since_release_s: release.map_or(0.0, |(_, t0)| t - t0),
                dp_pa: dp,
                n_eroded: eroded.0,
                me_over_m0: eroded.1 / mass0,
                intact_bonds: counts.bonded,
                contacts: counts.contacts,
                frictional_contacts: counts.frictional,
                max_speed_m_s: g.vel.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max),
                max_mach: cpl.lattice.max_fluid_speed() * 3f64.sqrt(),
                flow_rate_m2_s: cpl.column_flow_rate(i_removal),
                reynolds_q: cpl.column_flow_rate(i_removal) / nu,
                reynolds_umax_dh: cpl.lattice.max_fluid_speed() * cpl.c() * d_h / nu,
            };
            progress(&s);
            out.push(s);
            if release.is_none() {
                release = Some((lb_done, t));
                dp = dp_full;
                next_sample = lb_done + chunk;
            } else {
                next_sample += chunk;
            }
            if lb_done >= end {
                break;
            }
        }
        let held = release.is_none() && hold;
        if lb_step_at(iter, r) {
            let g = &dem.grains;
            DiscState::fill_from_grains(g, &mut discs);
            cpl.lb_step(&discs, dp);
            for k in 0..discs.len() {
                dem.set_external(k, cpl.force[k], cpl.torque[k]);
            }
        }
        if !held {
            dem.step();
        }
        if iter > 0 && iter.is_multiple_of(erode_every) {
            let gone: Vec<u32> = (0..dem.grains.len())
                .filter(|&k| dem.grains.pos[k][0] > e.removal_x)
                .map(|k| dem.grains.id[k])
                .collect();
            for id in &gone {
                let k = dem.grains.index(*id).expect("present");
                eroded.0 += 1;
                eroded.1 += dem.grains.mass[k];
            }
            if !gone.is_empty() {
                dem.remove_grains(&gone);
            }
        }
        if let Some(p) = ramp_runner(iter, r, ramp, dp_full).filter(|_| release.is_none()) {
            dp = p;
        }
        iter += 1;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_cycling_lags_one_lb_step() {
        // Ratio 6: LB steps at iterations 0, 12, 18, …; none at 6.
        let at: Vec<u64> = (0..25).filter(|&i| lb_step_at(i, 6)).collect();
        assert_eq!(at, vec![0, 12, 18, 24]);
        // The harness's count: iterations 0..n−1.
        assert_eq!(lb_steps_before(1, 6), 1);
        assert_eq!(lb_steps_before(7, 6), 1);
        assert_eq!(lb_steps_before(13, 6), 2);
        assert_eq!(lb_steps_before(19, 6), 3);
        for n in 1..200 {
            assert_eq!(
                lb_steps_before(n, 6),
                (0..n).filter(|&i| lb_step_at(i, 6)).count() as u64
            );
        }
    }
}
