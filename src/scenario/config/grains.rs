//! The `[grains]` table: the coupling, the contact law and the assembly.

use super::*;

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
    /// With `bond_at_start`: bond the assembly before its band is removed, remove
    /// (repeatedly) the grains held by fewer than `min_bonds` bonds, then the band's grains.
    /// 0 (the default): no such pruning, the band removed before bonding. Not the paper's
    /// (it does not say how its skeleton was prepared).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub min_bonds: u32,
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
    /// Diagnostic (a frozen flow field): from this time on, s, each grain keeps the means
    /// over the 0.1 s before of the force and torque the fluid gives it at rest and of its
    /// linear damping β (it feels F − β v moving through the frozen field), and the fluid
    /// no longer answers the grains' motion. None: off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeze_hydrodynamic_forces_s: Option<f64>,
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
    /// Rolling strength of bonds as a rolling cohesion, η_c (with `bond_rolling_ratio` > 0):
    /// a bond's moment is capped at η_c C_n d_ij/2, beyond which the grains roll plastically
    /// and the bond holds. erosim's choice, neither the paper's law nor YADE's. Unset: no cap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_rolling_strength_ratio: Option<f64>,
    /// YADE's `etaRoll` (with `bond_rolling_ratio` > 0): a bond's moment is capped at
    /// η min(r_a, r_b) |F_n|. Unset (YADE's −1): no cap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_rolling_eta: Option<f64>,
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
            bond_rolling_strength_ratio: None,
            bond_rolling_eta: None,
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

fn is_zero(v: &u32) -> bool {
    *v == 0
}
