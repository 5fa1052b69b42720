//! Macroscopic fields from the populations, all local (no finite differences), lattice
//! units:
//!
//! * density ρ = Σ f_i, pressure p = c_s² ρ;
//! * velocity u = (Σ f_i c_i + F/2)/ρ (Guo forcing);
//! * strain rate from the non-equilibrium second moment (Krüger et al. 2017, Eq. 8.13 with
//!   the forcing correction of §6.5): S = −(Π^neq + ½(uF + Fu)) / (2 ρ c_s² τ⁺),
//!   Π^neq = Σ (f_i − f_i^eq) c_i c_i;
//! * viscous dissipation density Φ = 2 μ S:S with μ = ρ ν, ν = c_s²(τ⁺ − ½).

use rayon::prelude::*;

use super::collide::equilibrium_shifted;
use super::lattice::{C, W};
use super::real::Real;
use super::solver::Solver;

/// Moments of one node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeMoments {
    pub rho: f64,
    pub u: [f64; 2],
    /// Strain-rate tensor (S_xx, S_xy, S_yy).
    pub strain: [f64; 3],
    /// Viscous dissipation density 2 ρ ν S:S.
    pub dissipation: f64,
}

/// Moments of the full populations `f` under body force `force`, with relaxation time τ⁺.
pub fn node_moments(f: &[f64; 9], force: [f64; 2], tau: f64) -> NodeMoments {
    let rho: f64 = f.iter().sum();
    let mut j = [0.0; 2];
    for i in 0..9 {
        j[0] += f[i] * C[i][0] as f64;
        j[1] += f[i] * C[i][1] as f64;
    }
    let u = [(j[0] + 0.5 * force[0]) / rho, (j[1] + 0.5 * force[1]) / rho];
    let geq = equilibrium_shifted(rho, u);
    let mut pi = [0.0; 3];
    for i in 0..9 {
        let neq = f[i] - (geq[i] + W[i]);
        let (cx, cy) = (C[i][0] as f64, C[i][1] as f64);
        pi[0] += neq * cx * cx;
        pi[1] += neq * cx * cy;
        pi[2] += neq * cy * cy;
    }
    pi[0] += u[0] * force[0];
    pi[1] += 0.5 * (u[0] * force[1] + u[1] * force[0]);
    pi[2] += u[1] * force[1];
    let k = -1.0 / (2.0 * rho * (1.0 / 3.0) * tau);
    let strain = [k * pi[0], k * pi[1], k * pi[2]];
    let nu = (tau - 0.5) / 3.0;
    let ss = strain[0] * strain[0] + 2.0 * strain[1] * strain[1] + strain[2] * strain[2];
    NodeMoments {
        rho,
        u,
        strain,
        dissipation: 2.0 * rho * nu * ss,
    }
}

/// Macroscopic fields over the interior nodes, row-major (x fastest), lattice units.
/// Solid nodes hold ρ = 1 (reference), u = 0, S = 0, Φ = 0 and `fluid = false`.
#[derive(Clone, Debug, Default)]
pub struct Fields {
    pub nx: usize,
    pub ny: usize,
    pub rho: Vec<f64>,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub strain: Vec<[f64; 3]>,
    pub dissipation: Vec<f64>,
    pub fluid: Vec<bool>,
}

impl Fields {
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> usize {
        y * self.nx + x
    }

    /// Largest |u| over the fluid nodes (lattice units; × √3 is the Mach number).
    pub fn max_speed(&self) -> f64 {
        (0..self.ux.len())
            .filter(|&k| self.fluid[k])
            .map(|k| self.ux[k].hypot(self.uy[k]))
            .fold(0.0, f64::max)
    }
}

impl<T: Real> Solver<T> {
    /// Moments of interior node (x, y).
    pub fn moments(&self, x: usize, y: usize) -> NodeMoments {
        node_moments(
            &self.populations(x, y),
            self.body_force(),
            self.collision().tau(),
        )
    }

    /// All macroscopic fields (parallel over rows, deterministic).
    pub fn fields(&self) -> Fields {
        let (nx, ny) = (self.grid().nx, self.grid().ny);
        let rows: Vec<Vec<(bool, NodeMoments)>> = (0..ny)
            .into_par_iter()
            .map(|y| {
                (0..nx)
                    .map(|x| {
                        if self.is_fluid(x, y) {
                            (true, self.moments(x, y))
                        } else {
                            (
                                false,
                                NodeMoments {
                                    rho: 1.0,
                                    u: [0.0; 2],
                                    strain: [0.0; 3],
                                    dissipation: 0.0,
                                },
                            )
                        }
                    })
                    .collect()
            })
            .collect();
        let mut out = Fields {
            nx,
            ny,
            ..Default::default()
        };
        for row in rows {
            for (fluid, m) in row {
                out.fluid.push(fluid);
                out.rho.push(m.rho);
                out.ux.push(m.u[0]);
                out.uy.push(m.u[1]);
                out.strain.push(m.strain);
                out.dissipation.push(m.dissipation);
            }
        }
        out
    }

    /// Total mass Σ ρ over fluid nodes (lattice units), summed row by row in a fixed order.
    pub fn total_mass(&self) -> f64 {
        let (nx, ny) = (self.grid().nx, self.grid().ny);
        let rows: Vec<f64> = (0..ny)
            .into_par_iter()
            .map(|y| {
                (0..nx)
                    .filter(|&x| self.is_fluid(x, y))
                    .map(|x| self.populations(x, y).iter().sum::<f64>())
                    .sum()
            })
            .collect();
        rows.iter().sum()
    }
}
