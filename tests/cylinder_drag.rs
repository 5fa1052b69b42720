//! Drag and lift on a fixed cylinder in a channel: the steady benchmark 2D-1 of Schäfer &
//! Turek (1996, "Benchmark computations of laminar flow around a cylinder"): channel
//! 2.2 m × 0.41 m, cylinder D = 0.1 m centred at (0.2, 0.2) m, parabolic inflow with
//! U_max = 0.3 m/s (mean Ū = 0.2 m/s), ν = 1e-3 m²/s, Re = Ū D/ν = 20. Reference values:
//! C_D = 2F_x/(ρŪ²D) ∈ [5.57, 5.59], C_L ∈ [0.0104, 0.0110].
//!
//! Forces come from the momentum exchanged on the halfway bounce-back links (the cylinder
//! is a staircase of lattice nodes); outflow is a Zou–He pressure side instead of the
//! benchmark's "do nothing" condition. Tolerances: staircase boundaries converge at first
//! order with scatter, so we require C_D within 4 % at D = 20 h (2 % at D = 40 h in the
//! ignored long test), and the error to be smaller at the finer lattice.

use erosim::lbm::boundary::{BoundaryScheme, Side, SideCondition, Sides};
use erosim::lbm::{Collision, Kernel, Solver, SolverConfig, FLUID};

/// Runs the benchmark with `cells` lattice spacings per diameter and the links of
/// `scheme`; returns (C_D, C_L).
fn benchmark(cells: usize, scheme: BoundaryScheme) -> (f64, f64) {
    let h = 0.1 / cells as f64;
    let (nx, ny) = ((2.2 / h).round() as usize + 1, (0.41 / h).round() as usize);
    // Lattice velocity U_max = 0.04 (Ma ≈ 0.07); ν_lb from Re.
    let u_max = 0.04;
    let u_mean = 2.0 / 3.0 * u_max;
    let d = cells as f64;
    let nu = u_mean * d / 20.0;
    let tau = 0.5 + 3.0 * nu;
    let profile = (0..ny)
        .map(|k| {
            let y = k as f64 + 0.5;
            [4.0 * u_max * y * (ny as f64 - y) / (ny * ny) as f64, 0.0]
        })
        .collect();
    let mut solid = vec![FLUID; nx * ny];
    let (cx, cy, r) = (0.2 / h, 0.2 / h - 0.5, 0.5 * d);
    for y in 0..ny {
        for x in 0..nx {
            let (dx, dy) = (x as f64 - cx, y as f64 - cy);
            if dx * dx + dy * dy < r * r {
                solid[y * nx + x] = 0;
            }
        }
    }
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
    *sides.get_mut(Side::Top) = SideCondition::Wall { velocity: [0.0; 2] };
    *sides.get_mut(Side::Left) = SideCondition::Velocity { profile };
    *sides.get_mut(Side::Right) = SideCondition::Pressure { density: 1.0 };
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Trt {
            tau,
            magic: 3.0 / 16.0,
        },
        body_force: [0.0; 2],
        sides,
        solid,
        kernel: Kernel::AaPattern,
    };
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.set_boundary_scheme(scheme);
    s.set_disks(vec![[cx, cy, r]]);
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    let coefficient = |f: f64| 2.0 * f / (u_mean * u_mean * d);
    let mut last = f64::NAN;
    let chunk = 500;
    for _ in 0..4000 {
        s.run(chunk);
        let cd = coefficient(s.obstacle_force(0)[0]);
        if (cd - last).abs() < 2e-6 * cd {
            break;
        }
        last = cd;
    }
    let f = s.obstacle_force(0);
    (coefficient(f[0]), coefficient(f[1]))
}

const REFERENCE_CD: f64 = 5.58;

/// D = 10 h and 20 h (seconds in release): C_D within 4 % at 20 h, error smaller than at
/// 10 h; lift of the benchmark's order.
#[test]
fn cylinder_drag_matches_schaefer_turek_2d1() {
    let (cd10, _) = benchmark(10, BoundaryScheme::Halfway);
    let (cd20, cl20) = benchmark(20, BoundaryScheme::Halfway);
    let (e10, e20) = (
        (cd10 / REFERENCE_CD - 1.0).abs(),
        (cd20 / REFERENCE_CD - 1.0).abs(),
    );
    eprintln!("D = 10 h: C_D = {cd10:.4} (error {e10:.2e}); D = 20 h: C_D = {cd20:.4} (error {e20:.2e}), C_L = {cl20:.4}");
    assert!(e20 < 0.04, "C_D = {cd20} at D = 20 h");
    assert!(e20 < e10, "the error decreases with resolution");
    // Lift is small and positive in the benchmark (0.0104–0.0110); staircase boundaries
    // make it noisy, so only its order of magnitude is checked.
    assert!(cl20 > 0.0 && cl20 < 0.05, "C_L = {cl20}");
}

/// The finer lattice, D = 40 h (about a minute in release; `cargo test --release --
/// --ignored`): C_D within 2 %. Measured: C_D = 5.643 (1.1 %), C_L = 0.0104.
#[test]
#[ignore]
fn cylinder_drag_at_forty_cells_per_diameter() {
    let (cd40, cl40) = benchmark(40, BoundaryScheme::Halfway);
    let e40 = (cd40 / REFERENCE_CD - 1.0).abs();
    eprintln!("D = 40 h: C_D = {cd40:.4} (error {e40:.2e}), C_L = {cl40:.4}");
    assert!(e40 < 0.02, "C_D = {cd40} at D = 40 h");
}

/// Interpolated links (Bouzidi et al. 2001) at D = 20 h, where halfway links give C_D
/// 2.85 % high (5.738). Measured: C_D = 5.622 (+0.75 %: still above the band 5.57–5.59,
/// the goal of issue 19 is not met; what is left is not the wall's position, which the
/// interpolation puts on the circle: the Zou–He outflow instead of the benchmark's
/// do-nothing condition and the Mach number 0.07 are the candidates, not measured apart),
/// C_L = 0.01080, inside its band 0.0104–0.0110.
#[test]
fn interpolated_links_on_schaefer_turek_2d1_at_twenty_cells() {
    let (cd, cl) = benchmark(20, BoundaryScheme::Bouzidi);
    eprintln!("Bouzidi, D = 20 h: C_D = {cd:.4}, C_L = {cl:.5}");
    assert!((cd / REFERENCE_CD - 1.0).abs() < 0.01, "C_D = {cd}");
    assert!((0.0104..=0.0110).contains(&cl), "C_L = {cl}");
}
