//! The run's schedule in steps: its length, the output intervals, the ramp and the energy
//! budget's interval, and the limits that stop a run early; every duration a whole number
//! of steps within what a step count holds.

use super::RunLimits;
use crate::scenario::config::*;
use crate::scenario::error::{invalid, positive, ScenarioError};

/// The run length and the output intervals, in steps.
pub(super) struct OutputSchedule {
    pub(super) steps: u64,
    pub(super) time_series: u64,
    pub(super) vtk: Option<u64>,
    pub(super) png: Option<u64>,
    pub(super) checkpoint: Option<u64>,
    pub(super) grains: Option<u64>,
}

pub(super) fn output_schedule(sc: &Scenario, dt: f64) -> Result<OutputSchedule, ScenarioError> {
    let steps = match (sc.run.duration_s, sc.run.steps) {
        (Some(_), Some(s)) => {
            return Err(invalid(
                "run.steps",
                s,
                "give either `run.duration_s` or `run.steps`, not both",
            ))
        }
        (Some(d), None) => {
            whole_steps("run.duration_s", positive("run.duration_s", d)? / dt, d)?.max(1)
        }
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
            (Some(s), None) => {
                let k = format!("output.{key}.every_s");
                let n = positive(&k, s)? / dt;
                Ok(Some(whole_steps(&k, n.round(), s)?.max(1)))
            }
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
    let time_series = interval("time_series", &out.time_series)?.unwrap_or((steps / 200).max(1));
    Ok(OutputSchedule {
        steps,
        time_series,
        grains: if out.grains.enabled {
            Some(interval("grains", &out.grains)?.unwrap_or(time_series))
        } else {
            None
        },
        vtk: interval("vtk", &out.vtk)?,
        png: interval("png", &out.png)?,
        checkpoint: if out.checkpoint.enabled {
            Some(interval("checkpoint", &out.checkpoint)?.unwrap_or((steps / 10).max(1)))
        } else {
            None
        },
    })
}

/// The most steps a time in the scenario may stand for: 2⁵³, the largest count of steps
/// an f64 time holds exactly (beyond it, steps were silently capped at u64::MAX).
pub const MAX_STEP_COUNT: f64 = 9_007_199_254_740_992.0;

/// `steps` (a time over Δt) as a whole count; refuses one beyond [`MAX_STEP_COUNT`].
fn whole_steps(key: &str, steps: f64, value: f64) -> Result<u64, ScenarioError> {
    if steps > MAX_STEP_COUNT {
        return Err(invalid(
            key,
            value,
            format!("gives {steps:.3e} time steps, more than the 2⁵³ ≈ 9.0e15 a run can count"),
        ));
    }
    Ok(steps.ceil() as u64)
}

/// The run limits: `numerics.stop_mach` checked, the grains' step limits.
pub(super) fn run_limits(
    n: &Numerics,
    grains: Option<&crate::scenario::grains::ResolvedGrains>,
) -> Result<RunLimits, ScenarioError> {
    let stop_mach = n.stop_mach;
    if !(stop_mach.is_finite() && stop_mach > 0.0 && stop_mach <= 1.0) {
        return Err(invalid(
            "numerics.stop_mach",
            stop_mach,
            "must be in (0, 1]: the measured Mach number at which a run stops",
        ));
    }
    Ok(RunLimits {
        stop_mach,
        max_step_displacement_h: grains.map_or(0.5, |g| g.spec.max_step_displacement_h),
        hold_grains_during_ramp: grains.is_some_and(|g| g.spec.hold_during_ramp),
    })
}

/// The ramp of the open sides, the interval of the energy budget's volume terms and that
/// of the lattice energy balance, in steps.
pub(super) fn ramp_and_energy_steps(
    sc: &Scenario,
    dt: f64,
) -> Result<(u64, u64, u64), ScenarioError> {
    let ramp_s = sc.boundaries.ramp_s;
    if !(ramp_s.is_finite() && ramp_s >= 0.0) {
        return Err(invalid(
            "boundaries.ramp_s",
            ramp_s,
            "must be ≥ 0 s (0: the pressure or velocity is applied as a step)",
        ));
    }
    let energy_every_steps = sc.output.energy_every_steps;
    if energy_every_steps == 0 {
        return Err(invalid(
            "output.energy_every_steps",
            0,
            "must be ≥ 1 (steps between evaluations of the energy budget's volume terms)",
        ));
    }
    let lattice_every = sc.output.lattice_energy_every_steps;
    if lattice_every < 2 {
        return Err(invalid(
            "output.lattice_energy_every_steps",
            lattice_every,
            "must be ≥ 2 (steps between measurements of the lattice energy balance, which \
             measures the two steps before each multiple)",
        ));
    }
    Ok((
        whole_steps("boundaries.ramp_s", (ramp_s / dt).round(), ramp_s)?,
        energy_every_steps,
        lattice_every,
    ))
}
