//! The `erosim check` report: the derived numbers of a resolved scenario, one labelled line
//! each, next to the [`super::Derived`] numbers they print.

use super::resolve::Resolved;
use crate::coupling::{FluidVelocity, HydroForce};
use crate::lbm::Collision;

impl Resolved {
    /// The `erosim check` report: lattice and time step, run length and flow estimates,
    /// memory and outputs, the grains, the coupling and the erosion set-up.
    pub fn check_report(&self) -> String {
        let mut s = String::new();
        let mut line = |label: &str, value: String| s.push_str(&format!("  {label:<34} {value}\n"));
        for section in [
            lattice_lines,
            run_lines,
            grain_lines,
            coupling_lines,
            erosion_lines,
        ] {
            section(self, &mut line);
        }
        s
    }
}

/// Lattice spacing, time step, collision, viscosity, sound speed, lattice size.
fn lattice_lines(r: &Resolved, line: &mut impl FnMut(&str, String)) {
    let d = &r.derived;
    line(
        "lattice spacing h",
        format!("{:.4e} m", d.lattice_spacing_m),
    );
    line("time step Δt", format!("{:.4e} s", d.time_step_s));
    match r.collision {
        Collision::Bgk { tau } => line("collision", format!("BGK, τ = {tau:.6}")),
        Collision::Trt { tau, magic } => line(
            "collision",
            format!("TRT, τ⁺ = {tau:.6}, τ⁻ = {:.6}, Λ = {magic}", d.tau_minus),
        ),
    }
    line(
        "boundary links",
        match r.scenario.numerics.boundary {
            crate::lbm::boundary::BoundaryScheme::Halfway => {
                "halfway bounce-back (Ladd), walls at the staircase".to_string()
            }
            crate::lbm::boundary::BoundaryScheme::Bouzidi => {
                "interpolated (Bouzidi et al. 2001) on disks and grains, halfway on walls"
                    .to_string()
            }
            crate::lbm::boundary::BoundaryScheme::Cli => {
                "central linear interpolation (Ginzburg & d'Humières 2003) on disks and grains, halfway on walls"
                    .to_string()
            }
            crate::lbm::boundary::BoundaryScheme::Quadratic => {
                "quadratic interpolation (Bouzidi et al. 2001) on disks and grains, halfway on walls"
                    .to_string()
            }
        },
    );
    line(
        "lattice viscosity ν_lb",
        format!("{:.6} (h²/Δt)", d.lattice_viscosity),
    );
    line(
        "speed of sound c_s",
        format!("{:.4e} m/s", d.sound_speed_m_s),
    );
    line(
        "lattice",
        format!(
            "{} × {} nodes, {} fluid, {} obstacles",
            d.nx, d.ny, d.fluid_nodes, d.obstacles
        ),
    );
    line(
        "domain on the lattice",
        format!(
            "{:.6e} × {:.6e} m (first node at {:.3e}, {:.3e} m)",
            d.effective_size_m[0], d.effective_size_m[1], d.first_node_m[0], d.first_node_m[1]
        ),
    );
}

/// Run length, flow estimates, memory, ramp, threads and output intervals.
fn run_lines(r: &Resolved, line: &mut impl FnMut(&str, String)) {
    let d = &r.derived;
    line("run", format!("{} steps = {:.6} s", d.steps, d.duration_s));
    line(
        "max velocity (estimate)",
        format!(
            "{:.4e} m/s, from {}",
            d.max_velocity_estimate_m_s, d.max_velocity_source
        ),
    );
    line(
        "max Mach number (estimate)",
        format!(
            "{:.4} (limit numerics.max_mach = {})",
            d.max_mach_estimate, r.scenario.numerics.max_mach
        ),
    );
    line(
        "Reynolds number (estimate)",
        format!(
            "{:.4} (length {:.3e} m)",
            d.reynolds_estimate, d.reynolds_length_m
        ),
    );
    line(
        "memory (estimate)",
        format!(
            "{:.1} MiB ({:?})",
            d.memory_bytes as f64 / (1 << 20) as f64,
            r.precision()
        ),
    );
    line(
        "open sides",
        if d.ramp_steps == 0 {
            "applied as a step".to_string()
        } else {
            format!("ramped over {} steps", d.ramp_steps)
        },
    );
    line("threads", d.threads.to_string());
    line(
        "time series every",
        format!("{} steps", d.time_series_every_steps),
    );
    line(
        "VTK fields every",
        d.vtk_every_steps
            .map(|n| format!("{n} steps"))
            .unwrap_or("end of run only".into()),
    );
    line(
        "PNG pictures every",
        d.png_every_steps
            .map(|n| format!("{n} steps"))
            .unwrap_or("end of run only".into()),
    );
}

/// The grains and the DEM time step.
fn grain_lines(r: &Resolved, line: &mut impl FnMut(&str, String)) {
    let d = &r.derived;
    match &d.grains {
        None => line("grains", "none in this scenario".into()),
        Some(g) => {
            line(
                "grains",
                format!(
                    "{}{} (mean diameter {:.4e} m, smallest {:.4e} m)",
                    if g.grains_is_estimate { "≈ " } else { "" },
                    g.grains,
                    g.mean_diameter_m,
                    g.smallest_diameter_m
                ),
            );
            line(
                "DEM critical time step √(m/k_n)",
                format!("{:.4e} s", g.critical_time_step_s),
            );
            line(
                "DEM time step, substeps",
                format!("{:.4e} s, {} per fluid step", g.time_step_s, g.substeps),
            );
        }
    }
}

/// The grain motion the fluid sees (coupled grains), with the thin-layer warning.
fn coupling_lines(r: &Resolved, line: &mut impl FnMut(&str, String)) {
    if let Some(g) = r.grains.as_ref().filter(|g| {
        g.spec.coupled && g.spec.coupling_model == crate::scenario::config::CouplingModel::YadeLbm
    }) {
        line(
            "coupling",
            "the paper's engine, YADE HydrodynamicsLawLBM (yade_lbm): shells of one node solid, interiors fluid, Ladd's term with the shell's ρ, full-f momentum exchange, ≥ 5-neighbour switch-off, LB clock one step behind, Zou–He columns".to_string(),
        );
        if !g.spec.engine_rules_off.is_empty() {
            line(
                "engine rules switched off",
                format!("{:?} (grains.engine_rules_off)", g.spec.engine_rules_off),
            );
        }
        line(
            "grain motion the fluid sees",
            "the grains' velocity at the LB step (the engine's)".to_string(),
        );
        line(
            "hydrodynamic force on the grains",
            match g.spec.hydrodynamic_force {
                Some(HydroForce::Step) => "the last LB step's (step: the engine's mean switched off)".to_string(),
                _ => "the mean of the last two LB steps', re-applied at every DEM step (the engine's)".to_string(),
            },
        );
        return;
    }
    if let Some(g) = r.grains.as_ref().filter(|g| g.spec.coupled) {
        let filter = if g.spec.fluid_velocity_filter < 1.0 {
            format!(
                ", then low-passed with α = {}",
                g.spec.fluid_velocity_filter
            )
        } else {
            String::new()
        };
        line(
            "grain motion the fluid sees",
            match g.spec.fluid_velocity {
                FluidVelocity::OddEvenFiltered => {
                    format!("¾ V̄₁ + ½ V̄₂ − ¼ V̄₃ of the last step means (odd_even_filtered){filter}")
                }
                FluidVelocity::StepMean => {
                    format!("the last step mean ΔX/Δt (step_mean){filter}")
                }
            },
        );
        line(
            "hydrodynamic force on the grains",
            match g.spec.hydrodynamic_force.unwrap_or_default() {
                HydroForce::Step => "the last fluid step's (step)".to_string(),
                HydroForce::TwoStepMean => {
                    "the mean of the last two fluid steps' (two_step_mean, as the paper's engine)"
                        .to_string()
                }
            },
        );
        if g.spec.bond_at_start
            && g.spec.hydrodynamic_radius_ratio > 0.7
            && g.spec.fluid_velocity == FluidVelocity::StepMean
            && g.spec.fluid_velocity_filter == 1.0
        {
            line(
                "warning",
                format!(
                    "hydrodynamic_radius_ratio = {} leaves fluid layers one node thin next to bonded grains, whose odd-even mode the step means (`grains.fluid_velocity = \"step_mean\"`) feed until the run blows up (docs/validation.md, \"Coupled runs: stability\"); the default `odd_even_filtered` does not",
                    g.spec.hydrodynamic_radius_ratio
                ),
            );
        }
    }
}

/// The removal plane and the hole-flow estimate (`[erosion]`).
fn erosion_lines(r: &Resolved, line: &mut impl FnMut(&str, String)) {
    let d = &r.derived;
    if let (Some(e), Some(g)) = (&r.erosion, &r.grains) {
        line(
            "removal plane",
            format!(
                "x = {:.4e} m; hole x ∈ [{:.4e}, {:.4e}] m, A = {:.4e} m²/m",
                e.removal_plane_x_m, e.hole_x_m[0], e.hole_x_m[1], e.hole_surface_m2
            ),
        );
        // Poiseuille flow in the initial hole with the whole pressure drop across its
        // length: an upper bound of the hole velocity.
        let band = g.spec.assembly.remove_band.as_ref().map(|b| b.width_m);
        let dp = r.scenario.boundaries.pressure_drop_pa();
        if let (Some(w), Some(dp)) = (band, dp) {
            let (nu, rho) = (r.fluid.kinematic_viscosity_m2_s, r.fluid.density_kg_m3);
            let length = e.hole_x_m[1] - e.hole_x_m[0];
            let u_mean = dp / length * w * w / (12.0 * rho * nu);
            line(
                "hole flow (estimate, upper bound)",
                format!(
                    "mean {u_mean:.3e} m/s, Re = U d_h/ν = {:.3}, Ma (peak) = {:.4} (Poiseuille over d_h = {w:.3e} m, whole ΔP over the hole)",
                    u_mean * w / nu,
                    1.5 * u_mean / d.sound_speed_m_s
                ),
            );
        }
    }
}
