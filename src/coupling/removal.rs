//! Grains removed (eroded): their nodes become fluid moving at the grain's last velocity,
//! the energy left there is booked, and the remaining owners are renumbered as the grains
//! were, so the remap that follows stays local.

use super::motion::renumbered;
use super::Coupling;
use crate::lbm::{Real, RigidMotion, Solver, SolverError, FLUID};

impl Coupling {
    /// The grains were removed from the DEM with `mapping` (each grain index at the last
    /// remap to its new index, none for a removed grain; `Dem::remove_grains`): their nodes
    /// become fluid moving at the grain's last velocity (the grain's momentum leaves with
    /// it), the kinetic and compression energy of that fluid is added to
    /// `removal_energy_j_m`, and the remaining owners are renumbered, so no momentum of a
    /// removed grain lands on another. Without a usable history (no remap yet, or a mapping
    /// of other grains), the stamps are forgotten and the next remap is whole.
    pub fn remove<T: Real>(
        &mut self,
        mapping: &[Option<usize>],
        fluid: &mut Solver<T>,
    ) -> Result<(), SolverError> {
        if mapping.is_empty()
            || self.stamps.len() != mapping.len()
            || self.motion.0.len() != mapping.len()
            || self.last.0.len() != mapping.len()
        {
            self.stamps.clear();
            return Ok(());
        }
        let changes = self.uncover_removed(mapping);
        // The removed grains' nodes move at their last velocity.
        let (stamps, motion, units) = (&self.stamps, &self.motion, &self.units);
        let surface: Vec<RigidMotion> = (0..mapping.len())
            .map(|k| {
                let v = motion.0[k];
                RigidMotion {
                    center: stamps[k].center,
                    velocity: [
                        units.velocity_to_lattice(v[0]),
                        units.velocity_to_lattice(v[1]),
                    ],
                    omega: units.angular_velocity_to_lattice(motion.1[k]),
                    prescribed: false,
                }
            })
            .collect();
        fluid.update_obstacle_nodes(&changes, surface)?;
        let mut energy = 0.0;
        for &(j, o) in &changes {
            if o == FLUID {
                let m = fluid.moments(j as usize % self.nx, j as usize / self.nx);
                energy += 0.5 * m.rho * (m.u[0] * m.u[0] + m.u[1] * m.u[1])
                    + crate::lbm::macroscopic::compression_energy(m.rho);
            }
        }
        self.removal_energy_j_m += self.units.energy_to_si(energy);
        self.renumber(mapping, fluid)
    }

    /// Frees the removed grains' nodes (and their bridges) in the map; returns the changes.
    fn uncover_removed(&mut self, mapping: &[Option<usize>]) -> Vec<(u32, u32)> {
        let mut changes: Vec<(u32, u32)> = Vec::new();
        for (k, m) in mapping.iter().enumerate() {
            if m.is_some() {
                continue;
            }
            let s = self.stamps[k];
            for y in s.y.0..=s.y.1 {
                for x in s.x.0..=s.x.1 {
                    let j = y * self.nx + x;
                    if self.map[j] == k as u32 {
                        self.map[j] = FLUID;
                        changes.push((j as u32, FLUID));
                    }
                }
            }
        }
        for &(j, o) in &self.bridges {
            if mapping.get(o as usize).is_some_and(|m| m.is_none()) && self.map[j] == o {
                self.map[j] = FLUID;
                changes.push((j as u32, FLUID));
            }
        }
        changes
    }

    /// Renumbers the owners, stamps, bridges and motions after a removal.
    fn renumber<T: Real>(
        &mut self,
        mapping: &[Option<usize>],
        fluid: &mut Solver<T>,
    ) -> Result<(), SolverError> {
        let n = mapping.iter().filter(|m| m.is_some()).count();
        let relabel: Vec<u32> = mapping
            .iter()
            .map(|m| m.map_or(FLUID, |k| k as u32))
            .collect();
        fluid.relabel_obstacles(&relabel, n)?;
        for o in self.map.iter_mut() {
            if *o != FLUID {
                *o = relabel[*o as usize];
            }
        }
        self.bridges = self
            .bridges
            .iter()
            .filter(|&&(_, o)| relabel[o as usize] != FLUID)
            .map(|&(j, o)| (j, relabel[o as usize]))
            .collect();
        let (mut stamps, mut ids, mut pos, mut theta) = (
            vec![self.stamps[0]; n],
            vec![0; n],
            vec![[0.0; 2]; n],
            vec![0.0; n],
        );
        for (k, m) in mapping.iter().enumerate() {
            if let Some(i) = *m {
                // Restamped at the next remap (margin 0): nodes the removed grains freed may
                // lie inside their circles.
                stamps[i] = self.stamps[k].reset();
                ids[i] = self.last.0[k];
                pos[i] = self.last.1[k];
                theta[i] = self.last.2[k];
            }
        }
        self.stamps = stamps;
        self.last = (ids, pos, theta);
        // The per-grain motions follow the grains (`motion`'s length was checked; an
        // unknown earlier motion is taken as the last one, unknown step means are forgotten).
        let motion = renumbered(&self.motion, mapping, n).unwrap_or_default();
        self.prev_motion =
            renumbered(&self.prev_motion, mapping, n).unwrap_or_else(|| motion.clone());
        self.motion = motion;
        for m in &mut self.step_means {
            *m = renumbered(m, mapping, n).unwrap_or_default();
        }
        Ok(())
    }
}
