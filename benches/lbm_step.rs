//! Criterion benchmark of the bare fluid step: periodic 1000 × 1000 D2Q9 BGK, f64 and f32
//! storage, 1 and 2 threads. Throughput is reported in lattice node updates per second
//! (divide by 10⁶ for MLUPS). `cargo bench --bench lbm_step`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use erosim::bench::periodic_box;
use erosim::lbm::{Collision, Kernel, Real};

fn bench_precision<T: Real>(c: &mut Criterion) {
    let (nx, ny) = (1000, 1000);
    let mut group = c.benchmark_group(format!("lbm_step_bgk_{}", T::NAME));
    group.throughput(Throughput::Elements((nx * ny) as u64));
    group.sample_size(20);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut s = periodic_box::<T>(nx, ny, Collision::Bgk { tau: 0.8 }, Kernel::AaPattern);
        group.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            pool.install(|| b.iter(|| s.step()));
        });
    }
    group.finish();
}

fn lbm_step(c: &mut Criterion) {
    bench_precision::<f64>(c);
    bench_precision::<f32>(c);
}

criterion_group!(benches, lbm_step);
criterion_main!(benches);
