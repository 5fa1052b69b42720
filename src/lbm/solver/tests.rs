//! Tests of the solver's internals.

use super::*;
use crate::lbm::boundary::{RigidMotion, Side, SideCondition, Sides};
use crate::lbm::collide::Collision;

/// The incremental row rebuild of `update_obstacles` gives exactly the spans and links a
/// full rebuild gives, for a disk moving across a periodic edge and along a wall: with
/// spans of fluid nodes only, and with spans through solid gaps of up to 16 nodes, for
/// a disk whose chords stay within that (spans kept) and one whose chords exceed it
/// (spans split and joined as it moves).
#[test]
fn incremental_rebuild_equals_full_rebuild() {
    for (nx, radius, gap) in [(30usize, 4.0, 0u32), (30, 4.0, 16), (60, 9.5, 16)] {
        check_incremental_rebuild(nx, radius, gap);
    }
}

fn check_incremental_rebuild(nx: usize, radius: f64, gap: u32) {
    let ny = 26usize;
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
    *sides.get_mut(Side::Top) = SideCondition::Wall {
        velocity: [0.01, 0.0],
    };
    let disk = |cx: f64, cy: f64| {
        let mut m = vec![FLUID; nx * ny];
        for y in 0..ny {
            for x in 0..nx {
                let dx = (x as f64 - cx + nx as f64 / 2.0).rem_euclid(nx as f64) - nx as f64 / 2.0;
                if dx * dx + (y as f64 - cy).powi(2) < radius * radius {
                    m[y * nx + x] = 0;
                }
            }
        }
        m
    };
    let mut s = fluid_at_rest(nx, ny, sides, disk(10.0, radius + 1.0), gap);
    for k in 0..40 {
        let c = (10.0 + 0.7 * k as f64, radius + 0.1 * k as f64);
        let motion = RigidMotion {
            center: [c.0, c.1],
            velocity: [0.7, 0.1],
            omega: 0.0,
            prescribed: false,
        };
        s.update_obstacles(disk(c.0, c.1), vec![motion]).unwrap();
        s.step();
        assert_links_are_the_full_builds(&mut s, k);
    }
}

/// A BGK solver (τ = 0.8) at rest on `solid`, its spans through solid gaps of up to `gap`.
fn fluid_at_rest(nx: usize, ny: usize, sides: Sides, solid: Vec<u32>, gap: u32) -> Solver<f64> {
    let cfg = SolverConfig {
        nx,
        ny,
        collision: Collision::Bgk { tau: 0.8 },
        body_force: [0.0; 2],
        sides,
        solid,
        kernel: Kernel::AaPattern,
    };
    let mut s = Solver::<f64>::new(cfg).unwrap();
    s.set_span_gap_max(gap).unwrap();
    s.initialize(|_, _| (1.0, [0.0, 0.0]));
    s
}

/// The solver's spans, links and row index are exactly those a full rebuild gives (after
/// which `s` holds the full rebuild's).
fn assert_links_are_the_full_builds(s: &mut Solver<f64>, k: usize) {
    let periodic_of = |s: &Solver<f64>| {
        s.periodic
            .iter()
            .map(|l| (l.cell, l.dir, l.source))
            .collect::<Vec<_>>()
    };
    let (spans, bounce, periodic) = (s.spans.clone(), s.bounce.clone(), periodic_of(s));
    let (runs, rows) = (
        s.link_runs.clone(),
        (s.rows.spans.clone(), s.rows.periodic.clone()),
    );
    s.build_links().unwrap();
    assert_eq!(spans, s.spans, "spans at move {k}");
    assert_eq!(bounce, s.bounce, "bounce links at move {k}");
    // Bitwise: the spliced runs' sums are the full build's, in the same order.
    assert_eq!(runs, s.link_runs, "runs of one owner at move {k}");
    assert_eq!(periodic, periodic_of(s), "periodic links at move {k}");
    assert_eq!(
        rows,
        (s.rows.spans.clone(), s.rows.periodic.clone()),
        "row index at move {k}"
    );
}

/// Two disks far apart in the same rows, moving at once (and past each other's rows): the
/// rows changed in two places give exactly the full rebuild's spans, links and row index.
#[test]
fn incremental_rebuild_of_rows_changed_in_two_places_equals_full_rebuild() {
    let (nx, ny, radius) = (80usize, 30usize, 4.5);
    let mut sides = Sides::periodic();
    *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
    *sides.get_mut(Side::Top) = SideCondition::Wall { velocity: [0.0; 2] };
    let disks = |c: [(f64, f64); 2]| {
        let mut m = vec![FLUID; nx * ny];
        for y in 0..ny {
            for x in 0..nx {
                for (o, &(cx, cy)) in c.iter().enumerate() {
                    if (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2) < radius * radius {
                        m[y * nx + x] = o as u32;
                    }
                }
            }
        }
        m
    };
    let centres = |k: usize| {
        let t = k as f64;
        [
            (15.0 + 0.6 * t, 12.0 + 0.2 * t),
            (60.0 - 0.5 * t, 16.0 - 0.15 * t),
        ]
    };
    let mut s = fluid_at_rest(nx, ny, sides, disks(centres(0)), 16);
    for k in 1..30 {
        let c = centres(k);
        let motion = |i: usize, v: [f64; 2]| RigidMotion {
            center: [c[i].0, c[i].1],
            velocity: v,
            omega: 0.0,
            prescribed: false,
        };
        s.update_obstacles(
            disks(c),
            vec![motion(0, [0.6, 0.2]), motion(1, [-0.5, -0.15])],
        )
        .unwrap();
        s.step();
        assert_links_are_the_full_builds(&mut s, k);
    }
}

/// Splicing the runs of one owner after a stretch of a row's links was replaced gives
/// exactly (bitwise) the runs summed over the whole new row, for any stretch and any
/// replacement, with owners drawn from three so that runs merge and split across the
/// stretch's ends.
mod link_run_splice {
    use super::super::link_types::LinkRun;
    use crate::lbm::boundary::BounceLink;
    use proptest::prelude::*;

    fn links(owners_dirs: &[(u32, u8)]) -> Vec<BounceLink> {
        owners_dirs
            .iter()
            .enumerate()
            .map(|(k, &(owner, dir))| BounceLink {
                cell: k as u32,
                owner,
                dir,
            })
            .collect()
    }

    proptest! {
        #[test]
        fn spliced_runs_equal_the_runs_of_the_new_row(
            old in proptest::collection::vec((0u32..3, 1u8..9), 0..40),
            added in proptest::collection::vec((0u32..3, 1u8..9), 0..12),
            a in 0usize..41,
            b in 0usize..41,
        ) {
            let (lo, hi) = (a.min(b).min(old.len()), a.max(b).min(old.len()));
            let mut new = old[..lo].to_vec();
            new.extend_from_slice(&added);
            new.extend_from_slice(&old[hi..]);
            let (old, new) = (links(&old), links(&new));
            let spliced = LinkRun::splice(&LinkRun::of(&old), &new, (lo, hi));
            prop_assert_eq!(spliced, LinkRun::of(&new));
        }
    }
}
