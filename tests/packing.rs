//! The dense-assembly generator: statistics within the targets for a few seeds,
//! reproducibility, band removal, CSV round trip.

use erosim::dem::packing::{generate, Packing, PackingSpec};

fn spec(seed: u64) -> PackingSpec {
    // 30 × 20 mean diameters (about 600 grains) with the paper's size distribution.
    let d = 4.72e-4;
    PackingSpec {
        width: 30.0 * d,
        height: 20.0 * d,
        d_mean: d,
        size_ratio: 1.93,
        seed,
    }
}

/// Targets (issue 3; dense 2D random packings, e.g. O'Hern et al. 2003 for frictionless
/// jamming, φ_J ≈ 0.84 without walls): solid fraction 0.81–0.845 (walls on four sides lower
/// it by about d/L), mean coordination ≥ 3.5 counting rattlers, overlaps below 1e-3 d_mean,
/// mean diameter within 3 % of the request (sampling and the jamming scale).
#[test]
fn packing_statistics_meet_targets_for_several_seeds() {
    for seed in [1u64, 2, 3] {
        let s = spec(seed);
        let (p, st) = generate(&s).unwrap();
        eprintln!("seed {seed}: {st:?}");
        assert!(
            st.solid_fraction > 0.81 && st.solid_fraction < 0.845,
            "solid fraction {}",
            st.solid_fraction
        );
        assert!(st.coordination >= 3.5, "coordination {}", st.coordination);
        assert!(st.max_overlap < 1e-3, "max overlap {} d", st.max_overlap);
        assert!(
            (st.mean_diameter_m / s.d_mean - 1.0).abs() < 0.03,
            "mean diameter {}",
            st.mean_diameter_m
        );
        let (dmin, dmax) = p.radius.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
            (a.min(2.0 * r), b.max(2.0 * r))
        });
        assert!(
            dmax / dmin <= 1.93 * (1.0 + 1e-9),
            "size ratio {}",
            dmax / dmin
        );
        for (q, r) in p.pos.iter().zip(&p.radius) {
            assert!(
                q[0] - r > -1e-3 * s.d_mean && q[0] + r < s.width + 1e-3 * s.d_mean,
                "inside the box"
            );
            assert!(
                q[1] - r > -1e-3 * s.d_mean && q[1] + r < s.height + 1e-3 * s.d_mean,
                "inside the box"
            );
        }
    }
}

#[test]
fn packing_is_reproducible_and_round_trips_through_csv() {
    let (a, _) = generate(&spec(5)).unwrap();
    let (b, _) = generate(&spec(5)).unwrap();
    assert_eq!(a, b, "same seed, same assembly");
    let (c, _) = generate(&spec(6)).unwrap();
    assert_ne!(a, c);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("assembly.csv");
    a.save_csv(&path).unwrap();
    let back = Packing::load_csv(&path, a.width, a.height).unwrap();
    assert_eq!(back, a, "shortest round-trip formatting is exact");
    let mut bad = std::fs::read_to_string(&path).unwrap();
    bad.push_str("99999,0.5,0.5,-1e-4\n");
    std::fs::write(&path, bad).unwrap();
    let e = Packing::load_csv(&path, a.width, a.height)
        .unwrap_err()
        .to_string();
    assert!(e.contains("r_m") && e.contains("> 0"), "{e}");
}

#[test]
fn band_removal_takes_out_the_hole() {
    let s = spec(1);
    let (mut p, _) = generate(&s).unwrap();
    let n = p.len();
    let (yc, w) = (0.5 * s.height, 4.0 * s.d_mean);
    let removed = p.remove_band(yc, w);
    assert!(removed > 0 && p.len() == n - removed);
    assert!(p.pos.iter().all(|q| (q[1] - yc).abs() >= 0.5 * w));
    // About the band's share of the grains (4 of 20 diameters), within sampling noise.
    let share = removed as f64 / n as f64;
    assert!((share - 0.2).abs() < 0.05, "share {share}");
}

/// Bonds are stress-free: a generated assembly (residual overlaps up to ~5e-4 d) bonded
/// with the paper's weakest cohesion (C/d = 0.152 N/m, breaking displacement
/// C/k_n ≈ 1e-9 m) stays intact and at rest with no load; had the bonds kept the residual
/// overlaps as forces, they would break in cascade at once.
#[test]
fn bonded_generated_assembly_is_stress_free() {
    use erosim::dem::{ContactLaw, Dem, Grains, Wall};
    let s = spec(4);
    let (p, _) = generate(&s).unwrap();
    let mut g = Grains::new();
    for (q, r) in p.pos.iter().zip(&p.radius) {
        g.push(*q, *r, 2600.0, false);
    }
    let walls = vec![
        Wall::new([0.0, 0.0], [0.0, 1.0]),
        Wall::new([0.0, s.height], [0.0, -1.0]),
    ];
    let mut dem = Dem::new(g, walls, ContactLaw::paper(0.152));
    let bonds = dem.bond_all(1e-3 * s.d_mean);
    assert!(
        bonds as f64 > 1.8 * p.len() as f64,
        "{bonds} bonds for {} grains",
        p.len()
    );
    dem.run(3000);
    assert_eq!(dem.broken_bonds, 0);
    let vmax = dem
        .grains
        .vel
        .iter()
        .map(|v| v[0].hypot(v[1]))
        .fold(0.0, f64::max);
    assert!(
        vmax < 1e-12,
        "the bonded assembly stays at rest: max speed {vmax:e} m/s"
    );
}
