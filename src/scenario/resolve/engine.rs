//! The scenario rules of the engine-compatible coupling (`grains.coupling_model =
//! "yade_lbm"`).

use super::super::config::*;
use super::super::error::{invalid, ScenarioError};

/// `grains.coupling_model = "yade_lbm"` runs the paper's engine, which has one set-up: BGK
/// with halfway links, walls at rest below and above, a pressure inlet on the left and the
/// outlet at gauge 0 on the right, the fluid at rest at the start, no body force, no fixed
/// disks, double precision; and none of erosim's own coupling options. Anything else is
/// refused, naming the key.
pub(super) fn check_engine_model(sc: &Scenario) -> Result<(), ScenarioError> {
    use crate::scenario::config::CouplingModel;
    let Some(g) = sc
        .grains
        .as_ref()
        .filter(|g| g.coupling_model == CouplingModel::YadeLbm)
    else {
        if let Some(g) = sc
            .grains
            .as_ref()
            .filter(|g| !g.engine_rules_off.is_empty())
        {
            return Err(invalid(
                "grains.engine_rules_off",
                format!("{:?}", g.engine_rules_off),
                "applies only with `grains.coupling_model = \"yade_lbm\"` (leave it empty)",
            ));
        }
        return Ok(());
    };
    if !g.coupled {
        return refuse("grains.coupled", "false".into(), "must be true");
    }
    check_engine_numerics(sc)?;
    check_engine_sides(sc)?;
    check_engine_grains(g)
}

/// The refusal of `key` = `value` under the paper's engine, which allows `allowed`.
fn refuse(key: &str, value: String, allowed: &str) -> Result<(), ScenarioError> {
    Err(invalid(
        key,
        value,
        format!("with `grains.coupling_model = \"yade_lbm\"` (the paper's engine) {allowed}"),
    ))
}

/// The engine's lattice: BGK, halfway bounce-back, double precision.
fn check_engine_numerics(sc: &Scenario) -> Result<(), ScenarioError> {
    use crate::scenario::config::{CollisionKind, Precision};
    if sc.numerics.collision != CollisionKind::Bgk {
        return refuse(
            "numerics.collision",
            format!("{:?}", sc.numerics.collision).to_lowercase(),
            "must be \"bgk\"",
        );
    }
    if sc.numerics.boundary != crate::lbm::boundary::BoundaryScheme::Halfway {
        return refuse(
            "numerics.boundary",
            format!("{:?}", sc.numerics.boundary).to_lowercase(),
            "must be \"halfway\" (the engine's bounce-back)",
        );
    }
    if sc.numerics.precision != Precision::F64 {
        return refuse(
            "numerics.precision",
            "f32".into(),
            "must be \"f64\" (the engine computes in double precision)",
        );
    }
    Ok(())
}

/// The engine's channel: walls at rest, a pressure inlet, the outlet at 0 Pa, the fluid at
/// rest without a body force, no fixed disks.
fn check_engine_sides(sc: &Scenario) -> Result<(), ScenarioError> {
    use crate::scenario::config::SideSpec;
    let b = &sc.boundaries;
    for (key, side) in [("boundaries.bottom", &b.bottom), ("boundaries.top", &b.top)] {
        if !matches!(side, SideSpec::Wall { velocity_m_s } if *velocity_m_s == [0.0; 2]) {
            return refuse(key, format!("{side:?}"), "must be a wall at rest");
        }
    }
    if !matches!(b.left, SideSpec::Pressure { .. }) {
        return refuse(
            "boundaries.left",
            format!("{:?}", b.left),
            "must be a pressure side (the engine's Zou–He inlet)",
        );
    }
    if !matches!(b.right, SideSpec::Pressure { pressure_pa } if pressure_pa == 0.0) {
        return refuse(
            "boundaries.right",
            format!("{:?}", b.right),
            "must be a pressure side at 0 Pa (the engine's outlet at ρ = 1)",
        );
    }
    if sc.initial.pressure_pa != 0.0 || sc.initial.velocity_m_s != [0.0; 2] {
        return refuse(
            "initial",
            format!("{:?}", sc.initial),
            "must be the fluid at rest at gauge 0 (the engine starts at ρ = 1, u = 0)",
        );
    }
    if sc.fluid.body_force_n_m3 != [0.0; 2] {
        return refuse(
            "fluid.body_force_n_m3",
            format!("{:?}", sc.fluid.body_force_n_m3),
            "must be [0, 0]",
        );
    }
    if !sc.obstacles.disks.is_empty() || sc.obstacles.csv.is_some() {
        return refuse(
            "obstacles",
            format!("{} disks", sc.obstacles.disks.len()),
            "must be empty (the engine's discs are grains)",
        );
    }
    Ok(())
}

/// The coupling's options the engine does not have.
fn check_engine_grains(g: &crate::scenario::config::GrainsSpec) -> Result<(), ScenarioError> {
    if g.fluid_velocity != crate::coupling::FluidVelocity::default() {
        return refuse(
            "grains.fluid_velocity",
            format!("{:?}", g.fluid_velocity),
            "must be left unset (the engine sees the grains' velocity at the LB step)",
        );
    }
    if g.fluid_velocity_filter != 1.0 {
        return refuse(
            "grains.fluid_velocity_filter",
            g.fluid_velocity_filter.to_string(),
            "must be 1 (the engine has no filter)",
        );
    }
    if g.momentum_exchange != crate::lbm::boundary::MomentumExchange::Ladd {
        return refuse(
            "grains.momentum_exchange",
            format!("{:?}", g.momentum_exchange),
            "must be \"ladd\" (the engine's)",
        );
    }
    if let Some(t) = g.freeze_hydrodynamic_forces_s {
        return refuse(
            "grains.freeze_hydrodynamic_forces_s",
            t.to_string(),
            "must be left unset (a diagnostic of erosim's coupling only)",
        );
    }
    Ok(())
}
