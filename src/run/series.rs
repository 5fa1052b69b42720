//! The time series (`time_series.csv`): every column's name, unit and meaning bound to the
//! function that computes its value, as LAMMPS's thermo binds each keyword to its compute.
//! A row is computed in two steps: the state's measured terms are gathered once
//! ([`FluidSample`], [`GrainSample`], [`ErosionSample`]), then each column reads its value.
//! Quantities in SI units per metre of depth (docs/outputs.md).
//!
//! Integrals over the fluid weight each node by its area h², except nodes on a pressure or
//! velocity side, which sit on the boundary and count h²/2. The channel axis is x: "in" is
//! the first column of nodes (x = 0, the left side), "out" the last (the right side).

use crate::dem::ContactCounts;
use crate::diagnostics::breakage::BreakageTracker;
use crate::diagnostics::energy::{self, EnergyTotals, SurfacePowers, VolumeTerms};
use crate::diagnostics::erosion::{self, WallShear};
use crate::lbm::lattice::mach;
use crate::lbm::macroscopic::{ColumnFlux, Fields};
use crate::lbm::Real;
use crate::simulation::Simulation;

/// A time-series column: name (as in the CSV header), unit, meaning, and the function of
/// the sample `S` that gives its value.
pub struct Column<S: 'static> {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    pub value: fn(&S) -> f64,
}

/// What the fluid columns are computed from.
pub struct FluidSample {
    pub time_s: f64,
    pub step: u64,
    /// Flow rates through the first and last node columns, m²/s.
    pub flow_rate_in: f64,
    pub flow_rate_out: f64,
    /// Mean gauge pressures over those columns, Pa.
    pub pressure_in: f64,
    pub pressure_out: f64,
    /// Σ ρ h², kg/m.
    pub fluid_mass: f64,
    pub max_mach: f64,
    /// Hydrodynamic force on each obstacle, N/m, and their sum.
    pub obstacle_forces: Vec<[f64; 2]>,
    pub obstacle_force: [f64; 2],
    pub surface: SurfacePowers,
    pub volume: VolumeTerms,
    /// dE_k/dt between the last two evaluations of the volume terms, W/m.
    pub kinetic_rate: f64,
    pub totals: EnergyTotals,
    /// The lattice energy balance over the steps before the last evaluation of the volume
    /// terms, SI.
    pub lattice: LatticeSample,
}

/// The lattice's own energy balance (`lbm::solver::LatticeEnergy`) in SI units per metre of
/// depth: powers are its changes over the steps measured, per unit time; NaN before any
/// step was measured and with the engine-compatible coupling (whose own lattice is not
/// measured).
#[derive(Clone, Copy, Debug)]
pub struct LatticeSample {
    pub error: f64,
    /// E_q after the last step measured, J/m.
    pub energy: f64,
    /// dE_q/dt, W/m.
    pub rate: f64,
    /// Loss in the collisions, W/m.
    pub collision_loss: f64,
    /// Φ over the same states (P_V there) less that loss: what the collisions give back to
    /// the equilibrium, W/m.
    pub collision_return: f64,
    /// Carried in through the open sides, W/m.
    pub open: f64,
    /// Given to obstacles and grains through their links, W/m.
    pub links: f64,
    /// Given to the fluid by the walls, W/m.
    pub walls: f64,
    /// Change between the steps measured (remap), W/m.
    pub between: f64,
    /// Change by the rounding of the collisions' outputs to the storage precision, W/m.
    pub rounding: f64,
}

impl LatticeSample {
    fn new(l: &crate::lbm::solver::LatticeEnergy, units: &crate::units::Units) -> Self {
        if l.steps == 0 {
            let nan = f64::NAN;
            return LatticeSample {
                error: nan,
                energy: nan,
                rate: nan,
                collision_loss: nan,
                collision_return: nan,
                open: nan,
                links: nan,
                walls: nan,
                between: nan,
                rounding: nan,
            };
        }
        let per_step = |e: f64| units.power_to_si(e / l.steps as f64);
        LatticeSample {
            error: l.error(),
            energy: units.energy_to_si(l.after),
            rate: per_step(l.after - l.before),
            collision_loss: per_step(-l.collision),
            collision_return: per_step(l.collision + l.dissipation),
            open: per_step(l.open + l.periodic),
            links: per_step(-l.obstacles),
            walls: per_step(l.walls),
            between: per_step(l.between),
            rounding: per_step(l.rounding),
        }
    }
}

/// What the grain columns are computed from.
pub struct GrainSample {
    pub grains: usize,
    pub counts: ContactCounts,
    pub broken_bonds: u64,
    pub broken_wall_bonds: u64,
    /// Σ ½ m v² + ½ I ω², J/m.
    pub kinetic_energy: f64,
    /// Sliding dissipation since the start, J/m.
    pub friction_dissipation: f64,
    /// Total hydrodynamic force on the grains, N/m, and I_G, W/m.
    pub hydro_force: [f64; 2],
    pub fluid_to_solid_power: f64,
}

/// What the erosion columns are computed from.
pub struct ErosionSample {
    pub eroded_mass: f64,
    pub initial_mass: f64,
    pub eroded_grains: u64,
    /// ṁ over the rate window, kg/(m·s).
    pub rate: f64,
    /// A = 2 × hole length × 1 m, m².
    pub hole_surface: f64,
    pub shear: WallShear,
    /// Bonds broken so far by region.
    pub breakage: BreakageTracker,
    /// Contacts near the hole and in the bulk now.
    pub near_hole_contacts: ContactCounts,
    pub bulk_contacts: ContactCounts,
}

/// The fixed columns, in order. Per-obstacle force columns `fx_disk{k}_n_m`,
/// `fy_disk{k}_n_m` (N/m) follow at the end of the row, one pair per disk in input order.
#[rustfmt::skip]
pub const FLUID_COLUMNS: &[Column<FluidSample>] = &[
    Column { name: "time_s", unit: "s", meaning: "physical time", value: |s| s.time_s },
    Column { name: "step", unit: "-", meaning: "lattice time steps taken", value: |s| s.step as f64 },
    Column { name: "flow_rate_in_m2_s", unit: "m²/s", meaning: "flow rate Σ u_x h through the first node column (x = 0), per metre of depth", value: |s| s.flow_rate_in },
    Column { name: "flow_rate_out_m2_s", unit: "m²/s", meaning: "flow rate through the last node column", value: |s| s.flow_rate_out },
    Column { name: "pressure_in_pa", unit: "Pa", meaning: "mean gauge pressure over the first node column", value: |s| s.pressure_in },
    Column { name: "pressure_out_pa", unit: "Pa", meaning: "mean gauge pressure over the last node column", value: |s| s.pressure_out },
    Column { name: "fluid_mass_kg_m", unit: "kg/m", meaning: "total fluid mass Σ ρ h², per metre of depth", value: |s| s.fluid_mass },
    Column { name: "max_mach", unit: "-", meaning: "largest |u|/c_s over the fluid nodes", value: |s| s.max_mach },
    Column { name: "viscous_dissipation_w_m", unit: "W/m", meaning: "P_V: the energy the collisions dissipate per unit time over the fluid (= ∫ 2μ S:S dA in the bulk; see lbm::macroscopic::collision_dissipation)", value: |s| s.volume.dissipation },
    Column { name: "flow_power_w_m", unit: "W/m", meaning: "P_F = −∮ p v·n over the open left and right sides (gauge p; Eq 7): power supplied through inlet and outlet", value: |s| s.surface.flow },
    Column { name: "force_x_n_m", unit: "N/m", meaning: "total hydrodynamic force on all obstacles, x", value: |s| s.obstacle_force[0] },
    Column { name: "force_y_n_m", unit: "N/m", meaning: "total hydrodynamic force on all obstacles, y", value: |s| s.obstacle_force[1] },
];

/// Columns of the energy budget (diagnostics::energy), after the fixed columns. Powers at
/// the sample's instant; energies integrated from the start.
#[rustfmt::skip]
pub const ENERGY_COLUMNS: &[Column<FluidSample>] = &[
    Column { name: "pressure_drop_flow_rate_w_m", unit: "W/m", meaning: "ΔP·Q: (mean pressure of the first column − of the last) × the mean of their flow rates; equals P_F for uniform pressures", value: |s| (s.pressure_in - s.pressure_out) * 0.5 * (s.flow_rate_in + s.flow_rate_out) },
    Column { name: "boundary_dissipation_w_m", unit: "W/m", meaning: "P_V^FB: P_V over the fluid boundary nodes only (fluid nodes with a link into a grain, an obstacle or a wall)", value: |s| s.volume.boundary_dissipation },
    Column { name: "strain_dissipation_w_m", unit: "W/m", meaning: "∫ 2μ S:S dA with S from the non-equilibrium populations: the strain-rate estimate of P_V (low next to staircase boundaries)", value: |s| s.volume.strain_dissipation },
    Column { name: "external_power_w_m", unit: "W/m", meaning: "P_ext: power of the body force and of the moving walls on the fluid (0 in the hole erosion test)", value: |s| s.surface.walls + s.volume.body_force },
    Column { name: "kinetic_energy_flux_w_m", unit: "W/m", meaning: "−∮ ½ρ|v|² v·n over the open sides: kinetic energy carried in (not part of P_F)", value: |s| s.surface.kinetic_flux },
    Column { name: "fluid_kinetic_energy_j_m", unit: "J/m", meaning: "E_k = ∫ ½ρ|v|² dA over the fluid", value: |s| s.volume.kinetic },
    Column { name: "kinetic_energy_rate_w_m", unit: "W/m", meaning: "dE_k/dt between the last two evaluations of the volume terms", value: |s| s.kinetic_rate },
    Column { name: "flow_energy_j_m", unit: "J/m", meaning: "E_F = ∫ P_F dt", value: |s| s.totals.flow },
    Column { name: "external_energy_j_m", unit: "J/m", meaning: "E_ext = ∫ P_ext dt", value: |s| s.totals.external },
    Column { name: "fluid_to_solid_energy_j_m", unit: "J/m", meaning: "E_G = ∫ I_G dt (0 without coupled grains)", value: |s| s.totals.grains },
    Column { name: "viscous_energy_j_m", unit: "J/m", meaning: "E_V = ∫ P_V dt", value: |s| s.totals.dissipation },
    Column { name: "boundary_viscous_energy_j_m", unit: "J/m", meaning: "E_V^FB = ∫ P_V^FB dt", value: |s| s.totals.boundary_dissipation },
    Column { name: "kinetic_energy_change_j_m", unit: "J/m", meaning: "ΔE_k = E_k(t) − E_k(0)", value: |s| s.totals.kinetic_change },
    Column { name: "kinetic_flux_energy_j_m", unit: "J/m", meaning: "∫ of kinetic_energy_flux_w_m dt", value: |s| s.totals.kinetic_flux },
    Column { name: "compression_energy_change_j_m", unit: "J/m", meaning: "change of ∫ c_s²(ρ ln(ρ/ρ₀) − ρ + ρ₀) dA, where the pressure work p∇·u of the weakly compressible fluid goes", value: |s| s.totals.compression_change },
    Column { name: "removal_energy_j_m", unit: "J/m", meaning: "E_R: kinetic + compression energy of the fluid left where removed (eroded) grains were", value: |s| s.totals.removal },
    Column { name: "energy_balance_error", unit: "-", meaning: "(E_F + E_ext + E_R − E_G − E_V − ΔE_k)/(E_F + E_ext + E_R); 0 until energy is supplied", value: |s| s.totals.balance_error() },
    Column { name: "complete_energy_balance_error", unit: "-", meaning: "the balance with the kinetic and compression energies carried in through the open sides and stored: (E_F + E_ext + E_R + E_kin,eq + E_c,eq + E_σ,flux − E_G − (E_V − E_X) − ΔE_eq)/(E_F + E_ext + E_R + E_kin,eq + E_c,eq + E_σ,flux), E_kin,eq and E_c,eq the equilibrium's transport (equilibrium_kinetic_flux_energy_j_m, equilibrium_compression_flux_energy_j_m), ΔE_eq the change of the equilibrium's energy (equilibrium_energy_change_j_m), E_σ,flux the viscous stress's work through the open sides (viscous_flux_energy_j_m), E_X what the collisions give back to the equilibrium (collision_return_energy_j_m); 0 until energy is supplied", value: |s| s.totals.complete_balance_error() },
    Column { name: "compression_energy_flux_w_m", unit: "W/m", meaning: "−∮ e_c v·n over the open sides, e_c = c_s²(ρ ln(ρ/ρ₀) − ρ + ρ₀): compression energy carried in (the fluid enters compressed at the inlet)", value: |s| s.surface.compression_flux },
    Column { name: "compression_flux_energy_j_m", unit: "J/m", meaning: "∫ of compression_energy_flux_w_m dt", value: |s| s.totals.compression_flux },
    Column { name: "equilibrium_kinetic_flux_w_m", unit: "W/m", meaning: "−∮ ρ²|v|² v·n over the open sides: the kinetic part of the lattice equilibrium's transport of its energy E_q (c_s²/2 Σ c_i (g_i^eq)²/w_i = c_s² ρ(ρ − 1) v + ρ²|v|² v, exact for D2Q9), booked in the complete balance instead of kinetic_energy_flux_w_m; twice that where the flow accelerates at constant density (docs/science.md §5)", value: |s| s.surface.equilibrium_kinetic_flux },
    Column { name: "equilibrium_kinetic_flux_energy_j_m", unit: "J/m", meaning: "∫ of equilibrium_kinetic_flux_w_m dt", value: |s| s.totals.equilibrium_kinetic_flux },
    Column { name: "equilibrium_compression_flux_w_m", unit: "W/m", meaning: "−∮ c_s²(ρ − 1)² v·n over the open sides: the compression part of the same transport beyond the pressure work, ≈ 2 compression_energy_flux_w_m, booked in the complete balance instead of it", value: |s| s.surface.equilibrium_compression_flux },
    Column { name: "equilibrium_compression_flux_energy_j_m", unit: "J/m", meaning: "∫ of equilibrium_compression_flux_w_m dt", value: |s| s.totals.equilibrium_compression_flux },
    Column { name: "equilibrium_energy_change_j_m", unit: "J/m", meaning: "ΔE_eq: change of ∫ (½ρ²|v|²/ρ₀ + c_s²(ρ − ρ₀)²/(2ρ₀)) dA, the equilibrium's part of the lattice energy E_q (≈ ΔE_k + the change of the compression energy, to first order in ρ − ρ₀), stored in the complete balance: the energy the equilibrium's transport carries", value: |s| s.totals.equilibrium_energy_change },
    Column { name: "viscous_energy_flux_w_m", unit: "W/m", meaning: "∮ (σ'·v)·n over the open sides, σ' = 2ρν S with S read from the non-equilibrium: the work of the viscous stress through them, the last part of a Newtonian fluid's energy flux (½ρ|v|² + e_c + p) v − σ'·v", value: |s| s.surface.viscous_flux },
    Column { name: "viscous_flux_energy_j_m", unit: "J/m", meaning: "∫ of viscous_energy_flux_w_m dt", value: |s| s.totals.viscous_flux },
    Column { name: "collision_return_energy_j_m", unit: "J/m", meaning: "E_X = ∫ of what the collisions give back to the equilibrium dt (Φ less their exact loss, nodes weighted as for P_V; from the measured steps, trapezoids between the evaluations of the volume terms): booked against E_V in the complete balance", value: |s| s.totals.collision_return },
    Column { name: "lattice_energy_balance_error", unit: "-", meaning: "the lattice's own energy balance (docs/science.md §5, “The lattice's own energy balance”) over the two steps before the last evaluation of the volume terms: (ΔE_q − the changes by collisions, links, walls, open and periodic sides and the remap)/(the largest of them), E_q = c_s²/2 Σ (f_i − w_i)²/w_i; zero up to the rounding of the stored populations; NaN before the first measured step and with the engine-compatible coupling", value: |s| s.lattice.error },
    Column { name: "lattice_energy_j_m", unit: "J/m", meaning: "E_q after the last measured step (≈ E_k + the compression energy, to second order in Ma)", value: |s| s.lattice.energy },
    Column { name: "lattice_energy_rate_w_m", unit: "W/m", meaning: "dE_q/dt over the measured steps (the counterpart of dE_k/dt + dE_c/dt)", value: |s| s.lattice.rate },
    Column { name: "lattice_collision_loss_w_m", unit: "W/m", meaning: "E_q lost in the collisions (relaxation and forcing) per unit time over the measured steps: the exact counterpart of P_V", value: |s| s.lattice.collision_loss },
    Column { name: "lattice_collision_return_w_m", unit: "W/m", meaning: "Φ summed over the same states and nodes (P_V there) less lattice_collision_loss_w_m: what the collisions give back to the equilibrium, which P_V counts as dissipated (a lattice artefact of second order in Ma, docs/validation.md)", value: |s| s.lattice.collision_return },
    Column { name: "lattice_open_flux_w_m", unit: "W/m", meaning: "E_q carried in through the open and periodic sides per unit time: the lattice's own counterpart of P_F + the kinetic and compression fluxes", value: |s| s.lattice.open },
    Column { name: "lattice_link_work_w_m", unit: "W/m", meaning: "E_q given by the fluid to obstacles and grains through their links per unit time: the counterpart of I_G (nonzero at rest with interpolated links)", value: |s| s.lattice.links },
    Column { name: "lattice_wall_work_w_m", unit: "W/m", meaning: "E_q given to the fluid by the walls of the sides per unit time (the counterpart of the walls' P_ext)", value: |s| s.lattice.walls },
    Column { name: "lattice_remap_w_m", unit: "W/m", meaning: "change of E_q between the measured steps, outside the solver (nodes covered and refilled by moving grains), per unit time", value: |s| s.lattice.between },
    Column { name: "lattice_rounding_w_m", unit: "W/m", meaning: "change of E_q by the rounding of the collisions' outputs per unit time: the populations the kernel stored less the formula's exact ones (f64: ~1e-16 of lattice_collision_loss_w_m; f32: the storage precision's own term), booked in the lattice balance", value: |s| s.lattice.rounding },
];

/// Columns added when the scenario has grains (after the energy columns).
#[rustfmt::skip]
pub const GRAIN_COLUMNS: &[Column<GrainSample>] = &[
    Column { name: "grains", unit: "-", meaning: "number of grains", value: |s| s.grains as f64 },
    Column { name: "contacts", unit: "-", meaning: "N_c, grain–grain and grain–wall contacts", value: |s| s.counts.contacts as f64 },
    Column { name: "frictional_contacts", unit: "-", meaning: "N_cφ, contacts without cohesion (broken bonds and new contacts)", value: |s| s.counts.frictional as f64 },
    Column { name: "frictional_ratio", unit: "-", meaning: "N_cφ / N_c (the paper's Fig 8)", value: |s| ratio(s.counts) },
    Column { name: "bonds", unit: "-", meaning: "intact bonds", value: |s| s.counts.bonded as f64 },
    Column { name: "broken_bonds", unit: "-", meaning: "bonds broken since the start", value: |s| s.broken_bonds as f64 },
    Column { name: "grain_kinetic_energy_j_m", unit: "J/m", meaning: "Σ ½ m v² + ½ I ω²", value: |s| s.kinetic_energy },
    Column { name: "friction_dissipation_j_m", unit: "J/m", meaning: "energy dissipated by sliding since the start", value: |s| s.friction_dissipation },
    Column { name: "hydro_force_x_n_m", unit: "N/m", meaning: "total hydrodynamic force on the grains, x (coupled grains; 0 otherwise)", value: |s| s.hydro_force[0] },
    Column { name: "hydro_force_y_n_m", unit: "N/m", meaning: "total hydrodynamic force on the grains, y", value: |s| s.hydro_force[1] },
    Column { name: "fluid_to_solid_power_w_m", unit: "W/m", meaning: "I_G = Σ (F·V + T ω) over the grains, hydrodynamic force and torque (the paper's Eq 7 term)", value: |s| s.fluid_to_solid_power },
    Column { name: "wall_bonds", unit: "-", meaning: "intact grain–wall bonds (part of `bonds`)", value: |s| s.counts.wall_bonded as f64 },
    Column { name: "broken_wall_bonds", unit: "-", meaning: "grain–wall bonds broken since the start (part of `broken_bonds`; the grain–grain ones are the difference)", value: |s| s.broken_wall_bonds as f64 },
];

/// Columns of the erosion diagnostics (`[erosion]`), after the grain columns.
#[rustfmt::skip]
pub const EROSION_COLUMNS: &[Column<ErosionSample>] = &[
    Column { name: "eroded_mass_kg_m", unit: "kg/m", meaning: "M_e: mass of the grains removed at the removal plane so far, per metre of depth", value: |s| s.eroded_mass },
    Column { name: "eroded_fraction", unit: "-", meaning: "M_e/M_0, M_0 the initial mass of the assembly", value: |s| if s.initial_mass > 0.0 { s.eroded_mass / s.initial_mass } else { 0.0 } },
    Column { name: "eroded_grains", unit: "-", meaning: "number of grains removed so far", value: |s| s.eroded_grains as f64 },
    Column { name: "erosion_rate_kg_m_s", unit: "kg/(m·s)", meaning: "ṁ = (M_e(t) − M_e(t − W))/W over the window W = erosion.rate_window_s (shorter at the start)", value: |s| s.rate },
    Column { name: "erosion_rate_per_area_kg_m2_s", unit: "kg/(m²·s)", meaning: "ε̇ = ṁ/A, A = 2 × hole length × 1 m (both hole walls)", value: |s| s.rate / s.hole_surface },
    Column { name: "shear_stress_lower_pa", unit: "Pa", meaning: "τ_s = ρ₀ν|∂v_x/∂y| at the largest gradient below the peak of the hole-averaged profile v_x(y)", value: |s| s.shear.lower_pa },
    Column { name: "shear_stress_upper_pa", unit: "Pa", meaning: "τ_s at the largest gradient above the peak", value: |s| s.shear.upper_pa },
    Column { name: "hole_lower_y_m", unit: "m", meaning: "height of the lower point (the mean lower hole boundary)", value: |s| s.shear.lower_y_m },
    Column { name: "hole_upper_y_m", unit: "m", meaning: "height of the upper point", value: |s| s.shear.upper_y_m },
    Column { name: "hole_width_m", unit: "m", meaning: "distance between the two points", value: |s| s.shear.width_m() },
    Column { name: "hole_boundary_valid", unit: "-", meaning: "1 when both points lie inside the channel, 0 when one sits next to a channel wall (the hole has reached the wall, or the profile has no hole: τ_s then measures the channel wall; such samples are left out of the analysis)", value: |s| if s.shear.at_channel_wall { 0.0 } else { 1.0 } },
    Column { name: "broken_bonds_near_hole", unit: "-", meaning: "bonds broken so far within 2 d_mean of the hole as the grains stood at the sample after the break (grain–grain and grain–wall; the hole: docs/outputs.md, \"Where bonds break\")", value: |s| (s.breakage.near_hole[0] + s.breakage.near_hole[1]) as f64 },
    Column { name: "broken_bonds_bulk", unit: "-", meaning: "bonds broken so far farther from the hole (the bulk)", value: |s| (s.breakage.bulk[0] + s.breakage.bulk[1]) as f64 },
    Column { name: "broken_wall_bonds_bulk", unit: "-", meaning: "grain–wall bonds among `broken_bonds_bulk`", value: |s| s.breakage.bulk[1] as f64 },
    Column { name: "frictional_ratio_near_hole", unit: "-", meaning: "N_cφ/N_c over the contacts within 2 d_mean of the hole now (0 without contacts)", value: |s| ratio(s.near_hole_contacts) },
    Column { name: "frictional_ratio_bulk", unit: "-", meaning: "N_cφ/N_c over the other contacts", value: |s| ratio(s.bulk_contacts) },
];

/// N_cφ/N_c, 0 without contacts.
fn ratio(c: ContactCounts) -> f64 {
    if c.contacts > 0 {
        c.frictional as f64 / c.contacts as f64
    } else {
        0.0
    }
}

/// The names of `columns`.
fn names<S>(columns: &[Column<S>]) -> impl Iterator<Item = String> + '_ {
    columns.iter().map(|c| c.name.to_string())
}

/// The values of `columns` for the sample `s`.
fn values<'a, S>(columns: &'a [Column<S>], s: &'a S) -> impl Iterator<Item = f64> + 'a {
    columns.iter().map(move |c| (c.value)(s))
}

/// Every fixed column a run can write, with its unit and meaning (for the docs), in the
/// order of the header: name, unit, meaning.
pub fn documented_columns() -> Vec<(&'static str, &'static str, &'static str)> {
    fn doc<S>(c: &Column<S>) -> (&'static str, &'static str, &'static str) {
        (c.name, c.unit, c.meaning)
    }
    FLUID_COLUMNS
        .iter()
        .chain(ENERGY_COLUMNS)
        .map(doc)
        .chain(GRAIN_COLUMNS.iter().map(doc))
        .chain(EROSION_COLUMNS.iter().map(doc))
        .collect()
}

/// Header of the time series for `n_disks` obstacles, with the grain columns if `grains`
/// and the erosion columns if `erosion`.
pub fn header(n_disks: usize, n_probes: usize, grains: bool, erosion: bool) -> Vec<String> {
    let mut h: Vec<String> = names(FLUID_COLUMNS).chain(names(ENERGY_COLUMNS)).collect();
    if grains {
        h.extend(names(GRAIN_COLUMNS));
    }
    if erosion {
        h.extend(names(EROSION_COLUMNS));
    }
    for k in 0..n_disks {
        h.push(format!("fx_disk{k}_n_m"));
        h.push(format!("fy_disk{k}_n_m"));
    }
    for k in 0..n_probes {
        h.push(format!("probe{k}_pressure_pa"));
        h.push(format!("probe{k}_ux_m_s"));
        h.push(format!("probe{k}_uy_m_s"));
    }
    h
}

/// The gauge pressure (Pa) and velocity (m/s) at the point `p` (m), interpolated
/// bilinearly between the fluid nodes of the lattice cell around it (weights of the solid
/// corners dropped, the others renormalised); NaN where all four corners are solid.
pub fn probe<T: Real>(sim: &Simulation<T>, fields: &Fields, p: [f64; 2]) -> [f64; 3] {
    let (u, o) = (&sim.resolved.units, sim.resolved.derived.first_node_m);
    let (fx, fy) = ((p[0] - o[0]) / u.h, (p[1] - o[1]) / u.h);
    let clamp = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64);
    let (fx, fy) = (clamp(fx, fields.nx), clamp(fy, fields.ny));
    let (x0, y0) = (
        (fx.floor() as usize).min(fields.nx - 2),
        (fy.floor() as usize).min(fields.ny - 2),
    );
    let (tx, ty) = (fx - x0 as f64, fy - y0 as f64);
    let mut sum = [0.0; 4];
    for (dx, dy, w) in [
        (0, 0, (1.0 - tx) * (1.0 - ty)),
        (1, 0, tx * (1.0 - ty)),
        (0, 1, (1.0 - tx) * ty),
        (1, 1, tx * ty),
    ] {
        let k = fields.at(x0 + dx, y0 + dy);
        if fields.fluid[k] && w > 0.0 {
            sum[0] += w * fields.rho[k];
            sum[1] += w * fields.ux[k];
            sum[2] += w * fields.uy[k];
            sum[3] += w;
        }
    }
    if sum[3] == 0.0 {
        return [f64::NAN; 3];
    }
    let [rho, ux, uy] = [sum[0] / sum[3], sum[1] / sum[3], sum[2] / sum[3]];
    [
        u.density_to_pressure(rho),
        u.velocity_to_si(ux),
        u.velocity_to_si(uy),
    ]
}

/// One row of the time series, from the current state and its fields (in the order of
/// [`header`]).
pub fn sample<T: Real>(sim: &Simulation<T>, fields: &Fields) -> Vec<f64> {
    let grains = grain_sample(sim);
    let fluid = fluid_sample(sim, fields, grains.as_ref());
    let mut row: Vec<f64> = values(FLUID_COLUMNS, &fluid)
        .chain(values(ENERGY_COLUMNS, &fluid))
        .collect();
    if let Some(g) = &grains {
        row.extend(values(GRAIN_COLUMNS, g));
    }
    if let Some(e) = erosion_sample(sim, fields) {
        row.extend(values(EROSION_COLUMNS, &e));
    }
    for f in &fluid.obstacle_forces {
        row.extend_from_slice(f);
    }
    for p in &sim.resolved.scenario.output.probes {
        row.extend_from_slice(&probe(sim, fields, [p.x_m, p.y_m]));
    }
    row
}

fn fluid_sample<T: Real>(
    sim: &Simulation<T>,
    fields: &Fields,
    grains: Option<&GrainSample>,
) -> FluidSample {
    let units = &sim.resolved.units;
    let (nx, ny) = (fields.nx, fields.ny);
    let (mut mass, mut max_u2) = (0.0, 0.0f64);
    for y in 0..ny {
        for x in 0..nx {
            let k = fields.at(x, y);
            if !fields.fluid[k] {
                continue;
            }
            mass += sim.fluid.node_weight(x, y) * fields.rho[k];
            max_u2 = max_u2.max(fields.ux[k] * fields.ux[k] + fields.uy[k] * fields.uy[k]);
        }
    }
    let (c_in, c_out) = (sim.fluid.column_flux(0), sim.fluid.column_flux(nx - 1));
    let q = |c: &ColumnFlux| units.flow_rate_to_si(c.flow_rate);
    let p = |c: &ColumnFlux| units.density_to_pressure(1.0 + 3.0 * c.mean_pressure());
    let obstacle_forces: Vec<[f64; 2]> = (0..sim.resolved.disks.len())
        .map(|k| sim.fluid.obstacle_force(k).map(|f| units.force_to_si(f)))
        .collect();
    let obstacle_force = obstacle_forces
        .iter()
        .fold([0.0; 2], |a, f| [a[0] + f[0], a[1] + f[1]]);
    let (mut surface, volume) = sim.present_energy_terms();
    // I_G after this step's removals (the step evaluated it before them).
    surface.grains = grains.map_or(0.0, |g| g.fluid_to_solid_power);
    FluidSample {
        time_s: sim.time_s(),
        step: sim.steps(),
        flow_rate_in: q(&c_in),
        flow_rate_out: q(&c_out),
        pressure_in: p(&c_in),
        pressure_out: p(&c_out),
        fluid_mass: units.mass_to_si(mass),
        max_mach: mach(max_u2.sqrt()),
        obstacle_forces,
        obstacle_force,
        surface,
        volume,
        kinetic_rate: sim.energy.kinetic_rate,
        totals: sim.energy_totals(surface, volume),
        lattice: LatticeSample::new(&sim.energy.lattice, units),
    }
}

fn grain_sample<T: Real>(sim: &Simulation<T>) -> Option<GrainSample> {
    let dem = sim.grains.as_ref()?;
    let (hydro_force, fluid_to_solid_power) =
        energy::fluid_to_solid_power(dem, sim.fluid_model.coupling());
    Some(GrainSample {
        grains: dem.grains.len(),
        counts: dem.contact_counts(),
        broken_bonds: dem.broken_bonds,
        broken_wall_bonds: dem.broken_wall_bonds,
        kinetic_energy: dem.grains.kinetic_energy(),
        friction_dissipation: dem.dissipation.friction,
        hydro_force,
        fluid_to_solid_power,
    })
}

fn erosion_sample<T: Real>(sim: &Simulation<T>, fields: &Fields) -> Option<ErosionSample> {
    let (tracker, e) = (sim.erosion.as_ref()?, sim.resolved.erosion.as_ref()?);
    let (near_hole_contacts, bulk_contacts) = match (&sim.grains, sim.hole_map()) {
        (Some(dem), Some(hole)) => (
            dem.contact_counts_where(|p| hole.near_hole(p)),
            dem.contact_counts_where(|p| !hole.near_hole(p)),
        ),
        _ => Default::default(),
    };
    Some(ErosionSample {
        eroded_mass: tracker.eroded_mass_kg_m,
        initial_mass: tracker.initial_mass_kg_m,
        eroded_grains: tracker.eroded_grains,
        rate: tracker.rate(sim.time_s(), e.rate_window_s),
        hole_surface: e.hole_surface_m2,
        breakage: tracker.breakage.clone(),
        near_hole_contacts,
        bulk_contacts,
        shear: erosion::wall_shear(
            &sim.hole_profile(fields),
            sim.resolved.units.rho0,
            sim.resolved.fluid.kinematic_viscosity_m2_s,
        ),
    })
}
