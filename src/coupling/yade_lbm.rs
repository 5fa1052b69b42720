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

use crate::io::yade::{HeldForce, YadeExport};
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
    /// Last LB step's lattice sums per disc (force, torque), for the two-step mean.
    last: Vec<([f64; 2], f64)>,
    /// The force (N/m) and torque (N) applied to each disc at every DEM iteration.
    pub force: Vec<[f64; 2]>,
    pub torque: Vec<f64>,
}

/// A disc in SI: centre (m), DEM radius (m), velocity (m/s), angular velocity (rad/s).
#[derive(Clone, Copy, Debug, Default)]
pub struct DiscState {
    pub pos: [f64; 2],
    pub radius: f64,
    pub vel: [f64; 2],
    pub omega: f64,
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
        Ok(EngineCoupling {
            lattice: ShellLattice::new(e.nx, e.ny, tau, wall_rows, rules),
            dx: e.dx,
            dt,
            rho_f,
            rad_factor: e.rad_factor()?,
            two_step_mean: true,
            last: Vec::new(),
            force: Vec::new(),
            torque: Vec::new(),
        })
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
        let seen: Vec<ShellDisc> = discs
            .iter()
            .map(|d| ShellDisc {
                centre: [d.pos[0] / self.dx, d.pos[1] / self.dx],
                radius: self.rad_factor * d.radius / self.dx,
                velocity: [d.vel[0] / c, d.vel[1] / c],
                omega: d.omega * self.dt,
            })
            .collect();
        self.lattice.step(&seen);
        let f_si = SI_FORCE_FACTOR * self.rho_f * c * c * self.dx;
        let n = discs.len();
        if self.last.len() != n {
            // The engine's first mean is with a zero previous step.
            self.last = vec![([0.0; 2], 0.0); n];
        }
        self.force.resize(n, [0.0; 2]);
        self.torque.resize(n, 0.0);
        for k in 0..n {
            let (f, m) = (self.lattice.disc_force(k), self.lattice.disc_torque(k));
            let (fm, mm) = if self.two_step_mean {
                let (fp, mp) = self.last[k];
                ([0.5 * (f[0] + fp[0]), 0.5 * (f[1] + fp[1])], 0.5 * (m + mp))
            } else {
                (f, m)
            };
            self.last[k] = (f, m);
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
    let discs: Vec<DiscState> = e
        .discs
        .iter()
        .map(|d| DiscState {
            pos: d.pos,
            radius: d.radius,
            ..Default::default()
        })
        .collect();
    // The harness: dP = 0 at the first LB step (iteration 0); a runner every `ratio`
    // iterations, after the engine, sets dP = DP·min(1, lb_steps/RAMP); the ramp ends once
    // RAMP + 1 LB steps ran, dP = DP, and one more DEM iteration gives the held forces.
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
        if ramp > 0 && iter > 0 && iter.is_multiple_of(r) {
            dp = dp_full * (lb_steps_before(iter, r) as f64 / ramp as f64).min(1.0);
        }
        if iter + 1 == last_iter {
            dp = dp_full;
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
