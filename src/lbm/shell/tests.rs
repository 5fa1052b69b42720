//! The engine's rules on hand-built cases (each test names the rule), and the fast kernel
//! against the plain one. The rules are those of `../shared/yade/README.md`, read from
//! YADE's `HydrodynamicsLawLBM.cpp`; `tests/yade_engine.rs` checks the whole step against
//! forces the engine itself wrote.

use super::*;
use crate::lbm::lattice::{C, OPP, W};

/// A lattice without walls (wall rows outside the lattice) at rest.
fn open_lattice(nx: usize, ny: usize, rules: ShellRules) -> ShellLattice {
    ShellLattice::new(nx, ny, 0.8, [-1.0, ny as f64 + 1.0], rules)
}

fn disc(x: f64, y: f64, r: f64, v: [f64; 2], omega: f64) -> ShellDisc {
    ShellDisc {
        centre: [x, y],
        radius: r,
        velocity: v,
        omega,
    }
}

/// Every population of every node, in node order.
fn populations(s: &ShellLattice) -> Vec<f64> {
    let mut out = Vec::new();
    for j in 0..s.ny {
        for i in 0..s.nx {
            for d in 0..9 {
                out.push(s.population(i, j, d));
            }
        }
    }
    out
}

/// Sets every node to the rest state of density ρ.
fn fill_rest(s: &mut ShellLattice, rho: f64) {
    for j in 0..s.ny {
        for i in 0..s.nx {
            for d in 0..9 {
                s.set_population(i, j, d, rho * W[d]);
            }
        }
    }
}

#[test]
fn fast_kernel_equals_the_plain_one() {
    // Walls on rows 0 and 35, an inlet at a higher density, four moving discs: two whose
    // shells touch, one next to the bottom wall, one next to the inlet; they move every
    // step (the map changes at every step) and stand still for the last steps (the kept
    // map).
    fast_equals_plain(1.0, 60, 45);
}

#[test]
fn fast_kernel_equals_the_plain_one_for_slow_discs() {
    // The same discs 25 times slower: most steps keep every disc's nodes (within its
    // margin) and a few re-stamp one disc and its neighbours.
    fast_equals_plain(0.04, 400, 400);
}

/// Fast and plain kernels side by side, the discs moving at `speed` times the base
/// motion for `moving` of `steps` steps.
fn fast_equals_plain(speed: f64, steps: usize, moving: usize) {
    let mk = |kernel| {
        let mut s = ShellLattice::new(48, 36, 0.76, [0.5, 34.5], ShellRules::ENGINE);
        s.set_kernel(kernel);
        s.set_inlet_density(1.003);
        s
    };
    let (mut fast, mut plain) = (mk(ShellKernel::Fast), mk(ShellKernel::Reference));
    for step in 0..steps {
        let t = step.min(moving) as f64 * speed;
        let discs = [
            disc(14.3 + 0.05 * t, 18.6, 4.2, [0.05, 0.0], 0.01),
            disc(22.7, 18.4 - 0.02 * t, 4.3, [0.0, -0.02], -0.004),
            disc(30.2 + 0.03 * t, 5.4, 4.6, [0.03, 0.0], 0.02),
            disc(3.1, 26.0 + 0.04 * t, 3.9, [0.0, 0.04], 0.0),
        ];
        fast.step(&discs);
        plain.step(&discs);
        // The same terms per link, summed in another order (the fast map lists a disc's
        // links disc by disc, the plain one in node order): equal to rounding.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-3);
        for k in 0..discs.len() {
            let (a, b) = (fast.disc_force(k), plain.disc_force(k));
            assert!(
                close(a[0], b[0]) && close(a[1], b[1]),
                "step {step}, disc {k}: {a:?} {b:?}"
            );
            let (a, b) = (fast.disc_torque(k), plain.disc_torque(k));
            assert!(close(a, b), "step {step}, disc {k}: {a} {b}");
        }
        let (a, b) = (fast.wall_force(), plain.wall_force());
        assert!(
            close(a[0], b[0]) && close(a[1], b[1]),
            "step {step}: {a:?} {b:?}"
        );
    }
    // Each link's populations do not depend on the order: bit for bit.
    assert_eq!(populations(&fast), populations(&plain));
    for (i, j) in [(0, 10), (47, 20), (14, 18), (30, 1), (20, 30)] {
        assert_eq!(fast.node(i, j), plain.node(i, j), "node ({i}, {j})");
    }
    assert_eq!(fast.column_flow_rate(40), plain.column_flow_rate(40));
}

#[test]
fn a_channel_at_rest_stays_at_rest() {
    // No pressure drop, no discs: the rest state is a fixed point of the step (collision of
    // the equilibrium, Zou–He at ρ = 1 and u = 0, bounce-back on the walls).
    let mut s = ShellLattice::new(30, 20, 0.76, [0.5, 18.5], ShellRules::ENGINE);
    for _ in 0..50 {
        s.step(&[]);
    }
    let rest: Vec<f64> = (0..30 * 20).flat_map(|_| W).collect();
    let worst = populations(&s)
        .iter()
        .zip(&rest)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // The collision of the equilibrium returns it to rounding (ρ = Σ w_i is 1 ± 2⁻⁵²).
    assert!(worst < 1e-15, "{worst}");
    assert!(s.wall_force()[0].abs() < 1e-15);
}

#[test]
fn absolute_pressure_pulls_discs_whose_shells_touch() {
    // Rule: the momentum exchange uses the full f. In a fluid at rest every link carries
    // w_σ e_σ; over a closed shell these cancel, but where a touching neighbour hides links
    // the rest pressure acts on an open surface and pushes the discs together.
    let a = disc(15.0, 15.0, 4.5, [0.0; 2], 0.0);
    let b = disc(24.0, 15.0, 4.5, [0.0; 2], 0.0);
    let mut s = open_lattice(40, 30, ShellRules::ENGINE);
    s.step(&[a, b]);
    let (fa, fb) = (s.disc_force(0), s.disc_force(1));
    assert!(
        fa[0] >= 1.0 / 36.0,
        "{fa:?}: at least one hidden link's w_σ"
    );
    assert!((fa[0] + fb[0]).abs() < 1e-15 && (fa[1] + fb[1]).abs() < 1e-15);
    assert!(fa[1].abs() < 1e-15, "{fa:?}");
    // A lone disc feels nothing.
    let mut alone = open_lattice(40, 30, ShellRules::ENGINE);
    alone.step(&[a]);
    assert!(alone.disc_force(0)[0].hypot(alone.disc_force(0)[1]) < 1e-15);
    // Counted from f − w, the rest state exerts no force on the pair either.
    let rules = ShellRules {
        absolute_pressure: false,
        ..ShellRules::ENGINE
    };
    let mut excess = open_lattice(40, 30, rules);
    excess.step(&[a, b]);
    assert!(excess.disc_force(0)[0].hypot(excess.disc_force(0)[1]) < 1e-15);
}

#[test]
fn ladds_term_takes_the_density_of_the_shell_node() {
    // Rule: c_t = 3 w_σ ρ_s (e_σ·u_b) with ρ_s the shell node's density. In a fluid at rest
    // at ρ = 1.1 the first step's force on a moving disc is −Σ e_σ c_t (the rest part
    // cancels over the closed shell), so it is 1.1 times the force with ρ₀ = 1.
    let d = disc(20.0, 15.0, 5.5, [0.01, 0.003], 0.0);
    let force = |shell_density| {
        let rules = ShellRules {
            shell_density,
            ..ShellRules::ENGINE
        };
        let mut s = open_lattice(40, 30, rules);
        fill_rest(&mut s, 1.1);
        s.set_inlet_density(1.1);
        s.step(&[d]);
        s.disc_force(0)
    };
    let (engine, reference) = (force(true), force(false));
    assert!(
        engine[0] < 0.0 && engine[1] < 0.0,
        "drag opposes the motion: {engine:?}"
    );
    for c in 0..2 {
        assert!(
            ((engine[c] / reference[c]) - 1.1).abs() < 1e-12,
            "{engine:?} {reference:?}"
        );
    }
}

#[test]
fn crowded_fluid_nodes_bounce_without_the_moving_term() {
    // Rule: at a fluid node with ≥ 5 solid (or outside) neighbours c_t is set to 0 after
    // the force was summed. Two discs a one-node gap apart move up at v: the gap node
    // (15, 10) has 6 solid neighbours, the node (10, 15) above the first disc has 3.
    let v = 0.01;
    let discs = [
        disc(10.0, 10.0, 4.5, [0.0, v], 0.0),
        disc(20.0, 10.0, 4.5, [0.0, v], 0.0),
    ];
    let run = |crowded_switch_off| {
        let rules = ShellRules {
            crowded_switch_off,
            ..ShellRules::ENGINE
        };
        let mut s = open_lattice(32, 24, rules);
        s.step(&discs);
        s
    };
    let (engine, without) = (run(true), run(false));
    // Gap node, link σ = (−1, 1) to the shell node (14, 11): f(σ̄) = f*(σ) = w_σ at rest.
    let sigma = 6;
    assert_eq!(C[sigma], [-1, 1]);
    let ct = 3.0 * W[sigma] * v;
    assert!((engine.population(15, 10, OPP[sigma]) - W[sigma]).abs() < 1e-16);
    assert!((without.population(15, 10, OPP[sigma]) - (W[sigma] - 2.0 * ct)).abs() < 1e-16);
    // The uncrowded node above the disc keeps the term in both (σ = (0, −1), e·u = −v).
    let sigma = 4;
    let ct = 3.0 * W[sigma] * -v;
    for s in [&engine, &without] {
        assert!((s.population(10, 15, OPP[sigma]) - (W[sigma] - 2.0 * ct)).abs() < 1e-16);
    }
    // The force is summed before the switch-off: the same with and without it.
    assert_eq!(engine.disc_force(0), without.disc_force(0));
}

#[test]
fn the_interior_is_fluid_and_the_shell_closes_it() {
    // Rule: only the shell of a disc is solid; its interior evolves as fluid, shut off from
    // the outside by the shell's links. A held disc in a flow: disturbing its interior
    // changes the interior and nothing outside.
    let d = disc(20.5, 15.5, 6.0, [0.0; 2], 0.0);
    let run = |disturb: bool| {
        let mut s = ShellLattice::new(44, 32, 0.76, [0.5, 30.5], ShellRules::ENGINE);
        s.set_inlet_density(1.01);
        for step in 0..40 {
            if disturb && step == 10 {
                for d in 0..9 {
                    let f = s.population(20, 15, d);
                    s.set_population(20, 15, d, f * (1.0 + 0.01 * d as f64));
                }
            }
            s.step(&[d]);
        }
        s
    };
    let (calm, disturbed) = (run(false), run(true));
    assert!(!calm.is_solid(20, 15), "the centre node is fluid");
    assert!(calm.is_solid(26, 15), "the node at r − 0.5 is on the shell");
    let inside = |i: usize, j: usize| {
        let (x, y) = (i as f64 - 20.5, j as f64 - 15.5);
        (x * x + y * y).sqrt() < 6.0
    };
    let mut changed_inside = 0;
    for j in 0..32 {
        for i in 0..44 {
            for k in 0..9 {
                let (a, b) = (calm.population(i, j, k), disturbed.population(i, j, k));
                if inside(i, j) {
                    changed_inside += (a != b) as usize;
                } else {
                    assert_eq!(a, b, "node ({i}, {j}) direction {k} outside the disc");
                }
            }
        }
    }
    assert!(changed_inside > 100, "{changed_inside}");
    assert_eq!(calm.disc_force(0), disturbed.disc_force(0));
}

#[test]
fn the_torque_of_a_spinning_disc_sums_ladds_term_over_its_links() {
    // Rule: torque = Σ a × e_σ (f*_f(σ) − c_t), a from the centre to the link midpoint, u_b
    // the disc's velocity there. A
    // disc centred on a node, spinning at ω in a fluid at rest: the rest part cancels by
    // symmetry, and T = −Σ 3 w_σ (a × e_σ)(e_σ·(ω ẑ × a)), the links enumerated here from
    // the circle: a node inside with a neighbour outside.
    let (x, y, r, omega) = (16.0, 16.0, 6.3, 0.004);
    let mut s = open_lattice(32, 32, ShellRules::ENGINE);
    s.step(&[disc(x, y, r, [0.0; 2], omega)]);
    let inside = |i: i64, j: i64| ((i as f64 - x).powi(2) + (j as f64 - y).powi(2)).sqrt() < r;
    let mut expected = 0.0;
    for j in 0..32i64 {
        for i in 0..32i64 {
            if !inside(i, j) {
                continue;
            }
            for n in 1..9 {
                let (fi, fj) = (i + C[n][0] as i64, j + C[n][1] as i64);
                if inside(fi, fj) {
                    continue;
                }
                let e = [-(C[n][0] as f64), -(C[n][1] as f64)];
                let sigma = OPP[n];
                let a = [i as f64 - 0.5 * e[0] - x, j as f64 - 0.5 * e[1] - y];
                let ub = [-omega * a[1], omega * a[0]];
                let ct = 3.0 * W[sigma] * (e[0] * ub[0] + e[1] * ub[1]);
                expected += (a[0] * e[1] - a[1] * e[0]) * -ct;
            }
        }
    }
    let t = s.disc_torque(0);
    assert!(t < 0.0, "the fluid resists the spin: {t}");
    assert!(
        ((t - expected) / expected).abs() < 1e-12,
        "{t} vs {expected}"
    );
    // (Any point of the link gives the same a × e_σ and the same e_σ·(ω ẑ × a): the
    // midpoint is the engine's choice, and a node or the midpoint would give this torque.)
}
