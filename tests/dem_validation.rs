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
