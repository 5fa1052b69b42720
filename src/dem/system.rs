//! The discrete element system: grains, walls, contacts, and the time step.
//!
//! Time integration is velocity Verlet (symplectic): half kick v += F/m Δt/2, drift
//! x += v Δt, forces at the new positions (velocity-dependent parts with the half-step
//! velocities, whose product with Δt is exactly the displacement over the step), half kick.
//! The critical time step is Δt_c = min_i √(m_i / k_n,i) (k_n,i = (k_n/d) d_i) and the step
//! used is a fraction of it (default [`DEFAULT_DT_FRACTION`]).
//!
//! Optional Cundall local damping (off by default): each force component is reduced by
//! α |F| in the direction opposing the velocity (Cundall 1987), the usual way to reach
//! quasi-static equilibrium; it is counted in the dissipated energy.

use rayon::prelude::*;

use super::contact::{pair_diameter, update, ContactLaw, ContactState, Kinematics, Outcome};
use super::grains::Grains;
use super::neighbors::{candidates, Candidate};
use super::walls::Wall;

/// Default time step as a fraction of the critical step √(m_min/k_n).
pub const DEFAULT_DT_FRACTION: f64 = 0.1;

/// A candidate pair with its contact state.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    pub key: u64,
    /// Index of grain a.
    pub a: u32,
    /// Index of grain b, or of the wall when `wall`.
    pub b: u32,
    pub wall: bool,
    pub state: ContactState,
}

/// Energy dissipated since the start, J per metre of depth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dissipation {
    pub friction: f64,
    pub viscous: f64,
    pub local_damping: f64,
}

/// Contact counts: N_c (active contacts) and N_cφ (frictional, i.e. not bonded).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContactCounts {
    pub contacts: usize,
    pub frictional: usize,
    pub bonded: usize,
}

/// The DEM system.
pub struct Dem {
    pub grains: Grains,
    pub walls: Vec<Wall>,
    pub law: ContactLaw,
    /// Time step, s.
    pub dt: f64,
    /// Gravity, m/s².
    pub gravity: [f64; 2],
    /// Cundall local damping coefficient α (0 = off).
    pub local_damping: f64,
    /// Verlet skin, m.
    pub skin: f64,
    pub dissipation: Dissipation,
    /// Bonds broken since the start.
    pub broken_bonds: u64,
    pub time: f64,
    pub steps: u64,
    pairs: Vec<Pair>,
    ref_pos: Vec<[f64; 2]>,
    ref_radius: Vec<f64>,
    /// Per-pair results of the last force evaluation (kept to avoid reallocating).
    outcomes: Vec<Outcome>,
    forces_valid: bool,
    needs_rebuild: bool,
}

impl Dem {
    /// A system with the time step set to `DEFAULT_DT_FRACTION` of the critical step and
    /// a skin of a tenth of the smallest radius.
    pub fn new(grains: Grains, walls: Vec<Wall>, law: ContactLaw) -> Self {
        let r_min = grains.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let mut dem = Dem {
            grains,
            walls,
            law,
            dt: 0.0,
            gravity: [0.0; 2],
            local_damping: 0.0,
            skin: if r_min.is_finite() { 0.1 * r_min } else { 0.0 },
            dissipation: Dissipation::default(),
            broken_bonds: 0,
            time: 0.0,
            steps: 0,
            pairs: Vec::new(),
            ref_pos: Vec::new(),
            ref_radius: Vec::new(),
            outcomes: Vec::new(),
            forces_valid: false,
            needs_rebuild: true,
        };
        dem.dt = DEFAULT_DT_FRACTION * dem.critical_time_step();
        dem
    }

    /// Δt_c = min over grains of √(m / k_n) with k_n = (k_n/d)·d of the grain.
    pub fn critical_time_step(&self) -> f64 {
        let g = &self.grains;
        (0..g.len())
            .filter(|&i| !g.fixed[i])
            .map(|i| (g.mass[i] / (self.law.kn_per_d * 2.0 * g.radius[i])).sqrt())
            .fold(f64::INFINITY, f64::min)
    }

    /// The candidate pairs with their states (sorted by key).
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// Removes grain `id` (its contacts go with it).
    pub fn remove_grain(&mut self, id: u32) -> bool {
        let removed = self.grains.remove(id);
        if removed {
            self.needs_rebuild = true;
            self.forces_valid = false;
        }
        removed
    }

    /// Rebuilds the candidate list, carrying every existing contact's state over.
    fn rebuild(&mut self) {
        let fresh: Vec<Candidate> = candidates(&self.grains, &self.walls, self.skin);
        let old = std::mem::take(&mut self.pairs);
        let mut k = 0;
        self.pairs = fresh
            .into_iter()
            .map(|c| {
                while k < old.len() && old[k].key < c.key {
                    k += 1;
                }
                let state = if k < old.len() && old[k].key == c.key {
                    old[k].state
                } else {
                    ContactState::default()
                };
                Pair {
                    key: c.key,
                    a: c.a,
                    b: c.b,
                    wall: c.wall,
                    state,
                }
            })
            .collect();
        // A contact dropped here is out of reach: its springs were already released.
        self.ref_pos = self.grains.pos.clone();
        self.ref_radius = self.grains.radius.clone();
        self.needs_rebuild = false;
    }

    /// Whether some pair may have come within reach unseen: a grain moved, plus grew, by
    /// more than half the skin since the last build.
    fn moved_beyond_half_skin(&self) -> bool {
        let half = 0.5 * self.skin;
        let g = &self.grains;
        g.pos
            .iter()
            .zip(&self.ref_pos)
            .zip(g.radius.iter().zip(&self.ref_radius))
            .any(|((p, q), (r, r0))| {
                let room = half - (r - r0).max(0.0);
                let moved2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                room <= 0.0 || moved2 > room * room
            })
    }

    #[inline]
    fn kinematics(&self, p: &Pair) -> Kinematics {
        let g = &self.grains;
        let a = p.a as usize;
        let (pa, va, wa, ra) = (g.pos[a], g.vel[a], g.omega[a], g.radius[a]);
        if p.wall {
            let wall = &self.walls[p.b as usize];
            let n = [-wall.normal[0], -wall.normal[1]];
            let overlap = ra - wall.distance(pa);
            // Contact point of a at pa + ra n; the wall moves rigidly.
            let vpa = [va[0] - wa * ra * n[1], va[1] + wa * ra * n[0]];
            let vrel = [wall.velocity[0] - vpa[0], wall.velocity[1] - vpa[1]];
            let m_eff = if g.fixed[a] { f64::INFINITY } else { g.mass[a] };
            return Kinematics {
                normal: n,
                overlap,
                vn: vrel[0] * n[0] + vrel[1] * n[1],
                vt: -vrel[0] * n[1] + vrel[1] * n[0],
                branch_a: ra,
                branch_b: 0.0,
                m_eff,
                d_ij: 2.0 * ra,
            };
        }
        let b = p.b as usize;
        let (pb, vb, wb, rb) = (g.pos[b], g.vel[b], g.omega[b], g.radius[b]);
        let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
        let dist = (dx * dx + dy * dy).sqrt();
        let n = [dx / dist, dy / dist];
        // Contact-point velocities: v + ω × r, with r = ra n for a and −rb n for b.
        let vpa = [va[0] - wa * ra * n[1], va[1] + wa * ra * n[0]];
        let vpb = [vb[0] + wb * rb * n[1], vb[1] - wb * rb * n[0]];
        let vrel = [vpb[0] - vpa[0], vpb[1] - vpa[1]];

        let (ma, mb) = (g.mass[a], g.mass[b]);
        let m_eff = match (g.fixed[a], g.fixed[b]) {
            (true, true) => f64::INFINITY,
            (true, false) => mb,
            (false, true) => ma,
            (false, false) => ma * mb / (ma + mb),
        };
        Kinematics {
            normal: n,
            overlap: ra + rb - dist,
            vn: vrel[0] * n[0] + vrel[1] * n[1],
            vt: -vrel[0] * n[1] + vrel[1] * n[0],
            branch_a: ra,
            branch_b: rb,
            m_eff,
            d_ij: pair_diameter(2.0 * ra, 2.0 * rb),
        }
    }

    /// Contact, gravity and external forces at the current positions.
    fn compute_forces(&mut self) {
        if self.needs_rebuild || self.moved_beyond_half_skin() {
            self.rebuild();
        }
        let dt = self.dt;
        let law = self.law;
        let mut pairs = std::mem::take(&mut self.pairs);
        let mut outcomes = std::mem::take(&mut self.outcomes);
        outcomes.resize(pairs.len(), Outcome::default());
        {
            let this = &*self;
            let work = |ps: &mut [Pair], os: &mut [Outcome]| {
                for (p, o) in ps.iter_mut().zip(os.iter_mut()) {
                    let k = this.kinematics(p);
                    *o = update(&mut p.state, &law, &k, dt);
                }
            };
            const CHUNK: usize = 1024;
            if pairs.len() > 2 * CHUNK && rayon::current_num_threads() > 1 {
                pairs
                    .par_chunks_mut(CHUNK)
                    .zip(outcomes.par_chunks_mut(CHUNK))
                    .for_each(|(ps, os)| work(ps, os));
            } else {
                work(&mut pairs, &mut outcomes);
            }
        }
        self.pairs = pairs;
        let g = &mut self.grains;
        for i in 0..g.len() {
            g.force[i] = [
                g.ext_force[i][0] + g.mass[i] * self.gravity[0],
                g.ext_force[i][1] + g.mass[i] * self.gravity[1],
            ];
            g.torque[i] = g.ext_torque[i];
        }
        // Serial accumulation in key order: the sums do not depend on the thread count.
        {
            let (force, torque) = (&mut g.force[..], &mut g.torque[..]);
            let (mut friction, mut viscous, mut broke) = (0.0, 0.0, 0u64);
            for (p, o) in self.pairs.iter().zip(outcomes.iter()) {
                let a = p.a as usize;
                force[a][0] -= o.force_on_b[0];
                force[a][1] -= o.force_on_b[1];
                torque[a] += o.torque_a;
                if !p.wall {
                    let b = p.b as usize;
                    force[b][0] += o.force_on_b[0];
                    force[b][1] += o.force_on_b[1];
                    torque[b] += o.torque_b;
                }
                friction += o.friction_work;
                viscous += o.damping_work;
                broke += o.broke as u64;
            }
            self.dissipation.friction += friction;
            self.dissipation.viscous += viscous;
            self.broken_bonds += broke;
        }
        self.outcomes = outcomes;
        if self.local_damping > 0.0 {
            let alpha = self.local_damping;
            let mut work = 0.0;
            for i in 0..g.len() {
                for a in 0..2 {
                    let f = g.force[i][a];
                    let v = g.vel[i][a];
                    let d = -alpha * f.abs() * sign(v);
                    g.force[i][a] += d;
                    work -= d * v * self.dt;
                }
                let t = g.torque[i];
                let d = -alpha * t.abs() * sign(g.omega[i]);
                g.torque[i] += d;
                work -= d * g.omega[i] * self.dt;
            }
            self.dissipation.local_damping += work;
        }
        self.forces_valid = true;
    }

    fn kick(&mut self, h: f64) {
        let g = &mut self.grains;
        for i in 0..g.len() {
            if g.fixed[i] {
                continue;
            }
            let im = h / g.mass[i];
            g.vel[i][0] += g.force[i][0] * im;
            g.vel[i][1] += g.force[i][1] * im;
            g.omega[i] += g.torque[i] * h / g.inertia[i];
        }
    }

    /// One time step of length `dt`.
    pub fn step(&mut self) {
        if !self.forces_valid {
            self.compute_forces();
        }
        let dt = self.dt;
        self.kick(0.5 * dt);
        let g = &mut self.grains;
        for i in 0..g.len() {
            g.pos[i][0] += g.vel[i][0] * dt;
            g.pos[i][1] += g.vel[i][1] * dt;
            g.theta[i] += g.omega[i] * dt;
        }
        for w in self.walls.iter_mut() {
            w.point[0] += w.velocity[0] * dt;
            w.point[1] += w.velocity[1] * dt;
        }
        self.compute_forces();
        self.kick(0.5 * dt);
        self.time += dt;
        self.steps += 1;
    }

    /// Runs `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Bonds every grain–grain and grain–wall pair whose gap (separation minus radii) is
    /// below `gap_tolerance` (m), stress-free at the current separation; existing contacts
    /// among them become bonds. Returns the number of bonds.
    pub fn bond_all(&mut self, gap_tolerance: f64) -> usize {
        let skin = self.skin;
        self.skin = self.skin.max(gap_tolerance * 1.01);
        self.rebuild();
        let law = self.law;
        let mut bonds = 0;
        let mut pairs = std::mem::take(&mut self.pairs);
        for p in pairs.iter_mut() {
            let k = self.kinematics(p);
            if -k.overlap < gap_tolerance {
                p.state = ContactState::bond(&law, k.d_ij, k.overlap);
                bonds += 1;
            }
        }
        self.pairs = pairs;
        self.skin = skin.max(gap_tolerance * 1.01);
        self.forces_valid = false;
        bonds
    }

    /// N_c, N_cφ and bonded contacts.
    pub fn contact_counts(&self) -> ContactCounts {
        let mut c = ContactCounts::default();
        for p in &self.pairs {
            if p.state.active {
                c.contacts += 1;
                if p.state.bonded {
                    c.bonded += 1;
                } else {
                    c.frictional += 1;
                }
            }
        }
        c
    }

    /// Elastic energy stored in all contacts, J/m.
    pub fn elastic_energy(&self) -> f64 {
        self.pairs.iter().map(|p| p.state.elastic_energy()).sum()
    }

    /// Potential energy in gravity, −Σ m g·x, J/m.
    pub fn gravity_energy(&self) -> f64 {
        let g = &self.grains;
        (0..g.len())
            .map(|i| -g.mass[i] * (self.gravity[0] * g.pos[i][0] + self.gravity[1] * g.pos[i][1]))
            .sum()
    }

    /// Kinetic + elastic + gravitational energy, J/m.
    pub fn total_energy(&self) -> f64 {
        self.grains.kinetic_energy() + self.elastic_energy() + self.gravity_energy()
    }
}

/// Sign with sign(0) = 0 (f64::signum(0.0) is 1).
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}
