//! Laboratory erosion tests read with the energy terms (docs/science.md §6, the paper's
//! Tables 2–3): flow power P_F = i L γ_w Q, the velocity of the detached grains (pore
//! velocity v_p = Q/(S n) for seepage tests, hole velocity v_h = Q/S_h for hole erosion
//! tests), their kinetic power P_k = ½ q_s v², the transport power P_t = g q_s L, and
//! (P_k + P_t)/P_F. SI units throughout.

use serde::{Deserialize, Serialize};

/// Specific weight of water used by the paper, N/m³.
pub const GAMMA_W: f64 = 10e3;
/// Gravity for the transport power, m/s².
pub const G: f64 = 9.81;

/// One test as read from a CSV row; missing inputs are derived where the others allow
/// (S from the diameter, i from the head loss, Q from Darcy's law Q = k i S, S_h from the
/// hole diameter).
#[derive(Clone, Debug, Default, Deserialize)]
pub struct LabTest {
    pub name: String,
    /// `seepage` (suffusion) or `hole` (hole erosion test).
    pub kind: String,
    pub length_m: f64,
    pub area_m2: Option<f64>,
    pub diameter_m: Option<f64>,
    pub porosity: Option<f64>,
    pub gradient: Option<f64>,
    pub head_loss_m: Option<f64>,
    pub flow_rate_m3_s: Option<f64>,
    pub conductivity_m_s: Option<f64>,
    /// Peak erosion rate q_s, kg/s.
    pub erosion_rate_kg_s: f64,
    pub hole_area_m2: Option<f64>,
    pub hole_diameter_m: Option<f64>,
}

/// The energy terms of one test.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LabPowers {
    pub name: String,
    pub kind: String,
    pub gradient: f64,
    pub flow_rate_m3_s: f64,
    /// P_F = i L γ_w Q, W.
    pub flow_power_w: f64,
    /// v_p or v_h, m/s.
    pub grain_velocity_m_s: f64,
    /// P_k = ½ q_s v², W.
    pub kinetic_power_w: f64,
    /// P_t = g q_s L, W.
    pub transport_power_w: f64,
    /// (P_k + P_t)/P_F.
    pub solid_power_ratio: f64,
}

fn disk_area(d: f64) -> f64 {
    std::f64::consts::PI * d * d / 4.0
}

/// The energy terms of `t`, or an error naming the missing input.
pub fn powers(t: &LabTest) -> anyhow::Result<LabPowers> {
    let need = |v: Option<f64>, what: &str| {
        v.ok_or_else(|| anyhow::anyhow!("test `{}`: {what} is missing", t.name))
    };
    if t.length_m.is_nan() || t.length_m <= 0.0 {
        anyhow::bail!("test `{}`: length_m = {} must be > 0", t.name, t.length_m);
    }
    let area = t.area_m2.or(t.diameter_m.map(disk_area));
    let gradient = match (t.gradient, t.head_loss_m) {
        (Some(i), _) => i,
        (None, Some(dh)) => dh / t.length_m,
        _ => anyhow::bail!("test `{}`: gradient or head_loss_m is missing", t.name),
    };
    let q = match (t.flow_rate_m3_s, t.conductivity_m_s) {
        (Some(q), _) => q,
        // Darcy: Q = k i S.
        (None, Some(k)) => k * gradient * need(area, "area_m2 or diameter_m (for Q = k i S)")?,
        _ => anyhow::bail!(
            "test `{}`: flow_rate_m3_s or conductivity_m_s is missing",
            t.name
        ),
    };
    let velocity = match t.kind.as_str() {
        "seepage" => q / (need(area, "area_m2 or diameter_m")? * need(t.porosity, "porosity")?),
        "hole" => {
            q / need(
                t.hole_area_m2.or(t.hole_diameter_m.map(disk_area)),
                "hole_area_m2 or hole_diameter_m",
            )?
        }
        other => anyhow::bail!(
            "test `{}`: kind = `{other}`: allowed are `seepage` and `hole`",
            t.name
        ),
    };
    let flow_power = gradient * t.length_m * GAMMA_W * q;
    let kinetic = 0.5 * t.erosion_rate_kg_s * velocity * velocity;
    let transport = G * t.erosion_rate_kg_s * t.length_m;
    Ok(LabPowers {
        name: t.name.clone(),
        kind: t.kind.clone(),
        gradient,
        flow_rate_m3_s: q,
        flow_power_w: flow_power,
        grain_velocity_m_s: velocity,
        kinetic_power_w: kinetic,
        transport_power_w: transport,
        solid_power_ratio: (kinetic + transport) / flow_power,
    })
}

/// Reads a tests CSV (header: the fields of [`LabTest`]; empty cells for missing inputs).
/// Every value is checked where it is read: lengths, areas, diameters, gradients, flow
/// rates and conductivities finite and > 0, the porosity in (0, 1), the erosion rate ≥ 0,
/// at most one of each pair of alternatives (area or diameter, gradient or head loss, flow
/// rate or conductivity, hole area or hole diameter); errors name the row and the column.
pub fn read_tests(path: &std::path::Path) -> anyhow::Result<Vec<LabTest>> {
    let t =
        crate::io::table::Table::read(path, &["name", "kind", "length_m", "erosion_rate_kg_s"])?;
    let positive = |k: usize, col: &str| t.optional(k, col, |v| v > 0.0, "must be > 0");
    let mut out = Vec::new();
    for k in 0..t.rows.len() {
        for (a, b) in [
            ("area_m2", "diameter_m"),
            ("gradient", "head_loss_m"),
            ("flow_rate_m3_s", "conductivity_m_s"),
            ("hole_area_m2", "hole_diameter_m"),
        ] {
            if !t.text(k, a).is_empty() && !t.text(k, b).is_empty() {
                return Err(t
                    .error(
                        k,
                        b,
                        format!(
                            "give either `{a}` or `{b}`, not both (found {} and {})",
                            t.text(k, a),
                            t.text(k, b)
                        ),
                    )
                    .into());
            }
        }
        out.push(LabTest {
            name: t.text(k, "name").to_string(),
            kind: t.text(k, "kind").to_string(),
            length_m: t.required(k, "length_m", |v| v > 0.0, "must be > 0 (m)")?,
            area_m2: positive(k, "area_m2")?,
            diameter_m: positive(k, "diameter_m")?,
            porosity: t.optional(k, "porosity", |v| v > 0.0 && v < 1.0, "must lie in (0, 1)")?,
            gradient: positive(k, "gradient")?,
            head_loss_m: positive(k, "head_loss_m")?,
            flow_rate_m3_s: positive(k, "flow_rate_m3_s")?,
            conductivity_m_s: positive(k, "conductivity_m_s")?,
            erosion_rate_kg_s: t.required(
                k,
                "erosion_rate_kg_s",
                |v| v >= 0.0,
                "must be ≥ 0 (kg/s)",
            )?,
            hole_area_m2: positive(k, "hole_area_m2")?,
            hole_diameter_m: positive(k, "hole_diameter_m")?,
        });
    }
    Ok(out)
}

const LAB_COLUMNS: &[&str] = &[
    "name",
    "kind",
    "gradient",
    "flow_rate_m3_s",
    "flow_power_w",
    "grain_velocity_m_s",
    "kinetic_power_w",
    "transport_power_w",
    "solid_power_ratio",
];

fn lab_cells(r: &LabPowers) -> Vec<String> {
    let f = |v: f64| format!("{v:.4e}");
    vec![
        r.name.clone(),
        r.kind.clone(),
        f(r.gradient),
        f(r.flow_rate_m3_s),
        f(r.flow_power_w),
        f(r.grain_velocity_m_s),
        f(r.kinetic_power_w),
        f(r.transport_power_w),
        f(r.solid_power_ratio),
    ]
}

/// The table as Markdown.
pub fn markdown(rows: &[LabPowers]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        LAB_COLUMNS.join(" | "),
        "---|".repeat(LAB_COLUMNS.len())
    );
    for r in rows {
        s.push_str(&format!("| {} |\n", lab_cells(r).join(" | ")));
    }
    s
}

/// The lab outputs: the table of energy terms (CSV, Markdown) and the fit of a series
/// (JSON, plot).
pub const LAB_POWERS_CSV: &str = "lab_powers.csv";
pub const LAB_POWERS_MD: &str = "lab_powers.md";
pub const LAB_FIT_JSON: &str = "lab_fit.json";
pub const LAB_FIT_PNG: &str = "lab_fit.png";

/// Writes `lab_powers.csv` and `lab_powers.md` into `out`.
pub fn write_table(
    rows: &[LabPowers],
    out: &std::path::Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(out)?;
    let mut csv = LAB_COLUMNS.join(",");
    csv.push('\n');
    for r in rows {
        csv.push_str(&lab_cells(r).join(","));
        csv.push('\n');
    }
    let (c, m) = (out.join(LAB_POWERS_CSV), out.join(LAB_POWERS_MD));
    crate::io::atomic::write_string_atomic(&c, &csv)?;
    crate::io::atomic::write_string_atomic(&m, &markdown(rows))?;
    Ok(vec![c, m])
}

/// `lab fit`'s rows as (flow power W, erosion rate kg/s), and the number of distinct flow
/// powers among the eroding rows (rate > 0): each law needs one more such row than its
/// parameters, so that R² and the errors mean something (`need_linear` is required).
fn read_series(
    path: &std::path::Path,
    need_linear: usize,
    need_power: usize,
) -> anyhow::Result<(Vec<(f64, f64)>, usize)> {
    let t = crate::io::table::Table::read(path, &["flow_power_w", "erosion_rate_kg_s"])?;
    let mut pts = Vec::new();
    for k in 0..t.rows.len() {
        pts.push((
            t.required(k, "flow_power_w", |v| v >= 0.0, "must be ≥ 0 (W)")?,
            t.required(k, "erosion_rate_kg_s", |v| v >= 0.0, "must be ≥ 0 (kg/s)")?,
        ));
    }
    let eroding: Vec<f64> = pts.iter().filter(|p| p.1 > 0.0).map(|p| p.0).collect();
    let mut distinct = eroding.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() < need_linear {
        crate::invalid_input!(
            "{}: {} rows, {} with an erosion rate > 0 at {} distinct flow powers: the linear law \
             with a threshold needs at least {need_linear} such rows at distinct flow powers, the \
             power law {need_power}",
            path.display(),
            pts.len(),
            eroding.len(),
            distinct.len()
        );
    }
    Ok((pts, distinct.len()))
}

/// The panel of `lab fit`: the tests and each fitted law that is a law (printed as it is drawn).
fn fit_panel(
    pts: &[(f64, f64)],
    linear: Option<&super::fit::LinearThresholdFit>,
    power: Option<&super::fit::PowerLawFit>,
) -> anyhow::Result<crate::io::figure::Panel> {
    let x1 = pts.iter().map(|p| p.0).fold(0.0, f64::max);
    let curve = |f: &dyn Fn(f64) -> f64, x0: f64| -> Vec<(f64, f64)> {
        (0..=50)
            .map(|k| {
                let x = x0 + (x1 - x0) * k as f64 / 50.0;
                (x, f(x))
            })
            .collect()
    };
    let mut panel = crate::io::figure::Panel {
        title: "erosion rate vs flow power (Figs 16, 18, 19)".into(),
        x_label: "P_F (W)".into(),
        y_label: "q_s (kg/s)".into(),
        points: vec![("tests".into(), pts.to_vec())],
        ..Default::default()
    };
    for (name, flags) in [
        ("linear with threshold", linear.map(|f| &f.flags)),
        ("power law", power.map(|f| &f.flags)),
    ] {
        if let Some(flags) = flags.filter(|f| !f.is_empty()) {
            outln!("{name}: not a law ({})", flags.join(", "));
        }
    }
    if let Some(f) = linear.filter(|f| f.is_law()) {
        outln!(
            "linear with threshold: q_s = {:.4e} (P_F − {:.4e} W), R² = {:.4}",
            f.slope,
            f.threshold,
            f.r2
        );
        panel.series.push((
            "linear".into(),
            curve(
                &|x| (f.slope * (x - f.threshold)).max(0.0),
                f.threshold.max(0.0),
            ),
        ));
    }
    if let Some(f) = power.filter(|f| f.is_law()) {
        outln!(
            "power law: q_s = {:.4e} (P_F − {:.4e} W)^{:.3} (± {:.2}), R² = {:.4}",
            f.coefficient,
            f.threshold,
            f.exponent,
            f.exponent_err,
            f.r2
        );
        panel.series.push((
            "power law".into(),
            curve(&|x| f.eval(x), f.threshold.max(0.0)),
        ));
    }
    Ok(panel)
}

/// `lab fit`: reads `flow_power_w,erosion_rate_kg_s` rows, fits the linear law with a
/// threshold (rows at rate 0 censored) and the power law with a threshold, writes
/// `lab_fit.json` and `lab_fit.png` (linear and log axes) into `out` and prints the fits.
pub fn fit_series(
    path: &std::path::Path,
    out: &std::path::Path,
    format: crate::io::figure::FigureFormat,
) -> anyhow::Result<()> {
    use super::fit;
    let (need_linear, need_power) = (3, 4);
    let (pts, distinct) = read_series(path, need_linear, need_power)?;
    let linear = fit::linear_threshold(&pts);
    let power = if distinct >= need_power {
        fit::power_law_threshold(&pts)
    } else {
        errln!(
            "power law not fitted: it needs {need_power} eroding rows at distinct flow powers, {} has {}",
            path.display(),
            distinct
        );
        None
    };
    std::fs::create_dir_all(out)?;
    let json = serde_json::json!({ "linear_threshold": linear, "power_law_threshold": power });
    crate::io::atomic::write_string_atomic(
        &out.join(LAB_FIT_JSON),
        &serde_json::to_string_pretty(&json)?,
    )?;
    let panel = fit_panel(&pts, linear.as_ref(), power.as_ref())?;
    let mut log = panel.clone();
    log.log = true;
    log.title.push_str(", log");
    let plot = crate::io::figure::write_panels(
        &out.join(LAB_FIT_PNG),
        format,
        "lab series",
        &[panel, log],
    )?;
    outln!(
        "written: {}, {}",
        out.join(LAB_FIT_JSON).display(),
        plot.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a / b - 1.0).abs() < rel
    }

    /// Marot et al. (2009), sample 5 (the paper's §6 text): L = 5 cm, diameter 5 cm, n = 0.33,
    /// i = 8, k = 5·10⁻⁶ m/s, q_s = 0.9 mg/s.
    /// S = π 0.05²/4 = 1.9635e-3 m²; Q = k i S = 5e-6 × 8 × 1.9635e-3 = 7.854e-8 m³/s;
    /// P_F = i L γ_w Q = 8 × 0.05 × 1e4 × 7.854e-8 = 3.1416e-4 W;
    /// v_p = Q/(S n) = 7.854e-8/(1.9635e-3 × 0.33) = 1.2121e-4 m/s;
    /// P_k = ½ × 9e-7 × (1.2121e-4)² = 6.611e-15 W; P_t = 9.81 × 9e-7 × 0.05 = 4.4145e-7 W.
    /// (The paper prints P_k = 6.59e-14 W and P_t = 4.41e-6 W: ten times these, as if
    /// q_s were 9 mg/s; its Q, v_p and P_F agree.)
    #[test]
    fn seepage_formulas_by_hand() {
        let t = LabTest {
            name: "Marot".into(),
            kind: "seepage".into(),
            length_m: 0.05,
            diameter_m: Some(0.05),
            porosity: Some(0.33),
            gradient: Some(8.0),
            conductivity_m_s: Some(5e-6),
            erosion_rate_kg_s: 0.9e-6,
            ..Default::default()
        };
        let p = powers(&t).unwrap();
        assert!(close(p.flow_rate_m3_s, 7.854e-8, 1e-4));
        assert!(close(p.flow_power_w, 3.1416e-4, 1e-4));
        assert!(close(p.grain_velocity_m_s, 1.2121e-4, 1e-4));
        assert!(close(p.kinetic_power_w, 6.611e-15, 1e-3));
        assert!(close(p.transport_power_w, 4.4145e-7, 1e-4));
        assert!(close(
            p.solid_power_ratio,
            (6.611e-15 + 4.4145e-7) / 3.1416e-4,
            1e-3
        ));
    }

    /// Hole erosion test TF-2 (Regazzoni & Marot 2013, the paper's Table 3): q_s = 3.7e-4 kg/s,
    /// Q = 9e-5 m³/s, L = 0.1 m, hole diameter 10 mm, i from the head loss 1.389 m over L.
    /// S_h = π 0.01²/4 = 7.854e-5 m²; v_h = 9e-5/7.854e-5 = 1.1459 m/s;
    /// P_k = ½ × 3.7e-4 × 1.1459² = 2.429e-4 W; P_t = 9.81 × 3.7e-4 × 0.1 = 3.6297e-4 W;
    /// i = 13.89, P_F = 13.89 × 0.1 × 1e4 × 9e-5 = 1.2501 W.
    #[test]
    fn hole_formulas_by_hand() {
        let t = LabTest {
            name: "TF-2".into(),
            kind: "hole".into(),
            length_m: 0.1,
            head_loss_m: Some(1.389),
            flow_rate_m3_s: Some(9e-5),
            erosion_rate_kg_s: 3.7e-4,
            hole_diameter_m: Some(0.01),
            ..Default::default()
        };
        let p = powers(&t).unwrap();
        assert!(close(p.gradient, 13.89, 1e-9));
        assert!(close(p.grain_velocity_m_s, 1.1459, 1e-4));
        assert!(close(p.kinetic_power_w, 2.429e-4, 1e-3));
        assert!(close(p.transport_power_w, 3.6297e-4, 1e-4));
        assert!(close(p.flow_power_w, 1.2501, 1e-4));
    }

    /// Missing inputs are named.
    #[test]
    fn missing_inputs_are_named() {
        let t = LabTest {
            name: "x".into(),
            kind: "seepage".into(),
            length_m: 0.1,
            gradient: Some(1.0),
            flow_rate_m3_s: Some(1e-6),
            erosion_rate_kg_s: 1e-6,
            ..Default::default()
        };
        let e = powers(&t).unwrap_err().to_string();
        assert!(e.contains("area_m2 or diameter_m"), "{e}");
        let e = powers(&LabTest {
            kind: "pipe".into(),
            area_m2: Some(1.0),
            porosity: Some(0.3),
            ..t
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("seepage") && e.contains("pipe"), "{e}");
    }
}
