//! Moving solid boundaries in the fluid solver (the fluid side of the coupling): Ladd's
//! moving bounce-back with momentum-exchange force and torque, and covering/uncovering of
//! nodes by translating obstacles. Lattice units.

use erosim::lbm::{Collision, Kernel, Solver, SolverConfig, FLUID};

/// Cylindrical Couette flow: an inner disk (radius R1) rotating at ω inside a fixed
/// cylinder (radius R2), both staircase obstacles. Steady torque per unit length on the
/// inner disk: T = 4π μ ω R1² R2² / (R2² − R1²) (e.g. Landau & Lifshitz, Fluid Mechanics
/// §18). Staircase walls shift the effective radii by O(h): 5 % at R1 = 12 h, R2 = 30 h.
#[test]
fn rotating_disk_torque_matches_taylor_couette() {
    let n = 66usize;
    let c = [32.5, 32.5];
    let (r1, r2) = (12.0, 30.0);
    let mut solid = vec![FLUID; n * n];
    for y in 0..n {
        for x in 0..n {
            let r = ((x as f64 - c[0]).powi(2) + (y as f64 - c[1]).powi(2)).sqrt();
            if r < r1 {
                solid[y * n + x] = 0;
            } else if r >= r2 {
                solid[y * n + x] = 1;
            }
        }
    }
    let tau = 0.8;
    let nu = (tau - 0.5) / 3.0;
    let omega = 0.002; // surface speed ω R1 = 0.024
    let mut cfg = SolverConfig::periodic(
        n,
        n,
        Collision::Trt {
            tau,
            magic: 3.0 / 16.0,
        },
    );
    cfg.solid = solid.clone();
    cfg.kernel = Kernel::AaPattern;
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    let spin = move |owner: u32, p: [f64; 2]| {
        if owner == 0 {
            [-omega * (p[1] - c[1]), omega * (p[0] - c[0])]
        } else {
            [0.0, 0.0]
        }
    };
    s.update_obstacles(solid, 2, spin).unwrap();
    s.set_obstacle_centers(vec![c, c]);
    let mut last = 0.0;
    for _ in 0..200 {
        s.run(500);
        let t = s.obstacle_torque(0);
        if (t - last).abs() < 1e-7 * t.abs() {
            break;
        }
        last = t;
    }
    let torque = s.obstacle_torque(0);
    let expected =
        -4.0 * std::f64::consts::PI * nu * omega * r1 * r1 * r2 * r2 / (r2 * r2 - r1 * r1);
    eprintln!(
        "rotating disk: torque {torque:e}, Taylor–Couette {expected:e}, ratio {}",
        torque / expected
    );
    assert!((torque / expected - 1.0).abs() < 0.05);
    // The outer cylinder takes the opposite torque in steady state.
    assert!(
        (s.obstacle_torque(1) / -torque - 1.0).abs() < 1e-3,
        "outer torque {}",
        s.obstacle_torque(1)
    );
}
