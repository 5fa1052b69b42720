//! The coupled grain–fluid method against published results: a disk settling under gravity
//! in a channel (Faxén's low-Reynolds-number drag), the fluid mass over a run with many
//! moving grains, no water path between touching grains, lubrication between approaching
//! grains.

use erosim::coupling::{Coupling, CouplingParams};
use erosim::dem::{ContactLaw, Dem, Grains, Wall};
use erosim::lbm::boundary::BoundaryScheme;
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

/// A closed box of `nx` × `ny` nodes (no-slip walls on the four sides, the top one sliding
/// at `lid` lattice units), TRT with relaxation time `tau`, fluid at rest.
fn closed_box_with(nx: usize, ny: usize, tau: f64, lid: f64) -> Solver<f64> {
    let mut sides = Sides::periodic();
    for side in Side::ALL {
        *sides.get_mut(side) = SideCondition::Wall { velocity: [0.0; 2] };
    }
    *sides.get_mut(Side::Top) = SideCondition::Wall {
        velocity: [lid, 0.0],
    };
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Trt {
            tau,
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

/// A closed box at τ = 1, no lid.
fn closed_box(nx: usize, ny: usize) -> Solver<f64> {
    closed_box_with(nx, ny, 1.0, 0.0)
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
    settling_disk(BoundaryScheme::Halfway);
}

/// The same with interpolated links (issue 19): the grain's circle, not its staircase, is
/// the wall. Same tolerances. Measured: Bouzidi +0.18 %, central −0.06 % (halfway
/// −0.98 %).
#[test]
fn settling_disk_with_interpolated_links() {
    settling_disk(BoundaryScheme::Bouzidi);
    settling_disk(BoundaryScheme::Cli);
    settling_disk(BoundaryScheme::Quadratic);
}

fn settling_disk(scheme: BoundaryScheme) {
    let u = units();
    let h = u.h;
    let (a_cells, l_over_a) = (6.0, 6.0);
    let a = a_cells * h;
    let nx = (2.0 * l_over_a * a_cells) as usize;
    let ny = (48.0 * a_cells) as usize;
    let mut fluid = closed_box(nx, ny);
    fluid.set_boundary_scheme(scheme);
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
    let mut coupling = Coupling::new(CouplingParams::new(u, [0.5 * h, 0.5 * h], 1.0, nx, ny));
    let u_expected = weight * k / (4.0 * std::f64::consts::PI * mu);
    let mut history = Vec::new();
    let steps = 40_000;
    for _ in 0..steps {
        let impulse = coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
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
        "{scheme:?}: settling disk: U = {mean:.4e} m/s, Faxén {u_expected:.4e} m/s, error {error:+.2e}, Re = {re:.3}, \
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
    let (worst, worst_excess, _) = many_moving_grains(BoundaryScheme::Halfway);
    assert!(
        worst_excess < 1e-9,
        "excess mass + ledger changes by {worst_excess:e}"
    );
    assert!(worst < 1e-4, "mean fluid density drifts by {worst:e}");
}

/// The same with interpolated links (issue 19, item 2: with interpolated links the
/// covering and refilling must not let the mass drift away). Their rules do not conserve
/// mass link by link (they weigh populations of different nodes), so the ledger no longer
/// closes to round-off: the fluid loses mass, mostly over the first 1000 steps, while the
/// vortex and the grains start (measured, mean density: Bouzidi −3.8e-4 by step 100, −6.4e-4 by step 1000,
/// −6.8e-4 at 4000; central −6.7e-4; quadratic −9.4e-4 at worst), then hardly moves:
/// bounded by 1.5e-3 overall and 1e-4 over steps 1000–4000 (measured 3.7e-5, 2.2e-5,
/// 1.1e-5), so no steady leak of the kind the refill ledger cured for halfway links.
#[test]
fn fluid_mass_stays_bounded_with_many_moving_grains_and_interpolated_links() {
    for scheme in [
        BoundaryScheme::Bouzidi,
        BoundaryScheme::Cli,
        BoundaryScheme::Quadratic,
    ] {
        let (worst, _, late) = many_moving_grains(scheme);
        assert!(
            worst < 1.5e-3,
            "{scheme:?}: mean fluid density drifts by {worst:e}"
        );
        assert!(
            late < 1e-4,
            "{scheme:?}: mean fluid density moves by {late:e} over steps 1000–4000"
        );
    }
}

/// The run of [`fluid_mass_stays_bounded_with_many_moving_grains`] with `scheme`: the
/// worst drift of the mean fluid density, of the fluid's excess mass plus the refill
/// ledger, and the change of the mean density over the last 3000 of the 4000 steps.
fn many_moving_grains(scheme: BoundaryScheme) -> (f64, f64, f64) {
    use rand::{Rng, SeedableRng};
    let u = units();
    let h = u.h;
    let n = 160usize;
    let mut fluid = closed_box_with(n, n, 0.55, 0.05);
    fluid.set_boundary_scheme(scheme);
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
    let mut coupling = Coupling::new(CouplingParams::new(u, [0.5 * h, 0.5 * h], 0.8, n, n));
    let mean_density = |f: &Solver<f64>| f.total_mass() / f.fluid_nodes() as f64;
    let excess = |f: &Solver<f64>| f.total_mass() - f.fluid_nodes() as f64 + f.refill_debt();
    coupling
        .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
        .unwrap();
    let (rho0, excess0) = (mean_density(&fluid), excess(&fluid));
    let (mut worst, mut worst_excess): (f64, f64) = (0.0, 0.0);
    let mut at_1000 = f64::NAN;
    let start = dem.grains.pos.clone();
    for step in 0..4000 {
        let impulse = coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
        fluid.step();
        coupling.transfer_forces(&fluid, &mut dem, &impulse);
        dem.run(substeps);
        if step % 100 == 99 {
            let drift = (mean_density(&fluid) / rho0 - 1.0).abs();
            assert!(drift.is_finite(), "mean density not finite at step {step}");
            worst = worst.max(drift);
            worst_excess = worst_excess.max((excess(&fluid) - excess0).abs());
            if step == 999 {
                at_1000 = mean_density(&fluid) / rho0 - 1.0;
            }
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
    let late = (mean_density(&fluid) / rho0 - 1.0 - at_1000).abs();
    eprintln!(
        "many moving grains, {scheme:?}: mean fluid density drift ≤ {worst:.2e} ({late:.1e} \
         over steps 1000–4000), excess mass + ledger conserved to {worst_excess:.1e}; \
         farthest grain moved {:.1} h ({substeps} DEM substeps)",
        travelled / h
    );
    assert!(travelled > 5.0 * h, "the grains are stirred");
    (worst, worst_excess, late)
}

/// Nodes reachable from `start` through fluid nodes along D2Q9 links (the paths water can
/// take), on an `nx` × `ny` map without periodic wrap.
fn reachable(solid: &[u32], nx: usize, ny: usize, start: (usize, usize)) -> Vec<bool> {
    let mut seen = vec![false; nx * ny];
    let mut stack = vec![start];
    seen[start.1 * nx + start.0] = true;
    while let Some((x, y)) = stack.pop() {
        for c in erosim::lbm::lattice::C.iter().skip(1) {
            let (a, b) = (x as isize + c[0] as isize, y as isize + c[1] as isize);
            if a < 0 || b < 0 || a >= nx as isize || b >= ny as isize {
                continue;
            }
            let j = b as usize * nx + a as usize;
            if !seen[j] && solid[j] == FLUID {
                seen[j] = true;
                stack.push((a as usize, b as usize));
            }
        }
    }
    seen
}

/// Does water get out of a ring of 12 touching grains (r = 6 h, r_h = `ratio` r) centred at
/// (40 + dx, 40 + dy) h and turned by `turn`? Flood fill from the centre through D2Q9 links.
fn ring_leaks(ratio: f64, bridges: bool, dx: f64, dy: f64, turn: f64) -> bool {
    let u = units();
    let h = u.h;
    let n = 80usize;
    let (k, r) = (12usize, 6.0 * h);
    // Neighbours overlap by 1e-9 r, so that the DEM sees them in contact.
    let ring = r * (1.0 - 1e-9) / (std::f64::consts::PI / k as f64).sin();
    let c = [(40.0 + dx) * h, (40.0 + dy) * h];
    let mut g = Grains::new();
    for i in 0..k {
        let a = turn + std::f64::consts::TAU * i as f64 / k as f64;
        g.push(
            [c[0] + ring * a.cos(), c[1] + ring * a.sin()],
            r,
            2600.0,
            true,
        );
    }
    let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
    dem.step(); // finds the pairs (the grains are fixed)
    let mut fluid = closed_box(n, n);
    let mut coupling = Coupling::new(CouplingParams::new(u, [0.0, 0.0], ratio, n, n));
    let pairs = if bridges { dem.pairs().ends() } else { &[] };
    coupling.map_grains(&mut fluid, &dem.grains, pairs).unwrap();
    let start = ((c[0] / h).round() as usize, (c[1] / h).round() as usize);
    let seen = reachable(fluid.solid_map(), n, n, start);
    seen[0] // the box corner, outside the ring
}

/// Two grains in contact with r_h = r close the pore between them (the paper's remark that
/// 2D touching disks leave no path for water): over 5 × 5 sub-node offsets and 6 turns of a
/// ring of 12 touching grains (contacts at every angle and alignment to the lattice), no
/// water path leads out of the ring. Without the contact bridges some configuration leaks
/// (a node exactly at distance r from both centres belongs to neither disk), and with
/// r_h = 0.7 r the pores are open (at 6 h per radius, 0.9 r still closes them).
#[test]
fn touching_grains_leave_no_path_for_water() {
    let mut leaks_without_bridges = 0;
    let mut cases = 0;
    for i in 0..5 {
        for j in 0..5 {
            for t in 0..6 {
                let (dx, dy, turn) = (0.2 * i as f64, 0.2 * j as f64, 0.1 * t as f64);
                assert!(
                    !ring_leaks(1.0, true, dx, dy, turn),
                    "water leaks out of the ring at offset ({dx}, {dy}), turn {turn}"
                );
                leaks_without_bridges += ring_leaks(1.0, false, dx, dy, turn) as usize;
                cases += 1;
            }
        }
    }
    eprintln!("ring of touching grains: {leaks_without_bridges} of {cases} configurations leak without bridges, none with");
    assert!(
        leaks_without_bridges > 0,
        "the test sees leaks when there are some"
    );
    assert!(
        ring_leaks(0.7, true, 0.0, 0.0, 0.0),
        "r_h = 0.7 r opens the pores"
    );
}

/// Lubrication, qualitatively (as the issue asks): a grain driven at constant velocity
/// U = 0.002 (lattice units, Re = 0.1) towards a fixed one (both r = 8 h) in a closed box.
/// The resistance must rise as the gap δ closes, each band of gaps above the last; theory for
/// two cylinders gives F ∝ μU (r/δ)^{3/2} once δ ≪ r (e.g. Jeffrey & Onishi 1981), which a
/// lattice with δ of a few h only starts to follow: we require F(δ ≈ 1 h) > 3 F(δ ≈ 14 h)
/// and print the apparent exponent between δ ≈ 4 h and 1 h (measured: ratio 11.9, exponent
/// 1.25 against the asymptotic 1.5).
#[test]
fn resistance_rises_as_two_grains_approach() {
    let u = units();
    let h = u.h;
    let (nx, ny) = (160usize, 100usize);
    let r = 8.0 * h;
    let speed = 0.002 * h / u.dt;
    let mut g = Grains::new();
    g.push([60.0 * h, 50.0 * h], r, 2600.0, true);
    g.push([100.0 * h, 50.0 * h], r, 2600.0, true);
    g.vel[1] = [-speed, 0.0];
    let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
    dem.dt = u.dt;
    let mut fluid = closed_box(nx, ny);
    let mut coupling = Coupling::new(CouplingParams::new(u, [0.5 * h, 0.5 * h], 1.0, nx, ny));
    let mut samples: Vec<(f64, f64)> = Vec::new();
    loop {
        let gap = (dem.grains.pos[1][0] - dem.grains.pos[0][0] - 2.0 * r) / h;
        if gap < 0.5 {
            break;
        }
        let impulse = coupling
            .map_grains(&mut fluid, &dem.grains, dem.pairs().ends())
            .unwrap();
        fluid.step();
        coupling.transfer_forces(&fluid, &mut dem, &impulse);
        // Resistance: the force opposing the motion (+x on the grain moving to −x).
        samples.push((gap, dem.grains.ext_force[1][0]));
        dem.step();
    }
    let band = |lo: f64, hi: f64| {
        let v: Vec<f64> = samples
            .iter()
            .filter(|s| s.0 >= lo && s.0 < hi)
            .map(|s| s.1)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let bands = [(12.0, 16.0), (6.0, 8.0), (3.5, 4.5), (1.8, 2.2), (0.8, 1.2)];
    let forces: Vec<f64> = bands.iter().map(|&(lo, hi)| band(lo, hi)).collect();
    let exponent = (forces[4] / forces[2]).ln() / 4f64.ln();
    eprintln!(
        "approaching grains: resistance per band of gaps {bands:?} h: {forces:?} N/m; \
         F(1 h)/F(14 h) = {:.1}, apparent exponent between 4 h and 1 h: {exponent:.2}",
        forces[4] / forces[0]
    );
    for k in 1..forces.len() {
        assert!(
            forces[k] > forces[k - 1],
            "resistance rises as the gap closes: {forces:?}"
        );
    }
    assert!(forces[4] > 3.0 * forces[0], "lubrication: {forces:?}");
}

/// The scenario's fixed disks join a coupled run as fixed grains (one machinery, issue 4):
/// a free grain falling under gravity onto a fixed disk comes to rest on it instead of
/// passing through, the fluid sees the disk at its full radius while the free grain is
/// seen at r_h = 0.5 r, and the disk's hydrodynamic force is the `fx_disk0`/`fy_disk0`
/// column's (the disk is owner 0).
#[test]
fn fixed_disks_are_fixed_grains_of_the_coupled_run() {
    use erosim::scenario::{resolve, Scenario};
    use erosim::simulation::Simulation;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("one.csv"),
        "id,x_m,y_m,r_m\n0,0.0010,0.0006,0.0002\n",
    )
    .unwrap();
    let text = r#"
name = "grain on a fixed disk"
[domain]
length_m = 0.004
height_m = 0.004
[resolution]
h_m = 5e-5
[numerics]
tau = 0.8
[boundaries]
left = { type = "wall" }
right = { type = "wall" }
bottom = { type = "wall" }
top = { type = "wall" }
[[obstacles.disks]]
x_m = 0.002
y_m = 0.0015
radius_m = 0.0004
[grains]
density_kg_m3 = 2600.0
gravity_m_s2 = [0.0, -2.0]
restitution = 0.3
hydrodynamic_radius_ratio = 0.5
assembly = { x_m = 0.001, y_m = 0.0016, width_m = 0.002, height_m = 0.0012, csv = "one.csv" }
[run]
steps = 1
"#;
    let sc = Scenario::from_toml_str(text, "test").unwrap();
    let r = resolve(&sc, dir.path(), Some(1)).unwrap();
    let h = r.units.h;
    let mut sim = Simulation::<f64>::new(r).unwrap();
    {
        let g = &sim.grains.as_ref().unwrap().grains;
        assert_eq!(g.len(), 2);
        assert!(g.fixed[0] && !g.fixed[1], "the disk is grain 0, fixed");
    }
    for _ in 0..30 {
        sim.advance(200).unwrap();
    }
    let g = &sim.grains.as_ref().unwrap().grains;
    let gap =
        (g.pos[1][0] - g.pos[0][0]).hypot(g.pos[1][1] - g.pos[0][1]) - g.radius[0] - g.radius[1];
    eprintln!(
        "grain on a fixed disk: gap {:.3e} m ({:.3} h), grain at ({:.3e}, {:.3e}) m, speed {:.2e} m/s",
        gap,
        gap / h,
        g.pos[1][0],
        g.pos[1][1],
        g.vel[1][0].hypot(g.vel[1][1])
    );
    assert!(
        gap > -0.01 * g.radius[1] && gap < 0.05 * g.radius[1],
        "rests on the disk"
    );
    // Owner 0 covers the disk's full radius; owner 1 the grain's half radius.
    let map = sim.fluid.solid_map();
    let count = |owner: u32| map.iter().filter(|&&o| o == owner).count() as f64;
    let area = |r: f64| std::f64::consts::PI * (r / h).powi(2);
    assert!(
        (count(0) / area(g.radius[0]) - 1.0).abs() < 0.05,
        "disk at full radius"
    );
    assert!(
        (count(1) / area(0.5 * g.radius[1]) - 1.0).abs() < 0.15,
        "grain at r_h"
    );
    // The disk's force column is owner 0's force.
    let f = sim.fluid.obstacle_force(0);
    let fields = sim.fluid.fields();
    let row = erosim::run::series::sample(&sim, &fields);
    let header = erosim::run::series::header(1, 0, true, false);
    let col = |name: &str| header.iter().position(|c| c == name).unwrap();
    assert_eq!(
        row[col("fx_disk0_n_m")],
        sim.resolved.units.force_to_si(f[0])
    );
}
