//! Stamping the grains into the solid map: where each grain was stamped ([`Stamp`], with
//! the margins that tell when it must be restamped), which grains a remap restamps, the
//! unstamping and restamping passes, and the contact bridges between touching grains.
//! Owner k of the solid map is grain k.

use super::Coupling;
use crate::dem::PairEnds;
use crate::lbm::FLUID;

/// Where a grain was stamped in the solid map: its lattice centre and hydrodynamic radius,
/// and the node box that holds its nodes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Stamp {
    pub(super) center: [f64; 2],
    pub(super) radius: f64,
    pub(super) x: (usize, usize),
    pub(super) y: (usize, usize),
    /// Smallest distance of a node of the box to the circle, capped at ½ (set when the
    /// grain is stamped): while the centre stays closer than this to where it was stamped,
    /// no node crosses the circle and the stamp stands.
    pub(super) margin: f64,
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

impl Stamp {
    /// A stamp at lattice centre `c` with hydrodynamic radius `r` (lattice units) on an
    /// `nx` × `ny` lattice, before its margins are known.
    pub(super) fn new(c: [f64; 2], r: f64, nx: usize, ny: usize) -> Self {
        Stamp {
            center: c,
            radius: r,
            x: (
                (c[0] - r).floor().max(0.0) as usize,
                ((c[0] + r).ceil().max(0.0) as usize).min(nx - 1),
            ),
            y: (
                (c[1] - r).floor().max(0.0) as usize,
                ((c[1] + r).ceil().max(0.0) as usize).min(ny - 1),
            ),
            margin: 0.0,
            edge: [0; EDGE_NODES],
            edge_count: 0,
            edge_margin: 0.0,
        }
    }

    /// The same stamp to be restamped at the next remap whatever the move (margin 0).
    pub(super) fn reset(self) -> Self {
        Stamp {
            margin: 0.0,
            ..self
        }
    }

    /// Whether the grain stamped as `self` must be restamped at `new`: it moved by its
    /// stamp's margin or more (nodes cross the circle only then), or its radius changed;
    /// moved by less than the edge margin of an exact stamp, only if one of its edge
    /// nodes crossed.
    fn stale(&self, new: &Stamp, nx: usize) -> bool {
        let d = [
            new.center[0] - self.center[0],
            new.center[1] - self.center[1],
        ];
        let d2 = d[0] * d[0] + d[1] * d[1];
        self.radius != new.radius
            || (d2 >= self.margin.powi(2)
                && (self.margin == 0.0
                    || d2 >= self.edge_margin.powi(2)
                    || edge_crossed(nx, self, new)))
    }

    /// Whether the disks of two stamps overlap.
    fn overlaps(&self, other: &Stamp) -> bool {
        let d = [
            self.center[0] - other.center[0],
            self.center[1] - other.center[1],
        ];
        d[0] * d[0] + d[1] * d[1] < (self.radius + other.radius).powi(2)
    }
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

/// Radius (lattice units) of the bridge filled around the contact point of two grains whose
/// hydrodynamic disks touch or overlap: without it, a staircase leaves fluid nodes at the
/// contact (a node exactly at distance r from both centres is in neither disk), and D2Q9
/// links between such nodes let water through two touching grains. 1.5 covers the nodes
/// around the contact point and the diagonal links between them (tested for contacts at,
/// between and diagonal to lattice rows in `tests/coupled_validation.rs`).
const BRIDGE_RADIUS: f64 = 1.5;

/// The solid map being edited by a remap, with the nodes it touched: each once, with its
/// owner before the remap (for the change list sent to the solver).
pub(super) struct MapEdit {
    pub(super) map: Vec<u32>,
    /// Scratch, all false between remaps: nodes already in `touched`.
    seen: Vec<bool>,
    touched: Vec<(u32, u32)>,
}

impl MapEdit {
    pub(super) fn new(map: Vec<u32>, seen: Vec<bool>) -> Self {
        MapEdit {
            map,
            seen,
            touched: Vec::new(),
        }
    }

    /// Gives node `j` to `owner`.
    #[inline]
    fn set(&mut self, j: usize, owner: u32) {
        if !self.seen[j] {
            self.seen[j] = true;
            self.touched.push((j as u32, self.map[j]));
        }
        self.map[j] = owner;
    }

    /// The nodes whose owner changed, with their new owner.
    pub(super) fn changes(&self) -> Vec<(u32, u32)> {
        self.touched
            .iter()
            .filter(|&&(j, before)| self.map[j as usize] != before)
            .map(|&(j, _)| (j, self.map[j as usize]))
            .collect()
    }

    /// The edited map, and the scratch cleared for the next remap.
    pub(super) fn finish(mut self) -> (Vec<u32>, Vec<bool>) {
        for &(j, _) in &self.touched {
            self.seen[j as usize] = false;
        }
        (self.map, self.seen)
    }
}

/// Owner id of grain `k` in the solid map.
fn owner(k: usize) -> u32 {
    k as u32
}

impl Coupling {
    /// The grains a remap restamps, and which of them are entangled (their disk overlaps a
    /// neighbour's, so they do not own every node of their disk alone). `full`: all, none
    /// entangled (the map is rebuilt whole).
    ///
    /// Nodes a restamped grain frees may lie inside a neighbour's circle, and nodes it now
    /// covers may belong to a neighbour of higher rank, where their hydrodynamic disks
    /// overlap (before or after the move): such neighbours (among the DEM's pairs; disks
    /// within r_h ≤ r overlap only in contact) are restamped too, so the map is the one a
    /// whole rebuild gives. With r_h < r the disks of grains in contact do not overlap and
    /// no neighbour is restamped.
    pub(super) fn to_restamp(
        &self,
        stamps: &[Stamp],
        pairs: &[PairEnds],
        full: bool,
    ) -> (Vec<usize>, Vec<bool>) {
        let n = stamps.len();
        let moved: Vec<usize> = (0..n)
            .filter(|&k| full || self.stamps[k].stale(&stamps[k], self.nx))
            .collect();
        let mut entangled = vec![false; n];
        if full || moved.is_empty() {
            return (moved, entangled);
        }
        let mut own = vec![false; n];
        moved.iter().for_each(|&k| own[k] = true);
        let mut flag = own.clone();
        for p in pairs.iter().filter(|p| !p.wall) {
            let (a, b) = (p.a as usize, p.b as usize);
            if a < n
                && b < n
                && (own[a] || own[b])
                && (stamps[a].overlaps(&stamps[b]) || self.stamps[a].overlaps(&self.stamps[b]))
            {
                flag[a] = true;
                flag[b] = true;
                entangled[a] = true;
                entangled[b] = true;
            }
        }
        ((0..n).filter(|&k| flag[k]).collect(), entangled)
    }

    /// Frees the nodes of the last remap's bridges and of the entangled grains of `moved`
    /// (a local remap; the others are moved in one pass by [`Self::restamp`]).
    pub(super) fn unstamp(&self, edit: &mut MapEdit, moved: &[usize], entangled: &[bool]) {
        for &(j, o) in &self.bridges {
            if edit.map[j] == o {
                edit.set(j, FLUID);
            }
        }
        for &k in moved.iter().filter(|&&k| entangled[k]) {
            let s = self.stamps[k];
            for y in s.y.0..=s.y.1 {
                for x in s.x.0..=s.x.1 {
                    let j = y * self.nx + x;
                    if edit.map[j] == owner(k) {
                        edit.set(j, FLUID);
                    }
                }
            }
        }
    }

    /// Stamps the grains of `moved` at their new `stamps` into the map, and returns every
    /// grain's stamp (`stamped`: the stamps so far, updated in place; a grain's old stamp
    /// is read before it is replaced).
    pub(super) fn restamp(
        &self,
        edit: &mut MapEdit,
        stamps: &[Stamp],
        mut stamped: Vec<Stamp>,
        moved: &[usize],
        entangled: &[bool],
        full: bool,
    ) -> Vec<Stamp> {
        for &k in moved {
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
                        if d2 < r * r && edit.map[j] == FLUID {
                            edit.set(j, owner(k));
                        }
                    }
                }
            } else {
                // One pass over the old and new boxes: free the nodes the disk left, take
                // the fluid nodes it now covers (no other disk reaches them). The map holds
                // the old stamp exactly (the grain's nodes are those inside its old circle),
                // so only nodes that change side are read — unless the stamp was reset
                // (margin 0, after a removal freed nodes inside it).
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
                        let cur = edit.map[j];
                        if d2 < r * r {
                            if cur == FLUID {
                                edit.set(j, owner(k));
                            }
                        } else if cur == owner(k) {
                            edit.set(j, FLUID);
                        }
                    }
                }
            }
            edge.finish(&mut s);
            stamped[k] = s;
        }
        stamped
    }

    /// Fills the contact bridges between grains whose hydrodynamic disks touch or overlap
    /// (see [`BRIDGE_RADIUS`]); returns them as (node, owner). A bridge node belongs to the
    /// grain whose surface is nearer.
    pub(super) fn bridge(
        &self,
        edit: &mut MapEdit,
        stamps: &[Stamp],
        pairs: &[PairEnds],
    ) -> Vec<(usize, u32)> {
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
                    if dx * dx + dy * dy > r * r || edit.map[j] != FLUID {
                        continue;
                    }
                    let gap = |s: &Stamp| {
                        (x as f64 - s.center[0]).hypot(y as f64 - s.center[1]) - s.radius
                    };
                    let o = if gap(&a) <= gap(&b) {
                        owner(p.a as usize)
                    } else {
                        owner(p.b as usize)
                    };
                    edit.set(j, o);
                    bridges.push((j, o));
                }
            }
        }
        bridges
    }
}
