//! Criterion benchmark of the bare fluid step: periodic 1000 × 1000 D2Q9 BGK, f64 and f32
//! storage, 1 and 2 threads, single steps and fused pairs of steps. Throughput is in lattice
//! node updates per second (divide by 10⁶ for MLUPS). `cargo bench --bench lbm_step`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use erosim::bench::periodic_box;
use erosim::lbm::{Collision, Kernel, Real};

fn bench_precision<T: Real>(c: &mut Criterion) {
    let (nx, ny) = (1000, 1000);
    for (label, steps) in [("single_step", 1u64), ("fused_pair", 2)] {
        let mut group = c.benchmark_group(format!("lbm_bgk_{}_{label}", T::NAME));
        group.throughput(Throughput::Elements((nx * ny) as u64 * steps));
        group.sample_size(20);
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut s = periodic_box::<T>(nx, ny, Collision::Bgk { tau: 0.8 }, Kernel::AaPattern);
            group.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
                pool.install(|| {
                    b.iter(|| {
                        if steps == 1 {
                            s.run_unfused(1)
                        } else {
                            s.run(2)
                        }
                    })
                });
            });
        }
        group.finish();
    }
}

fn lbm_step(c: &mut Criterion) {
    bench_precision::<f64>(c);
    bench_precision::<f32>(c);
}

criterion_group!(benches, lbm_step);
criterion_main!(benches);
