//! The fast AA-pattern kernel against the plain two-lattice reference kernel (textbook
//! collision in f64): same set-up, same steps, populations equal to round-off. Covers every
//! boundary kind (moving wall, Zou–He velocity and pressure, periodic, obstacles), both
//! collision operators, forcing, and both parities of the AA pattern.

use erosim::lbm::boundary::{Side, SideCondition, Sides};
use erosim::lbm::{Collision, Kernel, Real, Solver, SolverConfig};

mod common;
use common::disk_map;

fn configs() -> Vec<(&'static str, SolverConfig)> {
    let (nx, ny) = (37usize, 23usize);
    let solid = disk_map(nx, ny, &[(12.0, 11.0, 4.5), (26.0, 7.0, 3.0)]);
    let mut open = Sides::periodic();
    *open.get_mut(Side::Bottom) = SideCondition::Wall {
        velocity: [0.0, 0.0],
    };
    *open.get_mut(Side::Top) = SideCondition::Wall {
        velocity: [0.01, 0.0],
    };
    *open.get_mut(Side::Left) = SideCondition::Velocity {
        profile: (0..ny)
            .map(|y| {
                [
                    0.02 * (y as f64 + 0.5) * (ny as f64 - y as f64 - 0.5) / 132.0,
                    0.0,
                ]
            })
            .collect(),
    };
    *open.get_mut(Side::Right) = SideCondition::Pressure { density: 1.0 };
    let mut vertical = Sides::periodic();
    *vertical.get_mut(Side::Bottom) = SideCondition::Pressure { density: 1.001 };
    *vertical.get_mut(Side::Top) = SideCondition::Pressure { density: 0.999 };
    vec![
        (
            "open channel, TRT, forced",
            SolverConfig {
                nx,
                ny,
                collision: Collision::Trt {
                    tau: 0.7,
                    magic: 3.0 / 16.0,
                },
                body_force: [1e-5, -2e-6],
                sides: open.clone(),
                solid: solid.clone(),
                kernel: Kernel::AaPattern,
            },
        ),
        (
            "open channel, BGK",
            SolverConfig {
                nx,
                ny,
                collision: Collision::Bgk { tau: 0.9 },
                body_force: [0.0; 2],
                sides: open,
                solid: solid.clone(),
                kernel: Kernel::AaPattern,
            },
        ),
        (
            "periodic with obstacles, BGK, forced",
            SolverConfig {
                nx,
                ny,
                collision: Collision::Bgk { tau: 0.6 },
                body_force: [2e-6, 1e-6],
                sides: Sides::periodic(),
                solid: solid.clone(),
                kernel: Kernel::AaPattern,
            },
        ),
        (
            "pressure bottom to top, periodic in x, TRT",
            SolverConfig {
                nx,
                ny,
                collision: Collision::Trt {
                    tau: 1.2,
                    magic: 0.25,
                },
                body_force: [0.0; 2],
                sides: vertical,
                solid,
                kernel: Kernel::AaPattern,
            },
        ),
    ]
}

/// Runs `f` in a pool of `threads` threads.
fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Asserts that two solvers hold bit-identical fluid populations and obstacle forces.
fn assert_bitwise_equal(a: &Solver<f64>, b: &Solver<f64>, what: &str) {
    let g = a.grid();
    for y in 0..g.ny {
        for x in 0..g.nx {
            if a.is_fluid(x, y) {
                assert_eq!(
                    a.populations(x, y),
                    b.populations(x, y),
                    "{what}, node ({x}, {y})"
                );
            }
        }
    }
    for k in 0..a.n_obstacles() {
        assert_eq!(
            a.obstacle_force(k),
            b.obstacle_force(k),
            "{what}: force on {k}"
        );
    }
}

fn initial(x: usize, y: usize) -> (f64, [f64; 2]) {
    let p = (3 * x + 5 * y) as f64 * 0.37;
    (
        1.0 + 1e-3 * p.sin(),
        [0.01 * p.cos(), 0.005 * (1.3 * p).sin()],
    )
}

fn compare<T: Real>(tol: f64) {
    for (name, cfg) in configs() {
        let mut fast = Solver::<T>::new(cfg.clone()).unwrap();
        let mut reference = Solver::<f64>::new(SolverConfig {
            kernel: Kernel::Reference,
            ..cfg
        })
        .unwrap();
        fast.initialize(initial);
        reference.initialize(initial);
        for steps in [1u64, 1, 40, 1] {
            fast.run(steps);
            reference.run(steps);
            let g = fast.grid();
            let mut worst = 0.0f64;
            for y in 0..g.ny {
                for x in 0..g.nx {
                    if !fast.is_fluid(x, y) {
                        continue;
                    }
                    let (a, b) = (fast.populations(x, y), reference.populations(x, y));
                    for i in 0..9 {
                        worst = worst.max((a[i] - b[i]).abs());
                    }
                }
            }
            assert!(
                worst < tol,
                "{name} ({}), after {} steps: max population difference {worst:e}",
                T::NAME,
                fast.steps()
            );
            for k in 0..fast.n_obstacles() {
                let (a, b) = (fast.obstacle_force(k), reference.obstacle_force(k));
                assert!(
                    (a[0] - b[0]).abs() < 10.0 * tol && (a[1] - b[1]).abs() < 10.0 * tol,
                    "{name}: force on obstacle {k}: {a:?} vs {b:?}"
                );
            }
        }
    }
}

/// f64: the two kernels differ only in the order of floating-point operations and in the
/// shifted storage; 43 steps of populations O(1) accumulate differences ~1e-15.
#[test]
fn aa_kernel_equals_reference_kernel_f64() {
    compare::<f64>(1e-13);
}

/// f32 storage of f − w: the deviations (~1e-2 here) keep ~7 digits, so populations agree
/// to ~1e-8 per step; 1e-6 bounds 43 steps of accumulated rounding.
#[test]
fn aa_kernel_f32_tracks_reference_kernel() {
    compare::<f32>(1e-6);
}

/// Fused pairs of steps (temporal blocking, one band of rows per thread) give bit-identical
/// populations and forces to single steps, for 1 to 4 threads (4 bands on 23 rows leaves
/// bands of 5–6 rows, including the periodic wrap between the first and last band).
#[test]
fn fused_double_steps_equal_single_steps_bitwise() {
    for (name, cfg) in configs() {
        let mut single = Solver::<f64>::new(cfg.clone()).unwrap();
        single.initialize(initial);
        single.run_unfused(30);
        for threads in 1..=4 {
            let fused = with_threads(threads, || {
                let mut s = Solver::<f64>::new(cfg.clone()).unwrap();
                s.initialize(initial);
                s.run(30);
                s
            });
            assert_bitwise_equal(&single, &fused, &format!("{name}, {threads} threads"));
        }
    }
}

/// Spans run through solid gaps (`set_span_gap_max`, used for dense granular assemblies):
/// the solid nodes are updated too, but nothing they compute reaches a fluid node, so every
/// fluid population and every force is bit-identical to the run whose spans hold fluid
/// nodes only, for every boundary kind and 1 to 3 threads (`run` takes single steps then).
#[test]
fn solid_gaps_in_spans_change_nothing() {
    for (name, cfg) in configs() {
        let mut exact = Solver::<f64>::new(cfg.clone()).unwrap();
        exact.initialize(initial);
        exact.run_unfused(43);
        for threads in 1..=3 {
            let merged = with_threads(threads, || {
                let mut s = Solver::<f64>::new(cfg.clone()).unwrap();
                s.set_span_gap_max(erosim::lbm::DENSE_SPAN_GAP_MAX).unwrap();
                assert!(s.kernel_nodes() > s.fluid_nodes(), "{name}: gaps merged");
                s.initialize(initial);
                s.run(43);
                s
            });
            assert_bitwise_equal(&exact, &merged, &format!("{name}, {threads} threads"));
        }
    }
}

/// On lattices with more than 2 048 periodic links a single step takes its side pass (the
/// periodic links, then the open nodes) row by row in parallel: the populations are
/// bit-identical whatever the thread count, and to the fused steps, whose side pass runs
/// row by row inside its wavefront. A periodic box, and a channel periodic in x with
/// pressure on the bottom and top (its open nodes follow the periodic links of their rows).
#[test]
fn parallel_side_pass_equals_serial_rows_bitwise() {
    let mut vertical = Sides::periodic();
    *vertical.get_mut(Side::Bottom) = SideCondition::Pressure { density: 1.001 };
    *vertical.get_mut(Side::Top) = SideCondition::Pressure { density: 0.999 };
    for (name, nx, ny, sides) in [
        ("periodic box 240 × 240", 240, 240, Sides::periodic()),
        (
            "periodic in x, 40 × 360, pressure below and above",
            40,
            360,
            vertical,
        ),
    ] {
        let cfg = SolverConfig {
            nx,
            ny,
            collision: Collision::Bgk { tau: 0.7 },
            body_force: [1e-6, 0.0],
            sides,
            solid: vec![erosim::lbm::FLUID; nx * ny],
            kernel: Kernel::AaPattern,
        };
        let run = |threads: usize, fused: bool| {
            with_threads(threads, || {
                let mut s = Solver::<f64>::new(cfg.clone()).unwrap();
                s.initialize(initial);
                if fused {
                    s.run(20);
                } else {
                    s.run_unfused(20);
                }
                s
            })
        };
        let one = run(1, false);
        for (threads, fused) in [(2, false), (3, false), (2, true)] {
            let other = run(threads, fused);
            assert_bitwise_equal(
                &one,
                &other,
                &format!("{name}, {threads} threads, fused {fused}"),
            );
        }
    }
}
