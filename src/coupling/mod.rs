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
//! The remap is local: only the grains that moved since the last remap are unstamped from
//! their old bounding box and stamped into their new one, and only the nodes whose owner
//! changed reach the solver, which rebuilds the links of those rows only; its cost is
//! proportional to the moving grains' area, not to the lattice. When the number of grains
//! changes (a grain eroded away), owners are renumbered and the map is rebuilt whole.
//! Where two grains' hydrodynamic disks overlap, a node keeps the owner that covered it
//! first (with `hydrodynamic_radius_ratio` < 1 the disks of grains in contact never
//! overlap; at 1 the overlap is a fraction of a node).

use crate::dem::{Dem, Grains, PairEnds};
use crate::lbm::{Real, RigidMotion, Solver, SolverError, FLUID};
use crate::units::Units;

/// Where a grain was stamped in the solid map: its lattice centre and hydrodynamic radius,
/// and the node box that holds its nodes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Stamp {
    center: [f64; 2],
    radius: f64,
    x: (usize, usize),
    y: (usize, usize),
    /// Smallest distance of a node of the box to the circle, capped at ½ (set when the
    /// grain is stamped): while the centre stays closer than this to where it was stamped,
    /// no node crosses the circle and the stamp stands.
    margin: f64,
    /// The nodes nearest the circle (flat indices, the `edge_count` first), and the
    /// distance to the circle of the next nearest, capped at ½: while the centre stays
    /// closer than `edge_margin` to where it was stamped, only these nodes can cross the
    /// circle, and testing them tells whether the stamp stands (a bonded grain vibrating
    /// in place moves past its margin most steps, but rarely moves a node across).
    #[serde(default)]
    edge: [u32; EDGE_NODES],
    #[serde(default)]
    edge_count: u8,
    #[serde(default)]
    edge_margin: f64,
}

/// Whether a node of stamp `old`'s edge lies on the other side of `new`'s circle.
fn edge_crossed(nx: usize, old: &Stamp, new: &Stamp) -> bool {
    let (oc, or2, c, r2) = (
        old.center,
        old.radius * old.radius,
        new.center,
        new.radius * new.radius,
    );
    old.edge[..old.edge_count as usize].iter().any(|&j| {
        let (x, y) = ((j as usize % nx) as f64, (j as usize / nx) as f64);
        let (dx, dy) = (x - c[0], y - c[1]);
        let (ox, oy) = (x - oc[0], y - oc[1]);
        (dx * dx + dy * dy < r2) != (ox * ox + oy * oy < or2)
    })
}

/// How many of the nodes nearest its circle a stamp keeps.
const EDGE_NODES: usize = 8;

/// The nodes nearest a circle, kept while a grain is stamped: the `EDGE_NODES` smallest
/// distances |d − r| with their nodes, in increasing order, and the next smallest.
struct EdgeNodes {
    nearest: [(f64, u32); EDGE_NODES + 1],
    count: usize,
}

impl EdgeNodes {
    fn new() -> Self {
        EdgeNodes {
            nearest: [(f64::INFINITY, 0); EDGE_NODES + 1],
            count: 0,
        }
    }

    /// Offers node `j` at distance `gap` from the circle.
    #[inline]
    fn offer(&mut self, gap: f64, j: u32) {
        let last = EDGE_NODES;
        if self.count > last && gap >= self.nearest[last].0 {
            return;
        }
        let mut i = self.count.min(last);
        while i > 0 && self.nearest[i - 1].0 > gap {
            self.nearest[i] = self.nearest[i - 1];
            i -= 1;
        }
        self.nearest[i] = (gap, j);
        self.count = (self.count + 1).min(last + 1);
    }

    /// Sets the stamp's margin, edge nodes and edge margin (both margins capped at ½).
    fn finish(&self, s: &mut Stamp) {
        let kept = self.count.min(EDGE_NODES);
        s.margin = self.nearest[0].0.min(0.5);
        s.edge = std::array::from_fn(|i| if i < kept { self.nearest[i].1 } else { 0 });
        s.edge_count = kept as u8;
        s.edge_margin = if self.count > EDGE_NODES {
            self.nearest[EDGE_NODES].0.min(0.5)
        } else {
            0.5
        };
    }
}

/// The coupling's data: the fixed obstacles' map, and where each grain was last stamped.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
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
    /// Energy (kinetic + compression, J/m) of the fluid nodes uncovered by removed grains
    /// so far: a removed grain leaves fluid moving at its velocity, energy the fluid gets
    /// from no power term (the energy budget counts it as a source).
    pub removal_energy_j_m: f64,
    /// Per grain (in the order of `Grains`), where it was last stamped; empty before the
    /// first remap.
    stamps: Vec<Stamp>,
    /// The solid map as last given to the solver (fixed obstacles and grains).
    map: Vec<u32>,
    /// Scratch: nodes already recorded in this remap's change list.
    seen: Vec<bool>,
    /// Contact bridges of the last remap: (node, owner).
    bridges: Vec<(usize, u32)>,
    /// Grain ids, positions (m) and angles (rad) at the last remap.
    last: (Vec<u32>, Vec<[f64; 2]>, Vec<f64>),
    /// Velocities (m/s) and angular velocities (rad/s) the fluid saw at the last remap.
    motion: Motions,
    /// The grains' own mean velocities and angular velocities over the last two fluid steps
    /// (newest first; before `fluid_velocity` and the filter), each empty while unknown.
    step_means: [Motions; 2],
    /// The same at the remap before (whose moving terms the links still carry).
    prev_motion: Motions,
    /// Weight α of the new mean velocity in the motion the fluid sees, V_f ← V_f + α (V̄ −
    /// V_f), applied after `fluid_velocity`; 1 = no filter (the default). α < 1 damps the
    /// fast grain vibrations the fluid would otherwise feed back on (measured with step
    /// means: α = 0.1 or 0.3 keeps a bonded run with r_h = 0.8 r stable that blows up at
    /// 0.6 s unfiltered; α ≥ 0.7 only delays it), at the price of a lag of about 1/α fluid
    /// steps in the motion the fluid sees.
    pub velocity_filter: f64,
    /// Which grain motion the fluid sees (see [`FluidVelocity`]).
    pub fluid_velocity: FluidVelocity,
    /// The first `full_radius_grains` grains (the scenario's fixed disks, which a coupled
    /// run turns into fixed grains) are seen at their full radius, not at r_h.
    pub full_radius_grains: usize,
}

/// Radius (lattice units) of the bridge filled around the contact point of two grains whose
/// hydrodynamic disks touch or overlap: without it, a staircase leaves fluid nodes at the
/// contact (a node exactly at distance r from both centres is in neither disk), and D2Q9
/// links between such nodes let water through two touching grains. 1.5 covers the nodes
/// around the contact point and the diagonal links between them (tested for contacts at,
/// between and diagonal to lattice rows in `tests/coupled_validation.rs`).
const BRIDGE_RADIUS: f64 = 1.5;

/// Per-grain motions: velocities (m/s) and angular velocities (rad/s).
type Motions = (Vec<[f64; 2]>, Vec<f64>);

/// `m` renumbered after a removal for the `n` grains left (`mapping`: each old index to
/// its new one, none for a removed grain); None when `m` has not one entry per old grain.
fn renumbered(m: &Motions, mapping: &[Option<usize>], n: usize) -> Option<Motions> {
    if m.0.len() != mapping.len() {
        return None;
    }
    let mut kept = (vec![[0.0; 2]; n], vec![0.0; n]);
    for (k, i) in mapping.iter().enumerate() {
        if let Some(i) = *i {
            kept.0[i] = m.0[k];
            kept.1[i] = m.1[k];
        }
    }
    Some(kept)
}

/// Which grain motion the links' moving term carries (and I_G pairs with the force).
///
/// Why not simply the last step's mean: a fluid node in a one-node layer (between a grain
/// and a wall, or two grains) whose neighbours above and below are all solid has every
/// population moving along y bounced back each step, and the collision conserves momentum,
/// so its momentum along y just flips sign each step: an odd–even mode that nothing in the
/// fluid damps. The moving term of a grain whose step mean alternates pumps that mode,
/// whose force on the grain makes its step mean alternate in turn (measured at r_h = 0.8 r:
/// ×1.34 per 100 steps, until the run stops at Ma 0.3; docs/validation.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FluidVelocity {
    /// The grain's mean velocity over the last fluid step, V̄₁ = ΔX/Δt (and Δθ/Δt).
    StepMean,
    /// ¾ V̄₁ + ½ V̄₂ − ¼ V̄₃ over the last three step means (newest first): no component at
    /// the odd–even frequency (¾ − ½ − ¼ = 0), so that loop is open, and the same timing
    /// as V̄₁ for smooth motion (weights summing to 1 with zero first moment about V̄₁:
    /// ½ − 2·¼ = 0), so it adds no lag to the coupling, unlike the plain mean of two steps
    /// (measured: a settling grain's velocity after 900 steps differs from `step_mean`'s by
    /// 6e-6 relative, where the two-step mean made it fall 0.74 % less far). A jump in
    /// velocity is seen as ¾, 1¼, then 1 of it.
    #[default]
    OddEvenFiltered,
}

impl Coupling {
    /// A coupling over an `nx` × `ny` lattice whose fixed obstacles are `fixed_solid`
    /// (owners 0..`n_fixed`); the grains are stamped at the first remap.
    pub fn new(
        units: Units,
        first_node_m: [f64; 2],
        radius_ratio: f64,
        fixed_solid: Vec<u32>,
        n_fixed: usize,
        nx: usize,
        ny: usize,
    ) -> Self {
        Coupling {
            units,
            first_node_m,
            radius_ratio,
            fixed_solid,
            n_fixed,
            nx,
            ny,
            stamps: Vec::new(),
            map: Vec::new(),
            seen: vec![false; nx * ny],
            bridges: Vec::new(),
            last: (Vec::new(), Vec::new(), Vec::new()),
            motion: (Vec::new(), Vec::new()),
            step_means: Default::default(),
            prev_motion: (Vec::new(), Vec::new()),
            full_radius_grains: 0,
            removal_energy_j_m: 0.0,
            velocity_filter: 1.0,
            fluid_velocity: FluidVelocity::default(),
        }
    }

    /// Where grain `k` at lattice centre `c` with hydrodynamic radius `r` (lattice units)
    /// is stamped.
    fn stamp(&self, c: [f64; 2], r: f64) -> Stamp {
        Stamp {
            center: c,
            radius: r,
            x: (
                (c[0] - r).floor().max(0.0) as usize,
                ((c[0] + r).ceil().max(0.0) as usize).min(self.nx - 1),
            ),
            y: (
                (c[1] - r).floor().max(0.0) as usize,
                ((c[1] + r).ceil().max(0.0) as usize).min(self.ny - 1),
            ),
            margin: 0.0,
            edge: [0; EDGE_NODES],
            edge_count: 0,
            edge_margin: 0.0,
        }
    }

    /// r_h/r of grain `k`.
    pub fn hydrodynamic_ratio(&self, k: usize) -> f64 {
        if k < self.full_radius_grains {
            1.0
        } else {
            self.radius_ratio
        }
    }

    /// Lattice coordinates of an SI point (node (x, y) is at (x, y)).
    fn to_lattice(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.first_node_m[0]) / self.units.h,
            (p[1] - self.first_node_m[1]) / self.units.h,
        ]
    }

    /// Stage "remap": grain k owns the nodes strictly inside its hydrodynamic radius (owner
    /// n_fixed + k); moves the fluid's obstacles accordingly (see the module notes for the
    /// local update). Returns the momentum (lattice units) each owner gained from covered
    /// and uncovered nodes.
    ///
    /// `pairs` are the DEM's candidate pairs: grains whose hydrodynamic disks touch or
    /// overlap are joined by a bridge of solid nodes around their contact point (see
    /// [`BRIDGE_RADIUS`]), so no water passes between grains in contact when
    /// r_h = r; with r_h < r the disks of grains in contact never touch and no bridge is
    /// made.
    pub fn map_grains<T: Real>(
        &mut self,
        fluid: &mut Solver<T>,
        grains: &Grains,
        pairs: &[PairEnds],
    ) -> Result<Vec<[f64; 2]>, SolverError> {
        if !self.stamps.is_empty() && self.last.0 != grains.id {
            self.drop_removed(fluid, grains)?;
        }
        let h = self.units.h;
        let centers: Vec<[f64; 2]> = grains.pos.iter().map(|&p| self.to_lattice(p)).collect();
        let stamps: Vec<Stamp> = centers
            .iter()
            .zip(&grains.radius)
            .enumerate()
            .map(|(k, (&c, &r))| self.stamp(c, self.hydrodynamic_ratio(k) * r / h))
            .collect();
        let full = self.stamps.len() != grains.len();
        let mut map = if full {
            self.fixed_solid.clone()
        } else {
            std::mem::take(&mut self.map)
        };
        let owner = |k: usize| (self.n_fixed + k) as u32;
        // Nodes touched, each once, with its owner before the remap (for the change list).
        let mut touched: Vec<(u32, u32)> = Vec::new();
        let seen = &mut self.seen;
        let mut touch = |j: usize, before: u32| {
            if !seen[j] {
                seen[j] = true;
                touched.push((j as u32, before));
            }
        };
        // A grain is restamped when its covered nodes may have changed: it moved by its
        // stamp's margin or more (nodes cross the circle only then), or its radius changed.
        // Moved by less than the edge margin of an exact stamp, it is restamped only if one
        // of its edge nodes crossed.
        let moved: Vec<usize> = (0..grains.len())
            .filter(|&k| {
                full || {
                    let (old, new) = (&self.stamps[k], &stamps[k]);
                    let d = [new.center[0] - old.center[0], new.center[1] - old.center[1]];
                    let d2 = d[0] * d[0] + d[1] * d[1];
                    old.radius != new.radius
                        || (d2 >= old.margin.powi(2)
                            && (old.margin == 0.0
                                || d2 >= old.edge_margin.powi(2)
                                || edge_crossed(self.nx, old, new)))
                }
            })
            .collect();
        // Nodes a restamped grain frees may lie inside a neighbour's circle, and nodes it
        // now covers may belong to a neighbour of higher rank, where their hydrodynamic
        // disks overlap (before or after the move): such neighbours (among the DEM's pairs;
        // disks within r_h ≤ r overlap only in contact) are restamped too, so the map is the
        // one a whole rebuild gives. With r_h < r the disks of grains in contact do not
        // overlap and no neighbour is restamped.
        // `entangled`: restamped grains whose disk overlaps a neighbour's; the others own
        // every node of their disks alone and are restamped in one pass (below).
        let mut entangled = vec![false; grains.len()];
        let moved: Vec<usize> = if full || moved.is_empty() {
            moved
        } else {
            let n = grains.len();
            let mut own = vec![false; n];
            moved.iter().for_each(|&k| own[k] = true);
            let mut flag = own.clone();
            let overlap = |a: &Stamp, b: &Stamp| {
                let d = [a.center[0] - b.center[0], a.center[1] - b.center[1]];
                d[0] * d[0] + d[1] * d[1] < (a.radius + b.radius).powi(2)
            };
            for p in pairs.iter().filter(|p| !p.wall) {
                let (a, b) = (p.a as usize, p.b as usize);
                if a < n
                    && b < n
                    && (own[a] || own[b])
                    && (overlap(&stamps[a], &stamps[b])
                        || overlap(&self.stamps[a], &self.stamps[b]))
                {
                    flag[a] = true;
                    flag[b] = true;
                    entangled[a] = true;
                    entangled[b] = true;
                }
            }
            (0..n).filter(|&k| flag[k]).collect()
        };
        if !full {
            for &(j, o) in &self.bridges {
                if map[j] == o {
                    touch(j, o);
                    map[j] = self.fixed_solid[j];
                }
            }
            for &k in moved.iter().filter(|&&k| entangled[k]) {
                let s = self.stamps[k];
                for y in s.y.0..=s.y.1 {
                    for x in s.x.0..=s.x.1 {
                        let j = y * self.nx + x;
                        if map[j] == owner(k) {
                            touch(j, map[j]);
                            map[j] = self.fixed_solid[j];
                        }
                    }
                }
            }
        }
        // The stamps, updated in place (a grain's old stamp is read before it is replaced).
        let mut stamped: Vec<Stamp> = if full {
            stamps.clone()
        } else {
            std::mem::take(&mut self.stamps)
        };
        for &k in &moved {
            let mut s = stamps[k];
            let (c, r) = (s.center, s.radius);
            let mut edge = EdgeNodes::new();
            // Only nodes of the annulus |d − r| < ½ (padded against round-off) can lower
            // the margins below their cap.
            let (lo2, hi2) = ((r - 0.5 - 1e-9).max(0.0).powi(2), (r + 0.5 + 1e-9).powi(2));
            let mut near = |d2: f64, j: usize| {
                if d2 > lo2 && d2 < hi2 {
                    edge.offer((d2.sqrt() - r).abs(), j as u32);
                }
            };
            if full || entangled[k] {
                for y in s.y.0..=s.y.1 {
                    for x in s.x.0..=s.x.1 {
                        let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                        let d2 = dx * dx + dy * dy;
                        let j = y * self.nx + x;
                        near(d2, j);
                        if d2 < r * r && map[j] == FLUID {
                            touch(j, map[j]);
                            map[j] = owner(k);
                        }
                    }
                }
            } else {
                // One pass over the old and new boxes: free the nodes the disk left, take
                // the fluid nodes it now covers (no other disk reaches them). The map holds
                // the old stamp exactly (the grain's nodes are those inside its old circle
                // that are not fixed), so only nodes that change side are read — unless
                // the stamp was reset (margin 0, after a removal freed nodes inside it).
                let old = stamped[k];
                let exact = old.margin > 0.0;
                let (oc, or2) = (old.center, old.radius * old.radius);
                let (xs, ys) = (
                    old.x.0.min(s.x.0)..=old.x.1.max(s.x.1),
                    old.y.0.min(s.y.0)..=old.y.1.max(s.y.1),
                );
                for y in ys {
                    let in_y = (s.y.0..=s.y.1).contains(&y);
                    for x in xs.clone() {
                        let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                        let d2 = dx * dx + dy * dy;
                        if in_y && (s.x.0..=s.x.1).contains(&x) {
                            near(d2, y * self.nx + x);
                        }
                        if exact {
                            let (ox, oy) = (x as f64 - oc[0], y as f64 - oc[1]);
                            if (d2 < r * r) == (ox * ox + oy * oy < or2) {
                                continue;
                            }
                        }
                        let j = y * self.nx + x;
                        let cur = map[j];
                        if d2 < r * r {
                            if cur == FLUID {
                                touch(j, cur);
                                map[j] = owner(k);
                            }
                        } else if cur == owner(k) {
                            touch(j, cur);
                            map[j] = self.fixed_solid[j];
                        }
                    }
                }
            }
            edge.finish(&mut s);
            stamped[k] = s;
        }
        let mut bridges = Vec::new();
        // Pairs may be stale for a step after a grain was removed (indices past the end, or
        // renumbered): the touching test below only ever bridges disks that do touch.
        let n = stamps.len();
        for p in pairs
            .iter()
            .filter(|p| !p.wall && (p.a as usize) < n && (p.b as usize) < n && p.a != p.b)
        {
            let (a, b) = (stamps[p.a as usize], stamps[p.b as usize]);
            let d = [b.center[0] - a.center[0], b.center[1] - a.center[1]];
            let dist2 = d[0] * d[0] + d[1] * d[1];
            if dist2 > (a.radius + b.radius).powi(2) || dist2 == 0.0 {
                continue;
            }
            let t = a.radius / (a.radius + b.radius);
            let c = [a.center[0] + t * d[0], a.center[1] + t * d[1]];
            let r = BRIDGE_RADIUS;
            let (x0, x1) = ((c[0] - r).ceil().max(0.0) as usize, (c[0] + r).floor());
            let (y0, y1) = ((c[1] - r).ceil().max(0.0) as usize, (c[1] + r).floor());
            for y in y0..=(y1.max(0.0) as usize).min(self.ny - 1) {
                for x in x0..=(x1.max(0.0) as usize).min(self.nx - 1) {
                    let j = y * self.nx + x;
                    let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                    if dx * dx + dy * dy > r * r || map[j] != FLUID {
                        continue;
                    }
                    // The grain whose surface is nearer owns the node.
                    let gap = |s: &Stamp| {
                        (x as f64 - s.center[0]).hypot(y as f64 - s.center[1]) - s.radius
                    };
                    let o = if gap(&a) <= gap(&b) {
                        owner(p.a as usize)
                    } else {
                        owner(p.b as usize)
                    };
                    touch(j, map[j]);
                    map[j] = o;
                    bridges.push((j, o));
                }
            }
        }
        let bridges_before = std::mem::replace(&mut self.bridges, bridges);
        self.stamps = stamped;
        let (dt, n_fixed) = (self.units.dt, self.n_fixed);
        let (mut v_si, mut w_si) = self.grain_motion(grains);
        let same_grains = self.last.0 == grains.id;
        let step_mean = (v_si.clone(), w_si.clone());
        let [m2, m3] = &self.step_means;
        if self.fluid_velocity == FluidVelocity::OddEvenFiltered
            && same_grains
            && m2.0.len() == v_si.len()
            && m3.0.len() == v_si.len()
        {
            let mix = |a: f64, b: f64, c: f64| 0.75 * a + 0.5 * b - 0.25 * c;
            for (k, (v, w)) in v_si.iter_mut().zip(w_si.iter_mut()).enumerate() {
                let (b, c) = (m2.0[k], m3.0[k]);
                *v = [mix(v[0], b[0], c[0]), mix(v[1], b[1], c[1])];
                *w = mix(*w, m2.1[k], m3.1[k]);
            }
        }
        // The history stays aligned with the grains: when they changed, `step_mean` holds
        // their current velocities and the older mean is forgotten.
        let older = std::mem::replace(&mut self.step_means[0], step_mean);
        self.step_means[1] = if same_grains {
            older
        } else {
            Default::default()
        };
        // Optional low-pass filter of the motion the fluid sees (see `velocity_filter`).
        let a = self.velocity_filter;
        if a < 1.0 && self.motion.0.len() == v_si.len() && same_grains {
            for (k, (v, w)) in v_si.iter_mut().zip(w_si.iter_mut()).enumerate() {
                let (pv, pw) = (self.motion.0[k], self.motion.1[k]);
                *v = [pv[0] + a * (v[0] - pv[0]), pv[1] + a * (v[1] - pv[1])];
                *w = pw + a * (*w - pw);
            }
        }
        let vel: Vec<[f64; 2]> = v_si
            .iter()
            .map(|v| [v[0] * dt / h, v[1] * dt / h])
            .collect();
        let omega: Vec<f64> = w_si.iter().map(|w| w * dt).collect();
        let prev = std::mem::replace(&mut self.motion, (v_si, w_si));
        self.prev_motion = if same_grains {
            prev
        } else {
            self.motion.clone()
        };
        self.last = (grains.id.clone(), grains.pos.clone(), grains.theta.clone());
        // Nothing moved and nothing moves: links, moving terms (zero) and centres are as
        // they were; only the (zero) impulses are due.
        let at_rest = |m: &Motions| {
            m.0.iter().all(|v| v[0] == 0.0 && v[1] == 0.0) && m.1.iter().all(|&w| w == 0.0)
        };
        if !full
            && moved.is_empty()
            && self.bridges == bridges_before
            && at_rest(&self.motion)
            && at_rest(&self.prev_motion)
        {
            for &(j, _) in &touched {
                self.seen[j as usize] = false;
            }
            self.map = map;
            return Ok(vec![[0.0; 2]; n_fixed + grains.len()]);
        }
        // Fixed obstacles at rest (torques about the origin, unused), then the grains; a
        // fixed grain's motion is prescribed (its link damping is not needed).
        let fixed = RigidMotion {
            prescribed: true,
            ..Default::default()
        };
        let mut motion = vec![fixed; n_fixed];
        motion.extend((0..grains.len()).map(|k| RigidMotion {
            center: centers[k],
            velocity: vel[k],
            omega: omega[k],
            prescribed: grains.fixed[k],
        }));
        let impulse = if full {
            fluid.update_obstacles(map.clone(), motion)
        } else {
            let changes: Vec<(u32, u32)> = touched
                .iter()
                .filter(|&&(j, before)| map[j as usize] != before)
                .map(|&(j, _)| (j, map[j as usize]))
                .collect();
            fluid.update_obstacle_nodes(&changes, motion)
        };
        for &(j, _) in &touched {
            self.seen[j as usize] = false;
        }
        self.map = map;
        let impulse = match impulse {
            Ok(i) => i,
            Err(e) => {
                // The solver kept its old map: forget the stamps so the next remap is whole.
                self.stamps.clear();
                return Err(e);
            }
        };
        Ok(impulse)
    }

    /// The motion the fluid sees for each grain: its mean velocity and angular velocity over
    /// the last fluid step, (X − X_prev)/Δt and (θ − θ_prev)/Δt, when the grains are the
    /// same as at the last remap; their instantaneous velocities otherwise (first remap, a
    /// grain removed). Why the mean: the work of the hydrodynamic force held over the DEM
    /// substeps is F·ΔX = F·V̄ Δt, so the power I_G the fluid gives is the power the grains
    /// receive; and the DEM substeps resolve bond vibrations much faster than a fluid step,
    /// which a velocity sampled at the end of the substeps would alias (measured: a bonded
    /// assembly under a sliding lid diverged with the sampled velocity).
    fn grain_motion(&self, grains: &Grains) -> Motions {
        let dt = self.units.dt;
        if self.last.0 == grains.id {
            let v = grains
                .pos
                .iter()
                .zip(&self.last.1)
                .map(|(p, q)| [(p[0] - q[0]) / dt, (p[1] - q[1]) / dt])
                .collect();
            let w = grains
                .theta
                .iter()
                .zip(&self.last.2)
                .map(|(a, b)| (a - b) / dt)
                .collect();
            (v, w)
        } else {
            (grains.vel.clone(), grains.omega.clone())
        }
    }

    /// Grains removed since the last remap (eroded): their nodes become fluid moving at the
    /// grain's last velocity (the grain's momentum leaves with it), then the remaining
    /// owners are renumbered as the grains were, so the remap that follows stays local and
    /// no momentum of a removed grain lands on another. When grains were added or the
    /// history is unusable, the stamps are forgotten and the remap is whole.
    fn drop_removed<T: Real>(
        &mut self,
        fluid: &mut Solver<T>,
        grains: &Grains,
    ) -> Result<(), SolverError> {
        let index_of: std::collections::HashMap<u32, usize> = grains
            .id
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k))
            .collect();
        let mapping: Vec<Option<usize>> = self
            .last
            .0
            .iter()
            .map(|id| index_of.get(id).copied())
            .collect();
        let kept = mapping.iter().filter(|m| m.is_some()).count();
        if kept != grains.len()
            || self.stamps.len() != mapping.len()
            || self.motion.0.len() != mapping.len()
        {
            self.stamps.clear();
            return Ok(());
        }
        let n_fixed = self.n_fixed;
        let old_owner = |k: usize| (n_fixed + k) as u32;
        // Uncover the removed grains' nodes (and their bridges).
        let mut changes: Vec<(u32, u32)> = Vec::new();
        for (k, m) in mapping.iter().enumerate() {
            if m.is_some() {
                continue;
            }
            let s = self.stamps[k];
            for y in s.y.0..=s.y.1 {
                for x in s.x.0..=s.x.1 {
                    let j = y * self.nx + x;
                    if self.map[j] == old_owner(k) {
                        self.map[j] = self.fixed_solid[j];
                        changes.push((j as u32, self.map[j]));
                    }
                }
            }
        }
        for &(j, o) in &self.bridges {
            let k = o as usize - n_fixed;
            if mapping.get(k).is_some_and(|m| m.is_none()) && self.map[j] == o {
                self.map[j] = self.fixed_solid[j];
                changes.push((j as u32, self.map[j]));
            }
        }
        let h = self.units.h;
        let dt = self.units.dt;
        let (stamps, motion) = (&self.stamps, &self.motion);
        // The removed grains' nodes move at their last velocity.
        let mut surface = vec![RigidMotion::default(); n_fixed];
        surface.extend((0..mapping.len()).map(|k| {
            let v = motion.0[k];
            RigidMotion {
                center: stamps[k].center,
                velocity: [v[0] * dt / h, v[1] * dt / h],
                omega: motion.1[k] * dt,
                prescribed: false,
            }
        }));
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
        // Renumber.
        let relabel: Vec<u32> = (0..n_fixed as u32)
            .chain(
                mapping
                    .iter()
                    .map(|m| m.map_or(FLUID, |k| (n_fixed + k) as u32)),
            )
            .collect();
        fluid.relabel_obstacles(&relabel, n_fixed + grains.len())?;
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
        let n = grains.len();
        let (mut stamps, mut pos, mut theta) =
            (vec![self.stamps[0]; n], vec![[0.0; 2]; n], vec![0.0; n]);
        for (k, m) in mapping.iter().enumerate() {
            if let Some(i) = *m {
                // Restamped at the next remap (margin 0): nodes the removed grains freed may
                // lie inside their circles.
                stamps[i] = Stamp {
                    margin: 0.0,
                    ..self.stamps[k]
                };
                pos[i] = self.last.1[k];
                theta[i] = self.last.2[k];
            }
        }
        self.stamps = stamps;
        self.last = (grains.id.clone(), pos, theta);
        // The per-grain motions follow the grains (`motion`'s length was checked above; an
        // unknown earlier motion is taken as the last one, unknown step means are forgotten).
        let motion = renumbered(&self.motion, &mapping, n).unwrap_or_default();
        self.prev_motion =
            renumbered(&self.prev_motion, &mapping, n).unwrap_or_else(|| motion.clone());
        self.motion = motion;
        for m in &mut self.step_means {
            *m = renumbered(m, &mapping, n).unwrap_or_default();
        }
        Ok(())
    }

    /// The grain that moved most since the last remap: (index, distance in lattice
    /// spacings); None before the first remap or when the grains changed.
    pub fn largest_step_displacement(&self, grains: &Grains) -> Option<(usize, f64)> {
        if self.last.0 != grains.id {
            return None;
        }
        grains
            .pos
            .iter()
            .zip(&self.last.1)
            .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]) / self.units.h)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Velocities (m/s) and angular velocities (rad/s) of the grains as the fluid saw them
    /// at the last remap (see `grain_motion`): the ones to pair with the hydrodynamic
    /// force and torque in the power I_G = Σ (F·V + T ω).
    pub fn grain_motion_seen(&self) -> (&[[f64; 2]], &[f64]) {
        (&self.motion.0, &self.motion.1)
    }

    /// Stage "hydrodynamic forces → grains": the momentum exchanged in the last fluid step
    /// plus the remap impulse, in SI per metre of depth, becomes each grain's external force
    /// and torque for the DEM substeps that follow, except its self-damping part (Ladd's
    /// term −β V, −β_r ω from [`Solver::obstacle_link_damping`]), which the DEM applies at
    /// the current velocity in every substep.
    pub fn transfer_forces<T: Real>(&self, fluid: &Solver<T>, dem: &mut Dem, impulse: &[[f64; 2]]) {
        let u = &self.units;
        let damping = fluid.obstacle_link_damping();
        let (v_seen, w_seen) = (&self.motion.0, &self.motion.1);
        for k in 0..dem.grains.len() {
            let o = self.n_fixed + k;
            let f = fluid.obstacle_force(o);
            let j = impulse.get(o).copied().unwrap_or([0.0; 2]);
            let mut force = [u.force_to_si(f[0] + j[0]), u.force_to_si(f[1] + j[1])];
            // Torque per depth: a force times a length.
            let mut torque = u.force_to_si(fluid.obstacle_torque(o)) * u.h;
            // The part due to the grain's own motion (Ladd's term, −β V_seen) acts in the
            // substeps on the current velocity instead: held over the substeps, it is a
            // feedback lagged by a step, and bonded grains vibrate in rotation with periods
            // of a few fluid steps, which a damping lagged by more than a quarter period
            // drives instead of damping (measured: at rest, no flow, 12–17 cells per grain,
            // the grains' rotation grew ×10⁸ per 0.1 s until every bond broke). Momentum:
            // the fluid gave −β V_seen Δt, the grain receives about −β ΔX; the difference
            // telescopes over the steps (V_seen combines the last step means ΔX/Δt with
            // weights summing to 1), so it stays of order β Δt |V| and does not drift
            // (tests/coupling.rs).
            let d = damping.get(o).copied().unwrap_or([0.0; 4]);
            let t_si = |b: f64| u.force_to_si(b) * u.dt / u.h;
            let b_si = [
                t_si(d[0]),
                t_si(d[1]),
                t_si(d[2]),
                u.force_to_si(d[3]) * u.h * u.dt,
            ];
            if let (Some(v), Some(w)) = (v_seen.get(k), w_seen.get(k)) {
                force[0] += b_si[0] * v[0] + b_si[1] * v[1];
                force[1] += b_si[1] * v[0] + b_si[2] * v[1];
                torque += b_si[3] * w;
            }
            dem.set_external(k, force, torque);
            dem.set_damping(k, b_si);
        }
    }
}
