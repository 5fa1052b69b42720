//! The pair table's arrays cut into disjoint ranges, for the contact passes over chunks of
//! pairs in parallel ([`PairTable::kinematics_and_contacts`]).

use super::passes::{contact_kernel, grain_pair_kinematics, Bodies, ContactInput, HeldState};
use super::{Motion, PairEnds, PairTable};
use crate::dem::contact::ContactLaw;
use crate::dem::grains::Grains;
use crate::dem::walls::Wall;

impl PairTable {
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
        let (tan_phi, damped, dt) = law.map_or((0.0, false, 0.0), |(l, dt)| {
            (l.tan_friction, l.damping_ratio > 0.0, dt)
        });
        ChunkPass {
            g,
            walls,
            bodies,
            a: &self.a,
            b: &self.b,
            ends: &self.ends,
            wall_pairs: &self.walls,
            tan_phi,
            damped,
            dt,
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
            fn_: Disjoint::new(&mut st.fn_),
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
    tan_phi: f64,
    damped: bool,
    dt: f64,
    held: HeldState<'a>,
    fs: Disjoint<f64>,
    fn_: Disjoint<f64>,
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
        contact_kernel(
            &input,
            self.tan_phi,
            self.damped,
            self.dt,
            self.fs.range(r.clone()),
            self.fn_.range(r.clone()),
            self.moment.range(r.clone()),
            self.friction_energy.range(r.clone()),
            self.damping_energy.range(r.clone()),
            self.fx.range(r.clone()),
            self.fy.range(r.clone()),
            self.torque_a.range(r.clone()),
            self.torque_b.range(r.clone()),
            self.friction_work.range(r.clone()),
            self.damping_work.range(r.clone()),
            self.slow.range(r),
        );
    }
}
