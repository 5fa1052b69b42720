//! Fits of erosion laws (docs/science.md §4–5): the linear law with a threshold,
//! ε̇ = k_d (τ − τ_c) for τ > τ_c (the paper's Eq 1), by least squares with runs that did
//! not erode treated as censored; and the power law with a threshold, ṁ = a (P − P*)^α
//! (Eqs 9–10), by nonlinear least squares (Levenberg–Marquardt, `levenberg-marquardt`).
//! Every fit reports its parameters' standard errors (from the covariance of the least
//! squares estimate) and its goodness of fit.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, DVector, Dyn, Matrix3, Vector3, U3};
use serde::Serialize;

/// y = k (x − x_c) fitted on the points above the threshold.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LinearThresholdFit {
    /// Slope k (k_d for the erosion law).
    pub slope: f64,
    pub slope_err: f64,
    /// Threshold x_c (τ_c), where the line crosses y = 0.
    pub threshold: f64,
    pub threshold_err: f64,
    /// Points fitted (those with y > 0).
    pub n: usize,
    /// Coefficient of determination of the fitted points.
    pub r2: f64,
    /// The largest x of the points with y = 0 (censored: no erosion there, so the
    /// threshold lies above it); None without such points.
    pub threshold_lower_bound: Option<f64>,
    /// Whether the fitted threshold respects that bound (within one standard error).
    pub consistent_with_censored: bool,
    /// Why the fit is not a law, if it is not (empty: it is): a threshold below 0, a slope
    /// not above 0, a threshold below the censored bound, or only two points (a line
    /// through them, with no error estimate).
    pub flags: Vec<String>,
}

impl LinearThresholdFit {
    /// Whether the fit is a law (`flags` empty), to be reported and drawn as one.
    pub fn is_law(&self) -> bool {
        self.flags.is_empty()
    }

    fn flagged(mut self) -> Self {
        self.flags = flags(&[
            (not_positive(self.threshold, true), "threshold below 0"),
            (not_positive(self.slope, false), "slope not above 0"),
            (
                !self.consistent_with_censored,
                "threshold below the censored bound",
            ),
            (self.n < 3, "two points: no error estimate"),
        ]);
        self
    }
}

/// The reasons among `checks` ((failed, why) pairs) that failed.
fn flags(checks: &[(bool, &str)]) -> Vec<String> {
    checks
        .iter()
        .filter(|(failed, _)| *failed)
        .map(|(_, why)| why.to_string())
        .collect()
}

/// Whether `x` is NaN, below 0, or (unless `zero_ok`) 0.
fn not_positive(x: f64, zero_ok: bool) -> bool {
    x.is_nan() || x < 0.0 || (x == 0.0 && !zero_ok)
}

/// Fits y = k (x − x_c) to the points with y > 0 (at least two with distinct x); the points
/// with y ≤ 0 are censored observations that bound x_c from below. None when fewer than two
/// points have y > 0 (then only the bound is known: see [`censored_bound`]).
pub fn linear_threshold(points: &[(f64, f64)]) -> Option<LinearThresholdFit> {
    let active: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.1 > 0.0).collect();
    let n = active.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = active.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = active.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = active.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = active.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let ssr: f64 = active.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
    let sst: f64 = active.iter().map(|p| (p.1 - my).powi(2)).sum();
    // Covariance of (a, b): σ² [[1/n + x̄²/Sxx, −x̄/Sxx], [−x̄/Sxx, 1/Sxx]], σ² = SSR/(n − 2)
    // (zero with two points: the line goes through both).
    let s2 = if n > 2 { ssr / (nf - 2.0) } else { 0.0 };
    let (va, vb, cab) = (s2 * (1.0 / nf + mx * mx / sxx), s2 / sxx, -s2 * mx / sxx);
    let xc = -a / b;
    // Delta method for x_c = −a/b.
    let vxc = va / (b * b) + a * a * vb / b.powi(4) - 2.0 * a * cab / b.powi(3);
    let bound = censored_bound(points);
    let err = vxc.max(0.0).sqrt();
    Some(
        LinearThresholdFit {
            slope: b,
            slope_err: vb.sqrt(),
            threshold: xc,
            threshold_err: err,
            n,
            r2: if sst > 0.0 { 1.0 - ssr / sst } else { 1.0 },
            threshold_lower_bound: bound,
            consistent_with_censored: bound.is_none_or(|lb| xc + err >= lb),
            flags: Vec::new(),
        }
        .flagged(),
    )
}

/// The largest x among the points with y ≤ 0 (no erosion): the threshold lies above it.
pub fn censored_bound(points: &[(f64, f64)]) -> Option<f64> {
    points
        .iter()
        .filter(|p| p.1 <= 0.0)
        .map(|p| p.0)
        .fold(None, |m, x| Some(m.map_or(x, |m: f64| m.max(x))))
}

/// y = a (x − x*)^α for x > x*, 0 below.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PowerLawFit {
    pub coefficient: f64,
    pub coefficient_err: f64,
    pub threshold: f64,
    pub threshold_err: f64,
    pub exponent: f64,
    pub exponent_err: f64,
    /// Points fitted (all given, those at y = 0 included: they sit below the threshold).
    pub n: usize,
    pub r2: f64,
    /// Root-mean-square residual, in the unit of y.
    pub rms: f64,
    /// Why the fit is not a law, if it is not (empty: it is): a threshold below 0, an
    /// exponent or coefficient not above 0, or no more points than parameters.
    pub flags: Vec<String>,
}

impl PowerLawFit {
    /// Whether the fit is a law (`flags` empty), to be reported and drawn as one.
    pub fn is_law(&self) -> bool {
        self.flags.is_empty()
    }

    fn flagged(mut self) -> Self {
        self.flags = flags(&[
            (not_positive(self.threshold, true), "threshold below 0"),
            (not_positive(self.exponent, false), "exponent not above 0"),
            (
                not_positive(self.coefficient, false),
                "coefficient not above 0",
            ),
            (self.n <= 3, "no more points than parameters"),
        ]);
        self
    }

    pub fn eval(&self, x: f64) -> f64 {
        power_law([self.coefficient, self.threshold, self.exponent], x)
    }
}

fn power_law(p: [f64; 3], x: f64) -> f64 {
    let d = x - p[1];
    if d > 0.0 {
        p[0] * d.powf(p[2])
    } else {
        0.0
    }
}

/// The least squares problem of the power law in scaled variables (x/x_s, y/y_s) so the
/// three parameters are of order one.
struct PowerLawProblem {
    x: Vec<f64>,
    y: Vec<f64>,
    p: Vector3<f64>,
}

impl LeastSquaresProblem<f64, Dyn, U3> for PowerLawProblem {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, U3>;
    type ParameterStorage = Owned<f64, U3>;

    fn set_params(&mut self, p: &Vector3<f64>) {
        self.p = *p;
    }
    fn params(&self) -> Vector3<f64> {
        self.p
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        let p = [self.p[0], self.p[1], self.p[2]];
        Some(DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .zip(&self.y)
                .map(|(&x, &y)| power_law(p, x) - y),
        ))
    }
    fn jacobian(&self) -> Option<nalgebra::OMatrix<f64, Dyn, U3>> {
        let (a, xs, al) = (self.p[0], self.p[1], self.p[2]);
        let mut j = nalgebra::OMatrix::<f64, Dyn, U3>::zeros(self.x.len());
        for (r, &x) in self.x.iter().enumerate() {
            let d = x - xs;
            if d > 0.0 {
                let v = d.powf(al);
                j[(r, 0)] = v;
                j[(r, 1)] = -a * al * d.powf(al - 1.0);
                j[(r, 2)] = a * v * d.ln();
            }
        }
        Some(j)
    }
}

/// Fits y = a (x − x*)^α by Levenberg–Marquardt, from a start at x* = ½ min x of the
/// points with y > 0, α = 1 (needs at least four points, three with y > 0). Standard errors
/// from s² (JᵀJ)⁻¹ at the solution, s² = SSR/(n − 3).
pub fn power_law_threshold(points: &[(f64, f64)]) -> Option<PowerLawFit> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let active: Vec<&(f64, f64)> = pts.iter().filter(|p| p.1 > 0.0).collect();
    if pts.len() < 4 || active.len() < 3 {
        return None;
    }
    let xs = pts.iter().map(|p| p.0.abs()).fold(0.0, f64::max);
    let ys = pts.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    if xs <= 0.0 || ys <= 0.0 {
        return None;
    }
    let x: Vec<f64> = pts.iter().map(|p| p.0 / xs).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1 / ys).collect();
    let x_min = active.iter().map(|p| p.0 / xs).fold(f64::MAX, f64::min);
    let start_threshold = 0.5 * x_min;
    // Linear least squares of y on (x − x*) through the origin for the start of a.
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (xi, yi) in x.iter().zip(&y) {
        let d = (xi - start_threshold).max(0.0);
        sxy += d * yi;
        sxx += d * d;
    }
    let mut best: Option<(Vector3<f64>, f64)> = None;
    // A few starting exponents: the objective has several valleys when α is free.
    for alpha0 in [0.5, 1.0, 2.0] {
        let problem = PowerLawProblem {
            x: x.clone(),
            y: y.clone(),
            p: Vector3::new(
                if sxx > 0.0 { sxy / sxx } else { 1.0 },
                start_threshold,
                alpha0,
            ),
        };
        let (solved, report) = LevenbergMarquardt::new().minimize(problem);
        if !report.termination.was_successful() || !report.objective_function.is_finite() {
            continue;
        }
        if best
            .as_ref()
            .is_none_or(|b| report.objective_function < b.1)
        {
            best = Some((solved.p, report.objective_function));
        }
    }
    let (p, _) = best?;
    let problem = PowerLawProblem { x, y, p };
    let r = problem.residuals()?;
    let j = problem.jacobian()?;
    let n = pts.len();
    let ssr = r.norm_squared();
    let jtj: Matrix3<f64> = j.transpose() * &j;
    let cov = jtj
        .try_inverse()
        .map(|m| m * (ssr / (n as f64 - 3.0).max(1.0)));
    let err = |k: usize| cov.map_or(f64::NAN, |c| c[(k, k)].max(0.0).sqrt());
    let my = problem.y.iter().sum::<f64>() / n as f64;
    let sst: f64 = problem.y.iter().map(|v| (v - my).powi(2)).sum();
    // Back to the units of the data: y = ys a' ((x − xs x*')/xs)^α = ys xs^−α a' (x − x*)^α.
    let alpha = p[2];
    let unscale = ys * xs.powf(-alpha);
    Some(
        PowerLawFit {
            coefficient: p[0] * unscale,
            // The scaling factor depends on α too; its share of the error is neglected.
            coefficient_err: err(0) * unscale,
            threshold: p[1] * xs,
            threshold_err: err(1) * xs,
            exponent: alpha,
            exponent_err: err(2),
            n,
            r2: if sst > 0.0 { 1.0 - ssr / sst } else { 1.0 },
            rms: (ssr / n as f64).sqrt() * ys,
            flags: Vec::new(),
        }
        .flagged(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Synthetic erosion law ε̇ = 2 (τ − 0.5) at τ = 0.6 … 1.5 with 2 % Gaussian-like noise
    /// (seeded), plus three censored runs at τ = 0.2, 0.3, 0.4: k_d and τ_c are recovered
    /// within 3 standard errors and within 5 %; the censored bound is 0.4 and respected.
    #[test]
    fn linear_threshold_recovers_a_noisy_law_with_censored_runs() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut pts: Vec<(f64, f64)> = (0..10)
            .map(|k| {
                let tau = 0.6 + 0.1 * k as f64;
                let noise = 1.0 + 0.02 * (rng.random::<f64>() + rng.random::<f64>() - 1.0) * 2.0;
                (tau, 2.0 * (tau - 0.5) * noise)
            })
            .collect();
        pts.extend([(0.2, 0.0), (0.3, 0.0), (0.4, 0.0)]);
        let f = linear_threshold(&pts).unwrap();
        assert_eq!(f.n, 10);
        assert!((f.slope - 2.0).abs() < 3.0 * f.slope_err, "{f:?}");
        assert!((f.slope / 2.0 - 1.0).abs() < 0.05, "{f:?}");
        assert!((f.threshold - 0.5).abs() < 0.025, "{f:?}");
        assert!((f.threshold - 0.5).abs() < 3.0 * f.threshold_err, "{f:?}");
        assert_eq!(f.threshold_lower_bound, Some(0.4));
        assert!(f.consistent_with_censored);
        assert!(f.r2 > 0.99);
        assert!(f.is_law(), "{:?}", f.flags);
    }

    /// A fit outside its physical range is flagged, not a law: a line whose threshold falls
    /// below 0 (ε̇ = 1 + x), one below the bound of runs that did not erode (eroding at
    /// τ = 1, 2, 3 on ε̇ = τ − 0.5 but not eroding at τ = 2.5), a falling line, and a line
    /// through only two points.
    #[test]
    fn unphysical_linear_fits_are_flagged() {
        let line = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
            (1..=5).map(|k| (k as f64, f(k as f64))).collect()
        };
        let negative = linear_threshold(&line(&|x| 1.0 + x)).unwrap();
        assert_eq!(negative.flags, ["threshold below 0"]);
        assert!(!negative.is_law());
        let below_bound =
            linear_threshold(&[(1.0, 0.5), (2.0, 1.5), (3.0, 2.5), (2.5, 0.0)]).unwrap();
        assert_eq!(below_bound.flags, ["threshold below the censored bound"]);
        let falling = linear_threshold(&line(&|x| 10.0 - x)).unwrap();
        assert!(
            falling.flags.contains(&"slope not above 0".to_string()),
            "{:?}",
            falling.flags
        );
        let two = linear_threshold(&[(1.0, 1.0), (2.0, 3.0)]).unwrap();
        assert_eq!(two.flags, ["two points: no error estimate"]);
        assert!(linear_threshold(&line(&|x| 2.0 * (x - 0.5)))
            .unwrap()
            .is_law());
    }

    /// Exact data give the exact line and zero errors; censored points alone give no fit
    /// but their bound.
    #[test]
    fn linear_threshold_exact_and_censored_only() {
        let f = linear_threshold(&[(1.0, 1.0), (2.0, 3.0), (3.0, 5.0)]).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-12 && (f.threshold - 0.5).abs() < 1e-12);
        assert!(f.threshold_err < 1e-6);
        assert!(linear_threshold(&[(1.0, 0.0), (2.0, 0.0)]).is_none());
        assert_eq!(
            censored_bound(&[(1.0, 0.0), (2.0, 0.0), (3.0, 1.0)]),
            Some(2.0)
        );
    }

    /// Synthetic ṁ = 3·10⁻² (P − 7·10⁻⁸)^0.75 over P = 1 … 6 ×10⁻⁷ W (the scale of the
    /// paper's Eq 9) with 1 % noise, plus two points below the threshold at ṁ = 0: a, P*
    /// and α within 3 standard errors, α within 0.05 and P* within 10 %.
    #[test]
    fn power_law_recovers_threshold_and_exponent() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (a, ps, al) = (3e-2, 7e-8, 0.75);
        let mut pts: Vec<(f64, f64)> = (0..12)
            .map(|k| {
                let p = 1e-7 + 5e-7 * k as f64 / 11.0;
                let noise = 1.0 + 0.01 * (2.0 * rng.random::<f64>() - 1.0);
                (p, a * (p - ps).powf(al) * noise)
            })
            .collect();
        pts.extend([(3e-8, 0.0), (5e-8, 0.0)]);
        let f = power_law_threshold(&pts).unwrap();
        eprintln!("{f:?}");
        assert!((f.exponent - al).abs() < 0.05, "{f:?}");
        assert!((f.threshold / ps - 1.0).abs() < 0.1, "{f:?}");
        assert!((f.exponent - al).abs() < 3.0 * f.exponent_err, "{f:?}");
        assert!((f.threshold - ps).abs() < 3.0 * f.threshold_err, "{f:?}");
        assert!(f.r2 > 0.99);
        assert!(f.is_law(), "{:?}", f.flags);
        // The fitted law reproduces the data within the noise.
        for &(p, m) in &pts[..12] {
            assert!((f.eval(p) / m - 1.0).abs() < 0.03);
        }
    }
}
