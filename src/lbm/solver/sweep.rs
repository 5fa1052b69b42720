//! One step and runs of steps: the row wavefront of kernel and bounce-back links over
//! bands of rows in parallel, the momentum-exchange sums, the fused double step.

use super::aa::AaKernel;
use super::layout::Layout;
use super::link_types::{BlockSums, BoundaryLinks, Interpolated};
use super::links::LINK_BLOCK_ROWS;
use super::{Kernel, SharedPtr, Solver};
use crate::lbm::boundary::BoundaryScheme;
use crate::lbm::real::Real;
use rayon::prelude::*;

/// Periodic links from which the side pass runs row by row in parallel (a periodic box of
/// 1000 × 1000 has 12 000; a channel with walls and open sides none).
const PARALLEL_SIDE_LINKS: usize = 2048;

impl<T: Real> Solver<T> {
    /// One lattice time step: stream and collide every fluid node, then the boundary passes
    /// (bounce-back with momentum exchange, periodic, Zou–He). With the AA kernel the
    /// bounce-back links of each row run right after the kernel of the next row, while the
    /// populations they read are still in cache (see [`Self::sweep`]).
    pub fn step(&mut self) {
        let t = std::time::Instant::now();
        if self.scheme.interpolates() {
            self.distances.prepare(&self.bounce, self.n_obstacles);
        }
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
        if self.scheme.interpolates() {
            self.distances.settle();
        }
        self.finish_boundaries(sums);
        self.times.stream_collide_s += t_sweep;
        self.times.boundaries_s += t.elapsed().as_secs_f64() - t_sweep;
        self.steps += 1;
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
                && self.scheme == BoundaryScheme::Halfway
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

    pub(super) fn links(&self) -> BoundaryLinks<'_> {
        BoundaryLinks {
            grid: self.grid,
            bounce: &self.bounce,
            link_runs: &self.link_runs,
            periodic: &self.periodic,
            open: &self.open,
            rows: &self.rows,
            motion: &self.motion,
            wall_velocity: self.wall_velocity,
            n_obstacles: self.n_obstacles,
            body_force: self.body_force,
            ramp: self.ramp,
            galilean_invariant: self.exchange
                == crate::lbm::boundary::MomentumExchange::GalileanInvariant,
            interpolated: self.scheme.interpolates().then(|| Interpolated {
                disks: &self.disks,
                solid: &self.solid,
                scheme: self.scheme,
                rows: &self.distances.row_ptrs,
                row_stale: &self.distances.row_stale,
                owner_stale: &self.distances.owner_stale,
            }),
        }
    }

    pub(super) fn aa_kernel(&mut self) -> AaKernel<T> {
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
    pub(super) fn bands(&self) -> Vec<(usize, usize)> {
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
    pub(super) fn sweep(&mut self, kernel: Option<(&AaKernel<T>, bool)>) -> Vec<BlockSums> {
        let bands = self.bands();
        let f = SharedPtr(self.f.as_mut_ptr());
        let layout = self.layout;
        let links = self.links();
        let (rows, spans) = (&self.rows, &self.spans);
        let row_spans = |y: usize| &spans[rows.spans[y] as usize..rows.spans[y + 1] as usize];
        // The quadratic rules read populations two rows away, which the row wavefront
        // has not streamed yet: every kernel first, then the links.
        let kernel = match kernel {
            Some((k, even)) if self.scheme == BoundaryScheme::Quadratic => {
                // SAFETY: distinct rows are disjoint spans (see `AaKernel::spans`).
                bands.par_iter().for_each(|&(first, last)| unsafe {
                    for y in first..=last {
                        k.spans(row_spans(y), even);
                    }
                });
                None
            }
            other => other,
        };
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
                        let mut sums = BlockSums::for_block();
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
    pub(super) fn finish_boundaries(&mut self, sums: Vec<BlockSums>) {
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
        let layout = self.layout;
        if links.periodic.len() < PARALLEL_SIDE_LINKS {
            // SAFETY: exclusive access through `&mut self`, after the bounce-back links.
            unsafe { links.periodic_and_open(f, layout, links.periodic, links.open) };
            return;
        }
        // Row by row in parallel, as the fused step's `apply_rows` takes them.
        (0..self.grid.ny)
            .into_par_iter()
            .with_min_len(16)
            // SAFETY: as above; distinct rows' side links touch disjoint cells.
            .for_each(|y| unsafe { links.row_sides(f, layout, y) });
    }

    /// Two steps (even then odd) in one sweep over memory ("temporal blocking"): the rows
    /// are processed as a wavefront, the odd step of row y right after the even step of row
    /// y + 1, while the three rows it reads are still in cache. The domain is cut into one
    /// band of rows per thread; the first and last row of every band get their even step
    /// before the wavefronts start, so no band waits for another. Every node sees exactly
    /// the operations of two single steps, so the results are bit-identical to them.
    pub(super) fn double_step_aa(&mut self) {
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
}
