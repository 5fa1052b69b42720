//! The lattice's own energy balance (docs/science.md §5, "The lattice's own energy
//! balance"), lattice units.
//!
//! The energy is the quadratic form of the stored populations g_i = f_i − w_i,
//!
//!   E_q = c_s²/2 Σ_x Σ_i g_i(x)²/w_i   (over the interior fluid nodes),
//!
//! which for the equilibrium is ½ρ²|u|² + c_s²(ρ − 1)²/2 + O(u⁴): kinetic plus compression
//! energy to second order. Streaming only moves populations between fluid nodes, so over one
//! step E_q changes exactly by
//!
//! * the collisions: c_s²/2 Σ (g*_i² − g_i²)/w_i at every fluid node, g* = g + Δ the
//!   relaxed and forced populations ([`collision_energy_change`]);
//! * the boundaries: what enters the fluid where a population comes from a node that is not
//!   fluid (written by a bounce-back link, a periodic copy or Zou–He), less what leaves it
//!   where a post-collision population heads for one. These are read from the storage after
//!   the step, for every fluid node and direction from the solid map and the sides alone,
//!   so they do not rely on the link lists being complete.
//!
//! The collisions' change is the formula's in exact arithmetic; what the kernel stores
//! differs from it by the rounding of its arithmetic and of the storage (f32: ~10⁻⁷ of each
//! population), which is booked as its own term, the stored outputs' change less the
//! formula's ([`LatticeEnergy::rounding`]). The balance E_q(after) − E_q(before) −
//! (collisions + rounding + boundaries) is then zero up to the rounding of its own f64
//! sums, at either precision: a check that fails if the kernel's collision is not the
//! formula's, if streaming loses or duplicates a population, or if a boundary cell is left
//! unwritten.

mod collision;

use rayon::prelude::*;

pub use collision::collision_energy_change;
use collision::{collision_energy_terms, node_energy, INV_W};

use super::{reference_collision, Kernel, Solver, FLUID};
use crate::lbm::boundary::{Side, SideCondition};
use crate::lbm::collide::{collide, Variant};
use crate::lbm::lattice::{C, W};
use crate::lbm::real::Real;

/// The terms of the lattice energy balance over one or more steps, lattice units (energy
/// per unit depth: h² per node, ρ₀ = 1): changes of E_q, positive into the fluid.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LatticeEnergy {
    /// Steps measured.
    pub steps: u64,
    /// E_q before the first step measured and after the last one.
    pub before: f64,
    pub after: f64,
    /// Change by the collisions (relaxation and forcing): the exact counterpart of −P_V.
    pub collision: f64,
    /// Change by the rounding of the collisions' outputs: the populations the kernel
    /// stored less the formula's exact ones (f64: ~10⁻¹⁶ of `collision`; f32: the storage
    /// precision's own source and sink of E_q).
    pub rounding: f64,
    /// Σ Φ over the same states ([`crate::lbm::macroscopic::collision_dissipation`], the
    /// relaxation's loss of the
    /// non-equilibrium's quadratic energy; the solver's P_V): the collision change less this
    /// (−`collision` − `dissipation`) is the collisions' exchange with the equilibrium.
    pub dissipation: f64,
    /// What the collisions give back to the equilibrium, Φ less their loss (`collision` +
    /// Φ), with the nodes on open sides counted half ([`Solver::node_weight`], as the volume
    /// terms of the energy budget count them): the term the complete balance books against
    /// P_V, which counts it as dissipated.
    pub weighted_exchange: f64,
    /// Change through the links of obstacles (grains, disks): the exact counterpart of −I_G.
    pub obstacles: f64,
    /// Change through the walls of the sides.
    pub walls: f64,
    /// Change through the open (pressure, velocity) sides: the lattice's own energy flux,
    /// the counterpart of P_F plus the kinetic and compression fluxes.
    pub open: f64,
    /// Change through the periodic sides (zero up to rounding: a copy).
    pub periodic: f64,
    /// Change between the steps measured, outside the solver (the grains' remap: nodes
    /// covered and refilled).
    pub between: f64,
}

impl LatticeEnergy {
    /// Every term of the balance, as the sum of changes it is.
    pub fn supplied(&self) -> f64 {
        self.collision
            + self.rounding
            + self.obstacles
            + self.walls
            + self.open
            + self.periodic
            + self.between
    }

    /// E_q(after) − E_q(before) − the terms: zero up to rounding.
    pub fn residual(&self) -> f64 {
        (self.after - self.before) - self.supplied()
    }

    /// The residual relative to the largest term (0 with all terms zero, e.g. at rest).
    pub fn error(&self) -> f64 {
        let scale = [
            self.collision,
            self.rounding,
            self.obstacles,
            self.walls,
            self.open,
            self.periodic,
            self.between,
            self.after - self.before,
        ]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
        if scale > 0.0 {
            self.residual() / scale
        } else {
            0.0
        }
    }

    /// `self` followed by `next`, measured from the state `self` ended at (or changed
    /// since by `between`, measured as the difference of the two states' E_q).
    pub fn then(&self, next: &LatticeEnergy) -> LatticeEnergy {
        if self.steps == 0 {
            return *next;
        }
        LatticeEnergy {
            steps: self.steps + next.steps,
            before: self.before,
            after: next.after,
            collision: self.collision + next.collision,
            rounding: self.rounding + next.rounding,
            dissipation: self.dissipation + next.dissipation,
            weighted_exchange: self.weighted_exchange + next.weighted_exchange,
            obstacles: self.obstacles + next.obstacles,
            walls: self.walls + next.walls,
            open: self.open + next.open,
            periodic: self.periodic + next.periodic,
            between: self.between + next.between + (next.before - self.after),
        }
    }
}

/// What a population leaving or entering fluid node (x, y) along c meets: `None` for an
/// interior fluid node, else which term it belongs to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Meets {
    Obstacle,
    Wall,
    Open,
    Periodic,
}

/// Energy of the pre-step state: E_q, the change its collisions will make, Σ Φ, and the
/// exchange weighted as the volume terms weight nodes.
#[derive(Clone, Copy, Default)]
struct PreStep {
    energy: f64,
    collision: f64,
    rounding: f64,
    dissipation: f64,
    weighted_exchange: f64,
}

/// Nodes per block of [`Solver::pre_step_energy`]'s per-node loop.
const PRE_STEP_BLOCK: usize = 64;

/// The change of c_s²/2 Σ g²/w by one node's collision as the kernel stores it, from its
/// stored outputs `out` and inputs `g` (in f64): Δ(2g + Δ) with Δ = g* − g exact in f64
/// (both are stored values).
#[inline(always)]
fn stored_change<T: Real>(out: [T; 9], g: &[f64; 9]) -> f64 {
    (0..9)
        .map(|i| {
            let d = out[i].to_f64() - g[i];
            d * (2.0 * g[i] + d) * INV_W[i]
        })
        .sum::<f64>()
        / 6.0
}

/// Energy of the post-step state: E_q and the boundary changes.
#[derive(Clone, Copy, Default)]
struct PostStep {
    energy: f64,
    obstacles: f64,
    walls: f64,
    open: f64,
    periodic: f64,
}

impl<T: Real> Solver<T> {
    /// The lattice's quadratic energy E_q = c_s²/2 Σ g²/w over the fluid nodes (lattice
    /// units), summed row by row in a fixed order.
    pub fn quadratic_energy(&self) -> f64 {
        let rows: Vec<f64> = (0..self.grid.ny)
            .into_par_iter()
            .map(|y| self.row_energy(y))
            .collect();
        rows.iter().sum()
    }

    /// One step ([`Self::step`], never fused) with the lattice energy balance over it.
    pub fn step_measuring_energy(&mut self) -> LatticeEnergy {
        let pre = self.pre_step_energy();
        self.step();
        let post = self.post_step_energy();
        LatticeEnergy {
            steps: 1,
            before: pre.energy,
            after: post.energy,
            collision: pre.collision,
            rounding: pre.rounding,
            dissipation: pre.dissipation,
            weighted_exchange: pre.weighted_exchange,
            obstacles: post.obstacles,
            walls: post.walls,
            open: post.open,
            periodic: post.periodic,
            between: 0.0,
        }
    }

    /// E_q of the present state, with the change its collisions will make, Σ Φ and the
    /// weighted exchange. Per row, the per-node terms first,
    /// branch-free (solid nodes select zeros), so the loop vectorises; then summed in order.
    fn pre_step_energy(&self) -> PreStep {
        // The kernel's collision, chosen once: the per-node loop then has no branch.
        let m = &self.model;
        match self.kernel {
            Kernel::AaPattern => match self.variant {
                Variant::Bgk => {
                    self.pre_step_energy_with(|raw, _| collide::<T, false, false>(m, raw))
                }
                Variant::BgkForced => {
                    self.pre_step_energy_with(|raw, _| collide::<T, false, true>(m, raw))
                }
                Variant::Trt => {
                    self.pre_step_energy_with(|raw, _| collide::<T, true, false>(m, raw))
                }
                Variant::TrtForced => {
                    self.pre_step_energy_with(|raw, _| collide::<T, true, true>(m, raw))
                }
            },
            Kernel::Reference => {
                let (wp, wm) = self.collision.omegas();
                let force = self.body_force;
                self.pre_step_energy_with(|_, g| {
                    let full: [f64; 9] = std::array::from_fn(|i| g[i] + W[i]);
                    let o = reference_collision(&full, wp, wm, force);
                    std::array::from_fn(|i| T::from_f64(o[i] - W[i]))
                })
            }
        }
    }

    /// [`Self::pre_step_energy`] with `stored`, the populations the kernel stores after one
    /// node's collision, from the stored inputs `raw` (`g` in f64).
    #[inline(always)]
    fn pre_step_energy_with(&self, stored: impl Fn([T; 9], &[f64; 9]) -> [T; 9] + Sync) -> PreStep {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let (wp, wm) = self.collision.omegas();
        let force = self.body_force;
        let rows: Vec<PreStep> = (0..ny)
            .into_par_iter()
            .map(|y| {
                let f = self.row_populations(y);
                let solid = &self.solid[y * nx..(y + 1) * nx];
                let mut terms = [const { Vec::new() }; 5];
                terms.iter_mut().for_each(|v| v.resize(nx, 0.0));
                let [t_e, t_c, t_phi, t_x, t_r] = terms.each_mut().map(|v| &mut v[..nx]);
                // Slices of length nx, so that the loop runs without bounds checks.
                let solid = &solid[..nx];
                let f = f.map(|v| &v[..nx]);
                // Blocks of nodes into local arrays (no output can alias an input), then the
                // terms branch-free (solid nodes select zeros, after computing from whatever
                // their storage holds), so the per-node loop vectorises; a short last block
                // leaves stale entries beyond `len`, computed and not kept.
                let zero = T::from_f64(0.0);
                let mut raw_b = [[zero; PRE_STEP_BLOCK]; 9];
                let mut fluid_b = [0.0f64; PRE_STEP_BLOCK];
                let mut weight_b = [0.0f64; PRE_STEP_BLOCK];
                let mut t = [[0.0f64; PRE_STEP_BLOCK]; 5];
                let mut x0 = 0;
                while x0 < nx {
                    let len = PRE_STEP_BLOCK.min(nx - x0);
                    for (rb, fi) in raw_b.iter_mut().zip(f.iter()) {
                        rb[..len].copy_from_slice(&fi[x0..x0 + len]);
                    }
                    for k in 0..len {
                        fluid_b[k] = if solid[x0 + k] == FLUID { 1.0 } else { 0.0 };
                        weight_b[k] = self.node_weight(x0 + k, y);
                    }
                    for k in 0..PRE_STEP_BLOCK {
                        let fluid = fluid_b[k] > 0.0;
                        let raw: [T; 9] = std::array::from_fn(|i| raw_b[i][k]);
                        let g: [f64; 9] = raw.map(|v| if fluid { v.to_f64() } else { 0.0 });
                        let pick = |v: f64| if fluid { v } else { 0.0 };
                        let (change, phi) = collision_energy_terms(&g, wp, wm, force);
                        t[0][k] = pick(node_energy(&g));
                        t[1][k] = pick(change);
                        t[2][k] = pick(phi);
                        t[3][k] = pick(weight_b[k] * (change + phi));
                        t[4][k] = pick(stored_change(stored(raw, &g), &g) - change);
                    }
                    for (row, tb) in [&mut *t_e, &mut *t_c, &mut *t_phi, &mut *t_x, &mut *t_r]
                        .into_iter()
                        .zip(&t)
                    {
                        row[x0..x0 + len].copy_from_slice(&tb[..len]);
                    }
                    x0 += len;
                }
                let sum = |t: &[f64]| t.iter().sum::<f64>();
                PreStep {
                    energy: sum(t_e),
                    collision: sum(t_c),
                    rounding: sum(t_r),
                    dissipation: sum(t_phi),
                    weighted_exchange: sum(t_x),
                }
            })
            .collect();
        rows.into_iter().fold(PreStep::default(), PreStep::add)
    }

    /// What node (x + c_x, y + c_y) next to fluid node (x, y) is, for the energy balance.
    fn meets(&self, x: isize, y: isize, c: [i32; 2]) -> Option<Meets> {
        let g = &self.grid;
        let (xn, yn) = (x + c[0] as isize, y + c[1] as isize);
        if g.is_interior(xn, yn) {
            return (self.solid[yn as usize * g.nx + xn as usize] != FLUID)
                .then_some(Meets::Obstacle);
        }
        let x_side = if xn < 0 {
            Some(Side::Left)
        } else if xn >= g.nx as isize {
            Some(Side::Right)
        } else {
            None
        };
        let y_side = if yn < 0 {
            Some(Side::Bottom)
        } else if yn >= g.ny as isize {
            Some(Side::Top)
        } else {
            None
        };
        let kind = |s: Side| match self.sides.get(s) {
            SideCondition::Wall { .. } => Meets::Wall,
            SideCondition::Periodic => Meets::Periodic,
            _ => Meets::Open,
        };
        // A corner ghost: the open side's, else a wall's, else periodic (which pass
        // wrote it only decides the term it is counted in, not the balance).
        let kinds = [x_side.map(kind), y_side.map(kind)];
        [Meets::Open, Meets::Wall, Meets::Periodic]
            .into_iter()
            .find(|k| kinds.contains(&Some(*k)))
    }

    /// E_q of the present state and, for the step just taken, what the boundaries brought
    /// into the fluid less what left it (see the module's comment). Only nodes on the
    /// lattice's edge or next to a solid node can have such populations; the others are
    /// told apart on the solid map first.
    fn post_step_energy(&self) -> PostStep {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let g = self.grid;
        let layout = self.layout;
        let solid = &self.solid;
        let rows: Vec<PostStep> = (0..ny)
            .into_par_iter()
            .map(|y| {
                let mut s = PostStep {
                    energy: self.row_energy(y),
                    ..PostStep::default()
                };
                // Nodes with a non-fluid neighbour (or on the lattice's edge): a pass over
                // the three rows of the solid map, branch-free.
                let row = |yy: usize| &solid[yy * nx..(yy + 1) * nx];
                let mut near = vec![true; nx];
                if y > 0 && y < ny - 1 {
                    let (below, here, above) = (row(y - 1), row(y), row(y + 1));
                    for x in 1..nx - 1 {
                        let mut any = false;
                        for r in [below, here, above] {
                            any |= (r[x - 1] != FLUID) | (r[x] != FLUID) | (r[x + 1] != FLUID);
                        }
                        near[x] = any;
                    }
                }
                for x in 0..nx {
                    if solid[y * nx + x] != FLUID || !near[x] {
                        continue;
                    }
                    let cell = g.idx(x as isize, y as isize);
                    for i in 1..9 {
                        let c = C[i];
                        // f_i entered from x − c_i; f*_i left towards x + c_i.
                        if let Some(m) = self.meets(x as isize, y as isize, [-c[0], -c[1]]) {
                            let v = self.f[layout.incoming(&g, cell, i)].to_f64();
                            *s.term(m) += v * v * INV_W[i] / 6.0;
                        }
                        if let Some(m) = self.meets(x as isize, y as isize, c) {
                            let v = self.f[layout.outgoing(&g, cell, i)].to_f64();
                            *s.term(m) -= v * v * INV_W[i] / 6.0;
                        }
                    }
                }
                s
            })
            .collect();
        rows.into_iter().fold(PostStep::default(), PostStep::add)
    }

    /// E_q of the fluid nodes of row `y` as stored now.
    fn row_energy(&self, y: usize) -> f64 {
        let nx = self.grid.nx;
        let f = self.row_populations(y);
        let solid = &self.solid[y * nx..(y + 1) * nx];
        let e: Vec<f64> = (0..nx)
            .map(|x| {
                let fluid = solid[x] == FLUID;
                node_energy(&std::array::from_fn(|i| {
                    if fluid {
                        f[i][x].to_f64()
                    } else {
                        0.0
                    }
                }))
            })
            .collect();
        e.iter().sum()
    }
}

impl PreStep {
    fn add(self, r: PreStep) -> PreStep {
        PreStep {
            energy: self.energy + r.energy,
            collision: self.collision + r.collision,
            rounding: self.rounding + r.rounding,
            dissipation: self.dissipation + r.dissipation,
            weighted_exchange: self.weighted_exchange + r.weighted_exchange,
        }
    }
}

impl PostStep {
    fn add(self, r: PostStep) -> PostStep {
        PostStep {
            energy: self.energy + r.energy,
            obstacles: self.obstacles + r.obstacles,
            walls: self.walls + r.walls,
            open: self.open + r.open,
            periodic: self.periodic + r.periodic,
        }
    }

    fn term(&mut self, m: Meets) -> &mut f64 {
        match m {
            Meets::Obstacle => &mut self.obstacles,
            Meets::Wall => &mut self.walls,
            Meets::Open => &mut self.open,
            Meets::Periodic => &mut self.periodic,
        }
    }
}

#[cfg(test)]
mod tests {
    //! The lattice energy balance closes to rounding (f64: its terms are sums of ~10⁴
    //! values of E_q's size, so a few hundred ε of the largest term) in every kind of step
    //! the solver takes: both kernels and both AA parities, open sides, moving walls, a
    //! body force, periodic sides, obstacles at rest and moving, halfway and interpolated
    //! links.
    use super::*;
    use crate::lbm::boundary::{BoundaryScheme, RigidMotion, Sides};
    use crate::lbm::collide::Collision;
    use crate::lbm::solver::{Kernel, SolverConfig};

    fn disk(nx: usize, ny: usize, cx: f64, cy: f64, r: f64) -> Vec<u32> {
        let mut m = vec![FLUID; nx * ny];
        for y in 0..ny {
            for x in 0..nx {
                if (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2) < r * r {
                    m[y * nx + x] = 0;
                }
            }
        }
        m
    }

    /// A channel with Zou–He pressure sides, a moving top wall, a body force and a disk
    /// at rest; `periodic` instead closes left and right periodically and moves the disk.
    fn solver<T: Real>(kernel: Kernel, scheme: BoundaryScheme, periodic: bool) -> Solver<T> {
        let (nx, ny) = (40, 22);
        let mut sides = Sides::periodic();
        *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
        *sides.get_mut(Side::Top) = SideCondition::Wall {
            velocity: [0.02, 0.0],
        };
        if !periodic {
            *sides.get_mut(Side::Left) = SideCondition::Pressure { density: 1.003 };
            *sides.get_mut(Side::Right) = SideCondition::Pressure { density: 0.998 };
        }
        let cfg = SolverConfig {
            nx,
            ny,
            collision: Collision::Trt {
                tau: 0.62,
                magic: 3.0 / 16.0,
            },
            body_force: [2e-6, -1e-6],
            sides,
            solid: disk(nx, ny, 15.3, 10.6, 4.2),
            kernel,
        };
        let mut s = Solver::<T>::new(cfg).unwrap();
        s.set_boundary_scheme(scheme);
        s.set_disks(vec![[15.3, 10.6, 4.2]]);
        // A state off equilibrium, so that every term is at work.
        s.initialize(|x, y| {
            let (x, y) = (x as f64, y as f64);
            (
                1.0 + 1e-3 * (0.3 * x).sin(),
                [0.01 * (0.2 * y).cos(), 0.004 * (0.1 * x).sin()],
            )
        });
        s
    }

    fn check<T: Real>(s: &mut Solver<T>, steps: usize, moving: bool, what: &str) -> LatticeEnergy {
        let mut total = LatticeEnergy::default();
        for k in 0..steps {
            if moving {
                let c = [15.3 + 0.05 * k as f64, 10.6 + 0.01 * k as f64];
                let motion = RigidMotion {
                    center: c,
                    velocity: [0.05, 0.01],
                    omega: 0.002,
                    prescribed: false,
                };
                let (nx, ny) = (s.grid().nx, s.grid().ny);
                s.update_obstacles(disk(nx, ny, c[0], c[1], 4.2), vec![motion])
                    .unwrap();
                s.set_disks(vec![[c[0], c[1], 4.2]]);
                let before = s.quadratic_energy();
                let step = s.step_measuring_energy();
                assert_eq!(step.before, before);
                total = total.then(&step);
            } else {
                total = total.then(&s.step_measuring_energy());
            }
            let e = total.error();
            assert!(
                e.abs() < 1e-12,
                "{what}: step {k}: error {e:e} in {total:?}"
            );
        }
        total
    }

    #[test]
    fn lattice_balance_closes_in_an_open_channel() {
        for kernel in [Kernel::AaPattern, Kernel::Reference] {
            for scheme in [
                BoundaryScheme::Halfway,
                BoundaryScheme::Bouzidi,
                BoundaryScheme::Quadratic,
            ] {
                let mut s = solver::<f64>(kernel, scheme, false);
                let t = check(&mut s, 30, false, &format!("{kernel:?} {scheme:?}"));
                // Every term is at work: energy supplied by the sides and the moving wall,
                // lost in the collisions; none through the disk at rest (halfway), a
                // transfer through the periodic sides (none here).
                assert!(t.open.abs() > 0.0 && t.walls.abs() > 0.0 && t.collision < 0.0);
                assert_eq!(t.periodic, 0.0);
                if scheme == BoundaryScheme::Halfway {
                    // In and out are the same values, summed apart.
                    let bound = 1e-15 * t.before;
                    assert!(t.obstacles.abs() < bound, "a disk at rest takes no energy");
                } else {
                    let bound = 1e-9 * t.before;
                    assert!(t.obstacles.abs() > bound, "interpolated links change E_q");
                }
            }
        }
    }

    #[test]
    fn lattice_balance_closes_with_a_moving_disk_and_periodic_sides() {
        // Spans through solid gaps too: the kernel then collides solid nodes, whose output
        // the links must overwrite wherever a fluid node reads it.
        for (scheme, gap) in [
            (BoundaryScheme::Halfway, 0),
            (BoundaryScheme::Halfway, 16),
            (BoundaryScheme::Bouzidi, 16),
        ] {
            let mut s = solver::<f64>(Kernel::AaPattern, scheme, true);
            s.set_span_gap_max(gap).unwrap();
            let t = check(&mut s, 24, true, &format!("moving {scheme:?}, gaps {gap}"));
            assert!(t.obstacles != 0.0 && t.periodic.abs() < 1e-15 * t.before);
            assert!(t.between != 0.0, "the remap changes E_q between the steps");
        }
    }

    /// In f32 storage the kernel's outputs differ from the formula's by ~10⁻⁷ of each
    /// population, which changes E_q by ~10⁻⁴ of the collision term; booked as the
    /// rounding term, the balance closes as tightly as at f64 (the same bound: its sums are
    /// in f64 of values stored exactly), in both kernels, open and periodic sides, at rest
    /// and moving.
    #[test]
    fn lattice_balance_closes_in_f32_with_the_rounding_booked() {
        for kernel in [Kernel::AaPattern, Kernel::Reference] {
            let mut s = solver::<f32>(kernel, BoundaryScheme::Halfway, false);
            let t = check(&mut s, 30, false, &format!("f32 {kernel:?}"));
            // The rounding is at work, and of the f32 storage's order.
            let r = (t.rounding / t.collision).abs();
            assert!(r > 1e-9 && r < 1e-2, "rounding/collision {r:e}");
        }
        let mut s = solver::<f32>(Kernel::AaPattern, BoundaryScheme::Bouzidi, true);
        s.set_span_gap_max(16).unwrap();
        check(&mut s, 24, true, "f32 moving Bouzidi, gaps 16");
        // At f64 the rounding is that of f64 arithmetic.
        let mut s = solver::<f64>(Kernel::AaPattern, BoundaryScheme::Halfway, false);
        let t = check(&mut s, 10, false, "f64");
        assert!((t.rounding / t.collision).abs() < 1e-12, "{t:?}");
    }
}
