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

use super::contact::{ContactLaw, ContactState};
use super::grains::Grains;
use super::neighbors::{candidates, Candidate};
use super::pairs::{Bodies, PairEnds, PairTable};
use super::walls::Wall;

/// Default time step as a fraction of the critical step √(m_min/k_n).
pub const DEFAULT_DT_FRACTION: f64 = 0.1;

/// √(m/k_n) of a disc of diameter `d` (m) and density `density` (kg/m³) per metre of depth,
/// m = ρ π d²/4 and k_n = (k_n/d)·d with `kn_per_d` (N/m²): the DEM's critical step, s.
pub fn disc_critical_time_step(density: f64, kn_per_d: f64, d: f64) -> f64 {
    (density * std::f64::consts::PI * d / (4.0 * kn_per_d)).sqrt()
}

/// Energy dissipated since the start, J per metre of depth.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Dissipation {
    pub friction: f64,
    pub viscous: f64,
    pub local_damping: f64,
}

/// A pair to bond ([`Dem::bond_listed`]): grain ids a and b, or grain a and wall b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ListedBond {
    pub a: u32,
    pub b: u32,
    pub wall: bool,
    /// Tensile and shear strength, N/m.
    pub cohesion: f64,
}

/// Contact counts: N_c (active contacts) and N_cφ (frictional, i.e. not bonded).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContactCounts {
    pub contacts: usize,
    pub frictional: usize,
    /// Intact bonds, and of those the grain–wall ones.
    pub bonded: usize,
    pub wall_bonded: usize,
}

/// A bond that broke: when, where (the contact point) and between what.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondBreak {
    /// Time of the substep in which it broke, s.
    pub time_s: f64,
    /// The contact point, m: on the line of centres at r_a/(r_a + r_b) from grain a, or the
    /// grain's foot on the wall.
    pub point: [f64; 2],
    /// A grain–wall bond.
    pub wall: bool,
    /// Ids of grain a and of grain b (b = a for a wall bond).
    pub ids: [u32; 2],
}

/// The DEM system (serialisable for checkpoints; the scratch buffers are not saved).
#[derive(serde::Serialize, serde::Deserialize)]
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
    /// Bonds broken since the start (grain–grain and grain–wall).
    pub broken_bonds: u64,
    /// Of those, the grain–wall bonds.
    pub broken_wall_bonds: u64,
    /// Bonds broken since the last [`Dem::take_bond_breaks`], in the order they broke.
    bond_breaks: Vec<BondBreak>,
    pub time: f64,
    pub steps: u64,
    pairs: PairTable,
    ref_pos: Vec<[f64; 2]>,
    ref_radius: Vec<f64>,
    #[serde(skip)]
    bodies: Bodies,
    forces_valid: bool,
    needs_rebuild: bool,
}

impl Dem {
    /// A system with the time step set to `DEFAULT_DT_FRACTION` of the critical step (0 when
    /// every grain is fixed) and a skin of a tenth of the smallest radius.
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
            broken_wall_bonds: 0,
            bond_breaks: Vec::new(),
            time: 0.0,
            steps: 0,
            pairs: PairTable::default(),
            ref_pos: Vec::new(),
            ref_radius: Vec::new(),
            bodies: Bodies::default(),
            forces_valid: false,
            needs_rebuild: true,
        };
        // Without free grains there is no critical step: Δt = 0 until the caller sets one
        // (an infinite step would send moving fixed grains to infinity).
        let dt_c = dem.critical_time_step();
        dem.dt = if dt_c.is_finite() {
            DEFAULT_DT_FRACTION * dt_c
        } else {
            0.0
        };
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
    pub fn pairs(&self) -> &PairTable {
        &self.pairs
    }

    /// Sets the external force and torque of the grain at index `k`, held from now on (e.g.
    /// the hydrodynamic force over the substeps of a fluid step). The force of the last
    /// evaluation is updated too, so the next half kick already uses it: a force held
    /// over an interval then gives exactly its impulse.
    pub fn set_external(&mut self, k: usize, force: [f64; 2], torque: f64) {
        let g = &mut self.grains;
        if self.forces_valid {
            g.force[k][0] += force[0] - g.ext_force[k][0];
            g.force[k][1] += force[1] - g.ext_force[k][1];
            g.torque[k] += torque - g.ext_torque[k];
        }
        g.ext_force[k] = force;
        g.ext_torque[k] = torque;
    }

    /// Sets the outside medium's linear damping of the grain at index `k` ([`Grains`]'s
    /// `ext_damping`), held from now on like [`Self::set_external`].
    pub fn set_damping(&mut self, k: usize, damping: [f64; 4]) {
        let g = &mut self.grains;
        if self.forces_valid {
            let d: [f64; 4] = std::array::from_fn(|a| damping[a] - g.ext_damping[k][a]);
            let v = g.vel[k];
            g.force[k][0] -= d[0] * v[0] + d[1] * v[1];
            g.force[k][1] -= d[1] * v[0] + d[2] * v[1];
            g.torque[k] -= d[3] * g.omega[k];
        }
        g.ext_damping[k] = damping;
    }

    /// The bonds as a graph: each grain's bonded neighbours (grain indices, in pair order)
    /// and its number of grain–wall bonds.
    fn bond_graph(&self) -> (Vec<Vec<usize>>, Vec<usize>) {
        let n = self.grains.len();
        let mut adjacent: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut wall_bonds = vec![0usize; n];
        for p in self.pairs().iter().filter(|p| p.state.bonded) {
            let (a, b) = (p.a as usize, p.b as usize);
            if p.wall {
                wall_bonds[a] += 1;
            } else {
                adjacent[a].push(b);
                adjacent[b].push(a);
            }
        }
        (adjacent, wall_bonds)
    }

    /// Removes the grains no bond holds in place: those not reachable through grain–grain
    /// bonds from a grain–wall bond or a fixed grain (rattlers and loose clusters left in
    /// the pores of a generated packing). Without walls or fixed grains to bond to, every
    /// bonded grain is kept. Fixed grains are never removed. Returns how many went.
    pub fn remove_loose_grains(&mut self) -> usize {
        let n = self.grains.len();
        let (adjacent, wall_bonds) = self.bond_graph();
        let mut held: Vec<bool> = wall_bonds.iter().map(|&w| w > 0).collect();
        let mut any_anchor = held.iter().any(|&h| h);
        for k in 0..n {
            if self.grains.fixed[k] {
                held[k] = true;
                any_anchor = true;
            }
        }
        if !any_anchor {
            for k in 0..n {
                held[k] = !adjacent[k].is_empty();
            }
        }
        let mut stack: Vec<usize> = (0..n).filter(|&k| held[k]).collect();
        while let Some(k) = stack.pop() {
            for &j in &adjacent[k] {
                if !held[j] {
                    held[j] = true;
                    stack.push(j);
                }
            }
        }
        let loose: Vec<u32> = (0..n)
            .filter(|&k| !held[k])
            .map(|k| self.grains.id[k])
            .collect();
        self.remove_grains(&loose);
        loose.len()
    }

    /// Removes, repeatedly until none is left, the free grains held by fewer than
    /// `min_bonds` bonds (grain–wall bonds counted): what is left is the bond graph's
    /// `min_bonds`-core. Without a bond moment a bond is a pin: a grain held by one rolls
    /// about it, and a chain of grains held by two each is a mechanism. Fixed grains are
    /// never removed. Returns how many went.
    pub fn remove_underbonded_grains(&mut self, min_bonds: usize) -> usize {
        let n = self.grains.len();
        let (adjacent, wall_bonds) = self.bond_graph();
        let mut bonds: Vec<usize> = (0..n).map(|k| adjacent[k].len() + wall_bonds[k]).collect();
        let free = |k: usize| !self.grains.fixed[k];
        let mut gone: Vec<bool> = (0..n).map(|k| free(k) && bonds[k] < min_bonds).collect();
        let mut stack: Vec<usize> = (0..n).filter(|&k| gone[k]).collect();
        while let Some(k) = stack.pop() {
            for &j in &adjacent[k] {
                if !gone[j] {
                    bonds[j] -= 1;
                    if free(j) && bonds[j] < min_bonds {
                        gone[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        let ids: Vec<u32> = (0..n)
            .filter(|&k| gone[k])
            .map(|k| self.grains.id[k])
            .collect();
        self.remove_grains(&ids);
        ids.len()
    }

    /// Removes grain `id` (its contacts go with it); false if there is no such grain.
    pub fn remove_grain(&mut self, id: u32) -> bool {
        self.remove_grains(&[id]).iter().any(Option::is_none)
    }

    /// Removes the grains `ids` (their contacts go with them; ids not present are
    /// ignored). Returns where each grain went: entry k is the new index of the grain that
    /// had index k, None for a removed one (the coupling renumbers its owners with it).
    pub fn remove_grains(&mut self, ids: &[u32]) -> Vec<Option<usize>> {
        let n = self.grains.len();
        // Old index of the grain at each position, following the swap-removes.
        let mut at: Vec<usize> = (0..n).collect();
        for &id in ids {
            if let Some(i) = self.grains.index(id) {
                self.grains.remove(id);
                at.swap_remove(i);
            }
        }
        let mut mapping = vec![None; n];
        for (i, &k) in at.iter().enumerate() {
            mapping[k] = Some(i);
        }
        if at.len() < n {
            // Rebuilt at once (states carried over by pair key), so the pairs' grain
            // indices stay valid for whoever reads them before the next step.
            self.rebuild();
            self.forces_valid = false;
        }
        mapping
    }

    /// Rebuilds the candidate list, carrying every existing contact's state over.
    fn rebuild(&mut self) {
        let fresh: Vec<Candidate> = candidates(&self.grains, &self.walls, self.skin);
        let old = std::mem::take(&mut self.pairs);
        let mut k = 0;
        for c in fresh {
            while k < old.len() && old.ends()[k].key < c.key {
                k += 1;
            }
            let state = if k < old.len() && old.ends()[k].key == c.key {
                old.state(k)
            } else {
                ContactState::default()
            };
            let ends = PairEnds {
                key: c.key,
                a: c.a,
                b: c.b,
                wall: c.wall,
            };
            self.pairs.push(ends, &state);
        }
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
            // A fold rather than `any`: without the early exit the loop is vectorised.
            .fold(false, |far, ((p, q), (r, r0))| {
                let room = half - (r - r0).max(0.0);
                let moved2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                far | (room <= 0.0) | (moved2 > room * room)
            })
    }

    /// Contact, gravity and external forces at the current positions.
    fn compute_forces(&mut self) {
        if self.needs_rebuild
            || self.ref_pos.len() != self.grains.len()
            || self.moved_beyond_half_skin()
        {
            self.rebuild();
        }
        let dt = self.dt;
        let law = self.law;
        let n = self.grains.len();
        let mut force: Vec<[f64; 2]> = std::mem::take(&mut self.grains.force);
        let mut torque: Vec<f64> = std::mem::take(&mut self.grains.torque);
        {
            let g = &self.grains;
            for i in 0..n {
                let [bxx, bxy, byy, br] = g.ext_damping[i];
                let v = g.vel[i];
                force[i] = [
                    g.ext_force[i][0] + g.mass[i] * self.gravity[0] - bxx * v[0] - bxy * v[1],
                    g.ext_force[i][1] + g.mass[i] * self.gravity[1] - bxy * v[0] - byy * v[1],
                ];
                torque[i] = g.ext_torque[i] - br * g.omega[i];
            }
        }
        self.pairs
            .kinematics_and_contacts(&law, &self.grains, &self.walls, &mut self.bodies, dt);
        let mut broken = Vec::new();
        let (friction, viscous, broke) =
            self.pairs.add_forces(&mut force, &mut torque, &mut broken);
        for k in broken {
            let ends = self.pairs.ends()[k];
            let g = &self.grains;
            let a = ends.a as usize;
            let b = if ends.wall { a } else { ends.b as usize };
            self.bond_breaks.push(BondBreak {
                time_s: self.time,
                point: self.contact_point(k),
                wall: ends.wall,
                ids: [g.id[a], g.id[b]],
            });
        }
        self.dissipation.friction += friction;
        self.dissipation.viscous += viscous;
        self.broken_bonds += broke[0] + broke[1];
        self.broken_wall_bonds += broke[1];
        self.grains.force = force;
        self.grains.torque = torque;
        let g = &mut self.grains;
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
        kick(&mut self.grains, h);
    }

    /// One time step of length `dt`.
    pub fn step(&mut self) {
        if !self.forces_valid {
            self.compute_forces();
        }
        let dt = self.dt;
        self.kick(0.5 * dt);
        let g = &mut self.grains;
        drift(&mut g.pos, &mut g.theta, &g.vel, &g.omega, dt);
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
        self.pairs
            .fill_kinematics(&self.grains, &self.walls, &mut self.bodies);
        for k in 0..self.pairs.len() {
            let kin = self.pairs.kinematics(k, &self.grains);
            if -kin.overlap < gap_tolerance {
                let wall = self.pairs.ends()[k].wall;
                let law_k = if wall { law.for_wall() } else { law };
                let bond = ContactState::bond(&law_k, kin.d_ij, kin.overlap);
                self.pairs.set_state(k, &bond);
                bonds += 1;
            }
        }
        self.skin = skin.max(gap_tolerance * 1.01);
        self.forces_valid = false;
        bonds
    }

    /// Bonds exactly the listed pairs, stress-free at their present separation, each with
    /// its own strength (N/m: tensile and shear cohesion alike), whatever their gap up to
    /// `gap_tolerance` (m); no other pair is bonded. A pair is (grain id, grain id) or
    /// (grain id, wall index) with `wall`. Returns the listed pairs not found within the
    /// tolerance (none when every pair was bonded).
    pub fn bond_listed(&mut self, bonds: &[ListedBond], gap_tolerance: f64) -> Vec<ListedBond> {
        let skin = self.skin;
        self.skin = self.skin.max(gap_tolerance * 1.01);
        self.rebuild();
        self.pairs
            .fill_kinematics(&self.grains, &self.walls, &mut self.bodies);
        let index = |id: u32| self.grains.index(id).map(|i| i as u32);
        let mut wanted: std::collections::HashMap<(u32, u32, bool), usize> = Default::default();
        for (n, b) in bonds.iter().enumerate() {
            let (Some(a), Some(o)) = (index(b.a), if b.wall { Some(b.b) } else { index(b.b) })
            else {
                continue;
            };
            wanted.insert((a, o, b.wall), n);
            if !b.wall {
                wanted.insert((o, a, false), n);
            }
        }
        let mut found = vec![false; bonds.len()];
        for k in 0..self.pairs.len() {
            let e = self.pairs.ends()[k];
            let Some(&n) = wanted.get(&(e.a, e.b, e.wall)) else {
                continue;
            };
            let kin = self.pairs.kinematics(k, &self.grains);
            if -kin.overlap >= gap_tolerance {
                continue;
            }
            let mut bond = ContactState::bond(&self.law, kin.d_ij, kin.overlap);
            bond.cn = bonds[n].cohesion;
            bond.cs = bonds[n].cohesion;
            self.pairs.set_state(k, &bond);
            found[n] = true;
        }
        self.skin = skin.max(gap_tolerance * 1.01);
        self.forces_valid = false;
        bonds
            .iter()
            .zip(found)
            .filter(|(_, f)| !f)
            .map(|(b, _)| *b)
            .collect()
    }

    /// The bonds broken since the last call, in the order they broke.
    pub fn take_bond_breaks(&mut self) -> Vec<BondBreak> {
        std::mem::take(&mut self.bond_breaks)
    }

    /// The contact point of pair `k`, m: on the line of centres at r_a/(r_a + r_b) from
    /// grain a; for a wall, the grain's centre moved r_a towards the wall.
    fn contact_point(&self, k: usize) -> [f64; 2] {
        let e = self.pairs.ends()[k];
        let g = &self.grains;
        let (a, ra) = (g.pos[e.a as usize], g.radius[e.a as usize]);
        if e.wall {
            let n = self.walls[e.b as usize].normal;
            [a[0] - ra * n[0], a[1] - ra * n[1]]
        } else {
            let (b, rb) = (g.pos[e.b as usize], g.radius[e.b as usize]);
            let s = ra / (ra + rb);
            [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
        }
    }

    /// N_c, N_cφ and bonded contacts.
    pub fn contact_counts(&self) -> ContactCounts {
        self.contact_counts_where(|_| true)
    }

    /// N_c, N_cφ and bonded contacts among the contacts whose point (see
    /// [`BondBreak::point`]) satisfies `inside`.
    pub fn contact_counts_where(&self, inside: impl Fn([f64; 2]) -> bool) -> ContactCounts {
        let mut c = ContactCounts::default();
        for k in 0..self.pairs.len() {
            if self.pairs.is_active(k) && inside(self.contact_point(k)) {
                c.contacts += 1;
                if self.pairs.is_bonded(k) {
                    c.bonded += 1;
                    c.wall_bonded += usize::from(self.pairs.ends()[k].wall);
                } else {
                    c.frictional += 1;
                }
            }
        }
        c
    }

    /// Elastic energy stored in all contacts, J/m.
    pub fn elastic_energy(&self) -> f64 {
        (0..self.pairs.len())
            .map(|k| self.pairs.state(k).elastic_energy())
            .sum()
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

/// Half kick of the free grains: v += F h/m, ω += T h/I, over chunks of grains in
/// parallel (large assemblies only: [`super::grain_chunk`]).
fn kick(g: &mut Grains, h: f64) {
    let n = g.len();
    let Grains {
        vel,
        omega,
        force,
        torque,
        mass,
        inertia,
        fixed,
        ..
    } = g;
    super::for_grain_chunks(&mut vel[..n], &mut omega[..n], |start, vel, omega| {
        let r = start..start + vel.len();
        kick_chunk(
            vel,
            omega,
            &force[r.clone()],
            &torque[r.clone()],
            &mass[r.clone()],
            &inertia[r.clone()],
            &fixed[r],
            h,
        )
    });
}

/// [`kick`] over one chunk of grains (a function of its own, so that the arrays are known
/// not to alias and the loop is vectorised).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn kick_chunk(
    vel: &mut [[f64; 2]],
    omega: &mut [f64],
    force: &[[f64; 2]],
    torque: &[f64],
    mass: &[f64],
    inertia: &[f64],
    fixed: &[bool],
    h: f64,
) {
    let n = vel.len();
    let (omega, force, torque) = (&mut omega[..n], &force[..n], &torque[..n]);
    let (mass, inertia, fixed) = (&mass[..n], &inertia[..n], &fixed[..n]);
    for i in 0..n {
        let im = h / mass[i];
        let (old, f) = (vel[i], force[i]);
        let v = [old[0] + f[0] * im, old[1] + f[1] * im];
        let w = omega[i] + torque[i] * h / inertia[i];
        // A fixed grain keeps its velocity. Selected by bit mask: as a branch, or as a
        // select, the compiler stores through masked scatters, several times slower.
        let keep = (fixed[i] as u64).wrapping_neg();
        let pick = |a: f64, b: f64| f64::from_bits((a.to_bits() & keep) | (b.to_bits() & !keep));
        vel[i] = [pick(old[0], v[0]), pick(old[1], v[1])];
        omega[i] = pick(omega[i], w);
    }
}

/// Drift of every grain (fixed ones move at their prescribed velocity): x += v Δt,
/// θ += ω Δt.
fn drift(pos: &mut [[f64; 2]], theta: &mut [f64], vel: &[[f64; 2]], omega: &[f64], dt: f64) {
    let n = pos.len();
    super::for_grain_chunks(pos, &mut theta[..n], |start, pos, theta| {
        let r = start..start + pos.len();
        drift_chunk(pos, theta, &vel[r.clone()], &omega[r], dt)
    });
}

#[inline(never)]
fn drift_chunk(pos: &mut [[f64; 2]], theta: &mut [f64], vel: &[[f64; 2]], omega: &[f64], dt: f64) {
    let n = pos.len();
    let (theta, vel, omega) = (&mut theta[..n], &vel[..n], &omega[..n]);
    for i in 0..n {
        pos[i] = [pos[i][0] + vel[i][0] * dt, pos[i][1] + vel[i][1] * dt];
        theta[i] += omega[i] * dt;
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
