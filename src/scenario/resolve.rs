//! From the user's scenario (SI) to a checked, fully derived set-up: defaults filled, every
//! derived quantity computed (h, Δt, τ, lattice size, Mach and Reynolds estimates, memory),
//! every rule checked with an error that names the key, its value and what is allowed.
//! `erosim check` and `erosim run` both go through [`resolve`].

use std::path::Path;

use serde::Serialize;

use super::config::*;
use super::error::{invalid, ScenarioError};
use crate::lbm::boundary::{Side, SideCondition, Sides};
use crate::lbm::{Collision, Kernel, SolverConfig, FLUID};
use crate::units::Units;

/// The built-in default scenario (`erosim run` without a file): the small hole erosion
/// test.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/hole_erosion_small.toml");

/// A fluid-only scenario (channel flow past three fixed disks), the base of the scenario
/// tests.
pub const CHANNEL_SCENARIO: &str = include_str!("../../scenarios/channel_disks.toml");

impl Scenario {
    /// Parses TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.into(),
            message: e.to_string(),
        })
    }
    /// Reads and parses a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.into(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
    /// The built-in default scenario.
    pub fn builtin_default() -> Self {
        Self::from_toml_str(DEFAULT_SCENARIO, "(built-in default)")
            .expect("the built-in scenario parses")
    }
}

/// Quantities derived from a scenario, as printed by `erosim check` and saved beside a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Derived {
    pub lattice_spacing_m: f64,
    pub time_step_s: f64,
    pub tau: f64,
    /// τ⁻ of TRT (equal to τ for BGK).
    pub tau_minus: f64,
    pub lattice_viscosity: f64,
    pub nx: usize,
    pub ny: usize,
    pub fluid_nodes: usize,
    /// Position of node (0, 0), m.
    pub first_node_m: [f64; 2],
    /// Domain size represented by the lattice, m (can differ from the requested size by
    /// rounding to whole cells).
    pub effective_size_m: [f64; 2],
    pub sound_speed_m_s: f64,
    pub steps: u64,
    pub duration_s: f64,
    pub max_velocity_estimate_m_s: f64,
    /// What the velocity estimate comes from.
    pub max_velocity_source: String,
    pub max_mach_estimate: f64,
    pub reynolds_estimate: f64,
    pub reynolds_length_m: f64,
    pub obstacles: usize,
    pub memory_bytes: u64,
    pub threads: usize,
    pub time_series_every_steps: u64,
    pub vtk_every_steps: Option<u64>,
    pub png_every_steps: Option<u64>,
    /// Steps between checkpoints (None: off).
    pub checkpoint_every_steps: Option<u64>,
    /// Steps over which the open sides are ramped up (0: applied as a step).
    pub ramp_steps: u64,
    /// Steps between evaluations of the energy budget's volume terms.
    pub energy_every_steps: u64,
    /// The grains' derived numbers, when there are grains.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grains: Option<super::grains::GrainsDerived>,
}

/// A checked scenario with everything the run needs.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The scenario with every default filled in (re-runnable as it is).
    pub scenario: Scenario,
    pub units: Units,
    pub derived: Derived,
    pub collision: Collision,
    pub body_force_lattice: [f64; 2],
    pub sides: Sides,
    pub initial_density: f64,
    pub initial_velocity_lattice: [f64; 2],
    /// All disks (inline, then from the CSV file), SI.
    pub disks: Vec<Disk>,
    /// Interior solid map: [`FLUID`] or the disk index.
    pub solid: Vec<u32>,
    /// The checked grains set-up, when there are grains.
    pub grains: Option<super::grains::ResolvedGrains>,
    /// The checked erosion diagnostics, when asked for.
    pub erosion: Option<ResolvedErosion>,
}

/// The erosion diagnostics' checked set-up (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedErosion {
    pub removal_plane_x_m: f64,
    /// x range of the hole, m.
    pub hole_x_m: [f64; 2],
    pub rate_window_s: f64,
    pub save_profiles: bool,
    /// Eroded surface per metre of depth: both hole walls × hole length, m² (A in
    /// ε̇ = ṁ / A).
    pub hole_surface_m2: f64,
}

impl Resolved {
    /// The lattice-level configuration of the fluid solver.
    pub fn solver_config(&self) -> SolverConfig {
        SolverConfig {
            nx: self.derived.nx,
            ny: self.derived.ny,
            collision: self.collision,
            body_force: self.body_force_lattice,
            sides: self.sides.clone(),
            solid: self.solid.clone(),
            kernel: Kernel::AaPattern,
        }
    }
    /// SI position of node (x, y).
    pub fn node_position(&self, x: usize, y: usize) -> [f64; 2] {
        let h = self.units.h;
        [
            self.derived.first_node_m[0] + x as f64 * h,
            self.derived.first_node_m[1] + y as f64 * h,
        ]
    }
    pub fn precision(&self) -> Precision {
        self.scenario.numerics.precision
    }
}

fn positive(key: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, v, "must be a finite number > 0"))
    }
}

fn finite(key: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(key, v, "must be a finite number"))
    }
}

fn side_key(s: Side) -> String {
    format!("boundaries.{}", s.name())
}

fn spec_of(b: &Boundaries, s: Side) -> &SideSpec {
    match s {
        Side::Left => &b.left,
        Side::Right => &b.right,
        Side::Bottom => &b.bottom,
        Side::Top => &b.top,
    }
}

fn is_open(spec: &SideSpec) -> bool {
    matches!(spec, SideSpec::Pressure { .. } | SideSpec::Velocity { .. })
}

/// Checks a scenario and derives its lattice set-up. `base_dir` resolves relative paths
/// (the obstacle CSV file); `threads_override` is the command line's `--threads`.
pub fn resolve(
    scenario: &Scenario,
    base_dir: &Path,
    threads_override: Option<usize>,
) -> Result<Resolved, ScenarioError> {
    let mut sc = scenario.clone();
    let length = positive("domain.length_m", sc.domain.length_m)?;
    let height = positive("domain.height_m", sc.domain.height_m)?;
    let rho0 = positive("fluid.density_kg_m3", sc.fluid.density_kg_m3)?;
    let nu = positive(
        "fluid.kinematic_viscosity_m2_s",
        sc.fluid.kinematic_viscosity_m2_s,
    )?;
    for (k, v) in sc.fluid.body_force_n_m3.iter().enumerate() {
        finite(&format!("fluid.body_force_n_m3[{k}]"), *v)?;
    }

    // Lattice spacing.
    let r = &sc.resolution;
    let h = match (r.h_m, r.cells_per_length) {
        (Some(_), Some(_)) => {
            return Err(invalid("resolution.cells_per_length", r.cells_per_length.unwrap(), "give either `resolution.h_m` or `resolution.cells_per_length` (with `resolution.reference_length_m`), not both"))
        }
        (Some(h), None) => positive("resolution.h_m", h)?,
        (None, Some(n)) => {
            let n = positive("resolution.cells_per_length", n)?;
            let lref = r.reference_length_m.ok_or_else(|| invalid("resolution.reference_length_m", "(missing)", "required with `resolution.cells_per_length`: the length, m, that holds that many cells"))?;
            positive("resolution.reference_length_m", lref)? / n
        }
        (None, None) => return Err(invalid("resolution", "(empty)", "give `h_m` (lattice spacing, m) or `cells_per_length` with `reference_length_m`")),
    };
    if let Some(lref) = r.reference_length_m {
        positive("resolution.reference_length_m", lref)?;
    }

    // Boundaries: structural rules first (they decide the node layout).
    let b = &sc.boundaries;
    for s in Side::ALL {
        let periodic = matches!(spec_of(b, s), SideSpec::Periodic);
        let opp = matches!(spec_of(b, s.opposite()), SideSpec::Periodic);
        if periodic != opp {
            return Err(invalid(
                format!("{}.type", side_key(s)),
                if periodic {
                    "\"periodic\""
                } else {
                    "(not periodic)"
                },
                format!(
                    "periodic sides come in pairs: `{}` must be periodic too, or neither",
                    side_key(s.opposite())
                ),
            ));
        }
    }
    for (a, c) in [
        (Side::Left, Side::Bottom),
        (Side::Left, Side::Top),
        (Side::Right, Side::Bottom),
        (Side::Right, Side::Top),
    ] {
        if is_open(spec_of(b, a)) && is_open(spec_of(b, c)) {
            return Err(invalid(format!("{}.type", side_key(c)), "(pressure or velocity)", format!("`{}` is open too; two open sides may not meet at a corner: make one of them a wall or periodic", side_key(a))));
        }
    }

    // Node layout: open sides carry nodes on the boundary, walls and periodic sides half a
    // cell inside (halfway bounce-back / periodic images).
    let inset = |s: Side| if is_open(spec_of(b, s)) { 0.0 } else { 0.5 };
    let count = |extent: f64, lo: Side, hi: Side, key: &str| -> Result<usize, ScenarioError> {
        let n = (extent / h + 1.0 - inset(lo) - inset(hi)).round();
        if n < 2.0 {
            return Err(invalid(key, extent, format!("gives {n} lattice nodes at h = {h:e} m; need at least 2: refine the resolution")));
        }
        Ok(n as usize)
    };
    let nx = count(length, Side::Left, Side::Right, "domain.length_m")?;
    let ny = count(height, Side::Bottom, Side::Top, "domain.height_m")?;
    if ((nx + 2) * (ny + 2)) as u64 >= u32::MAX as u64 / 2 {
        return Err(invalid(
            "resolution.h_m",
            h,
            format!("gives {nx}×{ny} nodes, beyond the 2·10⁹ this solver indexes"),
        ));
    }
    let first = [inset(Side::Left) * h, inset(Side::Bottom) * h];
    let eff = [
        (nx as f64 - 1.0 + inset(Side::Left) + inset(Side::Right)) * h,
        (ny as f64 - 1.0 + inset(Side::Bottom) + inset(Side::Top)) * h,
    ];

    // Time step.
    let n = sc.numerics.clone();
    let n = &n;
    let tau = match (n.tau, n.time_step_s) {
        (Some(_), Some(dt)) => {
            return Err(invalid(
                "numerics.time_step_s",
                dt,
                "give either `numerics.tau` or `numerics.time_step_s`, not both",
            ))
        }
        (Some(t), None) => t,
        (None, Some(dt)) => Units::tau_from_dt(h, nu, positive("numerics.time_step_s", dt)?),
        (None, None) => Numerics::DEFAULT_TAU,
    };
    if !(tau.is_finite() && tau > 0.5) {
        let key = if n.time_step_s.is_some() {
            "numerics.time_step_s"
        } else {
            "numerics.tau"
        };
        let value = n
            .time_step_s
            .map(|d| d.to_string())
            .unwrap_or_else(|| tau.to_string());
        return Err(invalid(
            key,
            value,
            format!("τ = {tau} must be > 0.5 (ν = c_s²(τ − ½)Δt > 0)"),
        ));
    }
    if n.tau.is_none() && n.time_step_s.is_none() {
        sc.numerics.tau = Some(tau);
    }
    let dt = Units::dt_from_tau(h, nu, tau);
    let units = Units { h, dt, rho0 };
    let magic = positive("numerics.magic_parameter", n.magic_parameter)?;
    let collision = match n.collision {
        CollisionKind::Bgk => Collision::Bgk { tau },
        CollisionKind::Trt => Collision::Trt { tau, magic },
    };
    let max_mach = n.max_mach;
    if !(max_mach.is_finite() && max_mach > 0.0 && max_mach < 1.0) {
        return Err(invalid(
            "numerics.max_mach",
            max_mach,
            "must lie in (0, 1); the weakly compressible LBM needs Ma ≪ 1 (0.1 is the usual limit)",
        ));
    }
    let threads = crate::threads::effective_threads(threads_override.unwrap_or(n.threads));

    // Side conditions in lattice units, and the velocity scales they imply.
    let mut u_candidates: Vec<(f64, String)> = Vec::new();
    let mut conds: Vec<SideCondition> = Vec::new();
    for s in Side::ALL {
        let key = side_key(s);
        let spec = spec_of(b, s);
        let along = if s.is_x() { ny } else { nx };
        let cond = match spec {
            SideSpec::Periodic => SideCondition::Periodic,
            SideSpec::Wall { velocity_m_s } => {
                let v = [
                    finite(&format!("{key}.velocity_m_s[0]"), velocity_m_s[0])?,
                    finite(&format!("{key}.velocity_m_s[1]"), velocity_m_s[1])?,
                ];
                let normal = if s.is_x() { v[0] } else { v[1] };
                if normal != 0.0 {
                    let comp = if s.is_x() { 0 } else { 1 };
                    return Err(invalid(
                        format!("{key}.velocity_m_s[{comp}]"),
                        normal,
                        "a wall may only slide along itself: its normal velocity must be 0",
                    ));
                }
                let speed = v[0].hypot(v[1]);
                if speed > 0.0 {
                    u_candidates.push((speed, format!("moving wall `{key}`")));
                }
                SideCondition::Wall {
                    velocity: [
                        units.velocity_to_lattice(v[0]),
                        units.velocity_to_lattice(v[1]),
                    ],
                }
            }
            SideSpec::Pressure { pressure_pa } => {
                let p = finite(&format!("{key}.pressure_pa"), *pressure_pa)?;
                SideCondition::Pressure {
                    density: units.pressure_to_density(p),
                }
            }
            SideSpec::Velocity {
                profile,
                mean_m_s,
                max_m_s,
            } => {
                let umax = match (mean_m_s, max_m_s, profile) {
                    (Some(_), Some(m), _) => return Err(invalid(format!("{key}.max_m_s"), m, format!("give either `{key}.mean_m_s` or `{key}.max_m_s`, not both"))),
                    (None, None, _) => return Err(invalid(format!("{key}.mean_m_s"), "(missing)", "a velocity side needs `mean_m_s` or `max_m_s` (m/s, positive into the domain)")),
                    (Some(m), None, Profile::Parabolic) => 1.5 * finite(&format!("{key}.mean_m_s"), *m)?,
                    (Some(m), None, Profile::Uniform) => finite(&format!("{key}.mean_m_s"), *m)?,
                    (None, Some(m), _) => finite(&format!("{key}.max_m_s"), *m)?,
                };
                u_candidates.push((umax.abs(), format!("inflow `{key}`")));
                let nrm = s.inward_normal();
                let values: Vec<f64> = match profile {
                    Profile::Uniform => vec![umax; along],
                    Profile::Parabolic => {
                        let (lo, hi) = if s.is_x() {
                            (Side::Bottom, Side::Top)
                        } else {
                            (Side::Left, Side::Right)
                        };
                        if !matches!(spec_of(b, lo), SideSpec::Wall { .. })
                            || !matches!(spec_of(b, hi), SideSpec::Wall { .. })
                        {
                            return Err(invalid(format!("{key}.profile"), "\"parabolic\"", format!("a parabolic profile spans the channel between two walls: `{}` and `{}` must both be walls", side_key(lo), side_key(hi))));
                        }
                        (0..along)
                            .map(|k| {
                                let s = k as f64 + 0.5;
                                4.0 * umax * s * (along as f64 - s) / (along * along) as f64
                            })
                            .collect()
                    }
                };
                let ul = units.velocity_to_lattice(1.0);
                SideCondition::Velocity {
                    profile: values
                        .iter()
                        .map(|v| [v * ul * nrm[0] as f64, v * ul * nrm[1] as f64])
                        .collect(),
                }
            }
        };
        conds.push(cond);
    }
    let sides = Sides(conds.try_into().expect("four sides"));

    // Velocity scale of a pressure drop or a body force: plane Poiseuille between walls,
    // u_max = G H²/(8 μ), capped by Bernoulli's √(2ΔP/ρ₀) for a pressure drop.
    let walls_across = |x_axis: bool| {
        let (lo, hi) = if x_axis {
            (Side::Bottom, Side::Top)
        } else {
            (Side::Left, Side::Right)
        };
        matches!(spec_of(b, lo), SideSpec::Wall { .. })
            && matches!(spec_of(b, hi), SideSpec::Wall { .. })
    };
    let mu = rho0 * nu;
    for (lo, hi, len, across, x_axis) in [
        (Side::Left, Side::Right, eff[0], eff[1], true),
        (Side::Bottom, Side::Top, eff[1], eff[0], false),
    ] {
        if let (SideSpec::Pressure { pressure_pa: p0 }, SideSpec::Pressure { pressure_pa: p1 }) =
            (spec_of(b, lo), spec_of(b, hi))
        {
            let dp = (p0 - p1).abs();
            let bernoulli = (2.0 * dp / rho0).sqrt();
            let u = if walls_across(x_axis) {
                (dp / len * across * across / (8.0 * mu)).min(bernoulli)
            } else {
                bernoulli
            };
            if u > 0.0 {
                u_candidates.push((u, format!("pressure drop {}→{}", lo.name(), hi.name())));
            }
        }
    }
    let bf = sc.fluid.body_force_n_m3;
    for (k, (across, x_axis)) in [(eff[1], true), (eff[0], false)].into_iter().enumerate() {
        if bf[k] != 0.0 {
            let u = bf[k].abs() * across * across / (8.0 * mu);
            let what = if walls_across(x_axis) {
                "body force (Poiseuille)"
            } else {
                "body force (Poiseuille across the domain, rough: no walls)"
            };
            u_candidates.push((u, what.to_string()));
        }
    }
    let ini = &sc.initial;
    let p_ini = finite("initial.pressure_pa", ini.pressure_pa)?;
    let u_ini = [
        finite("initial.velocity_m_s[0]", ini.velocity_m_s[0])?,
        finite("initial.velocity_m_s[1]", ini.velocity_m_s[1])?,
    ];
    if u_ini[0] != 0.0 || u_ini[1] != 0.0 {
        u_candidates.push((u_ini[0].hypot(u_ini[1]), "initial velocity".into()));
    }
    let (u_max, u_source) =
        u_candidates
            .into_iter()
            .fold((0.0, "fluid at rest".to_string()), |acc, c| {
                if c.0 > acc.0 {
                    c
                } else {
                    acc
                }
            });
    let mach = units.velocity_to_lattice(u_max) * 3f64.sqrt();
    if mach > max_mach {
        return Err(invalid("numerics.max_mach", max_mach, format!(
            "the estimated maximum Mach number is {mach:.3} (u ≈ {u_max:.3e} m/s from {u_source}, c_s = {:.3e} m/s): lower τ or Δt (`numerics.tau`, `numerics.time_step_s`), refine the resolution, or raise `numerics.max_mach` if you accept the compressibility error", units.sound_speed())));
    }
    let re_len = sc.resolution.reference_length_m.unwrap_or(height);
    let reynolds = u_max * re_len / nu;

    // Obstacles.
    let mut disks = sc.obstacles.disks.clone();
    let inline = disks.len();
    if let Some(csv_path) = &sc.obstacles.csv {
        disks.extend(read_disks_csv(&base_dir.join(csv_path))?);
    }
    let mut solid = vec![FLUID; nx * ny];
    for (k, d) in disks.iter().enumerate() {
        let key = if k < inline {
            format!("obstacles.disks[{k}]")
        } else {
            format!("obstacles.csv (row {})", k - inline + 1)
        };
        let cx = finite(&format!("{key}.x_m"), d.x_m)?;
        let cy = finite(&format!("{key}.y_m"), d.y_m)?;
        let rad = positive(&format!("{key}.radius_m"), d.radius_m)?;
        if cx - rad < 0.0 || cx + rad > eff[0] || cy - rad < 0.0 || cy + rad > eff[1] {
            return Err(invalid(
                key,
                format!("{{ x_m = {cx}, y_m = {cy}, radius_m = {rad} }}"),
                format!(
                    "the disk must lie inside the domain [0, {:.6e}] × [0, {:.6e}] m",
                    eff[0], eff[1]
                ),
            ));
        }
        // Open sides carry Zou–He nodes: keep a clearance of one lattice spacing so that no
        // boundary node is solid or closed in by a solid.
        let clear = [
            (Side::Left, cx - rad),
            (Side::Right, eff[0] - cx - rad),
            (Side::Bottom, cy - rad),
            (Side::Top, eff[1] - cy - rad),
        ];
        if let Some((s, gap)) = clear
            .iter()
            .find(|(s, gap)| is_open(spec_of(b, *s)) && *gap < h)
        {
            return Err(invalid(key, format!("{{ x_m = {cx}, y_m = {cy}, radius_m = {rad} }}"), format!("the disk is {gap:.3e} m from the open side `{}`: keep obstacles at least one lattice spacing (h = {h:e} m) away from pressure/velocity boundaries", side_key(*s))));
        }
        let mut covered = 0;
        let (x0, x1) = (
            ((cx - rad - first[0]) / h).floor().max(0.0) as usize,
            (((cx + rad - first[0]) / h).ceil() as usize).min(nx - 1),
        );
        let (y0, y1) = (
            ((cy - rad - first[1]) / h).floor().max(0.0) as usize,
            (((cy + rad - first[1]) / h).ceil() as usize).min(ny - 1),
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (first[0] + x as f64 * h, first[1] + y as f64 * h);
                if (px - cx).powi(2) + (py - cy).powi(2) < rad * rad {
                    solid[y * nx + x] = k as u32;
                    covered += 1;
                }
            }
        }
        if covered == 0 {
            return Err(invalid(format!("{key}.radius_m"), rad, format!("the disk covers no lattice node at h = {h:e} m: use a radius of at least h or refine the resolution")));
        }
    }
    // The filled scenario lists every disk inline, so it re-runs from any folder.
    sc.obstacles = Obstacles {
        disks: disks.clone(),
        csv: None,
    };
    let fluid_nodes = solid.iter().filter(|&&o| o == FLUID).count();
    if fluid_nodes == 0 {
        return Err(invalid(
            "obstacles",
            format!("{} disks", disks.len()),
            "the obstacles cover every node: no fluid left",
        ));
    }

    // Run length and output intervals.
    let steps = match (sc.run.duration_s, sc.run.steps) {
        (Some(_), Some(s)) => {
            return Err(invalid(
                "run.steps",
                s,
                "give either `run.duration_s` or `run.steps`, not both",
            ))
        }
        (Some(d), None) => (positive("run.duration_s", d)? / dt).ceil().max(1.0) as u64,
        (None, Some(0)) => return Err(invalid("run.steps", 0, "must be ≥ 1")),
        (None, Some(s)) => s,
        (None, None) => {
            return Err(invalid(
                "run",
                "(empty)",
                "give `duration_s` (physical time, s) or `steps` (lattice steps)",
            ))
        }
    };
    let interval = |key: &str, e: &Every| -> Result<Option<u64>, ScenarioError> {
        match (e.every_s, e.every_steps) {
            (Some(_), Some(n)) => Err(invalid(
                format!("output.{key}.every_steps"),
                n,
                format!(
                    "give either `output.{key}.every_s` or `output.{key}.every_steps`, not both"
                ),
            )),
            (Some(s), None) => Ok(Some(
                (positive(&format!("output.{key}.every_s"), s)? / dt)
                    .round()
                    .max(1.0) as u64,
            )),
            (None, Some(0)) => Err(invalid(
                format!("output.{key}.every_steps"),
                0,
                "must be ≥ 1",
            )),
            (None, Some(n)) => Ok(Some(n)),
            (None, None) => Ok(None),
        }
    };
    let out = &sc.output;
    let ts_every = interval("time_series", &out.time_series)?.unwrap_or((steps / 200).max(1));
    let vtk_every = interval("vtk", &out.vtk)?;
    let png_every = interval("png", &out.png)?;
    let checkpoint_every = if out.checkpoint.enabled {
        Some(interval("checkpoint", &out.checkpoint)?.unwrap_or((steps / 10).max(1)))
    } else {
        None
    };

    let grains = match &sc.grains {
        None => None,
        Some(spec) => {
            let mut walls = Vec::new();
            for s in Side::ALL {
                if let SideSpec::Wall { velocity_m_s } = spec_of(b, s) {
                    let (point, normal) = match s {
                        Side::Left => ([0.0, 0.0], [1.0, 0.0]),
                        Side::Right => ([eff[0], 0.0], [-1.0, 0.0]),
                        Side::Bottom => ([0.0, 0.0], [0.0, 1.0]),
                        Side::Top => ([0.0, eff[1]], [0.0, -1.0]),
                    };
                    let mut w = crate::dem::Wall::new(point, normal);
                    w.velocity = *velocity_m_s;
                    walls.push(w);
                }
            }
            Some(super::grains::resolve_grains(
                spec, eff, dt, walls, &disks, base_dir,
            )?)
        }
    };
    let stop_mach = n.stop_mach;
    if !(stop_mach.is_finite() && stop_mach > 0.0 && stop_mach <= 1.0) {
        return Err(invalid(
            "numerics.stop_mach",
            stop_mach,
            "must be in (0, 1]: the measured Mach number at which a run stops",
        ));
    }
    let erosion = match (&sc.erosion, &grains) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(invalid(
                "erosion",
                "(section present)",
                "needs a [grains] section: erosion is measured on grains",
            ))
        }
        (Some(e), Some(g)) => Some(resolve_erosion(e, g, eff, h, spec_of(b, Side::Right))?),
    };
    let ramp_s = sc.boundaries.ramp_s;
    if !(ramp_s.is_finite() && ramp_s >= 0.0) {
        return Err(invalid(
            "boundaries.ramp_s",
            ramp_s,
            "must be ≥ 0 s (0: the pressure or velocity is applied as a step)",
        ));
    }
    let ramp_steps = (ramp_s / dt).round() as u64;
    let energy_every_steps = sc.output.energy_every_steps;
    if energy_every_steps == 0 {
        return Err(invalid(
            "output.energy_every_steps",
            0,
            "must be ≥ 1 (steps between evaluations of the energy budget's volume terms)",
        ));
    }
    let bytes_per = if n.precision == Precision::F32 { 4 } else { 8 };
    let memory_bytes = ((nx + 2) * (ny + 2) * 9 * bytes_per + nx * ny * (4 + 8 * 8)) as u64;
    let (wp, wm) = collision.omegas();
    let _ = wp;
    let derived = Derived {
        lattice_spacing_m: h,
        time_step_s: dt,
        tau,
        tau_minus: 1.0 / wm,
        lattice_viscosity: collision.lattice_viscosity(),
        nx,
        ny,
        fluid_nodes,
        first_node_m: first,
        effective_size_m: eff,
        sound_speed_m_s: units.sound_speed(),
        steps,
        duration_s: steps as f64 * dt,
        max_velocity_estimate_m_s: u_max,
        max_velocity_source: u_source,
        max_mach_estimate: mach,
        reynolds_estimate: reynolds,
        reynolds_length_m: re_len,
        obstacles: disks.len(),
        memory_bytes,
        threads,
        time_series_every_steps: ts_every,
        vtk_every_steps: vtk_every,
        png_every_steps: png_every,
        checkpoint_every_steps: checkpoint_every,
        ramp_steps,
        energy_every_steps,
        grains: grains.as_ref().map(|g| g.derived.clone()),
    };
    Ok(Resolved {
        scenario: sc,
        units,
        derived,
        collision,
        body_force_lattice: [
            units.force_density_to_lattice(bf[0]),
            units.force_density_to_lattice(bf[1]),
        ],
        sides,
        initial_density: units.pressure_to_density(p_ini),
        initial_velocity_lattice: [
            units.velocity_to_lattice(u_ini[0]),
            units.velocity_to_lattice(u_ini[1]),
        ],
        disks,
        solid,
        grains,
        erosion,
    })
}

/// Checks `[erosion]` against the assembly and the domain.
fn resolve_erosion(
    e: &crate::scenario::config::ErosionSpec,
    g: &super::grains::ResolvedGrains,
    eff: [f64; 2],
    h: f64,
    right: &SideSpec,
) -> Result<ResolvedErosion, ScenarioError> {
    let a = &g.spec.assembly;
    let (x0, x1) = (a.x_m, a.x_m + a.width_m);
    // A generous largest radius: d_mean (d_max/d_mean ≈ 1.3 for the paper's 1.93 ratio).
    let r_max = g.derived.mean_diameter_m;
    let plane = e.removal_plane_x_m;
    let margin = if matches!(right, SideSpec::Pressure { .. } | SideSpec::Velocity { .. }) {
        r_max + 2.0 * h
    } else {
        0.0
    };
    if !(plane.is_finite() && plane > x1 && plane < eff[0] - margin) {
        return Err(invalid(
            "erosion.removal_plane_x_m",
            plane,
            format!(
                "must lie downstream of the assembly (x > {x1:.4e} m) and more than a grain                  radius plus 2 h upstream of the outlet (x < {:.4e} m), so that no grain covers                  pressure-boundary nodes",
                eff[0] - margin
            ),
        ));
    }
    let hole = e.hole_x_m.unwrap_or([x0, x1]);
    if !(hole[0].is_finite()
        && hole[1].is_finite()
        && hole[0] >= 0.0
        && hole[1] > hole[0] + h
        && hole[1] <= eff[0])
    {
        return Err(invalid(
            "erosion.hole_x_m",
            format!("[{}, {}]", hole[0], hole[1]),
            format!("must be [x_start, x_end] within the domain [0, {:.4e}] m, longer than one lattice spacing", eff[0]),
        ));
    }
    let w = e.rate_window_s;
    if !(w.is_finite() && w > 0.0) {
        return Err(invalid("erosion.rate_window_s", w, "must be > 0 s"));
    }
    Ok(ResolvedErosion {
        removal_plane_x_m: plane,
        hole_x_m: hole,
        rate_window_s: w,
        save_profiles: e.save_profiles,
        hole_surface_m2: 2.0 * (hole[1] - hole[0]),
    })
}

/// Reads disks from a CSV file with header `x_m,y_m,radius_m`.
fn read_disks_csv(path: &Path) -> Result<Vec<Disk>, ScenarioError> {
    let err = |message: String| ScenarioError::ObstacleCsv {
        path: path.into(),
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| err(e.to_string()))?;
    let headers = rdr.headers().map_err(|e| err(e.to_string()))?.clone();
    for col in ["x_m", "y_m", "radius_m"] {
        if !headers.iter().any(|h| h == col) {
            return Err(err(format!(
                "missing column `{col}`; the header must name x_m, y_m, radius_m (found: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            )));
        }
    }
    let mut disks = Vec::new();
    for (row, rec) in rdr.deserialize::<Disk>().enumerate() {
        disks.push(rec.map_err(|e| err(format!("row {}: {e}", row + 1)))?);
    }
    Ok(disks)
}
