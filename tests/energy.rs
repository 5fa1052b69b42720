//! The energy budget (issue 6, docs/science.md §5): flow power, external power, viscous
//! dissipation and fluid-to-solid power against analytic values, and the balance of their
//! time integrals, through the whole pipeline (scenario → simulation → budget).

use erosim::diagnostics::energy::{self, EnergyTotals, SurfacePowers, VolumeTerms};
use erosim::lbm::Real;
use erosim::scenario::{resolve, Scenario};
use erosim::simulation::Simulation;

fn simulation(text: &str, dir: &std::path::Path) -> Simulation<f64> {
    simulation_in::<f64>(text, dir)
}

/// A simulation storing the populations as `T`.
fn simulation_in<T: Real>(text: &str, dir: &std::path::Path) -> Simulation<T> {
    let sc = Scenario::from_toml_str(text, "test").unwrap();
    let r = resolve(&sc, dir, Some(1)).unwrap();
    Simulation::<T>::new(r).unwrap()
}

/// The powers and cumulative energies now.
fn budget<T: Real>(sim: &Simulation<T>) -> (SurfacePowers, VolumeTerms, EnergyTotals) {
    let v = energy::volume_terms(&sim.fluid, &sim.resolved.units);
    let s = sim.surface_powers();
    (s, v, sim.energy_totals(s, v))
}

/// `scenarios/validation/NAME` with each (from, to) replaced; each must occur.
fn validation_scenario(name: &str, edits: &[(&str, &str)]) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/validation")
        .join(name);
    let mut text = std::fs::read_to_string(path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no {from:?}");
        text = text.replace(from, to);
    }
    text
}

/// The cumulative energies at the end of the scenario `text`, run whole.
fn totals_at_the_end(text: &str) -> EnergyTotals {
    let dir = tempfile::tempdir().unwrap();
    let mut sim = simulation(text, dir.path());
    let steps = sim.resolved.derived.steps;
    sim.advance(steps).unwrap();
    budget(&sim).2
}

/// Advances until P_V changes by less than `tol` (relative) over `chunk` steps.
fn run_to_steady(sim: &mut Simulation<f64>, chunk: u64, tol: f64, max_steps: u64) {
    let mut last = budget(sim).1.dissipation;
    while sim.steps() < max_steps {
        sim.advance(chunk).unwrap();
        let now = budget(sim).1.dissipation;
        if (now - last).abs() <= tol * now.abs() {
            return;
        }
        last = now;
    }
    panic!("not steady after {max_steps} steps");
}

const NU: f64 = 1e-6;
const RHO: f64 = 1000.0;

/// A channel of H = 64 cells between walls (h = 1e-4 m), TRT with Λ = 3/16 (halfway
/// bounce-back then puts the walls exactly half a cell outside the last nodes, Ginzburg
/// 2008), with the given sides along x and extra sections.
fn channel(nx_cells: usize, x_sides: &str, every: u64, extra: &str) -> String {
    format!(
        r#"
name = "energy channel"
[domain]
length_m = {length}
height_m = 0.0064
[resolution]
h_m = 1e-4
[fluid]
density_kg_m3 = {RHO}
kinematic_viscosity_m2_s = {NU}
[numerics]
collision = "trt"
tau = 0.9
[boundaries]
{x_sides}
bottom = {{ type = "wall" }}
top = {{ type = "wall" }}
[run]
steps = 1
[output]
energy_every_steps = {every}
{extra}
"#,
        length = nx_cells as f64 * 1e-4
    )
}

/// Poiseuille flow driven by a body force G in a channel periodic along x: the power of the
/// body force and the dissipation both equal G²H³L/(12μ) (per metre of depth). Expected
/// mismatch: the midpoint sums over the 64 nodes of the parabolic u (+h²/(2H²) = 1.2e-4)
/// and of the quadratic (∂u/∂y)² (−h²/H² = 2.4e-4, for the strain-rate estimate), plus
/// the non-hydrodynamic relaxation at the wall nodes in P_V (O(h²/H²)), so 1e-3. Over the spin-up from rest,
/// E_ext = E_V + ΔE_k within 1e-3 (trapezoid rule every 10 steps, the default, on a
/// transient whose time scale is H²/ν ≈ 3·10⁴ steps, plus the same quadrature terms).
#[test]
fn body_force_poiseuille_power_equals_dissipation() {
    let dir = tempfile::tempdir().unwrap();
    let g = 2e-3; // N/m³: u_max = G H²/(8μ) ≈ 1e-2 m/s·(0.0064²/8e-3) ≈ 5e-3 m/s
    let text = channel(
        4,
        "left = { type = \"periodic\" }\nright = { type = \"periodic\" }",
        10,
        "",
    )
    .replace(
        "density_kg_m3 = 1000",
        &format!("body_force_n_m3 = [{g}, 0.0]\ndensity_kg_m3 = 1000"),
    );
    let mut sim = simulation(&text, dir.path());
    run_to_steady(&mut sim, 2000, 1e-9, 2_000_000);
    let (s, v, e) = budget(&sim);
    let (h, l) = (0.0064, 4e-4);
    let mu = RHO * NU;
    let exact = g * g * h * h * h * l / (12.0 * mu);
    let p_ext = s.walls + v.body_force;
    eprintln!(
        "body-force Poiseuille: P_ext/exact − 1 = {:e}, P_V/exact − 1 = {:e}, balance {:e}",
        p_ext / exact - 1.0,
        v.dissipation / exact - 1.0,
        e.balance_error()
    );
    assert!(
        (p_ext / exact - 1.0).abs() < 1e-3,
        "P_ext {p_ext:e} vs {exact:e}"
    );
    assert!((v.dissipation / exact - 1.0).abs() < 1e-3);
    assert!((v.strain_dissipation / exact - 1.0).abs() < 1e-3);
    assert!((p_ext / v.dissipation - 1.0).abs() < 1e-3);
    assert_eq!(s.flow, 0.0, "no open side, no flow power");
    assert!(e.balance_error().abs() < 1e-3, "balance {e:?}");
}

/// Couette flow (top wall sliding at U): the wall's power −F·U and the dissipation both
/// equal μU²L/H. The linear profile is exact with moving halfway bounce-back, so the wall
/// power is exact up to the O(Ma²) of the equilibrium (~1e-6 at U = 1e-3 m/s): tolerance
/// 1e-4. P_V counts the relaxation of the non-hydrodynamic non-equilibrium at the wall
/// nodes too, an O(h²/H²) share (measured 4.1e-4 at H = 64 h): tolerance 1e-3. The
/// cumulative balance over the impulsive start closes within 1e-3 (measured −3.9e-4; the
/// strain-rate estimate missed 2e-3 there, in the wall's first steps).
#[test]
fn couette_wall_power_equals_dissipation() {
    let dir = tempfile::tempdir().unwrap();
    let u = 1e-3;
    let text = channel(
        4,
        "left = { type = \"periodic\" }\nright = { type = \"periodic\" }",
        1,
        "",
    )
    .replace(
        "top = { type = \"wall\" }",
        &format!("top = {{ type = \"wall\", velocity_m_s = [{u}, 0.0] }}"),
    );
    let mut sim = simulation(&text, dir.path());
    run_to_steady(&mut sim, 2000, 1e-10, 2_000_000);
    let (s, v, e) = budget(&sim);
    let exact = RHO * NU * u * u * 4e-4 / 0.0064;
    eprintln!(
        "Couette: P_walls/exact − 1 = {:e}, P_V/exact − 1 = {:e}, balance {:e}",
        s.walls / exact - 1.0,
        v.dissipation / exact - 1.0,
        e.balance_error()
    );
    assert!((s.walls / exact - 1.0).abs() < 1e-4);
    assert!((v.dissipation / exact - 1.0).abs() < 1e-3);
    assert!((v.strain_dissipation / exact - 1.0).abs() < 1e-4);
    assert!(e.balance_error().abs() < 1e-3, "balance {e:?}");
}

/// Pressure-driven Poiseuille between Zou–He sides: P_F (the surface integral of Eq 7)
/// equals ΔP·Q and P_V within 1e-3, and the analytic ΔP²H³/(12μL) (L = 32 h between the
/// boundary nodes) within 1e-3. Mismatch budget: the quadrature (2.4e-4, as above), the
/// compressibility δρ/ρ = ΔP/(ρ c_s²) ≈ 1.5e-4 (the flow rate varies along x with 1/ρ),
/// and the half-weighted end columns.
#[test]
fn pressure_driven_flow_power_equals_dissipation() {
    let dir = tempfile::tempdir().unwrap();
    let dp = 2e-4; // Pa
    let text = channel(
        33,
        &format!(
            "left = {{ type = \"pressure\", pressure_pa = {dp} }}\nright = {{ type = \"pressure\", pressure_pa = 0.0 }}"
        ),
        1,
        "",
    );
    let mut sim = simulation(&text, dir.path());
    run_to_steady(&mut sim, 2000, 1e-10, 3_000_000);
    let (s, v, e) = budget(&sim);
    let h = sim.resolved.units.h;
    // The Zou–He nodes lie on the sides: nx − 1 cells between them.
    let (height, l) = (64.0 * h, (sim.resolved.derived.nx - 1) as f64 * h);
    let exact = dp * dp * height.powi(3) / (12.0 * RHO * NU * l);
    let row = erosim::run::series::sample(&sim, &sim.fluid.fields());
    let header = erosim::run::series::header(0, 0, false, false);
    let col = |n: &str| row[header.iter().position(|c| c == n).unwrap()];
    let dpq = col("pressure_drop_flow_rate_w_m");
    eprintln!(
        "pressure Poiseuille: P_F/exact − 1 = {:e}, P_V/P_F − 1 = {:e}, ΔP·Q/P_F − 1 = {:e}, balance {:e}",
        s.flow / exact - 1.0,
        v.dissipation / s.flow - 1.0,
        dpq / s.flow - 1.0,
        e.balance_error()
    );
    assert!((s.flow / exact - 1.0).abs() < 1e-3);
    assert!((v.dissipation / s.flow - 1.0).abs() < 1e-3);
    assert!((dpq / s.flow - 1.0).abs() < 1e-3);
    assert_eq!(col("flow_power_w_m"), s.flow);
    assert_eq!(col("viscous_dissipation_w_m"), v.dissipation);
}

/// The complete steady balance of a pressure-driven channel at the compressibility of the
/// reproduction protocol (ΔP = 6e-4 ρ₀c_s², its 0.033 Pa over ρ₀c_s² = 57.6 Pa, in a channel 128 cells long: Re = 2.9): the isothermal lattice fluid's energy flux through the open sides is
/// (½ρ|v|² + e_c + p) v, so in steady state P_F + Φ_kin + Φ_c = P_V. The compression flux
/// must be the analytic ΔP/(2ρ₀c_s²) P_F = 3e-4 P_F (the fluid enters compressed by ΔP and
/// leaves at ρ₀; 10 % for the quadrature), and with it the steady balance must close within
/// the budget of the test above (1e-3) and closer than without it (measured −0.76 ‰ with,
/// −1.06 ‰ without). What remains grows with Re: −5.8 ‰ in a channel of 32 cells (Re 11),
/// −21 % at Re 77 (an inertial term of the open sides this budget does not hold; noted in
/// docs/validation.md, "Energy budget").
#[test]
fn compression_energy_flux_closes_the_steady_balance() {
    let dir = tempfile::tempdir().unwrap();
    let sides = |dp: f64| {
        channel(
            129,
            &format!(
                "left = {{ type = \"pressure\", pressure_pa = {dp} }}\nright = {{ type = \"pressure\", pressure_pa = 0.0 }}"
            ),
            1,
            "",
        )
    };
    let cs = simulation(&sides(1e-4), dir.path())
        .resolved
        .derived
        .sound_speed_m_s;
    let dp = 6e-4 * RHO * cs * cs;
    let text = sides(dp);
    let mut sim = simulation(&text, dir.path());
    run_to_steady(&mut sim, 2000, 1e-10, 3_000_000);
    let (s, v, _) = budget(&sim);
    let with = (s.flow + s.kinetic_flux + s.compression_flux - v.dissipation) / s.flow;
    let without = (s.flow + s.kinetic_flux - v.dissipation) / s.flow;
    eprintln!(
        "compressible channel (ΔP = {dp:e} Pa): Φ_c/P_F = {:e}, residual with Φ_c {with:e}, without {without:e}",
        s.compression_flux / s.flow
    );
    assert!((s.compression_flux / s.flow - 3e-4).abs() < 3e-5, "Φ_c/P_F");
    assert!(with.abs() < 1e-3, "with the compression flux: {with:e}");
    assert!(
        with.abs() < without.abs(),
        "the flux closes it: {without:e} vs {with:e}"
    );
}

/// The fast pass of the volume terms gives the moments of `node_moments` (the fields): on
/// a coupled hole erosion state with moving grains, a body force and TRT, Σ a·Φ, Σ a·½ρu²
/// over the fields agree with `energy_sums` to round-off (1e-12).
#[test]
fn volume_pass_matches_the_fields() {
    let text = erosim::scenario::DEFAULT_SCENARIO.replace(
        "density_kg_m3 = 1000.0",
        "density_kg_m3 = 1000.0\nbody_force_n_m3 = [0.5, 0.1]",
    );
    let dir = tempfile::tempdir().unwrap();
    let mut sim = simulation(&text, dir.path());
    sim.advance(300).unwrap();
    let f = sim.fluid.fields();
    let units = &sim.resolved.units;
    let (mut pv, mut ek) = (0.0, 0.0);
    for y in 0..f.ny {
        for x in 0..f.nx {
            let k = f.at(x, y);
            if f.fluid[k] {
                let a = sim.fluid.node_weight(x, y);
                pv += a * f.dissipation[k];
                ek += a * 0.5 * f.rho[k] * (f.ux[k] * f.ux[k] + f.uy[k] * f.uy[k]);
            }
        }
    }
    let v = energy::volume_terms(&sim.fluid, units);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(v.dissipation, units.power_to_si(pv)) < 1e-12);
    assert!(rel(v.kinetic, units.energy_to_si(ek)) < 1e-12);
    assert!(v.boundary_dissipation > 0.0 && v.boundary_dissipation < v.dissipation);
}

/// Flow at low Reynolds number through an array of coupled grains held fixed: I_G is
/// exactly 0 (grains at rest receive no power: the fluid's force is paired with zero
/// motion, every step), and P_V = P_F within 1e-3 at 8 and 16 cells per diameter
/// (measured 1.1e-4, 3.4e-5). The strain-rate estimate 2μS:S alone misses part of the
/// dissipation at the staircase boundary nodes and converges only with the resolution
/// (measured −11 % at 8 cells per diameter, −3.5 % at 16): checked, at least 2× smaller
/// at 16 than at 8 (docs/validation.md).
///
/// The pressure drop is ramped: a step excites a staggered momentum mode (period two in
/// time and in x) that D2Q9 streaming, collision and bounce-back all conserve, which
/// biases any single-step reading of the inlet flux (docs/validation.md).
#[test]
fn flow_through_fixed_grains_dissipates_the_flow_power() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("id,x_m,y_m,r_m\n");
    for (id, (x, y)) in [
        (0.0004, 0.0006),
        (0.0004, 0.0022),
        (0.0012, 0.0010),
        (0.0012, 0.0026),
    ]
    .iter()
    .enumerate()
    {
        csv.push_str(&format!("{id},{x},{y},0.0004\n"));
    }
    std::fs::write(dir.path().join("array.csv"), csv).unwrap();
    let mut errors = Vec::new();
    for h in [1e-4f64, 5e-5] {
        let text = channel(
            (64.0 * 1e-4 / h).round() as usize,
            "left = { type = \"pressure\", pressure_pa = 2e-4 }\nright = { type = \"pressure\", pressure_pa = 0.0 }\nramp_s = 5.0",
            10,
            "[grains]\nassembly = { x_m = 0.0008, y_m = 0.0, width_m = 0.0016, height_m = 0.0032, csv = \"array.csv\" }",
        )
        .replace("h_m = 1e-4", &format!("h_m = {h}"))
        .replace("length_m = ", "length_m = 0.0064 #")
        .replace("height_m = 0.0064\n", "height_m = 0.0032\n");
        let mut sim = simulation(&text, dir.path());
        {
            let g = &mut sim.grains.as_mut().unwrap().grains;
            assert_eq!(g.len(), 4);
            g.fixed.iter_mut().for_each(|f| *f = true);
        }
        run_to_steady(&mut sim, 2000, 1e-9, 3_000_000);
        let (s, v, e) = budget(&sim);
        let err = v.dissipation / s.flow - 1.0;
        let strain_err = v.strain_dissipation / s.flow - 1.0;
        eprintln!(
            "fixed grains, {} cells per diameter: P_V/P_F − 1 = {err:e}, strain estimate {strain_err:e}, P_V^FB/P_V = {:.3}",
            (8e-4 / h).round(),
            v.boundary_dissipation / v.dissipation,
        );
        assert!(err.abs() < 1e-3, "P_V/P_F − 1 = {err}");
        assert_eq!(s.grains, 0.0);
        assert_eq!(e.grains, 0.0);
        assert!(v.boundary_dissipation > 0.0 && v.boundary_dissipation < v.dissipation);
        errors.push(strain_err.abs());
    }
    assert!(errors[0] / errors[1] >= 2.0, "strain estimate: {errors:?}");
}

/// A grain (16 cells per diameter) settling under gravity in a closed box of water, still
/// accelerating and far from the walls: the fluid's budget closes, −E_G = E_V + ΔE_k (no
/// flow power: the grain is the only source), and −E_G matches the work the fluid did on
/// the grain, m g Δy − ΔKE_grain (no contacts). Measured: 0.86 % and 1.3 %; tolerance 2 %.
/// What is left: the cover and refill of nodes as the grain moves, and the coupling's
/// pairing of each step's force with the motion the fluid saw in that step while the grain
/// moves on during the DEM substeps.
#[test]
fn settling_grain_budget_closes() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("one.csv"),
        "id,x_m,y_m,r_m\n0,0.0016,0.0048,0.0004\n",
    )
    .unwrap();
    let text = format!(
        r#"
name = "settling grain"
[domain]
length_m = 0.0032
height_m = 0.0064
[resolution]
h_m = 5e-5
[fluid]
density_kg_m3 = {RHO}
kinematic_viscosity_m2_s = {NU}
[numerics]
collision = "trt"
tau = 0.8
[boundaries]
left = {{ type = "wall" }}
right = {{ type = "wall" }}
bottom = {{ type = "wall" }}
top = {{ type = "wall" }}
[grains]
gravity_m_s2 = [0.0, -0.1]
assembly = {{ x_m = 0.0, y_m = 0.0, width_m = 0.0032, height_m = 0.0064, csv = "one.csv" }}
[run]
steps = 1
"#
    );
    let mut sim = simulation(&text, dir.path());
    let g0 = sim.grains.as_ref().unwrap().grains.clone();
    sim.advance(1000).unwrap();
    let g = &sim.grains.as_ref().unwrap().grains;
    let (_, v, e) = budget(&sim);
    let ke = |g: &erosim::dem::Grains| g.kinetic_energy();
    let work_on_grain = ke(g) - ke(&g0) - g.mass[0] * (-0.1) * (g.pos[0][1] - g0.pos[0][1]);
    let fluid_residual = (-e.grains - e.dissipation - e.kinetic_change) / e.grains.abs();
    eprintln!(
        "settling grain: fell {:.3e} m, E_G = {:e}, work on grain = {work_on_grain:e} ({:e}), fluid residual {fluid_residual:e}, E_k {:e}",
        g0.pos[0][1] - g.pos[0][1],
        e.grains,
        work_on_grain / e.grains - 1.0,
        v.kinetic
    );
    assert!(e.grains < 0.0, "the grain gives energy to the fluid");
    assert!(
        g.pos[0][1] - g.radius[0] > 1e-3,
        "no contact with the bottom wall"
    );
    assert!((work_on_grain / e.grains - 1.0).abs() < 0.02);
    assert!(fluid_residual.abs() < 0.02);
}

/// A fluid-only run (fused steps) after a pressure step through fixed disks, where the
/// staggered mode makes the surface terms alternate from step to step: the flow energy
/// integrated every 50 steps matches the one integrated every step within 5e-3, the
/// dissipation within 1e-3. The surface terms are also evaluated one step before each
/// evaluation, so the trapezoid intervals join steps of opposite parity: evaluated every
/// 50 steps only, E_F came out 3.5 % low. What is left (measured −2.8e-3 on E_F, −4e-4 on
/// E_V; −4e-4 on E_F every 10 steps) is the trapezoid rule on the acoustic waves of the
/// step, whose period, 2L/c_s ≈ 220 steps, the 49-step intervals resolve coarsely.
#[test]
fn flow_energy_does_not_depend_on_the_evaluation_interval() {
    let dir = tempfile::tempdir().unwrap();
    let disks = "[[obstacles.disks]]\nx_m = 0.0012\ny_m = 0.0006\nradius_m = 0.0004\n[[obstacles.disks]]\nx_m = 0.0012\ny_m = 0.0022\nradius_m = 0.0004\n[[obstacles.disks]]\nx_m = 0.0020\ny_m = 0.0010\nradius_m = 0.0004\n";
    let energies: Vec<EnergyTotals> = [1u64, 50]
        .iter()
        .map(|&every| {
            let text = channel(
                64,
                "left = { type = \"pressure\", pressure_pa = 2e-4 }\nright = { type = \"pressure\", pressure_pa = 0.0 }",
                every,
                disks,
            )
            .replace("height_m = 0.0064\n", "height_m = 0.0032\n");
            let mut sim = simulation(&text, dir.path());
            sim.advance(20_000).unwrap();
            budget(&sim).2
        })
        .collect();
    let (a, b) = (energies[0], energies[1]);
    eprintln!(
        "E_F every step {:e}, every 50 {:e}; E_V {:e} vs {:e}",
        a.flow, b.flow, a.dissipation, b.dissipation
    );
    assert!((b.flow / a.flow - 1.0).abs() < 5e-3);
    assert!((b.dissipation / a.dissipation - 1.0).abs() < 1e-3);
}

/// The small hole erosion test at a high cohesion (C/d = 12.7 N/m: nothing erodes, the
/// grains stay nearly still), 2 s after the pressure step: the cumulative balance error is
/// below the paper's 2.5 ‰ for high cohesions (measured −1.54 ‰, Ma 0.036 as in the paper;
/// early on it is larger: the water hammer stores 0.4 % of E_F as compression energy), and
/// the complete balance below issue 30's 0.5 ‰ (measured +0.43 ‰, all of it from the
/// start: the trapezoid rule over the water hammer's acoustic waves at
/// `output.energy_every_steps` = 50 leaves +0.35 ‰ of it; +0.08 ‰ at 1).
///
/// The same run with the populations stored in f32 (`numerics.precision = "f32"`, f − w
/// kept to 24 bits): E_F, E_V and the balance error must agree with f64 within 1e-4
/// (relative for the energies, absolute for the balance). A stored value is rounded by
/// 6e-8 of itself each step; over the run's 1.3·10⁴ steps such errors add up like a random
/// walk to ~1e-5, which is what is measured (E_F 1.2e-5, balance 1.8e-5 apart).
#[test]
fn high_cohesion_hole_run_balances_within_the_papers_figure() {
    let text = erosim::scenario::DEFAULT_SCENARIO
        .replace(
            "cohesion_n_over_d_n_m = 0.506, cohesion_s_over_d_n_m = 0.506",
            "cohesion_n_over_d_n_m = 12.7, cohesion_s_over_d_n_m = 12.7",
        )
        .replace("duration_s = 5.0", "duration_s = 2.0");
    assert!(text.contains("12.7"));
    let dir = tempfile::tempdir().unwrap();
    let mut sim = simulation(&text, dir.path());
    let steps = sim.resolved.derived.steps;
    sim.advance(steps).unwrap();
    let (_, _, e) = budget(&sim);
    eprintln!(
        "high cohesion: balance error {:e}, complete {:e}, E_G/E_F {:e}",
        e.balance_error(),
        e.complete_balance_error(),
        e.grains / e.flow
    );
    assert!(e.balance_error().abs() < 2.5e-3, "{e:?}");
    assert!(e.complete_balance_error().abs() < 5e-4, "{e:?}");
    assert_eq!(sim.erosion.as_ref().unwrap().eroded_grains, 0);
    let dir32 = tempfile::tempdir().unwrap();
    let mut sim32 = simulation_in::<f32>(&text, dir32.path());
    sim32.advance(steps).unwrap();
    let (_, _, e32) = budget(&sim32);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    eprintln!(
        "f32 storage: balance error {:e} (f64 {:e}), E_F {:e} and E_V {:e} apart",
        e32.balance_error(),
        e.balance_error(),
        rel(e32.flow, e.flow),
        rel(e32.dissipation, e.dissipation)
    );
    assert!((e32.balance_error() - e.balance_error()).abs() < 1e-4);
    assert!(rel(e32.flow, e.flow) < 1e-4 && rel(e32.dissipation, e.dissipation) < 1e-4);
}

/// The lattice's own energy balance (docs/science.md §5, "The lattice's own energy
/// balance") closes to rounding in a coupled run with moving, bonded and eroded grains:
/// every measured pair of steps (here every 50 steps, over 0.5 s of the small hole erosion
/// test) has a relative residual below 1e-10 at f64 (measured ~1e-12: sums of ~10⁴
/// terms), and the grains' remap between the two steps is booked.
#[test]
fn lattice_balance_closes_in_a_coupled_hole_run() {
    let text = erosim::scenario::DEFAULT_SCENARIO
        .replace("duration_s = 5.0", "duration_s = 0.5")
        .replace("[output]", "[output]\nlattice_energy_every_steps = 50");
    assert!(text.contains("lattice_energy_every_steps = 50"));
    let dir = tempfile::tempdir().unwrap();
    let mut sim = simulation(&text, dir.path());
    let (mut pairs, mut remapped, mut worst) = (0, 0, 0.0f64);
    while sim.steps() + 50 <= sim.resolved.derived.steps {
        sim.advance(50).unwrap();
        let l = sim.energy.lattice;
        assert_eq!(
            l.steps,
            2,
            "a pair of steps measured at step {}",
            sim.steps()
        );
        worst = worst.max(l.error().abs());
        pairs += 1;
        if l.between != 0.0 {
            remapped += 1;
        }
    }
    eprintln!("lattice balance: {pairs} pairs, {remapped} with a remap, worst error {worst:e}");
    assert!(worst < 1e-10, "worst relative residual {worst:e}");
    assert!(
        remapped > 0,
        "the remap between the two steps is part of the balance"
    );
}

/// What the collisions give back to the equilibrium, E_X (docs/validation.md, "What
/// carries the residual"), is what the complete balance of a steady channel missed: at
/// H = 32 h, Re ≈ 9.4, TRT τ = 0.6 (scenarios/validation/energy_channel.toml at ΔP = 0.24
/// Pa), it is 6.1 ‰ of the energy supplied and the complete balance is −6.0 ‰ without it;
/// with it, and with the equilibrium's transport through the open sides, the balance from
/// rest is +0.026 ‰ (measured). Tolerances: E_X between 5 and 8 ‰ (it is ∝ Ma², Ma 0.027
/// here), the balance within 0.2 ‰ (what is left grows as Ma² h²: +0.20 ‰ from rest at
/// Re 28 on this grid, docs/validation.md).
#[test]
fn collision_return_closes_the_complete_balance_of_a_channel() {
    let text = validation_scenario(
        "energy_channel.toml",
        &[("pressure_pa = 0.72", "pressure_pa = 0.24")],
    );
    let e = totals_at_the_end(&text);
    let supplied =
        e.flow + e.equilibrium_kinetic_flux + e.equilibrium_compression_flux + e.viscous_flux;
    let share = e.collision_return / supplied;
    let without = e.complete_balance_error() - share;
    eprintln!(
        "channel: E_X/supplied {share:e}, complete balance {:e} (without E_X {without:e})",
        e.complete_balance_error()
    );
    assert!((5e-3..8e-3).contains(&share), "E_X share {share:e}");
    assert!(
        without < -5e-3,
        "without E_X the balance misses it: {without:e}"
    );
    assert!(e.complete_balance_error().abs() < 2e-4);
}

/// The complete balance past obstacles (issue 30; docs/science.md §5, "Which flux pairs
/// with E_V − E_X"): three fixed disks in a channel, scenarios/validation/energy_disks.toml
/// at ΔP = 0.095 Pa (Re ≈ 10) and half its resolution (50 cells high; the residual of the
/// continuum pairing does not fall with h, docs/validation.md). With the equilibrium's
/// transport ρ²|u|²u + c_s²(ρ − 1)²u booked against E_V − E_X, and the equilibrium's
/// energy stored, the balance from rest to 8 s closes within 1e-4 (measured −3.2e-5, from
/// the start; over 4–8 s +1e-6: what is left is O(u⁴), O(Δρ²) and the open columns'
/// non-equilibrium); with the continuum's ½ρ|u|²u + e_c u and E_k + e_c instead it misses
/// by the kinetic flux the collisions hand back (measured +0.83 ‰, the issue's goal 0.5 ‰).
#[test]
fn complete_balance_closes_past_disks_with_the_equilibrium_transport() {
    let text = validation_scenario(
        "energy_disks.toml",
        &[
            ("h_m = 4e-5", "h_m = 8e-5"),
            ("pressure_pa = 0.14", "pressure_pa = 0.095"),
        ],
    );
    let e = totals_at_the_end(&text);
    let sink =
        e.grains + (e.dissipation - e.collision_return) + e.kinetic_change + e.compression_change;
    let base = e.flow + e.external + e.removal + e.viscous_flux;
    let continuum = base + e.kinetic_flux + e.compression_flux;
    let continuum_error = (continuum - sink) / continuum;
    let kinetic_ratio = e.equilibrium_kinetic_flux / e.kinetic_flux;
    eprintln!(
        "disks: complete balance {:e}, with the continuum's fluxes {continuum_error:e}, \
         equilibrium/continuum kinetic flux {kinetic_ratio}",
        e.complete_balance_error()
    );
    assert!(e.complete_balance_error().abs() < 1e-4);
    assert!(continuum_error > 5e-4, "{continuum_error:e}");
    // The flow accelerates at nearly constant density around the disks: the equilibrium
    // carries about twice the continuum's kinetic flux (measured 1.9).
    assert!((1.6..2.2).contains(&kinetic_ratio), "{kinetic_ratio}");
}
