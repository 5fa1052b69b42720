//! The contact passes' kernels over the pair table: the kinematics of one pair, the
//! vectorised contact law with the few exceptional pairs through the reference [`update`],
//! and the sums per grain (driven over chunks of pairs by `chunks`).

use super::PairTable;
use crate::dem::contact::{
    plastic_rolling, rolling_strength, update, ContactLaw, Kinematics, Outcome,
};
use crate::dem::grains::Grains;

impl PairTable {
    /// Sizes the scratch arrays for the table and gathers the grains into `scratch`.
    pub(super) fn prepare(&mut self, g: &Grains, scratch: &mut Bodies) {
        let m = self.len();
        scratch.fill(g);
        assert!(
            self.grains_needed <= scratch.x.len(),
            "pairs index grains that are gone (the pair list must be rebuilt)"
        );
        let o = &mut self.outcomes;
        for v in [
            &mut o.fx,
            &mut o.fy,
            &mut o.friction_work,
            &mut o.damping_work,
        ] {
            v.resize(m, 0.0);
        }
        o.torque.resize(2 * m, 0.0);
        o.slow.resize(m, false);
    }

    /// The full kinematics of pair `k` (after [`Self::fill_kinematics`]); the effective
    /// mass and the pair diameter are computed for [`update`], which uses them only to set
    /// a contact's dashpots or to start a contact.
    pub(in crate::dem) fn kinematics(&self, k: usize, g: &Grains) -> Kinematics {
        self.motion.at(k, self.ends[k], g)
    }

    /// Advances every contact by `dt` with the kinematics of [`Self::fill_kinematics`],
    /// leaving each pair's force on b, torques and works in `outcomes`, and in
    /// `outcomes.slow` whether its bond broke.
    #[cfg(test)]
    pub(in crate::dem) fn update_contacts(&mut self, law: &ContactLaw, g: &Grains, dt: f64) {
        let m = self.len();
        let mo = std::mem::take(&mut self.motion);
        {
            let (walls, bodies) = (&[][..], &Bodies::default());
            let pass = self.chunk_pass(g, walls, bodies, Some((law, dt)));
            // SAFETY: one range, the whole table.
            unsafe { pass.contacts(0..m, &mo) };
        }
        for k in flagged(&self.outcomes.slow[..m]) {
            self.update_one(k, &mo.at(k, self.ends[k], g), law, dt);
        }
        self.motion = mo;
    }

    /// Adds every pair's force and torque (of the last [`Self::update_contacts`]) to its
    /// grains, −F on a and +F on b. Each grain receives its terms in key order, as a loop
    /// over the pairs in key order would add them (the same sums, bit for bit), but grain
    /// by grain: the sums of different grains no longer wait on one another through
    /// memory. Returns the works of friction and of the dashpots and the bonds broken, as
    /// (grain–grain, grain–wall), and appends the broken pairs to `broken`.
    pub(in crate::dem) fn add_forces(
        &mut self,
        force: &mut [[f64; 2]],
        torque: &mut [f64],
        broken: &mut Vec<usize>,
    ) -> (f64, f64, [u64; 2]) {
        let n = force.len();
        assert!(torque.len() == n && self.grains_needed <= n);
        if self.incidence_start.len() != n + 1 {
            self.index_grains(n);
        }
        let o = &self.outcomes;
        let m = self.len();
        let (fx, fy, tq) = (&o.fx[..m], &o.fy[..m], &o.torque[..2 * m]);
        let (incidence, start) = (&self.incidence, &self.incidence_start);
        let per_grain = |first: usize, force: &mut [[f64; 2]], torque: &mut [f64]| {
            for (j, (f, t)) in force.iter_mut().zip(torque).enumerate() {
                let i = first + j;
                let terms = &incidence[start[i] as usize..start[i + 1] as usize];
                (*f, *t) = add_terms(terms, m, fx, fy, tq, *f, *t);
            }
        };
        // The works in key order (the same sums as one loop over the pairs), in a loop of
        // their own (with the pushes below in it, the accumulators went through the stack:
        // ~13 % of the DEM step in `bench dem`), beside the sums per grain.
        let works = || sum_in_order(&o.friction_work[..m], &o.damping_work[..m]);
        let (_, (friction, viscous)) = rayon::join(
            || crate::dem::for_grain_chunks(force, torque, per_grain),
            works,
        );
        let mut broke = [0u64; 2];
        for k in flagged(&o.slow[..m]) {
            broke[self.ends[k].wall as usize] += 1;
            broken.push(k);
        }
        (friction, viscous, broke)
    }

    /// Builds each grain's list of pairs (a counting sort, stable: key order).
    fn index_grains(&mut self, n: usize) {
        let mut start = vec![0u32; n + 1];
        for e in &self.ends {
            start[e.a as usize + 1] += 1;
            if !e.wall {
                start[e.b as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut next = start.clone();
        let mut incidence = vec![0u32; start[n] as usize];
        for (k, e) in self.ends.iter().enumerate() {
            let sides: &[(u32, u32)] = if e.wall {
                &[(e.a, 0)]
            } else {
                &[(e.a, 0), (e.b, 1)]
            };
            for &(i, side) in sides {
                incidence[next[i as usize] as usize] = 2 * k as u32 + side;
                next[i as usize] += 1;
            }
        }
        self.incidence = incidence;
        self.incidence_start = start;
    }

    /// [`update`] for pair `k`, its outcome stored in `outcomes`.
    pub(super) fn update_one(&mut self, k: usize, kin: &Kinematics, law: &ContactLaw, dt: f64) {
        let mut s = self.states.get(k);
        let out: Outcome = update(&mut s, law, kin, dt);
        self.states.set(k, &s);
        let (m, o) = (self.ends.len(), &mut self.outcomes);
        [o.fx[k], o.fy[k]] = out.force_on_b;
        o.torque[k] = out.torque_a;
        o.torque[m + k] = out.torque_b;
        o.friction_work[k] = out.friction_work;
        o.damping_work[k] = out.damping_work;
        o.slow[k] = out.broke;
    }
}

/// The grains' positions, velocities and radii as separate arrays, for the gathers of
/// [`PairTable::fill_kinematics`] (scratch).
#[derive(Clone, Debug, Default)]
pub(in crate::dem) struct Bodies {
    x: Vec<f64>,
    y: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    omega: Vec<f64>,
    radius: Vec<f64>,
}

impl Bodies {
    fn fill(&mut self, g: &Grains) {
        self.x.clear();
        self.x.extend(g.pos.iter().map(|p| p[0]));
        self.y.clear();
        self.y.extend(g.pos.iter().map(|p| p[1]));
        self.vx.clear();
        self.vx.extend(g.vel.iter().map(|v| v[0]));
        self.vy.clear();
        self.vy.extend(g.vel.iter().map(|v| v[1]));
        self.omega.clear();
        self.omega.extend_from_slice(&g.omega);
        self.radius.clear();
        self.radius.extend_from_slice(&g.radius);
    }
}

/// The grain–grain formulas of [`PairTable::fill_kinematics`] for every pair (a kernel of
/// its own so that the outputs are known not to alias: the loop is then vectorised, with
/// gathers).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn grain_pair_kinematics(
    bodies: &Bodies,
    a: &[u32],
    b: &[u32],
    nx: &mut [f64],
    ny: &mut [f64],
    overlap: &mut [f64],
    vn: &mut [f64],
    vt: &mut [f64],
    w_rel: &mut [f64],
    ra_out: &mut [f64],
    rb_out: &mut [f64],
) {
    let m = a.len();
    let (b, nx, ny, overlap) = (&b[..m], &mut nx[..m], &mut ny[..m], &mut overlap[..m]);
    let (vn, vt, w_rel) = (&mut vn[..m], &mut vt[..m], &mut w_rel[..m]);
    let (ra_out, rb_out) = (&mut ra_out[..m], &mut rb_out[..m]);
    let Bodies {
        x,
        y,
        vx,
        vy,
        omega,
        radius,
    } = bodies;
    let n = x.len();
    assert!(y.len() == n && vx.len() == n && vy.len() == n);
    assert!(omega.len() == n && radius.len() == n);
    for k in 0..m {
        let (ia, ib) = (a[k] as usize, b[k] as usize);
        // SAFETY: every index is below the grain count (the caller checks the table's
        // largest index against it), and every array here has that length.
        let at = |v: &[f64], i: usize| unsafe { *v.get_unchecked(i) };
        let (dx, dy) = (at(x, ib) - at(x, ia), at(y, ib) - at(y, ia));
        let (ra, rb, oa, ob) = (at(radius, ia), at(radius, ib), at(omega, ia), at(omega, ib));
        let dist = (dx * dx + dy * dy).sqrt();
        let inv = 1.0 / dist;
        let n = [dx * inv, dy * inv];
        let vpa = [at(vx, ia) - oa * ra * n[1], at(vy, ia) + oa * ra * n[0]];
        let vpb = [at(vx, ib) + ob * rb * n[1], at(vy, ib) - ob * rb * n[0]];
        let vrel = [vpb[0] - vpa[0], vpb[1] - vpa[1]];
        nx[k] = n[0];
        ny[k] = n[1];
        overlap[k] = ra + rb - dist;
        vn[k] = vrel[0] * n[0] + vrel[1] * n[1];
        vt[k] = -vrel[0] * n[1] + vrel[1] * n[0];
        w_rel[k] = ob - oa;
        ra_out[k] = ra;
        rb_out[k] = rb;
    }
}

/// What [`contact_kernel`] reads of each pair: its kinematics and the parts of its state
/// that the fast path leaves unchanged.
pub(super) struct ContactInput<'a> {
    pub(super) overlap: &'a [f64],
    pub(super) vn: &'a [f64],
    pub(super) vt: &'a [f64],
    pub(super) w_rel: &'a [f64],
    pub(super) nx: &'a [f64],
    pub(super) ny: &'a [f64],
    pub(super) ra: &'a [f64],
    pub(super) rb: &'a [f64],
    pub(super) held: HeldState<'a>,
}

/// The contact law's constants for [`contact_kernel`]: tan φ, whether the dashpots are on,
/// the rolling strengths (η_c, η) if any, and the DEM step Δt (s).
#[derive(Clone, Copy)]
pub(super) struct LawConstants {
    pub(super) tan_phi: f64,
    pub(super) damped: bool,
    pub(super) rolling_strengths: Option<[f64; 2]>,
    pub(super) dt: f64,
}

/// What [`contact_kernel`] writes for each pair, mirroring [`ContactInput`]: the state it
/// carries over (shear force, normal force, moment, the cumulative friction and damping
/// energies) and the substep's outputs (force on b, torques on a and b, the friction and
/// damping work, and whether the pair leaves the fast path).
pub(super) struct ContactOutput<'a> {
    pub(super) fs: &'a mut [f64],
    pub(super) normal_force: &'a mut [f64],
    pub(super) moment: &'a mut [f64],
    pub(super) friction_energy: &'a mut [f64],
    pub(super) damping_energy: &'a mut [f64],
    pub(super) fx: &'a mut [f64],
    pub(super) fy: &'a mut [f64],
    pub(super) torque_a: &'a mut [f64],
    pub(super) torque_b: &'a mut [f64],
    pub(super) friction_work: &'a mut [f64],
    pub(super) damping_work: &'a mut [f64],
    pub(super) slow: &'a mut [bool],
}

/// The parts of the pairs' states that the fast path of the contact law reads and leaves
/// unchanged.
#[derive(Clone, Copy)]
pub(super) struct HeldState<'a> {
    pub(super) active: &'a [bool],
    pub(super) bonded: &'a [bool],
    pub(super) kn: &'a [f64],
    pub(super) ks: &'a [f64],
    pub(super) cn: &'a [f64],
    pub(super) cs: &'a [f64],
    pub(super) overlap0: &'a [f64],
    pub(super) kr: &'a [f64],
    pub(super) dash_n: &'a [f64],
    pub(super) dash_t: &'a [f64],
}

impl HeldState<'_> {
    pub(super) fn range(&self, r: std::ops::Range<usize>) -> HeldState<'_> {
        HeldState {
            active: &self.active[r.clone()],
            bonded: &self.bonded[r.clone()],
            kn: &self.kn[r.clone()],
            ks: &self.ks[r.clone()],
            cn: &self.cn[r.clone()],
            cs: &self.cs[r.clone()],
            overlap0: &self.overlap0[r.clone()],
            kr: &self.kr[r.clone()],
            dash_n: &self.dash_n[r.clone()],
            dash_t: &self.dash_t[r],
        }
    }
}

/// Pairs per block of [`contact_kernel`].
const CONTACT_BLOCK: usize = 128;

/// The branches of [`update`] as selects, for every pair (a kernel of its own so that the
/// outputs are known not to alias, and the loop is vectorised). A pair is left to `update`
/// (`slow`) when its contact starts (inactive and touching), is lost (frictional and
/// separated), breaks (in tension or in shear) or has its dashpots still to set; its state
/// is then left as it was and its outputs are 0. An inactive pair that does not touch gives
/// nothing and keeps its state, as in `update`.
#[inline(never)]
pub(super) fn contact_kernel(
    input: &ContactInput<'_>,
    law: &LawConstants,
    output: ContactOutput<'_>,
) {
    let LawConstants {
        tan_phi,
        damped,
        rolling_strengths,
        dt,
    } = *law;
    let ContactOutput {
        fs,
        normal_force,
        moment,
        friction_energy,
        damping_energy,
        fx,
        fy,
        torque_a,
        torque_b,
        friction_work,
        damping_work,
        slow,
    } = output;
    let m = fs.len();
    let ContactInput {
        overlap,
        vn,
        vt,
        w_rel,
        nx,
        ny,
        ra,
        rb,
        held:
            HeldState {
                active,
                bonded,
                kn,
                ks,
                cn,
                cs,
                overlap0,
                kr,
                dash_n,
                dash_t,
            },
    } = *input;
    let (overlap, vn, vt, w_rel) = (&overlap[..m], &vn[..m], &vt[..m], &w_rel[..m]);
    let (nx, ny, ra, rb) = (&nx[..m], &ny[..m], &ra[..m], &rb[..m]);
    let (active, bonded, kn, ks) = (&active[..m], &bonded[..m], &kn[..m], &ks[..m]);
    let (cn, cs, overlap0, kr) = (&cn[..m], &cs[..m], &overlap0[..m], &kr[..m]);
    let (dash_n, dash_t) = (&dash_n[..m], &dash_t[..m]);
    let (normal_force, moment) = (&mut normal_force[..m], &mut moment[..m]);
    let (friction_energy, damping_energy) = (&mut friction_energy[..m], &mut damping_energy[..m]);
    let (fx, fy, torque_a, torque_b) = (
        &mut fx[..m],
        &mut fy[..m],
        &mut torque_a[..m],
        &mut torque_b[..m],
    );
    let (friction_work, damping_work) = (&mut friction_work[..m], &mut damping_work[..m]);
    let slow = &mut slow[..m];
    // Blocks of pairs whose outputs go to local arrays first: no output can alias an
    // input (or another output), so the loop vectorises; then each output is copied out.
    let mut o = [[0.0; CONTACT_BLOCK]; 11];
    let mut o_slow = [false; CONTACT_BLOCK];
    let mut k0 = 0;
    while k0 < m {
        let len = CONTACT_BLOCK.min(m - k0);
        {
            let [o_fs, o_normal_force, o_moment, o_friction_energy, o_damping_energy, o_fx, o_fy, o_torque_a, o_torque_b, o_friction_work, o_damping_work] =
                &mut o;
            for j in 0..len {
                let k = k0 + j;
                let (act, bnd) = (active[k], bonded[k]);
                let delta = overlap[k] - overlap0[k];
                let fn_el = kn[k] * delta;
                let fs1 = fs[k] - ks[k] * vt[k] * dt;
                let lost = !bnd & (delta < 0.0);
                let broke_n = bnd & (fn_el < -cn[k]);
                let broke_s = bnd & (fs1.abs() > cs[k] + fn_el * tan_phi);
                let unset = damped & (dash_n[k] == 0.0);
                let starts = !act & (overlap[k] > 0.0);
                let left = starts | (act & (lost | broke_n | broke_s | unset));
                let fast = act & !left;
                let (cn_d, ct_d) = (dash_n[k], dash_t[k]);
                let fn_tot = fn_el - cn_d * vn[k];
                let ft_tot = fs1 - ct_d * vt[k];
                let dp = cn_d * vn[k] * vn[k];
                // Coulomb (frictional contacts): the whole tangential force is bounded by μ times
                // the whole compressive normal force.
                let limit = fn_tot.max(0.0) * tan_phi;
                let slides = !bnd & (ft_tot.abs() > limit);
                let slid = (fs1.abs() - limit).max(0.0) / ks[k];
                let fw = if slides { limit * slid } else { 0.0 };
                let fs2 = if slides { limit.copysign(ft_tot) } else { fs1 };
                let ft2 = if slides { fs2 } else { ft_tot };
                let dp2 = if slides {
                    dp
                } else {
                    dp + ct_d * vt[k] * vt[k]
                };
                let dw = dp2 * dt;
                let ta = -ra[k] * ft2;
                let tb = -rb[k] * ft2;
                let rolls = bnd & (kr[k] > 0.0);
                let mom = if rolls {
                    moment[k] - kr[k] * w_rel[k] * dt
                } else {
                    moment[k]
                };
                // A rolling strength (off in the paper's law: the branch is loop-invariant).
                let (mom, fw_roll) = match rolling_strengths {
                    Some(eta) if rolls => plastic_rolling(
                        mom,
                        rolling_strength(eta, cn[k], ra[k], rb[k], fn_el),
                        kr[k],
                    ),
                    _ => (mom, 0.0),
                };
                let (ta, tb) = if rolls {
                    (ta - mom, tb + mom)
                } else {
                    (ta, tb)
                };
                o_fs[j] = if fast { fs2 } else { fs[k] };
                o_normal_force[j] = if fast { fn_el } else { normal_force[k] };
                o_moment[j] = if fast { mom } else { moment[k] };
                o_friction_energy[j] = if fast {
                    friction_energy[k] + fw + fw_roll
                } else {
                    friction_energy[k]
                };
                o_damping_energy[j] = if fast {
                    damping_energy[k] + dw
                } else {
                    damping_energy[k]
                };
                o_fx[j] = if fast {
                    fn_tot * nx[k] - ft2 * ny[k]
                } else {
                    0.0
                };
                o_fy[j] = if fast {
                    fn_tot * ny[k] + ft2 * nx[k]
                } else {
                    0.0
                };
                o_torque_a[j] = if fast { ta } else { 0.0 };
                o_torque_b[j] = if fast { tb } else { 0.0 };
                o_friction_work[j] = if fast { fw + fw_roll } else { 0.0 };
                o_damping_work[j] = if fast { dw } else { 0.0 };
                o_slow[j] = left;
            }
        }
        let targets: [&mut [f64]; 11] = [
            &mut fs[k0..k0 + len],
            &mut normal_force[k0..k0 + len],
            &mut moment[k0..k0 + len],
            &mut friction_energy[k0..k0 + len],
            &mut damping_energy[k0..k0 + len],
            &mut fx[k0..k0 + len],
            &mut fy[k0..k0 + len],
            &mut torque_a[k0..k0 + len],
            &mut torque_b[k0..k0 + len],
            &mut friction_work[k0..k0 + len],
            &mut damping_work[k0..k0 + len],
        ];
        for (t, v) in targets.into_iter().zip(&o) {
            t.copy_from_slice(&v[..len]);
        }
        slow[k0..k0 + len].copy_from_slice(&o_slow[..len]);
        k0 += len;
    }
}

/// Σ a and Σ b, each summed in index order (two independent chains, kept in registers).
#[inline(never)]
fn sum_in_order(a: &[f64], b: &[f64]) -> (f64, f64) {
    let mut s = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        s.0 += x;
        s.1 += y;
    }
    s
}

/// The indices of the set flags, in order. Set flags are rare: the flags are scanned a
/// block at a time.
pub(super) fn flagged(flags: &[bool]) -> Vec<usize> {
    const BLOCK: usize = 64;
    let mut out = Vec::new();
    for (b, block) in flags.chunks(BLOCK).enumerate() {
        if block.iter().fold(false, |x, &s| x | s) {
            out.extend(
                (0..block.len())
                    .filter(|&j| block[j])
                    .map(|j| b * BLOCK + j),
            );
        }
    }
    out
}

/// `f`, `t` plus the forces and torques of a grain's pairs (`terms`: 2 × pair + side, in
/// key order): −F on a, +F on b.
#[inline(always)]
fn add_terms(
    terms: &[u32],
    m: usize,
    fx: &[f64],
    fy: &[f64],
    tq: &[f64],
    mut f: [f64; 2],
    mut t: f64,
) -> ([f64; 2], f64) {
    for &c in terms {
        let p = (c >> 1) as usize;
        // ±1 from the side's bit, without a branch (the sides alternate at random);
        // x + (−1)·F is x − F exactly.
        let side = (c & 1) as u64;
        let sign = f64::from_bits(1f64.to_bits() | ((side ^ 1) << 63));
        f = [f[0] + sign * fx[p], f[1] + sign * fy[p]];
        t += tq[p + side as usize * m];
    }
    (f, t)
}
