//! Discrete elements for the grains (2D disks, cylinders of 1 m depth), in SI units:
//! linear contacts with Mohr–Coulomb friction and brittle cohesion (docs/science.md §2),
//! straight walls, cell-list neighbour search, velocity-Verlet integration, and the
//! dense-assembly generator. Nothing here knows about the fluid.

pub mod contact;
pub mod grains;
pub mod neighbors;
pub mod packing;
pub mod pairs;
pub mod system;
pub mod walls;

pub use contact::{ContactLaw, ContactState};
pub use grains::Grains;
pub use pairs::{Pair, PairEnds, PairTable};
pub use system::{
    disc_critical_time_step, ContactCounts, Dem, Dissipation, ListedBond, DEFAULT_DT_FRACTION,
};
pub use walls::Wall;

/// Grains per task of the passes over the grains run in parallel: about two tasks per
/// thread, at least 1024 grains each (these passes cost 1–10 ns per grain, a task a few
/// µs on a loaded machine: assemblies of a thousand grains gain nothing from threads
/// there). Each grain's result is computed alone, so the chunking changes no bit of it.
pub(crate) fn grain_chunk(n: usize) -> usize {
    n.div_ceil(2 * rayon::current_num_threads()).max(1024)
}

/// Calls `f(start, a, b)` on matching chunks of [`grain_chunk`] grains of `a` and `b`, in
/// parallel, or once on the whole of both when that is one chunk.
pub(crate) fn for_grain_chunks<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    use rayon::prelude::*;
    let n = a.len();
    let chunk = grain_chunk(n);
    if chunk >= n {
        return f(0, a, b);
    }
    a.par_chunks_mut(chunk)
        .zip(b[..n].par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(c, (a, b))| f(c * chunk, a, b));
}
