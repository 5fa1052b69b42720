//! The structure-of-arrays contact passes against the scalar reference law.

use super::*;
use crate::dem::contact::{update, ContactLaw};
use crate::dem::grains::Grains;
use crate::dem::walls::Wall;
use rand::{Rng, SeedableRng};

/// The vectorised contact pass gives, bit for bit, what the reference [`update`]
/// gives applied to each pair, over every kind of pair: bonds that hold, break in
/// tension or in shear (and are then lost or slide), frictional contacts that stick,
/// slide or are lost, contacts that start, pairs out of reach, with and without
/// dashpots still to set, with and without rolling stiffness, with rolling strengths
/// that cap the moment (the rolling cohesion, YADE's etaRoll); one of them fixed grains
/// and a wall.
#[test]
fn vectorised_contact_pass_matches_the_reference_update() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let d = 4.72e-4;
    for (damping_ratio, rolling, strength, eta) in [
        (0.0, 0.0, None, None),
        (0.2, 0.0, None, None),
        (0.2, 0.5, None, None),
        (0.0, 0.5, Some(0.01), None),
        (0.2, 0.5, Some(0.01), Some(0.1)),
    ] {
        let law = ContactLaw {
            damping_ratio,
            bond_rolling_ratio: rolling,
            bond_rolling_strength: strength,
            bond_rolling_eta: eta,
            ..ContactLaw::paper(1.27)
        };
        let mut g = Grains::new();
        for i in 0..60 {
            let pos = [
                rng.random_range(0.0..4.0 * d),
                rng.random_range(0.0..4.0 * d),
            ];
            let r = 0.5 * d * rng.random_range(0.8..1.0);
            let k = g.push(pos, r, 2600.0, i % 17 == 0) as usize;
            g.vel[k] = [rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)];
            g.omega[k] = rng.random_range(-100.0..100.0);
        }
        let walls = vec![Wall::new([0.0, 0.0], [0.0, 1.0])];
        let mut table = PairTable::default();
        let n = g.len() as u32;
        for a in 0..n {
            for b in a + 1..=n {
                let wall = b == n;
                let (pa, ra) = (g.pos[a as usize], g.radius[a as usize]);
                let gap = if wall {
                    walls[0].distance(pa) - ra
                } else {
                    let pb = g.pos[b as usize];
                    (pb[0] - pa[0]).hypot(pb[1] - pa[1]) - ra - g.radius[b as usize]
                };
                if gap > 0.05 * d {
                    continue;
                }
                let d_ij = 2.0 * ra;
                let mut s = match rng.random_range(0..3) {
                    0 => ContactState::default(),
                    // A bond made at a random separation near the current one.
                    1 => ContactState::bond(&law, d_ij, -gap + rng.random_range(-2e-8..2e-8)),
                    _ => {
                        let (kn, ks) = law.stiffness(d_ij);
                        ContactState {
                            active: true,
                            kn,
                            ks,
                            ..Default::default()
                        }
                    }
                };
                if s.active {
                    s.fs = rng.random_range(-1.0..1.0) * (s.cs + 2e-3);
                    if damping_ratio > 0.0 && rng.random_bool(0.7) {
                        s.dashpots = [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
                    }
                    s.moment = rng.random_range(-1e-7..1e-7);
                }
                let key = a as u64 * (n as u64 + 1) + b as u64;
                let b = if wall { 0 } else { b };
                table.push(PairEnds { key, a, b, wall }, &s);
            }
        }
        let mut scratch = Bodies::default();
        table.fill_kinematics(&g, &walls, &mut scratch);
        let before: Vec<ContactState> = (0..table.len()).map(|k| table.state(k)).collect();
        let dt = 2e-6;
        table.update_contacts(&law, &g, dt);
        let (mut broke, mut slid, mut started, mut lost) = (0, 0, 0, 0);
        for (k, s0) in before.iter().enumerate() {
            let mut s = *s0;
            let o = update(&mut s, &law, &table.kinematics(k, &g), dt);
            assert_eq!(
                format!("{:?}", table.state(k)),
                format!("{s:?}"),
                "state of pair {k}"
            );
            let t = &table.outcomes;
            let got = (
                [t.fx[k], t.fy[k]],
                t.torque[k],
                t.torque[table.len() + k],
                t.friction_work[k],
                t.damping_work[k],
                t.slow[k],
            );
            let want = (
                o.force_on_b,
                o.torque_a,
                o.torque_b,
                o.friction_work,
                o.damping_work,
                o.broke,
            );
            assert_eq!(
                format!("{got:?}"),
                format!("{want:?}"),
                "outcome of pair {k}"
            );
            broke += o.broke as usize;
            slid += (o.friction_work > 0.0) as usize;
            started += (!s0.active && s.active) as usize;
            lost += (s0.active && !s.active) as usize;
        }
        assert!(
            broke > 0 && slid > 0 && started > 0 && lost > 0,
            "every kind of event is covered: {broke} broke, {slid} slid, {started} started, {lost} lost of {}",
            table.len()
        );
    }
}
