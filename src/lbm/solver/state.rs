//! The solver's state: what a checkpoint keeps ([`SolverState`]), initial conditions, and
//! reading and writing populations.

use super::layout::Layout;
use super::link_types::OpenRamp;
use super::{Solver, SolverError};
use crate::lbm::boundary::RigidMotion;
use crate::lbm::collide::equilibrium_shifted;
use crate::lbm::lattice::W;
use crate::lbm::real::Real;

/// What a checkpoint keeps of a solver: everything that is not rebuilt from its
/// configuration (the links are rebuilt from the solid map, in the same order).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SolverState {
    /// The population storage f − w, as f64 (exact for f32 storage too).
    pub f: Vec<f64>,
    pub layout: Layout,
    pub steps: u64,
    pub solid: Vec<u32>,
    pub n_obstacles: usize,
    /// The obstacles' rigid motion (their surface velocities on the links).
    pub motion: Vec<RigidMotion>,
    pub refill_debt: f64,
    pub link_damping: Vec<[f64; 4]>,
    pub ramp: OpenRamp,
}

impl<T: Real> Solver<T> {
    /// The state a checkpoint keeps (see [`SolverState`]).
    pub fn state(&self) -> SolverState {
        SolverState {
            f: self.f.iter().map(|v| v.to_f64()).collect(),
            layout: self.layout,
            steps: self.steps,
            solid: self.solid.clone(),
            n_obstacles: self.n_obstacles,
            motion: self.motion.clone(),
            refill_debt: self.refill_debt,
            link_damping: self.link_damping.clone(),
            ramp: self.ramp,
        }
    }

    /// Puts a solver built from the same configuration back into a checkpointed state;
    /// the next steps are then bit-identical to those the checkpointed solver would have
    /// taken.
    pub fn restore(&mut self, st: SolverState) -> Result<(), SolverError> {
        if st.f.len() != self.f.len() || st.solid.len() != self.solid.len() {
            return Err(SolverError::SolidLength(st.solid.len(), self.solid.len()));
        }
        self.solid = st.solid;
        self.n_obstacles = st.n_obstacles;
        if st.motion.len() > st.n_obstacles {
            return Err(SolverError::OwnerOutOfRange(
                st.motion.len() as u32,
                st.n_obstacles,
            ));
        }
        self.motion = st.motion;
        self.build_links()?;
        self.forces = vec![[0.0; 2]; self.n_obstacles + 4];
        self.torques = vec![0.0; self.n_obstacles];
        for (dst, src) in self.f.iter_mut().zip(st.f) {
            *dst = T::from_f64(src);
        }
        self.layout = st.layout;
        self.steps = st.steps;
        self.refill_debt = st.refill_debt;
        self.link_damping = st.link_damping;
        self.ramp = st.ramp;
        Ok(())
    }

    /// Sets every interior node to the equilibrium of the density and velocity returned by
    /// `state(x, y)` (lattice units). The velocity is the physical one: under Guo forcing the
    /// stored momentum is ρu − F/2.
    pub fn initialize(&mut self, state: impl Fn(usize, usize) -> (f64, [f64; 2])) {
        let g = self.grid;
        for y in 0..g.ny {
            for x in 0..g.nx {
                let (rho, u) = state(x, y);
                let u_raw = [
                    u[0] - 0.5 * self.body_force[0] / rho,
                    u[1] - 0.5 * self.body_force[1] / rho,
                ];
                self.set_populations(x, y, &equilibrium_shifted(rho, u_raw).map(|gi| gi));
            }
        }
    }

    /// Writes the shifted incoming populations g_i = f_i − w_i of node (x, y).
    pub fn set_populations(&mut self, x: usize, y: usize, g: &[f64; 9]) {
        let cell = self.grid.idx(x as isize, y as isize);
        for (i, gi) in g.iter().enumerate() {
            let k = self.layout.incoming(&self.grid, cell, i);
            self.f[k] = T::from_f64(*gi);
        }
    }

    /// The stored incoming populations f_i − w_i of the interior nodes of row `y`, one
    /// slice per direction i, indexed by x (0..nx): for passes over the whole fluid.
    pub fn row_populations(&self, y: usize) -> [&[T]; 9] {
        let g = &self.grid;
        let first = g.idx(0, y as isize);
        std::array::from_fn(|i| {
            let start = self.layout.incoming(g, first, i);
            &self.f[start..start + g.nx]
        })
    }

    /// Full incoming (pre-collision) populations f_i of interior node (x, y).
    pub fn populations(&self, x: usize, y: usize) -> [f64; 9] {
        let cell = self.grid.idx(x as isize, y as isize);
        std::array::from_fn(|i| self.f[self.layout.incoming(&self.grid, cell, i)].to_f64() + W[i])
    }
}
