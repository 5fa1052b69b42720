//! The engine-compatible coupling: YADE's `HydrodynamicsLawLBM` as the paper ran it, on
//! the engine's lattice ([`crate::lbm::shell`]), in SI at its interface.
//!
//! What this adds to the lattice's rules (`../shared/yade/README.md`):
//! * discs seen with r_h = `RadFactor`·r, their velocity and angular velocity at the step;
//! * the force and torque of a step, `2 ρ c² h` and `2 ρ c² h²` times the lattice sums (per
//!   metre of depth), averaged over the last two LB steps and re-applied at every DEM step
//!   until the next LB step;
//! * sub-cycling: an LB step runs at the DEM iterations where `iter % ratio == 0`, except
//!   `iter == ratio` (the LB clock lags the DEM clock by one LB step);
//! * the inlet density 1 + ΔP/(ρ c_s²) with ΔP as the engine's `dP` is at that iteration.
//!
//! [`HarnessRun`] replays the harness's schedule (`../shared/yade/hole_erosion.py`): its
//! ramp of ΔP over `RAMP` LB steps set by a runner every `ratio` DEM iterations after the
//! engine, discs held during it, the held forces after one more DEM iteration.

use crate::dem::{ContactLaw, Dem, Grains, ListedBond, Wall};
use crate::io::yade::{BondEnd, HeldForce, YadeExport};
use crate::lbm::shell::{ShellDisc, ShellLattice, ShellRules, SI_FORCE_FACTOR};

/// The engine's coupling state, SI at the interface.
pub struct EngineCoupling {
    pub lattice: ShellLattice,
    /// Lattice spacing h (m), LB step (s), fluid density (kg/m³).
    pub dx: f64,
    pub dt: f64,
    pub rho_f: f64,
    /// r_h / r.
    pub rad_factor: f64,
    /// Average the force over the last two LB steps (the engine) or not.
    pub two_step_mean: bool,
    /// SI position (m) of lattice node (0, 0): the engine's frame is the harness's, with
    /// node (0, 0) at the origin; a scenario's puts its first fluid row one node above.
    pub origin: [f64; 2],
    /// Last LB step's lattice sums per disc id (force, torque), for the two-step mean.
    last: Vec<([f64; 2], f64)>,
    /// The force (N/m) and torque (N) applied to each disc at every DEM iteration.
    pub force: Vec<[f64; 2]>,
    pub torque: Vec<f64>,
    /// The discs as the lattice sees them (a buffer kept between LB steps).
    seen: Vec<ShellDisc>,
}

/// An [`EngineCoupling`]'s state as a checkpoint keeps it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct EngineSnapshot {
    lattice: crate::lbm::shell::ShellSnapshot,
    last: Vec<([f64; 2], f64)>,
    force: Vec<[f64; 2]>,
    torque: Vec<f64>,
}

/// A disc in SI: centre (m), DEM radius (m), velocity (m/s), angular velocity (rad/s).
#[derive(Clone, Copy, Debug, Default)]
pub struct DiscState {
    /// The disc's id (the engine's body id): the two-step mean follows it across removals.
    pub id: u32,
    pub pos: [f64; 2],
    pub radius: f64,
    pub vel: [f64; 2],
    pub omega: f64,
}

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

    /// Fills `out` with the DEM's grains as they are now (index k = grain k).
    pub fn fill_from_grains(g: &Grains, out: &mut Vec<DiscState>) {
        out.clear();
        out.extend((0..g.len()).map(|k| DiscState {
            id: g.id[k],
            pos: g.pos[k],
            radius: g.radius[k],
            vel: g.vel[k],
            omega: g.omega[k],
        }));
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

    /// The coupling on `lattice` (at rest) with spacing, LB step and fluid density `[h (m),
    /// Δt (s), ρ (kg/m³)]`, r_h/r = `rad_factor`, node (0, 0) at `origin` (m).
    pub fn new(
        lattice: ShellLattice,
        [dx, dt, rho_f]: [f64; 3],
        rad_factor: f64,
        origin: [f64; 2],
    ) -> Self {
        EngineCoupling {
            lattice,
            dx,
            dt,
            rho_f,
            rad_factor,
            two_step_mean: true,
            origin,
            last: Vec::new(),
            force: Vec::new(),
            torque: Vec::new(),
            seen: Vec::new(),
        }
    }

    /// What a checkpoint keeps (the lattice's populations and the two-step mean's last
    /// step); the applied forces are those of the last step.
    pub fn snapshot(&self) -> EngineSnapshot {
        EngineSnapshot {
            lattice: self.lattice.snapshot(),
            last: self.last.clone(),
            force: self.force.clone(),
            torque: self.torque.clone(),
        }
    }

    /// Restores a [`Self::snapshot`] into a coupling built from the same case.
    pub fn restore(&mut self, s: EngineSnapshot) -> anyhow::Result<()> {
        self.lattice.restore(s.lattice)?;
        self.last = s.last;
        self.force = s.force;
        self.torque = s.torque;
        Ok(())
    }

    /// Lattice speed c = h/Δt, m/s.
    pub fn c(&self) -> f64 {
        self.dx / self.dt
    }

    /// One LB step with the discs as they are and the pressure drop ΔP (Pa); updates the
    /// force and torque applied to each disc.
    pub fn lb_step(&mut self, discs: &[DiscState], dp_pa: f64) {
        let c = self.c();
        let cs2 = c * c / 3.0;
        self.lattice
            .set_inlet_density(1.0 + dp_pa / (self.rho_f * cs2));
        let mut seen = std::mem::take(&mut self.seen);
        seen.clear();
        let o = self.origin;
        seen.extend(discs.iter().map(|d| ShellDisc {
            centre: [(d.pos[0] - o[0]) / self.dx, (d.pos[1] - o[1]) / self.dx],
            radius: self.rad_factor * d.radius / self.dx,
            velocity: [d.vel[0] / c, d.vel[1] / c],
            omega: d.omega * self.dt,
        }));
        self.lattice.step(&seen);
        self.seen = seen;
        let f_si = SI_FORCE_FACTOR * self.rho_f * c * c * self.dx;
        let n = discs.len();
        let ids = discs.iter().map(|d| d.id as usize + 1).max().unwrap_or(0);
        if self.last.len() < ids {
            // The engine's first mean is with a zero previous step.
            self.last.resize(ids, ([0.0; 2], 0.0));
        }
        self.force.resize(n, [0.0; 2]);
        self.torque.resize(n, 0.0);
        for (k, d) in discs.iter().enumerate() {
            let (f, m) = (self.lattice.disc_force(k), self.lattice.disc_torque(k));
            let id = d.id as usize;
            let (fm, mm) = if self.two_step_mean {
                let (fp, mp) = self.last[id];
                ([0.5 * (f[0] + fp[0]), 0.5 * (f[1] + fp[1])], 0.5 * (m + mp))
            } else {
                (f, m)
            };
            self.last[id] = (f, m);
            self.force[k] = [f_si * fm[0], f_si * fm[1]];
            self.torque[k] = f_si * self.dx * mm;
        }
    }

    /// Flow rate through column i (m²/s per metre of depth, i.e. m³/s per m), from the
    /// velocities of the last step as the engine saves them.
    pub fn column_flow_rate(&self, i: usize) -> f64 {
        self.lattice.column_flow_rate(i) * self.c() * self.dx
    }
}

/// Whether the engine runs an LB step at DEM iteration `iter` (sub-cycling with the lag).
pub fn lb_step_at(iter: u64, ratio: u64) -> bool {
    iter.is_multiple_of(ratio) && iter != ratio
}

/// LB steps the engine ran during DEM iterations 0..`iters` (the harness's `lb_steps`).
pub fn lb_steps_before(iters: u64, ratio: u64) -> u64 {
    if iters == 0 {
        return 0;
    }
    let n = (iters - 1) / ratio + 1;
    if iters > ratio {
        n - 1
    } else {
        n
    }
}

/// The harness's ramp runner (a `PyRunner` every `ratio` DEM iterations, after the engine):
/// at those iterations it sets ΔP = DP·min(1, lb_steps/RAMP); None elsewhere.
pub fn ramp_runner(iter: u64, ratio: u64, ramp: u64, dp_full: f64) -> Option<f64> {
    (ramp > 0 && iter > 0 && iter.is_multiple_of(ratio))
        .then(|| dp_full * (lb_steps_before(iter, ratio) as f64 / ramp as f64).min(1.0))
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
