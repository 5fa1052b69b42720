//! The coupled grain–fluid method against published results: a disk settling under gravity
//! in a channel (Faxén's low-Reynolds-number drag), and the fluid mass over a run with many
//! moving grains.

use erosim::coupling::Coupling;
use erosim::dem::{ContactLaw, Dem, Grains, Wall};
use erosim::lbm::{Collision, Side, SideCondition, Sides, Solver, SolverConfig, FLUID};
use erosim::units::Units;

/// h = 0.1 mm, water (ν = 1e-6 m²/s, ρ = 1000 kg/m³), τ = 1.
fn units() -> Units {
    Units {
        h: 1e-4,
        dt: Units::dt_from_tau(1e-4, 1e-6, 1.0),
        rho0: 1000.0,
    }
}

/// A closed box of `nx` × `ny` nodes (no-slip walls on the four sides), fluid at rest.
fn closed_box(nx: usize, ny: usize) -> Solver<f64> {
    let mut sides = Sides::periodic();
    for side in Side::ALL {
        *sides.get_mut(side) = SideCondition::Wall { velocity: [0.0; 2] };
    }
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Trt {
            tau: 1.0,
            magic: 3.0 / 16.0,
        },
        body_force: [0.0; 2],
        sides,
        solid: vec![FLUID; nx * ny],
        kernel: erosim::lbm::Kernel::AaPattern,
    };
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    s
}

/// Faxén (1946), in Happel & Brenner, "Low Reynolds number hydrodynamics" (1965), §7-3: a
/// cylinder of radius a moving at U along the midplane of a channel of half-width l (walls
/// at rest, Re ≪ 1) feels a drag per unit length F = 4πμU / K with
/// K = ln(l/a) − 0.9157 + 1.7244 (a/l)² − 1.7302 (a/l)⁴ + 2.4056 (a/l)⁶ − 4.5913 (a/l)⁸.
fn faxen_k(a_over_l: f64) -> f64 {
    let s = a_over_l * a_over_l;
    -a_over_l.ln() - 0.9157 + 1.7244 * s - 1.7302 * s * s + 2.4056 * s.powi(3) - 4.5913 * s.powi(4)
}

/// A disk (radius a = 6 h, density 2000 kg/m³) released at rest on the midline of a
/// vertical channel of half-width l = 6a, closed at both ends 8a and 40a away, falls under
/// its buoyant weight (the fluid carries no gravity; the grain gets the reduced gravity
/// (1 − ρ_f/ρ_s) g, which is the same force). Its terminal velocity must be Faxén's,
/// U_T = K (ρ_s − ρ_f) g π a² / (4πμ), within 3 %, at Re = 2aU/ν ≈ 0.05 (inertial
/// corrections ~Re). The lattice error is first order in h/a through the staircase radius;
/// the velocity is averaged over the last 2000 steps (the disk crosses ~1 h, so the staircase
/// changes under it).
#[test]
fn settling_disk_reaches_faxen_terminal_velocity() {
    let u = units();
    let h = u.h;
    let (a_cells, l_over_a) = (6.0, 6.0);
    let a = a_cells * h;
    let nx = (2.0 * l_over_a * a_cells) as usize;
    let ny = (48.0 * a_cells) as usize;
    let mut fluid = closed_box(nx, ny);
    let (rho_s, rho_f, nu) = (2000.0, 1000.0, 1e-6);
    let mu = rho_f * nu;
    // Buoyant weight per metre chosen for Re ≈ 0.05 at Faxén's velocity.
    let k = faxen_k(1.0 / l_over_a);
    let u_target = 0.05 * nu / (2.0 * a);
    let weight = 4.0 * std::f64::consts::PI * mu * u_target / k;
    let mut g = Grains::new();
    // Node (i, j) at ((i + 0.5) h, (j + 0.5) h): walls at x = 0 and x = nx h.
    g.push([0.5 * nx as f64 * h, 40.0 * a], a, rho_s, false);
    let mass = g.mass[0];
    let walls = vec![
        Wall::new([0.0, 0.0], [1.0, 0.0]),
        Wall::new([nx as f64 * h, 0.0], [-1.0, 0.0]),
    ];
    let mut dem = Dem::new(g, walls, ContactLaw::paper(0.0));
    dem.gravity = [0.0, -weight / mass];
    dem.dt = u.dt;
    let mut coupling = Coupling::new(u, [0.5 * h, 0.5 * h], 1.0, vec![FLUID; nx * ny], 0, nx, ny);
    let u_expected = weight * k / (4.0 * std::f64::consts::PI * mu);
    let mut history = Vec::new();
    let steps = 40_000;
    for _ in 0..steps {
        let impulse = coupling.map_grains(&mut fluid, &dem.grains).unwrap();
        fluid.step();
        coupling.transfer_forces(&fluid, &mut dem, &impulse);
        dem.step();
        history.push(-dem.grains.vel[0][1]);
    }
    let window = &history[steps - 2000..];
    let mean = window.iter().sum::<f64>() / window.len() as f64;
    let earlier = history[steps - 6000..steps - 4000].iter().sum::<f64>() / 2000.0;
    let re = 2.0 * a * mean / nu;
    let error = mean / u_expected - 1.0;
    eprintln!(
        "settling disk: U = {mean:.4e} m/s, Faxén {u_expected:.4e} m/s, error {error:+.2e}, Re = {re:.3}, \
         change over the last 4000 steps {:+.1e}, fell {:.1} a, drift in x {:.2e} h",
        mean / earlier - 1.0,
        (40.0 * a - dem.grains.pos[0][1]) / a,
        (dem.grains.pos[0][0] - 0.5 * nx as f64 * h) / h
    );
    assert!(
        (mean / earlier - 1.0).abs() < 5e-3,
        "terminal velocity reached"
    );
    assert!(
        error.abs() < 0.03,
        "terminal velocity {mean} vs Faxén {u_expected}"
    );
}

/// Fluid mass over a run with many moving grains (reference: mass conservation of the
/// lattice Boltzmann equation): 64 free grains (radii 5–6 h, r_h = 0.8 r,
/// density 2600 kg/m³ as the paper's grains, restitution 0.5) stirred for 4000 steps in a closed box by a vortex
/// (initial stream function ψ ∝ sin(πx/L) sin(πy/L), peak 0.05 lattice units) kept up by
/// a lid at 0.05. Streaming and bounce-back (with Ladd's moving term, whose sum over a
/// rigid body's links vanishes) conserve mass; covered nodes take their excess mass
/// Σ(ρ − 1) out of the fluid into a ledger that the refilled nodes give back, so the fluid's
/// excess mass plus the ledger is conserved to round-off (1e-9 allowed on a sum of 2e4
/// terms; measured 1e-11), and the mean fluid density moves only with the staircase volume
/// the grains cover: bound 1e-4 (measured 5e-5 at worst, 2e-7 at the end; without the
/// ledger it drifted steadily, 1e-3 in 4000 steps).
#[test]
fn fluid_mass_stays_bounded_with_many_moving_grains() {
    use rand::{Rng, SeedableRng};
    let u = units();
    let h = u.h;
    let n = 160usize;
    let mut sides = Sides::periodic();
    for side in Side::ALL {
        *sides.get_mut(side) = SideCondition::Wall { velocity: [0.0; 2] };
    }
    *sides.get_mut(Side::Top) = SideCondition::Wall {
        velocity: [0.05, 0.0],
    };
    let cfg = SolverConfig {
        nx: n,
        ny: n,
        collision: Collision::Trt {
            tau: 0.55,
            magic: 3.0 / 16.0,
        },
        body_force: [0.0; 2],
        sides,
        solid: vec![FLUID; n * n],
        kernel: erosim::lbm::Kernel::AaPattern,
    };
    let mut fluid = Solver::<f64>::new(cfg).unwrap();
    let k = std::f64::consts::PI / n as f64;
    fluid.initialize(|x, y| {
        let (px, py) = (k * (x as f64 + 0.5), k * (y as f64 + 0.5));
        (
            1.0,
            [0.05 * px.sin() * py.cos(), -0.05 * px.cos() * py.sin()],
        )
    });
    let u = Units {
        dt: Units::dt_from_tau(h, 1e-6, 0.55),
        ..u
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut g = Grains::new();
    for j in 0..8 {
        for i in 0..8 {
            let r = rng.random_range(5.0..6.0) * h;
            g.push(
                [(20.0 + 17.0 * i as f64) * h, (20.0 + 17.0 * j as f64) * h],
                r,
                2600.0,
                false,
            );
        }
    }
    let side = n as f64 * h;
    let walls = vec![
        Wall::new([0.0, 0.0], [1.0, 0.0]),
        Wall::new([side, 0.0], [-1.0, 0.0]),
        Wall::new([0.0, 0.0], [0.0, 1.0]),
        Wall::new([0.0, side], [0.0, -1.0]),
    ];
    let mut law = ContactLaw::paper(0.0);
    law.damping_ratio = ContactLaw::damping_ratio_for_restitution(0.5);
    let mut dem = Dem::new(g, walls, law);
    let substeps = (u.dt / (0.1 * dem.critical_time_step())).ceil() as u64;
    dem.dt = u.dt / substeps as f64;
    let mut coupling = Coupling::new(u, [0.5 * h, 0.5 * h], 0.8, vec![FLUID; n * n], 0, n, n);
    let mean_density = |f: &Solver<f64>| f.total_mass() / f.fluid_nodes() as f64;
    let excess = |f: &Solver<f64>| f.total_mass() - f.fluid_nodes() as f64 + f.refill_debt();
    coupling.map_grains(&mut fluid, &dem.grains).unwrap();
    let (rho0, excess0) = (mean_density(&fluid), excess(&fluid));
    let (mut worst, mut worst_excess): (f64, f64) = (0.0, 0.0);
    let start = dem.grains.pos.clone();
    for step in 0..4000 {
        let impulse = coupling.map_grains(&mut fluid, &dem.grains).unwrap();
        fluid.step();
        coupling.transfer_forces(&fluid, &mut dem, &impulse);
        dem.run(substeps);
        if step % 100 == 99 {
            let drift = (mean_density(&fluid) / rho0 - 1.0).abs();
            assert!(drift.is_finite(), "mean density not finite at step {step}");
            worst = worst.max(drift);
            worst_excess = worst_excess.max((excess(&fluid) - excess0).abs());
        }
    }
    let travelled = start
        .iter()
        .zip(&dem.grains.pos)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(
            0.0,
            |m: f64, d| if d.is_nan() { f64::NAN } else { m.max(d) },
        );
    eprintln!(
        "many moving grains: mean fluid density drift ≤ {worst:.2e}, excess mass + ledger \
         conserved to {worst_excess:.1e}; farthest grain moved {:.1} h \
         ({substeps} DEM substeps)",
        travelled / h
    );
    assert!(travelled > 5.0 * h, "the grains are stirred");
    assert!(
        worst_excess < 1e-9,
        "excess mass + ledger changes by {worst_excess:e}"
    );
    assert!(worst < 1e-4, "mean fluid density drifts by {worst:e}");
}
