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

mod aa;
mod bounce_back;
mod distances;
mod energy;
mod halfway;
mod layout;
mod link_types;
mod links;
mod obstacles;
mod reference;
mod state;
mod sweep;
#[cfg(test)]
mod tests;

use crate::counters::SolverTimes;
use crate::lbm::boundary::{
    check_side_rules, BounceLink, BoundaryScheme, MomentumExchange, PeriodicLink, RigidMotion,
    Side, SideCondition, SideRuleError, Sides, ZouHeNode,
};
use crate::lbm::collide::{Collision, Model, Variant};
use crate::lbm::grid::Grid;
use crate::lbm::real::Real;
use link_types::RowIndex;

pub use energy::{collision_energy_change, LatticeEnergy};
pub use layout::Layout;
pub use link_types::OpenRamp;
pub use links::DENSE_SPAN_GAP_MAX;
pub use reference::reference_collision;
pub use state::SolverState;

/// Marker of a fluid node in the solid map.
pub const FLUID: u32 = u32::MAX;

/// Which stream–collide implementation a solver uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    AaPattern,
    Reference,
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

/// How a solver's links treat its obstacles, passed by value to
/// [`Solver::with_boundaries`]; the default is [`Solver::new`]'s: halfway links, Ladd's
/// exchange, spans of fluid nodes only, no disks.
#[derive(Clone, Debug, Default)]
pub struct BoundaryConfig {
    /// Where the links place the disks' surfaces (see [`Solver::set_boundary_scheme`]).
    pub scheme: BoundaryScheme,
    /// How the links' momentum exchange with moving owners is counted.
    pub exchange: MomentumExchange,
    /// Solid gaps the kernel's spans may run through (see [`Solver::set_span_gap_max`]).
    pub span_gap_max: u32,
    /// The obstacles' disks (see [`Solver::set_disks`]).
    pub disks: Vec<[f64; 3]>,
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

/// A raw pointer that may cross threads; every use documents why the accesses are disjoint.
#[derive(Clone, Copy)]
struct SharedPtr<T>(*mut T);
unsafe impl<T: Send + Sync> Send for SharedPtr<T> {}
unsafe impl<T: Send + Sync> Sync for SharedPtr<T> {}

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
    /// The runs of one owner in each row's links, with their constant sums
    /// ([`link_types::LinkRun`]); kept with `bounce` by [`Solver::set_link_runs`].
    link_runs: Vec<Vec<link_types::LinkRun>>,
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
    /// Where the links place the disks' surfaces (not part of the state: set by the owner
    /// of the solver, with `disks`).
    scheme: BoundaryScheme,
    /// Centre and radius of each obstacle's disk, lattice units ([x, y, r]; r = 0: not a
    /// disk, halfway), for [`BoundaryScheme::Bouzidi`].
    disks: Vec<[f64; 3]>,
    /// The interpolated links' distances, kept between steps (not part of the state).
    distances: distances::LinkDistances,
    /// How the links' momentum exchange is counted (not part of the state).
    exchange: MomentumExchange,
    steps: u64,
    /// Wall time spent in the stages of the steps so far (not part of the state).
    times: SolverTimes,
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
        validate_sides(&sides)?;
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
            link_runs: Vec::new(),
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
            scheme: BoundaryScheme::Halfway,
            disks: Vec::new(),
            distances: Default::default(),
            exchange: MomentumExchange::Ladd,
            steps: 0,
            times: SolverTimes::default(),
        };
        advise_huge_pages(&mut s.f);
        advise_huge_pages(&mut s.f_next);
        s.build_links()?;
        Ok(s)
    }

    /// [`Self::new`] with the links of `b`.
    pub fn with_boundaries(cfg: SolverConfig, b: BoundaryConfig) -> Result<Self, SolverError> {
        let BoundaryConfig {
            scheme,
            exchange,
            span_gap_max,
            disks,
        } = b;
        let mut s = Self::new(cfg)?;
        s.set_boundary_scheme(scheme);
        s.set_momentum_exchange(exchange);
        s.set_disks(disks);
        if span_gap_max != 0 {
            s.set_span_gap_max(span_gap_max)?;
        }
        Ok(s)
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Sets where the links place the disks' surfaces; with
    /// [`BoundaryScheme::Bouzidi`], steps are no longer fused in pairs (the interpolation
    /// reads populations the fused sweep has already overwritten).
    pub fn set_boundary_scheme(&mut self, scheme: BoundaryScheme) {
        self.scheme = scheme;
        self.distances.mark_all();
    }

    pub fn boundary_scheme(&self) -> BoundaryScheme {
        self.scheme
    }

    /// Sets how the links' momentum exchange with moving owners is counted.
    pub fn set_momentum_exchange(&mut self, exchange: MomentumExchange) {
        self.exchange = exchange;
    }

    /// The disks of the obstacles (owner k: [x, y, r] in lattice units, node (x, y) at
    /// (x, y); r = 0 where owner k is not a disk, r < 0 for a solid outside the circle of
    /// radius |r|, as a cylinder around the fluid), for the interpolated links.
    pub fn set_disks(&mut self, disks: Vec<[f64; 3]>) {
        self.distances.mark_disks(&self.disks, &disks);
        self.disks = disks;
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

    /// Sets the step count of a solver that mirrors another lattice's state instead of
    /// stepping (the engine-compatible coupling, `simulation::engine`): the steps that
    /// state stands for, so that times and diagnostics read right.
    pub fn set_steps(&mut self, steps: u64) {
        self.steps = steps;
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

    /// The bounce-back links of the fluid nodes of row `y`.
    pub fn row_bounce_links(&self, y: usize) -> &[BounceLink] {
        &self.bounce[y]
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

    /// Scales the pressure/velocity targets of the open sides (a ramp from a reference
    /// state); [`OpenRamp::FULL`] applies them as given.
    pub fn set_open_ramp(&mut self, ramp: OpenRamp) {
        self.ramp = ramp;
    }

    /// Hydrodynamic force of the last step on the wall of a side (lattice units).
    pub fn wall_force(&self, side: Side) -> [f64; 2] {
        self.forces[self.n_obstacles + side.index()]
    }

    /// Wall time spent so far in the kernel and the boundary passes.
    pub fn times(&self) -> SolverTimes {
        self.times
    }
}

fn validate_sides(sides: &Sides) -> Result<(), SolverError> {
    check_side_rules(
        |s| matches!(sides.get(s), SideCondition::Periodic),
        |s| sides.get(s).is_open(),
    )
    .map_err(|e| match e {
        SideRuleError::UnpairedPeriodic(s) => {
            SolverError::UnpairedPeriodic(s.name(), s.opposite().name())
        }
        SideRuleError::AdjacentOpen(a, b) => SolverError::AdjacentOpenSides(a.name(), b.name()),
    })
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
