//! The candidate pairs and their contact states, stored as a structure of arrays so that
//! the contact loop runs vectorised: the kinematics of every pair in one pass, then the
//! contact law of every pair whose contact neither starts, breaks, is lost nor sets its
//! dashpots (almost all of them, every step) in a second pass written with selects instead
//! of branches; the few pairs left go through the reference [`update`] one by one. Both
//! paths evaluate the same expressions in the same order, so the results are the same,
//! bit for bit, as [`update`] applied to every pair (tested).

use super::contact::{pair_diameter, update, ContactLaw, ContactState, Kinematics, Outcome};
use super::grains::Grains;
use super::walls::Wall;

/// A candidate pair with its contact state (the interface type: checkpoints store the
/// pairs as a list of these).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Pair {
    pub key: u64,
    /// Index of grain a.
    pub a: u32,
    /// Index of grain b, or of the wall when `wall`.
    pub b: u32,
    pub wall: bool,
    pub state: ContactState,
}

/// Which grains (or grain and wall) a pair joins.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PairEnds {
    pub key: u64,
    pub a: u32,
    /// Grain b, or the wall when `wall`.
    pub b: u32,
    pub wall: bool,
}

/// One array per field of [`ContactState`].
#[derive(Clone, Debug, Default)]
struct States {
    active: Vec<bool>,
    bonded: Vec<bool>,
    kn: Vec<f64>,
    ks: Vec<f64>,
    cn: Vec<f64>,
    cs: Vec<f64>,
    overlap0: Vec<f64>,
    fs: Vec<f64>,
    fn_: Vec<f64>,
    kr: Vec<f64>,
    moment: Vec<f64>,
    dash_n: Vec<f64>,
    dash_t: Vec<f64>,
    friction_energy: Vec<f64>,
    damping_energy: Vec<f64>,
}

impl States {
    fn push(&mut self, s: &ContactState) {
        self.active.push(s.active);
        self.bonded.push(s.bonded);
        self.kn.push(s.kn);
        self.ks.push(s.ks);
        self.cn.push(s.cn);
        self.cs.push(s.cs);
        self.overlap0.push(s.overlap0);
        self.fs.push(s.fs);
        self.fn_.push(s.fn_);
        self.kr.push(s.kr);
        self.moment.push(s.moment);
        self.dash_n.push(s.dashpots[0]);
        self.dash_t.push(s.dashpots[1]);
        self.friction_energy.push(s.friction_energy);
        self.damping_energy.push(s.damping_energy);
    }

    fn get(&self, k: usize) -> ContactState {
        ContactState {
            active: self.active[k],
            bonded: self.bonded[k],
            kn: self.kn[k],
            ks: self.ks[k],
            cn: self.cn[k],
            cs: self.cs[k],
            overlap0: self.overlap0[k],
            fs: self.fs[k],
            fn_: self.fn_[k],
            kr: self.kr[k],
            moment: self.moment[k],
            dashpots: [self.dash_n[k], self.dash_t[k]],
            friction_energy: self.friction_energy[k],
            damping_energy: self.damping_energy[k],
        }
    }

    fn set(&mut self, k: usize, s: &ContactState) {
        self.active[k] = s.active;
        self.bonded[k] = s.bonded;
        self.kn[k] = s.kn;
        self.ks[k] = s.ks;
        self.cn[k] = s.cn;
        self.cs[k] = s.cs;
        self.overlap0[k] = s.overlap0;
        self.fs[k] = s.fs;
        self.fn_[k] = s.fn_;
        self.kr[k] = s.kr;
        self.moment[k] = s.moment;
        self.dash_n[k] = s.dashpots[0];
        self.dash_t[k] = s.dashpots[1];
        self.friction_energy[k] = s.friction_energy;
        self.damping_energy[k] = s.damping_energy;
    }
}

/// The kinematics of every pair at one force evaluation (scratch).
#[derive(Clone, Debug, Default)]
struct Motion {
    nx: Vec<f64>,
    ny: Vec<f64>,
    overlap: Vec<f64>,
    vn: Vec<f64>,
    vt: Vec<f64>,
    w_rel: Vec<f64>,
    /// Branch lengths r_a and r_b (0 for a wall).
    ra: Vec<f64>,
    rb: Vec<f64>,
}

impl Motion {
    /// Every array, in the field order.
    fn arrays(&mut self) -> [&mut Vec<f64>; 8] {
        [
            &mut self.nx,
            &mut self.ny,
            &mut self.overlap,
            &mut self.vn,
            &mut self.vt,
            &mut self.w_rel,
            &mut self.ra,
            &mut self.rb,
        ]
    }
}

/// What the contact law gives each pair at one force evaluation (scratch).
#[derive(Clone, Debug, Default)]
pub(super) struct Outcomes {
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    /// Torques on a (first half) and on b (second half), N.
    pub torque: Vec<f64>,
    pub friction_work: Vec<f64>,
    pub damping_work: Vec<f64>,
    /// Pairs the vectorised pass left to [`update`]; after the pass, whether the bond broke.
    pub slow: Vec<bool>,
}

/// The candidate pairs sorted by key, with their contact states.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "Vec<Pair>", into = "Vec<Pair>")]
pub struct PairTable {
    ends: Vec<PairEnds>,
    /// Grain a and grain b of each pair (grain a again for a wall pair), for the gathers.
    a: Vec<u32>,
    b: Vec<u32>,
    /// Indices of the wall pairs.
    walls: Vec<u32>,
    /// One more than the largest grain index of any pair (0 when there are none).
    grains_needed: usize,
    /// Each grain's pairs in key order, as 2 × pair + side (0: the grain is a, 1: b),
    /// from `incidence_start[i]` to `incidence_start[i + 1]` (built when first needed).
    incidence: Vec<u32>,
    incidence_start: Vec<u32>,
    states: States,
    motion: Motion,
    pub(super) outcomes: Outcomes,
}

impl From<Vec<Pair>> for PairTable {
    fn from(pairs: Vec<Pair>) -> Self {
        let mut t = PairTable::default();
        for p in &pairs {
            t.push(
                PairEnds {
                    key: p.key,
                    a: p.a,
                    b: p.b,
                    wall: p.wall,
                },
                &p.state,
            );
        }
        t
    }
}

impl From<PairTable> for Vec<Pair> {
    fn from(t: PairTable) -> Self {
        t.iter().collect()
    }
}

impl PairTable {
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Appends a pair (keys must be pushed in increasing order).
    pub fn push(&mut self, e: PairEnds, state: &ContactState) {
        debug_assert!(self.ends.last().is_none_or(|l| l.key < e.key));
        if e.wall {
            self.walls.push(self.ends.len() as u32);
        }
        self.a.push(e.a);
        self.b.push(if e.wall { e.a } else { e.b });
        self.incidence_start.clear();
        let top = if e.wall { e.a } else { e.a.max(e.b) };
        self.grains_needed = self.grains_needed.max(top as usize + 1);
        self.ends.push(e);
        self.states.push(state);
    }

    pub fn ends(&self) -> &[PairEnds] {
        &self.ends
    }

    pub fn state(&self, k: usize) -> ContactState {
        self.states.get(k)
    }

    pub fn set_state(&mut self, k: usize, s: &ContactState) {
        self.states.set(k, s);
    }

    /// Every pair with its state, in key order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Pair> + '_ {
        (0..self.len()).map(|k| self.pair(k))
    }

    pub fn pair(&self, k: usize) -> Pair {
        let e = self.ends[k];
        Pair {
            key: e.key,
            a: e.a,
            b: e.b,
            wall: e.wall,
            state: self.states.get(k),
        }
    }

    pub fn is_active(&self, k: usize) -> bool {
        self.states.active[k]
    }

    pub fn is_bonded(&self, k: usize) -> bool {
        self.states.bonded[k]
    }

    /// Fills the kinematics of every pair from the grains (and walls) at their current
    /// positions and velocities: normal n from a to b, overlap, the velocity of b's contact
    /// point relative to a's (v + ω × r with r = r_a n for a, −r_b n for b; a wall moves
    /// rigidly and does not rotate) along n and along t = (−n_y, n_x), ω_b − ω_a.
    pub(super) fn fill_kinematics(&mut self, g: &Grains, walls: &[Wall], scratch: &mut Bodies) {
        let m = self.len();
        scratch.fill(g);
        for v in self.motion.arrays() {
            v.resize(m, 0.0);
        }
        assert!(
            self.grains_needed <= scratch.x.len(),
            "pairs index grains that are gone (the pair list must be rebuilt)"
        );
        let [nx, ny, overlap, vn, vt, w_rel, ra, rb_out] = self.motion.arrays();
        grain_pair_kinematics(
            scratch, &self.a, &self.b, nx, ny, overlap, vn, vt, w_rel, ra, rb_out,
        );
        for &k in &self.walls {
            let k = k as usize;
            let ia = self.ends[k].a as usize;
            let wall = &walls[self.ends[k].b as usize];
            let (pa, va, oa, ra) = (g.pos[ia], g.vel[ia], g.omega[ia], g.radius[ia]);
            let n = [-wall.normal[0], -wall.normal[1]];
            let vpa = [va[0] - oa * ra * n[1], va[1] + oa * ra * n[0]];
            let vrel = [wall.velocity[0] - vpa[0], wall.velocity[1] - vpa[1]];
            nx[k] = n[0];
            ny[k] = n[1];
            overlap[k] = ra - wall.distance(pa);
            vn[k] = vrel[0] * n[0] + vrel[1] * n[1];
            vt[k] = -vrel[0] * n[1] + vrel[1] * n[0];
            w_rel[k] = -oa;
            rb_out[k] = 0.0;
        }
    }

    /// The full kinematics of pair `k` (after [`Self::fill_kinematics`]); the effective
    /// mass and the pair diameter are computed for [`update`], which uses them only to set
    /// a contact's dashpots or to start a contact.
    pub(super) fn kinematics(&self, k: usize, g: &Grains) -> Kinematics {
        let mo = &self.motion;
        let e = self.ends[k];
        let ia = e.a as usize;
        let mass = |i: usize| {
            if g.fixed[i] {
                f64::INFINITY
            } else {
                g.mass[i]
            }
        };
        let (ra, rb) = (mo.ra[k], mo.rb[k]);
        let (m_eff, d_ij) = if e.wall {
            (mass(ia), 2.0 * ra)
        } else {
            let (ma, mb) = (mass(ia), mass(e.b as usize));
            let m_eff = if ma.is_infinite() {
                mb
            } else if mb.is_infinite() {
                ma
            } else {
                ma * mb / (ma + mb)
            };
            (m_eff, pair_diameter(2.0 * ra, 2.0 * rb))
        };
        Kinematics {
            normal: [mo.nx[k], mo.ny[k]],
            overlap: mo.overlap[k],
            vn: mo.vn[k],
            vt: mo.vt[k],
            branch_a: ra,
            branch_b: rb,
            m_eff,
            d_ij,
            w_rel: mo.w_rel[k],
        }
    }

    /// Advances every contact by `dt` with the kinematics of [`Self::fill_kinematics`],
    /// leaving each pair's force on b, torques and works in `outcomes`, and in
    /// `outcomes.slow` whether its bond broke.
    pub(super) fn update_contacts(&mut self, law: &ContactLaw, g: &Grains, dt: f64) {
        let m = self.len();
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
        let mo = &self.motion;
        let st = &mut self.states;
        let input = ContactInput {
            overlap: &mo.overlap,
            vn: &mo.vn,
            vt: &mo.vt,
            w_rel: &mo.w_rel,
            nx: &mo.nx,
            ny: &mo.ny,
            ra: &mo.ra,
            rb: &mo.rb,
            active: &st.active,
            bonded: &st.bonded,
            kn: &st.kn,
            ks: &st.ks,
            cn: &st.cn,
            cs: &st.cs,
            overlap0: &st.overlap0,
            kr: &st.kr,
            dash_n: &st.dash_n,
            dash_t: &st.dash_t,
        };
        let (torque_a, torque_b) = o.torque.split_at_mut(m);
        contact_kernel(
            &input,
            law.tan_friction,
            law.damping_ratio > 0.0,
            dt,
            &mut st.fs,
            &mut st.fn_,
            &mut st.moment,
            &mut st.friction_energy,
            &mut st.damping_energy,
            &mut o.fx,
            &mut o.fy,
            torque_a,
            torque_b,
            &mut o.friction_work,
            &mut o.damping_work,
            &mut o.slow,
        );
        // The pairs left to `update`: few, found a block at a time.
        const BLOCK: usize = 64;
        for start in (0..m).step_by(BLOCK) {
            let end = m.min(start + BLOCK);
            if !self.outcomes.slow[start..end]
                .iter()
                .fold(false, |x, &s| x | s)
            {
                continue;
            }
            for k in start..end {
                if self.outcomes.slow[k] {
                    self.update_one(k, law, g, dt);
                }
            }
        }
    }

    /// Adds every pair's force and torque (of the last [`Self::update_contacts`]) to its
    /// grains, −F on a and +F on b. Each grain receives its terms in key order, as a loop
    /// over the pairs in key order would add them (the same sums, bit for bit), but grain
    /// by grain: the sums of different grains no longer wait on one another through
    /// memory. Returns the works of friction and of the dashpots and the bonds broken.
    pub(super) fn add_forces(
        &mut self,
        force: &mut [[f64; 2]],
        torque: &mut [f64],
    ) -> (f64, f64, u64) {
        let n = force.len();
        assert!(torque.len() == n && self.grains_needed <= n);
        if self.incidence_start.len() != n + 1 {
            self.index_grains(n);
        }
        let o = &self.outcomes;
        let m = self.len();
        let (fx, fy, tq) = (&o.fx[..m], &o.fy[..m], &o.torque[..2 * m]);
        for i in 0..n {
            let terms = &self.incidence
                [self.incidence_start[i] as usize..self.incidence_start[i + 1] as usize];
            let (mut f, mut t) = (force[i], torque[i]);
            for &c in terms {
                let p = (c >> 1) as usize;
                // ±1 from the side's bit, without a branch (the sides alternate at
                // random); x + (−1)·F is x − F exactly.
                let side = (c & 1) as u64;
                let sign = f64::from_bits(1f64.to_bits() | ((side ^ 1) << 63));
                f = [f[0] + sign * fx[p], f[1] + sign * fy[p]];
                t += tq[p + side as usize * m];
            }
            force[i] = f;
            torque[i] = t;
        }
        let (mut friction, mut viscous, mut broke) = (0.0, 0.0, 0);
        for k in 0..m {
            friction += o.friction_work[k];
            viscous += o.damping_work[k];
            broke += o.slow[k] as u64;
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
    fn update_one(&mut self, k: usize, law: &ContactLaw, g: &Grains, dt: f64) {
        let kin = self.kinematics(k, g);
        let mut s = self.states.get(k);
        let out: Outcome = update(&mut s, law, &kin, dt);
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
pub(super) struct Bodies {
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
fn grain_pair_kinematics(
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
struct ContactInput<'a> {
    overlap: &'a [f64],
    vn: &'a [f64],
    vt: &'a [f64],
    w_rel: &'a [f64],
    nx: &'a [f64],
    ny: &'a [f64],
    ra: &'a [f64],
    rb: &'a [f64],
    active: &'a [bool],
    bonded: &'a [bool],
    kn: &'a [f64],
    ks: &'a [f64],
    cn: &'a [f64],
    cs: &'a [f64],
    overlap0: &'a [f64],
    kr: &'a [f64],
    dash_n: &'a [f64],
    dash_t: &'a [f64],
}

/// The branches of [`update`] as selects, for every pair (a kernel of its own so that the
/// outputs are known not to alias, and the loop is vectorised). A pair is left to `update`
/// (`slow`) when its contact starts (inactive and touching), is lost (frictional and
/// separated), breaks (in tension or in shear) or has its dashpots still to set; its state
/// is then left as it was and its outputs are 0. An inactive pair that does not touch gives
/// nothing and keeps its state, as in `update`.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn contact_kernel(
    input: &ContactInput<'_>,
    tan_phi: f64,
    damped: bool,
    dt: f64,
    fs: &mut [f64],
    fn_: &mut [f64],
    moment: &mut [f64],
    friction_energy: &mut [f64],
    damping_energy: &mut [f64],
    fx: &mut [f64],
    fy: &mut [f64],
    torque_a: &mut [f64],
    torque_b: &mut [f64],
    friction_work: &mut [f64],
    damping_work: &mut [f64],
    slow: &mut [bool],
) {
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
    } = *input;
    let (overlap, vn, vt, w_rel) = (&overlap[..m], &vn[..m], &vt[..m], &w_rel[..m]);
    let (nx, ny, ra, rb) = (&nx[..m], &ny[..m], &ra[..m], &rb[..m]);
    let (active, bonded, kn, ks) = (&active[..m], &bonded[..m], &kn[..m], &ks[..m]);
    let (cn, cs, overlap0, kr) = (&cn[..m], &cs[..m], &overlap0[..m], &kr[..m]);
    let (dash_n, dash_t) = (&dash_n[..m], &dash_t[..m]);
    let (fn_, moment) = (&mut fn_[..m], &mut moment[..m]);
    let (friction_energy, damping_energy) = (&mut friction_energy[..m], &mut damping_energy[..m]);
    let (fx, fy, torque_a, torque_b) = (
        &mut fx[..m],
        &mut fy[..m],
        &mut torque_a[..m],
        &mut torque_b[..m],
    );
    let (friction_work, damping_work) = (&mut friction_work[..m], &mut damping_work[..m]);
    let slow = &mut slow[..m];
    for k in 0..m {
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
        let (ta, tb) = if rolls {
            (ta - mom, tb + mom)
        } else {
            (ta, tb)
        };
        fs[k] = if fast { fs2 } else { fs[k] };
        fn_[k] = if fast { fn_el } else { fn_[k] };
        moment[k] = if fast { mom } else { moment[k] };
        friction_energy[k] = if fast {
            friction_energy[k] + fw
        } else {
            friction_energy[k]
        };
        damping_energy[k] = if fast {
            damping_energy[k] + dw
        } else {
            damping_energy[k]
        };
        fx[k] = if fast {
            fn_tot * nx[k] - ft2 * ny[k]
        } else {
            0.0
        };
        fy[k] = if fast {
            fn_tot * ny[k] + ft2 * nx[k]
        } else {
            0.0
        };
        torque_a[k] = if fast { ta } else { 0.0 };
        torque_b[k] = if fast { tb } else { 0.0 };
        friction_work[k] = if fast { fw } else { 0.0 };
        damping_work[k] = if fast { dw } else { 0.0 };
        slow[k] = left;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The vectorised contact pass gives, bit for bit, what the reference [`update`]
    /// gives applied to each pair, over every kind of pair: bonds that hold, break in
    /// tension or in shear (and are then lost or slide), frictional contacts that stick,
    /// slide or are lost, contacts that start, pairs out of reach, with and without
    /// dashpots still to set, with and without rolling stiffness; one of them fixed grains
    /// and a wall.
    #[test]
    fn vectorised_contact_pass_matches_the_reference_update() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let d = 4.72e-4;
        for (damping_ratio, rolling) in [(0.0, 0.0), (0.2, 0.0), (0.2, 0.5)] {
            let law = ContactLaw {
                damping_ratio,
                bond_rolling_ratio: rolling,
                ..ContactLaw::paper(1.27)
            };
            let mut g = Grains::new();
            for i in 0..60 {
                let pos = [
                    rng.random_range(0.0..4.0 * d),
                    rng.random_range(0.0..4.0 * d),
                ];
                let r = 0.5 * d * rng.random_range(0.8..1.0);
                let k = g.push(pos, r, 2600.0, i % 17 == 0) as usize;
                g.vel[k] = [rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)];
                g.omega[k] = rng.random_range(-100.0..100.0);
            }
            let walls = vec![Wall::new([0.0, 0.0], [0.0, 1.0])];
            let mut table = PairTable::default();
            let n = g.len() as u32;
            for a in 0..n {
                for b in a + 1..=n {
                    let wall = b == n;
                    let (pa, ra) = (g.pos[a as usize], g.radius[a as usize]);
                    let gap = if wall {
                        walls[0].distance(pa) - ra
                    } else {
                        let pb = g.pos[b as usize];
                        (pb[0] - pa[0]).hypot(pb[1] - pa[1]) - ra - g.radius[b as usize]
                    };
                    if gap > 0.05 * d {
                        continue;
                    }
                    let d_ij = 2.0 * ra;
                    let mut s = match rng.random_range(0..3) {
                        0 => ContactState::default(),
                        // A bond made at a random separation near the current one.
                        1 => ContactState::bond(&law, d_ij, -gap + rng.random_range(-2e-8..2e-8)),
                        _ => {
                            let (kn, ks) = law.stiffness(d_ij);
                            ContactState {
                                active: true,
                                kn,
                                ks,
                                ..Default::default()
                            }
                        }
                    };
                    if s.active {
                        s.fs = rng.random_range(-1.0..1.0) * (s.cs + 2e-3);
                        if damping_ratio > 0.0 && rng.random_bool(0.7) {
                            s.dashpots = [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
                        }
                        s.moment = rng.random_range(-1e-7..1e-7);
                    }
                    let key = a as u64 * (n as u64 + 1) + b as u64;
                    let b = if wall { 0 } else { b };
                    table.push(PairEnds { key, a, b, wall }, &s);
                }
            }
            let mut scratch = Bodies::default();
            table.fill_kinematics(&g, &walls, &mut scratch);
            let before: Vec<ContactState> = (0..table.len()).map(|k| table.state(k)).collect();
            let dt = 2e-6;
            table.update_contacts(&law, &g, dt);
            let (mut broke, mut slid, mut started, mut lost) = (0, 0, 0, 0);
            for (k, s0) in before.iter().enumerate() {
                let mut s = *s0;
                let o = update(&mut s, &law, &table.kinematics(k, &g), dt);
                assert_eq!(
                    format!("{:?}", table.state(k)),
                    format!("{s:?}"),
                    "state of pair {k}"
                );
                let t = &table.outcomes;
                let got = (
                    [t.fx[k], t.fy[k]],
                    t.torque[k],
                    t.torque[table.len() + k],
                    t.friction_work[k],
                    t.damping_work[k],
                    t.slow[k],
                );
                let want = (
                    o.force_on_b,
                    o.torque_a,
                    o.torque_b,
                    o.friction_work,
                    o.damping_work,
                    o.broke,
                );
                assert_eq!(
                    format!("{got:?}"),
                    format!("{want:?}"),
                    "outcome of pair {k}"
                );
                broke += o.broke as usize;
                slid += (o.friction_work > 0.0) as usize;
                started += (!s0.active && s.active) as usize;
                lost += (s0.active && !s.active) as usize;
            }
            assert!(
                broke > 0 && slid > 0 && started > 0 && lost > 0,
                "every kind of event is covered: {broke} broke, {slid} slid, {started} started, {lost} lost of {}",
                table.len()
            );
        }
    }
}
