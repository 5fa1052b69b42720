//! The hole erosion test's measurements (issue 5): eroded mass bookkeeping, the τ_s
//! procedure against an analytic wall shear stress, and short coupled erosion runs.

use std::path::Path;

use erosim::diagnostics::erosion::{hole_profile, wall_shear};
use erosim::lbm::{Collision, Side, SideCondition, Sides, Solver, SolverConfig, FLUID};
use erosim::scenario::{resolve, Scenario, DEFAULT_SCENARIO};
use erosim::simulation::Simulation;
use erosim::units::Units;

/// The default scenario with `edit` applied to its TOML text.
fn default_edited(edit: impl FnOnce(String) -> String) -> String {
    edit(DEFAULT_SCENARIO.to_string())
}

/// Two free grains (no fluid coupling) pushed along +x by a body force cross the removal
/// plane: each is counted once, M_e is exactly the sum of their masses, and nothing more is
/// counted afterwards (they are gone).
#[test]
fn eroded_grains_are_counted_once_with_their_mass() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("two.csv"),
        "id,x_m,y_m,r_m\n0,0.0005,0.0010,0.0002\n1,0.0012,0.0025,0.00025\n",
    )
    .unwrap();
    let text = default_edited(|s| {
        s.replace(
            "assembly = { x_m = 0.002, y_m = 0.0, width_m = 0.006, height_m = 0.004, d_mean_m = 4.72e-4, size_ratio = 1.93, seed = 1, remove_band = { y_m = 0.002, width_m = 0.0016 } }",
            "coupled = false\ngravity_m_s2 = [20.0, 0.0]\nassembly = { x_m = 0.006, y_m = 0.0, width_m = 0.002, height_m = 0.0035, csv = \"two.csv\" }",
        )
        .replace("bond_at_start = true", "bond_at_start = false")
    });
    let sc = Scenario::from_toml_str(&text, "test").unwrap();
    let r = resolve(&sc, dir.path(), Some(1)).unwrap();
    let mut sim = Simulation::<f64>::new(r).unwrap();
    let masses: f64 = sim.grains.as_ref().unwrap().grains.mass.iter().sum();
    assert_eq!(sim.grains.as_ref().unwrap().grains.len(), 2);
    let mut counts = Vec::new();
    for _ in 0..40 {
        sim.advance(100).unwrap();
        counts.push(sim.erosion.as_ref().unwrap().eroded_grains);
    }
    let t = sim.erosion.as_ref().unwrap();
    assert_eq!(
        t.eroded_grains, 2,
        "both grains crossed the plane: {counts:?}"
    );
    assert_eq!(t.events().len(), 2);
    assert!(
        (t.eroded_mass_kg_m - masses).abs() <= 1e-15 * masses,
        "M_e = {} vs Σ m = {masses}",
        t.eroded_mass_kg_m
    );
    assert!(
        counts.windows(2).all(|w| w[1] >= w[0]),
        "monotone: {counts:?}"
    );
    assert!(sim.grains.as_ref().unwrap().grains.is_empty());
    assert!((t.eroded_mass_kg_m / t.initial_mass_kg_m - 1.0).abs() < 1e-12);
}

/// A channel periodic in x between no-slip walls (bottom, top), TRT τ = 0.9, driven by
/// the body force density `force_density` (N/m³) along x, with `solid` obstacles; at rest.
fn forced_channel(
    units: &Units,
    nx: usize,
    ny: usize,
    solid: Vec<u32>,
    force_density: f64,
) -> Solver<f64> {
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
    *sides.get_mut(Side::Top) = SideCondition::Wall { velocity: [0.0; 2] };
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Trt {
            tau: 0.9,
            magic: 3.0 / 16.0,
        },
        body_force: [units.force_density_to_lattice(force_density), 0.0],
        sides,
        solid,
        kernel: erosim::lbm::Kernel::AaPattern,
    };
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    s
}

/// Plane Poiseuille flow driven by a body force f between walls H apart: the wall shear
/// stress is f H / 2 (force balance). The procedure (profile averaged along x, largest
/// gradient between consecutive points on each side, the walls as zero-velocity points)
/// reads the gradient a quarter spacing from the wall, so its relative error is h/(2H):
/// 1.25 % for H = 40 h, within the 2 %. TRT with Λ = 3/16 puts the halfway
/// bounce-back walls exactly at half a spacing, so the lattice profile is exact.
#[test]
fn shear_stress_procedure_recovers_the_poiseuille_wall_stress() {
    let (nx, ny) = (8usize, 40usize);
    let h = 1e-4;
    let units = Units {
        h,
        dt: Units::dt_from_tau(h, 1e-6, 0.9),
        rho0: 1000.0,
    };
    let force_density = 0.5; // N/m³
    let mut s = forced_channel(&units, nx, ny, vec![FLUID; nx * ny], force_density);
    s.run(60_000);
    let fields = s.fields();
    let first = [0.5 * h, 0.5 * h];
    let profile = hole_profile(&fields, &units, first, [0.0, 1.0], (true, true));
    let shear = wall_shear(&profile, units.rho0, 1e-6);
    let exact = force_density * ny as f64 * h / 2.0;
    let (lo, up) = (shear.lower_pa / exact - 1.0, shear.upper_pa / exact - 1.0);
    eprintln!(
        "Poiseuille: τ_s lower {:.4e}, upper {:.4e} Pa, exact {exact:.4e} Pa (errors {lo:+.2e}, {up:+.2e}); \
         width between the points {:.3e} m (channel {:.3e} m)",
        shear.lower_pa,
        shear.upper_pa,
        shear.width_m(),
        ny as f64 * h
    );
    assert!(lo.abs() < 0.02 && up.abs() < 0.02, "τ_s within 2 %");
    // The error is the predicted −h/(2H) (the gradient read inside the wall layer).
    assert!((lo + 0.5 / ny as f64).abs() < 2e-3, "error {lo} vs −h/(2H)");
    // No hole: the points sit at the channel walls, which the flag says.
    assert!(shear.at_channel_wall, "a plain channel is flagged");
}

/// The default small hole erosion test, shortened to 0.5 s with a stronger pressure drop
/// (0.2 Pa) and the removal plane 0.3 mm past the assembly: without cohesion grains
/// erode; with a very high cohesion (C/d = 12.7 N/m, the paper's value at which nothing
/// erodes) none do; M_e is monotone. (With r_h = 0.8 r instead of the preset's 0.6 r the
/// high-cohesion run becomes unstable after ~0.6 s: see docs/validation.md.)
#[test]
fn small_hole_erosion_erodes_without_cohesion_and_not_with_a_high_one() {
    let run = |cohesion: f64| {
        let text = default_edited(|s| {
            s.replace(
                "cohesion_n_over_d_n_m = 0.506, cohesion_s_over_d_n_m = 0.506",
                &format!("cohesion_n_over_d_n_m = {cohesion}, cohesion_s_over_d_n_m = {cohesion}"),
            )
            .replace("pressure_pa = 0.1 }", "pressure_pa = 0.2 }")
            .replace("tau = 0.8", "tau = 0.8\nmax_mach = 0.15")
            .replace("removal_plane_x_m = 0.010", "removal_plane_x_m = 0.0083")
        });
        let sc = Scenario::from_toml_str(&text, "test").unwrap();
        let r = resolve(&sc, Path::new("."), Some(2)).unwrap();
        let steps = (0.5 / r.units.dt).round() as u64;
        let mut sim = Simulation::<f64>::new(r).unwrap();
        let mut history = Vec::new();
        while sim.steps() < steps {
            sim.advance(100).unwrap();
            history.push(sim.erosion.as_ref().unwrap().eroded_mass_kg_m);
        }
        (history, sim.erosion.as_ref().unwrap().eroded_grains)
    };
    let (loose, loose_count) = run(0.0);
    let (strong, strong_count) = run(12.7);
    eprintln!("eroded grains in 0.5 s: {loose_count} without cohesion, {strong_count} with C/d = 12.7 N/m");
    assert!(loose_count > 0, "no cohesion: grains erode");
    assert_eq!(strong_count, 0, "very high cohesion: nothing erodes");
    assert!(loose.windows(2).all(|w| w[1] >= w[0]), "M_e is monotone");
    assert!(strong.iter().all(|&m| m == 0.0));
}

/// Flow between two rows of fixed grains (r = 6 h, resting on the walls of a periodic
/// channel, driven by a body force f): in steady Stokes-like flow the mean shear stresses
/// on the two planes the procedure finds balance the body force on the fluid between them,
/// τ_lower + τ_upper = f (y_upper − y_lower) (momentum balance of the slab; the dispersive
/// stress ⟨u′v′⟩ of the averaged profile is negligible at this Reynolds number, Re ≈ 1).
/// Tolerance 5 % for the finite differences across the kink at the grain tops; measured
/// 7e-7: between two node rows the averaged difference quotient times μ is the lattice's
/// own mean momentum flux, so the balance holds to convergence of the steady state.
#[test]
fn shear_stress_procedure_balances_the_body_force_between_rows_of_grains() {
    let (nx, ny) = (48usize, 60usize);
    let h = 1e-4;
    let units = Units {
        h,
        dt: Units::dt_from_tau(h, 1e-6, 0.9),
        rho0: 1000.0,
    };
    let force_density = 0.2; // N/m³
    let r = 6.0;
    let mut solid = vec![FLUID; nx * ny];
    for k in 0..4 {
        let cx = 6.0 + 12.0 * k as f64;
        for (cy, owner) in [(r - 0.5, 0u32), (ny as f64 - 0.5 - r, 1u32)] {
            for y in 0..ny {
                for x in 0..nx {
                    let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                    if dx * dx + dy * dy < r * r {
                        solid[y * nx + x] = owner;
                    }
                }
            }
        }
    }
    let mut s = forced_channel(&units, nx, ny, solid, force_density);
    s.run(80_000);
    let fields = s.fields();
    let profile = hole_profile(
        &fields,
        &units,
        [0.5 * h, 0.5 * h],
        [0.0, 1.0],
        (true, true),
    );
    let shear = wall_shear(&profile, units.rho0, 1e-6);
    let slab = force_density * shear.width_m();
    let sum = shear.lower_pa + shear.upper_pa;
    let u_max = profile.ux_m_s.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "rows of grains: τ_s lower {:.4e}, upper {:.4e} Pa at y = {:.3e}, {:.3e} m; sum {sum:.4e} vs f·w = {slab:.4e} Pa ({:+.2e}); Re = {:.2}",
        shear.lower_pa,
        shear.upper_pa,
        shear.lower_y_m,
        shear.upper_y_m,
        sum / slab - 1.0,
        u_max * shear.width_m() / 1e-6
    );
    assert!(
        (sum / slab - 1.0).abs() < 0.05,
        "momentum balance of the slab"
    );
    assert!(
        shear.lower_y_m > 2.0 * r * h * 0.8 && shear.upper_y_m < (ny as f64 - 2.0 * r * 0.8) * h,
        "the points sit near the grain tops"
    );
    assert!(
        (shear.lower_pa / shear.upper_pa - 1.0).abs() < 0.02,
        "symmetric"
    );
    assert!(
        !shear.at_channel_wall,
        "a hole between grain rows is a hole"
    );
}

/// The thin-layer coupling instability and its cure (docs/validation.md, "Coupled runs:
/// stability"): the small hole erosion test at C/d = 12.7 N/m, where nothing should erode
/// (the paper), with r_h = 0.8 r (one-node fluid layers between bonded grains and the
/// channel walls). When the fluid sees the grains' mean motion over the last step
/// (`grains.fluid_velocity = "step_mean"`), the odd–even mode of those layers grows until
/// the run stops at `numerics.stop_mach` (at 0.6 s). With the default `odd_even_filtered`
/// motion the same run stays calm over 1 s (max Ma below 0.05, that of the undisturbed
/// flow; no bond broken), and so does r_h = r (the thinnest layers); so does the older
/// remedy, a low-pass filter of the step means (`grains.fluid_velocity_filter = 0.3`).
#[test]
fn thin_layer_instability_and_its_cure() {
    let run = |ratio: f64, motion: &str, filter: f64| -> Result<(f64, u64), String> {
        let text = default_edited(|s| {
            s.replace(
                "cohesion_n_over_d_n_m = 0.506, cohesion_s_over_d_n_m = 0.506",
                "cohesion_n_over_d_n_m = 12.7, cohesion_s_over_d_n_m = 12.7",
            )
            .replace(
                "hydrodynamic_radius_ratio = 0.6",
                &format!(
                    "hydrodynamic_radius_ratio = {ratio}\nfluid_velocity = \"{motion}\"\n\
                     fluid_velocity_filter = {filter}"
                ),
            )
        });
        let sc = Scenario::from_toml_str(&text, "test").unwrap();
        let r = resolve(&sc, Path::new("."), Some(2)).unwrap();
        let end = (1.0 / r.units.dt).round() as u64;
        let mut sim = Simulation::<f64>::new(r).unwrap();
        let mut max_mach: f64 = 0.0;
        while sim.steps() < end {
            sim.advance(129).unwrap();
            let m = sim.fluid.fields().max_speed() * 3f64.sqrt();
            max_mach = max_mach.max(m);
            if m > 0.3 {
                return Err(format!("Mach {m:.3} at t = {:.3} s", sim.time_s()));
            }
        }
        Ok((max_mach, sim.grains.as_ref().unwrap().broken_bonds))
    };
    let step_mean = run(0.8, "step_mean", 1.0);
    let odd_even = run(0.8, "odd_even_filtered", 1.0);
    let full_radius = run(1.0, "odd_even_filtered", 1.0);
    let filtered = run(0.8, "step_mean", 0.3);
    eprintln!(
        "C/d = 12.7 N/m: r_h = 0.8 r, step means {step_mean:?}; odd-even filtered \
         {odd_even:?}; r_h = r, odd-even filtered {full_radius:?}; r_h = 0.8 r, step means \
         low-passed (α = 0.3) {filtered:?}"
    );
    assert!(
        step_mean.is_err(),
        "the instability the odd-even filter cures shows with step means"
    );
    for (case, result) in [
        ("odd-even filtered", odd_even),
        ("r_h = r, odd-even filtered", full_radius),
        ("low-passed step means", filtered),
    ] {
        let (mach, broken) = result.unwrap_or_else(|e| panic!("{case}: unstable, {e}"));
        assert!(
            mach < 0.05 && broken == 0,
            "{case}: calm, Ma {mach}, {broken} bonds broken"
        );
    }
}

/// A checkpoint written right after a step that removed grains (their nodes still solid in
/// the fluid, the coupling's removal pending until the next step) resumes exactly: the
/// default scenario is stepped until the first grain is eroded, its state saved and
/// restored into a fresh simulation, and both are stepped on; their states must stay equal
/// byte for byte (bincode of fluid, grains, coupling, tracker, budget).
#[test]
fn checkpoint_with_a_pending_removal_resumes_exactly() {
    let sc = Scenario::from_toml_str(DEFAULT_SCENARIO, "default").unwrap();
    let r = resolve(&sc, Path::new("."), Some(1)).unwrap();
    let mut sim = Simulation::<f64>::new(r.clone()).unwrap();
    while sim.erosion.as_ref().unwrap().eroded_grains == 0 {
        assert!(sim.steps() < 20_000, "no grain eroded in 20 000 steps");
        sim.step().unwrap();
    }
    let mut resumed = Simulation::<f64>::new(r).unwrap();
    resumed
        .restore_bytes(&sim.checkpoint_bytes().unwrap())
        .unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
        resumed.step().unwrap();
    }
    assert!(
        sim.checkpoint_bytes().unwrap() == resumed.checkpoint_bytes().unwrap(),
        "the resumed state differs from the uninterrupted one"
    );
    assert!(sim.erosion.as_ref().unwrap().eroded_grains >= 1);
}
