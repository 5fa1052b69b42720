//! The links of each row: the kernel's spans, the bounce-back, periodic and open links,
//! built from the solid map (whole, or only the rows and x-stretches a remap changed).

use super::link_types::{LinkRun, RowIndex};
use super::{Solver, SolverError, FLUID};
use crate::lbm::boundary::{BounceLink, OpenTarget, PeriodicLink, Side, SideCondition, ZouHeNode};
use crate::lbm::lattice::C;
use crate::lbm::real::Real;
use rayon::prelude::*;

/// Classification of a node as seen from a fluid neighbour.
pub(super) enum Source {
    Fluid,
    Solid(u32),
    Periodic(usize),
    Open,
}

/// What [`Solver::build_row`] finds in one row.
#[derive(Default)]
pub(super) struct RowLists {
    pub(super) spans: Vec<(u32, u32)>,
    pub(super) bounce: Vec<BounceLink>,
    /// The runs of one owner in `bounce`.
    pub(super) runs: Vec<LinkRun>,
    pub(super) periodic: Vec<PeriodicLink>,
}

/// A good [`Solver::set_span_gap_max`] for dense granular assemblies: a dense assembly cuts
/// every row into many short spans, and starting a span costs more than updating a few
/// extra nodes with the vector kernel (`erosim bench coupled`: 2025 grains of 8 h, 43 %
/// solid, fluid stage 2.3× faster with 16 than without merging; 4–1000 all within 10 %).
pub const DENSE_SPAN_GAP_MAX: u32 = 16;

/// Rows per block of the parallel bounce-back pass (fixed, so the summation order of the
/// momentum exchange, and hence the results, do not depend on the thread count).
pub(super) const LINK_BLOCK_ROWS: usize = 16;

impl<T: Real> Solver<T> {
    pub(super) fn classify(&self, x: isize, y: isize) -> Source {
        let g = &self.grid;
        if g.is_interior(x, y) {
            let o = self.solid[y as usize * g.nx + x as usize];
            return if o == FLUID {
                Source::Fluid
            } else {
                Source::Solid(o)
            };
        }
        let out_x = if x < 0 {
            Some(Side::Left)
        } else if x as usize >= g.nx {
            Some(Side::Right)
        } else {
            None
        };
        let out_y = if y < 0 {
            Some(Side::Bottom)
        } else if y as usize >= g.ny {
            Some(Side::Top)
        } else {
            None
        };
        // Precedence at corners: wall, then open, then periodic.
        let conds: Vec<Side> = [out_x, out_y].into_iter().flatten().collect();
        for &s in &conds {
            if let SideCondition::Wall { .. } = self.sides.get(s) {
                return Source::Solid((self.n_obstacles + s.index()) as u32);
            }
        }
        if conds.iter().any(|&s| self.sides.get(s).is_open()) {
            return Source::Open;
        }
        // All periodic: wrap and classify the image.
        let wx = x.rem_euclid(g.nx as isize);
        let wy = y.rem_euclid(g.ny as isize);
        match self.classify(wx, wy) {
            Source::Fluid => Source::Periodic(g.idx(wx, wy)),
            other => other,
        }
    }

    /// The spans, bounce-back links and periodic links of interior row `y`.
    pub(super) fn build_row(&self, y: usize) -> RowLists {
        let (bounce, periodic) = self.row_links(y, 0, self.grid.nx - 1);
        RowLists {
            spans: self.row_spans(y),
            runs: LinkRun::of(&bounce),
            bounce,
            periodic,
        }
    }

    /// The kernel's spans of interior row `y`.
    pub(super) fn row_spans(&self, y: usize) -> Vec<(u32, u32)> {
        let g = self.grid;
        let nx = g.nx;
        let row = &self.solid[y * nx..(y + 1) * nx];
        // The end of the run of nodes from `x` on whose fluidity is `fluid`, skipping
        // 16 nodes at a time where the whole block is alike (a vectorised test).
        let run_end = |mut x: usize, fluid: bool| {
            while x + 16 <= nx
                && row[x..x + 16]
                    .iter()
                    .fold(true, |all, &o| all & ((o == FLUID) == fluid))
            {
                x += 16;
            }
            while x < nx && (row[x] == FLUID) == fluid {
                x += 1;
            }
            x
        };
        let mut spans = Vec::new();
        let mut x = run_end(0, false);
        while x < nx {
            let end = run_end(x, true);
            push_span(
                &mut spans,
                g.idx(x as isize, y as isize) as u32,
                (end - x) as u32,
                self.span_gap_max,
            );
            x = run_end(end, false);
        }
        spans
    }

    /// The spans of row `y` after nodes x0..=x1 changed: the old ones when the change lies
    /// inside one span, away from its ends, and left no run of solid nodes longer than the
    /// gaps a span may hold within reach of it (a longer run would split the span; nodes
    /// turning fluid inside a span change nothing); else the row is scanned again.
    pub(super) fn row_spans_after_change(&self, y: usize, x0: usize, x1: usize) -> Vec<(u32, u32)> {
        let g = self.grid;
        let r = &self.rows;
        let old = &self.spans[r.spans[y] as usize..r.spans[y + 1] as usize];
        let base = g.idx(0, y as isize);
        let gap = self.span_gap_max as usize;
        let inside = old.iter().find(|&&(start, len)| {
            let (s0, s1) = (
                start as usize - base,
                start as usize - base + len as usize - 1,
            );
            s0 < x0 && x1 < s1
        });
        if let Some(&(start, len)) = inside {
            let (s0, s1) = (
                start as usize - base,
                start as usize - base + len as usize - 1,
            );
            let row = &self.solid[y * g.nx..(y + 1) * g.nx];
            let (w0, w1) = (x0.saturating_sub(gap + 1).max(s0), (x1 + gap + 1).min(s1));
            let mut run = 0;
            let split = row[w0..=w1].iter().any(|&o| {
                run = if o == FLUID { 0 } else { run + 1 };
                run > gap
            });
            if !split {
                return old.to_vec();
            }
        }
        self.row_spans(y)
    }

    /// The bounce-back and periodic links of the fluid nodes x0..=x1 of interior row `y`.
    pub(super) fn row_links(
        &self,
        y: usize,
        x0: usize,
        x1: usize,
    ) -> (Vec<BounceLink>, Vec<PeriodicLink>) {
        let g = self.grid;
        let y = y as isize;
        let (mut bounce, mut periodic) = (Vec::new(), Vec::new());
        let nx = g.nx;
        if y >= 1 && (y as usize) + 1 < g.ny && x0 >= 1 && x1 + 1 < nx {
            // Every neighbour is an interior node: read the three rows of the map directly
            // (the same links, in the same order, as below).
            let row = |dy: isize| &self.solid[(y + dy) as usize * nx..(y + dy + 1) as usize * nx];
            let rows = [row(-1), row(0), row(1)];
            for x in x0..=x1 {
                if rows[1][x] != FLUID {
                    continue;
                }
                let cell = g.idx(x as isize, y) as u32;
                for i in 1..9 {
                    let (sx, sy) = (x as isize - C[i][0] as isize, 1 - C[i][1] as isize);
                    let owner = rows[sy as usize][sx as usize];
                    if owner != FLUID {
                        bounce.push(BounceLink {
                            cell,
                            owner,
                            dir: i as u8,
                        });
                    }
                }
            }
            return (bounce, periodic);
        }
        for x in x0 as isize..=x1 as isize {
            if self.solid[y as usize * g.nx + x as usize] != FLUID {
                continue;
            }
            let cell = g.idx(x, y) as u32;
            for i in 1..9 {
                let (sx, sy) = (x - C[i][0] as isize, y - C[i][1] as isize);
                // Interior neighbours straight from the map; the sides' rules otherwise.
                let source = if g.is_interior(sx, sy) {
                    match self.solid[sy as usize * g.nx + sx as usize] {
                        FLUID => Source::Fluid,
                        o => Source::Solid(o),
                    }
                } else {
                    self.classify(sx, sy)
                };
                match source {
                    Source::Fluid | Source::Open => {}
                    Source::Solid(owner) => bounce.push(BounceLink {
                        cell,
                        owner,
                        dir: i as u8,
                    }),
                    Source::Periodic(src) => periodic.push(PeriodicLink {
                        cell,
                        dir: i as u8,
                        source: src as u32,
                    }),
                }
            }
        }
        (bounce, periodic)
    }

    /// Rebuilds the spans of the rows marked in `affected` and their links over the marked
    /// span of x (whole rows at the lattice's edges, where periodic and wall links live),
    /// keeping the other rows, and the row index. Many rows are rebuilt in parallel.
    pub(super) fn rebuild_rows(&mut self, affected: &[Option<(usize, usize)>]) {
        // The rows rebuilt are those whose nodes, or whose links' next nodes, changed.
        self.distances.mark_rows(affected);
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let rebuild = |y: usize, (x0, x1): (usize, usize)| -> RowLists {
            if y == 0 || y + 1 == ny || x0 == 0 || x1 + 1 >= nx {
                return self.build_row(y);
            }
            // Links are in x order: splice the rebuilt stretch into the old row.
            let old = &self.bounce[y];
            let x_of = |l: &BounceLink| self.grid.coords(l.cell as usize).0 as usize;
            let lo = old.partition_point(|l| x_of(l) < x0);
            let hi = old.partition_point(|l| x_of(l) <= x1);
            let (mid, periodic) = self.row_links(y, x0, x1);
            debug_assert!(periodic.is_empty(), "no periodic links inside the lattice");
            let mut bounce = Vec::with_capacity(old.len() - (hi - lo) + mid.len());
            bounce.extend_from_slice(&old[..lo]);
            bounce.extend_from_slice(&mid);
            bounce.extend_from_slice(&old[hi..]);
            let r = &self.rows;
            RowLists {
                spans: self.row_spans_after_change(y, x0, x1),
                runs: LinkRun::splice(&self.link_runs[y], &bounce, (lo, hi)),
                bounce,
                periodic: self.periodic[r.periodic[y] as usize..r.periodic[y + 1] as usize]
                    .to_vec(),
            }
        };
        let marked: Vec<(usize, (usize, usize))> = affected
            .iter()
            .enumerate()
            .filter_map(|(y, a)| a.map(|a| (y, a)))
            .collect();
        let built: Vec<(usize, RowLists)> = if marked.len() >= 16 {
            marked
                .par_iter()
                .map(|&(y, a)| (y, rebuild(y, a)))
                .collect()
        } else {
            marked.iter().map(|&(y, a)| (y, rebuild(y, a))).collect()
        };
        let mut spans = Vec::with_capacity(self.spans.len() + 64);
        let mut periodic = Vec::with_capacity(self.periodic.len());
        let (mut rs, mut rp) = (vec![0u32; ny + 1], vec![0u32; ny + 1]);
        let mut next = built.into_iter().peekable();
        for y in 0..ny {
            rs[y] = spans.len() as u32;
            rp[y] = periodic.len() as u32;
            if next.peek().is_some_and(|(yb, _)| *yb == y) {
                let (_, row) = next.next().expect("peeked");
                spans.extend_from_slice(&row.spans);
                periodic.extend_from_slice(&row.periodic);
                self.bounce[y] = row.bounce;
                self.link_runs[y] = row.runs;
            } else {
                let r = &self.rows;
                spans.extend_from_slice(&self.spans[r.spans[y] as usize..r.spans[y + 1] as usize]);
                periodic.extend_from_slice(
                    &self.periodic[r.periodic[y] as usize..r.periodic[y + 1] as usize],
                );
            }
        }
        rs[ny] = spans.len() as u32;
        rp[ny] = periodic.len() as u32;
        self.spans = spans;
        self.periodic = periodic;
        self.rows.spans = rs;
        self.rows.periodic = rp;
    }

    /// Rebuilds links, open nodes and fluid spans from the solid map and the sides.
    pub(super) fn build_links(&mut self) -> Result<(), SolverError> {
        self.distances.mark_all();
        let g = self.grid;
        self.open.clear();
        let rows: Vec<RowLists> = (0..g.ny)
            .into_par_iter()
            .map(|y| self.build_row(y))
            .collect();
        self.spans = rows.iter().flat_map(|r| r.spans.iter().copied()).collect();
        self.periodic = rows
            .iter()
            .flat_map(|r| r.periodic.iter().copied())
            .collect();
        (self.bounce, self.link_runs) = rows.into_iter().map(|r| (r.bounce, r.runs)).unzip();
        for side in Side::ALL {
            let cond = self.sides.get(side).clone();
            if !cond.is_open() {
                continue;
            }
            let count = if side.is_x() { g.ny } else { g.nx };
            if let SideCondition::Velocity { profile } = &cond {
                if profile.len() != count {
                    return Err(SolverError::ProfileLength(
                        side.name(),
                        profile.len(),
                        count,
                    ));
                }
            }
            for k in 0..count {
                let (x, y) = match side {
                    Side::Left => (0, k),
                    Side::Right => (g.nx - 1, k),
                    Side::Bottom => (k, 0),
                    Side::Top => (k, g.ny - 1),
                };
                if self.solid[y * g.nx + x] != FLUID {
                    return Err(SolverError::SolidOnOpenSide(side.name(), k));
                }
                let target = match &cond {
                    SideCondition::Pressure { density } => OpenTarget::Density(*density),
                    SideCondition::Velocity { profile } => OpenTarget::Velocity(profile[k]),
                    _ => unreachable!(),
                };
                self.open.push(ZouHeNode {
                    cell: g.idx(x as isize, y as isize) as u32,
                    side,
                    target,
                });
            }
        }
        self.open.sort_by_key(|n| n.cell);
        let row_of = |cell: u32| g.coords(cell as usize).1 as usize;
        let index = |cells: Vec<u32>| -> Vec<u32> {
            (0..=g.ny)
                .map(|y| cells.partition_point(|&c| row_of(c) < y) as u32)
                .collect()
        };
        self.rows = RowIndex {
            spans: index(self.spans.iter().map(|s| s.0).collect()),
            periodic: index(self.periodic.iter().map(|l| l.cell).collect()),
            open: index(self.open.iter().map(|n| n.cell).collect()),
        };
        Ok(())
    }
}

/// Appends the span (start, len) to one row's spans, merging it with the previous one when
/// the solid gap between them is at most `gap_max`.
pub(super) fn push_span(spans: &mut Vec<(u32, u32)>, start: u32, len: u32, gap_max: u32) {
    if let Some(last) = spans.last_mut() {
        if start - (last.0 + last.1) <= gap_max {
            last.1 = start + len - last.0;
            return;
        }
    }
    spans.push((start, len));
}
