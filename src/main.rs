use erosim::bench::*;
use erosim::lbm::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let threads: usize = a[1].parse().unwrap();
    let prec = &a[2];
    let b = LbmBench {
        nx: 1000,
        ny: 1000,
        threads,
        collision: Collision::Bgk { tau: 0.8 },
        kernel: Kernel::AaPattern,
        steps: 100,
        warmup: 10,
    };
    let r = if prec == "f32" {
        run_lbm_bench::<f32>(&b).unwrap()
    } else {
        run_lbm_bench::<f64>(&b).unwrap()
    };
    println!("{} threads {} {:.1} MLUPS", prec, threads, r.mlups);
}
