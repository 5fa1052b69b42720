//! Replicate ensembles: the runs of one (cohesion, ΔP) point (replicates of the assembly
//! draw, `replicates` in a campaign) summarised as mean ± 95 % confidence interval of each
//! figure. The interval is the Student-t one, t₀.₉₇₅(n − 1) s/√n with s the sample
//! standard deviation: the replicates are independent draws, few enough that the normal
//! quantile 1.96 would understate it (12.7 at n = 2, 4.30 at n = 3).

use serde::Serialize;

use super::runs::RunRow;

/// Two-sided 95 % quantiles of Student's t, t₀.₉₇₅(ν) for ν = 1 … 30 degrees of freedom
/// (standard tables); beyond, the normal 1.96 (within 4 % of the t value from ν = 30 on).
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// t₀.₉₇₅ for `dof` degrees of freedom (NaN for none).
pub fn t975(dof: usize) -> f64 {
    match dof {
        0 => f64::NAN,
        d if d <= T975.len() => T975[d - 1],
        _ => 1.96,
    }
}

/// Mean and 95 % confidence half-width of a figure over the replicates (finite values
/// only); the half-width is NaN with fewer than two.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stat {
    pub mean: f64,
    pub ci95: f64,
    pub n: usize,
}

/// The mean and its 95 % confidence half-width of `values` (non-finite ones left out).
pub fn stat(values: impl IntoIterator<Item = f64>) -> Stat {
    let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n == 0 {
        return Stat {
            mean: f64::NAN,
            ci95: f64::NAN,
            n,
        };
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let ci95 = if n < 2 {
        f64::NAN
    } else {
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        t975(n - 1) * (var / n as f64).sqrt()
    };
    Stat { mean, ci95, n }
}

/// One (cohesion, ΔP) point over its fittable replicates.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ensemble {
    pub cohesion_n_over_d_n_m: f64,
    pub pressure_drop_pa: f64,
    /// Runs of the point that enter the fits, and of them those that eroded.
    pub runs: usize,
    pub eroding_runs: usize,
    /// Final M_e/M_0.
    pub eroded_fraction: Stat,
    /// ε̇ over the active window, kg/(m²·s) (0 for a replicate that did not erode).
    pub erosion_rate_per_area_kg_m2_s: Stat,
    /// Mean τ_s over the window, Pa (valid samples only).
    pub shear_stress_pa: Stat,
    /// P_F and I_G/P_F over the window, W/m and –.
    pub flow_power_w_m: Stat,
    pub fluid_to_solid_over_flow_power: Stat,
}

/// The erosion law ε̇ = k_d (τ_s − τ_c) fitted on the replicate means of each
/// (cohesion, ΔP) point: a point whose replicates all stayed uneroded is a censored bound
/// (τ_c lies above its τ_s), one where some eroded enters with its mean rate (the
/// non-eroding replicates at 0). Points whose τ_s is invalid in most replicates are left
/// out. Returns the fit and the bound.
pub fn law_on_means(
    ensembles: &[Ensemble],
) -> (Option<super::fit::LinearThresholdFit>, Option<f64>) {
    let points: Vec<(f64, f64)> = ensembles
        .iter()
        .filter(|e| e.shear_stress_pa.mean.is_finite())
        .map(|e| {
            let rate = if e.eroding_runs == 0 {
                0.0
            } else {
                e.erosion_rate_per_area_kg_m2_s.mean
            };
            (e.shear_stress_pa.mean, rate)
        })
        .collect();
    (
        super::fit::linear_threshold(&points),
        super::fit::censored_bound(&points),
    )
}

/// Whether two (cohesion, ΔP) values are the same point: equal to 1e-9 relative.
pub fn same_value(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
}

/// `items` grouped by their (cohesion, ΔP) `key` ([`same_value`]), in increasing order of
/// both.
pub fn group_by_point<'a, T>(
    items: impl IntoIterator<Item = &'a T>,
    key: impl Fn(&T) -> (f64, f64),
) -> Vec<((f64, f64), Vec<&'a T>)> {
    let mut groups: Vec<((f64, f64), Vec<&T>)> = Vec::new();
    for r in items {
        let k = key(r);
        match groups
            .iter_mut()
            .find(|(g, _)| same_value(g.0, k.0) && same_value(g.1, k.1))
        {
            Some(g) => g.1.push(r),
            None => groups.push((k, vec![r])),
        }
    }
    groups.sort_by(|a, b| a.0 .0.total_cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1)));
    groups
}

/// Groups the fittable runs (`RunRow::fittable`) by (cohesion, ΔP) ([`group_by_point`]).
pub fn ensembles(rows: &[RunRow]) -> Vec<Ensemble> {
    let groups = group_by_point(rows.iter().filter(|r| r.fittable()), |r| {
        (r.cohesion_n_over_d_n_m, r.pressure_drop_pa)
    });
    groups
        .into_iter()
        .map(|((c, dp), rs)| {
            let of = |f: fn(&RunRow) -> f64| stat(rs.iter().map(|r| f(r)));
            Ensemble {
                cohesion_n_over_d_n_m: c,
                pressure_drop_pa: dp,
                runs: rs.len(),
                eroding_runs: rs.iter().filter(|r| r.eroded).count(),
                eroded_fraction: of(|r| r.eroded_fraction),
                erosion_rate_per_area_kg_m2_s: of(|r| {
                    if r.eroded {
                        r.erosion_rate_per_area_kg_m2_s
                    } else {
                        0.0
                    }
                }),
                shear_stress_pa: of(|r| r.shear_stress_pa),
                flow_power_w_m: of(|r| r.flow_power_w_m),
                fluid_to_solid_over_flow_power: of(|r| r.fluid_to_solid_over_flow_power),
            }
        })
        .collect()
}

/// `ensembles.csv`: one row per (cohesion, ΔP), each figure as mean and 95 % half-width.
pub fn ensembles_csv(ensembles: &[Ensemble]) -> String {
    let figures = [
        "eroded_fraction",
        "erosion_rate_per_area_kg_m2_s",
        "shear_stress_pa",
        "flow_power_w_m",
        "fluid_to_solid_over_flow_power",
    ];
    let mut s = String::from("cohesion_n_over_d_n_m,pressure_drop_pa,runs,eroding_runs");
    for f in figures {
        s.push_str(&format!(",{f},{f}_ci95"));
    }
    s.push('\n');
    for e in ensembles {
        s.push_str(&format!(
            "{:e},{:e},{},{}",
            e.cohesion_n_over_d_n_m, e.pressure_drop_pa, e.runs, e.eroding_runs
        ));
        for st in [
            e.eroded_fraction,
            e.erosion_rate_per_area_kg_m2_s,
            e.shear_stress_pa,
            e.flow_power_w_m,
            e.fluid_to_solid_over_flow_power,
        ] {
            s.push_str(&format!(",{:e},{:e}", st.mean, st.ci95));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 95 % half-width of 1, 2, 3: mean 2, s = 1, t₀.₉₇₅(2) = 4.303, so 4.303/√3;
    /// one value gives no interval; non-finite values are left out.
    #[test]
    fn confidence_interval_arithmetic() {
        let s = stat([1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(s.n, 3);
        assert!((s.mean - 2.0).abs() < 1e-15);
        assert!((s.ci95 - 4.303 / 3f64.sqrt()).abs() < 1e-12, "{s:?}");
        assert!(stat([5.0]).ci95.is_nan());
        assert_eq!(t975(1), 12.706);
        assert_eq!(t975(100), 1.96);
    }

    /// Replicates are grouped by (cohesion, ΔP): two points of three and two replicates,
    /// a Mach-stopped replicate left out.
    #[test]
    fn replicates_are_grouped_by_cohesion_and_pressure_drop() {
        let run = |c: f64, dp: f64, frac: f64, outcome: &str| RunRow {
            outcome: outcome.into(),
            cohesion_n_over_d_n_m: c,
            pressure_drop_pa: dp,
            eroded_fraction: frac,
            ..Default::default()
        };
        let rows = vec![
            run(0.506, 0.1, 0.2, "finished"),
            run(0.506, 0.2, 0.5, "finished"),
            run(0.506, 0.1, 0.4, "finished"),
            run(0.506, 0.2, 0.7, "finished"),
            run(0.506, 0.1, 0.6, "finished"),
            run(0.506, 0.2, 9.0, "mach_limit"),
        ];
        let e = ensembles(&rows);
        assert_eq!(e.len(), 2);
        assert_eq!((e[0].pressure_drop_pa, e[0].runs), (0.1, 3));
        assert!((e[0].eroded_fraction.mean - 0.4).abs() < 1e-12);
        assert!((e[0].eroded_fraction.ci95 - 4.303 * 0.2 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!((e[1].pressure_drop_pa, e[1].runs), (0.2, 2));
        assert!((e[1].eroded_fraction.mean - 0.6).abs() < 1e-12);
        assert!(ensembles_csv(&e).lines().count() == 3);
    }
}
