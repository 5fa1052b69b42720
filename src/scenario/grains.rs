//! Resolution of the `[grains]` section: checks with errors naming the key, the contact
//! law in per-contact form, the DEM time step and the number of DEM substeps per fluid
//! step, and the assembly (generated or read from CSV), placed in the domain.

use std::path::Path;

use serde::Serialize;

use super::config::{AssemblySpec, Band, ContactSpec, Disk, GrainsSpec};
use super::error::{invalid, ScenarioError};
use crate::dem::packing::{Packing, PackingSpec};
use crate::dem::{ContactLaw, Wall};

/// Where the assembly comes from.
#[derive(Clone, Debug)]
pub enum AssemblySource {
    Generate(PackingSpec),
    Loaded(Packing),
}

/// Derived numbers of the grains, printed by `erosim check`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GrainsDerived {
    /// Number of grains (an estimate before a generated assembly exists).
    pub grains: usize,
    pub grains_is_estimate: bool,
    pub mean_diameter_m: f64,
    pub smallest_diameter_m: f64,
    /// √(m_min / k_n), s.
    pub critical_time_step_s: f64,
    /// DEM step actually used: the fluid step divided by `substeps`, s.
    pub time_step_s: f64,
    /// DEM substeps per fluid step.
    pub substeps: u64,
}

/// The checked grains set-up.
#[derive(Clone, Debug)]
pub struct ResolvedGrains {
    pub spec: GrainsSpec,
    pub law: ContactLaw,
    pub derived: GrainsDerived,
    pub source: AssemblySource,
    /// Domain walls the grains feel (the sides of the domain that are walls).
    pub walls: Vec<Wall>,
    /// `grains.bonds_csv`: the pairs to bond, by row of the assembly file (b: the row, or
    /// with `wall` the index in `walls`), with their strengths (N/m).
    pub bonds: Option<Vec<crate::dem::ListedBond>>,
}

fn check_range(key: &str, v: f64, ok: bool, allowed: &str) -> Result<f64, ScenarioError> {
    if v.is_finite() && ok {
        Ok(v)
    } else {
        Err(invalid(key, v, allowed))
    }
}

/// Checks `[grains]`; `domain` is the size the lattice represents, `h_lattice` the
/// lattice spacing, `dt_fluid` the fluid step, `walls` the domain walls, `disks` the fixed obstacles.
pub fn resolve_grains(
    spec: &GrainsSpec,
    domain: [f64; 2],
    h_lattice: f64,
    dt_fluid: f64,
    walls: Vec<Wall>,
    disks: &[Disk],
    base_dir: &Path,
) -> Result<ResolvedGrains, ScenarioError> {
    check_ranges(spec)?;
    let (c, a) = (&spec.contact, &spec.assembly);
    let (rho, frac, kn) = (spec.density_kg_m3, spec.dt_fraction, c.kn_over_d_n_m2);
    let law = ContactLaw {
        kn_per_d: kn,
        ks_over_kn: c.ks_over_kn,
        tan_friction: c.friction_angle_deg.to_radians().tan(),
        cohesion_n_per_d: c.cohesion_n_over_d_n_m,
        cohesion_s_per_d: c.cohesion_s_over_d_n_m,
        damping_ratio: ContactLaw::damping_ratio_for_restitution(spec.restitution),
        bond_rolling_ratio: c.bond_rolling_ratio,
        bond_rolling_strength: c.bond_rolling_strength_ratio,
        bond_rolling_eta: c.bond_rolling_eta,
        wall_cohesion_per_d: wall_cohesion(c)?,
    };
    let (w, h) = assembly_size(spec, domain)?;
    let (source, d_mean, d_min, mut count, estimate) = assembly_source(spec, w, h, base_dir)?;
    if let Some(b) = &a.remove_band {
        count = grains_outside_band(b, a, h, &source, count)?;
    }
    check_hydrodynamic_radius(spec, d_min, h_lattice)?;
    // √(m/k_n) is smallest for the smallest grain.
    let critical = crate::dem::disc_critical_time_step(rho, kn, d_min);
    let substeps = (dt_fluid / (frac * critical)).ceil().max(1.0) as u64;
    let resolved = ResolvedGrains {
        spec: spec.clone(),
        law,
        derived: GrainsDerived {
            grains: count,
            grains_is_estimate: estimate,
            mean_diameter_m: d_mean,
            smallest_diameter_m: d_min,
            critical_time_step_s: critical,
            time_step_s: dt_fluid / substeps as f64,
            substeps,
        },
        bonds: None,
        source,
        walls,
    };
    let mut resolved = resolved;
    if let Some(file) = &spec.bonds_csv {
        resolved.bonds = Some(listed_bonds(spec, file, &resolved.walls, base_dir)?);
    }
    if let AssemblySource::Loaded(p) = &resolved.source {
        check_fixed_overlaps(&resolved, p, disks)?;
    }
    Ok(resolved)
}

/// Checks `grains.assembly.remove_band` (`b`) against the assembly `a` of height `h` (m) and
/// gives the number of grains it leaves: those outside it, counted for a loaded assembly, by
/// the uncovered share of the height for a generated one (`count` grains in all).
fn grains_outside_band(
    b: &Band,
    a: &AssemblySpec,
    h: f64,
    source: &AssemblySource,
    count: usize,
) -> Result<usize, ScenarioError> {
    check_range(
        "grains.assembly.remove_band.width_m",
        b.width_m,
        b.width_m > 0.0,
        "must be > 0",
    )?;
    check_range(
        "grains.assembly.remove_band.y_m",
        b.y_m,
        b.y_m >= a.y_m && b.y_m <= a.y_m + h,
        &format!(
            "the band centre must lie within the assembly, [{}, {}] m",
            a.y_m,
            a.y_m + h
        ),
    )?;
    let (lo, hi) = (b.y_m - 0.5 * b.width_m, b.y_m + 0.5 * b.width_m);
    if lo <= a.y_m && hi >= a.y_m + h {
        return Err(invalid(
            "grains.assembly.remove_band.width_m",
            b.width_m,
            format!(
                "the band [{lo:.4e}, {hi:.4e}] m covers the whole assembly [{}, {}] m: no \
                 grain would remain; the band must be narrower than the assembly",
                a.y_m,
                a.y_m + h
            ),
        ));
    }
    Ok(match source {
        AssemblySource::Loaded(p) => {
            let mut left = p.clone();
            left.remove_band(b.y_m - a.y_m, b.width_m);
            left.len()
        }
        AssemblySource::Generate(_) => {
            let covered = hi.min(a.y_m + h) - lo.max(a.y_m);
            (count as f64 * (1.0 - covered / h)).round() as usize
        }
    })
}

/// The fluid must see every coupled grain: its hydrodynamic disk at least one lattice
/// spacing across (a smaller one may cover no node, or one node that flickers).
fn check_hydrodynamic_radius(
    spec: &GrainsSpec,
    d_min: f64,
    h_lattice: f64,
) -> Result<(), ScenarioError> {
    let a = &spec.assembly;
    let r_h_min = 0.5 * spec.hydrodynamic_radius_ratio * d_min;
    if !(spec.coupled && r_h_min < 0.5 * h_lattice) {
        return Ok(());
    }
    let (key, value) = match a.d_mean_m {
        Some(_) => ("grains.assembly.size_ratio", a.size_ratio.to_string()),
        None => ("grains.assembly.csv", a.csv.clone().unwrap_or_default()),
    };
    Err(invalid(
        key,
        value,
        format!(
            "the smallest grain (d = {d_min:.3e} m) has a hydrodynamic radius r_h = {r_h_min:.3e} m \
             (`grains.hydrodynamic_radius_ratio` = {}) below half a lattice spacing \
             (h = {h_lattice:.3e} m): the fluid would not see it; use larger grains, a smaller \
             size ratio, or a finer lattice",
            spec.hydrodynamic_radius_ratio
        ),
    ))
}

/// `grains.bonds_csv` read against the assembly file: each pair by the rows of its grains,
/// −1 and −2 the bottom and top walls.
fn listed_bonds(
    spec: &GrainsSpec,
    file: &str,
    walls: &[Wall],
    base_dir: &Path,
) -> Result<Vec<crate::dem::ListedBond>, ScenarioError> {
    use crate::io::table::Table;
    let key = "grains.bonds_csv";
    let Some(assembly) = &spec.assembly.csv else {
        return Err(invalid(
            key,
            file,
            "needs an assembly file (`grains.assembly.csv`), whose ids it names",
        ));
    };
    if !spec.bond_at_start {
        return Err(invalid(
            key,
            file,
            "bonds at the start: set `grains.bond_at_start = true` too",
        ));
    }
    if spec.assembly.remove_band.is_some() {
        return Err(invalid(key, file, "names the grains of the assembly file as it is: leave out `grains.assembly.remove_band`"));
    }
    let grains = Table::read(&base_dir.join(assembly), &["id"])
        .map_err(|e| invalid(key, file, format!("{e:#}")))?;
    let rows: std::collections::HashMap<String, u32> = (0..grains.rows.len())
        .map(|k| (grains.text(k, "id").to_string(), k as u32))
        .collect();
    let wall = |up: bool| {
        walls
            .iter()
            .position(|w| (w.normal[1] < 0.0) == up && w.normal[1] != 0.0)
    };
    let t = Table::read(&base_dir.join(file), &["id1", "id2", "cohesion_n"])
        .map_err(|e| invalid(key, file, format!("{e:#}")))?;
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        let end = |col: &str| -> Result<(u32, bool), ScenarioError> {
            let text = t.text(k, col);
            match text {
                "-1" | "-2" => wall(text == "-2").map(|w| (w as u32, true)).ok_or_else(|| {
                    invalid(key, file, format!("row {}: `{col}` = {text} names the {} wall, which this domain does not have", k + 1, if text == "-1" { "bottom" } else { "top" }))
                }),
                _ => rows.get(text).map(|&r| (r, false)).ok_or_else(|| {
                    invalid(key, file, format!("row {}: `{col}` = `{text}` is not an id of {assembly}, nor −1/−2 (a wall)", k + 1))
                }),
            }
        };
        let ((a, wa), (b, wb)) = (end("id1")?, end("id2")?);
        let cohesion = t
            .required(
                k,
                "cohesion_n",
                |v| v > 0.0,
                "must be > 0 (N per metre of depth)",
            )
            .map_err(|e| invalid(key, file, format!("{e:#}")))?;
        let (a, b, wall) = match (wa, wb) {
            (false, w) => (a, b, w),
            (true, false) => (b, a, true),
            (true, true) => {
                return Err(invalid(
                    key,
                    file,
                    format!("row {}: a bond between two walls", k + 1),
                ))
            }
        };
        out.push(crate::dem::ListedBond {
            a,
            b,
            wall,
            cohesion,
        });
    }
    Ok(out)
}

/// The cohesions of grain–wall bonds, [C_n/d, C_s/d] (N/m), where either key is set (the
/// other then takes the grain–grain value); None: the grain–grain ones, as in the paper.
fn wall_cohesion(c: &ContactSpec) -> Result<Option<[f64; 2]>, ScenarioError> {
    if c.wall_cohesion_n_over_d_n_m.is_none() && c.wall_cohesion_s_over_d_n_m.is_none() {
        return Ok(None);
    }
    let n = c
        .wall_cohesion_n_over_d_n_m
        .unwrap_or(c.cohesion_n_over_d_n_m);
    let s = c
        .wall_cohesion_s_over_d_n_m
        .unwrap_or(c.cohesion_s_over_d_n_m);
    check_range(
        "grains.contact.wall_cohesion_n_over_d_n_m",
        n,
        n >= 0.0,
        "must be ≥ 0 (N/m)",
    )?;
    check_range(
        "grains.contact.wall_cohesion_s_over_d_n_m",
        s,
        s >= 0.0,
        "must be ≥ 0 (N/m)",
    )?;
    Ok(Some([n, s]))
}

/// Every range rule of `[grains]`, in the order they are checked: key, value, rule, what
/// is allowed.
fn check_ranges(spec: &GrainsSpec) -> Result<(), ScenarioError> {
    let c = &spec.contact;
    let a = &spec.assembly;
    type Rule = (&'static str, f64, fn(f64) -> bool, &'static str);
    let rules: [Rule; 20] = [
        ("grains.density_kg_m3", spec.density_kg_m3, |v| (10.0..=25_000.0).contains(&v), "must lie in [10, 25000] kg/m³ (quartz: 2650)"),
        ("grains.dt_fraction", spec.dt_fraction, |v| v > 0.0 && v <= 1.0, "must lie in (0, 1]: the fraction of the critical step √(m_min/k_n) used (0.1 by default)"),
        ("grains.local_damping", spec.local_damping, |v| (0.0..1.0).contains(&v), "must lie in [0, 1) (Cundall's α; 0 = off)"),
        ("grains.restitution", spec.restitution, |v| v > 0.0 && v <= 1.0, "must lie in (0, 1] (1 = no dashpots)"),
        ("grains.gravity_m_s2[0]", spec.gravity_m_s2[0], |_| true, "must be finite"),
        ("grains.gravity_m_s2[1]", spec.gravity_m_s2[1], |_| true, "must be finite"),
        ("grains.bond_gap_over_d", spec.bond_gap_over_d, |v| (0.0..0.5).contains(&v), "must lie in [0, 0.5) mean diameters"),
        ("grains.hydrodynamic_radius_ratio", spec.hydrodynamic_radius_ratio, |v| v > 0.0 && v <= 1.0, "must lie in (0, 1]: the fraction of the grain radius the fluid sees as solid"),
        ("grains.fluid_velocity_filter", spec.fluid_velocity_filter, |v| v > 0.0 && v <= 1.0, "must lie in (0, 1] (1: no filter)"),
        ("grains.max_step_displacement_h", spec.max_step_displacement_h, |v| v > 0.0 && v <= 1.0, "must lie in (0, 1] lattice spacings per fluid step"),
        ("grains.contact.kn_over_d_n_m2", c.kn_over_d_n_m2, |v| v > 0.0, "must be > 0 (N/m², paper: 150e6)"),
        ("grains.contact.ks_over_kn", c.ks_over_kn, |v| v >= 0.0, "must be ≥ 0 (paper: 0.4)"),
        ("grains.contact.friction_angle_deg", c.friction_angle_deg, |v| (0.0..90.0).contains(&v), "must lie in [0, 90) degrees"),
        ("grains.contact.cohesion_n_over_d_n_m", c.cohesion_n_over_d_n_m, |v| v >= 0.0, "must be ≥ 0 (N/m)"),
        ("grains.contact.cohesion_s_over_d_n_m", c.cohesion_s_over_d_n_m, |v| v >= 0.0, "must be ≥ 0 (N/m)"),
        ("grains.contact.bond_rolling_ratio", c.bond_rolling_ratio, |v| v >= 0.0, "must be ≥ 0 (k_r / (k_s (d/2)²); 0: bonds roll freely, as in the paper)"),
        ("grains.assembly.x_m", a.x_m, |v| v >= 0.0, "must be ≥ 0: the assembly lies inside the domain"),
        ("grains.assembly.y_m", a.y_m, |v| v >= 0.0, "must be ≥ 0: the assembly lies inside the domain"),
        ("grains.assembly.width_m", a.width_m, |v| v > 0.0, "must be > 0"),
        ("grains.assembly.height_m", a.height_m, |v| v > 0.0, "must be > 0"),
    ];
    for (key, v, ok, allowed) in rules {
        check_range(key, v, ok(v), allowed)?;
    }
    if spec.min_bonds > 0 && (!spec.bond_at_start || spec.bonds_csv.is_some()) {
        return Err(invalid(
            "grains.min_bonds",
            spec.min_bonds,
            "needs `grains.bond_at_start = true` and no `grains.bonds_csv`: it prunes the bonds made at the start",
        ));
    }
    if spec.min_bonds > 6 {
        return Err(invalid(
            "grains.min_bonds",
            spec.min_bonds,
            "must lie in [0, 6]: a disc among others of similar size has at most about six neighbours",
        ));
    }
    for (key, v) in [
        (
            "grains.contact.bond_rolling_strength_ratio",
            c.bond_rolling_strength_ratio,
        ),
        ("grains.contact.bond_rolling_eta", c.bond_rolling_eta),
    ] {
        if let Some(v) = v {
            check_range(key, v, v >= 0.0, "must be ≥ 0 (unset: no rolling strength)")?;
            if c.bond_rolling_ratio == 0.0 {
                return Err(ScenarioError::Invalid {
                    key: key.into(),
                    value: v.to_string(),
                    allowed: "needs grains.contact.bond_rolling_ratio > 0 (a rolling strength caps the bond's moment, and bonds without rolling stiffness carry none)".into(),
                });
            }
        }
    }
    if let Some(t) = spec.freeze_hydrodynamic_forces_s {
        let key = "grains.freeze_hydrodynamic_forces_s";
        check_range(
            key,
            t,
            t >= 0.0,
            "must be ≥ 0 s (the time from which the grains' hydrodynamic forces are held)",
        )?;
    }
    Ok(())
}

/// The assembly rectangle's size, m, checked to lie inside the domain (`domain` the size
/// the lattice represents).
fn assembly_size(spec: &GrainsSpec, domain: [f64; 2]) -> Result<(f64, f64), ScenarioError> {
    let a = &spec.assembly;
    let (w, h) = (a.width_m, a.height_m);
    // The lattice rounds the domain to whole cells (by up to half a cell): an assembly
    // whose far edge lies within 1 % of its size from the domain's edge is snapped to it,
    // so that no generated grain starts inside a wall and an assembly meant to fill the
    // channel touches (and is bonded to) both walls.
    let slack = 1e-2 * w.min(h);
    let snap = |start: f64, size: f64, edge: f64| {
        if (start + size - edge).abs() <= slack {
            edge - start
        } else {
            size
        }
    };
    let size = (snap(a.x_m, w, domain[0]), snap(a.y_m, h, domain[1]));
    if a.x_m + a.width_m > domain[0] + slack || a.y_m + a.height_m > domain[1] + slack {
        return Err(invalid(
            "grains.assembly",
            format!(
                "[{}, {}] × [{}, {}] m",
                a.x_m,
                a.x_m + a.width_m,
                a.y_m,
                a.y_m + a.height_m
            ),
            format!(
                "the assembly must lie inside the domain [0, {:.6e}] × [0, {:.6e}] m",
                domain[0], domain[1]
            ),
        ));
    }
    Ok(size)
}

/// Where the assembly of the `w` × `h` rectangle comes from (generated or loaded), with
/// its mean and smallest diameters and its grain count (an estimate when generated).
fn assembly_source(
    spec: &GrainsSpec,
    w: f64,
    h: f64,
    base_dir: &Path,
) -> Result<(AssemblySource, f64, f64, usize, bool), ScenarioError> {
    let a = &spec.assembly;
    Ok(match (a.d_mean_m, &a.csv) {
        (Some(_), Some(_)) => return Err(invalid("grains.assembly.csv", a.csv.as_deref().unwrap_or(""), "give either `grains.assembly.d_mean_m` (generate) or `grains.assembly.csv` (load), not both")),
        (None, None) => return Err(invalid("grains.assembly.d_mean_m", "(missing)", "give `d_mean_m` (m) to generate an assembly, or `csv` to load one")),
        (Some(d), None) => {
            let d = check_range("grains.assembly.d_mean_m", d, d > 0.0, "must be > 0 (m)")?;
            let ratio = check_range("grains.assembly.size_ratio", a.size_ratio, a.size_ratio >= 1.0, "d_max/d_min must be ≥ 1")?;
            if w < 2.0 * d || h < 2.0 * d {
                return Err(invalid("grains.assembly.d_mean_m", d, format!("the assembly rectangle {w:e} × {h:e} m must be at least two mean diameters across")));
            }
            let d_min = 2.0 * d / (1.0 + ratio);
            let d_max = ratio * d_min;
            // E[d²] of the uniform distribution, and the jamming fraction ≈ 0.83.
            let ed2 = (d_min * d_min + d_min * d_max + d_max * d_max) / 3.0;
            let n = (0.83 * w * h / (std::f64::consts::PI * ed2 / 4.0)).round() as usize;
            (AssemblySource::Generate(PackingSpec { width: w, height: h, d_mean: d, size_ratio: ratio, seed: a.seed }), d, d_min, n, true)
        }
        (None, Some(csv)) => {
            let path = base_dir.join(csv);
            let p = Packing::load_csv(&path, w, h).map_err(|e| invalid("grains.assembly.csv", csv, format!("{e:#}")))?;
            if p.is_empty() {
                return Err(invalid("grains.assembly.csv", csv, "the file holds no grains"));
            }
            let d_mean = 2.0 * p.radius.iter().sum::<f64>() / p.len() as f64;
            let d_min = 2.0 * p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
            let n = p.len();
            (AssemblySource::Loaded(p), d_mean, d_min, n, false)
        }
    })
}

/// Grains must not overlap the fixed obstacles.
pub(crate) fn check_fixed_overlaps(
    r: &ResolvedGrains,
    p: &Packing,
    disks: &[Disk],
) -> Result<(), ScenarioError> {
    let (ox, oy) = (r.spec.assembly.x_m, r.spec.assembly.y_m);
    for (k, (q, rad)) in p.pos.iter().zip(&p.radius).enumerate() {
        for (j, d) in disks.iter().enumerate() {
            let dist = ((q[0] + ox - d.x_m).powi(2) + (q[1] + oy - d.y_m).powi(2)).sqrt();
            if dist < rad + d.radius_m {
                return Err(invalid("grains.assembly", format!("grain {k} at ({:.4e}, {:.4e}) m", q[0] + ox, q[1] + oy), format!("overlaps the fixed disk obstacles.disks[{j}]: grains and fixed obstacles must not overlap")));
            }
        }
    }
    Ok(())
}
