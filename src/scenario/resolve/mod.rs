//! From the user's scenario (SI) to a checked, fully derived set-up: defaults filled, every
//! derived quantity computed (h, Δt, τ, lattice size, Mach and Reynolds estimates, memory),
//! every rule checked with an error that names the key, its value and what is allowed.
//! `erosim check` and `erosim run` both go through [`resolve`].

use std::path::Path;

use serde::Serialize;

use super::config::*;
use super::error::{finite, invalid, positive, ScenarioError};
use super::obstacles::resolve_obstacles;
use super::sides::{self, spec_of};
use crate::lbm::boundary::{Side, Sides};
use crate::lbm::lattice::mach;
use crate::lbm::{BoundaryConfig, Collision, Kernel, SolverConfig};
use crate::units::Units;

mod engine;
mod schedule;
use engine::check_engine_model;
pub use schedule::MAX_STEP_COUNT;
use schedule::{output_schedule, ramp_and_energy_steps, run_limits};

/// The largest TRT magic parameter Λ a scenario may set (`numerics.magic_parameter`).
pub const MAX_MAGIC: f64 = 1.0;
/// The built-in default scenario (`erosim run` without a file): the small hole erosion
/// test.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/hole_erosion_small.toml");

/// A fluid-only scenario (channel flow past three fixed disks), the base of the scenario
/// tests.
pub const CHANNEL_SCENARIO: &str = include_str!("../../../scenarios/channel_disks.toml");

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
    /// Steps between the rows of `grains.csv` (None: off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grains_every_steps: Option<u64>,
    /// Steps over which the open sides are ramped up (0: applied as a step).
    pub ramp_steps: u64,
    /// Steps between evaluations of the energy budget's volume terms.
    pub energy_every_steps: u64,
    /// `output.lattice_energy_every_steps`.
    pub lattice_energy_every_steps: u64,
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
    /// ρ₀ and ν, checked.
    pub fluid: FluidConstants,
    /// The limits the run stops at, checked.
    pub limits: RunLimits,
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
    /// The solver's links: the scheme, the grains' momentum exchange, the span gaps of a
    /// coupled assembly, and the fixed disks' circles (lattice units) when no grains are
    /// coupled (a coupled run's fixed disks are grains, whose circles the coupling gives
    /// at every remap).
    pub fn boundary_config(&self) -> BoundaryConfig {
        let coupled = self.grains.as_ref().is_some_and(|g| g.spec.coupled);
        let (h, o) = (self.units.h, self.derived.first_node_m);
        BoundaryConfig {
            scheme: self.scenario.numerics.boundary,
            exchange: self
                .grains
                .as_ref()
                .map_or_else(Default::default, |g| g.spec.momentum_exchange),
            // Dense assemblies cut the rows into short spans (see `DENSE_SPAN_GAP_MAX`).
            span_gap_max: if coupled {
                crate::lbm::DENSE_SPAN_GAP_MAX
            } else {
                0
            },
            disks: if coupled {
                Vec::new()
            } else {
                self.disks
                    .iter()
                    .map(|d| [(d.x_m - o[0]) / h, (d.y_m - o[1]) / h, d.radius_m / h])
                    .collect()
            },
        }
    }
    /// What erosim's coupling is built from, when the grains are coupled. The fixed disks
    /// are the first (fixed) grains, seen at their full radius.
    pub fn coupling_params(&self) -> Option<crate::coupling::CouplingParams> {
        let g = self.grains.as_ref().filter(|g| g.spec.coupled)?;
        Some(crate::coupling::CouplingParams {
            full_radius_grains: self.disks.len(),
            velocity_filter: g.spec.fluid_velocity_filter,
            fluid_velocity: g.spec.fluid_velocity,
            hydro_force: g.spec.hydrodynamic_force.unwrap_or_default(),
            ..crate::coupling::CouplingParams::new(
                self.units,
                self.derived.first_node_m,
                g.spec.hydrodynamic_radius_ratio,
                self.derived.nx,
                self.derived.ny,
            )
        })
    }

    /// The left side's gauge pressure, Pa (0 unless it is a pressure side): the inlet the
    /// paper's engine drives.
    pub fn inlet_pressure_pa(&self) -> f64 {
        match &self.scenario.boundaries.left {
            super::config::SideSpec::Pressure { pressure_pa } => *pressure_pa,
            _ => 0.0,
        }
    }
    pub fn precision(&self) -> Precision {
        self.scenario.numerics.precision
    }
}

/// The fluid's constants, checked (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidConstants {
    /// ρ₀, kg/m³.
    pub density_kg_m3: f64,
    /// ν, m²/s.
    pub kinematic_viscosity_m2_s: f64,
}

/// The limits a run stops at, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunLimits {
    /// The measured Mach number at which a run stops (`numerics.stop_mach`).
    pub stop_mach: f64,
    /// The largest displacement of a coupled grain in one fluid step, in lattice spacings
    /// (`grains.max_step_displacement_h`).
    pub max_step_displacement_h: f64,
    /// Whether the grains are held in place while the open sides are ramped
    /// (`grains.hold_during_ramp`).
    pub hold_grains_during_ramp: bool,
}

/// Checks a scenario and derives its lattice set-up. `base_dir` resolves relative paths
/// (the obstacle CSV file); `threads_override` is the command line's `--threads`. The
/// checks run in this order, so the first error reported is the first bad key in it:
/// fluid, resolution, sides, time step, side conditions, Mach estimate, obstacles, run
/// length and outputs, grains, run limits, erosion, ramp.
pub fn resolve(
    scenario: &Scenario,
    base_dir: &Path,
    threads_override: Option<usize>,
) -> Result<Resolved, ScenarioError> {
    let mut sc = scenario.clone();
    check_name(&sc.name)?;
    let length = positive("domain.length_m", sc.domain.length_m)?;
    let height = positive("domain.height_m", sc.domain.height_m)?;
    let fluid = fluid_constants(&sc)?;
    let (rho0, nu) = (fluid.density_kg_m3, fluid.kinematic_viscosity_m2_s);
    let h = lattice_spacing(&sc.resolution)?;
    let b = sc.boundaries.clone();
    sides::check_structure(&b)?;
    let lattice = sides::node_layout(&b, h, length, height)?;
    let (nx, ny, eff) = (lattice.nx, lattice.ny, lattice.eff);
    check_memory(&sc, nx, ny)?;

    let n = sc.numerics.clone();
    let time = time_step(&n, h, nu)?;
    if n.tau.is_none() && n.time_step_s.is_none() {
        sc.numerics.tau = Some(time.tau);
    }
    let (tau, dt, collision) = (time.tau, time.dt, time.collision);
    let units = Units { h, dt, rho0 };
    let threads = crate::threads::effective_threads(threads_override.unwrap_or(n.threads));

    let (sides, mut u_candidates) = sides::side_conditions(&b, &lattice, &units)?;
    u_candidates.extend(sides::forcing_velocity_scales(&sc, eff, rho0, nu));
    let (p_ini, u_ini) = initial_state(&sc.initial)?;
    if u_ini[0] != 0.0 || u_ini[1] != 0.0 {
        u_candidates.push((u_ini[0].hypot(u_ini[1]), "initial velocity".into()));
    }
    let flow = flow_estimate(u_candidates, &units, time.max_mach)?;
    let re_len = sc.resolution.reference_length_m.unwrap_or(height);
    let reynolds = flow.u_max * re_len / nu;

    let obstacles = resolve_obstacles(&sc.obstacles, &b, &lattice, base_dir)?;
    // The filled scenario lists every disk inline, so it re-runs from any folder.
    sc.obstacles = Obstacles {
        disks: obstacles.disks.clone(),
        csv: None,
    };

    let schedule = output_schedule(&sc, dt)?;
    let dem_walls = sides::dem_walls(&b, eff);
    let grains = (sc.grains.as_ref())
        .map(|g| {
            super::grains::resolve_grains(g, eff, h, dt, dem_walls, &obstacles.disks, base_dir)
        })
        .transpose()?;
    check_engine_model(&sc)?;
    absolute_grain_files(&mut sc, base_dir);
    let limits = run_limits(&n, grains.as_ref())?;
    let outlet = spec_of(&b, Side::Right);
    let erosion = (sc.erosion.as_ref())
        .map(|e| resolve_erosion(e, grains.as_ref(), eff, h, outlet))
        .transpose()?;
    let (ramp_steps, energy_every_steps, lattice_energy_every_steps) =
        ramp_and_energy_steps(&sc, dt)?;
    check_probes(&sc, eff)?;
    let memory_bytes = memory_estimate(
        n.precision,
        nx,
        ny,
        grains.as_ref().map_or(0, |g| g.derived.grains),
    );
    let (_, wm) = collision.omegas();
    let derived = Derived {
        lattice_spacing_m: h,
        time_step_s: dt,
        tau,
        tau_minus: 1.0 / wm,
        lattice_viscosity: collision.lattice_viscosity(),
        nx,
        ny,
        fluid_nodes: obstacles.fluid_nodes,
        first_node_m: lattice.first,
        effective_size_m: eff,
        sound_speed_m_s: units.sound_speed(),
        steps: schedule.steps,
        duration_s: schedule.steps as f64 * dt,
        max_velocity_estimate_m_s: flow.u_max,
        max_velocity_source: flow.source,
        max_mach_estimate: flow.mach,
        reynolds_estimate: reynolds,
        reynolds_length_m: re_len,
        obstacles: obstacles.disks.len(),
        memory_bytes,
        threads,
        time_series_every_steps: schedule.time_series,
        vtk_every_steps: schedule.vtk,
        png_every_steps: schedule.png,
        checkpoint_every_steps: schedule.checkpoint,
        grains_every_steps: schedule.grains,
        ramp_steps,
        energy_every_steps,
        lattice_energy_every_steps,
        grains: grains.as_ref().map(|g| g.derived.clone()),
    };
    let bf = sc.fluid.body_force_n_m3;
    Ok(Resolved {
        scenario: sc,
        units,
        derived,
        fluid,
        limits,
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
        disks: obstacles.disks,
        solid: obstacles.solid,
        grains,
        erosion,
    })
}

/// The filled scenario names its grain files by absolute paths, so that it re-runs (and a
/// run resumes) from any folder, as it lists the disks inline.
fn absolute_grain_files(sc: &mut Scenario, base_dir: &Path) {
    if let Some(g) = sc.grains.as_mut() {
        let absolute = |f: &mut String| {
            let p = base_dir.join(&*f);
            *f = std::fs::canonicalize(&p).unwrap_or(p).display().to_string();
        };
        g.assembly.csv.as_mut().map(absolute);
        g.bonds_csv.as_mut().map(absolute);
    }
}

/// Every `[[output.probe]]` lies in the domain (`eff`, m).
fn check_probes(sc: &Scenario, eff: [f64; 2]) -> Result<(), ScenarioError> {
    for (k, p) in sc.output.probes.iter().enumerate() {
        for (axis, v, size) in [("x_m", p.x_m, eff[0]), ("y_m", p.y_m, eff[1])] {
            if !(v.is_finite() && (0.0..=size).contains(&v)) {
                return Err(invalid(
                    format!("output.probe[{k}].{axis}"),
                    v,
                    format!("must lie in the domain, [0, {size:.6e}] m"),
                ));
            }
        }
    }
    Ok(())
}

/// Bytes a run needs (estimate): the populations, per node the solid map and the
/// macroscopic and diagnostic fields, per grain its arrays, pairs and links (~2 kB).
fn memory_estimate(precision: Precision, nx: usize, ny: usize, grains: usize) -> u64 {
    let bytes_per = if precision == Precision::F32 {
        4.0
    } else {
        8.0
    };
    // In f64: absurd sizes must not overflow before they are refused.
    ((nx as f64 + 2.0) * (ny as f64 + 2.0) * 9.0 * bytes_per
        + nx as f64 * ny as f64 * (4.0 + 8.0 * 8.0)
        + grains as f64 * 2048.0)
        .min(u64::MAX as f64) as u64
}

/// Refuses a lattice whose memory (estimate) exceeds the memory available, before any of
/// it (the solid map first) is allocated: no `--force` can make it fit.
fn check_memory(sc: &Scenario, nx: usize, ny: usize) -> Result<(), ScenarioError> {
    let Some(available) = super::feasibility::available_memory_bytes() else {
        return Ok(());
    };
    let need = memory_estimate(sc.numerics.precision, nx, ny, 0);
    if need <= available {
        return Ok(());
    }
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    let (key, value) = match (sc.resolution.h_m, sc.resolution.cells_per_length) {
        (Some(h), _) => ("resolution.h_m", h),
        (None, Some(c)) => ("resolution.cells_per_length", c),
        (None, None) => ("resolution", f64::NAN),
    };
    Err(invalid(
        key,
        value,
        format!(
            "gives {nx} × {ny} lattice nodes, which need ≈ {:.1} GiB of memory (estimate), more \
             than the {:.1} GiB available: coarsen the lattice, shrink the domain, or use \
             `numerics.precision = \"f32\"`",
            gib(need),
            gib(available)
        ),
    ))
}

/// The range of fluid densities accepted, kg/m³: from light gases to mercury (ρ₀ far
/// outside it only loses precision in the energy budget: ρ₀ = 1e300 gave a balance error
/// of 137).
pub const FLUID_DENSITY_RANGE_KG_M3: [f64; 2] = [0.01, 25_000.0];

/// A scenario's name is printed, written into files and plots: no control characters.
fn check_name(name: &str) -> Result<(), ScenarioError> {
    if name.chars().any(char::is_control) {
        return Err(invalid(
            "name",
            format!("{name:?}"),
            "must not contain control characters (newlines, tabs, escapes)",
        ));
    }
    Ok(())
}

/// ρ₀ and ν, and a finite body force.
fn fluid_constants(sc: &Scenario) -> Result<FluidConstants, ScenarioError> {
    let density_kg_m3 = positive("fluid.density_kg_m3", sc.fluid.density_kg_m3)?;
    let [lo, hi] = FLUID_DENSITY_RANGE_KG_M3;
    if !(lo..=hi).contains(&density_kg_m3) {
        return Err(invalid(
            "fluid.density_kg_m3",
            density_kg_m3,
            format!("must lie in [{lo}, {hi}] kg/m³ (water: 1000)"),
        ));
    }
    let kinematic_viscosity_m2_s = positive(
        "fluid.kinematic_viscosity_m2_s",
        sc.fluid.kinematic_viscosity_m2_s,
    )?;
    for (k, v) in sc.fluid.body_force_n_m3.iter().enumerate() {
        finite(&format!("fluid.body_force_n_m3[{k}]"), *v)?;
    }
    Ok(FluidConstants {
        density_kg_m3,
        kinematic_viscosity_m2_s,
    })
}

/// The lattice spacing h, m: `h_m`, or `reference_length_m / cells_per_length`.
fn lattice_spacing(r: &Resolution) -> Result<f64, ScenarioError> {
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
    Ok(h)
}

/// The time step and the collision.
struct TimeStep {
    tau: f64,
    dt: f64,
    collision: Collision,
    max_mach: f64,
}

/// τ (given, from Δt, or the default), Δt = c_s²(τ − ½)h²/ν, the collision operator, and
/// the Mach limit of the estimate.
fn time_step(n: &Numerics, h: f64, nu: f64) -> Result<TimeStep, ScenarioError> {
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
    let dt = Units::dt_from_tau(h, nu, tau);
    // TRT: τ⁻ = ½ + Λ/(τ⁺ − ½). Λ > 0 keeps τ⁻ > ½; Λ ≤ 1 keeps it finite and the odd
    // moments relaxed (Λ → ∞ is ω⁻ → 0: the ghost modes undamped). The usual values lie in
    // [1/12, 1/2] (Ginzburg, Verhaeghe & d'Humières 2008); 1/4 is the most stable.
    let magic = n.magic_parameter;
    if !(magic.is_finite() && magic > 0.0 && magic <= MAX_MAGIC) {
        return Err(invalid(
            "numerics.magic_parameter",
            magic,
            format!(
                "must lie in (0, {MAX_MAGIC}]: TRT's τ⁻ = ½ + Λ/(τ⁺ − ½) must stay > ½ and finite \
                 (usual values 1/12 to 1/2; 3/16 puts halfway walls exactly, 1/4 is the most stable)"
            ),
        ));
    }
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
    Ok(TimeStep {
        tau,
        dt,
        collision,
        max_mach,
    })
}

/// The initial gauge pressure (Pa) and velocity (m/s), finite.
fn initial_state(ini: &Initial) -> Result<(f64, [f64; 2]), ScenarioError> {
    let p_ini = finite("initial.pressure_pa", ini.pressure_pa)?;
    let u_ini = [
        finite("initial.velocity_m_s[0]", ini.velocity_m_s[0])?,
        finite("initial.velocity_m_s[1]", ini.velocity_m_s[1])?,
    ];
    Ok((p_ini, u_ini))
}

/// The largest velocity scale of the flow, where it comes from, and its Mach number.
struct FlowEstimate {
    u_max: f64,
    source: String,
    mach: f64,
}

/// The largest of the velocity scales, checked against the Mach limit `max_mach`.
fn flow_estimate(
    candidates: Vec<sides::VelocityScale>,
    units: &Units,
    max_mach: f64,
) -> Result<FlowEstimate, ScenarioError> {
    let (u_max, u_source) =
        candidates
            .into_iter()
            .fold((0.0, "fluid at rest".to_string()), |acc, c| {
                if c.0 > acc.0 {
                    c
                } else {
                    acc
                }
            });
    let mach = mach(units.velocity_to_lattice(u_max));
    if mach > max_mach {
        return Err(invalid("numerics.max_mach", max_mach, format!(
            "the estimated maximum Mach number is {mach:.3} (u ≈ {u_max:.3e} m/s from {u_source}, c_s = {:.3e} m/s): lower τ or Δt (`numerics.tau`, `numerics.time_step_s`), refine the resolution, or raise `numerics.max_mach` if you accept the compressibility error", units.sound_speed())));
    }
    Ok(FlowEstimate {
        u_max,
        source: u_source,
        mach,
    })
}

/// Checks `[erosion]` against the assembly (`g`, which it needs) and the domain.
fn resolve_erosion(
    e: &crate::scenario::config::ErosionSpec,
    g: Option<&super::grains::ResolvedGrains>,
    eff: [f64; 2],
    h: f64,
    right: &SideSpec,
) -> Result<ResolvedErosion, ScenarioError> {
    let g = g.ok_or_else(|| {
        invalid(
            "erosion",
            "(section present)",
            "needs a [grains] section: erosion is measured on grains",
        )
    })?;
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
                "must lie downstream of the assembly (x > {x1:.4e} m) and more than a grain \
                 radius plus 2 h upstream of the outlet (x < {:.4e} m), so that no grain covers \
                 pressure-boundary nodes",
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
