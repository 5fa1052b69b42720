//! A frozen flow field, as a diagnostic (`grains.freeze_hydrodynamic_forces_s`): from the
//! freeze on, each grain keeps the means, over the window before it, of the force and
//! torque the fluid gives it at rest and of its linear damping β, so a grain moving through
//! the frozen field feels F − β v, and the fluid no longer answers the grains' motion. One
//! step's force is not held: it carries the remap impulses and the acoustic waves of that
//! step, which held for good would load a grain far beyond its steady drag.

use super::Coupling;
use crate::dem::Dem;
use std::collections::BTreeMap;

/// Length of the averaging window before the freeze, s.
pub const HOLD_WINDOW_S: f64 = 0.1;

/// Where a run stands against the freeze.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FreezePhase {
    /// Before the averaging window (or no freeze asked): the coupling as usual.
    Coupled,
    /// Inside the window: coupled, and the applied forces are summed.
    Averaging,
    /// From the freeze on: the mean forces held, no fluid damping.
    Frozen,
}

impl FreezePhase {
    /// The phase at time `t_s` for a freeze at `freeze_s` (None: no freeze).
    pub fn at(t_s: f64, freeze_s: Option<f64>) -> Self {
        match freeze_s {
            Some(f) if t_s >= f => FreezePhase::Frozen,
            Some(f) if t_s >= f - HOLD_WINDOW_S => FreezePhase::Averaging,
            _ => FreezePhase::Coupled,
        }
    }
}

/// One grain's sums over the window.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct WindowSums {
    /// Handed force (N/m) and torque (N).
    force: [f64; 2],
    torque: f64,
    /// Self-damping [β_xx, β_xy, β_yy, β_r].
    damping: [f64; 4],
    steps: u64,
}

/// The sums of each grain's handed force, torque and damping over the window, by grain id.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct HeldForces {
    sums: BTreeMap<u32, WindowSums>,
    /// The mean forces are on the grains (the freeze has begun).
    pub applied: bool,
}

impl Coupling {
    /// Adds this step's handed force and torque (the fluid's force at the grain held at
    /// rest: the links' force plus the self-damping term β V) and the self-damping β to
    /// the window's sums.
    pub fn sum_held_forces(&mut self, dem: &Dem) {
        let g = &dem.grains;
        for k in 0..g.len() {
            let e = self.held.sums.entry(g.id[k]).or_default();
            e.force[0] += g.ext_force[k][0];
            e.force[1] += g.ext_force[k][1];
            e.torque += g.ext_torque[k];
            for (s, b) in e.damping.iter_mut().zip(g.ext_damping[k]) {
                *s += b;
            }
            e.steps += 1;
        }
    }

    /// At the first frozen step: each grain gets its window means (its present ones if it
    /// had none); later steps leave them as they are.
    pub fn hold_forces(&mut self, dem: &mut Dem) {
        if self.held.applied {
            return;
        }
        for k in 0..dem.grains.len() {
            if let Some(s) = self.held.sums.get(&dem.grains.id[k]) {
                let n = s.steps as f64;
                dem.set_external(k, [s.force[0] / n, s.force[1] / n], s.torque / n);
                dem.set_damping(k, s.damping.map(|b| b / n));
            }
        }
        self.held.applied = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_follow_the_window() {
        assert_eq!(FreezePhase::at(1.0, None), FreezePhase::Coupled);
        assert_eq!(FreezePhase::at(0.35, Some(0.5)), FreezePhase::Coupled);
        assert_eq!(FreezePhase::at(0.45, Some(0.5)), FreezePhase::Averaging);
        assert_eq!(FreezePhase::at(0.5, Some(0.5)), FreezePhase::Frozen);
    }
}
