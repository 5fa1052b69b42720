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

use super::boundary::Side;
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

    /// Area weight of interior node (x, y) in integrals over the fluid: ½ on a pressure or
    /// velocity side (those nodes sit on the boundary of the domain), 1 elsewhere.
    pub fn node_weight(&self, x: usize, y: usize) -> f64 {
        let (nx, ny) = (self.grid().nx, self.grid().ny);
        let open = |s: Side| self.sides().get(s).is_open();
        let on_open = (x == 0 && open(Side::Left))
            || (x == nx - 1 && open(Side::Right))
            || (y == 0 && open(Side::Bottom))
            || (y == ny - 1 && open(Side::Top));
        if on_open {
            0.5
        } else {
            1.0
        }
    }

    /// Fluid boundary nodes (fluid nodes with at least one bounce-back link into an
    /// obstacle, a grain or a wall), row-major over the interior.
    pub fn fluid_boundary_mask(&self) -> Vec<bool> {
        let nx = self.grid().nx;
        let mut mask = vec![false; nx * self.grid().ny];
        for l in self.bounce_links() {
            let (x, y) = self.grid().coords(l.cell as usize);
            mask[y as usize * nx + x as usize] = true;
        }
        mask
    }

    /// The volume integrals of the energy budget, one pass over the fluid (parallel over
    /// rows, summed in a fixed order): lattice units, nodes weighted by [`Self::node_weight`].
    pub fn energy_sums(&self) -> EnergySums {
        let (nx, ny) = (self.grid().nx, self.grid().ny);
        let boundary = self.fluid_boundary_mask();
        let (force, tau) = (self.body_force(), self.collision().tau());
        let rows: Vec<EnergySums> = (0..ny)
            .into_par_iter()
            .map(|y| {
                let mut s = EnergySums::default();
                for x in 0..nx {
                    if !self.is_fluid(x, y) {
                        continue;
                    }
                    let a = self.node_weight(x, y);
                    let m = node_moments(&self.populations(x, y), force, tau);
                    s.dissipation += a * m.dissipation;
                    if boundary[y * nx + x] {
                        s.boundary_dissipation += a * m.dissipation;
                    }
                    s.kinetic += a * 0.5 * m.rho * (m.u[0] * m.u[0] + m.u[1] * m.u[1]);
                    s.body_force_power += a * (force[0] * m.u[0] + force[1] * m.u[1]);
                    s.compression += a * compression_energy(m.rho);
                }
                s
            })
            .collect();
        rows.iter().fold(EnergySums::default(), |a, r| EnergySums {
            dissipation: a.dissipation + r.dissipation,
            boundary_dissipation: a.boundary_dissipation + r.boundary_dissipation,
            kinetic: a.kinetic + r.kinetic,
            body_force_power: a.body_force_power + r.body_force_power,
            compression: a.compression + r.compression,
        })
    }

    /// Sums over the fluid nodes of node column `x` (lattice units, each node standing for
    /// a length h of the column).
    pub fn column_flux(&self, x: usize) -> ColumnFlux {
        let (force, tau) = (self.body_force(), self.collision().tau());
        let mut c = ColumnFlux::default();
        for y in 0..self.grid().ny {
            if !self.is_fluid(x, y) {
                continue;
            }
            let m = node_moments(&self.populations(x, y), force, tau);
            let p = (m.rho - 1.0) / 3.0;
            c.nodes += 1;
            c.flow_rate += m.u[0];
            c.density += m.rho;
            c.pressure_work += p * m.u[0];
            c.kinetic_flux += 0.5 * m.rho * (m.u[0] * m.u[0] + m.u[1] * m.u[1]) * m.u[0];
        }
        c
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

/// Isothermal compression energy density of the lattice fluid, c_s² (ρ ln ρ − ρ + 1)
/// (reference density 1): the free energy whose change absorbs the pressure work p ∇·u of
/// a weakly compressible fluid; ≈ c_s² (ρ − 1)²/2.
pub fn compression_energy(rho: f64) -> f64 {
    (rho * rho.ln() - rho + 1.0) / 3.0
}

/// Volume integrals of the energy budget, lattice units (sums over fluid nodes of
/// per-node densities, each node an area h²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergySums {
    /// Σ 2 ρ ν S:S: viscous dissipation P_V.
    pub dissipation: f64,
    /// The same over the fluid boundary nodes only: P_V^FB.
    pub boundary_dissipation: f64,
    /// Σ ½ ρ |u|²: kinetic energy E_k.
    pub kinetic: f64,
    /// Σ F·u: power of the body force.
    pub body_force_power: f64,
    /// Σ c_s² (ρ ln ρ − ρ + 1): compression energy.
    pub compression: f64,
}

/// Sums over the fluid nodes of one column of nodes (lattice units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ColumnFlux {
    pub nodes: usize,
    /// Σ u_x: flow rate.
    pub flow_rate: f64,
    /// Σ ρ.
    pub density: f64,
    /// Σ p u_x with the gauge pressure p = c_s² (ρ − 1): pressure work through the column.
    pub pressure_work: f64,
    /// Σ ½ ρ |u|² u_x: kinetic energy carried through the column.
    pub kinetic_flux: f64,
}

impl ColumnFlux {
    /// Mean gauge pressure over the column (lattice units); NaN without fluid nodes.
    pub fn mean_pressure(&self) -> f64 {
        if self.nodes == 0 {
            f64::NAN
        } else {
            (self.density / self.nodes as f64 - 1.0) / 3.0
        }
    }
}
