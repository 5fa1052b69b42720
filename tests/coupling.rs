//! The grain–fluid coupling (momentum exchange with moving grains, cover/refill impulses,
//! SI conversion of forces), checked by conservation laws.

use erosim::coupling::{Coupling, CouplingParams, HydroForce};
use erosim::dem::{ContactLaw, Dem, Grains};
use erosim::lbm::{Collision, Solver, SolverConfig, FLUID};
use erosim::units::Units;

mod common;
use common::{periodic_fluid_at_rest, water_units};

/// A free disk at rest in a periodic box of fluid moving at U: fluid and grain exchange
/// momentum only through the coupling, so their total momentum Σρu (fluid) + m V (grain)
/// must stay what it was, and the disk is carried towards the fluid's velocity. Each
/// covered or uncovered node's momentum is handed to the grain, and the one designed
/// imbalance is the self-damping moved into the DEM substeps (`Coupling::transfer_forces`):
/// in step n the fluid gave −β V_seen Δt, the grain received ≈ −β ΔX. Booking D_n = the
/// grain's momentum change minus the momentum the fluid reports giving (force + remap
/// impulse), the fluid's own momentum must balance exactly (round-off, 1e-10 allowed),
/// and Σ D_n telescopes (V_seen combines the last steps' ΔX/Δt with weights summing to
/// 1), so it stays within a few
/// β Δt |V| instead of drifting (checked: |Σ D| ≤ 3 max β Δt |V̄|).
#[test]
fn coupled_fluid_and_free_disk_conserve_momentum() {
    let n = 40usize;
    let units = water_units();
    let u0 = 0.02 * units.h / units.dt; // lattice velocity 0.02
    let cfg = SolverConfig::periodic(
        n,
        n,
        Collision::Trt {
            tau: 0.8,
            magic: 3.0 / 16.0,
        },
    );
    let mut fluid = Solver::<f64>::new(cfg).unwrap();
    fluid.initialize(|_, _| (1.0, [0.02, 0.0]));
    let mut g = Grains::new();
    g.push(
        [8.0 * units.h, 20.0 * units.h],
        5.5 * units.h,
        2600.0,
        false,
    );
    let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
    dem.dt = units.dt;
    let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, n, n));
    let lattice_momentum_si = units.rho0 * units.h.powi(3) / units.dt;
    let fluid_momentum = |f: &Solver<f64>| {
        let m = f.fields();
        (0..m.ux.len())
            .filter(|&k| m.fluid[k])
            .map(|k| m.rho[k] * m.ux[k])
            .sum::<f64>()
            * lattice_momentum_si
    };
    let p0 = fluid_momentum(&fluid);
    let mut worst: f64 = 0.0;
    let (mut booked, mut bound): (f64, f64) = (0.0, 0.0);
    // 1000 steps: the disk travels < 20 h and stays clear of the periodic edges (the grains
    // are not periodic).
    for step in 0..1000 {
        let impulse = coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
        let v_seen = coupling.grain_motion_seen().0[0][0];
        let p_grain = dem.grains.mass[0] * dem.grains.vel[0][0];
        fluid.step();
        // β of this step's links (summed by the step).
        let beta = units.force_to_si(fluid.obstacle_link_damping()[0][0]) * units.dt / units.h;
        coupling.transfer_forces(&fluid, &mut dem, &impulse);
        // The momentum the fluid gave in this step, SI (force × Δt + remap impulse).
        let given = units.force_to_si(fluid.obstacle_force(0)[0] + impulse[0][0]) * units.dt;
        dem.step();
        booked += dem.grains.mass[0] * dem.grains.vel[0][0] - p_grain - given;
        bound = bound.max(beta * units.dt * v_seen.abs());
        if step % 50 == 49 {
            let p = fluid_momentum(&fluid) + dem.grains.mass[0] * dem.grains.vel[0][0];
            worst = worst.max(((p - booked) / p0 - 1.0).abs());
        }
    }
    let v = dem.grains.vel[0][0];
    let fluid_mean = fluid_momentum(&fluid) / (units.mass_to_si(fluid.total_mass()));
    eprintln!(
        "free disk: momentum error ≤ {worst:e} with the self-damping term booked (that term: \
         {:.2e} of p0, bound {:.2e}); disk velocity {:.4} U, fluid mean {:.4} U",
        booked / p0,
        3.0 * bound / p0,
        v / u0,
        fluid_mean / u0
    );
    assert!(worst < 1e-10, "total momentum drifts by {worst:e}");
    assert!(
        booked.abs() <= 3.0 * bound,
        "the self-damping term telescopes: {booked:e} vs {bound:e}"
    );
    assert!(
        v > 0.8 * fluid_mean && v < 1.05 * fluid_mean,
        "the disk is carried with the fluid: {v} vs {fluid_mean}"
    );
    assert!(
        dem.grains.vel[0][1].abs() < 1e-3 * u0,
        "no transverse motion by symmetry"
    );
}

/// `HydroForce::TwoStepMean` (the paper's engine) hands each grain the mean of this fluid
/// step's force and torque and the last step's, `Step` this step's alone. Two fixed disks
/// (no self-damping: the handed force is the fluid's, with the remap impulse of the first
/// stamping) in a decaying
/// periodic flow, whose force changes every step; the first disk is removed after 20 steps,
/// and the second keeps its own history across the renumbering.
#[test]
fn two_step_mean_hands_the_mean_of_the_last_two_forces() {
    let n = 40usize;
    let units = water_units();
    for scheme in [HydroForce::Step, HydroForce::TwoStepMean] {
        let mut fluid = periodic_fluid_at_rest(n, n);
        fluid.initialize(|x, y| {
            (
                1.0,
                [
                    0.02 + 0.005 * (0.3 * y as f64).sin(),
                    0.002 * (0.2 * x as f64).cos(),
                ],
            )
        });
        let mut g = Grains::new();
        for x in [10.0, 28.0] {
            g.push([x * units.h, 20.0 * units.h], 4.5 * units.h, 2600.0, true);
        }
        let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
        dem.dt = units.dt;
        let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, n, n));
        coupling.hydro_force = scheme;
        let mut last: Option<([f64; 2], f64)> = None;
        for step in 0..40 {
            if step == 20 {
                let mapping = dem.remove_grains(&[0]);
                coupling.remove(&mapping, &mut fluid).unwrap();
            }
            let impulse = coupling
                .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
                .unwrap();
            fluid.step();
            coupling.transfer_forces(&fluid, &mut dem, &impulse);
            let k = dem.grains.index(1).unwrap();
            let (f, j) = (fluid.obstacle_force(k), impulse[k]);
            let own = (
                [
                    units.force_to_si(f[0] + j[0]),
                    units.force_to_si(f[1] + j[1]),
                ],
                units.torque_to_si(fluid.obstacle_torque(k)),
            );
            let expected = match (scheme, last) {
                (HydroForce::TwoStepMean, Some((pf, pt))) => (
                    [0.5 * (own.0[0] + pf[0]), 0.5 * (own.0[1] + pf[1])],
                    0.5 * (own.1 + pt),
                ),
                _ => own,
            };
            let (got_f, got_t) = (dem.grains.ext_force[k], dem.grains.ext_torque[k]);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-30);
            assert!(
                close(got_f[0], expected.0[0])
                    && close(got_f[1], expected.0[1])
                    && close(got_t, expected.1),
                "{scheme:?}, step {step}: handed {got_f:?}, {got_t:e}; expected {expected:?}"
            );
            if step > 0 && scheme == HydroForce::TwoStepMean {
                assert!(got_f[0] != own.0[0], "the force changes from step to step");
            }
            last = Some(own);
            dem.step();
        }
    }
}

/// The frozen-flow diagnostic (`grains.freeze_hydrodynamic_forces_s`): over the window the
/// handed forces and the self-damping are summed, and from the freeze on each grain keeps
/// their means whatever the fluid does next. In a decaying periodic flow whose force
/// changes every step, a fixed disk and a free one are held at the window's means to
/// round-off: force, torque and damping.
#[test]
fn frozen_flow_holds_the_window_mean() {
    let n = 40usize;
    let units = water_units();
    let mut fluid = periodic_fluid_at_rest(n, n);
    fluid.initialize(|_, y| (1.0, [0.02 + 0.005 * (0.3 * y as f64).sin(), 0.0]));
    let mut g = Grains::new();
    g.push(
        [10.0 * units.h, 20.0 * units.h],
        4.5 * units.h,
        2600.0,
        true,
    );
    g.push(
        [28.0 * units.h, 20.0 * units.h],
        4.5 * units.h,
        2600.0,
        false,
    );
    let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
    dem.dt = units.dt;
    let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, n, n));
    let (window, after) = (12, 15);
    let mut sums = [([0.0f64; 2], 0.0f64, [0.0f64; 4]); 2];
    let mut forces = Vec::new();
    for step in 0..window + after {
        let impulse = coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
        fluid.step();
        if step < window {
            coupling.transfer_forces(&fluid, &mut dem, &impulse);
            coupling.sum_held_forces(&dem);
            let g = &dem.grains;
            for (k, s) in sums.iter_mut().enumerate() {
                s.0 = [s.0[0] + g.ext_force[k][0], s.0[1] + g.ext_force[k][1]];
                s.1 += g.ext_torque[k];
                s.2 = std::array::from_fn(|a| s.2[a] + g.ext_damping[k][a]);
            }
            forces.push(g.ext_force[1][0]);
        } else {
            coupling.hold_forces(&mut dem);
            let g = &dem.grains;
            let n = window as f64;
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-30);
            for (k, s) in sums.iter().enumerate() {
                assert!(
                    close(g.ext_force[k][0], s.0[0] / n) && close(g.ext_force[k][1], s.0[1] / n),
                    "step {step}, grain {k}: held {:?}, window mean {:?}",
                    g.ext_force[k],
                    [s.0[0] / n, s.0[1] / n]
                );
                assert!(close(g.ext_torque[k], s.1 / n));
                for a in 0..4 {
                    assert!(close(g.ext_damping[k][a], s.2[a] / n), "damping {a}");
                }
            }
        }
        dem.step();
    }
    assert!(sums[1].2[0] > 0.0, "the free disk is damped by the fluid");
    let spread = forces.iter().cloned().fold(f64::NAN, f64::max)
        - forces.iter().cloned().fold(f64::NAN, f64::min);
    assert!(spread > 0.0, "the force changed over the window");
}

/// The local remap (only moved grains unstamped and restamped, only changed nodes sent to
/// the solver) gives exactly the solid map a whole rebuild gives: 60 grains of r_h = 0.7 r
/// (their hydrodynamic disks never overlap), a sixth of them jittering by 1e-3 h per step
/// (so a grain is restamped only once its drift reaches its stamp's margin), a sixth by
/// 0.03 h per step (drifts within their stamps' edge margins, where only the edge nodes
/// are tested, and edge nodes do cross), the others moved by up to 0.6 h per step in
/// random directions, over 200 remaps, around a fixed grain.
#[test]
fn local_remap_equals_whole_rebuild() {
    use rand::{Rng, SeedableRng};
    let (nx, ny) = (120usize, 90usize);
    let units = water_units();
    let h = units.h;
    let ratio = 0.7;
    // A fixed grain (owner 0) in one corner, then the free grains (owners 1, 2, …).
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let rows = grain_rows(&mut rng, (10, 6), [15.0, 18.0], [10.0, 10.0], 3.5..4.5, h);
    let mut g = Grains::new();
    g.push([5.0 * h, 5.0 * h], 3.0 * h / ratio, 2600.0, true);
    for k in 0..rows.len() {
        g.push(rows.pos[k], rows.radius[k], 2600.0, false);
    }
    let mut fluid = periodic_fluid_at_rest(nx, ny);
    let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], ratio, nx, ny));
    let whole = |g: &Grains| {
        let mut m = vec![FLUID; nx * ny];
        for k in 0..g.len() {
            let (c, r) = ([g.pos[k][0] / h, g.pos[k][1] / h], ratio * g.radius[k] / h);
            for y in 0..ny {
                for x in 0..nx {
                    let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                    if dx * dx + dy * dy < r * r {
                        m[y * nx + x] = k as u32;
                    }
                }
            }
        }
        m
    };
    let home = g.pos.clone();
    for step in 0..200 {
        coupling.map_grains(&mut fluid, &g, &[]).unwrap();
        assert!(
            fluid.solid_map() == whole(&g).as_slice(),
            "map at remap {step}"
        );
        fluid.step();
        for (k, home) in home.iter().enumerate().skip(1) {
            if k % 3 == 0 {
                let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let s = if k % 6 == 0 { 1e-3 } else { 0.03 } * h;
                g.pos[k] = [g.pos[k][0] + s * a.cos(), g.pos[k][1] + s * a.sin()];
                continue;
            }
            // A random walk kept within 1.5 h of home, so the disks (r_h ≤ 3.2 h, 10 h
            // apart) never overlap (within 2.5 h they could: no pairs are given, so
            // overlapping disks would not be restamped together).
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let s: f64 = rng.random_range(0.0..0.6) * h;
            let p = [g.pos[k][0] + s * a.cos(), g.pos[k][1] + s * a.sin()];
            let off = [(p[0] - home[0]) / h, (p[1] - home[1]) / h];
            if off[0].hypot(off[1]) < 1.5 {
                g.pos[k] = p;
            }
        }
    }
}

/// The local remap with overlapping hydrodynamic disks (r_h = r, grains bonded in
/// overlapping clusters, so nodes lie in two disks and bridges join touching grains):
/// restamping a moved grain then also restamps the neighbours its disk overlaps, and the
/// map must equal the one a fresh coupling builds from scratch (whole remap), at every one
/// of 150 remaps with a third of the grains jittering by up to 0.05 h per step and the rest
/// still.
#[test]
fn local_remap_with_overlapping_disks_equals_fresh_remap() {
    use rand::{Rng, SeedableRng};
    let (nx, ny) = (80usize, 60usize);
    let units = water_units();
    let h = units.h;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut dem = overlapping_cluster(&mut rng, h);
    let mut fluid = periodic_fluid_at_rest(nx, ny);
    let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, nx, ny));
    let mut restamps = 0;
    for step in 0..150 {
        coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
        if step > 0 && fluid.solid_map() != fresh_map(units, nx, ny, &dem) {
            panic!("local and fresh maps differ at remap {step}");
        }
        restamps += usize::from(fluid.solid_map() != periodic_fluid_at_rest(nx, ny).solid_map());
        fluid.step();
        let pos = &mut dem.grains.pos;
        for (k, p) in pos.iter_mut().enumerate() {
            if k % 3 == 0 {
                let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let s = rng.random_range(0.0..0.05) * h;
                *p = [p[0] + s * a.cos(), p[1] + s * a.sin()];
            }
        }
    }
    assert_eq!(restamps, 150, "the grains are on the map");
}

/// Removal as one event (`Dem::remove_grains` → `Coupling::remove`): grains of a bonded,
/// overlapping cluster (r_h = r, bridges between touching grains) are removed a few at a
/// time while the rest jitter; after each removal the local remap must give the map a fresh
/// coupling builds from scratch, owner k being the grain now at index k, and the freed
/// nodes must be fluid.
#[test]
fn removed_grains_leave_the_map_a_fresh_remap_gives() {
    use rand::{Rng, SeedableRng};
    let (nx, ny) = (80usize, 60usize);
    let units = water_units();
    let h = units.h;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut dem = overlapping_cluster(&mut rng, h);
    let mut fluid = periodic_fluid_at_rest(nx, ny);
    let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, nx, ny));
    let mut removed = 0;
    for step in 0..60 {
        coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
        assert!(
            fluid.solid_map() == fresh_map(units, nx, ny, &dem),
            "local and fresh maps differ at remap {step} ({removed} grains removed)"
        );
        fluid.step();
        for p in dem.grains.pos.iter_mut() {
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let s = rng.random_range(0.0..0.05) * h;
            *p = [p[0] + s * a.cos(), p[1] + s * a.sin()];
        }
        if step % 5 == 4 {
            let n = dem.grains.len();
            let ids: Vec<u32> = (0..3).map(|j| dem.grains.id[(7 * step + j) % n]).collect();
            let mapping = dem.remove_grains(&ids);
            assert_eq!(mapping.len(), n);
            assert_eq!(mapping.iter().filter(|m| m.is_none()).count(), ids.len());
            removed += ids.len();
            coupling.remove(&mapping, &mut fluid).unwrap();
            assert_eq!(fluid.n_obstacles(), dem.grains.len());
        }
    }
    assert_eq!(removed, 36);
    assert!(coupling.removal_energy_j_m >= 0.0);
}

/// The motion the fluid sees (`Coupling::grain_motion_seen`). A grain moved along x by
/// a uniform drift plus an odd–even wiggle, x_n = x₀ + a n + b (−1)ⁿ, and turned likewise:
/// with the default `FluidVelocity::OddEvenFiltered` the fluid sees the drift only, exactly
/// (the weights ¾, ½, −¼ cancel at the odd–even frequency) once three step means are known;
/// with `StepMean` it sees the wiggle too, ±2b/Δt. A grain accelerating uniformly,
/// x_n = x₀ + c n², is seen at its last step mean ΔX/Δt, without lag (the weights have no
/// first moment about it), in both.
#[test]
fn fluid_sees_the_grains_motion_without_its_odd_even_part() {
    use erosim::coupling::FluidVelocity;
    let n = 40usize;
    let units = water_units();
    let (h, dt) = (units.h, units.dt);
    let (a, b, c) = (0.01 * h, 0.03 * h, 0.002 * h);
    let seen = |scheme: FluidVelocity, x_of: &dyn Fn(f64) -> f64| -> Vec<(f64, f64, f64)> {
        let mut fluid =
            Solver::<f64>::new(SolverConfig::periodic(n, n, Collision::Bgk { tau: 0.8 })).unwrap();
        fluid.initialize(|_, _| (1.0, [0.0, 0.0]));
        let mut g = Grains::new();
        g.push([x_of(0.0), 20.0 * h], 5.5 * h, 2600.0, false);
        let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
        let mut coupling = Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, n, n));
        coupling.fluid_velocity = scheme;
        let mut out = Vec::new();
        for step in 0..12 {
            let t = step as f64;
            dem.grains.pos[0][0] = x_of(t);
            dem.grains.theta[0] = x_of(t) / h;
            coupling
                .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
                .unwrap();
            let (v, w) = coupling.grain_motion_seen();
            let step_mean = (x_of(t) - x_of(t - 1.0)) / dt;
            out.push((v[0][0], w[0] * h, step_mean));
        }
        out
    };
    let wiggle = |t: f64| 10.0 * h + a * t + b * if t as i64 % 2 == 0 { 1.0 } else { -1.0 };
    let accelerating = |t: f64| 10.0 * h + c * t * t;
    let tol = 1e-9 * a / dt;
    for (k, &(v, w, _)) in seen(FluidVelocity::OddEvenFiltered, &wiggle)
        .iter()
        .enumerate()
        .skip(3)
    {
        assert!(
            (v - a / dt).abs() < tol,
            "remap {k}: seen {v:e}, drift {:e}",
            a / dt
        );
        assert!((w - a / dt).abs() < tol, "remap {k}: seen ω h {w:e}");
    }
    for (k, &(v, _, mean)) in seen(FluidVelocity::StepMean, &wiggle)
        .iter()
        .enumerate()
        .skip(1)
    {
        assert!(
            (v - mean).abs() < tol,
            "remap {k}: step means seen as they are"
        );
        assert!(
            ((v - a / dt).abs() - 2.0 * b / dt).abs() < tol,
            "remap {k}: the wiggle shows"
        );
    }
    for scheme in [FluidVelocity::OddEvenFiltered, FluidVelocity::StepMean] {
        for (k, &(v, _, mean)) in seen(scheme, &accelerating).iter().enumerate().skip(3) {
            assert!(
                (v - mean).abs() < 1e-9 * mean.abs(),
                "{scheme:?}, remap {k}: {v:e} vs {mean:e}"
            );
        }
    }
}

/// `n.0 × n.1` free grains on a grid from `first` with `spacing` (lattice spacings of size
/// `h`), radii drawn from `radii` (in h).
/// Rows of 8 × 5 grains 7.4 h apart with radii 3.5–4 h, bonded: neighbours' disks
/// overlap by up to 0.6 h.
fn overlapping_cluster(rng: &mut impl rand::Rng, h: f64) -> Dem {
    let g = grain_rows(rng, (8, 5), [12.0, 12.0], [7.4, 9.0], 3.5..4.0, h);
    let mut dem = Dem::new(g, vec![], ContactLaw::paper(1.0));
    dem.bond_all(0.1 * h);
    dem
}

/// The solid map a fresh coupling (a whole remap, r_h = r) gives the grains of `dem`.
fn fresh_map(units: Units, nx: usize, ny: usize, dem: &Dem) -> Vec<u32> {
    let mut fresh = periodic_fluid_at_rest(nx, ny);
    Coupling::new(CouplingParams::new(units, [0.0, 0.0], 1.0, nx, ny))
        .map_grains(&mut fresh, &dem.grains, dem.pairs().ends())
        .unwrap();
    fresh.solid_map().to_vec()
}

fn grain_rows(
    rng: &mut impl rand::Rng,
    n: (usize, usize),
    first: [f64; 2],
    spacing: [f64; 2],
    radii: std::ops::Range<f64>,
    h: f64,
) -> Grains {
    let mut g = Grains::new();
    for j in 0..n.1 {
        for i in 0..n.0 {
            let r = rng.random_range(radii.clone()) * h;
            let p = [
                (first[0] + spacing[0] * i as f64) * h,
                (first[1] + spacing[1] * j as f64) * h,
            ];
            g.push(p, r, 2600.0, false);
        }
    }
    g
}
