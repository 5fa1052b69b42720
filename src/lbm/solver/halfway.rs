//! The halfway bounce-back links, a run of one owner at a time, each run through a loop
//! specialised to the terms its owner needs.

use super::layout::Layout;
use super::link_types::{add_run, BlockSums, BoundaryLinks, HalfwayDir, LinkRun};
use super::SharedPtr;
use crate::lbm::boundary::{BounceLink, RigidMotion};
use crate::lbm::real::Real;

impl<T: Real> super::Solver<T> {
    /// The runs of every row's links, after the links changed.
    pub(super) fn set_link_runs(&mut self) {
        use rayon::prelude::*;
        self.link_runs = self.bounce.par_iter().map(|l| LinkRun::of(l)).collect();
    }
}

impl BoundaryLinks<'_> {
    /// [`Self::bounce_row`] with the halfway rule: the links taken a run of one owner at a
    /// time, each run by a loop specialised to what its owner needs (moving term, torque,
    /// self-damping, the momentum exchange at all), with the run's sums in registers: per
    /// link the same operations in the same order whichever loop takes it, so a run's
    /// results do not depend on which terms its owner needs.
    ///
    /// # Safety
    /// As [`Self::bounce_row`].
    pub(super) unsafe fn bounce_row_halfway<T: Real>(
        &self,
        f: SharedPtr<T>,
        layout: Layout,
        y: usize,
        mut exchange: Option<(&mut BlockSums, &mut [u32])>,
    ) {
        let grid = &self.grid;
        let links = &self.bounce[y][..];
        if links.is_empty() {
            return;
        }
        let row_start = grid.idx(0, y as isize);
        let dirs: [HalfwayDir; 9] = std::array::from_fn(|i| HalfwayDir::new(grid, layout, i, y));
        let row = HalfwayRow {
            f: f.0,
            dirs: &dirs,
            row_start,
        };
        let with_exchange = exchange.is_some();
        let runs = &self.link_runs[y];
        debug_assert_eq!(runs.last().map(|r| r.end as usize), Some(links.len()));
        let mut k = 0;
        for link_run in runs {
            let end = link_run.end as usize;
            let run = &links[k..end];
            let o = links[k].owner as usize;
            k = end;
            let obstacle = o < self.n_obstacles;
            let motion = if obstacle { self.motion.get(o) } else { None };
            let wall_v = if obstacle {
                [0.0; 2]
            } else {
                self.wall_velocity[o - self.n_obstacles]
            };
            let damped = obstacle && motion.is_none_or(|m| !m.prescribed);
            let moves = motion.is_some_and(|m| m.velocity != [0.0; 2] || m.omega != 0.0);
            let galilean = self.galilean_invariant && moves;
            let m = motion.copied().unwrap_or_default();
            let owner = HalfwayOwner {
                motion: m,
                wall_velocity: wall_v,
            };
            // Which terms the run needs: (exchange, obstacle, torque, moves, damped,
            // galilean).
            let mut sums = match (
                with_exchange,
                obstacle,
                motion.is_some(),
                moves,
                damped,
                galilean,
            ) {
                (false, _, _, false, _, _) => {
                    row.run::<false, false, false, false, false, false>(run, &owner)
                }
                (false, _, _, true, _, _) => {
                    row.run::<false, false, false, true, false, false>(run, &owner)
                }
                (true, false, _, _, _, _) => {
                    row.run::<true, false, false, false, false, false>(run, &owner)
                }
                (true, true, false, _, _, _) => {
                    row.run::<true, true, false, false, true, false>(run, &owner)
                }
                (true, true, true, false, false, _) => {
                    row.run::<true, true, true, false, false, false>(run, &owner)
                }
                (true, true, true, false, true, _) => {
                    row.run::<true, true, true, false, true, false>(run, &owner)
                }
                (true, true, true, true, false, false) => {
                    row.run::<true, true, true, true, false, false>(run, &owner)
                }
                (true, true, true, true, true, false) => {
                    row.run::<true, true, true, true, true, false>(run, &owner)
                }
                (true, true, true, true, false, true) => {
                    row.run::<true, true, true, true, false, true>(run, &owner)
                }
                (true, true, true, true, true, true) => {
                    row.run::<true, true, true, true, true, true>(run, &owner)
                }
            };
            if with_exchange && damped {
                sums[3..6].copy_from_slice(&link_run.kcc);
            }
            if let Some((sums_out, slots)) = exchange.as_mut() {
                add_run(sums_out, slots, o, &sums);
            }
        }
    }
}

/// What a run of halfway links needs of its owner.
struct HalfwayOwner {
    /// Its rigid motion (zero for walls and obstacles without one).
    motion: RigidMotion,
    /// Its side's wall velocity (walls; zero for obstacles).
    wall_velocity: [f64; 2],
}

/// One row of halfway links (see [`BoundaryLinks::bounce_row_halfway`]).
struct HalfwayRow<'a, T> {
    f: *mut T,
    dirs: &'a [HalfwayDir; 9],
    row_start: usize,
}

impl<T: Real> HalfwayRow<'_, T> {
    /// The links of one owner: the new populations, and the momentum they give the owner
    /// (`EXCHANGE`) summed as [`BlockSums`] does: force; for obstacles (`OBSTACLE`) the
    /// torque about the centre (`TORQUE`: obstacles with a rigid motion) and the
    /// self-damping (`DAMPED`); `MOVES`: the moving term from the owner's rigid motion
    /// (else from the wall velocity); `GALILEAN`: the Galilean-invariant correction.
    ///
    /// # Safety
    /// As [`BoundaryLinks::bounce_row`], for the links of `run`.
    #[inline(always)]
    unsafe fn run<
        const EXCHANGE: bool,
        const OBSTACLE: bool,
        const TORQUE: bool,
        const MOVES: bool,
        const DAMPED: bool,
        const GALILEAN: bool,
    >(
        &self,
        run: &[BounceLink],
        owner: &HalfwayOwner,
    ) -> [f64; 7] {
        let mut sums = [0.0f64; 7];
        let m = &owner.motion;
        for link in run {
            let cell = link.cell as usize;
            // SAFETY: a link's direction is one of the nine (`Solver::build_row`).
            let d = self.dirs.get_unchecked(link.dir as usize);
            let c = d.c;
            // Through u32 (a row is far shorter than 2³² nodes): one conversion instruction,
            // the same value.
            let x = (cell - self.row_start) as u32 as f64;
            let wall = [x - d.half_cx, d.wall_y];
            // The arm from the owner's centre to the link's surface point, and (arm × c)_z:
            // the moving term, the torque and the rotational self-damping all go through
            // it (c_i has components 0 and ±1: the products in it are exact).
            let arm = [wall[0] - m.center[0], wall[1] - m.center[1]];
            let cross = arm[0].mul_add(c[1], -(arm[1] * c[0]));
            // Ladd's moving term 6 w c·u_w, with u_w = V + ω × arm, so c·u_w = c·V + ω (arm × c).
            let moving_term = if MOVES {
                d.k * m
                    .omega
                    .mul_add(cross, c[0].mul_add(m.velocity[0], c[1] * m.velocity[1]))
            } else {
                let uw = owner.wall_velocity;
                d.k * c[0].mul_add(uw[0], c[1] * uw[1])
            };
            let out = self.f.offset(cell as isize + d.out_at).read().to_f64();
            let incoming = out + moving_term;
            self.f
                .offset(cell as isize + d.in_at)
                .write(T::from_f64(incoming));
            if EXCHANGE {
                // The force on the owner is −(f*_ī + f_i) c_i (+ the Galilean-invariant
                // correction), its torque arm × force = −(f*_ī + f_i) (arm × c).
                let mm = out + incoming;
                if GALILEAN {
                    let uw = if MOVES {
                        m.velocity_at(wall)
                    } else {
                        owner.wall_velocity
                    };
                    let dd = out - incoming;
                    let force = [
                        (-mm).mul_add(c[0], -(uw[0] * dd)),
                        (-mm).mul_add(c[1], -(uw[1] * dd)),
                    ];
                    sums[0] += force[0];
                    sums[1] += force[1];
                    if OBSTACLE && TORQUE {
                        sums[2] += arm[0].mul_add(force[1], -(arm[1] * force[0]));
                    }
                } else {
                    sums[0] = (-mm).mul_add(c[0], sums[0]);
                    sums[1] = (-mm).mul_add(c[1], sums[1]);
                    if OBSTACLE && TORQUE {
                        sums[2] = (-mm).mul_add(cross, sums[2]);
                    }
                }
                // (The translational self-damping, Σ 6 w c cᵀ, is the run's constant
                // `LinkRun::kcc`.)
                if OBSTACLE && TORQUE && DAMPED {
                    sums[6] = (d.k * cross).mul_add(cross, sums[6]);
                }
            }
        }
        sums
    }
}
