//! erosim against the paper's engine on the same case: per-disc hydrodynamic forces and
//! torques of two codes (`held_forces.csv` of each), compared disc by disc.

use crate::io::yade::HeldForce;

/// How two sets of per-disc forces differ (`a` is compared with the reference `b`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ForceComparison {
    /// Discs present in both.
    pub discs: usize,
    /// Median over discs of |F_a − F_b| / |F_b|.
    pub median_relative_force_difference: f64,
    /// 90th percentile of the same.
    pub p90_relative_force_difference: f64,
    /// Σ F_x of each (N/m) and their relative difference.
    pub total_fx: [f64; 2],
    pub total_fx_relative_difference: f64,
    /// Σ F_y of each (N/m).
    pub total_fy: [f64; 2],
    /// Median over discs of |T_a − T_b| / max(|T_b|, median |T_b|) (torques near zero
    /// measured against the typical torque).
    pub median_relative_torque_difference: f64,
    /// Median |F| of each (N/m).
    pub median_force: [f64; 2],
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Compares `a` with the reference `b`, disc by disc (matched by id).
pub fn compare_forces(a: &[HeldForce], b: &[HeldForce]) -> ForceComparison {
    let by_id: std::collections::HashMap<u32, &HeldForce> = b.iter().map(|f| (f.id, f)).collect();
    let pairs: Vec<(&HeldForce, &HeldForce)> = a
        .iter()
        .filter_map(|f| by_id.get(&f.id).map(|g| (f, *g)))
        .collect();
    let norm = |f: [f64; 2]| f[0].hypot(f[1]);
    let mut rel: Vec<f64> = pairs
        .iter()
        .map(|(f, g)| norm([f.force[0] - g.force[0], f.force[1] - g.force[1]]) / norm(g.force))
        .collect();
    let mut tb: Vec<f64> = pairs.iter().map(|(_, g)| g.torque.abs()).collect();
    let t_typ = quantile(&mut tb, 0.5);
    let mut rel_t: Vec<f64> = pairs
        .iter()
        .map(|(f, g)| (f.torque - g.torque).abs() / g.torque.abs().max(t_typ))
        .collect();
    let sum = |s: &[&HeldForce], c: usize| s.iter().map(|f| f.force[c]).sum::<f64>();
    let (sa, sb): (Vec<&HeldForce>, Vec<&HeldForce>) = pairs.iter().copied().unzip();
    let total_fx = [sum(&sa, 0), sum(&sb, 0)];
    let mut ma: Vec<f64> = sa.iter().map(|f| norm(f.force)).collect();
    let mut mb: Vec<f64> = sb.iter().map(|f| norm(f.force)).collect();
    ForceComparison {
        discs: pairs.len(),
        median_relative_force_difference: quantile(&mut rel.clone(), 0.5),
        p90_relative_force_difference: quantile(&mut rel, 0.9),
        total_fx,
        total_fx_relative_difference: (total_fx[0] - total_fx[1]) / total_fx[1].abs(),
        total_fy: [sum(&sa, 1), sum(&sb, 1)],
        median_relative_torque_difference: quantile(&mut rel_t, 0.5),
        median_force: [quantile(&mut ma, 0.5), quantile(&mut mb, 0.5)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(id: u32, fx: f64, fy: f64, t: f64) -> HeldForce {
        HeldForce {
            id,
            force: [fx, fy],
            torque: t,
        }
    }

    #[test]
    fn identical_sets_do_not_differ_and_a_scaled_set_differs_by_its_scale() {
        let b = vec![
            f(0, 1.0, 0.0, 1.0),
            f(1, 0.0, 2.0, -1.0),
            f(2, -3.0, 4.0, 0.5),
        ];
        let c = compare_forces(&b, &b);
        assert_eq!(c.discs, 3);
        assert_eq!(c.median_relative_force_difference, 0.0);
        assert_eq!(c.total_fx_relative_difference, 0.0);
        let a: Vec<HeldForce> = b
            .iter()
            .map(|g| f(g.id, 1.01 * g.force[0], 1.01 * g.force[1], 1.01 * g.torque))
            .collect();
        let c = compare_forces(&a, &b);
        assert!((c.median_relative_force_difference - 0.01).abs() < 1e-12);
        assert!((c.total_fx_relative_difference.abs() - 0.01).abs() < 1e-12);
        // Matched by id, not by order; discs in one set only are left out.
        let mut shuffled = a.clone();
        shuffled.reverse();
        shuffled.push(f(9, 5.0, 5.0, 5.0));
        assert_eq!(compare_forces(&shuffled, &b), c);
    }
}
