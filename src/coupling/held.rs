//! A frozen flow field, as a diagnostic (`grains.freeze_hydrodynamic_forces_s`): from the
//! freeze on, each grain keeps the mean hydrodynamic force and torque it received over
//! the window before it, and the fluid's damping of its motion is gone. One step's force
//! is not held: it carries the remap impulses and the acoustic waves of that step, which
//! held for good would load a grain far beyond its steady drag.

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

/// The sums of each grain's applied force and torque over the window, by grain id.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct HeldForces {
    sums: BTreeMap<u32, ([f64; 2], f64, u64)>,
    /// The mean forces are on the grains (the freeze has begun).
    pub applied: bool,
}

impl Coupling {
    /// Adds the forces the grains received this step to the window's sums.
    pub fn sum_held_forces(&mut self, dem: &Dem) {
        let g = &dem.grains;
        for k in 0..g.len() {
            let e = self.held.sums.entry(g.id[k]).or_insert(([0.0; 2], 0.0, 0));
            e.0[0] += g.ext_force[k][0];
            e.0[1] += g.ext_force[k][1];
            e.1 += g.ext_torque[k];
            e.2 += 1;
        }
    }

    /// At the first frozen step: each grain gets its window mean (its present force if it
    /// had none) and no fluid damping; later steps leave the held forces as they are.
    pub fn hold_forces(&mut self, dem: &mut Dem) {
        if self.held.applied {
            return;
        }
        for k in 0..dem.grains.len() {
            if let Some(&(f, t, n)) = self.held.sums.get(&dem.grains.id[k]) {
                let n = n as f64;
                dem.set_external(k, [f[0] / n, f[1] / n], t / n);
            }
            dem.set_damping(k, [0.0; 4]);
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
