//! The engine's rules on hand-built cases, and the fast kernel against the plain one.

use super::*;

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
