//! The reference kernel: two lattices, pull streaming, the collision written from the
//! textbook formulas in f64. The fast kernel is tested equal to it.

use super::layout::Layout;
use super::Solver;
use crate::lbm::lattice::{C, OPP, W};
use crate::lbm::real::Real;

impl<T: Real> Solver<T> {
    /// The plain reference step: pull from `f`, collide with the textbook formulas in f64,
    /// store into `f_next`, swap.
    pub(super) fn stream_collide_reference(&mut self) {
        let g = self.grid;
        let (wp, wm) = self.collision.omegas();
        let force = self.body_force;
        for &(start, len) in &self.spans {
            for cell in start as usize..(start + len) as usize {
                let f: [f64; 9] = std::array::from_fn(|i| {
                    self.f[Layout::Pull.incoming(&g, cell, i)].to_f64() + W[i]
                });
                let out = reference_collision(&f, wp, wm, force);
                for i in 0..9 {
                    self.f_next[i * g.len + cell] = T::from_f64(out[i] - W[i]);
                }
            }
        }
        std::mem::swap(&mut self.f, &mut self.f_next);
    }
}

/// Textbook TRT collision with Guo forcing on full populations (BGK when ω⁺ = ω⁻), written
/// independently of the fast kernel so the two can be checked against each other.
pub fn reference_collision(f: &[f64; 9], wp: f64, wm: f64, force: [f64; 2]) -> [f64; 9] {
    let rho: f64 = f.iter().sum();
    let mut u = [0.0; 2];
    for i in 0..9 {
        for a in 0..2 {
            u[a] += f[i] * C[i][a] as f64;
        }
    }
    for a in 0..2 {
        u[a] = (u[a] + 0.5 * force[a]) / rho;
    }
    let feq: [f64; 9] = std::array::from_fn(|i| {
        let cu = C[i][0] as f64 * u[0] + C[i][1] as f64 * u[1];
        let usq = u[0] * u[0] + u[1] * u[1];
        W[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
    });
    let src: [f64; 9] = std::array::from_fn(|i| {
        let c = [C[i][0] as f64, C[i][1] as f64];
        let cu = c[0] * u[0] + c[1] * u[1];
        W[i] * (((c[0] - u[0]) * 3.0 + 9.0 * cu * c[0]) * force[0]
            + ((c[1] - u[1]) * 3.0 + 9.0 * cu * c[1]) * force[1])
    });
    std::array::from_fn(|i| {
        let j = OPP[i];
        let (fp, fm) = (0.5 * (f[i] + f[j]), 0.5 * (f[i] - f[j]));
        let (ep, em) = (0.5 * (feq[i] + feq[j]), 0.5 * (feq[i] - feq[j]));
        let (sp, sm) = (0.5 * (src[i] + src[j]), 0.5 * (src[i] - src[j]));
        f[i] - wp * (fp - ep) - wm * (fm - em) + (1.0 - 0.5 * wp) * sp + (1.0 - 0.5 * wm) * sm
    })
}
