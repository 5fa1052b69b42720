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
//! `simulation::harness` replays the harness's schedule (`../shared/yade/hole_erosion.py`): its
//! ramp of ΔP over `RAMP` LB steps set by a runner every `ratio` DEM iterations after the
//! engine, discs held during it, the held forces after one more DEM iteration.

use crate::dem::Grains;
use crate::lbm::shell::{ShellDisc, ShellLattice, SI_FORCE_FACTOR};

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
