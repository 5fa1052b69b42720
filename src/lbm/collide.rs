//! Collision operators, in lattice units, acting on one node's shifted populations
//! g_i = f_i − w_i (see [`super::real`]).
//!
//! * BGK (Bhatnagar–Gross–Krook): f_i ← f_i − (f_i − f_i^eq)/τ.
//! * TRT (two relaxation times, Ginzburg 2005): the symmetric part (f_i + f_ī)/2 relaxes with
//!   ω⁺ = 1/τ⁺ (which sets the viscosity ν = c_s²(τ⁺ − ½)), the antisymmetric part with
//!   ω⁻ = 1/τ⁻ chosen through the "magic" parameter Λ = (τ⁺ − ½)(τ⁻ − ½). Λ = 3/16 puts a
//!   halfway bounce-back wall exactly mid-link for Poiseuille flow.
//! * Guo forcing (Guo, Zheng & Shi 2002): a uniform body force F shifts the velocity,
//!   u = (Σ f c + F/2)/ρ, and adds (1 − ω/2) S_i with
//!   S_i = w_i [(c_i − u)·F/c_s² + (c_i·u)(c_i·F)/c_s⁴]; with TRT its symmetric part is
//!   weighted by (1 − ω⁺/2) and its antisymmetric part by (1 − ω⁻/2).
//!
//! Equilibrium (second order in u): f_i^eq = w_i ρ [1 + c_i·u/c_s² + (c_i·u)²/(2c_s⁴) − u²/(2c_s²)].

use super::real::Real;

/// Which collision operator, with its relaxation parameters (lattice units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Collision {
    /// Single relaxation time τ.
    Bgk { tau: f64 },
    /// Two relaxation times: τ⁺ = `tau`, τ⁻ from Λ = `magic`.
    Trt { tau: f64, magic: f64 },
}

impl Collision {
    /// τ⁺, the relaxation time that sets the viscosity.
    pub fn tau(&self) -> f64 {
        match *self {
            Collision::Bgk { tau } | Collision::Trt { tau, .. } => tau,
        }
    }
    /// (ω⁺, ω⁻). For BGK both are 1/τ.
    pub fn omegas(&self) -> (f64, f64) {
        match *self {
            Collision::Bgk { tau } => (1.0 / tau, 1.0 / tau),
            Collision::Trt { tau, magic } => {
                let tau_minus = 0.5 + magic / (tau - 0.5);
                (1.0 / tau, 1.0 / tau_minus)
            }
        }
    }
    /// Lattice kinematic viscosity ν = c_s² (τ⁺ − ½).
    pub fn lattice_viscosity(&self) -> f64 {
        (self.tau() - 0.5) / 3.0
    }
}

/// Collision parameters converted to the storage type, monomorphised on the operator
/// (`TRT`) and on the presence of a body force (`FORCED`) so the hot loop has no branches.
#[derive(Clone, Copy, Debug)]
pub struct Model<T> {
    pub omega_plus: T,
    pub omega_minus: T,
    /// Body force per unit volume, lattice units.
    pub force: [T; 2],
}

impl<T: Real> Model<T> {
    pub fn new(collision: Collision, force: [f64; 2]) -> Self {
        let (wp, wm) = collision.omegas();
        Model {
            omega_plus: T::from_f64(wp),
            omega_minus: T::from_f64(wm),
            force: [T::from_f64(force[0]), T::from_f64(force[1])],
        }
    }
}

/// The four monomorphised variants of the collision, selected once per step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Bgk,
    BgkForced,
    Trt,
    TrtForced,
}

impl Variant {
    pub fn of(collision: Collision, force: [f64; 2]) -> Self {
        let forced = force != [0.0, 0.0];
        match (collision, forced) {
            (Collision::Bgk { .. }, false) => Variant::Bgk,
            (Collision::Bgk { .. }, true) => Variant::BgkForced,
            (Collision::Trt { .. }, false) => Variant::Trt,
            (Collision::Trt { .. }, true) => Variant::TrtForced,
        }
    }
}

/// Collides one node: shifted populations in, shifted post-collision populations out.
///
/// Written for few operations: with t = 3 c_i·u and the weight-scaled density r_w = w ρ,
/// the shifted equilibrium of a pair (i, ī) is g^eq = b_w + ½ r_w t² ± r_w t, where
/// b_w = w δρ − r_w (3/2) u² is its isotropic part (b_w of the diagonals is ¼ of the axes',
/// the rest population's is 4×). Products are fused (FMA).
#[inline(always)]
pub fn collide<T: Real, const TRT: bool, const FORCED: bool>(m: &Model<T>, g: [T; 9]) -> [T; 9] {
    let c = |x: f64| T::from_f64(x);
    let [g0, g1, g2, g3, g4, g5, g6, g7, g8] = g;
    let drho = ((g0 + g1) + (g2 + g3)) + ((g4 + g5) + (g6 + g7)) + g8;
    let rho = c(1.0) + drho;
    let d57 = g5 - g7;
    let mut jx = (g1 - g3) + d57 + (g8 - g6);
    let mut jy = (g2 - g4) + d57 + (g6 - g8);
    let (fx, fy) = (m.force[0], m.force[1]);
    if FORCED {
        jx = c(0.5).mul_add(fx, jx);
        jy = c(0.5).mul_add(fy, jy);
    }
    let three_inv_rho = c(3.0) / rho;
    // t = 3 c·u for the four pair directions E, N, NE, NW.
    let tx = jx * three_inv_rho;
    let ty = jy * three_inv_rho;
    let t5 = tx + ty;
    let t6 = ty - tx;
    let q = tx.mul_add(tx, ty * ty); // 9 u²
    let r1 = c(1.0 / 9.0) * rho;
    let r5 = c(0.25) * r1;
    // b_1 = w₁ δρ − r₁ (3/2) u² = w₁ δρ − (r₁/6) q.
    let b1 = (c(-1.0 / 6.0) * r1).mul_add(q, c(1.0 / 9.0) * drho);
    let b5 = c(0.25) * b1;
    let b0 = c(4.0) * b1;
    let (h1, h5) = (c(0.5) * r1, c(0.5) * r5);
    let wp = m.omega_plus;

    // Guo source (shifted weights absorbed): S_i = w_i [3 c_i·F + 9 (c_i·u)(c_i·F) − 3 u·F];
    // with t = 3 c·u: antisymmetric part 3 w (c·F), symmetric part w (t (c·F) · 3 − 3 u·F).
    let uf3 = if FORCED {
        tx.mul_add(fx, ty * fy)
    } else {
        c(0.0)
    };
    let kp = c(1.0) - c(0.5) * wp;
    let km = c(1.0) - c(0.5) * m.omega_minus;

    let mut n0 = wp.mul_add(b0 - g0, g0);
    if FORCED {
        n0 = (kp * c(4.0 / 9.0)).mul_add(-uf3, n0);
    }

    // One pair: t = 3 c_i·u, cf = c_i·F, w = weight, r = w ρ, h = r/2, b = isotropic part.
    let pair = |t: T, cf: T, w: T, r: T, h: T, b: T, gi: T, gj: T| -> (T, T) {
        let sym = (h * t).mul_add(t, b);
        let asym = r * t;
        if TRT {
            let s = gi + gj;
            let d = gi - gj;
            let mut dp = wp.mul_add(sym, -(c(0.5) * wp) * s);
            let mut dm = m.omega_minus.mul_add(asym, -(c(0.5) * m.omega_minus) * d);
            if FORCED {
                dp = (kp * w).mul_add(c(3.0).mul_add(t * cf, -uf3), dp);
                dm = (km * w).mul_add(c(3.0) * cf, dm);
            }
            (gi + dp + dm, gj + dp - dm)
        } else {
            let mut ni = wp.mul_add((sym + asym) - gi, gi);
            let mut nj = wp.mul_add((sym - asym) - gj, gj);
            if FORCED {
                let ss = w * c(3.0).mul_add(t * cf, -uf3);
                let sa = w * c(3.0) * cf;
                ni = kp.mul_add(ss + sa, ni);
                nj = kp.mul_add(ss - sa, nj);
            }
            (ni, nj)
        }
    };
    let (w1, w5) = (c(1.0 / 9.0), c(1.0 / 36.0));
    let (n1, n3) = pair(tx, fx, w1, r1, h1, b1, g1, g3);
    let (n2, n4) = pair(ty, fy, w1, r1, h1, b1, g2, g4);
    let (n5, n7) = pair(t5, fx + fy, w5, r5, h5, b5, g5, g7);
    let (n6, n8) = pair(t6, fy - fx, w5, r5, h5, b5, g6, g8);
    [n0, n1, n2, n3, n4, n5, n6, n7, n8]
}

/// Shifted equilibrium g_i^eq = f_i^eq(ρ, u) − w_i, in f64 (initialisation, refill).
#[inline(always)]
pub fn equilibrium_shifted(rho: f64, u: [f64; 2]) -> [f64; 9] {
    let usq = u[0] * u[0] + u[1] * u[1];
    let mut g = [0.0; 9];
    for (i, gi) in g.iter_mut().enumerate() {
        let c = super::lattice::C[i];
        let cu = c[0] as f64 * u[0] + c[1] as f64 * u[1];
        let w = super::lattice::W[i];
        *gi = w * (rho - 1.0) + w * rho * (3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lbm::lattice::{C, W};
    use approx::assert_relative_eq;

    fn moments(g: &[f64; 9]) -> (f64, [f64; 2]) {
        let rho = 1.0 + g.iter().sum::<f64>();
        let mut j = [0.0; 2];
        for i in 0..9 {
            j[0] += g[i] * C[i][0] as f64;
            j[1] += g[i] * C[i][1] as f64;
        }
        (rho, j)
    }

    /// Collision conserves mass and momentum (and adds exactly F of momentum under Guo
    /// forcing, Guo et al. 2002 Eq. 20), for every variant.
    #[test]
    fn collision_conserves_mass_and_momentum() {
        let g_in = [
            0.01, -0.003, 0.002, 0.004, -0.001, 0.0005, -0.0007, 0.0002, 0.0011,
        ];
        let (rho0, j0) = moments(&g_in);
        let force = [1e-4, -2e-4];
        for (coll, f) in [
            (Collision::Bgk { tau: 0.8 }, [0.0, 0.0]),
            (
                Collision::Trt {
                    tau: 0.8,
                    magic: 3.0 / 16.0,
                },
                [0.0, 0.0],
            ),
            (Collision::Bgk { tau: 0.8 }, force),
            (
                Collision::Trt {
                    tau: 0.8,
                    magic: 3.0 / 16.0,
                },
                force,
            ),
        ] {
            let m = Model::<f64>::new(coll, f);
            let out = match Variant::of(coll, f) {
                Variant::Bgk => collide::<f64, false, false>(&m, g_in),
                Variant::BgkForced => collide::<f64, false, true>(&m, g_in),
                Variant::Trt => collide::<f64, true, false>(&m, g_in),
                Variant::TrtForced => collide::<f64, true, true>(&m, g_in),
            };
            let (rho1, j1) = moments(&out);
            assert_relative_eq!(rho1, rho0, epsilon = 1e-15);
            assert_relative_eq!(j1[0], j0[0] + f[0], epsilon = 1e-15);
            assert_relative_eq!(j1[1], j0[1] + f[1], epsilon = 1e-15);
        }
    }

    /// The equilibrium is a fixed point of the unforced collision.
    #[test]
    fn equilibrium_is_fixed_point() {
        let geq = equilibrium_shifted(1.02, [0.05, -0.03]);
        let s: f64 = (0..9).map(|i| geq[i] + W[i]).sum();
        assert_relative_eq!(s, 1.02, epsilon = 1e-14);
        let m = Model::<f64>::new(
            Collision::Trt {
                tau: 0.7,
                magic: 0.25,
            },
            [0.0; 2],
        );
        let out = collide::<f64, true, false>(&m, geq);
        for i in 0..9 {
            assert_relative_eq!(out[i], geq[i], epsilon = 1e-15);
        }
    }
}
