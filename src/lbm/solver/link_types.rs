//! What the boundary passes share, and no pass owns: the passes' context
//! ([`BoundaryLinks`]), the per-block momentum-exchange sums, the runs of one owner's
//! links, the constants of a direction, the rows' index into the link lists and the open
//! sides' ramp. The halfway (`halfway`) and interpolated (`bounce_back`) rules and the link
//! builder (`links`) import these, never each other.

use super::layout::Layout;
use super::SharedPtr;
use crate::lbm::boundary::{
    BounceLink, BoundaryScheme, OpenTarget, PeriodicLink, RigidMotion, ZouHeNode,
};
use crate::lbm::grid::Grid;
use crate::lbm::lattice::{C, OPP, W};

/// The momentum exchange of the bounce-back links of one block of rows, per owner met
/// (in the order met): force x, y; then, for obstacles, the torque about the centre and
/// the self-damping [β_xx, β_xy, β_yy, β_r] (see [`Solver::obstacle_link_damping`]).
#[derive(Default)]
pub(super) struct BlockSums {
    pub(super) owners: Vec<u32>,
    pub(super) sums: Vec<[f64; 7]>,
}

impl BlockSums {
    /// Empty sums with room for the owners one block of rows meets, so that they grow
    /// without reallocating (a block of a dense assembly meets some tens of grains).
    pub(super) fn for_block() -> Self {
        const OWNERS: usize = 128;
        BlockSums {
            owners: Vec::with_capacity(OWNERS),
            sums: Vec::with_capacity(OWNERS),
        }
    }
}

/// What the interpolated links need besides the halfway ones.
pub(super) struct Interpolated<'a> {
    /// Per obstacle: centre and radius of its disk, lattice units (r = 0: not a disk;
    /// r < 0: the solid lies outside the circle of radius |r|).
    pub(super) disks: &'a [[f64; 3]],
    /// The interior solid map, to tell whether the next node into the fluid is fluid.
    pub(super) solid: &'a [u32],
    /// Which interpolation: Bouzidi's linear rules, the central rule or the quadratic ones.
    pub(super) scheme: BoundaryScheme,
    /// The stored distances, per row: where the row's slots start (one per link, written
    /// only by the pass over that row), and which rows and owners are recomputed.
    pub(super) rows: &'a [SharedPtr<f64>],
    pub(super) row_stale: &'a [bool],
    pub(super) owner_stale: &'a [bool],
}

/// Adds the sums of a run of links of `owner` (none: `usize::MAX`) to the block's. Inlined:
/// as a call, a run's sums went through the stack, and the call alone took 4.7 % of
/// `bench coupled`'s samples (`perf`); inlined, the links' samples against the kernel's fell
/// by a fifth.
#[inline(always)]
pub(super) fn add_run(sums: &mut BlockSums, slots: &mut [u32], owner: usize, run: &[f64; 7]) {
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
pub(super) struct BoundaryLinks<'a> {
    pub(super) grid: Grid,
    /// Bounce-back links per row.
    pub(super) bounce: &'a [Vec<BounceLink>],
    /// Their runs of one owner per row (halfway links).
    pub(super) link_runs: &'a [Vec<LinkRun>],
    pub(super) periodic: &'a [PeriodicLink],
    pub(super) open: &'a [ZouHeNode],
    pub(super) rows: &'a RowIndex,
    pub(super) motion: &'a [RigidMotion],
    pub(super) wall_velocity: [[f64; 2]; 4],
    pub(super) n_obstacles: usize,
    pub(super) body_force: [f64; 2],
    pub(super) ramp: OpenRamp,
    /// Set for [`crate::lbm::boundary::BoundaryScheme::Bouzidi`].
    pub(super) interpolated: Option<Interpolated<'a>>,
    /// [`crate::lbm::boundary::MomentumExchange::GalileanInvariant`].
    pub(super) galilean_invariant: bool,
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

    pub(super) fn apply(&self, target: OpenTarget) -> OpenTarget {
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

/// A run of one owner's links in a row (links `start..end`, `start` the previous run's
/// end), with the sum of 6 w_i c_i c_iᵀ over its links in link order: the translational
/// self-damping, constant while the links are (summed once when they are built, the same
/// operations in the same order as summing it at every pass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LinkRun {
    pub(super) end: u32,
    pub(super) kcc: [f64; 3],
}

impl LinkRun {
    /// The runs of `links` (one row's).
    pub(super) fn of(links: &[BounceLink]) -> Vec<LinkRun> {
        let mut runs = Vec::with_capacity(links.len() / 2);
        Self::push_runs(links, 0, links.len(), &mut runs);
        runs
    }

    /// The runs of `links`, a row's links after its old links `lo..hi` were replaced (by
    /// as many new ones as the lengths differ), from `old`, the runs before: the same as
    /// [`LinkRun::of`], but only the runs that can differ are summed again. Those are the
    /// runs holding a replaced link or the first link after them, and the run before (a new
    /// link of its owner would join it); the others keep their sums, their ends shifted.
    pub(super) fn splice(
        old: &[LinkRun],
        links: &[BounceLink],
        (lo, hi): (usize, usize),
    ) -> Vec<LinkRun> {
        // The new links in place of the old `lo..hi`: as many as the lengths differ.
        let added = links.len() + (hi - lo) - old.last().map_or(0, |r| r.end as usize);
        let shift = |end: u32| (end as usize + added - (hi - lo)) as u32;
        // Runs 0..keep stay whole: the run after them ends at or before `lo`.
        let keep = old
            .partition_point(|r| (r.end as usize) <= lo)
            .saturating_sub(1);
        let start = keep.checked_sub(1).map_or(0, |k| old[k].end as usize);
        // The run holding the first old link after the replaced ones, if any, is summed
        // again; those after it stay whole.
        let tail = old.partition_point(|r| (r.end as usize) <= hi);
        let end = old.get(tail).map_or(links.len(), |r| shift(r.end) as usize);
        let mut runs = Vec::with_capacity(old.len() + added);
        runs.extend_from_slice(&old[..keep]);
        Self::push_runs(links, start, end, &mut runs);
        runs.extend(old.iter().skip(tail + 1).map(|r| LinkRun {
            end: shift(r.end),
            kcc: r.kcc,
        }));
        runs
    }

    /// Appends the runs of `links[start..end]`, which starts and ends runs.
    fn push_runs(links: &[BounceLink], start: usize, end: usize, runs: &mut Vec<LinkRun>) {
        let kcc: [[f64; 3]; 9] = std::array::from_fn(|i| HalfwayDir::constants(i).1);
        let mut k = start;
        while k < end {
            let o = links[k].owner;
            let mut sum = [0.0f64; 3];
            while k < end && links[k].owner == o {
                let d = &kcc[links[k].dir as usize];
                sum[0] += d[0];
                sum[1] += d[1];
                sum[2] += d[2];
                k += 1;
            }
            runs.push(LinkRun {
                end: k as u32,
                kcc: sum,
            });
        }
    }
}

/// Constants of one lattice direction for the halfway links (the interpolated links' [`super::bounce_back::Dir`] extends them).
pub(super) struct HalfwayDir {
    pub(super) c: [f64; 2],
    /// 6 w_i.
    pub(super) k: f64,
    /// 6 w_i c_i c_iᵀ: xx, xy, yy.
    pub(super) kcc: [f64; 3],
    /// Storage of f*_ī and of the new f_i relative to the node's flat index.
    pub(super) out_at: isize,
    pub(super) in_at: isize,
    /// ½ c_i,x, and y − ½ c_i,y for the pass's row y: where the link's surface point lies.
    pub(super) half_cx: f64,
    pub(super) wall_y: f64,
}

impl HalfwayDir {
    /// Direction `i` in `layout` (fixed for a pass) for the links of row `y`.
    pub(super) fn new(g: &Grid, layout: Layout, i: usize, y: usize) -> Self {
        let base = g.idx(0, 0);
        let at = |k: usize| k as isize - base as isize;
        let c = [C[i][0] as f64, C[i][1] as f64];
        let (k, kcc) = Self::constants(i);
        HalfwayDir {
            c,
            k,
            kcc,
            out_at: at(layout.outgoing(g, base, OPP[i])),
            in_at: at(layout.incoming(g, base, i)),
            half_cx: 0.5 * c[0],
            wall_y: y as f64 - 0.5 * c[1],
        }
    }

    /// 6 w_i and 6 w_i c_i c_iᵀ (xx, xy, yy) of direction `i`.
    pub(super) fn constants(i: usize) -> (f64, [f64; 3]) {
        let c = [C[i][0] as f64, C[i][1] as f64];
        let k = 6.0 * W[i];
        (k, [k * c[0] * c[0], k * c[0] * c[1], k * c[1] * c[1]])
    }
}

/// Where each row's spans and links start in their (row-ordered) lists; entry y + 1 ends
/// row y.
#[derive(Clone, Debug, Default)]
pub(super) struct RowIndex {
    pub(super) spans: Vec<u32>,
    pub(super) periodic: Vec<u32>,
    pub(super) open: Vec<u32>,
}
