//! Fully resolved coupling of grains and fluid (SCIENCE.md §2): each grain covers the
//! lattice nodes inside its hydrodynamic radius r_h = ratio × r; the fluid sees it as a
//! moving no-slip boundary (Ladd's bounce-back carrying the local surface velocity
//! V + ω × (x − X)), and the grain feels the momentum exchanged on its links plus the
//! momentum of the nodes it covers and uncovers ([`crate::lbm::Solver::update_obstacles`]).
//! No drag law, no fluid–solid parameter.
//!
//! Stages of one fluid step ([`crate::simulation::Simulation::step`]): remap the grains
//! (`map_grains`), stream and collide, hand the hydrodynamic force and torque to the grains
//! (`transfer_forces`), then the DEM substeps with that force held constant.
//!
//! The solid map is rebuilt over the whole lattice at every step (simple, O(nodes)); only
//! the grains' bounding boxes change, which a later optimisation can exploit.

use crate::dem::{Dem, Grains};
use crate::lbm::{Real, Solver, SolverError, FLUID};
use crate::units::Units;

/// The coupling's fixed data.
#[derive(Clone, Debug)]
pub struct Coupling {
    pub units: Units,
    /// SI position of node (0, 0), m.
    pub first_node_m: [f64; 2],
    /// r_h / r.
    pub radius_ratio: f64,
    /// Solid map of the fixed obstacles (owners 0..n_fixed), the base of every remap.
    pub fixed_solid: Vec<u32>,
    pub n_fixed: usize,
    pub nx: usize,
    pub ny: usize,
}

impl Coupling {
    /// Lattice coordinates of an SI point (node (x, y) is at (x, y)).
    fn to_lattice(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.first_node_m[0]) / self.units.h,
            (p[1] - self.first_node_m[1]) / self.units.h,
        ]
    }

    /// Stage "remap": grain k owns the nodes strictly inside its hydrodynamic radius (owner
    /// n_fixed + k); moves the fluid's obstacles accordingly. Returns the momentum (lattice
    /// units) each owner gained from covered and uncovered nodes.
    pub fn map_grains<T: Real>(
        &self,
        fluid: &mut Solver<T>,
        grains: &Grains,
    ) -> Result<Vec<[f64; 2]>, SolverError> {
        let mut solid = self.fixed_solid.clone();
        let h = self.units.h;
        let centers: Vec<[f64; 2]> = grains.pos.iter().map(|&p| self.to_lattice(p)).collect();
        for (k, c) in centers.iter().enumerate() {
            let r = self.radius_ratio * grains.radius[k] / h;
            let (x0, x1) = (
                (c[0] - r).floor().max(0.0) as usize,
                ((c[0] + r).ceil().max(0.0) as usize).min(self.nx - 1),
            );
            let (y0, y1) = (
                (c[1] - r).floor().max(0.0) as usize,
                ((c[1] + r).ceil().max(0.0) as usize).min(self.ny - 1),
            );
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                    if dx * dx + dy * dy < r * r && solid[y * self.nx + x] == FLUID {
                        solid[y * self.nx + x] = (self.n_fixed + k) as u32;
                    }
                }
            }
        }
        let (dt, n_fixed) = (self.units.dt, self.n_fixed);
        let vel: Vec<[f64; 2]> = grains
            .vel
            .iter()
            .map(|v| [v[0] * dt / h, v[1] * dt / h])
            .collect();
        let omega: Vec<f64> = grains.omega.iter().map(|w| w * dt).collect();
        let surface = |owner: u32, p: [f64; 2]| {
            let o = owner as usize;
            if o < n_fixed {
                return [0.0, 0.0];
            }
            let k = o - n_fixed;
            let (c, v, w) = (centers[k], vel[k], omega[k]);
            [v[0] - w * (p[1] - c[1]), v[1] + w * (p[0] - c[0])]
        };
        let impulse = fluid.update_obstacles(solid, n_fixed + grains.len(), surface)?;
        let mut all_centers = vec![[0.0; 2]; n_fixed];
        all_centers.extend_from_slice(&centers);
        fluid.set_obstacle_centers(all_centers);
        Ok(impulse)
    }

    /// Stage "hydrodynamic forces → grains": the momentum exchanged in the last fluid step
    /// plus the remap impulse, in SI per metre of depth, becomes each grain's external force
    /// and torque for the DEM substeps that follow.
    pub fn transfer_forces<T: Real>(&self, fluid: &Solver<T>, dem: &mut Dem, impulse: &[[f64; 2]]) {
        let u = &self.units;
        for k in 0..dem.grains.len() {
            let o = self.n_fixed + k;
            let f = fluid.obstacle_force(o);
            let j = impulse.get(o).copied().unwrap_or([0.0; 2]);
            let force = [u.force_to_si(f[0] + j[0]), u.force_to_si(f[1] + j[1])];
            // Torque per depth: a force times a length.
            dem.set_external(k, force, u.force_to_si(fluid.obstacle_torque(o)) * u.h);
        }
    }
}
