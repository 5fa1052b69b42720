//! The simulation: owns the fluid (and, in later stages of the project, the grains and the
//! coupling state). [`Simulation::step`] is the explicit list of stages of one time step.
//! An uncoupled fluid run, as now, is the same pipeline with no grains attached.

use crate::lbm::{Real, Solver};
use crate::scenario::Resolved;

/// A running simulation.
pub struct Simulation<T: Real> {
    pub resolved: Resolved,
    pub fluid: Solver<T>,
}

impl<T: Real> Simulation<T> {
    /// Builds the lattice from a resolved scenario, fluid at its initial state.
    pub fn new(resolved: Resolved) -> anyhow::Result<Self> {
        let mut fluid = Solver::<T>::new(resolved.solver_config())?;
        let (rho, u) = (resolved.initial_density, resolved.initial_velocity_lattice);
        fluid.initialize(|_, _| (rho, u));
        Ok(Simulation { resolved, fluid })
    }

    /// One time step. Stages:
    /// 1. fluid: stream and collide, then the boundary passes (walls and obstacles by
    ///    bounce-back, with the momentum exchanged on each link → hydrodynamic forces).
    pub fn step(&mut self) {
        self.fluid.step();
    }

    /// Advances `n` steps. Without grains the fluid may fuse pairs of steps (bit-identical
    /// to single steps, see `Solver::run`).
    pub fn advance(&mut self, n: u64) {
        self.fluid.run(n);
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.fluid.steps()
    }

    /// Physical time, s.
    pub fn time_s(&self) -> f64 {
        self.fluid.steps() as f64 * self.resolved.units.dt
    }
}
