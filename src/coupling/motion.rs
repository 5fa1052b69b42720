//! The grain motion the fluid sees: the grains' mean motion over the last fluid step, by
//! default without its odd–even component ([`FluidVelocity`]), optionally low-pass
//! filtered, with the history it needs kept aligned with the grains.

use super::Coupling;
use crate::dem::Grains;

/// Per-grain motions: velocities (m/s) and angular velocities (rad/s).
pub(super) type Motions = (Vec<[f64; 2]>, Vec<f64>);

/// `m` renumbered after a removal for the `n` grains left (`mapping`: each old index to
/// its new one, none for a removed grain); None when `m` has not one entry per old grain.
pub(super) fn renumbered(m: &Motions, mapping: &[Option<usize>], n: usize) -> Option<Motions> {
    if m.0.len() != mapping.len() {
        return None;
    }
    let mut kept = (vec![[0.0; 2]; n], vec![0.0; n]);
    for (k, i) in mapping.iter().enumerate() {
        if let Some(i) = *i {
            kept.0[i] = m.0[k];
            kept.1[i] = m.1[k];
        }
    }
    Some(kept)
}

/// Which grain motion the links' moving term carries (and I_G pairs with the force).
///
/// Why not simply the last step's mean: a fluid node in a one-node layer (between a grain
/// and a wall, or two grains) whose neighbours above and below are all solid has every
/// population moving along y bounced back each step, and the collision conserves momentum,
/// so its momentum along y just flips sign each step: an odd–even mode that nothing in the
/// fluid damps. The moving term of a grain whose step mean alternates pumps that mode,
/// whose force on the grain makes its step mean alternate in turn (measured at r_h = 0.8 r:
/// ×1.34 per 100 steps, until the run stops at Ma 0.3; docs/validation.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FluidVelocity {
    /// The grain's mean velocity over the last fluid step, V̄₁ = ΔX/Δt (and Δθ/Δt).
    StepMean,
    /// ¾ V̄₁ + ½ V̄₂ − ¼ V̄₃ over the last three step means (newest first): no component at
    /// the odd–even frequency (¾ − ½ − ¼ = 0), so that loop is open, and the same timing
    /// as V̄₁ for smooth motion (weights summing to 1 with zero first moment about V̄₁:
    /// ½ − 2·¼ = 0), so it adds no lag to the coupling, unlike the plain mean of two steps
    /// (measured: a settling grain's velocity after 900 steps differs from `step_mean`'s by
    /// 6e-6 relative, where the two-step mean made it fall 0.74 % less far). A jump in
    /// velocity is seen as ¾, 1¼, then 1 of it.
    #[default]
    OddEvenFiltered,
}

/// Which hydrodynamic force the grains receive for the DEM substeps of a fluid step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HydroForce {
    /// The momentum exchanged in the last fluid step.
    #[default]
    Step,
    /// The mean of the last two fluid steps' forces and torques, as the paper's engine
    /// (YADE `HydrodynamicsLawLBM`) hands them to its grains: no component at the odd–even
    /// frequency, half a step of lag. Momentum is still handed over in full, half a step
    /// late (the sum over the steps telescopes).
    TwoStepMean,
}

impl Coupling {
    /// The motion the fluid sees for each grain: its mean velocity and angular velocity over
    /// the last fluid step, (X − X_prev)/Δt and (θ − θ_prev)/Δt, when the grains are the
    /// same as at the last remap; their instantaneous velocities otherwise (first remap, a
    /// grain removed). Why the mean: the work of the hydrodynamic force held over the DEM
    /// substeps is F·ΔX = F·V̄ Δt, so the power I_G the fluid gives is the power the grains
    /// receive; and the DEM substeps resolve bond vibrations much faster than a fluid step,
    /// which a velocity sampled at the end of the substeps would alias (measured: a bonded
    /// assembly under a sliding lid diverged with the sampled velocity).
    fn step_mean_motion(&self, grains: &Grains) -> Motions {
        let dt = self.units.dt;
        if self.last.0 == grains.id {
            let v = grains
                .pos
                .iter()
                .zip(&self.last.1)
                .map(|(p, q)| [(p[0] - q[0]) / dt, (p[1] - q[1]) / dt])
                .collect();
            let w = grains
                .theta
                .iter()
                .zip(&self.last.2)
                .map(|(a, b)| (a - b) / dt)
                .collect();
            (v, w)
        } else {
            (grains.vel.clone(), grains.omega.clone())
        }
    }

    /// The motion the fluid sees at this remap (see [`FluidVelocity`] and
    /// `velocity_filter`); updates the step-mean history, the motion of the last two remaps
    /// and the grains' positions at the last remap.
    pub(super) fn update_motion(&mut self, grains: &Grains) {
        let (mut v_si, mut w_si) = self.step_mean_motion(grains);
        let same_grains = self.last.0 == grains.id;
        let step_mean = (v_si.clone(), w_si.clone());
        let [m2, m3] = &self.step_means;
        if self.fluid_velocity == FluidVelocity::OddEvenFiltered
            && same_grains
            && m2.0.len() == v_si.len()
            && m3.0.len() == v_si.len()
        {
            let mix = |a: f64, b: f64, c: f64| 0.75 * a + 0.5 * b - 0.25 * c;
            for (k, (v, w)) in v_si.iter_mut().zip(w_si.iter_mut()).enumerate() {
                let (b, c) = (m2.0[k], m3.0[k]);
                *v = [mix(v[0], b[0], c[0]), mix(v[1], b[1], c[1])];
                *w = mix(*w, m2.1[k], m3.1[k]);
            }
        }
        // The history stays aligned with the grains: when they changed, `step_mean` holds
        // their current velocities and the older mean is forgotten.
        let older = std::mem::replace(&mut self.step_means[0], step_mean);
        self.step_means[1] = if same_grains {
            older
        } else {
            Default::default()
        };
        // Optional low-pass filter of the motion the fluid sees (see `velocity_filter`).
        let a = self.velocity_filter;
        if a < 1.0 && self.motion.0.len() == v_si.len() && same_grains {
            for (k, (v, w)) in v_si.iter_mut().zip(w_si.iter_mut()).enumerate() {
                let (pv, pw) = (self.motion.0[k], self.motion.1[k]);
                *v = [pv[0] + a * (v[0] - pv[0]), pv[1] + a * (v[1] - pv[1])];
                *w = pw + a * (*w - pw);
            }
        }
        let prev = std::mem::replace(&mut self.motion, (v_si, w_si));
        self.prev_motion = if same_grains {
            prev
        } else {
            self.motion.clone()
        };
        self.last = (grains.id.clone(), grains.pos.clone(), grains.theta.clone());
    }

    /// Whether the grains were at rest, as the fluid saw them, at this remap and the last.
    pub(super) fn seen_at_rest(&self) -> bool {
        let at_rest = |m: &Motions| {
            m.0.iter().all(|v| v[0] == 0.0 && v[1] == 0.0) && m.1.iter().all(|&w| w == 0.0)
        };
        at_rest(&self.motion) && at_rest(&self.prev_motion)
    }
}
