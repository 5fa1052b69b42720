//! Helpers shared by the test binaries (each includes this module with `mod common;` and
//! uses what it needs).
#![allow(dead_code)]

use erosim::lbm::{Collision, Solver, SolverConfig, FLUID};
use erosim::units::Units;

/// The `erosim` binary of this build.
pub fn erosim() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("erosim").unwrap()
}

/// `erosim run SCENARIO --out OUT -q` plus `extra` arguments.
pub fn run_quiet(
    scenario: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> assert_cmd::assert::Assert {
    erosim()
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("-q")
        .args(extra)
        .assert()
}

/// A solid map of `nx` × `ny` nodes with disks (centre x, y and radius, lattice units):
/// disk k owns the nodes strictly inside it.
pub fn disk_map(nx: usize, ny: usize, disks: &[(f64, f64, f64)]) -> Vec<u32> {
    let mut solid = vec![FLUID; nx * ny];
    for (k, &(cx, cy, r)) in disks.iter().enumerate() {
        for y in 0..ny {
            for x in 0..nx {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy < r * r {
                    solid[y * nx + x] = k as u32;
                }
            }
        }
    }
    solid
}

/// A fully periodic BGK fluid (τ = 0.8) of `nx` × `ny` nodes at rest.
pub fn periodic_fluid_at_rest(nx: usize, ny: usize) -> Solver<f64> {
    let mut f =
        Solver::<f64>::new(SolverConfig::periodic(nx, ny, Collision::Bgk { tau: 0.8 })).unwrap();
    f.initialize(|_, _| (1.0, [0.0, 0.0]));
    f
}

/// Water on a lattice of h = 0.1 mm at τ = 0.8.
pub fn water_units() -> Units {
    Units {
        h: 1e-4,
        dt: Units::dt_from_tau(1e-4, 1e-6, 0.8),
        rho0: 1000.0,
    }
}
