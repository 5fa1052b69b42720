//! The contact law between two grains, or a grain and a wall (docs/science.md §2; Cundall &
//! Strack 1979), composed of independent parts:
//!
//! * **normal spring**: F_n = k_n (δ − δ₀), δ the overlap, δ₀ the overlap at which the
//!   contact carries no force (0 for a contact made by touching; the separation at bonding
//!   for a bond, so bonds are stress-free);
//! * **tangential spring**, incremental: F_s ← F_s − k_s v_t Δt (v_t the relative tangential
//!   velocity at the contact point);
//! * **Mohr–Coulomb limit**: |F_s| ≤ C_s + F_n tan φ_c (F_n > 0 in compression); for a
//!   frictional contact with dashpots the bound applies to the whole tangential force and
//!   the whole normal force (a sliding contact carries exactly μ F_n, as in rigid-body
//!   impact theory);
//! * **brittle cohesion**: a bond holds tension down to F_n = −C_n; when |F_s| exceeds its
//!   limit or F_n falls below −C_n it breaks for good (C_n = C_s = 0). A frictional contact
//!   whose normal force would be tensile is lost (removed); contacts made later are never
//!   cohesive;
//! * **viscous damping** (optional, off by default): dashpots c = 2ζ√(m* k) in the normal
//!   and tangential directions, ζ from the normal restitution coefficient e of a linear
//!   spring–dashpot, ζ = −ln e / √(π² + ln² e). Bond failure is decided on the elastic
//!   forces alone.
//!
//! Per-contact parameters follow the paper's size-normalised form with the pair diameter
//! d_ij = 2 d_i d_j/(d_i + d_j) (d_i for a grain–wall contact): k_n = (k_n/d) d_ij,
//! k_s = (k_s/k_n) k_n, C_n = (C_n/d) d_ij, C_s = (C_s/d) d_ij. Each contact counts the
//! energy it dissipates by friction (sliding) and by the dashpots.

/// The contact law's parameters (per metre of depth).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// k_n / d, N/m² (paper: 150·10⁶).
    pub kn_per_d: f64,
    /// k_s / k_n (paper: 0.4).
    pub ks_over_kn: f64,
    /// tan φ_c (paper: φ_c = 20°).
    pub tan_friction: f64,
    /// C_n / d, N/m.
    pub cohesion_n_per_d: f64,
    /// C_s / d, N/m.
    pub cohesion_s_per_d: f64,
    /// Damping ratio ζ of the dashpots (0 = none).
    pub damping_ratio: f64,
    /// Rolling stiffness of a bond, k_r = ratio × k_s × (d_ij/2)², resisting the relative
    /// rotation of bonded grains until the bond breaks (0 = none: the paper's law, in which
    /// bonded grains roll freely about each other).
    #[serde(default)]
    pub bond_rolling_ratio: f64,
    /// Rolling strength of a bond as a rolling cohesion, η_c: its moment is capped at
    /// η_c C_n d_ij/2, beyond which the bonded grains roll plastically and the bond holds
    /// (erosim's choice: neither the paper's law nor YADE's). None: no such cap.
    #[serde(default)]
    pub bond_rolling_strength: Option<f64>,
    /// YADE's `etaRoll` (`Law2_ScGeom6D_CohFrictPhys_CohesionMoment`): the bond's moment is
    /// capped at η min(r_a, r_b) |F_n|. None (YADE's −1): no such cap.
    #[serde(default)]
    pub bond_rolling_eta: Option<f64>,
    /// [C_n/d, C_s/d] of grain–wall bonds, N/m; None: those of grain–grain bonds (the
    /// paper's case).
    #[serde(default)]
    pub wall_cohesion_per_d: Option<[f64; 2]>,
}

impl ContactLaw {
    /// [η_c, η] of the bond's rolling strength ([`rolling_strength`]; an unset one 0), or
    /// None when neither is set (an elastic moment without limit).
    #[inline(always)]
    pub fn rolling_strengths(&self) -> Option<[f64; 2]> {
        match (self.bond_rolling_strength, self.bond_rolling_eta) {
            (None, None) => None,
            (c, e) => Some([c.unwrap_or(0.0), e.unwrap_or(0.0)]),
        }
    }

    /// The law of a grain–wall bond: this one with the wall cohesions, where set.
    pub fn for_wall(&self) -> ContactLaw {
        match self.wall_cohesion_per_d {
            Some([cn, cs]) => ContactLaw {
                cohesion_n_per_d: cn,
                cohesion_s_per_d: cs,
                ..*self
            },
            None => *self,
        }
    }

    /// The paper's Table 1 values with cohesion C/d (N/m), no damping.
    pub fn paper(cohesion_per_d: f64) -> Self {
        ContactLaw {
            kn_per_d: 150e6,
            ks_over_kn: 0.4,
            tan_friction: 20f64.to_radians().tan(),
            cohesion_n_per_d: cohesion_per_d,
            cohesion_s_per_d: cohesion_per_d,
            damping_ratio: 0.0,
            bond_rolling_ratio: 0.0,
            bond_rolling_strength: None,
            bond_rolling_eta: None,
            wall_cohesion_per_d: None,
        }
    }

    /// ζ for a normal restitution coefficient e ∈ (0, 1] (linear spring–dashpot).
    pub fn damping_ratio_for_restitution(e: f64) -> f64 {
        if e >= 1.0 {
            0.0
        } else {
            let l = e.ln();
            -l / (std::f64::consts::PI * std::f64::consts::PI + l * l).sqrt()
        }
    }

    /// Normal and tangential stiffness for pair diameter `d_ij`, N/m per metre of depth.
    pub fn stiffness(&self, d_ij: f64) -> (f64, f64) {
        let kn = self.kn_per_d * d_ij;
        (kn, self.ks_over_kn * kn)
    }
}

/// Pair diameter d_ij = 2 d_i d_j / (d_i + d_j).
pub fn pair_diameter(d_i: f64, d_j: f64) -> f64 {
    2.0 * d_i * d_j / (d_i + d_j)
}

/// The state a contact carries from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactState {
    /// The grains touch (or are bonded).
    pub active: bool,
    /// Cohesive and not yet broken.
    pub bonded: bool,
    pub kn: f64,
    pub ks: f64,
    /// Tensile strength C_n (0 once broken), N/m.
    pub cn: f64,
    /// Shear cohesion C_s (0 once broken), N/m.
    pub cs: f64,
    /// Overlap at zero normal force δ₀, m.
    pub overlap0: f64,
    /// Elastic tangential force along t, N/m.
    pub fs: f64,
    /// Elastic normal force of the last update, N/m (> 0 compression).
    pub normal_force: f64,
    /// Rolling stiffness of the bond, N·m/rad per metre of depth (0: none, or broken).
    #[serde(default)]
    pub kr: f64,
    /// Elastic rolling moment on b (on a: the opposite), N·m/m.
    #[serde(default)]
    pub moment: f64,
    /// Dashpot coefficients 2ζ√(m* k_n), 2ζ√(m* k_s) of this contact, N·s/m per metre
    /// (0 until the first update with dashpots computes them: they are constant while the
    /// contact lasts).
    #[serde(default)]
    pub dashpots: [f64; 2],
    /// Energy dissipated by sliding so far, J/m.
    pub friction_energy: f64,
    /// Energy dissipated by the dashpots so far, J/m.
    pub damping_energy: f64,
}

impl ContactState {
    /// A stress-free bond at the current overlap (negative for a gap).
    pub fn bond(law: &ContactLaw, d_ij: f64, overlap: f64) -> Self {
        let (kn, ks) = law.stiffness(d_ij);
        ContactState {
            active: true,
            bonded: true,
            kn,
            ks,
            kr: law.bond_rolling_ratio * ks * 0.25 * d_ij * d_ij,
            cn: law.cohesion_n_per_d * d_ij,
            cs: law.cohesion_s_per_d * d_ij,
            overlap0: overlap,
            ..Default::default()
        }
    }

    /// Elastic energy stored in the springs, J/m.
    pub fn elastic_energy(&self) -> f64 {
        if !self.active {
            return 0.0;
        }
        0.5 * self.normal_force * self.normal_force / self.kn
            + if self.ks > 0.0 {
                0.5 * self.fs * self.fs / self.ks
            } else {
                0.0
            }
            + if self.kr > 0.0 {
                0.5 * self.moment * self.moment / self.kr
            } else {
                0.0
            }
    }
}

/// Relative kinematics of a contact: unit normal n (from grain a to b), overlap, the
/// velocity of b's contact point relative to a's along n and along t = (−n_y, n_x), the
/// branch lengths (0 for a wall), the effective mass and the pair diameter (used when the
/// contact is created).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    pub normal: [f64; 2],
    pub overlap: f64,
    pub vn: f64,
    pub vt: f64,
    pub branch_a: f64,
    pub branch_b: f64,
    pub m_eff: f64,
    pub d_ij: f64,
    /// ω_b − ω_a (a wall does not rotate), rad/s.
    pub w_rel: f64,
}

/// What one update of a contact produces.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// Force on b (on a: the opposite), N/m.
    pub force_on_b: [f64; 2],
    /// Torque on a and on b, N.
    pub torque_a: f64,
    pub torque_b: f64,
    pub friction_work: f64,
    pub damping_work: f64,
    /// The bond broke during this update.
    pub broke: bool,
}

/// Advances a contact by one step of length `dt`.
#[inline(always)]
pub fn update(s: &mut ContactState, law: &ContactLaw, k: &Kinematics, dt: f64) -> Outcome {
    let (ra, rb, m_eff, d_ij) = (k.branch_a, k.branch_b, k.m_eff, k.d_ij);
    let mut out = Outcome::default();
    if !s.active {
        if k.overlap <= 0.0 {
            return out;
        }
        let (kn, ks) = law.stiffness(d_ij);
        *s = ContactState {
            active: true,
            kn,
            ks,
            friction_energy: s.friction_energy,
            damping_energy: s.damping_energy,
            ..Default::default()
        };
    }
    let delta = k.overlap - s.overlap0;
    if !s.bonded && delta < 0.0 {
        lose(s);
        return out;
    }
    let fn_el = s.kn * delta;
    if s.bonded && fn_el < -s.cn {
        out.broke = true;
        lose(s);
        return out;
    }
    let mut fs = s.fs - s.ks * k.vt * dt;
    // Bond failure is decided on the elastic forces.
    if s.bonded && fs.abs() > s.cs + fn_el * law.tan_friction {
        out.broke = true;
        s.bonded = false;
        s.cn = 0.0;
        s.cs = 0.0;
        s.kr = 0.0;
        s.moment = 0.0;
        if fn_el < 0.0 {
            lose(s);
            return out;
        }
    }
    if law.damping_ratio > 0.0 && s.dashpots[0] == 0.0 {
        s.dashpots = [
            2.0 * law.damping_ratio * (m_eff * s.kn).sqrt(),
            2.0 * law.damping_ratio * (m_eff * s.ks).sqrt(),
        ];
    }
    let [cn_d, ct_d] = s.dashpots;
    let fn_tot = fn_el - cn_d * k.vn;
    let mut ft_tot = fs - ct_d * k.vt;
    let mut damping_power = cn_d * k.vn * k.vn;
    if s.bonded {
        damping_power += ct_d * k.vt * k.vt;
    } else {
        // Coulomb: the whole tangential force (spring + dashpot) is bounded by μ times the
        // whole compressive normal force; a sliding contact carries exactly that bound.
        let limit = fn_tot.max(0.0) * law.tan_friction;
        if ft_tot.abs() > limit {
            let slid = (fs.abs() - limit).max(0.0) / s.ks;
            out.friction_work = limit * slid;
            fs = limit.copysign(ft_tot);
            ft_tot = fs;
        } else {
            damping_power += ct_d * k.vt * k.vt;
        }
    }
    out.damping_work = damping_power * dt;
    s.fs = fs;
    s.normal_force = fn_el;
    s.friction_energy += out.friction_work;
    s.damping_energy += out.damping_work;
    let [nx, ny] = k.normal;
    out.force_on_b = [fn_tot * nx - ft_tot * ny, fn_tot * ny + ft_tot * nx];
    out.torque_a = -ra * ft_tot;
    out.torque_b = -rb * ft_tot;
    if s.bonded && s.kr > 0.0 {
        s.moment -= s.kr * k.w_rel * dt;
        if let Some(eta) = law.rolling_strengths() {
            let cap = rolling_strength(eta, s.cn, ra, rb, fn_el);
            let (moment, work) = plastic_rolling(s.moment, cap, s.kr);
            out.friction_work += work;
            s.friction_energy += work;
            s.moment = moment;
        }
        out.torque_b += s.moment;
        out.torque_a -= s.moment;
    }
    out
}

/// A bond's rolling strength, N·m/m, for the law's [η_c, η] ([`ContactLaw::rolling_strengths`]):
/// the rolling cohesion η_c C_n d_ij/2 plus YADE's η min(r_a, r_b) |F_n|, with d_ij/2 and
/// the radii read off the branch lengths r_a, r_b (a wall's r_b = 0: the grain's r_a).
#[inline(always)]
pub fn rolling_strength(eta: [f64; 2], cn: f64, ra: f64, rb: f64, fn_el: f64) -> f64 {
    let (half_dij, r_min) = if rb > 0.0 {
        (2.0 * ra * rb / (ra + rb), ra.min(rb))
    } else {
        (ra, ra)
    };
    eta[0] * cn * half_dij + eta[1] * r_min * fn_el.abs()
}

/// A bond's trial moment against its rolling strength `cap`: (the moment kept, the work of
/// plastic rolling). Beyond the cap the excess rotation excess/k_r is worked against the
/// cap, as sliding is against the Coulomb bound; within it, (the trial moment, 0).
#[inline(always)]
pub fn plastic_rolling(moment: f64, cap: f64, kr: f64) -> (f64, f64) {
    let excess = moment.abs() - cap;
    if excess > 0.0 {
        (cap.copysign(moment), cap * excess / kr)
    } else {
        (moment, 0.0)
    }
}

fn lose(s: &mut ContactState) {
    *s = ContactState {
        friction_energy: s.friction_energy,
        damping_energy: s.damping_energy,
        ..Default::default()
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bonded_pair() -> (ContactLaw, ContactState) {
        let law = ContactLaw::paper(1.27);
        let d = 4.72e-4;
        (law, ContactState::bond(&law, d, 0.0))
    }

    fn still(overlap: f64) -> Kinematics {
        Kinematics {
            normal: [1.0, 0.0],
            overlap,
            vn: 0.0,
            vt: 0.0,
            branch_a: 1.0,
            branch_b: 1.0,
            m_eff: 1.0,
            d_ij: 4.72e-4,
            w_rel: 0.0,
        }
    }

    /// A bond holds exactly down to F_n = −C_n and breaks strictly beyond (docs/science.md §2).
    #[test]
    fn bond_tension_threshold_is_exact() {
        let (law, s0) = bonded_pair();
        let stretch = |f: f64| -f / s0.kn;
        let mut s = s0;
        let o = update(&mut s, &law, &still(stretch(s0.cn * (1.0 - 1e-9))), 1e-6);
        assert!(!o.broke && s.bonded && s.active);
        assert!((s.normal_force + s0.cn * (1.0 - 1e-9)).abs() < 1e-12 * s0.cn);
        let mut s = s0;
        let o = update(&mut s, &law, &still(stretch(s0.cn * (1.0 + 1e-9))), 1e-6);
        assert!(
            o.broke && !s.active,
            "a bond past −C_n breaks and, in tension, is lost"
        );
    }

    /// Shear: the bond holds while |F_s| ≤ C_s + F_n tan φ, breaks above; after breaking
    /// the contact slides at the frictional limit F_n tan φ.
    #[test]
    fn bond_shear_threshold_is_exact() {
        let (law, s0) = bonded_pair();
        let normal_force = 0.3 * s0.cn;
        let overlap = normal_force / s0.kn;
        let limit = s0.cs + normal_force * law.tan_friction;
        let dt = 1e-6;
        // One update with the tangential displacement that loads F_s to a fraction of the limit.
        let shear = |frac: f64| Kinematics {
            vt: -frac * limit / (s0.ks * dt),
            ..still(overlap)
        };
        let mut s = s0;
        let o = update(&mut s, &law, &shear(1.0 - 1e-9), dt);
        assert!(!o.broke && s.bonded);
        let mut s = s0;
        let o = update(&mut s, &law, &shear(1.0 + 1e-9), dt);
        assert!(o.broke && !s.bonded && s.active && s.cn == 0.0 && s.cs == 0.0);
        assert!(
            (s.fs.abs() - normal_force * law.tan_friction).abs() < 1e-12 * limit,
            "slides at the frictional limit"
        );
        assert!(o.friction_work > 0.0);
    }

    /// A frictional (broken) contact carries no tension: pulled apart it is lost, and a
    /// new contact made later is frictional.
    #[test]
    fn broken_contact_is_frictional() {
        let law = ContactLaw::paper(1.27);
        let mut s = ContactState::default();
        let o = update(&mut s, &law, &still(1e-9), 1e-6);
        assert!(s.active && !s.bonded && s.cn == 0.0 && o.force_on_b[0] > 0.0);
        update(&mut s, &law, &still(-1e-12), 1e-6);
        assert!(!s.active);
    }

    /// A bond with rolling stiffness resists the relative rotation of its grains with the
    /// moment −k_r θ (θ the relative rotation since bonding, integrated exactly for a
    /// constant relative angular velocity), k_r = ratio × k_s (d/2)²; the moment goes with
    /// the bond when it breaks, and without the option there is none (the paper's law).
    #[test]
    fn bond_rolling_moment_resists_relative_rotation() {
        let mut law = ContactLaw::paper(1.27);
        law.bond_rolling_ratio = 1.0;
        let d = 4.72e-4;
        let mut s = ContactState::bond(&law, d, 0.0);
        let kr = s.ks * 0.25 * d * d;
        assert!((s.kr - kr).abs() < 1e-12 * kr);
        let (w, dt, n) = (0.3, 1e-6, 1000);
        let turning = Kinematics {
            w_rel: w,
            ..still(0.0)
        };
        let mut o = Outcome::default();
        for _ in 0..n {
            o = update(&mut s, &law, &turning, dt);
        }
        let expected = -kr * w * dt * n as f64;
        assert!((o.torque_b - expected).abs() < 1e-9 * expected.abs());
        assert!((o.torque_a + expected).abs() < 1e-9 * expected.abs());
        assert!(
            (s.elastic_energy() - 0.5 * expected * expected / kr).abs() < 1e-9 * s.elastic_energy()
        );
        // Broken by tension: no moment left.
        let stretch = Kinematics {
            overlap: -2.0 * s.cn / s.kn,
            ..turning
        };
        let o = update(&mut s, &law, &stretch, dt);
        assert!(o.broke && o.torque_b == 0.0 && s.moment == 0.0);
        // The paper's law: none.
        let plain = ContactLaw::paper(1.27);
        let mut s = ContactState::bond(&plain, d, 0.0);
        let o = update(&mut s, &plain, &turning, dt);
        assert_eq!(o.torque_b, 0.0);
    }

    /// A rolling strength caps the bond's moment and turns the rotation beyond it into
    /// plastic rolling, the bond held: under a steady relative rotation the moment rises as
    /// −k_r θ to the cap and stays there, and the work dissipated is the cap times the
    /// rotation past the elastic limit, θ − M_max/k_r (rigid-plastic, exactly as sliding).
    /// The rolling cohesion gives M_max = η_c C_n d/2; YADE's etaRoll gives η r |F_n|.
    #[test]
    fn bond_rolling_strength_caps_the_moment_and_dissipates_the_rest() {
        let d = 4.72e-4;
        let (w, dt, n) = (0.3, 1e-6, 4000);
        let mut cohesive = ContactLaw::paper(1.27);
        cohesive.bond_rolling_ratio = 1.0;
        cohesive.bond_rolling_strength = Some(0.02);
        let mut frictional = cohesive;
        frictional.bond_rolling_strength = None;
        frictional.bond_rolling_eta = Some(0.1);
        let normal_force = 0.2 * 1.27 * d;
        for (law, overlap) in [(cohesive, 0.0), (frictional, normal_force / (150e6 * d))] {
            let mut s = ContactState::bond(&law, d, 0.0);
            let cap = match law.bond_rolling_strength {
                Some(eta) => eta * s.cn * 0.5 * d,
                None => 0.1 * 0.5 * d * normal_force,
            };
            let turning = Kinematics {
                w_rel: w,
                branch_a: 0.5 * d,
                branch_b: 0.5 * d,
                ..still(overlap)
            };
            assert!(
                s.kr * w * dt * (n as f64) > 2.0 * cap,
                "the rotation passes the cap"
            );
            let mut o = Outcome::default();
            for _ in 0..n {
                o = update(&mut s, &law, &turning, dt);
                assert!(s.moment.abs() <= cap * (1.0 + 1e-12) && s.bonded);
            }
            assert!(
                (o.torque_b + cap).abs() < 1e-9 * cap,
                "at the cap: {:e} {cap:e}",
                o.torque_b
            );
            let plastic = w * dt * n as f64 - cap / s.kr;
            assert!(
                (s.friction_energy - cap * plastic).abs() < 1e-6 * cap * plastic,
                "dissipated {:e}, expected {:e}",
                s.friction_energy,
                cap * plastic
            );
        }
    }

    #[test]
    fn pair_diameter_is_harmonic_mean() {
        assert!((pair_diameter(1.0, 1.0) - 1.0).abs() < 1e-15);
        assert!((pair_diameter(1.0, 3.0) - 1.5).abs() < 1e-15);
    }
}
