//! The bond graph's k-core (`grains.min_bonds`): without a bond moment a bond is a pin, so
//! a grain held by one bond rolls about it and a chain of grains held by two each is a
//! mechanism. Pruning removes such grains, repeatedly, before the hole is cut.

use erosim::dem::{ContactLaw, Dem, Grains};

const R: f64 = 2.36e-4;

/// A triangle of three touching grains (two bonds each), a fourth grain bonded to the
/// triangle's first only, and a fifth bonded to the fourth only: 5 bonds; `fixed`: the
/// triangle's first grain is fixed.
fn triangle_with_a_tail(fixed: bool) -> Dem {
    let s = 2.0 * R - 1e-10;
    let mut g = Grains::new();
    g.push([0.0, 0.0], R, 2600.0, fixed);
    g.push([s, 0.0], R, 2600.0, false);
    g.push([0.5 * s, 0.75f64.sqrt() * s], R, 2600.0, false);
    g.push([-s, 0.0], R, 2600.0, false);
    g.push([-2.0 * s, 0.0], R, 2600.0, false);
    let mut dem = Dem::new(g, Vec::new(), ContactLaw::paper(0.506));
    assert_eq!(dem.bond_all(1e-9), 5);
    dem
}

#[test]
fn pruning_removes_the_tail_then_the_triangle() {
    // Two bonds each: the tail goes (its end first, then the grain it hung from).
    let mut dem = triangle_with_a_tail(false);
    assert_eq!(dem.remove_underbonded_grains(2), 2);
    assert_eq!(dem.grains.len(), 3);
    assert_eq!(dem.contact_counts().bonded, 3);
    // Three each: nothing is left, every removal leaves the others with fewer.
    let mut dem = triangle_with_a_tail(false);
    assert_eq!(dem.remove_underbonded_grains(3), 5);
    assert_eq!(dem.grains.len(), 0);
    // Nothing to prune at 1 (every grain has a bond) nor at 0.
    let mut dem = triangle_with_a_tail(false);
    assert_eq!(dem.remove_underbonded_grains(1), 0);
    assert_eq!(dem.remove_underbonded_grains(0), 0);
    assert_eq!(dem.grains.len(), 5);
}

#[test]
fn pruning_never_removes_a_fixed_grain() {
    let mut dem = triangle_with_a_tail(true);
    assert_eq!(dem.remove_underbonded_grains(3), 4);
    assert_eq!(dem.grains.len(), 1);
    assert!(dem.grains.fixed[0]);
}

/// The bonds of each grain of `dem` (grain–wall bonds counted).
fn bonds_per_grain(dem: &Dem) -> Vec<usize> {
    let mut n = vec![0; dem.grains.len()];
    for p in dem.pairs().iter().filter(|p| p.state.bonded) {
        n[p.a as usize] += 1;
        if !p.wall {
            n[p.b as usize] += 1;
        }
    }
    n
}

/// `scenarios/ci/grains_box.toml` with `min_bonds = 2` (this small box has no 3-core), with
/// and without a band (y = 1.3 mm, 0.4 mm wide) cut out of its assembly: the band goes after
/// the pruning (rattlers kept), so the cut run keeps exactly the uncut run's grains outside the band (none
/// pruned again), every one of them far from the cut with its bonds, and the grains on the
/// cut's edges lose the bonds they had into the band.
#[test]
fn the_band_is_cut_after_the_pruning() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ci/grains_box.toml"),
    )
    .unwrap()
    .replace(
        "bond_at_start = true",
        "bond_at_start = true\nmin_bonds = 2\nremove_overlaps_before_bonding = true\nremove_rattlers = false",
    );
    let cut = base.replace(
        "seed = 3 }",
        "seed = 3, remove_band = { y_m = 0.0013, width_m = 0.0004 } }",
    );
    assert!(cut.contains("remove_band"), "the scenario changed: {base}");
    let build = |text: &str| {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let sc = erosim::scenario::Scenario::from_file(&path).unwrap();
        let resolved = erosim::scenario::resolve(&sc, dir.path(), Some(1)).unwrap();
        let sim = erosim::simulation::Simulation::<f64>::new(resolved).unwrap();
        let dem = sim.grains.unwrap();
        let bonds = bonds_per_grain(&dem);
        let by_id: std::collections::BTreeMap<u32, ([f64; 2], usize)> = (0..dem.grains.len())
            .map(|k| (dem.grains.id[k], (dem.grains.pos[k], bonds[k])))
            .collect();
        by_id
    };
    let (whole, with_cut) = (build(&base), build(&cut));
    let d = 4.72e-4;
    let (y_band, half) = (0.0013, 0.0002);
    let (mut far, mut lost, mut under) = (0, 0, 0);
    for (id, (q, n)) in &whole {
        assert!(*n >= 2, "grain {id} has {n} bonds after the pruning");
        let off = (q[1] - y_band).abs();
        match with_cut.get(id) {
            Some((_, m)) => {
                assert!(off >= half, "grain {id} in the band at y = {}", q[1]);
                if m < n {
                    lost += 1;
                }
                if *m < 2 {
                    under += 1;
                }
                if off > half + 1.5 * d {
                    far += 1;
                    assert_eq!(m, n, "grain {id} far from the cut lost bonds");
                }
            }
            None => assert!(
                off < half,
                "grain {id} at y = {} went, outside the band",
                q[1]
            ),
        }
    }
    assert!(
        with_cut.keys().all(|id| whole.contains_key(id)),
        "the cut run has grains the pruned whole has not"
    );
    assert!(far > 5, "{far} grains far from the cut");
    assert!(lost > 0, "no grain on the cut's edges lost a bond to it");
    // What pruning after the cut would have removed: grains left with one bond.
    assert!(
        under > 0,
        "no grain on the cut's edges is left with fewer than 2 bonds"
    );
}
