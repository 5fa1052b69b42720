//! Validation of the D2Q9 solver against analytic solutions (lattice units throughout).
//! Each test names its reference and justifies its tolerance.

use erosim::lbm::boundary::{Side, SideCondition, Sides};
use erosim::lbm::{Collision, Kernel, Solver, SolverConfig, FLUID};

mod common;
use common::disk_map;

const TRT_MAGIC: f64 = 3.0 / 16.0;

fn wall() -> SideCondition {
    SideCondition::Wall {
        velocity: [0.0, 0.0],
    }
}

/// Channel periodic in x with walls at y = −½ and y = ny − ½ (halfway bounce-back).
fn channel(
    nx: usize,
    ny: usize,
    collision: Collision,
    force: [f64; 2],
    top: SideCondition,
) -> Solver<f64> {
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = wall();
    *sides.get_mut(Side::Top) = top;
    let cfg = SolverConfig {
        nx,
        ny,
        collision,
        body_force: force,
        sides,
        solid: vec![FLUID; nx * ny],
        kernel: Kernel::AaPattern,
    };
    let mut s = Solver::new(cfg).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    s
}

/// Steps until the x-velocity profile of column `col` changes by less than `tol` (relative
/// to its maximum) over `chunk` steps.
fn run_to_steady(s: &mut Solver<f64>, col: usize, tol: f64, max_steps: u64) -> Vec<f64> {
    let chunk = 200;
    let profile = |s: &Solver<f64>| {
        (0..s.grid().ny)
            .map(|y| s.moments(col, y).u[0])
            .collect::<Vec<_>>()
    };
    let mut prev = profile(s);
    let mut steps = 0;
    loop {
        s.run(chunk);
        steps += chunk;
        let now = profile(s);
        let umax = now.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let change = now
            .iter()
            .zip(&prev)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if change <= tol * umax {
            return now;
        }
        assert!(
            steps < max_steps,
            "no steady state after {steps} steps (change {change:e})"
        );
        prev = now;
    }
}

/// Solid map with one obstacle (owner 0): the nodes strictly inside a disk.
fn rel_l2(num: &[f64], exact: &[f64]) -> f64 {
    let e: f64 = num.iter().zip(exact).map(|(a, b)| (a - b).powi(2)).sum();
    let n: f64 = exact.iter().map(|b| b * b).sum();
    (e / n).sqrt()
}

/// Analytic plane Poiseuille profile between walls at 0 and H = ny, at nodes y_j = j + ½:
/// u = G / (2 μ) · y (H − y) (e.g. Krüger et al. 2017, §5.3.4).
fn poiseuille(ny: usize, g: f64, mu: f64) -> Vec<f64> {
    let h = ny as f64;
    (0..ny)
        .map(|j| {
            let y = j as f64 + 0.5;
            g / (2.0 * mu) * y * (h - y)
        })
        .collect()
}

/// Body-force-driven Poiseuille, BGK, diffusive scaling (τ fixed, u_max ∝ 1/ny): halfway
/// bounce-back with BGK places the wall at a τ-dependent distance O(h²) from mid-link
/// (Ginzburg & d'Humières 2003), so the L2 error must fall 4× per doubling; we require ≥ 3.5.
#[test]
fn poiseuille_body_force_bgk_converges_second_order() {
    let tau = 0.8;
    let nu = (tau - 0.5) / 3.0;
    let mut errors = Vec::new();
    for ny in [8usize, 16, 32] {
        let umax = 0.02 * 8.0 / ny as f64;
        let force = 8.0 * nu * umax / (ny * ny) as f64;
        let mut s = channel(4, ny, Collision::Bgk { tau }, [force, 0.0], wall());
        let u = run_to_steady(&mut s, 2, 1e-12, 2_000_000);
        errors.push(rel_l2(&u, &poiseuille(ny, force, nu)));
    }
    eprintln!("L2 errors per doubling: {errors:?}");
    for k in 0..2 {
        let ratio = errors[k] / errors[k + 1];
        assert!(ratio >= 3.5, "errors {errors:?}: ratio {ratio} < 3.5");
    }
}

/// TRT with Λ = 3/16 and halfway bounce-back reproduces the parabola exactly (Ginzburg,
/// Verhaeghe & d'Humières 2008): error at round-off level (1e-10 of u_max leaves room for
/// the steady-state tolerance of 1e-13 per 200 steps).
#[test]
fn poiseuille_body_force_trt_magic_is_exact() {
    let tau = 0.9;
    let nu = (tau - 0.5) / 3.0;
    let ny = 12;
    let force = 1e-6;
    let mut s = channel(
        4,
        ny,
        Collision::Trt {
            tau,
            magic: TRT_MAGIC,
        },
        [force, 0.0],
        wall(),
    );
    let u = run_to_steady(&mut s, 1, 1e-14, 2_000_000);
    let exact = poiseuille(ny, force, nu);
    let umax = exact.iter().cloned().fold(0.0, f64::max);
    let worst = u
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "TRT magic Poiseuille: max error / u_max = {:e}",
        worst / umax
    );
    for (a, b) in u.iter().zip(&exact) {
        assert!((a - b).abs() < 1e-10 * umax, "u = {a}, exact {b}");
    }
}

/// Energy balance of body-force Poiseuille: the power of the body force, F·Σu, equals the
/// viscous dissipation Σ 2μ S:S with S from the non-equilibrium populations. With midpoint
/// sums over ny = 64 nodes the quadrature mismatch is ~1.5/ny² = 3.7e-4, inside 1e-3.
#[test]
fn poiseuille_dissipation_equals_body_force_power() {
    let tau = 0.8;
    let ny = 64;
    let force = 1e-7;
    let mut s = channel(
        2,
        ny,
        Collision::Trt {
            tau,
            magic: TRT_MAGIC,
        },
        [force, 0.0],
        wall(),
    );
    run_to_steady(&mut s, 0, 1e-11, 5_000_000);
    let f = s.fields();
    let power: f64 = f.ux.iter().map(|u| force * u).sum();
    let dissipation: f64 = f.strain_dissipation.iter().sum();
    let err = (dissipation - power).abs() / power;
    eprintln!("body-force Poiseuille: P_V vs F·Q relative error {err:e}");
    assert!(
        err < 1e-3,
        "P_V = {dissipation:e}, F·Q = {power:e}, relative error {err:e}"
    );
}

/// Pressure-driven channel with Zou–He inlet/outlet and walls.
fn pressure_channel(
    nx: usize,
    ny: usize,
    collision: Collision,
    rho_in: f64,
    rho_out: f64,
) -> Solver<f64> {
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = wall();
    *sides.get_mut(Side::Top) = wall();
    *sides.get_mut(Side::Left) = SideCondition::Pressure { density: rho_in };
    *sides.get_mut(Side::Right) = SideCondition::Pressure { density: rho_out };
    let cfg = SolverConfig {
        nx,
        ny,
        collision,
        body_force: [0.0; 2],
        sides,
        solid: vec![FLUID; nx * ny],
        kernel: Kernel::AaPattern,
    };
    let mut s = Solver::new(cfg).unwrap();
    s.initialize(|x, _| {
        (
            rho_in + (rho_out - rho_in) * x as f64 / (nx - 1) as f64,
            [0.0, 0.0],
        )
    });
    s
}

/// Pressure-driven Poiseuille (Zou & He 1997 boundaries), BGK, diffusive scaling: second-order
/// convergence of the mid-channel profile (ratio ≥ 3.5 per doubling, ideal 4; the
/// compressibility error δρ ∝ u_max/ny also falls as 1/ny² under this scaling).
#[test]
fn poiseuille_pressure_driven_bgk_converges_second_order() {
    let tau = 0.8;
    let nu = (tau - 0.5) / 3.0;
    let mut errors = Vec::new();
    for ny in [8usize, 16, 32] {
        let nx = 2 * ny + 1;
        let umax = 0.02 * 8.0 / ny as f64;
        let g = 8.0 * nu * umax / (ny * ny) as f64;
        let drho = 3.0 * g * (nx - 1) as f64;
        let mut s = pressure_channel(
            nx,
            ny,
            Collision::Bgk { tau },
            1.0 + drho / 2.0,
            1.0 - drho / 2.0,
        );
        let u = run_to_steady(&mut s, nx / 2, 1e-12, 2_000_000);
        let rho_mid = s.moments(nx / 2, ny / 2).rho;
        errors.push(rel_l2(&u, &poiseuille(ny, g, rho_mid * nu)));
    }
    eprintln!("L2 errors per doubling: {errors:?}");
    for k in 0..2 {
        let ratio = errors[k] / errors[k + 1];
        assert!(ratio >= 3.5, "errors {errors:?}: ratio {ratio} < 3.5");
    }
}

/// Energy balance with pressure boundaries: Σ 2μ S:S (the strain-rate estimate) over the fluid (open-boundary nodes
/// count half, they sit on the boundary) equals ΔP·Q within 1e-3. Expected mismatch: the
/// quadrature term ~1.5/ny² (3.7e-4 at ny = 64) plus compressibility δρ/ρ ≈ 1e-4.
#[test]
fn pressure_driven_dissipation_equals_flow_power() {
    let tau = 0.8;
    let (nx, ny) = (33, 64);
    let drho = 1e-4;
    let mut s = pressure_channel(
        nx,
        ny,
        Collision::Trt {
            tau,
            magic: TRT_MAGIC,
        },
        1.0 + drho / 2.0,
        1.0 - drho / 2.0,
    );
    run_to_steady(&mut s, nx / 2, 1e-11, 5_000_000);
    let f = s.fields();
    let mut pv = 0.0;
    for y in 0..ny {
        for x in 0..nx {
            let w = if x == 0 || x == nx - 1 { 0.5 } else { 1.0 };
            pv += w * f.strain_dissipation[f.at(x, y)];
        }
    }
    let q = |x: usize| {
        (0..ny)
            .map(|y| f.rho[f.at(x, y)] * f.ux[f.at(x, y)])
            .sum::<f64>()
    };
    let q_mean = 0.5 * (q(0) + q(nx - 1));
    let dp = drho / 3.0;
    let pf = dp * q_mean;
    let err = (pv - pf).abs() / pf;
    eprintln!("pressure Poiseuille: P_V vs ΔP·Q relative error {err:e}");
    assert!(
        err < 1e-3,
        "P_V = {pv:e}, ΔP·Q = {pf:e}, relative error {err:e}"
    );
}

/// Couette flow: bottom wall at rest, top wall moving at U (Ladd's moving bounce-back):
/// u(y) = U (y + ½)/ny is a linear profile, which halfway bounce-back reproduces exactly
/// for any τ (1e-10 leaves room for the steady-state tolerance). The dissipation μU²/H
/// per unit length is exact up to the O(Ma²) terms of the D2Q9 equilibrium in the
/// non-equilibrium moment and the O(u²) density deviation: ~1e-6 at U = 0.01, so 1e-5.
#[test]
fn couette_profile_and_dissipation_are_exact() {
    let (nx, ny, tau, u_wall) = (3usize, 16usize, 0.8, 0.01);
    let nu = (tau - 0.5) / 3.0;
    let mut s = channel(
        nx,
        ny,
        Collision::Bgk { tau },
        [0.0; 2],
        SideCondition::Wall {
            velocity: [u_wall, 0.0],
        },
    );
    let u = run_to_steady(&mut s, 1, 1e-14, 5_000_000);
    for (j, v) in u.iter().enumerate() {
        let exact = u_wall * (j as f64 + 0.5) / ny as f64;
        assert!(
            (v - exact).abs() < 1e-10 * u_wall,
            "y = {j}: u = {v}, exact {exact}"
        );
    }
    let f = s.fields();
    let pv: f64 = (0..ny).map(|y| f.strain_dissipation[f.at(0, y)]).sum();
    let exact = nu * u_wall * u_wall / ny as f64;
    eprintln!(
        "couette: P_V relative error {:e}",
        (pv - exact).abs() / exact
    );
    assert!(
        (pv - exact).abs() < 1e-5 * exact,
        "P_V = {pv:e}, μU²/H = {exact:e}"
    );
}

/// Decaying shear wave u_x = U sin(k y) in a periodic box: amplitude ∝ exp(−ν k² t)
/// (linearised Navier–Stokes). The lattice adds an O((k h)²) correction, 0.4 % at
/// L = 64 (Krüger et al. 2017 §4.5); we require the decay rate within 1 %.
#[test]
fn shear_wave_decay_rate_matches_viscosity() {
    for collision in [
        Collision::Bgk { tau: 0.7 },
        Collision::Trt {
            tau: 0.7,
            magic: TRT_MAGIC,
        },
    ] {
        let (nx, ny) = (4usize, 64usize);
        let nu = collision.lattice_viscosity();
        let k = 2.0 * std::f64::consts::PI / ny as f64;
        let mut s = Solver::<f64>::new(SolverConfig::periodic(nx, ny, collision)).unwrap();
        s.initialize(|_, y| (1.0, [1e-3 * (k * (y as f64 + 0.5)).sin(), 0.0]));
        let amplitude = |s: &Solver<f64>| {
            // Projection on sin(k y): robust to the mean and to phase-free noise.
            (0..ny)
                .map(|y| s.moments(0, y).u[0] * (k * (y as f64 + 0.5)).sin())
                .sum::<f64>()
                * 2.0
                / ny as f64
        };
        s.run(100);
        let a0 = amplitude(&s);
        let steps = 2000;
        s.run(steps);
        let a1 = amplitude(&s);
        let rate = (a0 / a1).ln() / steps as f64;
        let expected = nu * k * k;
        eprintln!(
            "shear wave {collision:?}: rate error {:e}",
            rate / expected - 1.0
        );
        assert!(
            (rate / expected - 1.0).abs() < 0.01,
            "{collision:?}: decay rate {rate:e}, expected {expected:e}"
        );
    }
}

/// Mass is conserved to round-off in a closed box (walls all round, one obstacle) and in a
/// periodic box with an obstacle: bounce-back and streaming move populations without
/// creating or destroying any; the only error is floating-point summation (~1e-14).
#[test]
fn mass_is_conserved_in_closed_and_periodic_boxes() {
    let (nx, ny) = (40usize, 30usize);
    let solid = disk_map(nx, ny, &[(20.0, 15.0, 5.0)]);
    for closed in [true, false] {
        let sides = if closed {
            let mut s = Sides(std::array::from_fn(|_| wall()));
            *s.get_mut(Side::Top) = SideCondition::Wall {
                velocity: [0.02, 0.0],
            };
            s
        } else {
            Sides::periodic()
        };
        let cfg = SolverConfig {
            nx,
            ny,
            collision: Collision::Trt {
                tau: 0.6,
                magic: TRT_MAGIC,
            },
            body_force: [0.0; 2],
            sides,
            solid: solid.clone(),
            kernel: Kernel::AaPattern,
        };
        let mut s = Solver::<f64>::new(cfg).unwrap();
        s.initialize(|x, y| {
            let phase = (x * 7 + y * 13) as f64;
            (
                1.0 + 0.01 * phase.sin(),
                [0.02 * phase.cos(), 0.01 * (2.0 * phase).sin()],
            )
        });
        let m0 = s.total_mass();
        s.run(1001);
        let m1 = s.total_mass();
        eprintln!(
            "closed = {closed}: relative mass change {:e}",
            (m1 - m0) / m0
        );
        assert!(
            ((m1 - m0) / m0).abs() < 1e-13,
            "closed = {closed}: mass {m0} → {m1}"
        );
    }
}

/// Momentum balance of the momentum-exchange force (Ladd 1994): in a periodic box driven by
/// a body force F past an obstacle, the steady state holds when the obstacle takes all the
/// momentum the force puts in, F per fluid node per step. Exact in steady state; 1e-9 is
/// the steady-state convergence left after the run.
#[test]
fn momentum_exchange_balances_body_force_on_obstacle() {
    let (nx, ny) = (40usize, 30usize);
    let solid = disk_map(nx, ny, &[(19.5, 14.5, 6.0)]);
    let fluid = solid.iter().filter(|&&o| o == FLUID).count() as f64;
    let force = [2e-7, -5e-8];
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Trt {
            tau: 1.0,
            magic: TRT_MAGIC,
        },
        body_force: force,
        sides: Sides::periodic(),
        solid,
        kernel: Kernel::AaPattern,
    };
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    run_to_steady(&mut s, 0, 1e-12, 2_000_000);
    let f = s.obstacle_force(0);
    for a in 0..2 {
        let expected = force[a] * fluid;
        let err = (f[a] - expected).abs() / expected.abs();
        eprintln!("force balance, component {a}: relative error {err:e}");
        assert!(
            err < 1e-9,
            "component {a}: force {} vs F·N = {expected}",
            f[a]
        );
    }
}

/// Zou–He velocity inlet with a parabolic profile, pressure outlet, walls: the steady flow
/// is plane Poiseuille everywhere, so the profile at mid-channel equals the imposed one.
/// With TRT Λ = 3/16 the wall error vanishes and what is left is compressibility: the
/// density falls by δρ = 3 G L ≈ 7.5e-3 from inlet to outlet and ρu is conserved, so at
/// mid-channel u is higher by ≈ δρ/2 ≈ 3.8e-3 of u_max; the tolerance is 5e-3 of u_max.
#[test]
fn parabolic_velocity_inlet_gives_poiseuille_flow() {
    let (nx, ny) = (41usize, 16usize);
    let umax = 0.02;
    let profile: Vec<[f64; 2]> = (0..ny)
        .map(|j| {
            let y = j as f64 + 0.5;
            [4.0 * umax * y * (ny as f64 - y) / (ny * ny) as f64, 0.0]
        })
        .collect();
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = wall();
    *sides.get_mut(Side::Top) = wall();
    *sides.get_mut(Side::Left) = SideCondition::Velocity {
        profile: profile.clone(),
    };
    *sides.get_mut(Side::Right) = SideCondition::Pressure { density: 1.0 };
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Trt {
            tau: 0.8,
            magic: TRT_MAGIC,
        },
        body_force: [0.0; 2],
        sides,
        solid: vec![FLUID; nx * ny],
        kernel: Kernel::AaPattern,
    };
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    let u = run_to_steady(&mut s, nx / 2, 1e-12, 2_000_000);
    let worst = u
        .iter()
        .zip(&profile)
        .map(|(a, b)| (a - b[0]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "velocity inlet: max profile deviation at mid-channel / u_max = {:e}",
        worst / umax
    );
    assert!(worst < 5e-3 * umax, "max deviation {worst:e}");
    // Mass flux is conserved from inlet to outlet (steady state, exact up to convergence).
    let flux = |x: usize| {
        (0..ny)
            .map(|y| {
                let m = s.moments(x, y);
                m.rho * m.u[0]
            })
            .sum::<f64>()
    };
    let (q0, q1) = (flux(0), flux(nx - 1));
    assert!((q0 - q1).abs() < 1e-9 * q0, "mass flux in {q0}, out {q1}");
}

/// The odd–even mode behind the thin-layer coupling instability (docs/validation.md,
/// "Coupled runs: stability"): a row of fluid nodes between two solid rows (a one-node
/// layer, periodic along it) has every population moving along y bounced back each step,
/// and the collision conserves momentum, so each node's momentum along y flips sign every
/// step and keeps its magnitude: nothing in the fluid damps it (BGK and TRT alike). The
/// coupling therefore must not feed it (`FluidVelocity::OddEvenFiltered`, tests/coupling.rs).
#[test]
fn one_node_layer_keeps_its_transverse_momentum_undamped() {
    let (nx, ny) = (12usize, 3usize);
    let mut solid = vec![FLUID; nx * ny];
    for x in 0..nx {
        solid[x] = 0;
        solid[2 * nx + x] = 0;
    }
    for collision in [
        Collision::Bgk { tau: 0.8 },
        Collision::Trt {
            tau: 0.8,
            magic: 3.0 / 16.0,
        },
    ] {
        let mut cfg = SolverConfig::periodic(nx, ny, collision);
        cfg.solid = solid.clone();
        let mut s = Solver::<f64>::new(cfg).unwrap();
        s.initialize(|x, _| (1.0, [0.002 * (x as f64 * 0.7).sin(), 0.01]));
        let j_y = |s: &Solver<f64>| -> Vec<f64> {
            (0..nx)
                .map(|x| {
                    let m = s.moments(x, 1);
                    m.rho * m.u[1]
                })
                .collect()
        };
        let j0 = j_y(&s);
        for step in 1..=100u32 {
            s.step();
            let sign = if step % 2 == 1 { -1.0 } else { 1.0 };
            for (x, (j, j0)) in j_y(&s).iter().zip(&j0).enumerate() {
                assert!(
                    (j - sign * j0).abs() < 1e-12,
                    "{collision:?}, step {step}, x = {x}: j_y = {j:e}, started at {j0:e}"
                );
            }
        }
    }
}
