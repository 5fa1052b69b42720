//! Throughput benchmark of the fluid step (`erosim bench lbm`, `cargo bench`): a fully
//! periodic box initialised with a shear wave, timed over whole steps, reported in MLUPS
//! (million lattice-node updates per second).

use std::time::Instant;

use crate::lbm::{Collision, Kernel, Real, Solver, SolverConfig};

/// What to benchmark.
#[derive(Clone, Copy, Debug)]
pub struct LbmBench {
    pub nx: usize,
    pub ny: usize,
    pub threads: usize,
    pub collision: Collision,
    pub kernel: Kernel,
    /// Timed steps (after `warmup` untimed ones).
    pub steps: u64,
    pub warmup: u64,
    /// Fuse pairs of steps (temporal blocking) where the kernel allows it; `false` times
    /// single steps, the mode a coupled run with moving grains uses.
    pub fused: bool,
}

/// Result of one benchmark.
#[derive(Clone, Copy, Debug)]
pub struct LbmBenchResult {
    pub seconds: f64,
    pub node_updates: f64,
    pub mlups: f64,
}

/// A periodic box with a shear wave, ready to be stepped.
pub fn periodic_box<T: Real>(
    nx: usize,
    ny: usize,
    collision: Collision,
    kernel: Kernel,
) -> Solver<T> {
    let mut cfg = SolverConfig::periodic(nx, ny, collision);
    cfg.kernel = kernel;
    let mut s = Solver::<T>::new(cfg).expect("a periodic box is always valid");
    let k = 2.0 * std::f64::consts::PI / ny as f64;
    s.initialize(|_, y| (1.0, [0.01 * (k * y as f64).sin(), 0.0]));
    s
}

/// Runs the benchmark in a thread pool of `threads` threads.
pub fn run_lbm_bench<T: Real>(b: &LbmBench) -> anyhow::Result<LbmBenchResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(b.threads)
        .build()?;
    pool.install(|| {
        let mut s = periodic_box::<T>(b.nx, b.ny, b.collision, b.kernel);
        s.run(b.warmup);
        let t0 = Instant::now();
        if b.fused {
            s.run(b.steps);
        } else {
            s.run_unfused(b.steps);
        }
        let seconds = t0.elapsed().as_secs_f64();
        let node_updates = (b.nx * b.ny) as f64 * b.steps as f64;
        Ok(LbmBenchResult {
            seconds,
            node_updates,
            mlups: node_updates / seconds / 1e6,
        })
    })
}
