//! Criterion benchmark of the DEM step: a dense bonded assembly of 10 000 grains (paper's
//! contact parameters), 1 and 2 threads. Throughput in grain-steps per second.
//! `cargo bench --bench dem_step`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use erosim::bench::dense_bonded_assembly;

fn dem_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("dem_step_bonded_10k");
    group.sample_size(20);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut dem = dense_bonded_assembly(10_000, 1);
        group.throughput(Throughput::Elements(dem.grains.len() as u64));
        group.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            pool.install(|| b.iter(|| dem.step()));
        });
    }
    group.finish();
}

criterion_group!(benches, dem_step);
criterion_main!(benches);
