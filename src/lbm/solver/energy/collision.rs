//! The energy one collision changes and dissipates at a node (docs/science.md §5, "The
//! lattice's own energy balance"): the formulas the balance's passes sum, lattice units.

use crate::lbm::lattice::W;

/// 1/w_i as exact constants.
pub(super) const INV_W: [f64; 9] = [2.25, 9.0, 9.0, 9.0, 9.0, 36.0, 36.0, 36.0, 36.0];

/// Change of the quadratic energy c_s²/2 Σ g_i²/w_i of one node by its collision (TRT with
/// Guo forcing, BGK when ω⁺ = ω⁻; the formulas of [`crate::lbm::solver::reference_collision`]), from the
/// stored populations g = f − w, lattice units.
#[inline]
pub fn collision_energy_change(g: &[f64; 9], wp: f64, wm: f64, force: [f64; 2]) -> f64 {
    collision_energy_terms(g, wp, wm, force).0
}

/// The collision's change of the node's quadratic energy and Φ, the relaxation's loss of
/// the non-equilibrium's (`macroscopic::collision_dissipation`, summed here from the same
/// n±).
#[inline(always)]
pub(super) fn collision_energy_terms(
    g: &[f64; 9],
    wp: f64,
    wm: f64,
    force: [f64; 2],
) -> (f64, f64) {
    // Moments with C = [0,0],[1,0],[0,1],[-1,0],[0,-1],[1,1],[-1,1],[-1,-1],[1,-1].
    let drho = g[0] + (g[1] + g[2] + g[3] + g[4]) + (g[5] + g[6] + g[7] + g[8]);
    let rho = 1.0 + drho;
    let d = [g[5] - g[7], g[6] - g[8]];
    let jx = g[1] - g[3] + d[0] - d[1];
    let jy = g[2] - g[4] + d[0] + d[1];
    let inv_rho = 1.0 / rho;
    let u = [
        (jx + 0.5 * force[0]) * inv_rho,
        (jy + 0.5 * force[1]) * inv_rho,
    ];
    let usq = u[0] * u[0] + u[1] * u[1];
    let uf = u[0] * force[0] + u[1] * force[1];
    let (kp, km) = (wp * (2.0 - wp), wm * (2.0 - wm));
    let (ap, am) = (1.0 - 0.5 * wp, 1.0 - 0.5 * wm);
    // A pair (a, b) of opposite directions, c_b = −c_a = −c, weight w: f^eq − w, the
    // forcing's source (even and odd parts), n±, the change Δ of each member, and each
    // member's share of Δ(2g + Δ)/w and of (κ⁺ n⁺² + κ⁻ n⁻²)/w.
    let pair = |ga: f64, gb: f64, w: f64, inv_w: f64, c: [f64; 2]| {
        let cu = c[0] * u[0] + c[1] * u[1];
        let cf = c[0] * force[0] + c[1] * force[1];
        let even = w * (drho + rho * (4.5 * cu * cu - 1.5 * usq));
        let odd = w * rho * 3.0 * cu;
        let np = 0.5 * (ga + gb) - even;
        let nm = 0.5 * (ga - gb) - odd;
        let sp = w * (9.0 * cu * cf - 3.0 * uf);
        let sm = w * 3.0 * cf;
        let even_d = -wp * np + ap * sp;
        let odd_d = -wm * nm + am * sm;
        let (da, db) = (even_d + odd_d, even_d - odd_d);
        (
            (da * (2.0 * ga + da) + db * (2.0 * gb + db)) * inv_w,
            2.0 * (kp * np * np + km * nm * nm) * inv_w,
        )
    };
    let n0 = g[0] - W[0] * (drho - rho * 1.5 * usq);
    let d0 = -wp * n0 + ap * W[0] * (-3.0 * uf);
    let (wa, wd) = (W[1], W[5]);
    let terms = [
        (d0 * (2.0 * g[0] + d0) * INV_W[0], kp * n0 * n0 * INV_W[0]),
        pair(g[1], g[3], wa, 9.0, [1.0, 0.0]),
        pair(g[2], g[4], wa, 9.0, [0.0, 1.0]),
        pair(g[5], g[7], wd, 36.0, [1.0, 1.0]),
        pair(g[6], g[8], wd, 36.0, [-1.0, 1.0]),
    ];
    let (change, phi) = terms
        .iter()
        .fold((0.0, 0.0), |(c, p), t| (c + t.0, p + t.1));
    (change * (1.0 / 6.0), phi * (1.0 / 6.0))
}

/// c_s²/2 Σ g_i²/w_i of one node's stored populations.
#[inline(always)]
pub(super) fn node_energy(g: &[f64; 9]) -> f64 {
    (0..9).map(|i| g[i] * g[i] * INV_W[i]).sum::<f64>() / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lbm::lattice::C;
    use crate::lbm::macroscopic::collision_dissipation;
    use crate::lbm::solver::reference_collision;

    /// The formula is the change of c_s²/2 Σ g²/w by [`reference_collision`].
    #[test]
    fn collision_change_is_the_reference_collisions() {
        let g = [
            0.003, -0.002, 0.001, 0.0015, -0.0007, 0.0004, -0.0003, 0.0006, 0.0002,
        ];
        for (wp, wm, force) in [
            (1.2, 1.2, [0.0, 0.0]),
            (1.6, 0.9, [1e-4, -3e-5]),
            (0.7, 1.9, [0.0, 2e-4]),
        ] {
            let full: [f64; 9] = std::array::from_fn(|i| g[i] + W[i]);
            let out = reference_collision(&full, wp, wm, force);
            let exact: f64 = (0..9)
                .map(|i| ((out[i] - W[i]).powi(2) - g[i] * g[i]) / W[i])
                .sum::<f64>()
                / 6.0;
            let got = collision_energy_change(&g, wp, wm, force);
            assert!(
                (got - exact).abs() < 1e-12 * exact.abs(),
                "ω = ({wp}, {wm}), F = {force:?}: {got} vs {exact}"
            );
        }
    }

    /// What the collisions give back to the equilibrium, Φ + C, is ρ² u u : S_Π with S_Π =
    /// −Π^neq/(2ρ c_s² τ⁺) (docs/science.md §5): an identity of the D2Q9 TRT collision
    /// without a force, to rounding.
    #[test]
    fn collision_return_is_the_normal_stress_work() {
        let g = [
            0.003, -0.002, 0.001, 0.0015, -0.0007, 0.0004, -0.0003, 0.0006, 0.0002,
        ];
        for (wp, wm) in [(1.2, 1.2), (1.6, 0.9), (0.7, 1.9)] {
            let full: [f64; 9] = std::array::from_fn(|i| g[i] + W[i]);
            let rho: f64 = full.iter().sum();
            let j = (0..9).fold([0.0; 2], |j, i| {
                [
                    j[0] + full[i] * C[i][0] as f64,
                    j[1] + full[i] * C[i][1] as f64,
                ]
            });
            let u = [j[0] / rho, j[1] / rho];
            let mut pi = [0.0; 3];
            for i in 0..9 {
                let (cx, cy) = (C[i][0] as f64, C[i][1] as f64);
                let cu = cx * u[0] + cy * u[1];
                let feq = W[i]
                    * rho
                    * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * (u[0] * u[0] + u[1] * u[1]));
                let n = full[i] - feq;
                pi = [
                    pi[0] + n * cx * cx,
                    pi[1] + n * cx * cy,
                    pi[2] + n * cy * cy,
                ];
            }
            let tau = 1.0 / wp;
            let s = pi.map(|p| -p / (2.0 * rho * tau / 3.0));
            let uus = u[0] * u[0] * s[0] + 2.0 * u[0] * u[1] * s[1] + u[1] * u[1] * s[2];
            let phi = collision_dissipation(&full, rho, u, wp, wm);
            let (change, phi_here) = collision_energy_terms(&g, wp, wm, [0.0; 2]);
            assert!(
                (phi_here - phi).abs() < 1e-12 * phi,
                "Φ {phi_here:e} vs {phi:e}"
            );
            let returned = phi + change;
            let expected = rho * rho * uus;
            assert!(
                (returned - expected).abs() < 1e-10 * expected.abs(),
                "ω = ({wp}, {wm}): {returned:e} vs ρ² uu:S_Π = {expected:e}"
            );
        }
    }
}
