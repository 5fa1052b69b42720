//! The simulation: owns the fluid and the grains (and, with the coupling stage, the
//! coupling state). [`Simulation::step`] is the explicit list of stages of one time step.
//! A fluid-only run is the same pipeline with no grains attached.

use crate::dem::Dem;
use crate::lbm::{Real, Solver};
use crate::scenario::grains::build_dem;
use crate::scenario::Resolved;

/// A running simulation.
pub struct Simulation<T: Real> {
    pub resolved: Resolved,
    pub fluid: Solver<T>,
    /// The grains, if the scenario has any. Not yet coupled to the fluid: both advance on
    /// the same clock, each on its own (the coupling is the next stage of the project).
    pub grains: Option<Dem>,
    /// Bonds made at the start.
    pub initial_bonds: usize,
}

impl<T: Real> Simulation<T> {
    /// Builds the lattice (fluid at its initial state) and the grains (assembly generated
    /// or loaded, bonded if asked) from a resolved scenario.
    pub fn new(resolved: Resolved) -> anyhow::Result<Self> {
        let mut fluid = Solver::<T>::new(resolved.solver_config())?;
        let (rho, u) = (resolved.initial_density, resolved.initial_velocity_lattice);
        fluid.initialize(|_, _| (rho, u));
        let grains = match &resolved.grains {
            Some(g) => Some(build_dem(g, &resolved.disks)?.0),
            None => None,
        };
        let initial_bonds = grains.as_ref().map_or(0, |g| g.contact_counts().bonded);
        Ok(Simulation {
            resolved,
            fluid,
            grains,
            initial_bonds,
        })
    }

    /// DEM substeps per fluid step.
    fn substeps(&self) -> u64 {
        self.resolved
            .derived
            .grains
            .as_ref()
            .map_or(1, |g| g.substeps)
    }

    /// One time step. Stages:
    /// 1. fluid: stream and collide, then the boundary passes (walls and obstacles by
    ///    bounce-back, with the momentum exchanged on each link → hydrodynamic forces);
    /// 2. grains: `substeps` DEM steps (contacts, bonds, velocity Verlet).
    pub fn step(&mut self) {
        self.fluid.step();
        let n = self.substeps();
        if let Some(dem) = &mut self.grains {
            dem.run(n);
        }
    }

    /// Advances `n` steps. Without grains the fluid may fuse pairs of steps (bit-identical
    /// to single steps, see `Solver::run`).
    pub fn advance(&mut self, n: u64) {
        if self.grains.is_none() {
            self.fluid.run(n);
        } else {
            for _ in 0..n {
                self.step();
            }
        }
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
