//! The scenario file as written by the user: TOML, SI units, every key documented with its
//! unit (see docs/scenario.md for defaults and allowed ranges). Unknown keys are errors.
//! This is the raw input; [`super::resolve`] checks it and derives the lattice set-up.

use serde::{Deserialize, Deserializer, Serialize};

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
            probes: Vec::new(),
        }
    }
}

impl Output {
    fn default_energy_every_steps() -> u64 {
        50
    }
}

/// Which grain–fluid coupling a run uses (`grains.coupling_model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingModel {
    /// erosim's own model (`coupling::Coupling` on `lbm::Solver`).
    #[default]
    Erosim,
    /// The paper's engine, YADE `HydrodynamicsLawLBM`, rule for rule
    /// (`coupling::yade_lbm` on `lbm::shell`): only a one-node shell of each disc (radius
    /// r_h) is solid, its interior is fluid (no refill); Ladd's term with ρ of the shell
    /// node; the momentum exchange from the full populations; the moving term off at fluid
    /// nodes with ≥ 5 solid neighbours; the two-step mean force re-applied at every DEM
    /// step; the LB clock one step behind the DEM's; Zou–He inlet and outlet columns.
    YadeLbm,
}

impl CouplingModel {
    pub fn is_erosim(&self) -> bool {
        *self == CouplingModel::Erosim
    }
}

/// The grains: material, contact law, integration, and the assembly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrainsSpec {
    /// Particle density ρ_p, kg/m³ (paper: 2600).
    #[serde(default = "GrainsSpec::default_density")]
    pub density_kg_m3: f64,
    #[serde(default)]
    pub contact: ContactSpec,
    /// DEM time step as a fraction of the critical step √(m_min/k_n).
    #[serde(default = "GrainsSpec::default_dt_fraction")]
    pub dt_fraction: f64,
    /// Gravity (x, y), m/s².
    #[serde(default, deserialize_with = "xy")]
    pub gravity_m_s2: [f64; 2],
    /// Cundall local damping coefficient α, in [0, 1); 0 = off.
    #[serde(default)]
    pub local_damping: f64,
    /// Normal restitution coefficient of the contact dashpots, in (0, 1]; 1 = no dashpots.
    #[serde(default = "GrainsSpec::default_restitution")]
    pub restitution: f64,
    /// Bond every grain–grain and grain–wall pair closer than `bond_gap_over_d` mean
    /// diameters at the start (stress-free bonds with the cohesion of `contact`).
    #[serde(default)]
    pub bond_at_start: bool,
    /// With `bond_at_start`, remove the grains the bonds do not tie to the domain walls
    /// (rattlers and loose clusters left in the pores of the generated packing: not part of
    /// the cohesive skeleton, they would drift off at once). Without walls, only grains
    /// with no bond at all are removed.
    #[serde(default = "GrainsSpec::default_remove_rattlers")]
    pub remove_rattlers: bool,
    /// Bonding gap tolerance, in mean diameters.
    #[serde(default = "GrainsSpec::default_bond_gap")]
    pub bond_gap_over_d: f64,
    /// Couple the grains with the fluid (resolved moving boundaries); false: both advance
    /// side by side without interacting.
    #[serde(default = "GrainsSpec::default_coupled")]
    pub coupled: bool,
    /// Hydrodynamic radius as a fraction of the grain radius, in (0, 1] (YADE's RadFactor).
    #[serde(default = "GrainsSpec::default_radius_ratio")]
    pub hydrodynamic_radius_ratio: f64,
    /// Hold the grains still while the open sides are ramped (`boundaries.ramp_s`).
    #[serde(default)]
    pub hold_during_ramp: bool,
    /// Which grain motion the fluid sees: `odd_even_filtered` (default) or `step_mean`
    /// (see `coupling::FluidVelocity` and docs/validation.md, "Coupled runs: stability").
    #[serde(default)]
    pub fluid_velocity: crate::coupling::FluidVelocity,
    /// Low-pass filter of the grain motion the fluid sees, α in (0, 1]: V_f ← V_f +
    /// α (V̄ − V_f) each fluid step; 1 = off. See docs/validation.md.
    #[serde(default = "GrainsSpec::default_velocity_filter")]
    pub fluid_velocity_filter: f64,
    /// Which hydrodynamic force the grains receive: `step` or `two_step_mean` (the paper's
    /// engine; see `coupling::HydroForce`). Unset: `step` with erosim's coupling,
    /// `two_step_mean` with `coupling_model = "yade_lbm"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydrodynamic_force: Option<crate::coupling::HydroForce>,
    /// Which grain–fluid coupling runs: `erosim` (default: solid grain interiors, refill,
    /// the boundary scheme of `numerics.boundary`) or `yade_lbm`, the paper's engine rule
    /// for rule (YADE `HydrodynamicsLawLBM`, `coupling::yade_lbm`; docs/reproduction.md,
    /// "erosim against the paper's engine").
    #[serde(default, skip_serializing_if = "CouplingModel::is_erosim")]
    pub coupling_model: CouplingModel,
    /// With `coupling_model = "yade_lbm"`: the engine's rules to switch off, one at a time
    /// or together (ablations): `shell_density`, `crowded_switch_off`, `absolute_pressure`,
    /// `two_step_mean` (as `erosim yade … --without`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub engine_rules_off: Vec<crate::lbm::shell::EngineRule>,
    /// How the momentum the links exchange with moving grains is counted: `ladd` (the
    /// paper's engine) or `galilean_invariant` (Wen et al. 2014).
    #[serde(default)]
    pub momentum_exchange: crate::lbm::boundary::MomentumExchange,
    /// Stop the run when a grain moves more than this many lattice spacings in one fluid
    /// step (the moving boundary would skip nodes), in (0, 1].
    #[serde(default = "GrainsSpec::default_max_step")]
    pub max_step_displacement_h: f64,
    /// With `bond_at_start` and an assembly file: the pairs to bond instead of those
    /// closer than `bond_gap_over_d` (CSV `id1,id2,cohesion_n`: ids of the assembly file,
    /// −1 the bottom wall, −2 the top wall; the bond's strength C in N per metre of depth,
    /// tensile and shear alike), as the YADE harness exports them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bonds_csv: Option<String>,
    /// With `bond_at_start`: before bonding, shrink each grain by what it needs for no
    /// overlap to remain (half its largest overlap with another grain, all of its overlap
    /// with a wall or a fixed disk), as the YADE harness prepares its assemblies. A bond
    /// hides the overlap it was made at; when it breaks, the contact made again carries
    /// k_n·δ₀ (≫ C for the generator's ~10⁻⁴ d): see docs/reproduction.md.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub remove_overlaps_before_bonding: bool,
    pub assembly: AssemblySpec,
}

impl GrainsSpec {
    fn default_density() -> f64 {
        2600.0
    }
    fn default_dt_fraction() -> f64 {
        crate::dem::DEFAULT_DT_FRACTION
    }
    fn default_restitution() -> f64 {
        1.0
    }
    fn default_bond_gap() -> f64 {
        1e-3
    }
    fn default_coupled() -> bool {
        true
    }
    fn default_max_step() -> f64 {
        0.5
    }
    fn default_remove_rattlers() -> bool {
        true
    }
    fn default_velocity_filter() -> f64 {
        1.0
    }
    fn default_radius_ratio() -> f64 {
        1.0
    }
}

/// The contact law in the paper's size-normalised form (per metre of depth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// k_n / d, N/m² (paper: 150e6).
    #[serde(default = "ContactSpec::default_kn")]
    pub kn_over_d_n_m2: f64,
    /// k_s / k_n (paper: 0.4).
    #[serde(default = "ContactSpec::default_ks")]
    pub ks_over_kn: f64,
    /// Contact friction angle φ_c, degrees, in [0, 90) (paper: 20).
    #[serde(default = "ContactSpec::default_phi")]
    pub friction_angle_deg: f64,
    /// Tensile cohesion C_n / d, N/m (paper: 0.152 to 12.7).
    #[serde(default)]
    pub cohesion_n_over_d_n_m: f64,
    /// Shear cohesion C_s / d, N/m.
    #[serde(default)]
    pub cohesion_s_over_d_n_m: f64,
    /// Rolling stiffness of bonds, k_r / (k_s (d_ij/2)²); 0 (the paper's law): bonded
    /// grains roll freely about each other.
    #[serde(default)]
    pub bond_rolling_ratio: f64,
    /// Tensile and shear cohesion of grain–wall bonds, C/d, N/m; unset: the grain–grain
    /// values (the paper does not tell them apart). Set to study the grains left glued to
    /// the walls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_cohesion_n_over_d_n_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_cohesion_s_over_d_n_m: Option<f64>,
}

impl ContactSpec {
    fn default_kn() -> f64 {
        150e6
    }
    fn default_ks() -> f64 {
        0.4
    }
    fn default_phi() -> f64 {
        20.0
    }
}

impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            kn_over_d_n_m2: Self::default_kn(),
            ks_over_kn: Self::default_ks(),
            friction_angle_deg: Self::default_phi(),
            cohesion_n_over_d_n_m: 0.0,
            cohesion_s_over_d_n_m: 0.0,
            bond_rolling_ratio: 0.0,
            wall_cohesion_n_over_d_n_m: None,
            wall_cohesion_s_over_d_n_m: None,
        }
    }
}

/// Where the assembly sits and where it comes from: generated (`d_mean_m`, `size_ratio`,
/// `seed`) or read from a CSV file (`csv`, columns `id,x_m,y_m,r_m` relative to the
/// region's lower-left corner, as written by `erosim pack`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssemblySpec {
    /// Lower-left corner of the assembly's rectangle, m.
    pub x_m: f64,
    pub y_m: f64,
    /// Size of the rectangle, m.
    pub width_m: f64,
    pub height_m: f64,
    /// Mean diameter of a generated assembly, m (paper: 4.72e-4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_mean_m: Option<f64>,
    /// d_max / d_min of a generated assembly (paper: 1.93).
    #[serde(default = "AssemblySpec::default_ratio")]
    pub size_ratio: f64,
    /// Seed of the generator.
    #[serde(default = "AssemblySpec::default_seed")]
    pub seed: u64,
    /// Assembly file instead of generating one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
    /// Remove the grains whose centres lie in this horizontal band (the initial hole).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub remove_band: Option<Band>,
}

impl AssemblySpec {
    fn default_ratio() -> f64 {
        1.93
    }
    fn default_seed() -> u64 {
        1
    }
}

/// A horizontal band: centre height and width, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    pub y_m: f64,
    pub width_m: f64,
}
