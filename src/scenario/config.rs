//! The scenario file as written by the user: TOML, SI units, every key documented with its
//! unit (see docs/scenario.md for defaults and allowed ranges). Unknown keys are errors.
//! This is the raw input; [`super::resolve`] checks it and derives the lattice set-up.

use serde::{Deserialize, Deserializer, Serialize};

mod grains;
pub use grains::*;

fn default_name() -> String {
    "scenario".into()
}

/// An (x, y) pair: exactly two numbers (serde's fixed arrays would drop a third silently).
fn xy<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 2]>::try_from(v.as_slice())
        .map_err(|_| serde::de::Error::invalid_length(v.len(), &"two numbers [x, y]"))
}

/// An optional pair, as [`xy`].
fn opt_xy<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    match Option::<Vec<f64>>::deserialize(d)? {
        None => Ok(None),
        Some(v) => <[f64; 2]>::try_from(v.as_slice()).map(Some).map_err(|_| {
            serde::de::Error::invalid_length(v.len(), &"two numbers [x_start, x_end]")
        }),
    }
}

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text naming the run (used in titles).
    #[serde(default = "default_name")]
    pub name: String,
    pub domain: Domain,
    pub resolution: Resolution,
    #[serde(default)]
    pub fluid: Fluid,
    #[serde(default)]
    pub numerics: Numerics,
    pub boundaries: Boundaries,
    #[serde(default)]
    pub initial: Initial,
    #[serde(default)]
    pub obstacles: Obstacles,
    pub run: Run,
    #[serde(default)]
    pub output: Output,
    /// Grains (discrete elements); absent: no grains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grains: Option<GrainsSpec>,
    /// Erosion diagnostics (removal plane, eroded mass, shear stress in the hole); needs
    /// `[grains]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub erosion: Option<ErosionSpec>,
}

/// The hole erosion test's measurements (docs/science.md §3–4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErosionSpec {
    /// x of the removal plane, m: a grain whose centre passes it is removed and its mass
    /// added to the eroded mass M_e. Must lie downstream of the assembly and upstream of
    /// the outlet by more than a grain radius, so no grain covers pressure-boundary nodes.
    pub removal_plane_x_m: f64,
    /// x range of the hole, m, over which the velocity profile is averaged for τ_s
    /// (default: the assembly's x range).
    #[serde(
        default,
        deserialize_with = "opt_xy",
        skip_serializing_if = "Option::is_none"
    )]
    pub hole_x_m: Option<[f64; 2]>,
    /// Sliding window of the erosion rate ṁ, s.
    #[serde(default = "ErosionSpec::default_window")]
    pub rate_window_s: f64,
    /// Write the hole-averaged velocity profiles v_x(y) at every time-series sample
    /// (`profiles.csv`).
    #[serde(default = "ErosionSpec::default_profiles")]
    pub save_profiles: bool,
}

impl ErosionSpec {
    fn default_window() -> f64 {
        1.0
    }
    fn default_profiles() -> bool {
        true
    }
}

/// The rectangular fluid domain [0, length] × [0, height]; x is the channel axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Extent along x, m.
    pub length_m: f64,
    /// Extent along y, m.
    pub height_m: f64,
}

/// Lattice spacing: `h_m`, or `cells_per_length` cells across `reference_length_m`.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Lattice spacing h, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub h_m: Option<f64>,
    /// Number of lattice cells across the reference length (e.g. 17 per grain diameter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cells_per_length: Option<f64>,
    /// Reference length, m: sets h with `cells_per_length`, and the Reynolds number.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_length_m: Option<f64>,
}

/// The fluid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Reference density ρ₀, kg/m³.
    #[serde(default = "Fluid::default_density")]
    pub density_kg_m3: f64,
    /// Kinematic viscosity ν, m²/s.
    #[serde(default = "Fluid::default_viscosity")]
    pub kinematic_viscosity_m2_s: f64,
    /// Uniform body force per unit volume (x, y), N/m³.
    #[serde(default, deserialize_with = "xy")]
    pub body_force_n_m3: [f64; 2],
}

impl Fluid {
    fn default_density() -> f64 {
        1000.0
    }
    fn default_viscosity() -> f64 {
        1e-6
    }
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density_kg_m3: Self::default_density(),
            kinematic_viscosity_m2_s: Self::default_viscosity(),
            body_force_n_m3: [0.0; 2],
        }
    }
}

/// Collision operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionKind {
    Bgk,
    Trt,
}

/// Storage precision of the populations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    F64,
    F32,
}

/// Numerical set-up (lattice-level choices).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// `bgk` or `trt`.
    #[serde(default = "Numerics::default_collision")]
    pub collision: CollisionKind,
    /// TRT magic parameter Λ = (τ⁺ − ½)(τ⁻ − ½), dimensionless.
    #[serde(default = "Numerics::default_magic")]
    pub magic_parameter: f64,
    /// Relaxation time τ (dimensionless). Give `tau` or `time_step_s`, not both; neither: 0.8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    /// Lattice time step Δt, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_step_s: Option<f64>,
    /// `f64` or `f32` storage.
    #[serde(default = "Numerics::default_precision")]
    pub precision: Precision,
    /// Largest accepted estimate of the Mach number.
    #[serde(default = "Numerics::default_max_mach")]
    pub max_mach: f64,
    /// A run stops when the measured Mach number (at a time-series sample) exceeds this.
    #[serde(default = "Numerics::default_stop_mach")]
    pub stop_mach: f64,
    /// Worker threads; 0 = all cores.
    #[serde(default)]
    pub threads: usize,
    /// Where the links place the surfaces of disks and grains: `halfway` (Ladd; the
    /// paper's engine) or `bouzidi` (linear interpolation at the true distance).
    #[serde(default)]
    pub boundary: crate::lbm::boundary::BoundaryScheme,
}

impl Numerics {
    fn default_collision() -> CollisionKind {
        CollisionKind::Trt
    }
    fn default_magic() -> f64 {
        3.0 / 16.0
    }
    fn default_stop_mach() -> f64 {
        0.3
    }
    fn default_precision() -> Precision {
        Precision::F64
    }
    fn default_max_mach() -> f64 {
        0.1
    }
    /// τ used when neither `tau` nor `time_step_s` is given.
    pub const DEFAULT_TAU: f64 = 0.8;
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            collision: Self::default_collision(),
            magic_parameter: Self::default_magic(),
            tau: None,
            time_step_s: None,
            precision: Self::default_precision(),
            max_mach: Self::default_max_mach(),
            stop_mach: Self::default_stop_mach(),
            threads: 0,
            boundary: Default::default(),
        }
    }
}

/// Inflow velocity profile across an open side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    #[default]
    Uniform,
    /// Plane Poiseuille parabola between the two adjacent walls.
    Parabolic,
}

/// What one side of the domain is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SideSpec {
    /// No-slip wall, optionally sliding along itself at `velocity_m_s` (x, y), m/s.
    Wall {
        #[serde(default, deserialize_with = "xy")]
        velocity_m_s: [f64; 2],
    },
    /// Periodic with the opposite side.
    Periodic,
    /// Imposed gauge pressure, Pa.
    Pressure { pressure_pa: f64 },
    /// Imposed inflow velocity normal to the side (positive into the domain), m/s: give
    /// `mean_m_s` or `max_m_s` (equal for a uniform profile).
    Velocity {
        #[serde(default)]
        profile: Profile,
        #[serde(skip_serializing_if = "Option::is_none")]
        mean_m_s: Option<f64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        max_m_s: Option<f64>,
    },
}

/// The four sides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Boundaries {
    pub left: SideSpec,
    pub right: SideSpec,
    pub bottom: SideSpec,
    pub top: SideSpec,
    /// Pressure and velocity sides reach their values linearly over this time, s, starting
    /// from the initial state; 0 applies them as a step (the paper's water hammer).
    #[serde(default)]
    pub ramp_s: f64,
}

impl Boundaries {
    /// Left-minus-right pressure drop, Pa, when both are pressure sides.
    pub fn pressure_drop_pa(&self) -> Option<f64> {
        match (&self.left, &self.right) {
            (SideSpec::Pressure { pressure_pa: a }, SideSpec::Pressure { pressure_pa: b }) => {
                Some(a - b)
            }
            _ => None,
        }
    }
}

/// Initial state of the fluid (uniform).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Gauge pressure, Pa.
    #[serde(default)]
    pub pressure_pa: f64,
    /// Velocity (x, y), m/s.
    #[serde(default, deserialize_with = "xy")]
    pub velocity_m_s: [f64; 2],
}

/// A fixed disk (a cylinder of 1 m depth) in the flow.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disk {
    /// Centre x, m.
    pub x_m: f64,
    /// Centre y, m.
    pub y_m: f64,
    /// Radius, m.
    pub radius_m: f64,
}

/// Fixed obstacles: disks listed inline and/or read from a CSV file with header
/// `x_m,y_m,radius_m` (path relative to the scenario file).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacles {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub disks: Vec<Disk>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
}

/// Run length: `duration_s` (physical time, s) or `steps` (lattice steps).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
}

/// How often one kind of output is written: `every_s` (s) or `every_steps`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Every {
    /// Write this output at all.
    #[serde(default = "yes")]
    pub enabled: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub every_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub every_steps: Option<u64>,
}

fn yes() -> bool {
    true
}

impl Every {
    /// Off unless asked for.
    fn off() -> Self {
        Every {
            enabled: false,
            ..Every::default()
        }
    }
}

impl Default for Every {
    fn default() -> Self {
        Every {
            enabled: yes(),
            every_s: None,
            every_steps: None,
        }
    }
}

/// Outputs. Without an interval the time series gets 200 rows over the run and the fields
/// and pictures are written at the end only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    #[serde(default)]
    pub time_series: Every,
    /// VTK image data of the fields.
    #[serde(default)]
    pub vtk: Every,
    /// Pictures of the velocity magnitude and of the dissipation density (`speed_*`,
    /// `dissipation_*`, in `figure_format`).
    #[serde(default)]
    pub png: Every,
    /// The file format of every figure the run writes (the field pictures, `energy`,
    /// `erosion`; a campaign's analysis plots follow its base scenario): `"png"` or
    /// `"svg"` (vector lines and text, for papers).
    #[serde(default)]
    pub figure_format: crate::io::figure::FigureFormat,
    /// Checkpoints (`checkpoint.bin`, for `erosim resume`); without an interval, every
    /// 10 % of the run. Ctrl-C (SIGINT) or SIGTERM also writes one before stopping.
    #[serde(default)]
    pub checkpoint: Every,
    /// Keep `checkpoint.bin` once the run has finished (false: delete it then; a finished
    /// run needs it only to be rewound by hand).
    #[serde(default = "yes")]
    pub keep_checkpoint: bool,
    /// `grains.csv`: every grain's id, position, velocity, rotation, hydrodynamic and
    /// total force and torque, one row per grain per sample. Off by default; on without an
    /// interval it samples with the time series.
    #[serde(default = "Every::off")]
    pub grains: Every,
    /// Steps between evaluations of the volume terms of the energy budget (P_V, P_V^FB,
    /// the fluid's kinetic energy, the body-force power), integrated in time by the
    /// trapezoid rule; ≥ 1. The surface terms (P_F, I_G, moving walls) are evaluated every
    /// step when the run steps one by one (grains, ramps). See docs/outputs.md.
    #[serde(default = "Output::default_energy_every_steps")]
    pub energy_every_steps: u64,
    /// Steps between measurements of the lattice's own energy balance (the two steps
    /// before each multiple are measured, `lattice_*` columns, docs/outputs.md); ≥ 2.
    #[serde(default = "Output::default_lattice_energy_every_steps")]
    pub lattice_energy_every_steps: u64,
    /// Points (`[[output.probe]]`) at which the gauge pressure and the velocity,
    /// interpolated bilinearly between the fluid nodes around them, are written to the
    /// time series (`probe<k>_pressure_pa`, `probe<k>_ux_m_s`, `probe<k>_uy_m_s`).
    #[serde(default, rename = "probe", skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<Probe>,
}

/// A point of the domain at which the time series samples the fluid, m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    pub x_m: f64,
    pub y_m: f64,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            time_series: Every::default(),
            vtk: Every::default(),
            png: Every::default(),
            figure_format: Default::default(),
            checkpoint: Every::default(),
            keep_checkpoint: true,
            grains: Every::off(),
            energy_every_steps: Output::default_energy_every_steps(),
            lattice_energy_every_steps: Output::default_lattice_energy_every_steps(),
            probes: Vec::new(),
        }
    }
}

impl Output {
    fn default_energy_every_steps() -> u64 {
        50
    }
    /// A measured pair costs about ten steps of a fluid-only run: ~2 % of such a run at
    /// 500 (docs/history.md, "What carries the residual").
    fn default_lattice_energy_every_steps() -> u64 {
        500
    }
}
