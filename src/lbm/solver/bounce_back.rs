//! The boundary passes over the links: bounce-back with Ladd's moving-wall term and the
//! momentum exchange (force, torque, self-damping per owner), periodic and open sides.

use super::layout::Layout;
use super::link_types::{add_run, BlockSums, BoundaryLinks, HalfwayDir, Interpolated};
use super::SharedPtr;
use crate::lbm::boundary::{zou_he, BoundaryScheme, PeriodicLink, RigidMotion, ZouHeNode};
use crate::lbm::grid::Grid;
use crate::lbm::lattice::{C, OPP, W};
use crate::lbm::real::Real;

/// The owner of the links the bounce-back pass is at, looked up once per run of its links.
pub(super) struct LinkOwner<'a> {
    pub(super) id: usize,
    /// Its rigid motion (obstacles that have one), for the moving term and the torque.
    pub(super) motion: Option<&'a RigidMotion>,
    /// Its side's wall velocity (walls; zero for obstacles).
    pub(super) wall_velocity: [f64; 2],
    /// Whether its self-damping is summed (free obstacles).
    pub(super) damped: bool,
    /// Whether it moves: the moving term of an owner at rest is zero, so its surface
    /// velocity is not computed (fixed grains; ~7 % of the pass by profile shares).
    pub(super) moves: bool,
}

/// Constants of one lattice direction for the bounce-back pass.
pub(super) struct Dir {
    pub(super) c: [f64; 2],
    /// 6 w_i.
    pub(super) k: f64,
    /// 6 w_i c_i c_iᵀ: xx, xy, yy.
    pub(super) kcc: [f64; 3],
    /// Storage of f*_ī and of the new f_i relative to the node's flat index.
    pub(super) out_at: isize,
    pub(super) in_at: isize,
    /// For the interpolated links: storage of f*_ī of the next node into the fluid (where
    /// the node reads it after streaming) and of the node's own f*_i.
    pub(super) next_out_at: isize,
    pub(super) own_out_at: isize,
    /// For the quadratic rules: f*_ī of the second node into the fluid, and f*_i of the
    /// next one (where the nodes after them read them after streaming).
    pub(super) next2_out_at: isize,
    pub(super) own2_out_at: isize,
    /// 1/|c_i|² (1 or ½; 0 for the rest direction, which has no links).
    pub(super) inv_c2: f64,
}

/// The fraction q ∈ (0, 1] of the link from the fluid node `x` (lattice units) along −c
/// at which the surface of the disk [cx, cy, r] lies (r < 0: the solid lies outside the
/// circle of radius |r|); ½ (halfway) where there is no disk (r = 0) or the solid node is
/// not inside it (bridging nodes).
#[inline]
fn disk_distance(disk: Option<&[f64; 3]>, x: [f64; 2], c: [f64; 2], inv_c2: f64) -> f64 {
    let Some(&[cx, cy, r]) = disk else {
        return 0.5;
    };
    if r == 0.0 {
        return 0.5;
    }
    // |x − t c − centre|² = r²: the smaller root, where the ray enters a disk; for a
    // solid outside the circle (r < 0: a cylinder holding the fluid) the larger one,
    // where it leaves the circle.
    let p = [x[0] - cx, x[1] - cy];
    let b = p[0] * c[0] + p[1] * c[1];
    let a = c[0] * c[0] + c[1] * c[1];
    let disc = b * b - a * (p[0] * p[0] + p[1] * p[1] - r * r);
    if disc < 0.0 {
        return 0.5;
    }
    let t = if r > 0.0 {
        (b - disc.sqrt()) * inv_c2
    } else {
        (b + disc.sqrt()) * inv_c2
    };
    if t > 0.0 && t <= 1.0 {
        t
    } else {
        0.5
    }
}

/// The stored distance of a link of obstacle `o` from the fluid node (x, y) along −c
/// (see [`super::distances::LinkDistances`]): q of the owner's disk; where a rule needs
/// the next node into the fluid (below ½, or every q ≠ ½ with the central rule) and it is
/// not an interior fluid node, ½ below ½ and the negated q otherwise.
#[inline]
#[allow(clippy::too_many_arguments)]
fn link_distance(
    grid: &Grid,
    ip: &Interpolated<'_>,
    o: usize,
    x: f64,
    y: usize,
    c: [f64; 2],
    inv_c2: f64,
) -> f64 {
    let q = disk_distance(ip.disks.get(o), [x, y as f64], c, inv_c2);
    let fluid_at = |k: isize| {
        let (nx_, ny_) = (
            x as isize + k * c[0] as isize,
            y as isize + k * c[1] as isize,
        );
        nx_ >= 0
            && ny_ >= 0
            && (nx_ as usize) < grid.nx
            && (ny_ as usize) < grid.ny
            && ip.solid[ny_ as usize * grid.nx + nx_ as usize] == super::FLUID
    };
    let next_fluid = q != 0.5 && (q < 0.5 || ip.scheme != BoundaryScheme::Bouzidi) && fluid_at(1);
    // Below ½ every rule needs the next node (else halfway).
    if q < 0.5 && !next_fluid {
        0.5
    } else if next_fluid && ip.scheme == BoundaryScheme::Quadratic && fluid_at(2) {
        q + QUADRATIC_FLAG
    } else if next_fluid {
        q
    } else {
        -q
    }
}

/// Added to a stored distance whose link may use the quadratic rules (the next two nodes
/// into the fluid are fluid).
const QUADRATIC_FLAG: f64 = 2.0;

impl BoundaryLinks<'_> {
    /// The passes for the links of row `y` only, without force accounting.
    ///
    /// # Safety
    /// As [`Self::bounce_row`]; rows may be processed concurrently (their links write
    /// disjoint storage cells) once the kernels whose outputs they read are done.
    pub(super) unsafe fn apply_rows<T: Real>(&self, f: SharedPtr<T>, layout: Layout, y: usize) {
        self.bounce_row(f, layout, y, None);
        self.row_sides(f, layout, y);
    }

    /// [`Self::periodic_and_open`] on the periodic links and open nodes of row `y`.
    ///
    /// # Safety
    /// As [`Self::periodic_and_open`]; rows may be processed concurrently: a row's periodic
    /// links and open nodes write storage cells no other row's read or write (each cell
    /// once, the periodic links' sources read where they left the lattice).
    pub(super) unsafe fn row_sides<T: Real>(&self, f: SharedPtr<T>, layout: Layout, y: usize) {
        let r = |v: &Vec<u32>| v[y] as usize..v[y + 1] as usize;
        self.periodic_and_open(
            f,
            layout,
            &self.periodic[r(&self.rows.periodic)],
            &self.open[r(&self.rows.open)],
        );
    }

    /// Halfway bounce-back on the links of row `y` with Ladd's moving term
    /// 2 w_i ρ₀ (c_i·u_w)/c_s², u_w the wall's velocity at the link's midpoint
    /// x − c_i/2 (the owner's rigid motion, or its side's wall velocity); with `exchange`
    /// = (block sums, owner → slot map, all unset), the momentum each link gives its owner
    /// is added to the block's sums.
    ///
    /// # Safety
    /// `f` must point to the population array of the grid, with no other access to the
    /// storage cells these links read or write while this runs.
    #[inline]
    pub(super) unsafe fn bounce_row<T: Real>(
        &self,
        f: SharedPtr<T>,
        layout: Layout,
        y: usize,
        exchange: Option<(&mut BlockSums, &mut [u32])>,
    ) {
        match &self.interpolated {
            None => self.bounce_row_halfway::<T>(f, layout, y, exchange),
            Some(ip) => self.bounce_row_interpolated::<T>(f, layout, y, exchange, ip),
        }
    }

    /// [`Self::bounce_row`] with the interpolated links of `ip` (Bouzidi et al. 2001; the
    /// halfway links are [`Self::bounce_row_halfway`]): with q the fraction of the link from the fluid
    /// node to the surface, f_i = 2q f*_ī + (1 − 2q) f*_ī(x + c_i) + M for q < ½ and
    /// f_i = (f*_ī + (2q − 1) f*_i + M)/(2q) for q ≥ ½, M Ladd's moving term at the
    /// surface point x − q c_i; the momentum exchange is (f*_ī + f_i) c_ī as for halfway
    /// links, the torque's lever arm reaching the surface point.
    ///
    /// # Safety
    /// As [`Self::bounce_row`]. The interpolation reads f*_ī of the next node into the
    /// fluid where the node reads it after streaming, and the node's own f*_i: cells no
    /// link writes and no kernel of the same step rewrites (pairs of fused steps would,
    /// which is why the solver does not fuse steps with interpolated links).
    #[inline(always)]
    unsafe fn bounce_row_interpolated<T: Real>(
        &self,
        f: SharedPtr<T>,
        layout: Layout,
        y: usize,
        mut exchange: Option<(&mut BlockSums, &mut [u32])>,
        ip: &Interpolated<'_>,
    ) {
        let grid = &self.grid;
        let f = f.0;
        let row_start = grid.idx(0, y as isize);
        let yf = y as f64;
        // Per direction i: c_i, 6 w_i, 6 w_i c_i c_iᵀ (xx, xy, yy), and where f*_ī and the
        // new f_i live relative to the node's flat index (the layout is fixed for the pass).
        // Taken at node (2, 2), so that the second node along any c from it still has a
        // flat index ≥ 0 (at (0, 0) the unsigned index arithmetic overflowed in debug
        // builds; the offsets are the same).
        let base = grid.idx(2, 2);
        let at = |k: usize| k as isize - base as isize;
        let dirs: [Dir; 9] = std::array::from_fn(|i| {
            let h = HalfwayDir::new(grid, layout, i, y);
            let c = h.c;
            Dir {
                c,
                k: h.k,
                kcc: h.kcc,
                out_at: h.out_at,
                in_at: h.in_at,
                next_out_at: at(layout.incoming(grid, base, OPP[i])),
                own_out_at: at(layout.outgoing(grid, base, i)),
                next2_out_at: at(layout.incoming(
                    grid,
                    (base as isize + grid.offset(i)) as usize,
                    OPP[i],
                )),
                own2_out_at: at(layout.incoming(
                    grid,
                    (base as isize + 2 * grid.offset(i)) as usize,
                    i,
                )),
                inv_c2: if i == 0 {
                    0.0
                } else {
                    1.0 / (c[0] * c[0] + c[1] * c[1])
                },
            }
        });
        let with_exchange = exchange.is_some();
        // The momentum exchange of a run of links with the same owner is summed in these
        // locals, then added to the block's sums when the owner changes.
        let mut run_owner = usize::MAX;
        let mut run = [0.0f64; 7];
        let mut owner = LinkOwner {
            id: usize::MAX,
            motion: None,
            wall_velocity: [0.0; 2],
            damped: false,
            moves: false,
        };
        for (k, link) in self.bounce[y].iter().enumerate() {
            let (cell, o) = (link.cell as usize, link.owner as usize);
            let d = &dirs[link.dir as usize];
            let c = d.c;
            if o != owner.id {
                let motion = if o < self.n_obstacles {
                    self.motion.get(o)
                } else {
                    None
                };
                let wall_v = if o >= self.n_obstacles {
                    self.wall_velocity[o - self.n_obstacles]
                } else {
                    [0.0; 2]
                };
                let damped = o < self.n_obstacles && motion.is_none_or(|m| !m.prescribed);
                owner = LinkOwner {
                    id: o,
                    motion,
                    wall_velocity: wall_v,
                    damped,
                    moves: motion.is_some_and(|m| m.velocity != [0.0; 2] || m.omega != 0.0),
                };
            }
            let x = (cell - row_start) as f64;
            // q: where the surface lies on the link, from the fluid node (halfway: ½), and
            // whether the rule may read the next node into the fluid: stored, recomputed
            // where it may have changed.
            let (q, next_fluid, quadratic) = if o < self.n_obstacles {
                let slot = ip.rows[y].0.add(k);
                let stored = if ip.row_stale[y] || ip.owner_stale[o] {
                    let v = link_distance(grid, ip, o, x, y, c, d.inv_c2);
                    slot.write(v);
                    v
                } else {
                    slot.read()
                };
                let q = stored.abs();
                if q >= QUADRATIC_FLAG {
                    (q - QUADRATIC_FLAG, true, true)
                } else {
                    (q, stored > 0.0, false)
                }
            } else {
                (0.5, false, false)
            };
            let wall = [x - q * c[0], yf - q * c[1]];
            let uw = match owner.motion {
                Some(m) if owner.moves => m.velocity_at(wall),
                _ => owner.wall_velocity,
            };
            let moving_term = d.k * (c[0] * uw[0] + c[1] * uw[1]);
            let out = f.offset(cell as isize + d.out_at).read().to_f64();
            // The share of the moving term in f_i (1/(2q) for Bouzidi's q ≥ ½, 1 + κ for
            // the central rule), which scales the link's self-damping too.
            let central = ip.scheme == BoundaryScheme::Cli && next_fluid;
            let (incoming, share) = if q == 0.5 {
                (out + moving_term, 1.0)
            } else if quadratic && q < 0.5 {
                let next = f.offset(cell as isize + d.next_out_at).read().to_f64();
                let next2 = f.offset(cell as isize + d.next2_out_at).read().to_f64();
                (
                    q * (1.0 + 2.0 * q) * out + (1.0 - 4.0 * q * q) * next
                        - q * (1.0 - 2.0 * q) * next2
                        + moving_term,
                    1.0,
                )
            } else if quadratic {
                let own = f.offset(cell as isize + d.own_out_at).read().to_f64();
                let own2 = f.offset(cell as isize + d.own2_out_at).read().to_f64();
                let s = 1.0 / (q * (2.0 * q + 1.0));
                (
                    s * (out + moving_term) + (2.0 * q - 1.0) / q * own
                        - (2.0 * q - 1.0) / (2.0 * q + 1.0) * own2,
                    s,
                )
            } else if central {
                let next = f.offset(cell as isize + d.next_out_at).read().to_f64();
                let own = f.offset(cell as isize + d.own_out_at).read().to_f64();
                let kappa = (1.0 - 2.0 * q) / (1.0 + 2.0 * q);
                (
                    out + kappa * (next - own) + (1.0 + kappa) * moving_term,
                    1.0 + kappa,
                )
            } else if q < 0.5 {
                let next = f.offset(cell as isize + d.next_out_at).read().to_f64();
                (2.0 * q * out + (1.0 - 2.0 * q) * next + moving_term, 1.0)
            } else {
                let own = f.offset(cell as isize + d.own_out_at).read().to_f64();
                let s = 0.5 / q;
                (s * (out + moving_term) + (1.0 - s) * own, s)
            };
            f.offset(cell as isize + d.in_at)
                .write(T::from_f64(incoming));
            if with_exchange {
                if o != run_owner {
                    if let Some((sums, slots)) = exchange.as_mut() {
                        add_run(sums, slots, run_owner, &run);
                    }
                    run_owner = o;
                    run = [0.0; 7];
                }
                // Momentum given to the solid: (f*_ī + f_i) c_ī, with the populations taken
                // relative to the fluid at rest (f − w): the reference pressure ρ₀ c_s² exerts
                // no net force on a closed surface, but would push grains whose surfaces are
                // partly hidden by neighbours in contact; only the gauge pressure acts.
                let m = out + incoming;
                let mut force = [-m * c[0], -m * c[1]];
                if self.galilean_invariant && owner.moves {
                    // −u_w (f*_ī − f_i): the deviations from w differ as the populations do.
                    let deviation = out - incoming;
                    force[0] -= uw[0] * deviation;
                    force[1] -= uw[1] * deviation;
                }
                run[0] += force[0];
                run[1] += force[1];
                if o < self.n_obstacles {
                    if owner.damped {
                        run[3] += share * d.kcc[0];
                        run[4] += share * d.kcc[1];
                        run[5] += share * d.kcc[2];
                    }
                    if let Some(m) = owner.motion {
                        // Lever arm from the centre to the link's midpoint.
                        let arm = [wall[0] - m.center[0], wall[1] - m.center[1]];
                        run[2] += arm[0] * force[1] - arm[1] * force[0];
                        if owner.damped {
                            let cross = arm[0] * c[1] - arm[1] * c[0];
                            run[6] += share * d.k * cross * cross;
                        }
                    }
                }
            }
        }
        if let Some((sums, slots)) = exchange.as_mut() {
            add_run(sums, slots, run_owner, &run);
        }
    }

    /// The periodic links, then the Zou–He nodes, of the given lists.
    ///
    /// # Safety
    /// As [`Self::bounce_row`], after the bounce-back links.
    pub(super) unsafe fn periodic_and_open<T: Real>(
        &self,
        f: SharedPtr<T>,
        layout: Layout,
        periodic: &[PeriodicLink],
        open: &[ZouHeNode],
    ) {
        let grid = &self.grid;
        let f = f.0;
        for link in periodic {
            let (cell, i) = (link.cell as usize, link.dir as usize);
            let v = f.add(layout.outgoing(grid, link.source as usize, i)).read();
            f.add(layout.incoming(grid, cell, i)).write(v);
        }
        for node in open {
            let cell = node.cell as usize;
            let mut pop: [f64; 9] = std::array::from_fn(|i| {
                f.add(layout.incoming(grid, cell, i)).read().to_f64() + W[i]
            });
            zou_he(
                &mut pop,
                node.side,
                self.ramp.apply(node.target),
                self.body_force,
            );
            let n = node.side.inward_normal();
            for i in 0..9 {
                if C[i][0] * n[0] + C[i][1] * n[1] == 1 {
                    f.add(layout.incoming(grid, cell, i))
                        .write(T::from_f64(pop[i] - W[i]));
                }
            }
        }
    }
}
