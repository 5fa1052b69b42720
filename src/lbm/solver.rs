//! The D2Q9 solver: populations in structure-of-arrays form, the stream–collide kernels and
//! the boundary passes, one [`Solver::step`] per lattice time step.
//!
//! Two kernels compute the same step:
//! * [`Kernel::AaPattern`] (default, fast): Bailey et al. (2009) "AA" in-place pattern, one
//!   population array. Even steps collide each node in place, writing the result into the
//!   opposite slot; odd steps read from and write to the neighbours. Each node touches the
//!   same nine memory cells in both steps, so no second lattice is needed and nodes are
//!   independent (parallel over rows, deterministic for any thread count).
//! * [`Kernel::Reference`] (plain, for testing): two lattices, pull streaming, the collision
//!   written from the textbook formulas in f64. The fast kernel is tested equal to it.
//!
//! Where a population lives between steps depends on the kernel and the parity; the
//! boundary passes only use [`Layout::incoming`] and [`Layout::outgoing`], so they are shared.

use rayon::prelude::*;

use super::boundary::{
    zou_he, BounceLink, OpenTarget, PeriodicLink, RigidMotion, Side, SideCondition, Sides,
    ZouHeNode,
};
use super::collide::{collide, equilibrium_shifted, Collision, Model, Variant};
use super::grid::Grid;
use super::lattice::{C, OPP, W};
use super::real::Real;

/// Marker of a fluid node in the solid map.
pub const FLUID: u32 = u32::MAX;

/// Which stream–collide implementation a solver uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    AaPattern,
    Reference,
}

/// Where the populations are stored between two steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Layout {
    /// AA pattern, next step even: f_i(x) in slot i of x.
    AaNextEven,
    /// AA pattern, next step odd: f_i(x) in slot ī of x − c_i.
    AaNextOdd,
    /// Two-lattice pull: f_i(x) in slot i of x − c_i.
    Pull,
}

impl Layout {
    /// Flat storage index of the incoming population f_i at node `cell` (pre-collision).
    #[inline]
    pub fn incoming(self, grid: &Grid, cell: usize, i: usize) -> usize {
        let n = grid.len;
        match self {
            Layout::AaNextEven => i * n + cell,
            Layout::AaNextOdd => OPP[i] * n + (cell as isize - grid.offset(i)) as usize,
            Layout::Pull => i * n + (cell as isize - grid.offset(i)) as usize,
        }
    }

    /// Flat storage index of the post-collision population f*_i that left `cell` in the
    /// last step (valid only after a step).
    #[inline]
    pub fn outgoing(self, grid: &Grid, cell: usize, i: usize) -> usize {
        let n = grid.len;
        match self {
            // The last step was odd: written to the neighbour, slot i.
            Layout::AaNextEven => i * n + (cell as isize + grid.offset(i)) as usize,
            // The last step was even: written in place, opposite slot.
            Layout::AaNextOdd => OPP[i] * n + cell,
            Layout::Pull => i * n + cell,
        }
    }
}

/// What a solver is built from, in lattice units.
#[derive(Clone, Debug)]
pub struct SolverConfig {
    pub nx: usize,
    pub ny: usize,
    pub collision: Collision,
    /// Uniform body force per unit volume, lattice units.
    pub body_force: [f64; 2],
    pub sides: Sides,
    /// Interior solid map, `nx·ny` entries row-major: [`FLUID`] or the owning obstacle's id.
    pub solid: Vec<u32>,
    pub kernel: Kernel,
}

impl SolverConfig {
    /// A fully periodic box without obstacles (benchmarks, periodic tests).
    pub fn periodic(nx: usize, ny: usize, collision: Collision) -> Self {
        SolverConfig {
            nx,
            ny,
            collision,
            body_force: [0.0; 2],
            sides: Sides::periodic(),
            solid: vec![FLUID; nx * ny],
            kernel: Kernel::AaPattern,
        }
    }
}

/// Errors in building a solver (inconsistent lattice-level set-up).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SolverError {
    #[error("side `{0}` is periodic but the opposite side `{1}` is not")]
    UnpairedPeriodic(&'static str, &'static str),
    #[error("adjacent sides `{0}` and `{1}` are both open (pressure/velocity): the corner between two open sides is not supported; make one of them a wall or periodic")]
    AdjacentOpenSides(&'static str, &'static str),
    #[error("a solid node lies on the open side `{0}` at node {1}: obstacles must not touch pressure or velocity boundaries")]
    SolidOnOpenSide(&'static str, usize),
    #[error("the velocity profile of side `{0}` has {1} values, expected {2}")]
    ProfileLength(&'static str, usize, usize),
    #[error("the lattice must have at least 2×2 interior nodes, got {0}×{1}")]
    TooSmall(usize, usize),
    #[error("solid map has {0} entries, expected nx·ny = {1}")]
    SolidLength(usize, usize),
    #[error("node index {0} is outside the interior (nx·ny = {1})")]
    NodeOutOfRange(usize, usize),
    #[error("obstacle owner {0} is out of range: {1} owners")]
    OwnerOutOfRange(u32, usize),
}

/// Classification of a node as seen from a fluid neighbour.
enum Source {
    Fluid,
    Solid(u32),
    Periodic(usize),
    Open,
}

/// A raw pointer that may cross threads; every use documents why the accesses are disjoint.
#[derive(Clone, Copy)]
struct SharedPtr<T>(*mut T);
unsafe impl<T> Send for SharedPtr<T> {}
unsafe impl<T> Sync for SharedPtr<T> {}

/// What a checkpoint keeps of a solver: everything that is not rebuilt from its
/// configuration (the links are rebuilt from the solid map, in the same order).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SolverState {
    /// The population storage f − w, as f64 (exact for f32 storage too).
    pub f: Vec<f64>,
    pub layout: Layout,
    pub steps: u64,
    pub solid: Vec<u32>,
    pub n_obstacles: usize,
    /// The obstacles' rigid motion (their surface velocities on the links).
    pub motion: Vec<RigidMotion>,
    pub refill_debt: f64,
    pub link_damping: Vec<[f64; 4]>,
    pub ramp: OpenRamp,
}

/// The lattice Boltzmann solver.
pub struct Solver<T: Real> {
    grid: Grid,
    f: Vec<T>,
    /// Second lattice of the reference kernel (empty for the AA pattern).
    f_next: Vec<T>,
    layout: Layout,
    kernel: Kernel,
    collision: Collision,
    body_force: [f64; 2],
    model: Model<T>,
    variant: Variant,
    sides: Sides,
    solid: Vec<u32>,
    n_obstacles: usize,
    /// Bounce-back links of each interior row, in node order.
    bounce: Vec<Vec<BounceLink>>,
    periodic: Vec<PeriodicLink>,
    open: Vec<ZouHeNode>,
    /// Runs of nodes the kernel updates: (flat index of the first node, length), row by
    /// row. A run covers fluid nodes and the solid gaps of at most `span_gap_max` nodes
    /// between them (see [`Solver::set_span_gap_max`]).
    spans: Vec<(u32, u32)>,
    span_gap_max: u32,
    /// Per-row ranges of spans and links (for the fused double step).
    rows: RowIndex,
    /// Momentum exchanged in the last step, per owner: obstacles, then the four sides.
    forces: Vec<[f64; 2]>,
    /// Torque of the last step on each obstacle about its centre (when centres are set).
    torques: Vec<f64>,
    /// Excess mass Σ(ρ − 1) (lattice units) taken out of the fluid by covered nodes and not
    /// yet given back by refilled ones (see `update_obstacle_nodes`).
    refill_debt: f64,
    /// Self-damping per obstacle, summed over its links in the last step.
    link_damping: Vec<[f64; 4]>,
    /// Rigid motion of each obstacle (empty: all at rest, no torques), for Ladd's moving
    /// term on its links and the lever arms of the torques.
    motion: Vec<RigidMotion>,
    /// Velocity of each side's wall (zero for other sides), for the moving term.
    wall_velocity: [[f64; 2]; 4],
    /// Ramp of the open-boundary targets.
    ramp: OpenRamp,
    steps: u64,
    /// Wall time spent in the stages of the steps so far (not part of the state).
    times: SolverTimes,
}

/// Wall time a solver spent in its steps, s: the stream-and-collide kernel with the
/// bounce-back links (fused row by row; fused double steps count whole), then the rest of
/// the boundary passes (force sums, periodic and open sides).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SolverTimes {
    pub stream_collide_s: f64,
    pub boundaries_s: f64,
}

impl<T: Real> Solver<T> {
    pub fn new(cfg: SolverConfig) -> Result<Self, SolverError> {
        let SolverConfig {
            nx,
            ny,
            collision,
            body_force,
            sides,
            solid,
            kernel,
        } = cfg;
        if nx < 2 || ny < 2 {
            return Err(SolverError::TooSmall(nx, ny));
        }
        if solid.len() != nx * ny {
            return Err(SolverError::SolidLength(solid.len(), nx * ny));
        }
        validate_sides(&sides, nx, ny)?;
        let grid = Grid::new(nx, ny);
        let n_obstacles = solid
            .iter()
            .filter(|&&o| o != FLUID)
            .map(|&o| o as usize + 1)
            .max()
            .unwrap_or(0);
        let wall_velocity = std::array::from_fn(|k| match &sides.0[k] {
            SideCondition::Wall { velocity } => *velocity,
            _ => [0.0; 2],
        });
        let mut s = Solver {
            grid,
            f: vec![T::default(); 9 * grid.len],
            f_next: if kernel == Kernel::Reference {
                vec![T::default(); 9 * grid.len]
            } else {
                Vec::new()
            },
            layout: if kernel == Kernel::Reference {
                Layout::Pull
            } else {
                Layout::AaNextEven
            },
            kernel,
            collision,
            body_force,
            model: Model::new(collision, body_force),
            variant: Variant::of(collision, body_force),
            sides,
            solid,
            n_obstacles,
            bounce: Vec::new(),
            periodic: Vec::new(),
            open: Vec::new(),
            spans: Vec::new(),
            span_gap_max: 0,
            rows: RowIndex::default(),
            forces: vec![[0.0; 2]; n_obstacles + 4],
            torques: vec![0.0; n_obstacles],
            refill_debt: 0.0,
            link_damping: Vec::new(),
            motion: Vec::new(),
            wall_velocity,
            ramp: OpenRamp::FULL,
            steps: 0,
            times: SolverTimes::default(),
        };
        advise_huge_pages(&mut s.f);
        advise_huge_pages(&mut s.f_next);
        s.build_links()?;
        Ok(s)
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    pub fn collision(&self) -> Collision {
        self.collision
    }
    pub fn body_force(&self) -> [f64; 2] {
        self.body_force
    }
    pub fn sides(&self) -> &Sides {
        &self.sides
    }
    pub fn layout(&self) -> Layout {
        self.layout
    }
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }
    /// Steps taken since construction.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Number of obstacles (owners 0..n of the solid map).
    pub fn n_obstacles(&self) -> usize {
        self.n_obstacles
    }
    /// Interior solid map ([`FLUID`] or owner id), row-major.
    pub fn solid_map(&self) -> &[u32] {
        &self.solid
    }
    /// Whether interior node (x, y) is fluid.
    pub fn is_fluid(&self, x: usize, y: usize) -> bool {
        self.solid[y * self.grid.nx + x] == FLUID
    }
    /// The bounce-back links (obstacles and walls), row by row.
    pub fn bounce_links(&self) -> impl Iterator<Item = &BounceLink> {
        self.bounce.iter().flatten()
    }
    /// The open-boundary nodes.
    pub fn open_nodes(&self) -> &[ZouHeNode] {
        &self.open
    }
    /// Lets the kernel's spans run through solid gaps of up to `n` nodes (0: spans hold
    /// fluid nodes only, the default). The kernel then updates those solid nodes too, which
    /// is harmless in single steps: in either AA parity every node reads and writes only its
    /// own nine storage cells, so what a solid node computes is never read by a fluid node
    /// (the boundary links overwrite, after the kernel, the cells fluid nodes read from
    /// solid neighbours). It is not harmless in the fused double step, whose row wavefront
    /// runs the odd step of row y − 1 before the links of row y read the even step's
    /// outgoing populations, some of which lie in the odd-step cells of solid nodes of row
    /// y − 1: with `n` > 0, [`Self::run`] takes single steps.
    pub fn set_span_gap_max(&mut self, n: u32) -> Result<(), SolverError> {
        self.span_gap_max = n;
        self.build_links()
    }
    /// Fluid nodes of the lattice.
    pub fn fluid_nodes(&self) -> usize {
        self.solid.iter().filter(|&&o| o == FLUID).count()
    }
    /// Nodes the kernel updates per step: the fluid nodes and the short solid gaps merged
    /// into their spans.
    pub fn kernel_nodes(&self) -> usize {
        self.spans.iter().map(|s| s.1 as usize).sum()
    }
    /// Excess mass Σ(ρ − 1) (lattice units) the moving obstacles took out of the fluid by
    /// covering nodes and have not yet given back by refilling (see `update_obstacle_nodes`).
    pub fn refill_debt(&self) -> f64 {
        self.refill_debt
    }
    /// Storage of the populations, bytes.
    pub fn memory_bytes(&self) -> usize {
        (self.f.len() + self.f_next.len()) * std::mem::size_of::<T>()
            + self.solid.len() * 4
            + self.bounce.iter().map(Vec::len).sum::<usize>() * std::mem::size_of::<BounceLink>()
            + self.periodic.len() * std::mem::size_of::<PeriodicLink>()
    }

    /// Hydrodynamic force (momentum exchanged with the fluid during the last step, lattice
    /// units) on obstacle `id`.
    pub fn obstacle_force(&self, id: usize) -> [f64; 2] {
        self.forces[id]
    }
    /// Torque (lattice units) of the last step on obstacle `id` about the centre given by
    /// [`RigidMotion`] of the last obstacle update (0 when none was given).
    pub fn obstacle_torque(&self, id: usize) -> f64 {
        self.torques.get(id).copied().unwrap_or(0.0)
    }

    /// The obstacles' rigid motion, as set by the last obstacle update.
    pub fn obstacle_motion(&self) -> &[RigidMotion] {
        &self.motion
    }

    /// Scales the pressure/velocity targets of the open sides (a ramp from a reference
    /// state); [`OpenRamp::FULL`] applies them as given.
    pub fn set_open_ramp(&mut self, ramp: OpenRamp) {
        self.ramp = ramp;
    }

    /// Per obstacle, how its hydrodynamic force and torque depend on its own motion through
    /// Ladd's term on its links: [β_xx, β_xy, β_yy, β_r] with ∂F/∂V = −β = −Σ 6 w_i c_i c_iᵀ
    /// and ∂T/∂ω = −β_r = −Σ 6 w_i (a × c_i)², a the lever arm from the centre to the
    /// link's midpoint (lattice units, ρ = 1).
    ///
    /// Summed over the links in each step with the momentum exchange (empty before the
    /// first); 0 for an obstacle whose motion is prescribed ([`RigidMotion::prescribed`]).
    pub fn obstacle_link_damping(&self) -> &[[f64; 4]] {
        &self.link_damping
    }

    /// Hydrodynamic force of the last step on the wall of a side (lattice units).
    pub fn wall_force(&self, side: Side) -> [f64; 2] {
        self.forces[self.n_obstacles + side.index()]
    }

    fn classify(&self, x: isize, y: isize) -> Source {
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
    fn build_row(&self, y: usize) -> RowLists {
        let (bounce, periodic) = self.row_links(y, 0, self.grid.nx - 1);
        RowLists {
            spans: self.row_spans(y),
            bounce,
            periodic,
        }
    }

    /// The kernel's spans of interior row `y`.
    fn row_spans(&self, y: usize) -> Vec<(u32, u32)> {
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
    fn row_spans_after_change(&self, y: usize, x0: usize, x1: usize) -> Vec<(u32, u32)> {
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
    fn row_links(&self, y: usize, x0: usize, x1: usize) -> (Vec<BounceLink>, Vec<PeriodicLink>) {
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
    fn rebuild_rows(&mut self, affected: &[Option<(usize, usize)>]) {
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
    fn build_links(&mut self) -> Result<(), SolverError> {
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
        self.bounce = rows.into_iter().map(|r| r.bounce).collect();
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
        let g = self.grid;
        let n_owners = motion.len();
        // Checks first, so that an error leaves the solver as it was.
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
        let mut impulse = vec![[0.0; 2]; n_owners];
        // Covered nodes: their momentum goes to the new owner, their mass to the debt.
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
        let old: Vec<u32> = changes
            .iter()
            .map(|&(k, _)| self.solid[k as usize])
            .collect();
        for &(k, new) in changes {
            self.solid[k as usize] = new;
        }
        // Uncovered nodes: equilibrium at the surface velocity, density of the neighbours
        // that were fluid before and after.
        let uncovered: std::collections::HashSet<u32> = changes
            .iter()
            .zip(&old)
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
        for (&(k, new), &was) in changes.iter().zip(&old) {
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
        // Rows whose spans or links can change: those of changed nodes and their neighbours
        // (wrapped, for periodic images).
        // Per row, the span of x whose links can change (a changed node's 3×3
        // neighbourhood; the whole row where it wraps around a periodic edge).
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
        // Wall links are numbered after the obstacles: a new obstacle count renumbers them
        // all, so the whole list is rebuilt; otherwise only the affected rows.
        let count_changed = n_owners != self.n_obstacles;
        self.n_obstacles = n_owners;
        self.forces = vec![[0.0; 2]; n_owners + 4];
        self.torques = vec![0.0; n_owners];
        if count_changed {
            self.build_links()?;
        } else if !changes.is_empty() {
            self.rebuild_rows(&affected);
        }
        self.motion = motion;
        Ok(impulse)
    }

    /// The state a checkpoint keeps (see [`SolverState`]).
    pub fn state(&self) -> SolverState {
        SolverState {
            f: self.f.iter().map(|v| v.to_f64()).collect(),
            layout: self.layout,
            steps: self.steps,
            solid: self.solid.clone(),
            n_obstacles: self.n_obstacles,
            motion: self.motion.clone(),
            refill_debt: self.refill_debt,
            link_damping: self.link_damping.clone(),
            ramp: self.ramp,
        }
    }

    /// Puts a solver built from the same configuration back into a checkpointed state;
    /// the next steps are then bit-identical to those the checkpointed solver would have
    /// taken.
    pub fn restore(&mut self, st: SolverState) -> Result<(), SolverError> {
        if st.f.len() != self.f.len() || st.solid.len() != self.solid.len() {
            return Err(SolverError::SolidLength(st.solid.len(), self.solid.len()));
        }
        self.solid = st.solid;
        self.n_obstacles = st.n_obstacles;
        if st.motion.len() > st.n_obstacles {
            return Err(SolverError::OwnerOutOfRange(
                st.motion.len() as u32,
                st.n_obstacles,
            ));
        }
        self.motion = st.motion;
        self.build_links()?;
        self.forces = vec![[0.0; 2]; self.n_obstacles + 4];
        self.torques = vec![0.0; self.n_obstacles];
        for (dst, src) in self.f.iter_mut().zip(st.f) {
            *dst = T::from_f64(src);
        }
        self.layout = st.layout;
        self.steps = st.steps;
        self.refill_debt = st.refill_debt;
        self.link_damping = st.link_damping;
        self.ramp = st.ramp;
        Ok(())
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
        for link in self.bounce.iter_mut().flatten() {
            let o = link.owner as usize;
            link.owner = if o < old {
                mapping[o]
            } else {
                (o - old + n_owners) as u32
            };
        }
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

    /// Sets every interior node to the equilibrium of the density and velocity returned by
    /// `state(x, y)` (lattice units). The velocity is the physical one: under Guo forcing the
    /// stored momentum is ρu − F/2.
    pub fn initialize(&mut self, state: impl Fn(usize, usize) -> (f64, [f64; 2])) {
        let g = self.grid;
        for y in 0..g.ny {
            for x in 0..g.nx {
                let (rho, u) = state(x, y);
                let u_raw = [
                    u[0] - 0.5 * self.body_force[0] / rho,
                    u[1] - 0.5 * self.body_force[1] / rho,
                ];
                self.set_populations(x, y, &equilibrium_shifted(rho, u_raw).map(|gi| gi));
            }
        }
    }

    /// Writes the shifted incoming populations g_i = f_i − w_i of node (x, y).
    pub fn set_populations(&mut self, x: usize, y: usize, g: &[f64; 9]) {
        let cell = self.grid.idx(x as isize, y as isize);
        for (i, gi) in g.iter().enumerate() {
            let k = self.layout.incoming(&self.grid, cell, i);
            self.f[k] = T::from_f64(*gi);
        }
    }

    /// The stored incoming populations f_i − w_i of the interior nodes of row `y`, one
    /// slice per direction i, indexed by x (0..nx): for passes over the whole fluid.
    pub fn row_populations(&self, y: usize) -> [&[T]; 9] {
        let g = &self.grid;
        let first = g.idx(0, y as isize);
        std::array::from_fn(|i| {
            let start = self.layout.incoming(g, first, i);
            &self.f[start..start + g.nx]
        })
    }

    /// Full incoming (pre-collision) populations f_i of interior node (x, y).
    pub fn populations(&self, x: usize, y: usize) -> [f64; 9] {
        let cell = self.grid.idx(x as isize, y as isize);
        std::array::from_fn(|i| self.f[self.layout.incoming(&self.grid, cell, i)].to_f64() + W[i])
    }

    /// One lattice time step: stream and collide every fluid node, then the boundary passes
    /// (bounce-back with momentum exchange, periodic, Zou–He). With the AA kernel the
    /// bounce-back links of each row run right after the kernel of the next row, while the
    /// populations they read are still in cache (see [`Self::sweep`]).
    pub fn step(&mut self) {
        let t = std::time::Instant::now();
        let sums = match self.kernel {
            Kernel::AaPattern => {
                let even = self.layout == Layout::AaNextEven;
                self.layout = if even {
                    Layout::AaNextOdd
                } else {
                    Layout::AaNextEven
                };
                let kernel = self.aa_kernel();
                self.sweep(Some((&kernel, even)))
            }
            Kernel::Reference => {
                self.stream_collide_reference();
                self.sweep(None)
            }
        };
        let t_sweep = t.elapsed().as_secs_f64();
        self.finish_boundaries(sums);
        self.times.stream_collide_s += t_sweep;
        self.times.boundaries_s += t.elapsed().as_secs_f64() - t_sweep;
        self.steps += 1;
    }

    /// Wall time spent so far in the kernel and the boundary passes.
    pub fn times(&self) -> SolverTimes {
        self.times
    }

    /// Runs `n` steps. With the AA kernel (and no solid gaps in the spans), pairs of steps
    /// are fused into one sweep over memory (`double_step_aa`); the results are
    /// bit-identical to `n` single steps.
    pub fn run(&mut self, n: u64) {
        let mut left = n;
        while left > 0 {
            if left >= 2
                && self.kernel == Kernel::AaPattern
                && self.layout == Layout::AaNextEven
                && self.span_gap_max == 0
            {
                let t = std::time::Instant::now();
                self.double_step_aa();
                self.times.stream_collide_s += t.elapsed().as_secs_f64();
                left -= 2;
            } else {
                self.step();
                left -= 1;
            }
        }
    }

    /// Runs `n` steps one at a time (no fusion), e.g. to compare against [`Self::run`].
    pub fn run_unfused(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    fn links(&self) -> BoundaryLinks<'_> {
        BoundaryLinks {
            grid: self.grid,
            bounce: &self.bounce,
            periodic: &self.periodic,
            open: &self.open,
            rows: &self.rows,
            motion: &self.motion,
            wall_velocity: self.wall_velocity,
            n_obstacles: self.n_obstacles,
            body_force: self.body_force,
            ramp: self.ramp,
        }
    }

    fn aa_kernel(&mut self) -> AaKernel<T> {
        AaKernel {
            base: SharedPtr(self.f.as_mut_ptr()),
            n: self.grid.len,
            offs: self.grid.offsets(),
            model: self.model,
            variant: self.variant,
        }
    }

    /// Bands of whole link blocks ([`LINK_BLOCK_ROWS`] rows), about four per thread so that
    /// idle threads can take over: (first row, last row) of each.
    fn bands(&self) -> Vec<(usize, usize)> {
        let ny = self.grid.ny;
        let blocks = ny.div_ceil(LINK_BLOCK_ROWS);
        let n = (4 * rayon::current_num_threads()).clamp(1, blocks);
        (0..n)
            .map(|b| {
                let (b0, b1) = (b * blocks / n, (b + 1) * blocks / n);
                (b0 * LINK_BLOCK_ROWS, (b1 * LINK_BLOCK_ROWS).min(ny) - 1)
            })
            .collect()
    }

    /// The kernel (when given: the AA kernel and the parity of the step, with `self.layout`
    /// already the one after the step) and the bounce-back links with their momentum
    /// exchange, as a row wavefront over bands of rows in parallel: in each band, the
    /// links of row y run after the kernels of rows y − 1, y and y + 1. That order is
    /// needed, not only fast: a link writes a storage cell of its solid node (see
    /// [`AaKernel::spans`]), which the kernel of that node's row may overwrite when its
    /// span runs through a solid gap. The first and last rows of every band get their
    /// kernel first, so no band waits for another. Returns the momentum exchange summed
    /// per block of rows, in row order (independent of the thread count).
    fn sweep(&mut self, kernel: Option<(&AaKernel<T>, bool)>) -> Vec<BlockSums> {
        let bands = self.bands();
        let f = SharedPtr(self.f.as_mut_ptr());
        let layout = self.layout;
        let links = self.links();
        let (rows, spans) = (&self.rows, &self.spans);
        let row_spans = |y: usize| &spans[rows.spans[y] as usize..rows.spans[y + 1] as usize];
        if let Some((k, even)) = kernel {
            // SAFETY: distinct rows are disjoint spans (see `AaKernel::spans`).
            bands.par_iter().for_each(|&(first, last)| unsafe {
                k.spans(row_spans(first), even);
                if last != first {
                    k.spans(row_spans(last), even);
                }
            });
        }
        let n_owners = self.n_obstacles + 4;
        let per_band: Vec<Vec<BlockSums>> = bands
            .par_iter()
            .map_init(
                || vec![u32::MAX; n_owners],
                |slots, &(first, last)| {
                    let mut out = Vec::new();
                    for y0 in (first..=last).step_by(LINK_BLOCK_ROWS) {
                        let mut sums = BlockSums::default();
                        for y in y0..(y0 + LINK_BLOCK_ROWS).min(last + 1) {
                            // SAFETY: the kernels write their own rows' cells; the links of
                            // row y write cells of solid or ghost nodes next to row y,
                            // after the kernels of rows y − 1, y + 1 (phase 1, or earlier
                            // in this band) and read cells only row y's kernel wrote.
                            unsafe {
                                if let Some((k, even)) = kernel {
                                    if y + 1 < last {
                                        k.spans(row_spans(y + 1), even);
                                    }
                                }
                                links.bounce_row(f, layout, y, Some((&mut sums, &mut *slots)));
                            }
                        }
                        for &o in &sums.owners {
                            slots[o as usize] = u32::MAX;
                        }
                        out.push(sums);
                    }
                    out
                },
            )
            .collect();
        per_band.into_iter().flatten().collect()
    }

    /// After [`Self::sweep`]: the momentum exchange summed over the blocks (in row order),
    /// then the periodic and open sides.
    fn finish_boundaries(&mut self, sums: Vec<BlockSums>) {
        let n = self.n_obstacles;
        let mut forces = vec![[0.0; 2]; n + 4];
        let mut torques = vec![0.0; n];
        let mut damping = vec![[0.0; 4]; n];
        for block in &sums {
            for (&o, v) in block.owners.iter().zip(&block.sums) {
                let o = o as usize;
                forces[o][0] += v[0];
                forces[o][1] += v[1];
                if o < n {
                    torques[o] += v[2];
                    let d = &mut damping[o];
                    d[0] += v[3];
                    d[1] += v[4];
                    d[2] += v[5];
                    d[3] += v[6];
                }
            }
        }
        self.forces = forces;
        self.torques = torques;
        self.link_damping = damping;
        let f = SharedPtr(self.f.as_mut_ptr());
        let links = self.links();
        // SAFETY: exclusive access through `&mut self`, after the bounce-back links.
        unsafe { links.periodic_and_open(f, self.layout, links.periodic, links.open) };
    }

    /// Two steps (even then odd) in one sweep over memory ("temporal blocking"): the rows
    /// are processed as a wavefront, the odd step of row y right after the even step of row
    /// y + 1, while the three rows it reads are still in cache. The domain is cut into one
    /// band of rows per thread; the first and last row of every band get their even step
    /// before the wavefronts start, so no band waits for another. Every node sees exactly
    /// the operations of two single steps, so the results are bit-identical to them.
    fn double_step_aa(&mut self) {
        debug_assert_eq!(self.layout, Layout::AaNextEven);
        let ny = self.grid.ny;
        let bands_n = rayon::current_num_threads().clamp(1, ny);
        let bands: Vec<(usize, usize)> = (0..bands_n)
            .map(|b| (b * ny / bands_n, (b + 1) * ny / bands_n - 1))
            .collect();
        let kernel = self.aa_kernel();
        let stride = self.grid.stride;
        let rows = &self.rows;
        let spans = &self.spans;
        let row_spans = |y: usize| &spans[rows.spans[y] as usize..rows.spans[y + 1] as usize];
        // Phase 1: even step of the band edges. SAFETY: distinct rows are disjoint spans.
        bands.par_iter().for_each(|&(first, last)| unsafe {
            kernel.spans(row_spans(first), true);
            if last != first {
                kernel.spans(row_spans(last), true);
            }
        });
        // Phase 2: wavefronts. SAFETY: see `AaKernel::spans` for the kernels; the boundary
        // links of row y write only storage cells owned by solid or ghost nodes or by row
        // y's own open nodes, and read cells that no kernel of this double step overwrites;
        // odd(y) runs after even(y − 1), even(y) and even(y + 1), whose outputs it reads,
        // and even(y + 1) has read the row-(y + 1) cells that odd(y) writes.
        let links = self.links();
        bands.par_iter().for_each(|&(first, last)| {
            for y in first..=last {
                unsafe {
                    if y + 1 < last {
                        kernel.spans_prefetching(row_spans(y + 1), stride);
                    }
                    links.apply_rows(kernel.base, Layout::AaNextOdd, y);
                    kernel.spans(row_spans(y), false);
                }
            }
        });
        // The odd step's boundary passes.
        let sums = self.sweep(None);
        self.finish_boundaries(sums);
        self.steps += 2;
    }

    /// The plain reference step: pull from `f`, collide with the textbook formulas in f64,
    /// store into `f_next`, swap.
    fn stream_collide_reference(&mut self) {
        let g = self.grid;
        let (wp, wm) = self.collision.omegas();
        let force = self.body_force;
        for &(start, len) in &self.spans {
            for cell in start as usize..(start + len) as usize {
                let f: [f64; 9] = std::array::from_fn(|i| {
                    self.f[Layout::Pull.incoming(&g, cell, i)].to_f64() + W[i]
                });
                let out = reference_collision(&f, wp, wm, force);
                for i in 0..9 {
                    self.f_next[i * g.len + cell] = T::from_f64(out[i] - W[i]);
                }
            }
        }
        std::mem::swap(&mut self.f, &mut self.f_next);
    }
}

/// The AA kernel's view of the populations, shareable across threads.
struct AaKernel<T> {
    base: SharedPtr<T>,
    n: usize,
    offs: [isize; 9],
    model: Model<T>,
    variant: Variant,
}

// SAFETY: the kernel only reaches the populations through `AaKernel::spans`, whose callers
// guarantee disjoint access.
unsafe impl<T> Sync for AaKernel<T> {}

impl<T: Real> AaKernel<T> {
    /// Runs the even (`even`) or odd step over `spans`.
    ///
    /// # Safety
    /// Slice t_i holds the incoming f_i of the span's nodes: slot i in place (even step) or
    /// slot ī shifted by −c_i (odd step); the kernel writes f*_i to t_ī. In either parity
    /// each fluid node reads and writes exactly the nine storage cells
    /// {incoming(x, i)} = {outgoing(x, i)}, and distinct nodes own distinct cells, so the
    /// nine slices of a span are disjoint from each other and from any other span's. The
    /// caller must not run this concurrently with anything else touching those cells. All
    /// offsets stay inside the haloed grid since spans hold interior nodes only.
    unsafe fn spans(&self, spans: &[(u32, u32)], even: bool) {
        for &(start, len) in spans {
            let t: [&mut [T]; 9] = std::array::from_fn(|i| {
                let (slot, off) = if even {
                    (i, 0)
                } else {
                    (OPP[i], self.offs[OPP[i]])
                };
                let p = self.base.0.add(slot * self.n).offset(start as isize + off);
                std::slice::from_raw_parts_mut(p, len as usize)
            });
            let [t0, t1, t2, t3, t4, t5, t6, t7, t8] = t;
            let m = &self.model;
            match self.variant {
                Variant::Bgk => {
                    span_kernel::<T, false, false>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
                Variant::BgkForced => {
                    span_kernel::<T, false, true>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
                Variant::Trt => {
                    span_kernel::<T, true, false>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
                Variant::TrtForced => {
                    span_kernel::<T, true, true>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
            }
        }
    }
}

impl<T: Real> AaKernel<T> {
    /// The even step over `spans` in pieces of 512 B per array (64 f64 or 128 f32 nodes), each piece first prefetching the
    /// storage `ahead` nodes further on (the next row, for the wavefront of the fused step).
    ///
    /// # Safety
    /// As [`Self::spans`]; prefetches stay inside the population array.
    unsafe fn spans_prefetching(&self, spans: &[(u32, u32)], ahead: usize) {
        let piece_len = (512 / std::mem::size_of::<T>()) as u32;
        let line = 64 / std::mem::size_of::<T>();
        for &(start, len) in spans {
            let mut done = 0;
            while done < len {
                let piece = piece_len.min(len - done);
                let first = start as usize + done as usize + ahead;
                for slot in 0..9 {
                    let base = self.base.0.add(slot * self.n);
                    let mut k = 0;
                    while k < piece as usize {
                        let idx = first + k;
                        if idx < self.n {
                            prefetch(base.add(idx));
                        }
                        k += line;
                    }
                }
                self.spans(&[(start + done, piece)], true);
                done += piece;
            }
        }
    }
}

#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is only a hint; it never faults or changes memory.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T1 }>(p as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Where each row's spans and links start in their (row-ordered) lists; entry y + 1 ends
/// row y.
#[derive(Clone, Debug, Default)]
struct RowIndex {
    spans: Vec<u32>,
    periodic: Vec<u32>,
    open: Vec<u32>,
}

/// What [`Solver::build_row`] finds in one row.
#[derive(Default)]
struct RowLists {
    spans: Vec<(u32, u32)>,
    bounce: Vec<BounceLink>,
    periodic: Vec<PeriodicLink>,
}

/// The momentum exchange of the bounce-back links of one block of rows, per owner met
/// (in the order met): force x, y; then, for obstacles, the torque about the centre and
/// the self-damping [β_xx, β_xy, β_yy, β_r] (see [`Solver::obstacle_link_damping`]).
#[derive(Default)]
struct BlockSums {
    owners: Vec<u32>,
    sums: Vec<[f64; 7]>,
}

/// The owner of the links the bounce-back pass is at, looked up once per run of its links.
struct LinkOwner<'a> {
    id: usize,
    /// Its rigid motion (obstacles that have one), for the moving term and the torque.
    motion: Option<&'a RigidMotion>,
    /// Its side's wall velocity (walls; zero for obstacles).
    wall_velocity: [f64; 2],
    /// Whether its self-damping is summed (free obstacles).
    damped: bool,
    /// Whether it moves: the moving term of an owner at rest is zero, so its surface
    /// velocity is not computed (fixed grains; ~7 % of the pass by profile shares).
    moves: bool,
}

/// Constants of one lattice direction for the bounce-back pass.
struct Dir {
    c: [f64; 2],
    /// 6 w_i.
    k: f64,
    /// 6 w_i c_i c_iᵀ: xx, xy, yy.
    kcc: [f64; 3],
    /// Storage of f*_ī and of the new f_i relative to the node's flat index.
    out_at: isize,
    in_at: isize,
}

/// Adds the sums of a run of links of `owner` (none: `usize::MAX`) to the block's.
#[inline(never)]
fn add_run(sums: &mut BlockSums, slots: &mut [u32], owner: usize, run: &[f64; 7]) {
    if owner == usize::MAX {
        return;
    }
    let mut slot = slots[owner];
    if slot == u32::MAX {
        slot = sums.owners.len() as u32;
        slots[owner] = slot;
        sums.owners.push(owner as u32);
        sums.sums.push([0.0; 7]);
    }
    for (a, b) in sums.sums[slot as usize].iter_mut().zip(run) {
        *a += b;
    }
}

/// The boundary passes: what they need of the solver.
struct BoundaryLinks<'a> {
    grid: Grid,
    /// Bounce-back links per row.
    bounce: &'a [Vec<BounceLink>],
    periodic: &'a [PeriodicLink],
    open: &'a [ZouHeNode],
    rows: &'a RowIndex,
    motion: &'a [RigidMotion],
    wall_velocity: [[f64; 2]; 4],
    n_obstacles: usize,
    body_force: [f64; 2],
    ramp: OpenRamp,
}

/// Scaling of the open-boundary targets while they are ramped up: density
/// ρ_ref + s (ρ − ρ_ref), velocity s u.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OpenRamp {
    pub scale: f64,
    pub reference_density: f64,
}

impl OpenRamp {
    /// Targets applied in full.
    pub const FULL: OpenRamp = OpenRamp {
        scale: 1.0,
        reference_density: 1.0,
    };

    fn apply(&self, target: OpenTarget) -> OpenTarget {
        if self.scale == 1.0 {
            return target;
        }
        match target {
            OpenTarget::Density(rho) => OpenTarget::Density(
                self.reference_density + self.scale * (rho - self.reference_density),
            ),
            OpenTarget::Velocity(u) => OpenTarget::Velocity([self.scale * u[0], self.scale * u[1]]),
        }
    }
}

impl BoundaryLinks<'_> {
    /// The passes for the links of row `y` only, without force accounting.
    ///
    /// # Safety
    /// As [`Self::bounce_row`]; rows may be processed concurrently (their links write
    /// disjoint storage cells) once the kernels whose outputs they read are done.
    unsafe fn apply_rows<T: Real>(&self, f: SharedPtr<T>, layout: Layout, y: usize) {
        let r = |v: &Vec<u32>| v[y] as usize..v[y + 1] as usize;
        self.bounce_row(f, layout, y, None);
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
    unsafe fn bounce_row<T: Real>(
        &self,
        f: SharedPtr<T>,
        layout: Layout,
        y: usize,
        mut exchange: Option<(&mut BlockSums, &mut [u32])>,
    ) {
        let g = &self.grid;
        let f = f.0;
        let row_start = g.idx(0, y as isize);
        let yf = y as f64;
        // Per direction i: c_i, 6 w_i, 6 w_i c_i c_iᵀ (xx, xy, yy), and where f*_ī and the
        // new f_i live relative to the node's flat index (the layout is fixed for the pass).
        let base = g.idx(0, 0);
        let at = |k: usize| k as isize - base as isize;
        let dirs: [Dir; 9] = std::array::from_fn(|i| {
            let c = [C[i][0] as f64, C[i][1] as f64];
            let k = 6.0 * W[i];
            Dir {
                c,
                k,
                kcc: [k * c[0] * c[0], k * c[0] * c[1], k * c[1] * c[1]],
                out_at: at(layout.outgoing(g, base, OPP[i])),
                in_at: at(layout.incoming(g, base, i)),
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
        for link in &self.bounce[y] {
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
            let wall = [(cell - row_start) as f64 - 0.5 * c[0], yf - 0.5 * c[1]];
            let uw = match owner.motion {
                Some(m) if owner.moves => m.velocity_at(wall),
                _ => owner.wall_velocity,
            };
            let moving_term = d.k * (c[0] * uw[0] + c[1] * uw[1]);
            let out = f.offset(cell as isize + d.out_at).read().to_f64();
            let incoming = out + moving_term;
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
                let force = [-m * c[0], -m * c[1]];
                run[0] += force[0];
                run[1] += force[1];
                if o < self.n_obstacles {
                    if owner.damped {
                        run[3] += d.kcc[0];
                        run[4] += d.kcc[1];
                        run[5] += d.kcc[2];
                    }
                    if let Some(m) = owner.motion {
                        // Lever arm from the centre to the link's midpoint.
                        let arm = [wall[0] - m.center[0], wall[1] - m.center[1]];
                        run[2] += arm[0] * force[1] - arm[1] * force[0];
                        if owner.damped {
                            let cross = arm[0] * c[1] - arm[1] * c[0];
                            run[6] += d.k * cross * cross;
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
    unsafe fn periodic_and_open<T: Real>(
        &self,
        f: SharedPtr<T>,
        layout: Layout,
        periodic: &[PeriodicLink],
        open: &[ZouHeNode],
    ) {
        let g = &self.grid;
        let f = f.0;
        for link in periodic {
            let (cell, i) = (link.cell as usize, link.dir as usize);
            let v = f.add(layout.outgoing(g, link.source as usize, i)).read();
            f.add(layout.incoming(g, cell, i)).write(v);
        }
        for node in open {
            let cell = node.cell as usize;
            let mut pop: [f64; 9] =
                std::array::from_fn(|i| f.add(layout.incoming(g, cell, i)).read().to_f64() + W[i]);
            zou_he(
                &mut pop,
                node.side,
                self.ramp.apply(node.target),
                self.body_force,
            );
            let n = node.side.inward_normal();
            for i in 0..9 {
                if C[i][0] * n[0] + C[i][1] * n[1] == 1 {
                    f.add(layout.incoming(g, cell, i))
                        .write(T::from_f64(pop[i] - W[i]));
                }
            }
        }
    }
}

/// The fast kernel over one span: t_i[x] is the incoming f_i of node x, f*_i goes to t_ī[x].
/// Nine separate `&mut` slices tell the compiler they do not alias, so it vectorises.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn span_kernel<T: Real, const TRT: bool, const FORCED: bool>(
    m: &Model<T>,
    t0: &mut [T],
    t1: &mut [T],
    t2: &mut [T],
    t3: &mut [T],
    t4: &mut [T],
    t5: &mut [T],
    t6: &mut [T],
    t7: &mut [T],
    t8: &mut [T],
) {
    let n = t0.len();
    let (t1, t2, t3, t4) = (&mut t1[..n], &mut t2[..n], &mut t3[..n], &mut t4[..n]);
    let (t5, t6, t7, t8) = (&mut t5[..n], &mut t6[..n], &mut t7[..n], &mut t8[..n]);
    for x in 0..n {
        let g = [
            t0[x], t1[x], t2[x], t3[x], t4[x], t5[x], t6[x], t7[x], t8[x],
        ];
        let o = collide::<T, TRT, FORCED>(m, g);
        t0[x] = o[0];
        t3[x] = o[1];
        t4[x] = o[2];
        t1[x] = o[3];
        t2[x] = o[4];
        t7[x] = o[5];
        t8[x] = o[6];
        t5[x] = o[7];
        t6[x] = o[8];
    }
}

/// Textbook TRT collision with Guo forcing on full populations (BGK when ω⁺ = ω⁻), written
/// independently of the fast kernel so the two can be checked against each other.
pub fn reference_collision(f: &[f64; 9], wp: f64, wm: f64, force: [f64; 2]) -> [f64; 9] {
    let rho: f64 = f.iter().sum();
    let mut u = [0.0; 2];
    for i in 0..9 {
        for a in 0..2 {
            u[a] += f[i] * C[i][a] as f64;
        }
    }
    for a in 0..2 {
        u[a] = (u[a] + 0.5 * force[a]) / rho;
    }
    let feq: [f64; 9] = std::array::from_fn(|i| {
        let cu = C[i][0] as f64 * u[0] + C[i][1] as f64 * u[1];
        let usq = u[0] * u[0] + u[1] * u[1];
        W[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
    });
    let src: [f64; 9] = std::array::from_fn(|i| {
        let c = [C[i][0] as f64, C[i][1] as f64];
        let cu = c[0] * u[0] + c[1] * u[1];
        W[i] * (((c[0] - u[0]) * 3.0 + 9.0 * cu * c[0]) * force[0]
            + ((c[1] - u[1]) * 3.0 + 9.0 * cu * c[1]) * force[1])
    });
    std::array::from_fn(|i| {
        let j = OPP[i];
        let (fp, fm) = (0.5 * (f[i] + f[j]), 0.5 * (f[i] - f[j]));
        let (ep, em) = (0.5 * (feq[i] + feq[j]), 0.5 * (feq[i] - feq[j]));
        let (sp, sm) = (0.5 * (src[i] + src[j]), 0.5 * (src[i] - src[j]));
        f[i] - wp * (fp - ep) - wm * (fm - em) + (1.0 - 0.5 * wp) * sp + (1.0 - 0.5 * wm) * sm
    })
}

/// A good [`Solver::set_span_gap_max`] for dense granular assemblies: a dense assembly cuts
/// every row into many short spans, and starting a span costs more than updating a few
/// extra nodes with the vector kernel (`erosim bench coupled`: 2025 grains of 8 h, 43 %
/// solid, fluid stage 2.3× faster with 16 than without merging; 4–1000 all within 10 %).
pub const DENSE_SPAN_GAP_MAX: u32 = 16;

/// Rows per block of the parallel bounce-back pass (fixed, so the summation order of the
/// momentum exchange, and hence the results, do not depend on the thread count).
const LINK_BLOCK_ROWS: usize = 16;

/// Appends the span (start, len) to one row's spans, merging it with the previous one when
/// the solid gap between them is at most `gap_max`.
fn push_span(spans: &mut Vec<(u32, u32)>, start: u32, len: u32, gap_max: u32) {
    if let Some(last) = spans.last_mut() {
        if start - (last.0 + last.1) <= gap_max {
            last.1 = start + len - last.0;
            return;
        }
    }
    spans.push((start, len));
}

fn validate_sides(sides: &Sides, nx: usize, ny: usize) -> Result<(), SolverError> {
    for s in Side::ALL {
        let periodic = matches!(sides.get(s), SideCondition::Periodic);
        let opp_periodic = matches!(sides.get(s.opposite()), SideCondition::Periodic);
        if periodic != opp_periodic {
            return Err(SolverError::UnpairedPeriodic(s.name(), s.opposite().name()));
        }
    }
    for (a, b) in [
        (Side::Left, Side::Bottom),
        (Side::Left, Side::Top),
        (Side::Right, Side::Bottom),
        (Side::Right, Side::Top),
    ] {
        if sides.get(a).is_open() && sides.get(b).is_open() {
            return Err(SolverError::AdjacentOpenSides(a.name(), b.name()));
        }
    }
    let _ = (nx, ny);
    Ok(())
}

/// Asks the kernel to back a large population array with transparent huge pages: the
/// kernels stream through nine (AA) or eighteen arrays at once, and 4 KiB pages make the
/// TLB, not memory bandwidth, the limit. Purely a performance hint; a refusal is ignored.
fn advise_huge_pages<T>(v: &mut [T]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = std::mem::size_of_val(v);
        if bytes < 4 * HUGE {
            return;
        }
        let start = v.as_mut_ptr() as usize;
        let aligned = start.next_multiple_of(HUGE);
        let len = (start + bytes - aligned) / HUGE * HUGE;
        // SAFETY: the range lies inside the allocation of `v`; MADV_HUGEPAGE changes no
        // contents, only how the pages are backed.
        unsafe {
            libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The incremental row rebuild of `update_obstacles` gives exactly the spans and links a
    /// full rebuild gives, for a disk moving across a periodic edge and along a wall: with
    /// spans of fluid nodes only, and with spans through solid gaps of up to 16 nodes, for
    /// a disk whose chords stay within that (spans kept) and one whose chords exceed it
    /// (spans split and joined as it moves).
    #[test]
    fn incremental_rebuild_equals_full_rebuild() {
        for (nx, radius, gap) in [(30usize, 4.0, 0u32), (30, 4.0, 16), (60, 9.5, 16)] {
            check_incremental_rebuild(nx, radius, gap);
        }
    }

    fn check_incremental_rebuild(nx: usize, radius: f64, gap: u32) {
        let ny = 26usize;
        let mut sides = Sides::periodic();
        *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
        *sides.get_mut(Side::Top) = SideCondition::Wall {
            velocity: [0.01, 0.0],
        };
        let disk = |cx: f64, cy: f64| {
            let mut m = vec![FLUID; nx * ny];
            for y in 0..ny {
                for x in 0..nx {
                    let dx =
                        (x as f64 - cx + nx as f64 / 2.0).rem_euclid(nx as f64) - nx as f64 / 2.0;
                    if dx * dx + (y as f64 - cy).powi(2) < radius * radius {
                        m[y * nx + x] = 0;
                    }
                }
            }
            m
        };
        let cfg = SolverConfig {
            nx,
            ny,
            collision: Collision::Bgk { tau: 0.8 },
            body_force: [0.0; 2],
            sides,
            solid: disk(10.0, radius + 1.0),
            kernel: Kernel::AaPattern,
        };
        let mut s = Solver::<f64>::new(cfg).unwrap();
        s.set_span_gap_max(gap).unwrap();
        s.initialize(|_, _| (1.0, [0.0, 0.0]));
        for k in 0..40 {
            let c = (10.0 + 0.7 * k as f64, radius + 0.1 * k as f64);
            let motion = RigidMotion {
                center: [c.0, c.1],
                velocity: [0.7, 0.1],
                omega: 0.0,
                prescribed: false,
            };
            s.update_obstacles(disk(c.0, c.1), vec![motion]).unwrap();
            s.step();
            let (spans, bounce, periodic) = (
                s.spans.clone(),
                s.bounce.clone(),
                s.periodic
                    .iter()
                    .map(|l| (l.cell, l.dir, l.source))
                    .collect::<Vec<_>>(),
            );
            let rows = (s.rows.spans.clone(), s.rows.periodic.clone());
            s.build_links().unwrap();
            assert_eq!(spans, s.spans, "spans at move {k}");
            assert_eq!(bounce, s.bounce, "bounce links at move {k}");
            assert_eq!(
                periodic,
                s.periodic
                    .iter()
                    .map(|l| (l.cell, l.dir, l.source))
                    .collect::<Vec<_>>(),
                "periodic links at move {k}"
            );
            assert_eq!(
                rows,
                (s.rows.spans.clone(), s.rows.periodic.clone()),
                "row index at move {k}"
            );
        }
    }
}
