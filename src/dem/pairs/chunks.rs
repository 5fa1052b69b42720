//! The drivers of the contact passes ([`PairTable::fill_kinematics`],
//! [`PairTable::kinematics_and_contacts`]) with their chunk sizes, and the pair table's
//! arrays cut into disjoint ranges that chunks of pairs take in parallel.

use super::passes::{
    contact_kernel, flagged, grain_pair_kinematics, Bodies, ContactInput, ContactOutput, HeldState,
    LawConstants,
};
use super::{Motion, PairEnds, PairTable};
use crate::dem::contact::ContactLaw;
use crate::dem::grains::Grains;
use crate::dem::walls::Wall;

impl PairTable {
    /// Fills the kinematics of every pair from the grains (and walls) at their current
    /// positions and velocities: normal n from a to b, overlap, the velocity of b's contact
    /// point relative to a's (v + ω × r with r = r_a n for a, −r_b n for b; a wall moves
    /// rigidly and does not rotate) along n and along t = (−n_y, n_x), ω_b − ω_a.
    pub(in crate::dem) fn fill_kinematics(
        &mut self,
        g: &Grains,
        walls: &[Wall],
        scratch: &mut Bodies,
    ) {
        self.prepare(g, scratch);
        let m = self.len();
        let mut mo = std::mem::take(&mut self.motion);
        mo.resize(m);
        let pass = self.chunk_pass(g, walls, scratch, None);
        // SAFETY: one range, the whole table.
        unsafe { pass.kinematics(0..m, &mut mo) };
        self.motion = mo;
    }

    /// [`Self::fill_kinematics`] then [`Self::update_contacts`], a chunk of pairs at a
    /// time in parallel, the chunk's kinematics in a scratch of its own that stays in
    /// cache (the table's are not filled; the pairs left to [`update`] read their chunk's).
    /// Every pair's results are computed as in the two passes, so they are the same, bit
    /// for bit, whatever the chunks and the thread count.
    pub(in crate::dem) fn kinematics_and_contacts(
        &mut self,
        law: &ContactLaw,
        g: &Grains,
        walls: &[Wall],
        scratch: &mut Bodies,
        dt: f64,
    ) {
        use rayon::prelude::*;
        self.prepare(g, scratch);
        let m = self.len();
        let chunk = m
            .div_ceil(4 * rayon::current_num_threads())
            .clamp(PAIR_CHUNK_MIN, PAIR_CHUNK_MAX);
        // One scratch per chunk, kept from one call to the next (no allocation).
        let mut chunk_motion = std::mem::take(&mut self.chunk_motion);
        chunk_motion.resize_with(m.div_ceil(chunk), Motion::default);
        let pass = self.chunk_pass(g, walls, scratch, Some((law, dt)));
        // SAFETY: the chunks are disjoint ranges of pairs.
        chunk_motion
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, mo)| unsafe {
                let r = c * chunk..m.min((c + 1) * chunk);
                mo.resize(r.len());
                pass.kinematics(r.clone(), mo);
                pass.contacts(r, mo);
            });
        // The pairs left to `update`, with the kinematics their chunk left in its scratch.
        for k in flagged(&self.outcomes.slow[..m]) {
            let kin = chunk_motion[k / chunk].at(k % chunk, self.ends[k], g);
            self.update_one(k, &kin, law, dt);
        }
        self.chunk_motion = chunk_motion;
    }

    /// The arrays of the table as ranges that chunks of pairs can take in parallel.
    pub(super) fn chunk_pass<'a>(
        &'a mut self,
        g: &'a Grains,
        walls: &'a [Wall],
        bodies: &'a Bodies,
        law: Option<(&ContactLaw, f64)>,
    ) -> ChunkPass<'a> {
        let m = self.len();
        let (st, o) = (&mut self.states, &mut self.outcomes);
        let (torque_a, torque_b) = o.torque.split_at_mut(m);
        let law = law.map_or(
            LawConstants {
                tan_phi: 0.0,
                damped: false,
                rolling_strengths: None,
                dt: 0.0,
            },
            |(l, dt)| LawConstants {
                tan_phi: l.tan_friction,
                damped: l.damping_ratio > 0.0,
                rolling_strengths: l.rolling_strengths(),
                dt,
            },
        );
        ChunkPass {
            g,
            walls,
            bodies,
            a: &self.a,
            b: &self.b,
            ends: &self.ends,
            wall_pairs: &self.walls,
            law,
            held: HeldState {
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
            },
            fs: Disjoint::new(&mut st.fs),
            normal_force: Disjoint::new(&mut st.normal_force),
            moment: Disjoint::new(&mut st.moment),
            friction_energy: Disjoint::new(&mut st.friction_energy),
            damping_energy: Disjoint::new(&mut st.damping_energy),
            fx: Disjoint::new(&mut o.fx),
            fy: Disjoint::new(&mut o.fy),
            torque_a: Disjoint::new(torque_a),
            torque_b: Disjoint::new(torque_b),
            friction_work: Disjoint::new(&mut o.friction_work),
            damping_work: Disjoint::new(&mut o.damping_work),
            slow: Disjoint::new(&mut o.slow),
        }
    }
}

/// Chunks of pairs for [`PairTable::kinematics_and_contacts`]: at least this many pairs
/// (the passes' cost over a rayon task's), at most that many (their scratch, ~32 arrays
/// of 8 B per pair, stays in the core's cache between the two passes).
pub(super) const PAIR_CHUNK_MIN: usize = 256;
pub(super) const PAIR_CHUNK_MAX: usize = 2048;

/// A slice whose disjoint ranges parallel chunks take, each its own.
struct Disjoint<T>(*mut T, usize);

// SAFETY: the ranges taken concurrently are disjoint (see `Disjoint::range`).
unsafe impl<T: Send> Send for Disjoint<T> {}
unsafe impl<T: Send> Sync for Disjoint<T> {}

impl<T> Disjoint<T> {
    fn new(v: &mut [T]) -> Self {
        Disjoint(v.as_mut_ptr(), v.len())
    }

    /// # Safety
    /// No two ranges alive at the same time overlap, and nothing else reaches the slice
    /// while they live.
    #[allow(clippy::mut_from_ref)]
    unsafe fn range(&self, r: std::ops::Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.1);
        std::slice::from_raw_parts_mut(self.0.add(r.start), r.end - r.start)
    }
}

/// The pair table's arrays, for passes over chunks of pairs in parallel.
pub(super) struct ChunkPass<'a> {
    g: &'a Grains,
    walls: &'a [Wall],
    bodies: &'a Bodies,
    a: &'a [u32],
    b: &'a [u32],
    ends: &'a [PairEnds],
    wall_pairs: &'a [u32],
    /// The contact law's constants (zero without a law: the kinematics-only passes).
    law: LawConstants,
    held: HeldState<'a>,
    fs: Disjoint<f64>,
    normal_force: Disjoint<f64>,
    moment: Disjoint<f64>,
    friction_energy: Disjoint<f64>,
    damping_energy: Disjoint<f64>,
    fx: Disjoint<f64>,
    fy: Disjoint<f64>,
    torque_a: Disjoint<f64>,
    torque_b: Disjoint<f64>,
    friction_work: Disjoint<f64>,
    damping_work: Disjoint<f64>,
    slow: Disjoint<bool>,
}

impl ChunkPass<'_> {
    /// The kinematics of the pairs in `r` (see [`PairTable::fill_kinematics`]), into
    /// `mo` from its entry 0.
    ///
    /// # Safety
    /// Concurrent calls (of this and [`Self::contacts`]) take disjoint ranges.
    pub(super) unsafe fn kinematics(&self, r: std::ops::Range<usize>, mo: &mut Motion) {
        let [nx, ny, overlap, vn, vt, w_rel, ra_out, rb_out] = mo.arrays();
        let n = r.len();
        let (nx, ny, overlap) = (&mut nx[..n], &mut ny[..n], &mut overlap[..n]);
        let (vn, vt, w_rel) = (&mut vn[..n], &mut vt[..n], &mut w_rel[..n]);
        let (ra_out, rb_out) = (&mut ra_out[..n], &mut rb_out[..n]);
        grain_pair_kinematics(
            self.bodies,
            &self.a[r.clone()],
            &self.b[r.clone()],
            nx,
            ny,
            overlap,
            vn,
            vt,
            w_rel,
            ra_out,
            rb_out,
        );
        // The wall pairs of the range, over the grain formulas' values.
        let first = self.wall_pairs.partition_point(|&k| (k as usize) < r.start);
        let g = self.g;
        for &k in &self.wall_pairs[first..] {
            let k = k as usize;
            if k >= r.end {
                break;
            }
            let j = k - r.start;
            let ia = self.ends[k].a as usize;
            let wall = &self.walls[self.ends[k].b as usize];
            let (pa, va, oa, ra) = (g.pos[ia], g.vel[ia], g.omega[ia], g.radius[ia]);
            let n = [-wall.normal[0], -wall.normal[1]];
            let vpa = [va[0] - oa * ra * n[1], va[1] + oa * ra * n[0]];
            let vrel = [wall.velocity[0] - vpa[0], wall.velocity[1] - vpa[1]];
            nx[j] = n[0];
            ny[j] = n[1];
            overlap[j] = ra - wall.distance(pa);
            vn[j] = vrel[0] * n[0] + vrel[1] * n[1];
            vt[j] = -vrel[0] * n[1] + vrel[1] * n[0];
            w_rel[j] = -oa;
            rb_out[j] = 0.0;
        }
    }

    /// The vectorised contact law of the pairs in `r`, with their kinematics in `mo` from
    /// its entry 0 (see [`PairTable::update_contacts`]).
    ///
    /// # Safety
    /// As [`Self::kinematics`].
    pub(super) unsafe fn contacts(&self, r: std::ops::Range<usize>, mo: &Motion) {
        let input = ContactInput {
            overlap: &mo.overlap,
            vn: &mo.vn,
            vt: &mo.vt,
            w_rel: &mo.w_rel,
            nx: &mo.nx,
            ny: &mo.ny,
            ra: &mo.ra,
            rb: &mo.rb,
            held: self.held.range(r.clone()),
        };
        let output = ContactOutput {
            fs: self.fs.range(r.clone()),
            normal_force: self.normal_force.range(r.clone()),
            moment: self.moment.range(r.clone()),
            friction_energy: self.friction_energy.range(r.clone()),
            damping_energy: self.damping_energy.range(r.clone()),
            fx: self.fx.range(r.clone()),
            fy: self.fy.range(r.clone()),
            torque_a: self.torque_a.range(r.clone()),
            torque_b: self.torque_b.range(r.clone()),
            friction_work: self.friction_work.range(r.clone()),
            damping_work: self.damping_work.range(r.clone()),
            slow: self.slow.range(r),
        };
        contact_kernel(&input, &self.law, output);
    }
}
