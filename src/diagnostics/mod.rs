//! What a run measures, in SI units per metre of depth: the time-series columns.
//!
//! Integrals over the fluid weight each node by its area h², except nodes on a pressure or
//! velocity side, which sit on the boundary and count h²/2. The channel axis is x: "in" is
//! the first column of nodes (x = 0, the left side), "out" the last (the right side).

pub mod energy;
pub mod erosion;
pub mod summary;

use crate::lbm::boundary::Side;
use crate::lbm::macroscopic::Fields;
use crate::lbm::Real;
use crate::simulation::Simulation;

/// A time-series column: name (as in the CSV header), unit, meaning.
pub struct Column {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
}

/// The fixed columns, in order. Per-obstacle force columns `fx_disk{k}_n_m`,
/// `fy_disk{k}_n_m` (N/m) follow, one pair per disk in input order.
pub const COLUMNS: &[Column] = &[
    Column { name: "time_s", unit: "s", meaning: "physical time" },
    Column { name: "step", unit: "-", meaning: "lattice time steps taken" },
    Column { name: "flow_rate_in_m2_s", unit: "m²/s", meaning: "flow rate Σ u_x h through the first node column (x = 0), per metre of depth" },
    Column { name: "flow_rate_out_m2_s", unit: "m²/s", meaning: "flow rate through the last node column" },
    Column { name: "pressure_in_pa", unit: "Pa", meaning: "mean gauge pressure over the first node column" },
    Column { name: "pressure_out_pa", unit: "Pa", meaning: "mean gauge pressure over the last node column" },
    Column { name: "fluid_mass_kg_m", unit: "kg/m", meaning: "total fluid mass Σ ρ h², per metre of depth" },
    Column { name: "max_mach", unit: "-", meaning: "largest |u|/c_s over the fluid nodes" },
    Column { name: "viscous_dissipation_w_m", unit: "W/m", meaning: "P_V: the energy the collisions dissipate per unit time over the fluid (= ∫ 2μ S:S dA in the bulk; see lbm::macroscopic::collision_dissipation)" },
    Column { name: "flow_power_w_m", unit: "W/m", meaning: "P_F = −∮ p v·n over the open left and right sides (gauge p; Eq 7): power supplied through inlet and outlet" },
    Column { name: "force_x_n_m", unit: "N/m", meaning: "total hydrodynamic force on all obstacles, x" },
    Column { name: "force_y_n_m", unit: "N/m", meaning: "total hydrodynamic force on all obstacles, y" },
];

/// Columns of the energy budget (diagnostics::energy), after the fixed columns. Powers at
/// the sample's instant; energies integrated from the start.
#[rustfmt::skip]
pub const ENERGY_COLUMNS: &[Column] = &[
    Column { name: "pressure_drop_flow_rate_w_m", unit: "W/m", meaning: "ΔP·Q: (mean pressure of the first column − of the last) × the mean of their flow rates; equals P_F for uniform pressures" },
    Column { name: "boundary_dissipation_w_m", unit: "W/m", meaning: "P_V^FB: P_V over the fluid boundary nodes only (fluid nodes with a link into a grain, an obstacle or a wall)" },
    Column { name: "strain_dissipation_w_m", unit: "W/m", meaning: "∫ 2μ S:S dA with S from the non-equilibrium populations: the strain-rate estimate of P_V (low next to staircase boundaries)" },
    Column { name: "external_power_w_m", unit: "W/m", meaning: "P_ext: power of the body force and of the moving walls on the fluid (0 in the hole erosion test)" },
    Column { name: "kinetic_energy_flux_w_m", unit: "W/m", meaning: "−∮ ½ρ|v|² v·n over the open sides: kinetic energy carried in (not part of P_F)" },
    Column { name: "fluid_kinetic_energy_j_m", unit: "J/m", meaning: "E_k = ∫ ½ρ|v|² dA over the fluid" },
    Column { name: "kinetic_energy_rate_w_m", unit: "W/m", meaning: "dE_k/dt between the last two evaluations of the volume terms" },
    Column { name: "flow_energy_j_m", unit: "J/m", meaning: "E_F = ∫ P_F dt" },
    Column { name: "external_energy_j_m", unit: "J/m", meaning: "E_ext = ∫ P_ext dt" },
    Column { name: "fluid_to_solid_energy_j_m", unit: "J/m", meaning: "E_G = ∫ I_G dt (0 without coupled grains)" },
    Column { name: "viscous_energy_j_m", unit: "J/m", meaning: "E_V = ∫ P_V dt" },
    Column { name: "boundary_viscous_energy_j_m", unit: "J/m", meaning: "E_V^FB = ∫ P_V^FB dt" },
    Column { name: "kinetic_energy_change_j_m", unit: "J/m", meaning: "ΔE_k = E_k(t) − E_k(0)" },
    Column { name: "kinetic_flux_energy_j_m", unit: "J/m", meaning: "∫ of kinetic_energy_flux_w_m dt" },
    Column { name: "compression_energy_change_j_m", unit: "J/m", meaning: "change of ∫ c_s²(ρ ln(ρ/ρ₀) − ρ + ρ₀) dA, where the pressure work p∇·u of the weakly compressible fluid goes" },
    Column { name: "removal_energy_j_m", unit: "J/m", meaning: "E_R: kinetic + compression energy of the fluid left where removed (eroded) grains were" },
    Column { name: "energy_balance_error", unit: "-", meaning: "(E_F + E_ext + E_R − E_G − E_V − ΔE_k)/(E_F + E_ext + E_R); 0 until energy is supplied" },
];

/// Columns added when the scenario has grains (after the fixed columns, before the disks).
pub const GRAIN_COLUMNS: &[Column] = &[
    Column {
        name: "grains",
        unit: "-",
        meaning: "number of grains",
    },
    Column {
        name: "contacts",
        unit: "-",
        meaning: "N_c, grain–grain and grain–wall contacts",
    },
    Column {
        name: "frictional_contacts",
        unit: "-",
        meaning: "N_cφ, contacts without cohesion (broken bonds and new contacts)",
    },
    Column {
        name: "frictional_ratio",
        unit: "-",
        meaning: "N_cφ / N_c (the paper's Fig 8)",
    },
    Column {
        name: "bonds",
        unit: "-",
        meaning: "intact bonds",
    },
    Column {
        name: "broken_bonds",
        unit: "-",
        meaning: "bonds broken since the start",
    },
    Column {
        name: "grain_kinetic_energy_j_m",
        unit: "J/m",
        meaning: "Σ ½ m v² + ½ I ω²",
    },
    Column {
        name: "friction_dissipation_j_m",
        unit: "J/m",
        meaning: "energy dissipated by sliding since the start",
    },
    Column { name: "hydro_force_x_n_m", unit: "N/m", meaning: "total hydrodynamic force on the grains, x (coupled grains; 0 otherwise)" },
    Column { name: "hydro_force_y_n_m", unit: "N/m", meaning: "total hydrodynamic force on the grains, y" },
    Column { name: "fluid_to_solid_power_w_m", unit: "W/m", meaning: "I_G = Σ (F·V + T ω) over the grains, hydrodynamic force and torque (the paper's Eq 7 term)" },
];

/// Columns of the erosion diagnostics (`[erosion]`), after the grain columns.
#[rustfmt::skip]
pub const EROSION_COLUMNS: &[Column] = &[
    Column { name: "eroded_mass_kg_m", unit: "kg/m", meaning: "M_e: mass of the grains removed at the removal plane so far, per metre of depth" },
    Column { name: "eroded_fraction", unit: "-", meaning: "M_e/M_0, M_0 the initial mass of the assembly" },
    Column { name: "eroded_grains", unit: "-", meaning: "number of grains removed so far" },
    Column { name: "erosion_rate_kg_m_s", unit: "kg/(m·s)", meaning: "ṁ = (M_e(t) − M_e(t − W))/W over the window W = erosion.rate_window_s (shorter at the start)" },
    Column { name: "erosion_rate_per_area_kg_m2_s", unit: "kg/(m²·s)", meaning: "ε̇ = ṁ/A, A = 2 × hole length × 1 m (both hole walls)" },
    Column { name: "shear_stress_lower_pa", unit: "Pa", meaning: "τ_s = ρ₀ν|∂v_x/∂y| at the largest gradient below the peak of the hole-averaged profile v_x(y)" },
    Column { name: "shear_stress_upper_pa", unit: "Pa", meaning: "τ_s at the largest gradient above the peak" },
    Column { name: "hole_lower_y_m", unit: "m", meaning: "height of the lower point (the mean lower hole boundary)" },
    Column { name: "hole_upper_y_m", unit: "m", meaning: "height of the upper point" },
    Column { name: "hole_width_m", unit: "m", meaning: "distance between the two points" },
];

/// Header of the time series for `n_disks` obstacles, with the grain columns if `grains`
/// and the erosion columns if `erosion`.
pub fn header(n_disks: usize, grains: bool, erosion: bool) -> Vec<String> {
    let mut h: Vec<String> = COLUMNS.iter().map(|c| c.name.to_string()).collect();
    h.extend(ENERGY_COLUMNS.iter().map(|c| c.name.to_string()));
    if grains {
        h.extend(GRAIN_COLUMNS.iter().map(|c| c.name.to_string()));
    }
    if erosion {
        h.extend(EROSION_COLUMNS.iter().map(|c| c.name.to_string()));
    }
    for k in 0..n_disks {
        h.push(format!("fx_disk{k}_n_m"));
        h.push(format!("fy_disk{k}_n_m"));
    }
    h
}

/// One row of the time series, from the current state and its fields.
pub fn sample<T: Real>(sim: &Simulation<T>, fields: &Fields) -> Vec<f64> {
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
    let q = |c: &crate::lbm::macroscopic::ColumnFlux| units.flow_rate_to_si(c.flow_rate);
    let p = |c: &crate::lbm::macroscopic::ColumnFlux| {
        units.density_to_pressure(1.0 + 3.0 * c.mean_pressure())
    };
    let (q_in, q_out, p_in, p_out) = (q(&c_in), q(&c_out), p(&c_in), p(&c_out));
    let n_disks = sim.resolved.disks.len();
    let forces: Vec<[f64; 2]> = (0..n_disks)
        .map(|k| sim.fluid.obstacle_force(k).map(|f| units.force_to_si(f)))
        .collect();
    let total = forces
        .iter()
        .fold([0.0; 2], |a, f| [a[0] + f[0], a[1] + f[1]]);
    let surface = sim.surface_powers();
    let volume = energy::volume_terms(&sim.fluid, units);
    let e = sim.energy_totals(surface, volume);
    let mut row = vec![
        sim.time_s(),
        sim.steps() as f64,
        q_in,
        q_out,
        p_in,
        p_out,
        units.mass_to_si(mass),
        max_u2.sqrt() * 3f64.sqrt(),
        volume.dissipation,
        surface.flow,
        total[0],
        total[1],
        (p_in - p_out) * 0.5 * (q_in + q_out),
        volume.boundary_dissipation,
        volume.strain_dissipation,
        surface.walls + volume.body_force,
        surface.kinetic_flux,
        volume.kinetic,
        sim.energy.kinetic_rate,
        e.flow,
        e.external,
        e.grains,
        e.dissipation,
        e.boundary_dissipation,
        e.kinetic_change,
        e.kinetic_flux,
        e.compression_change,
        e.removal,
        e.balance_error(),
    ];
    if let Some(dem) = &sim.grains {
        let c = dem.contact_counts();
        let ratio = if c.contacts > 0 {
            c.frictional as f64 / c.contacts as f64
        } else {
            0.0
        };
        row.extend_from_slice(&[
            dem.grains.len() as f64,
            c.contacts as f64,
            c.frictional as f64,
            ratio,
            c.bonded as f64,
            dem.broken_bonds as f64,
            dem.grains.kinetic_energy(),
            dem.dissipation.friction,
        ]);
        let ([fx, fy], power) = energy::fluid_to_solid_power(dem, sim.coupling.as_ref());
        row.extend_from_slice(&[fx, fy, power]);
    }
    if let (Some(tracker), Some(e)) = (&sim.erosion, &sim.resolved.erosion) {
        let t = sim.time_s();
        let rate = tracker.rate(t, e.rate_window_s);
        let shear = erosion::wall_shear(
            &hole_profile(sim, fields),
            units.rho0,
            sim.resolved.scenario.fluid.kinematic_viscosity_m2_s,
        );
        row.extend_from_slice(&[
            tracker.eroded_mass_kg_m,
            if tracker.initial_mass_kg_m > 0.0 {
                tracker.eroded_mass_kg_m / tracker.initial_mass_kg_m
            } else {
                0.0
            },
            tracker.eroded_grains as f64,
            rate,
            rate / e.hole_surface_m2,
            shear.lower_pa,
            shear.upper_pa,
            shear.lower_y_m,
            shear.upper_y_m,
            shear.width_m(),
        ]);
    }
    for f in forces {
        row.extend_from_slice(&f);
    }
    row
}

/// The hole-averaged velocity profile of the current fields (`[erosion]` set-ups).
pub fn hole_profile<T: Real>(sim: &Simulation<T>, fields: &Fields) -> erosion::Profile {
    let r = &sim.resolved;
    let hole = r
        .erosion
        .as_ref()
        .map_or([0.0, f64::INFINITY], |e| e.hole_x_m);
    let sides = sim.fluid.sides();
    let wall = |s: Side| matches!(sides.get(s), crate::lbm::SideCondition::Wall { .. });
    erosion::hole_profile(
        fields,
        &r.units,
        r.derived.first_node_m,
        hole,
        (wall(Side::Bottom), wall(Side::Top)),
    )
}
