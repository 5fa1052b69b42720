//! The worker-thread count (a leaf module: the scenario, the runs, campaigns and benches
//! all ask it).

/// Worker threads for a request: 0 means all cores.
pub fn effective_threads(requested: usize) -> usize {
    match requested {
        0 => std::thread::available_parallelism()
            .map(|p| p.get())
            .unwrap_or(1),
        t => t,
    }
}
