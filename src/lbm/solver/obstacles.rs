//! Moving obstacles: nodes covered and uncovered (with their mass and momentum accounted
//! for, and the refill of uncovered nodes), and the relabelling of owners after removals.

use super::{Solver, SolverError, FLUID};
use crate::lbm::boundary::{RigidMotion, Side};
use crate::lbm::collide::equilibrium_shifted;
use crate::lbm::lattice::C;
use crate::lbm::real::Real;

impl<T: Real> Solver<T> {
    /// Moves the obstacles: `solid` is the new interior solid map (owners
    /// 0..`motion.len()`), `motion` the rigid motion of each obstacle (lattice units, node
    /// (x, y) at (x, y)). Nodes the obstacles cover leave the fluid and the momentum they
    /// carried goes to their new owner; nodes they uncover are refilled with the equilibrium
    /// at the owner's surface velocity and the mean density of the fluid neighbours, that
    /// momentum being taken from the old owner. In the steps that follow, the bounce-back
    /// links carry the surface velocity at their midpoint (Ladd 1994) and the torques are
    /// taken about the centres. Returns the momentum (lattice units) each owner gained from
    /// covering and refilling, to be added to its force.
    pub fn update_obstacles(
        &mut self,
        solid: Vec<u32>,
        motion: Vec<RigidMotion>,
    ) -> Result<Vec<[f64; 2]>, SolverError> {
        let g = self.grid;
        if solid.len() != g.interior_len() {
            return Err(SolverError::SolidLength(solid.len(), g.interior_len()));
        }
        let changes: Vec<(u32, u32)> = solid
            .iter()
            .zip(&self.solid)
            .enumerate()
            .filter(|(_, (new, old))| new != old)
            .map(|(k, (&new, _))| (k as u32, new))
            .collect();
        self.update_obstacle_nodes(&changes, motion)
    }

    /// As [`Self::update_obstacles`], given only the nodes whose owner changes: `changes`
    /// lists (interior node index y·nx + x, new owner or [`FLUID`]), each node once. The
    /// cost is proportional to the changes and the links, not to the lattice.
    pub fn update_obstacle_nodes(
        &mut self,
        changes: &[(u32, u32)],
        motion: Vec<RigidMotion>,
    ) -> Result<Vec<[f64; 2]>, SolverError> {
        let n_owners = motion.len();
        // Checks first, so that an error leaves the solver as it was.
        self.check_changes(changes, n_owners)?;
        let mut impulse = vec![[0.0; 2]; n_owners];
        self.cover(changes, &mut impulse);
        let old: Vec<u32> = changes
            .iter()
            .map(|&(k, _)| self.solid[k as usize])
            .collect();
        for &(k, new) in changes {
            self.solid[k as usize] = new;
        }
        self.refill(changes, &old, &motion, &mut impulse);
        // Wall links are numbered after the obstacles: a new obstacle count renumbers them
        // all, so the whole list is rebuilt; otherwise only the affected rows.
        let count_changed = n_owners != self.n_obstacles;
        self.n_obstacles = n_owners;
        self.forces = vec![[0.0; 2]; n_owners + 4];
        self.torques = vec![0.0; n_owners];
        if count_changed {
            self.build_links()?;
        } else if !changes.is_empty() {
            self.rebuild_rows(&self.affected_rows(changes));
        }
        self.motion = motion;
        Ok(impulse)
    }

    /// Every change names an interior node and an existing owner, and puts no solid node
    /// on an open side.
    fn check_changes(&self, changes: &[(u32, u32)], n_owners: usize) -> Result<(), SolverError> {
        let g = self.grid;
        for &(k, new) in changes {
            let k = k as usize;
            if k >= g.interior_len() {
                return Err(SolverError::NodeOutOfRange(k, g.interior_len()));
            }
            if new != FLUID && new as usize >= n_owners {
                return Err(SolverError::OwnerOutOfRange(new, n_owners));
            }
            let (x, y) = (k % g.nx, k / g.nx);
            if new != FLUID {
                let side = [
                    (x == 0, Side::Left),
                    (x == g.nx - 1, Side::Right),
                    (y == 0, Side::Bottom),
                    (y == g.ny - 1, Side::Top),
                ]
                .into_iter()
                .find(|&(on, side)| on && self.sides.get(side).is_open());
                if let Some((_, side)) = side {
                    return Err(SolverError::SolidOnOpenSide(
                        side.name(),
                        if side.is_x() { y } else { x },
                    ));
                }
            }
        }
        Ok(())
    }

    /// Covered nodes: their momentum goes to the new owner's impulse, their excess mass to
    /// the refill debt.
    fn cover(&mut self, changes: &[(u32, u32)], impulse: &mut [[f64; 2]]) {
        let g = self.grid;
        for &(k, new) in changes {
            let k = k as usize;
            if self.solid[k] == FLUID && new != FLUID {
                let m = self.moments(k % g.nx, k / g.nx);
                self.refill_debt += m.rho - 1.0;
                let o = &mut impulse[new as usize];
                o[0] += m.rho * m.u[0];
                o[1] += m.rho * m.u[1];
            }
        }
    }

    /// Uncovered nodes (fluid now, `old` owners before): equilibrium at their old owner's
    /// surface velocity and the density of the neighbours that were fluid before and
    /// after, plus a share of the refill debt; the momentum they take is their old owner's.
    fn refill(
        &mut self,
        changes: &[(u32, u32)],
        old: &[u32],
        motion: &[RigidMotion],
        impulse: &mut [[f64; 2]],
    ) {
        let g = self.grid;
        let n_owners = motion.len();
        let uncovered: std::collections::HashSet<u32> = changes
            .iter()
            .zip(old)
            .filter(|((_, new), &was)| *new == FLUID && was != FLUID)
            .map(|(&(k, _), _)| k)
            .collect();
        // Mass conservation: a grain covers nodes where the fluid is compressed (ahead of
        // it) and uncovers nodes where it is expanded (behind it), so refilling at the
        // neighbours' density alone loses mass steadily (measured: 1e-3 of the mean density
        // in 4000 steps of 64 stirred grains). The excess mass Σ(ρ − 1) covered and not yet
        // given back is shared among this remap's refilled nodes, at most 1e-3 each; the rest
        // waits for the next remaps. (Excess, not total, mass: the node count a staircase
        // disk covers varies as it moves, and that volume change is the disk's.)
        let share = if uncovered.is_empty() {
            0.0
        } else {
            (self.refill_debt / uncovered.len() as f64).clamp(-1e-3, 1e-3)
        };
        for (&(k, new), &was) in changes.iter().zip(old) {
            if new != FLUID || was == FLUID {
                continue;
            }
            let (x, y) = (k as usize % g.nx, k as usize / g.nx);
            let (mut sum, mut count) = (0.0, 0);
            for c in C.iter().skip(1) {
                let (nx_, ny_) = (x as isize + c[0] as isize, y as isize + c[1] as isize);
                if g.is_interior(nx_, ny_) {
                    let j = ny_ as usize * g.nx + nx_ as usize;
                    if self.solid[j] == FLUID && !uncovered.contains(&(j as u32)) {
                        sum += self
                            .populations(nx_ as usize, ny_ as usize)
                            .iter()
                            .sum::<f64>();
                        count += 1;
                    }
                }
            }
            let rho = if count > 0 { sum / count as f64 } else { 1.0 } + share;
            self.refill_debt -= rho - 1.0;
            let u = motion
                .get(was as usize)
                .map_or([0.0; 2], |m| m.velocity_at([x as f64, y as f64]));
            let u_raw = [
                u[0] - 0.5 * self.body_force[0] / rho,
                u[1] - 0.5 * self.body_force[1] / rho,
            ];
            self.set_populations(x, y, &equilibrium_shifted(rho, u_raw));
            if (was as usize) < n_owners {
                let o = &mut impulse[was as usize];
                o[0] -= rho * u[0];
                o[1] -= rho * u[1];
            }
        }
    }

    /// Per row, the span of x whose spans and links can change: a changed node's 3×3
    /// neighbourhood (wrapped, for periodic images; the whole row where it wraps around a
    /// periodic edge).
    fn affected_rows(&self, changes: &[(u32, u32)]) -> Vec<Option<(usize, usize)>> {
        let g = self.grid;
        let mut affected: Vec<Option<(usize, usize)>> = vec![None; g.ny];
        for &(k, _) in changes {
            let (x, y) = (k as usize % g.nx, k as usize / g.nx);
            let (x0, x1) = if x == 0 || x + 1 == g.nx {
                (0, g.nx - 1)
            } else {
                (x - 1, x + 1)
            };
            for dy in [-1isize, 0, 1] {
                let r = &mut affected[(y as isize + dy).rem_euclid(g.ny as isize) as usize];
                *r = Some(r.map_or((x0, x1), |(a, b)| (a.min(x0), b.max(x1))));
            }
        }
        affected
    }

    /// Renames the obstacles: owner o becomes `mapping[o]` (in the solid map and on the
    /// links), with `n_owners` owners afterwards; no node changes between fluid and solid
    /// (the caller has already uncovered the nodes of any owner it drops). Wall links keep
    /// their sides.
    pub fn relabel_obstacles(
        &mut self,
        mapping: &[u32],
        n_owners: usize,
    ) -> Result<(), SolverError> {
        let old = self.n_obstacles;
        if mapping.len() != old {
            return Err(SolverError::OwnerOutOfRange(mapping.len() as u32, old));
        }
        if let Some(&bad) = mapping
            .iter()
            .find(|&&m| m != FLUID && m as usize >= n_owners)
        {
            return Err(SolverError::OwnerOutOfRange(bad, n_owners));
        }
        for o in self.solid.iter_mut() {
            if *o != FLUID {
                *o = mapping[*o as usize];
            }
        }
        self.distances.mark_all();
        for link in self.bounce.iter_mut().flatten() {
            let o = link.owner as usize;
            link.owner = if o < old {
                mapping[o]
            } else {
                (o - old + n_owners) as u32
            };
        }
        self.set_link_runs();
        let mut motion = vec![RigidMotion::default(); n_owners];
        for (o, m) in self.motion.iter().enumerate() {
            if let Some(&new) = mapping.get(o).filter(|&&n| n != FLUID) {
                motion[new as usize] = *m;
            }
        }
        if !self.motion.is_empty() {
            self.motion = motion;
        }
        self.n_obstacles = n_owners;
        self.forces = vec![[0.0; 2]; n_owners + 4];
        self.torques = vec![0.0; n_owners];
        Ok(())
    }
}
