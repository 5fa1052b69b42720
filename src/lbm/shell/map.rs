//! The fast kernel's solid map and links, kept from step to step and edited only where a
//! disc's set of nodes changes (the result is the map the engine rebuilds every step; the
//! fast = plain test checks it).
//!
//! A disc's set of nodes {x : |x − X| < r} cannot change while its centre stays within
//! the *margin* of its last stamp, the smallest |√q − r| over the nodes it tested (≤ 1: a
//! node outside the tested box is more than r + 1 away). Discs that moved past their margin
//! are re-stamped in a rectangle R covering their old and new boxes: R is reset, every disc
//! overlapping it stamped again in id order (the last one owns a node, as in the engine),
//! the shells and links of R's one-node rim rebuilt. The other links only get the discs'
//! present lever arms and velocities.

use super::{Link, Owner, ShellDisc, ShellLattice};
use crate::lbm::lattice::{C, OPP};
use std::ops::RangeInclusive;

/// Where a disc was last stamped, its nodes there, and how far it may move before they
/// can change.
#[derive(Clone, Debug)]
pub(super) struct Stamp {
    centre: [f64; 2],
    radius: f64,
    margin: f64,
    nodes: Vec<u32>,
}

/// A rectangle of nodes, inclusive.
#[derive(Clone, Debug)]
struct Rect {
    i: RangeInclusive<i64>,
    j: RangeInclusive<i64>,
}

impl Rect {
    fn grown(&self, by: i64, nx: usize, ny: usize) -> Rect {
        Rect {
            i: (*self.i.start() - by).max(0)..=(*self.i.end() + by).min(nx as i64 - 1),
            j: (*self.j.start() - by).max(0)..=(*self.j.end() + by).min(ny as i64 - 1),
        }
    }

    fn overlaps(&self, o: &Rect) -> bool {
        self.i.start() <= o.i.end()
            && o.i.start() <= self.i.end()
            && self.j.start() <= o.j.end()
            && o.j.start() <= self.j.end()
    }

    fn nodes(&self) -> impl Iterator<Item = (i64, i64)> + '_ {
        self.j
            .clone()
            .flat_map(move |j| self.i.clone().map(move |i| (i, j)))
    }
}

/// The engine's test |x − X| < r on q = |x − X|²: the squares decide it except within
/// rounding of the circle, where the root is taken as the engine does.
#[inline]
fn inside(q: f64, r: f64) -> bool {
    let r2 = r * r;
    if (q - r2).abs() > 1e-9 * r2 {
        q < r2
    } else {
        q.sqrt() < r
    }
}

/// The nodes disc d covers (|x − X| < r, in node order) into `nodes`; returns its margin,
/// the smallest |√q − r| over the nodes of its box (at most 1).
fn disc_nodes(d: &ShellDisc, nx: usize, ny: usize, nodes: &mut Vec<u32>) -> f64 {
    nodes.clear();
    let r = d.radius;
    let mut margin: f64 = 1.0;
    let (is, js) = d.node_box(nx, ny);
    for jj in js {
        let dy = jj as f64 - d.centre[1];
        for ii in is.clone() {
            let dx = ii as f64 - d.centre[0];
            let q = dx * dx + dy * dy;
            margin = margin.min((q.sqrt() - r).abs());
            if inside(q, r) {
                nodes.push((jj as usize * nx + ii as usize) as u32);
            }
        }
    }
    margin
}

impl ShellLattice {
    /// The map of the present step: rebuilt when the discs are new or changed in number or
    /// radius, edited where discs moved past their margin otherwise, kept (lever arms and
    /// velocities refreshed) where none did.
    #[inline(never)]
    pub(super) fn map(&mut self, discs: &[ShellDisc]) {
        let same_discs = self.row_links.len() == self.ny
            && self.stamps.len() == discs.len()
            && self
                .stamps
                .iter()
                .zip(discs)
                .all(|(s, d)| s.radius == d.radius);
        if !same_discs {
            self.map_all(discs);
            return;
        }
        // Past its margin a disc's nodes may have changed: they are listed again, and only
        // a disc whose list changed is re-stamped (the others get the new margin). A small
        // allowance below the margin for the rounding of the distances.
        let mut moved = Vec::new();
        let mut nodes = std::mem::take(&mut self.scratch);
        for (k, d) in discs.iter().enumerate() {
            let s = &self.stamps[k];
            let (dx, dy) = (d.centre[0] - s.centre[0], d.centre[1] - s.centre[1]);
            if (dx * dx + dy * dy).sqrt() < s.margin * (1.0 - 1e-9) - 1e-12 {
                continue;
            }
            let margin = disc_nodes(d, self.nx, self.ny, &mut nodes);
            let s = &mut self.stamps[k];
            if nodes == s.nodes {
                (s.centre, s.margin) = (d.centre, margin);
            } else {
                moved.push(k);
            }
        }
        self.scratch = nodes;
        if !moved.is_empty() {
            self.restamp(discs, &moved);
        }
        self.refresh_links(discs);
    }

    /// The whole map from scratch: walls, the discs in id order, their shells and links,
    /// the wall rows' links; a disc node without a link is interior (fluid).
    fn map_all(&mut self, discs: &[ShellDisc]) {
        let (nx, ny) = (self.nx, self.ny);
        let n = nx * ny;
        for k in 0..n {
            let wall = self.is_wall_row(k / nx);
            self.solid[k] = wall;
            self.owner[k] = if wall { Owner::Wall } else { Owner::None };
        }
        self.deep.clear();
        self.deep.resize(n, false);
        self.region.resize(n, 0);
        self.rim.resize(n, 0);
        self.first_disc.resize(n, 0);
        self.stamps.clear();
        let mut marked = Vec::new();
        for (id, d) in discs.iter().enumerate() {
            let mut nodes = Vec::new();
            let margin = disc_nodes(d, nx, ny, &mut nodes);
            self.stamp_disc(id, d, &nodes, false, &mut marked);
            self.stamps.push(Stamp {
                centre: d.centre,
                radius: d.radius,
                margin,
                nodes,
            });
        }
        self.row_links.resize_with(ny, Vec::new);
        for r in &mut self.row_links {
            r.clear();
        }
        let mut interior = Vec::new();
        for &k in &marked {
            let k = k as usize;
            let linked = !self.deep[k] && self.push_links(k, discs);
            if !linked && !self.is_wall_row(k / nx) {
                interior.push(k);
            }
        }
        for j in self.face_rows() {
            for i in 0..nx {
                let k = j * nx + i;
                if self.owner[k] == Owner::Wall {
                    self.push_links(k, discs);
                }
            }
        }
        for k in interior {
            self.solid[k] = false;
        }
        self.crowded = (0..n).map(|k| self.solid_neighbours(k) >= 5).collect();
    }

    /// Stamps disc `id` on its `nodes` (only on those marked in `self.region` with the
    /// present generation when `in_region`), listing in `marked` the nodes it is the first
    /// disc to cover.
    fn stamp_disc(
        &mut self,
        id: usize,
        d: &ShellDisc,
        nodes: &[u32],
        in_region: bool,
        marked: &mut Vec<u32>,
    ) {
        let nx = self.nx;
        // A node closer than r − √2 to the centre has its eight neighbours within r: it is
        // interior whichever disc owns it, and needs no test for links.
        let rim2 = (d.radius - std::f64::consts::SQRT_2).max(0.0).powi(2);
        for &k in nodes {
            let k = k as usize;
            if in_region && self.region[k] != self.generation {
                continue;
            }
            let (dx, dy) = ((k % nx) as f64 - d.centre[0], (k / nx) as f64 - d.centre[1]);
            let q = dx * dx + dy * dy;
            if !matches!(self.owner[k], Owner::Disc(_)) {
                marked.push(k as u32);
                self.deep[k] = false;
                self.first_disc[k] = id as u32;
            }
            self.deep[k] |= q < rim2 * (1.0 - 1e-12);
            self.solid[k] = true;
            self.owner[k] = Owner::Disc(id as u32);
        }
    }

    /// Re-stamps the discs `moved` (past their margin) and everything their old and new
    /// boxes touch.
    fn restamp(&mut self, discs: &[ShellDisc], moved: &[usize]) {
        let (nx, ny) = (self.nx, self.ny);
        let rects: Vec<Rect> = moved
            .iter()
            .map(|&k| {
                let old = ShellDisc {
                    centre: self.stamps[k].centre,
                    ..discs[k]
                };
                let (oi, oj) = old.node_box(nx, ny);
                let (ni, nj) = discs[k].node_box(nx, ny);
                Rect {
                    i: (*oi.start()).min(*ni.start())..=(*oi.end()).max(*ni.end()),
                    j: (*oj.start()).min(*nj.start())..=(*oj.end()).max(*nj.end()),
                }
            })
            .collect();
        // Generation marks: R and its rim, without clearing between edits.
        self.generation += 1;
        let g = self.generation;
        for rect in &rects {
            for (i, j) in rect.nodes() {
                let k = j as usize * nx + i as usize;
                self.region[k] = g;
                let wall = self.is_wall_row(j as usize);
                self.solid[k] = wall;
                self.owner[k] = if wall { Owner::Wall } else { Owner::None };
                self.deep[k] = false;
            }
        }
        // The discs overlapping R, in id order, on R's nodes only.
        let mut marked = Vec::new();
        for (id, d) in discs.iter().enumerate() {
            let (bi, bj) = d.node_box(nx, ny);
            let bx = Rect { i: bi, j: bj };
            if !rects.iter().any(|r| r.overlaps(&bx)) {
                continue;
            }
            if moved.contains(&id) {
                let mut nodes = std::mem::take(&mut self.stamps[id].nodes);
                let margin = disc_nodes(d, nx, ny, &mut nodes);
                self.stamp_disc(id, d, &nodes, true, &mut marked);
                self.stamps[id] = Stamp {
                    centre: d.centre,
                    radius: d.radius,
                    margin,
                    nodes,
                };
            } else {
                let nodes = std::mem::take(&mut self.stamps[id].nodes);
                self.stamp_disc(id, d, &nodes, true, &mut marked);
                self.stamps[id].nodes = nodes;
            }
        }
        // The rim: R and one node around it, where shells and links may change.
        let mut rim = Vec::new();
        for rect in &rects {
            for (i, j) in rect.grown(1, nx, ny).nodes() {
                let k = j as usize * nx + i as usize;
                if self.rim[k] != g {
                    self.rim[k] = g;
                    rim.push(k);
                }
            }
        }
        // The links from the rim's solid nodes go: they end on fluid nodes of the rim or one
        // node further.
        let rows: Vec<usize> = {
            let mut rows: Vec<usize> = rects
                .iter()
                .flat_map(|r| r.grown(2, nx, ny).j.map(|j| j as usize))
                .collect();
            rows.sort_unstable();
            rows.dedup();
            rows
        };
        for &j in &rows {
            let marks = &self.rim;
            self.row_links[j].retain(|l| marks[l.solid as usize] != g);
        }
        let faces: Vec<usize> = self.face_rows().collect();
        for &k in &rim {
            match self.owner[k] {
                Owner::Disc(_) => {
                    self.solid[k] = true;
                    let linked = !self.deep[k] && self.push_links(k, discs);
                    if !linked && !self.is_wall_row(k / nx) {
                        self.solid[k] = false;
                    }
                }
                Owner::Wall if faces.contains(&(k / nx)) => {
                    self.push_links(k, discs);
                }
                _ => {}
            }
        }
        // Solid nodes changed in the rim: their neighbours' counts change one node further.
        for rect in &rects {
            for (i, j) in rect.grown(2, nx, ny).nodes() {
                let k = j as usize * nx + i as usize;
                self.crowded[k] = self.solid_neighbours(k) >= 5;
            }
        }
        // Each row's links in the order a full map lists them (so that the forces are
        // summed in the same order, and a run gives the same numbers either way).
        for &j in &rows {
            self.row_links[j].sort_unstable_by_key(|l| l.order);
        }
    }

    /// Solid or outside neighbours of node k (the engine's `IsolNb`).
    fn solid_neighbours(&self, k: usize) -> usize {
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let (i, j) = ((k % self.nx) as i64, (k / self.nx) as i64);
        (1..9)
            .filter(|&d| {
                let (ii, jj) = (i + C[d][0] as i64, j + C[d][1] as i64);
                ii < 0 || jj < 0 || ii >= nx || jj >= ny || self.solid[(jj * nx + ii) as usize]
            })
            .count()
    }

    /// The wall rows that face the fluid (their nodes carry the walls' links).
    fn face_rows(&self) -> impl Iterator<Item = usize> {
        let ny = self.ny;
        [
            (self.wall_rows[0] >= 0.0).then(|| self.wall_rows[0].floor() as usize),
            (self.wall_rows[1] <= (ny - 1) as f64).then(|| self.wall_rows[1].ceil() as usize),
        ]
        .into_iter()
        .flatten()
        .filter(move |&j| j < ny)
    }

    /// The links of solid node k to its fluid (uncovered) neighbours; whether it has any.
    fn push_links(&mut self, k: usize, discs: &[ShellDisc]) -> bool {
        let (nx, ny) = (self.nx, self.ny);
        let (i, j) = (k % nx, k / nx);
        let mut any = false;
        for n in 1..9 {
            let (ii, jj) = (i as i64 + C[n][0] as i64, j as i64 + C[n][1] as i64);
            if ii < 0 || jj < 0 || ii >= nx as i64 || jj >= ny as i64 {
                continue;
            }
            let k2 = jj as usize * nx + ii as usize;
            // Covered (wall or disc, interior included) is solid for the links, as in the
            // engine, where the interior returns to the fluid after the links are made.
            if self.owner[k2] != Owner::None {
                continue;
            }
            any = true;
            let mut link = Link::new(k2, k, (i, j), OPP[n], self.owner[k], discs);
            // A full map lists the disc nodes by the first disc covering them, then by node,
            // then the walls' nodes; each node's links by direction.
            let first = match self.owner[k] {
                Owner::Disc(_) => self.first_disc[k] as u64,
                _ => u32::MAX as u64,
            };
            link.order = (first << 36) | ((k as u64) << 4) | n as u64;
            self.row_links[k2 / nx].push(link);
        }
        any
    }

    /// Every disc link's lever arm and velocity from the discs' present state.
    fn refresh_links(&mut self, discs: &[ShellDisc]) {
        let nx = self.nx;
        for row in &mut self.row_links {
            for l in row.iter_mut() {
                if let Owner::Disc(id) = l.owner {
                    let k = l.solid as usize;
                    (l.arm, l.velocity) =
                        Link::kinematics((k % nx, k / nx), l.sigma as usize, &discs[id as usize]);
                }
            }
        }
    }
}
