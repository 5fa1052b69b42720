//! The candidate pairs and their contact states, stored as a structure of arrays so that
//! the contact loop runs vectorised: the kinematics of every pair in one pass, then the
//! contact law of every pair whose contact neither starts, breaks, is lost nor sets its
//! dashpots (almost all of them, every step) in a second pass written with selects instead
//! of branches; the few pairs left go through the reference [`update`] one by one. Both
//! paths evaluate the same expressions in the same order, so the results are the same,
//! bit for bit, as [`update`] applied to every pair (tested).

use super::contact::ContactState;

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
    normal_force: Vec<f64>,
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
        self.normal_force.push(s.normal_force);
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
            normal_force: self.normal_force[k],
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
        self.normal_force[k] = s.normal_force;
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
    /// Every array `m` long.
    fn resize(&mut self, m: usize) {
        for v in self.arrays() {
            v.resize(m, 0.0);
        }
    }

    /// The full kinematics of the pair `e` from entry `j`; the effective mass and the
    /// pair diameter are computed for [`super::contact::update`], which uses them only to
    /// set a contact's dashpots or to start a contact.
    fn at(&self, j: usize, e: PairEnds, g: &super::grains::Grains) -> super::contact::Kinematics {
        let ia = e.a as usize;
        let mass = |i: usize| {
            if g.fixed[i] {
                f64::INFINITY
            } else {
                g.mass[i]
            }
        };
        let (ra, rb) = (self.ra[j], self.rb[j]);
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
            (m_eff, super::contact::pair_diameter(2.0 * ra, 2.0 * rb))
        };
        super::contact::Kinematics {
            normal: [self.nx[j], self.ny[j]],
            overlap: self.overlap[j],
            vn: self.vn[j],
            vt: self.vt[j],
            branch_a: ra,
            branch_b: rb,
            m_eff,
            d_ij,
            w_rel: self.w_rel[j],
        }
    }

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
    /// The kinematics of each chunk of [`Self::kinematics_and_contacts`] (scratch).
    chunk_motion: Vec<Motion>,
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
}

mod chunks;
mod passes;
#[cfg(test)]
mod tests;

pub(super) use passes::Bodies;
