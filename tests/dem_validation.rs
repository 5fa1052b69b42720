//! Validation of the discrete elements against analytic results (SI units, per metre of
//! depth). Each test names its reference and justifies its tolerance.

use erosim::dem::{ContactLaw, Dem, Grains, Wall};

const R: f64 = 2.36e-4; // paper's mean radius, m
const RHO: f64 = 2600.0; // kg/m³

fn law(tan_phi: f64, restitution: f64) -> ContactLaw {
    ContactLaw {
        kn_per_d: 150e6,
        ks_over_kn: 0.4,
        tan_friction: tan_phi,
        cohesion_n_per_d: 0.0,
        cohesion_s_per_d: 0.0,
        damping_ratio: ContactLaw::damping_ratio_for_restitution(restitution),
        bond_rolling_ratio: 0.0,
        bond_rolling_strength: None,
        bond_rolling_eta: None,
        wall_cohesion_per_d: None,
    }
}

/// Outcome of one impact: velocities after, and the contact duration found by linear
/// interpolation of the overlap's zero crossings (error O(Δt²)).
struct Impact {
    vel: Vec<[f64; 2]>,
    omega: Vec<f64>,
    duration: f64,
}

fn impact(mut dem: Dem, overlap: impl Fn(&Dem) -> f64) -> Impact {
    let (mut t_start, mut t_end) = (None, None);
    let mut prev = overlap(&dem);
    for _ in 0..200_000 {
        dem.step();
        let now = overlap(&dem);
        if prev <= 0.0 && now > 0.0 && t_start.is_none() {
            t_start = Some(dem.time - dem.dt * now / (now - prev));
        }
        if prev > 0.0 && now <= 0.0 && t_start.is_some() {
            t_end = Some(dem.time - dem.dt * now / (now - prev));
            break;
        }
        prev = now;
    }
    // A few more steps so the dashpot no longer acts.
    dem.run(5);
    Impact {
        vel: dem.grains.vel.clone(),
        omega: dem.grains.omega.clone(),
        duration: t_end.expect("the grains separate") - t_start.expect("the grains touch"),
    }
}

fn two_disks(restitution: f64, dt_fraction: f64) -> Dem {
    let mut g = Grains::new();
    g.push([0.0, 0.0], R, RHO, false);
    g.push([2.0 * R + 1e-6, 0.0], R, RHO, false);
    g.vel[0] = [0.01, 0.0];
    g.vel[1] = [-0.01, 0.0];
    let mut dem = Dem::new(g, vec![], law(0.0, restitution));
    dem.dt = dt_fraction * dem.critical_time_step();
    dem
}

/// Normal impact of two equal disks, linear spring (no damping): the contact lasts half a
/// period, T = π √(m*/k_n) with m* = m/2, and the rebound is elastic. Velocity Verlet's
/// period error is (ωΔt)²/24 ≈ 2e-4 at Δt = 0.05 Δt_c, so 1e-3. The rebound loses energy
/// only at the two kinks of the force (touch and release), an O(Δt²) error: below 1e-3 at
/// 0.05 Δt_c and falling ≥ 3.5× when Δt halves.
#[test]
fn normal_impact_duration_and_elastic_rebound() {
    let rebound = |fraction: f64| {
        let out = impact(two_disks(1.0, fraction), |d| {
            2.0 * R - (d.grains.pos[1][0] - d.grains.pos[0][0])
        });
        (out.vel[1][0] - out.vel[0][0]) / 0.02
    };
    let (e1, e2) = (rebound(0.05), rebound(0.025));
    eprintln!(
        "elastic rebound: 1 − e = {:e} at 0.05 Δt_c, {:e} at 0.025 Δt_c",
        1.0 - e1,
        1.0 - e2
    );
    assert!((1.0 - e1).abs() < 1e-3);
    assert!(
        (1.0 - e1).abs() / (1.0 - e2).abs() >= 3.5,
        "second order in Δt"
    );
    let dem = two_disks(1.0, 0.05);
    let m = dem.grains.mass[0];
    let kn = 150e6 * 2.0 * R;
    let expected = std::f64::consts::PI * (0.5 * m / kn).sqrt();
    let out = impact(dem, |d| 2.0 * R - (d.grains.pos[1][0] - d.grains.pos[0][0]));
    eprintln!(
        "contact duration {:e} s, expected {expected:e} s",
        out.duration
    );
    assert!((out.duration / expected - 1.0).abs() < 1e-3);
}

/// Normal impact with a dashpot set from the restitution coefficient: the linear
/// spring–dashpot gives e = exp(−ζπ/√(1−ζ²)) exactly (e.g. Schwager & Pöschel 2007), so the
/// measured rebound must return the e we set. The half-step velocities in the dashpot give
/// an O(Δt) error: 2e-3 at Δt = 0.02 Δt_c.
#[test]
fn normal_impact_restitution_matches_dashpot_formula() {
    for e_set in [0.9, 0.5, 0.2] {
        let out = impact(two_disks(e_set, 0.02), |d| {
            2.0 * R - (d.grains.pos[1][0] - d.grains.pos[0][0])
        });
        let e = (out.vel[1][0] - out.vel[0][0]) / 0.02;
        eprintln!("restitution set {e_set}, measured {e}");
        assert!((e - e_set).abs() < 2e-3, "e set {e_set}, measured {e}");
    }
}

/// A disk falling on a wall: same laws with m* = m and k_n = (k_n/d)·d.
#[test]
fn disk_on_wall_impact() {
    for e_set in [1.0, 0.6] {
        let mut g = Grains::new();
        g.push([0.0, R + 1e-7], R, RHO, false);
        g.vel[0] = [0.0, -0.02];
        let mut dem = Dem::new(g, vec![Wall::new([0.0, 0.0], [0.0, 1.0])], law(0.0, e_set));
        dem.dt = 0.02 * dem.critical_time_step();
        let m = dem.grains.mass[0];
        let kn = 150e6 * 2.0 * R;
        let out = impact(dem, |d| R - d.grains.pos[0][1]);
        let e = out.vel[0][1] / 0.02;
        assert!((e - e_set).abs() < 2e-3, "e set {e_set}, measured {e}");
        if e_set == 1.0 {
            let expected = std::f64::consts::PI * (m / kn).sqrt();
            assert!(
                (out.duration / expected - 1.0).abs() < 1e-3,
                "duration {} vs {expected}",
                out.duration
            );
        }
    }
}

/// Oblique impact of a solid disk (I = ½ m r²) on a wall with Coulomb friction μ and normal
/// restitution e, no initial spin. Rigid-body impact theory (e.g. Brach 1991; Walton 1993):
/// the tangential impulse J_t changes the contact-point slip by 3 J_t/m (1/m + r²/I), so the
/// disk slides throughout the impact when v_t ≥ 3 μ (1 + e) v_n, and then
///   v_t' = v_t − μ (1 + e) v_n,   ω' r = −2 μ (1 + e) v_n   (exact),
/// while below that ratio the slip stops during the impact ("rolling" regime) and the
/// tangential loss is smaller than the sliding formula. Tolerance 1 % (discretisation of
/// the contact, 1/100 of its duration per step).
#[test]
fn oblique_impact_sliding_and_rolling_regimes() {
    let (mu, e) = (0.3, 0.8);
    let vn = 0.02;
    let threshold = 3.0 * mu * (1.0 + e);
    for ratio in [
        0.3 * threshold,
        0.5 * threshold,
        1.5 * threshold,
        3.0 * threshold,
    ] {
        let vt = ratio * vn;
        let mut g = Grains::new();
        g.push([0.0, R + 1e-7], R, RHO, false);
        g.vel[0] = [vt, -vn];
        let mut dem = Dem::new(g, vec![Wall::new([0.0, 0.0], [0.0, 1.0])], law(mu, e));
        dem.dt = 0.02 * dem.critical_time_step();
        let out = impact(dem, |d| R - d.grains.pos[0][1]);
        let sliding_vt = vt - mu * (1.0 + e) * vn;
        let sliding_spin = -2.0 * mu * (1.0 + e) * vn / R;
        let measured_vt = out.vel[0][0];
        eprintln!("v_t/v_n = {ratio:.3} (threshold {threshold:.3}): v_t' = {measured_vt:e}, sliding formula {sliding_vt:e}");
        assert!(
            (out.vel[0][1] / vn - e).abs() < 1e-2,
            "normal restitution {}",
            out.vel[0][1] / vn
        );
        if ratio > threshold {
            assert!(
                (measured_vt - sliding_vt).abs() < 1e-2 * vt,
                "sliding regime: v_t' = {measured_vt}, expected {sliding_vt}"
            );
            assert!(
                (out.omega[0] - sliding_spin).abs() < 1e-2 * sliding_spin.abs(),
                "sliding regime: ω' = {}, expected {sliding_spin}",
                out.omega[0]
            );
        } else {
            let slip = measured_vt + out.omega[0] * R;
            eprintln!(
                "  rolling regime: contact-point slip after impact {slip:e} (before: {vt:e})"
            );
            assert!(
                measured_vt > sliding_vt + 0.02 * vt,
                "rolling regime loses less than sliding: {measured_vt} vs {sliding_vt}"
            );
            assert!(measured_vt.abs() < vt, "friction never speeds the disk up");
        }
    }
}

/// A critically damped (ζ = 1, no overshoot) bonded pair loaded by opposite external forces
/// ±F along the line of centres, run until static.
fn pulled_pair(force_over_cn: f64, steps: u64) -> (Dem, f64) {
    let mut g = Grains::new();
    g.push([0.0, 0.0], R, RHO, false);
    g.push([2.0 * R + 3e-8, 0.0], R, RHO, false);
    let mut l = law(20f64.to_radians().tan(), 1.0);
    l.cohesion_n_per_d = 1.27;
    l.cohesion_s_per_d = 1.27;
    l.damping_ratio = 1.0;
    let mut dem = Dem::new(g, vec![], l);
    assert_eq!(dem.bond_all(1e-7), 1);
    let cn = 1.27 * 2.0 * R;
    let f = force_over_cn * cn;
    dem.grains.ext_force[0] = [-f, 0.0];
    dem.grains.ext_force[1] = [f, 0.0];
    dem.run(steps);
    (dem, cn)
}

/// Bonded pair pulled apart (docs/science.md §2): it holds at F = C_n (1 − 1e-9) and breaks just
/// above, C_n (1 + 1e-9). The pair is critically damped so the static load is reached
/// without overshoot; 60 000 steps bring it to the load up to rounding (k_n times the
/// rounding of a position difference, ~1e-11 of C_n; 1e-10 allowed).
#[test]
fn bonded_pair_holds_below_tensile_strength_and_breaks_above() {
    let (dem, cn) = pulled_pair(1.0 - 1e-9, 60_000);
    let c = dem.contact_counts();
    assert_eq!((c.contacts, c.bonded), (1, 1), "holds just below C_n");
    let normal_force = dem.pairs().state(0).normal_force;
    assert!(
        (normal_force + cn * (1.0 - 1e-9)).abs() < 1e-10 * cn,
        "static tension {normal_force} vs −C_n(1 − 1e-9)"
    );
    let (dem, _) = pulled_pair(1.0 + 1e-9, 60_000);
    assert_eq!(dem.contact_counts().contacts, 0, "breaks just above C_n");
    assert_eq!(dem.broken_bonds, 1);
}

/// A broken pair pushed back together makes a frictional contact: pulled again, it offers
/// no tension and separates at once.
#[test]
fn broken_pair_recontacts_frictionally() {
    let (mut dem, cn) = pulled_pair(1.0 + 1e-9, 0);
    while dem.broken_bonds == 0 {
        dem.run(100);
        assert!(dem.steps < 200_000, "the bond should break");
    }
    for g in dem.grains.vel.iter_mut() {
        *g = [0.0; 2];
    }
    dem.grains.ext_force[0] = [0.01 * cn, 0.0];
    dem.grains.ext_force[1] = [-0.01 * cn, 0.0];
    while dem.contact_counts().contacts == 0 {
        dem.run(100);
        assert!(dem.steps < 2_000_000, "the grains should meet again");
    }
    dem.run(60_000);
    let c = dem.contact_counts();
    assert_eq!(
        (c.contacts, c.frictional),
        (1, 1),
        "back in contact, frictional"
    );
    assert!(dem.pairs().state(0).cn == 0.0 && dem.pairs().state(0).normal_force > 0.0);
    dem.grains.ext_force[0] = [-1e-3 * cn, 0.0];
    dem.grains.ext_force[1] = [1e-3 * cn, 0.0];
    dem.run(60_000);
    assert_eq!(
        dem.contact_counts().contacts,
        0,
        "a frictional contact carries no tension"
    );
}

/// A grain bonded to a wall, pressed with F_n and sheared with F_t (with the torque r F_t
/// that keeps it from rolling): holds while F_t ≤ C_s + F_n tan φ, breaks above; pulled off
/// the wall, holds at C_n (1 − 1e-9), breaks at C_n (1 + 1e-9).
#[test]
fn grain_wall_bond_thresholds() {
    let tan_phi = 20f64.to_radians().tan();
    let cohesion = 1.27 * 2.0 * R;
    let run = |fn_over_cn: f64, ft_over_limit: f64| {
        let mut g = Grains::new();
        g.push([0.0, R + 2e-8], R, RHO, false);
        let mut l = law(tan_phi, 1.0);
        l.cohesion_n_per_d = 1.27;
        l.cohesion_s_per_d = 1.27;
        l.damping_ratio = 1.0;
        let mut dem = Dem::new(g, vec![Wall::new([0.0, 0.0], [0.0, 1.0])], l);
        assert_eq!(dem.bond_all(1e-7), 1);
        let normal_force = fn_over_cn * cohesion;
        let limit = cohesion + normal_force.max(0.0) * tan_phi;
        let ft = ft_over_limit * limit;
        dem.grains.ext_force[0] = [ft, -normal_force];
        dem.grains.ext_torque[0] = R * ft;
        dem.run(100_000);
        dem.contact_counts()
    };
    assert_eq!(
        run(0.5, 1.0 - 1e-9).bonded,
        1,
        "sheared just below the limit"
    );
    let c = run(0.5, 1.0 + 1e-9);
    assert_eq!(
        (c.bonded, c.frictional),
        (0, 1),
        "sheared just above: broken, sliding"
    );
    assert_eq!(run(-(1.0 - 1e-9), 0.0).bonded, 1, "pulled just below C_n");
    assert_eq!(run(-(1.0 + 1e-9), 0.0).contacts, 0, "pulled just above C_n");
}

/// A dense, compressed hexagonal box of grains (every contact closed, 1e-3 d overlap),
/// random velocities, no damping, no friction, no cohesion.
fn compressed_box(nx: usize, ny: usize, fraction: f64, seed: u64) -> Dem {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut g = Grains::new();
    let a = 2.0 * R * (1.0 - 1e-3);
    for j in 0..ny {
        for i in 0..nx {
            let x = R + (i as f64 + 0.5 * (j % 2) as f64) * a;
            let y = R + j as f64 * a * 3f64.sqrt() / 2.0;
            let id = g.push([x, y], R, RHO, false);
            g.vel[id as usize] = [rng.random_range(-1e-5..1e-5), rng.random_range(-1e-5..1e-5)];
        }
    }
    let w = 2.0 * R + (nx as f64 - 0.5) * a - 1e-3 * R;
    let h = 2.0 * R + (ny - 1) as f64 * a * 3f64.sqrt() / 2.0 - 1e-3 * R;
    let walls = vec![
        Wall::new([1e-3 * R, 0.0], [1.0, 0.0]),
        Wall::new([w, 0.0], [-1.0, 0.0]),
        Wall::new([0.0, 1e-3 * R], [0.0, 1.0]),
        Wall::new([0.0, h], [0.0, -1.0]),
    ];
    let mut dem = Dem::new(g, walls, law(0.0, 1.0));
    dem.dt = fraction * dem.critical_time_step();
    dem
}

/// Energy of a dense box without dissipation (docs/science.md §2 contact law, frictionless):
/// velocity Verlet is symplectic, so the energy error stays bounded, an oscillation of
/// order (ω Δt)² with no drift. Over 1e5 steps at the default Δt = 0.1 Δt_c the measured
/// bound is 1.6e-4 of the total energy (1e-6 would need Δt ≈ 0.008 Δt_c); the test checks
/// the bound (5e-4), second order (≥ 3× smaller at half the step; measured 3.8×) and no
/// drift (the second half of the run no worse than 1.5× the first).
#[test]
fn dense_box_energy_error_is_bounded_and_second_order() {
    let measure = |fraction: f64, steps: u64| {
        let mut dem = compressed_box(24, 24, fraction, 3);
        dem.run(1);
        let e0 = dem.total_energy();
        let contacts0 = dem.contact_counts().contacts;
        let (mut first, mut second) = (0.0f64, 0.0f64);
        let chunk = steps / 200;
        for k in 0..200 {
            dem.run(chunk);
            let err = (dem.total_energy() - e0).abs() / e0;
            if k < 100 {
                first = first.max(err)
            } else {
                second = second.max(err)
            }
        }
        eprintln!(
            "contacts: {contacts0} at the start, {} at the end",
            dem.contact_counts().contacts
        );
        assert!(contacts0 > 1500);
        (first, second)
    };
    let (a1, a2) = measure(0.1, 100_000);
    let (b1, b2) = measure(0.05, 100_000);
    eprintln!("dense box energy error: Δt = 0.1 Δt_c: {a1:e} / {a2:e} (first/second half); 0.05 Δt_c: {b1:e} / {b2:e}");
    assert!(a1.max(a2) < 5e-4);
    assert!(a1.max(a2) / b1.max(b2) >= 3.0, "second order in Δt");
    assert!(a2 < 1.5 * a1 && b2 < 1.5 * b1, "no drift");
}

/// The same seed gives bit-identical trajectories and dissipation with 1, 2 and 3 threads
/// (the contact passes run in chunks of pairs in parallel, the passes over grains in
/// chunks of at least 1024 grains: 2 here with 2 or 3 threads; each grain's forces are
/// summed in pair-key order, the works over all pairs in key order).
#[test]
fn dem_is_deterministic_across_thread_counts() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut dem = compressed_box(40, 40, 0.1, 9);
            for v in dem.grains.vel.iter_mut() {
                v[0] *= 1e3;
            }
            dem.law.tan_friction = 0.3;
            dem.run(2000);
            (
                dem.grains.pos.clone(),
                dem.grains.omega.clone(),
                dem.pairs().len(),
                dem.grains.len(),
                [dem.dissipation.friction, dem.dissipation.viscous],
            )
        })
    };
    let (a, b, c) = (run(1), run(2), run(3));
    assert!(a.2 > 2048 && a.3 > 1024);
    assert!(a.4[0] > 0.0, "friction works are summed");
    assert_eq!(a, b);
    assert_eq!(a, c);
}

/// Contact history survives neighbour-list rebuilds: a bonded, sheared pair translating
/// together over many skins keeps its bond, its reference overlap and its tangential
/// spring force.
#[test]
fn contact_history_survives_rebuilds() {
    let mut g = Grains::new();
    g.push([0.0, 0.0], R, RHO, false);
    g.push([2.0 * R - 1e-8, 0.0], R, RHO, false);
    let mut l = law(0.5, 1.0);
    l.cohesion_n_per_d = 1.27;
    l.cohesion_s_per_d = 1.27;
    let mut dem = Dem::new(g, vec![], l);
    dem.bond_all(1e-9);
    let before = dem.pairs().state(0);
    assert!(before.bonded);
    for v in dem.grains.vel.iter_mut() {
        *v = [0.05, 0.02];
    }
    let travel = 0.05f64.hypot(0.02) * dem.dt * 20_000.0;
    dem.run(20_000);
    assert!(
        travel > 20.0 * dem.skin,
        "the pair travelled {travel:e} m, skin {:e} m",
        dem.skin
    );
    let after = dem.pairs().state(0);
    assert!(after.bonded && after.active);
    assert_eq!(after.overlap0, before.overlap0);
    assert!(
        (after.normal_force - before.normal_force).abs() < 1e-9 * before.cn,
        "rigid translation leaves the bond unloaded"
    );
}

/// Removing a grain (an eroded grain leaving) takes its contacts with it and keeps the
/// other grains' ids and contacts.
#[test]
fn removing_a_grain_removes_its_contacts() {
    let mut g = Grains::new();
    for k in 0..3 {
        g.push([k as f64 * (2.0 * R - 1e-8), 0.0], R, RHO, false);
    }
    let mut dem = Dem::new(g, vec![], law(0.3, 1.0));
    dem.bond_all(1e-9);
    assert_eq!(dem.contact_counts().contacts, 2);
    assert!(dem.remove_grain(0));
    dem.step();
    assert_eq!(dem.contact_counts().contacts, 1);
    assert_eq!(dem.grains.len(), 2);
    let (i1, i2) = (dem.grains.index(1).unwrap(), dem.grains.index(2).unwrap());
    assert!((dem.grains.pos[i2][0] - dem.grains.pos[i1][0] - (2.0 * R - 1e-8)).abs() < 1e-12);
    assert!(!dem.remove_grain(0), "a removed id stays removed");
}

/// A moving wall (speed U) drags a grain resting on it by sliding friction: under gravity g
/// the grain (at rest, pressed with F_n = m g) accelerates at μ g while it slides; friction
/// also spins it (ω r grows twice as fast as v for a solid disk), so the contact point
/// moves at 3 v and sliding stops at v = U/3, after which it rolls with the wall (rigid-body
/// result). The static overlap m g/k_n is set at the start so the normal force is steady.
/// Tolerances: 1 % on the sliding acceleration (the stick phase before sliding lasts a few
/// µs of the 0.4 ms window), 2 % on the rolling speed averaged over ~10 periods of the
/// stuck tangential spring's oscillation.
#[test]
fn moving_wall_drags_a_grain_by_sliding_friction() {
    let mu = 0.4;
    let g_acc = 9.81;
    let mut grains = Grains::new();
    grains.push([0.0, 0.0], R, RHO, false);
    let m = grains.mass[0];
    let kn = 150e6 * 2.0 * R;
    grains.pos[0][1] = R - m * g_acc / kn;
    let mut wall = Wall::new([0.0, 0.0], [0.0, 1.0]);
    wall.velocity = [0.01, 0.0];
    let mut dem = Dem::new(grains, vec![wall], law(mu, 1.0));
    let wall = dem.walls[0];
    dem.gravity = [0.0, -g_acc];
    let t_slide = wall.velocity[0] / 3.0 / (mu * g_acc);
    while dem.time < 0.5 * t_slide {
        dem.step();
    }
    let a = dem.grains.vel[0][0] / dem.time;
    eprintln!("dragged grain: a = {a:e} m/s², μ g = {:e}", mu * g_acc);
    assert!(
        (a / (mu * g_acc) - 1.0).abs() < 1e-2,
        "acceleration {a} vs μg {}",
        mu * g_acc
    );
    assert!(dem.dissipation.friction > 0.0);
    while dem.time < 2.0 * t_slide {
        dem.step();
    }
    // Average over several periods of the stuck tangential spring's oscillation.
    let (mut sum, mut count) = (0.0, 0);
    while dem.time < 8.0 * t_slide {
        dem.step();
        sum += dem.grains.vel[0][0];
        count += 1;
    }
    let v = sum / count as f64;
    eprintln!("rolling speed {v:e}, U/3 = {:e}", wall.velocity[0] / 3.0);
    assert!(
        (v / (wall.velocity[0] / 3.0) - 1.0).abs() < 2e-2,
        "rolling speed {v}"
    );
}

/// Broken bonds are counted by kind: grain A bonded to a wall (y = 0) and grain B bonded
/// on top of A. A pull on A away from the wall at 2 C_n breaks the grain–wall bond only
/// (A pushes B: the A–B bond is compressed); a sideways pull on B at 2 C_s then breaks the
/// grain–grain bond. `broken_wall_bonds` and `wall_bonded` follow each break, and each
/// break is reported once (`Dem::take_bond_breaks`) with its kind, grains and contact point
/// (on the wall below A; between A and B, equal radii: midway).
#[test]
fn broken_bonds_are_counted_by_kind() {
    let mut g = Grains::new();
    g.push([0.0, R + 1e-8], R, RHO, false);
    g.push([0.0, 3.0 * R + 3e-8], R, RHO, false);
    let mut l = law(20f64.to_radians().tan(), 1.0);
    l.cohesion_n_per_d = 1.27;
    l.cohesion_s_per_d = 1.27;
    l.damping_ratio = 1.0;
    let mut dem = Dem::new(g, vec![Wall::new([0.0, 0.0], [0.0, 1.0])], l);
    assert_eq!(dem.bond_all(1e-7), 2);
    let c = dem.contact_counts();
    assert_eq!((c.bonded, c.wall_bonded), (2, 1));
    let cn = 1.27 * 2.0 * R;
    dem.grains.ext_force[0] = [0.0, 2.0 * cn];
    while dem.broken_bonds == 0 {
        dem.run(100);
        assert!(dem.steps < 200_000, "the wall bond should break");
    }
    assert_eq!((dem.broken_bonds, dem.broken_wall_bonds), (1, 1));
    let c = dem.contact_counts();
    assert_eq!((c.bonded, c.wall_bonded), (1, 0));
    let breaks = dem.take_bond_breaks();
    assert_eq!(breaks.len(), 1);
    let (b, a_pos) = (breaks[0], dem.grains.pos[0]);
    assert!(b.wall && b.ids == [0, 0], "{b:?}");
    assert!(b.time_s > 0.0 && b.time_s <= dem.time, "{b:?}");
    // Broken at the substep it failed in; A has moved on since, along y only.
    assert!(
        b.point[0].abs() < 1e-12 && b.point[1].abs() < 0.5 * R,
        "{b:?}"
    );
    assert!(a_pos[0].abs() < 1e-12);
    assert!(dem.take_bond_breaks().is_empty(), "reported once");
    // Counting by region: the one contact left (A–B, midway at y ≈ 2R above A's centre).
    let mid = 0.5 * (dem.grains.pos[0][1] + dem.grains.pos[1][1]);
    let above = dem.contact_counts_where(|p| p[1] > mid - 0.1 * R);
    let below = dem.contact_counts_where(|p| p[1] < mid - 0.1 * R);
    assert_eq!((above.contacts, above.bonded, below.contacts), (1, 1, 0));
    dem.grains.ext_force[0] = [0.0; 2];
    dem.grains.ext_force[1] = [2.0 * cn, 0.0];
    while dem.broken_bonds == 1 {
        dem.run(100);
        assert!(dem.steps < 400_000, "the grain–grain bond should break");
    }
    assert_eq!((dem.broken_bonds, dem.broken_wall_bonds), (2, 1));
    assert_eq!(dem.contact_counts().bonded, 0);
    let breaks = dem.take_bond_breaks();
    assert_eq!(breaks.len(), 1);
    assert!(
        !breaks[0].wall && breaks[0].ids == [0, 1],
        "{:?}",
        breaks[0]
    );
    let p = breaks[0].point;
    assert!(
        p[1] > dem.grains.pos[0][1] && p[1] < dem.grains.pos[1][1],
        "{p:?}"
    );
}

/// Grain–wall bonds take their own cohesion when set (`ContactLaw::wall_cohesion_per_d`):
/// a grain bonded to a wall and pulled off at 0.5 C_n (grain–grain) holds with the default
/// (the wall bond as strong as a grain bond) and breaks with a wall cohesion of 0.1 C/d.
#[test]
fn grain_wall_bonds_take_their_own_cohesion() {
    let pulled = |wall: Option<[f64; 2]>| {
        let mut g = Grains::new();
        g.push([0.0, R + 1e-8], R, RHO, false);
        let mut l = law(20f64.to_radians().tan(), 1.0);
        l.cohesion_n_per_d = 1.27;
        l.cohesion_s_per_d = 1.27;
        l.damping_ratio = 1.0;
        l.wall_cohesion_per_d = wall;
        let mut dem = Dem::new(g, vec![Wall::new([0.0, 0.0], [0.0, 1.0])], l);
        assert_eq!(dem.bond_all(1e-7), 1);
        dem.grains.ext_force[0] = [0.0, 0.5 * 1.27 * 2.0 * R];
        dem.run(60_000);
        dem.broken_wall_bonds
    };
    assert_eq!(pulled(None), 0, "as strong as a grain bond: holds");
    assert_eq!(pulled(Some([0.127, 0.127])), 1, "a weak wall bond breaks");
}
