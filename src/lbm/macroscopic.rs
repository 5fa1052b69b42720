//! Macroscopic fields from the populations, all local (no finite differences), lattice
//! units:
//!
//! * density ρ = Σ f_i, pressure p = c_s² ρ;
//! * velocity u = (Σ f_i c_i + F/2)/ρ (Guo forcing);
//! * strain rate from the non-equilibrium second moment (Krüger et al. 2017, Eq. 8.13 with
//!   the forcing correction of §6.5): S = −(Π^neq + ½(uF + Fu)) / (2 ρ c_s² τ⁺),
//!   Π^neq = Σ (f_i − f_i^eq) c_i c_i;
//! * viscous dissipation density Φ: the energy the relaxation takes from the node's
//!   non-equilibrium per step, see [`collision_dissipation`];
//! * and the strain-rate estimate of the same, Φ_S = 2 μ S:S with μ = ρ ν, ν = c_s²(τ⁺ − ½).

use rayon::prelude::*;

use super::boundary::Side;
use super::collide::{equilibrium_shifted, Collision};
use super::lattice::{C, W};
use super::real::Real;
use super::solver::Solver;

#[cfg(test)]
mod tests {
    /// [`super::RowSums`], fed block by block, gives exactly [`super::lane_sum`]'s sum of the
    /// whole row (the energy pass's figures do not depend on the block size), for rows
    /// shorter than a block, of whole blocks, and with every remainder mod 4.
    #[test]
    fn row_sums_by_block_equal_the_lane_sum_of_the_row() {
        use super::{lane_sum, RowSums, ENERGY_BLOCK};
        for nx in [1, 3, 4, 5, 63, 64, 65, 66, 127, 128, 131, 1128] {
            let rows: [Vec<f64>; 7] = std::array::from_fn(|m| {
                (0..nx)
                    .map(|x| {
                        ((x * 7 + m * 13) as f64 * 0.618).sin() * 10f64.powi((x % 5) as i32 - 2)
                    })
                    .collect()
            });
            let mut sums = RowSums::new(nx);
            let mut x0 = 0;
            while x0 < nx {
                let len = ENERGY_BLOCK.min(nx - x0);
                let mut t = [[0.0; ENERGY_BLOCK]; 7];
                for m in 0..7 {
                    t[m][..len].copy_from_slice(&rows[m][x0..x0 + len]);
                }
                sums.add_block(&t, x0, len);
                x0 += len;
            }
            let got = sums.totals();
            for m in 0..7 {
                assert_eq!(
                    got[m].to_bits(),
                    lane_sum(&rows[m]).to_bits(),
                    "nx = {nx}, sum {m}"
                );
            }
        }
    }

    /// The series of the compression energy matches the closed form within its bound.
    #[test]
    fn compression_energy_series_matches_the_logarithm() {
        for rho in [0.9, 0.951, 0.99, 0.999, 1.0001, 1.01, 1.049, 1.1] {
            let exact: f64 = (rho * f64::ln(rho) - rho + 1.0) / 3.0;
            let got = super::compression_energy(rho);
            let d: f64 = rho - 1.0;
            // Remainder ≤ Σ_{n≥7} |d|ⁿ/(n(n−1)) ≤ |d|⁷/(42 (1 − |d|)), over d²/2; plus the
            // round-off of the closed form itself, which cancels O(1) terms: ~4ε/d².
            let bound = d.abs().powi(5) / (21.0 * (1.0 - d.abs())) + 4.0 * f64::EPSILON / (d * d);
            assert!(
                (got / exact - 1.0).abs() < bound,
                "ρ = {rho}: {got} vs {exact}"
            );
        }
        assert_eq!(super::compression_energy(1.0), 0.0);
    }

    /// The equilibrium's transport of E_q is c_s²ρ(ρ − 1)u + ρ²|u|²u to round-off: the
    /// populations' own sum c_s²/2 Σ c_i (g_i^eq)²/w_i against the closed form, over
    /// densities and velocities beyond any run's (|ρ − 1| ≤ 0.1, |u| ≤ 0.3, any direction).
    /// A wrong weight or a missing (c·u)³ term would miss by O(|u|³).
    #[test]
    fn equilibrium_transport_is_the_populations_flux() {
        use super::super::collide::equilibrium_shifted;
        use super::super::lattice::{C, W};
        for k in 0..200 {
            let t = k as f64;
            let rho = 1.0 + 0.1 * (0.37 * t).sin();
            let (speed, angle) = (0.3 * (0.11 * t).cos().abs(), 0.73 * t);
            let u = [speed * angle.cos(), speed * angle.sin()];
            let g = equilibrium_shifted(rho, u);
            let mut flux = [0.0; 2];
            for i in 0..9 {
                for (a, f) in flux.iter_mut().enumerate() {
                    *f += C[i][a] as f64 * g[i] * g[i] / W[i] / 6.0;
                }
            }
            for (a, n) in [[1.0, 0.0], [0.0, 1.0]].into_iter().enumerate() {
                let [kinetic, compression] = super::equilibrium_transport(rho, u, n);
                let closed = (rho - 1.0) / 3.0 * u[a] + kinetic + compression;
                assert!(
                    (flux[a] - closed).abs() < 1e-15,
                    "ρ = {rho}, u = {u:?}: {} vs {closed}",
                    flux[a]
                );
            }
        }
    }
}

/// Moments of one node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeMoments {
    pub rho: f64,
    pub u: [f64; 2],
    /// Strain-rate tensor (S_xx, S_xy, S_yy).
    pub strain: [f64; 3],
    /// Viscous dissipation density: what the collision dissipates ([`collision_dissipation`]).
    pub dissipation: f64,
    /// Its strain-rate estimate 2 ρ ν S:S.
    pub strain_dissipation: f64,
}

/// Viscous dissipation of one node per step (lattice units): what the relaxation
/// f_i → f_i − ω⁺ f_i^neq+ − ω⁻ f_i^neq− (TRT; BGK has ω⁺ = ω⁻) takes from the quadratic
/// energy c_s²/2 Σ_i f_i²/w_i of the non-equilibrium,
///
///   Φ = c_s²/2 Σ_i [ω⁺(2 − ω⁺) (f_i^neq+)² + ω⁻(2 − ω⁻) (f_i^neq−)²] / w_i  ≥ 0.
///
/// Why this and not only 2μS:S: streaming and bounce-back only move populations, so they
/// keep Σ f²/w, and c_s²/2 Σ f²/w = const + ½ρ|u|² + c_s²(ρ − 1)²/2 + O(u⁴) is the kinetic
/// plus compression energy; the collisions are where it is lost. For the hydrodynamic
/// non-equilibrium, Φ = 2μS:S exactly (D2Q9 fourth-moment isotropy); next to staircase
/// boundaries the non-hydrodynamic part of f^neq dissipates too, which the strain rate
/// misses (docs/validation.md, "Energy budget": 9 % of P_V at 8 cells per grain diameter).
/// The cross terms of the relaxation with the equilibrium are left out: the odd one is the
/// Guo forcing's (the non-equilibrium carries momentum −F/2), the even one, −ρ uu:S to
/// leading order, is the advection of kinetic energy (it integrates to the kinetic energy
/// flux through the boundaries), not dissipation.
/// (`rho`, `u` the node's density and velocity, u with Guo's half-force shift.) Unrolled
/// over the four pairs of opposite directions, so the pass over the fluid vectorises.
#[inline]
pub fn collision_dissipation(
    g: &[f64; 9],
    rho: f64,
    u: [f64; 2],
    omega_plus: f64,
    omega_minus: f64,
) -> f64 {
    let (kp, km) = (
        omega_plus * (2.0 - omega_plus),
        omega_minus * (2.0 - omega_minus),
    );
    let usq = 1.5 * (u[0] * u[0] + u[1] * u[1]);
    // Pair (i, ī) with c_ī = −c_i and weight w: f^neq+ = ½(g_i + g_ī) − w ρ (1 + 4.5 (c·u)²
    // − 1.5 u²), f^neq− = ±(½(g_i − g_ī) − 3 w ρ c·u); both members count.
    // 1/w as exact constants (9/4, 9, 36): no divisions in the loop.
    let pair = |gi: f64, go: f64, w: f64, inv_w: f64, cu: f64| {
        let p = 0.5 * (gi + go) - w * rho * (1.0 + 4.5 * cu * cu - usq);
        let m = 0.5 * (gi - go) - 3.0 * w * rho * cu;
        2.0 * (kp * p * p + km * m * m) * inv_w
    };
    let (wa, wd) = (W[1], W[5]);
    let n0 = g[0] - W[0] * rho * (1.0 - usq);
    let s = kp * n0 * n0 * 2.25
        + pair(g[1], g[3], wa, 9.0, u[0])
        + pair(g[2], g[4], wa, 9.0, u[1])
        + pair(g[5], g[7], wd, 36.0, u[0] + u[1])
        + pair(g[6], g[8], wd, 36.0, u[1] - u[0]);
    s * (1.0 / 6.0)
}

/// Moments of the full populations `f` under body force `force` with `collision`.
pub fn node_moments(f: &[f64; 9], force: [f64; 2], collision: Collision) -> NodeMoments {
    let tau = collision.tau();
    let (wp, wm) = collision.omegas();
    let rho: f64 = f.iter().sum();
    let mut j = [0.0; 2];
    for i in 0..9 {
        j[0] += f[i] * C[i][0] as f64;
        j[1] += f[i] * C[i][1] as f64;
    }
    let u = [(j[0] + 0.5 * force[0]) / rho, (j[1] + 0.5 * force[1]) / rho];
    let strain = strain_rate(f, rho, u, force, tau);
    let nu = (tau - 0.5) / 3.0;
    let ss = strain[0] * strain[0] + 2.0 * strain[1] * strain[1] + strain[2] * strain[2];
    NodeMoments {
        rho,
        u,
        strain,
        dissipation: collision_dissipation(f, rho, u, wp, wm),
        strain_dissipation: 2.0 * rho * nu * ss,
    }
}

/// The strain rate (S_xx, S_xy, S_yy) of one node from its non-equilibrium second moment
/// (the module's comment), `rho` and `u` its density and Guo-shifted velocity.
#[inline(always)]
pub fn strain_rate(f: &[f64; 9], rho: f64, u: [f64; 2], force: [f64; 2], tau: f64) -> [f64; 3] {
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
    [k * pi[0], k * pi[1], k * pi[2]]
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
    /// Viscous dissipation density (lattice units, [`collision_dissipation`]).
    pub dissipation: Vec<f64>,
    /// Its strain-rate estimate 2ρνS:S.
    pub strain_dissipation: Vec<f64>,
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
        node_moments(&self.populations(x, y), self.body_force(), self.collision())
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
                                    strain_dissipation: 0.0,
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
                out.strain_dissipation.push(m.strain_dissipation);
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

    /// The volume integrals of the energy budget, one pass over the fluid (parallel over
    /// rows, summed in a fixed order): lattice units, nodes weighted by [`Self::node_weight`].
    /// The moments are those of [`node_moments`], computed from the raw moments with the
    /// D2Q9 identity Σ f_i^eq c_i c_i = ρ (c_s² I + u u).
    pub fn energy_sums(&self) -> EnergySums {
        let (nx, ny) = (self.grid().nx, self.grid().ny);
        let force = self.body_force();
        let tau = self.collision().tau();
        let (wp, wm) = self.collision().omegas();
        let nu = (tau - 0.5) / 3.0;
        let open = |s: Side| self.sides().get(s).is_open();
        let (left, right) = (open(Side::Left), open(Side::Right));
        let rows: Vec<EnergySums> = (0..ny)
            .into_par_iter()
            .map(|y| {
                let f = self.row_populations(y);
                let solid = &self.solid_map()[y * nx..(y + 1) * nx];
                // The row's fluid boundary nodes (fluid nodes with at least one bounce-back
                // link into an obstacle, a grain or a wall), from its own links.
                let mut fb = vec![false; nx];
                for l in self.row_bounce_links(y) {
                    fb[self.grid().coords(l.cell as usize).0 as usize] = true;
                }
                let row_weight =
                    if (y == 0 && open(Side::Bottom)) || (y == ny - 1 && open(Side::Top)) {
                        0.5
                    } else {
                        1.0
                    };
                let mut sums = RowSums::new(nx);
                // Blocks of nodes into local arrays: no output can alias an input, so the
                // per-node loop vectorises.
                // The block's populations and weights first (plain copies), then the terms
                // from local arrays only; a short last block leaves stale entries beyond
                // `len`, computed and not summed.
                let mut t = [[0.0; ENERGY_BLOCK]; 7];
                let mut gb = [[0.0; ENERGY_BLOCK]; 9];
                let (mut wb, mut wfbb) = ([0.0; ENERGY_BLOCK], [0.0; ENERGY_BLOCK]);
                let mut x0 = 0;
                while x0 < nx {
                    let len = ENERGY_BLOCK.min(nx - x0);
                    for (i, (gi, fi)) in gb.iter_mut().zip(f.iter()).enumerate() {
                        for (a, b) in gi[..len].iter_mut().zip(&fi[x0..x0 + len]) {
                            *a = b.to_f64() + W[i];
                        }
                    }
                    for k in 0..len {
                        let x = x0 + k;
                        // Area weights, 0 on solid nodes, and the same on fluid boundary
                        // nodes only.
                        let edge = (x == 0 && left) || (x == nx - 1 && right);
                        let w = if solid[x] == super::FLUID {
                            if edge {
                                0.5
                            } else {
                                row_weight
                            }
                        } else {
                            0.0
                        };
                        wb[k] = w;
                        wfbb[k] = if fb[x] { w } else { 0.0 };
                    }
                    for k in 0..ENERGY_BLOCK {
                        let g: [f64; 9] = std::array::from_fn(|i| gb[i][k]);
                        let terms = node_energy_terms(&g, wb[k], wfbb[k], force, nu, tau, wp, wm);
                        for m in 0..7 {
                            t[m][k] = terms[m];
                        }
                    }
                    sums.add_block(&t, x0, len);
                    x0 += len;
                }
                let [dissipation, boundary_dissipation, strain_dissipation, kinetic, body_force_power, compression, equilibrium_energy] =
                    sums.totals();
                EnergySums {
                    dissipation,
                    boundary_dissipation,
                    strain_dissipation,
                    kinetic,
                    body_force_power,
                    compression,
                    equilibrium_energy,
                }
            })
            .collect();
        rows.iter().fold(EnergySums::default(), |a, r| EnergySums {
            dissipation: a.dissipation + r.dissipation,
            boundary_dissipation: a.boundary_dissipation + r.boundary_dissipation,
            strain_dissipation: a.strain_dissipation + r.strain_dissipation,
            kinetic: a.kinetic + r.kinetic,
            body_force_power: a.body_force_power + r.body_force_power,
            compression: a.compression + r.compression,
            equilibrium_energy: a.equilibrium_energy + r.equilibrium_energy,
        })
    }

    /// Sums over the fluid nodes of node column `x` (lattice units, each node standing for
    /// a length h of the column).
    pub fn column_flux(&self, x: usize) -> ColumnFlux {
        let force = self.body_force();
        let tau = self.collision().tau();
        let nu = (tau - 0.5) / 3.0;
        let ny = self.grid().ny;
        // The column's populations first (strided loads), then each node's terms from local
        // arrays (the loop vectorises), then the sums over the fluid nodes in row order.
        let mut g = vec![[0.0f64; 9]; ny];
        for (y, gy) in g.iter_mut().enumerate() {
            *gy = self.populations(x, y);
        }
        let terms: Vec<[f64; 8]> = g
            .iter()
            .map(|g| {
                let rho: f64 = g.iter().sum();
                let (mut jx, mut jy) = (0.0, 0.0);
                for i in 1..9 {
                    jx += g[i] * C[i][0] as f64;
                    jy += g[i] * C[i][1] as f64;
                }
                // Guo's half-force correction, as in `node_moments`.
                let u = [(jx + 0.5 * force[0]) / rho, (jy + 0.5 * force[1]) / rho];
                let p = (rho - 1.0) / 3.0;
                let [kinetic, compression] = equilibrium_transport(rho, u, [1.0, 0.0]);
                // (σ'·u)_x with σ' = 2ρν S, S from the non-equilibrium.
                let s = strain_rate(g, rho, u, force, tau);
                [
                    u[0],
                    rho,
                    p * u[0],
                    0.5 * rho * (u[0] * u[0] + u[1] * u[1]) * u[0],
                    compression_energy(rho) * u[0],
                    kinetic,
                    compression,
                    2.0 * rho * nu * (s[0] * u[0] + s[1] * u[1]),
                ]
            })
            .collect();
        let mut c = ColumnFlux::default();
        for (y, t) in terms.iter().enumerate() {
            if !self.is_fluid(x, y) {
                continue;
            }
            c.nodes += 1;
            c.flow_rate += t[0];
            c.density += t[1];
            c.pressure_work += t[2];
            c.kinetic_flux += t[3];
            c.compression_flux += t[4];
            c.equilibrium_kinetic_flux += t[5];
            c.equilibrium_compression_flux += t[6];
            c.viscous_work += t[7];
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

/// Nodes per block of the energy pass: a multiple of [`lane_sum`]'s four lanes.
const ENERGY_BLOCK: usize = 64;

/// The seven per-node terms of [`Solver::energy_sums`] at a node of populations `g` with
/// area weight `w` (0 on solid nodes) and `wfb` on fluid boundary nodes: the collisions'
/// dissipation, the same on boundary nodes, the strain dissipation, E_k, the body force's
/// power, the compression energy and the equilibrium's energy. Branch-free (a solid node
/// gets 0 and ρ read as 1), so the pass vectorises like the collision kernel.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn node_energy_terms(
    g: &[f64; 9],
    w: f64,
    wfb: f64,
    force: [f64; 2],
    nu: f64,
    tau: f64,
    wp: f64,
    wm: f64,
) -> [f64; 7] {
    let fluid = w > 0.0;
    let r = if fluid { g.iter().sum() } else { 1.0 };
    // Moments with C = [0,0],[1,0],[0,1],[-1,0],[0,-1],[1,1],[-1,1],[-1,-1],[1,-1].
    let d = [g[5] - g[7], g[6] - g[8]];
    let jx = g[1] - g[3] + d[0] - d[1];
    let jy = g[2] - g[4] + d[0] + d[1];
    let diag = g[5] + g[6] + g[7] + g[8];
    let (pxx, pyy) = (g[1] + g[3] + diag, g[2] + g[4] + diag);
    let pxy = g[5] - g[6] + g[7] - g[8];
    let inv = 1.0 / r;
    let u = [(jx + 0.5 * force[0]) * inv, (jy + 0.5 * force[1]) * inv];
    // Π^neq + ½(uF + Fu), as in `node_moments`.
    let pi = [
        pxx - r * (1.0 / 3.0 + u[0] * u[0]) + u[0] * force[0],
        pxy - r * u[0] * u[1] + 0.5 * (u[0] * force[1] + u[1] * force[0]),
        pyy - r * (1.0 / 3.0 + u[1] * u[1]) + u[1] * force[1],
    ];
    // 2 ρ ν S:S with S = −Π/(2 ρ c_s² τ).
    let strain =
        (pi[0] * pi[0] + 2.0 * pi[1] * pi[1] + pi[2] * pi[2]) * (4.5 * nu / (tau * tau)) * inv;
    let density = collision_dissipation(g, r, u, wp, wm);
    // Selects, not products: a solid node's populations are not meaningful.
    let pick = |v: f64| if fluid { w * v } else { 0.0 };
    let usq = u[0] * u[0] + u[1] * u[1];
    let dr = r - 1.0;
    [
        pick(density),
        if fluid { wfb * density } else { 0.0 },
        pick(strain),
        pick(0.5 * r * usq),
        pick(force[0] * u[0] + force[1] * u[1]),
        pick(compression_energy(r)),
        pick(0.5 * r * r * usq + dr * dr / 6.0),
    ]
}

/// Seven row sums kept as [`lane_sum`] keeps one, block by block: four lanes over the
/// row's whole groups of four nodes, in order, and the last nx mod 4 nodes apart, so the
/// sums are those of `lane_sum` over the whole row, whatever the block size.
struct RowSums {
    lanes: [[f64; 4]; 7],
    rest: [[f64; 3]; 7],
    /// The row's nodes in whole groups of four (nx − nx mod 4).
    grouped: usize,
    nx: usize,
}

impl RowSums {
    /// Nothing summed yet, for a row of `nx` nodes.
    fn new(nx: usize) -> Self {
        RowSums {
            lanes: [[0.0; 4]; 7],
            rest: [[0.0; 3]; 7],
            grouped: nx - nx % 4,
            nx,
        }
    }

    /// Adds `t[m][..len]`, the terms of nodes `x0..x0 + len` of the row (`x0` a multiple
    /// of four): the grouped nodes four at a time, lane by lane (the loop vectorises, each
    /// lane summed in node order), then the rest.
    fn add_block(&mut self, t: &[[f64; ENERGY_BLOCK]; 7], x0: usize, len: usize) {
        debug_assert_eq!(x0 % 4, 0);
        let grouped = self.grouped.clamp(x0, x0 + len) - x0;
        for (m, tm) in t.iter().enumerate() {
            let lanes = &mut self.lanes[m];
            for c in tm[..grouped].chunks_exact(4) {
                for (l, v) in lanes.iter_mut().zip(c) {
                    *l += v;
                }
            }
            for (k, v) in tm[grouped..len].iter().enumerate() {
                self.rest[m][x0 + grouped + k - self.grouped] = *v;
            }
        }
    }

    /// The seven sums, each (l₀ + l₁) + (l₂ + l₃) + the rest, as [`lane_sum`].
    fn totals(&self) -> [f64; 7] {
        std::array::from_fn(|m| {
            let l = &self.lanes[m];
            let rest: f64 = self.rest[m][..self.nx - self.grouped].iter().sum();
            (l[0] + l[1]) + (l[2] + l[3]) + rest
        })
    }
}

/// Σ v in a fixed order over four interleaved partial sums (a vectorisable reduction whose
/// result depends only on `v`): the order [`RowSums`] keeps block by block, checked
/// against it.
#[cfg(test)]
fn lane_sum(v: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let chunks = v.chunks_exact(4);
    let rest: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for (l, x) in lanes.iter_mut().zip(c) {
            *l += x;
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + rest
}

/// Isothermal compression energy density of the lattice fluid, c_s² (ρ ln ρ − ρ + 1)
/// (reference density 1): the free energy whose change absorbs the pressure work p ∇·u of
/// a weakly compressible fluid; ≈ c_s² (ρ − 1)²/2.
///
/// Evaluated by its Taylor series about ρ = 1 up to d⁶ (d = ρ − 1; no logarithm, so the
/// pass over the fluid vectorises): relative error below |d|⁵/(21 (1 − |d|)), 5e-7 at |d| = 0.1,
/// which a run reaches only far beyond the Mach limit (`numerics.stop_mach`).
#[inline]
pub fn compression_energy(rho: f64) -> f64 {
    let d = rho - 1.0;
    d * d * (0.5 + d * (-1.0 / 6.0 + d * (1.0 / 12.0 + d * (-1.0 / 20.0 + d / 30.0)))) / 3.0
}

/// The equilibrium's transport of the lattice energy E_q = c_s²/2 Σ g_i²/w_i at one node
/// along the unit vector `n`, beyond the pressure work p u·n: c_s²/2 Σ (c_i·n)(g_i^eq)²/w_i
/// − c_s²(ρ − 1) u·n, split into its kinetic part ρ²|u|² u·n and its compression part
/// c_s²(ρ − 1)² u·n (returned in that order). The split is exact for D2Q9's second-order
/// equilibrium (its fourth moments are isotropic, so the odd products of g^eq/w sum to
/// 6 c_s² ρ(ρ − 1) u + 6 ρ²|u|² u); the continuum carries ½ρ|u|² u and e_c u instead
/// (docs/science.md §5, "Which flux pairs with E_V − E_X").
#[inline]
pub fn equilibrium_transport(rho: f64, u: [f64; 2], n: [f64; 2]) -> [f64; 2] {
    let (d, un) = (rho - 1.0, u[0] * n[0] + u[1] * n[1]);
    let uu = u[0] * u[0] + u[1] * u[1];
    [rho * rho * uu * un, d * d / 3.0 * un]
}

/// Volume integrals of the energy budget, lattice units (sums over fluid nodes of
/// per-node densities, each node an area h²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergySums {
    /// Σ Φ ([`collision_dissipation`]): viscous dissipation P_V.
    pub dissipation: f64,
    /// The same over the fluid boundary nodes only: P_V^FB.
    pub boundary_dissipation: f64,
    /// Σ 2 ρ ν S:S: the strain-rate estimate of P_V.
    pub strain_dissipation: f64,
    /// Σ ½ ρ |u|²: kinetic energy E_k.
    pub kinetic: f64,
    /// Σ F·u: power of the body force.
    pub body_force_power: f64,
    /// Σ c_s² (ρ ln ρ − ρ + 1): compression energy.
    pub compression: f64,
    /// Σ (½ ρ²|u|² + c_s²(ρ − 1)²/2): the equilibrium's part of the lattice energy E_q,
    /// the energy the equilibrium's transport ([`equilibrium_transport`]) carries.
    pub equilibrium_energy: f64,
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
    /// Σ e_c(ρ) u_x, e_c the compression energy density ([`compression_energy`]): the
    /// compression energy carried through the column.
    pub compression_flux: f64,
    /// Σ ρ² |u|² u_x: the kinetic part of the equilibrium's transport of the lattice energy
    /// E_q through the column, twice [`Self::kinetic_flux`] where the flow accelerates at
    /// constant density.
    pub equilibrium_kinetic_flux: f64,
    /// Σ c_s² (ρ − 1)² u_x: the compression part of the same transport beyond the pressure
    /// work, ≈ 2 [`Self::compression_flux`].
    pub equilibrium_compression_flux: f64,
    /// Σ (σ'·u)_x = Σ 2ρν (S_xx u_x + S_xy u_y): the work of the viscous stress through the
    /// column (S read from the non-equilibrium, [`strain_rate`]).
    pub viscous_work: f64,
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
