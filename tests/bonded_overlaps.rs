//! Compaction overlaps hidden by bonds (issue 28). A generated assembly is jammed with
//! overlaps of ~10⁻⁴ d; a stress-free bond made there hides the overlap δ₀, and when it
//! breaks the contact is made again at δ₀: a push k_n δ₀, 14 C for the mean overlap at
//! C/d = 0.506 N/m, which breaks the neighbours' bonds in cascade (the paper-scale water
//! hammer that depended on the draw). `grains.remove_overlaps_before_bonding` shrinks the
//! grains first, as the YADE harness of the paper's engine does.

mod common;

use erosim::dem::{ContactLaw, Dem, Grains};

/// Two grains of d = 0.472 mm overlapping by `overlap`, bonded there (C/d = 0.506 N/m),
/// pulled apart by a force just above the bond's strength until it breaks, then left
/// alone: their relative speed 0.5 ms after the break.
fn separation_speed_after_a_break(overlap: f64) -> f64 {
    let r = 2.36e-4;
    let mut g = Grains::new();
    g.push([0.0, 0.0], r, 2600.0, false);
    g.push([2.0 * r - overlap, 0.0], r, 2600.0, false);
    let law = ContactLaw::paper(0.506);
    let mut dem = Dem::new(g, Vec::new(), law);
    assert_eq!(dem.bond_all(1e-9), 1);
    let c = 0.506 * 2.0 * r;
    dem.set_external(0, [-1.05 * c, 0.0], 0.0);
    dem.set_external(1, [1.05 * c, 0.0], 0.0);
    let mut steps = 0;
    while dem.broken_bonds == 0 {
        dem.step();
        steps += 1;
        assert!(steps < 1_000_000, "the bond never broke");
    }
    dem.set_external(0, [0.0; 2], 0.0);
    dem.set_external(1, [0.0; 2], 0.0);
    dem.run((5e-4 / dem.dt) as u64);
    dem.grains.vel[1][0] - dem.grains.vel[0][0]
}

#[test]
fn a_broken_bond_hidden_overlap_kicks_the_grains_apart() {
    let d = 4.72e-4;
    let kicked = separation_speed_after_a_break(1.06e-4 * d);
    let clean = separation_speed_after_a_break(0.0);
    // The kick: k_n δ₀ = 150e6 · d · 1.06e-4 d = 3.5e-3 N/m against C = 2.4e-4 N/m; its
    // elastic energy ½ k_n δ₀² gives a relative speed of ~9e-4 m/s. Without the overlap
    // the grains only keep the slow drift the pull gave them.
    assert!(kicked > 5e-4, "kicked {kicked:e} m/s");
    assert!(
        kicked > 10.0 * clean,
        "kicked {kicked:e} m/s, clean {clean:e} m/s"
    );
}

#[test]
fn removing_the_overlaps_before_bonding_leaves_no_grain_overlapping() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ci/grains_box.toml"),
    )
    .unwrap();
    let build = |text: &str| {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let sc = erosim::scenario::Scenario::from_file(&path).unwrap();
        let resolved = erosim::scenario::resolve(&sc, dir.path(), Some(1)).unwrap();
        erosim::simulation::Simulation::<f64>::new(resolved).unwrap()
    };
    let worst_overlap = |dem: &Dem| {
        let g = &dem.grains;
        let mut worst = f64::NEG_INFINITY;
        for a in 0..g.len() {
            for b in a + 1..g.len() {
                let d = (g.pos[a][0] - g.pos[b][0]).hypot(g.pos[a][1] - g.pos[b][1]);
                worst = worst.max(g.radius[a] + g.radius[b] - d);
            }
            for w in &dem.walls {
                worst = worst.max(g.radius[a] - w.distance(g.pos[a]));
            }
        }
        worst
    };
    let as_is = build(&base);
    let cleaned = build(&base.replace(
        "bond_at_start = true",
        "bond_at_start = true\nremove_overlaps_before_bonding = true",
    ));
    let (a, b) = (
        as_is.grains.as_ref().unwrap(),
        cleaned.grains.as_ref().unwrap(),
    );
    assert!(
        worst_overlap(a) > 1e-9,
        "the generator leaves overlaps: {:e}",
        worst_overlap(a)
    );
    assert!(worst_overlap(b) <= 0.0, "{:e}", worst_overlap(b));
    // The grains shrink by a few 10⁻⁴ d at most and keep nearly all their bonds.
    let d = 4.72e-4;
    for (ra, rb) in a.grains.radius.iter().zip(&b.grains.radius) {
        assert!(ra - rb >= 0.0 && ra - rb < 2e-3 * d, "{ra} → {rb}");
    }
    assert!(cleaned.initial_bonds as f64 >= 0.95 * as_is.initial_bonds as f64);
}
