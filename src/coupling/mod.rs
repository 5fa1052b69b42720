//! Fully resolved coupling of grains and fluid (docs/science.md §2): each grain covers the
//! lattice nodes inside its hydrodynamic radius r_h = ratio × r; the fluid sees it as a
//! moving no-slip boundary (Ladd's bounce-back carrying the local surface velocity
//! V + ω × (x − X)), and the grain feels the momentum exchanged on its links plus the
//! momentum of the nodes it covers and uncovers ([`crate::lbm::Solver::update_obstacles`]).
//! No drag law, no fluid–solid parameter.
//!
//! Stages of one fluid step ([`crate::simulation::Simulation::step`]): remap the grains
//! ([`Coupling::map_grains`]), stream and collide, hand the hydrodynamic force and torque
//! to the grains ([`Coupling::transfer_forces`]), then the DEM substeps with that force
//! held constant. Grains removed from the DEM are removed from the fluid by
//! [`Coupling::remove`] before the next remap.
//!
//! The remap is local: only the grains that moved since the last remap are unstamped from
//! their old bounding box and stamped into their new one (`stamp`), and only the nodes
//! whose owner changed reach the solver, which rebuilds the links of those rows only; its
//! cost is proportional to the moving grains' area, not to the lattice. Where two grains'
//! hydrodynamic disks overlap, a node keeps the owner that covered it first (with
//! `hydrodynamic_radius_ratio` < 1 the disks of grains in contact never overlap; at 1 the
//! overlap is a fraction of a node). Owner k of the solid map is grain k; the scenario's
//! fixed disks are the first grains (fixed ones).

mod held;
mod motion;
mod removal;
mod stamp;
pub mod yade_lbm;

pub use held::{FreezePhase, HeldForces, HOLD_WINDOW_S};
pub use motion::{FluidVelocity, HydroForce};

use crate::dem::{Dem, Grains, PairEnds};
use crate::lbm::{Real, RigidMotion, Solver, SolverError, FLUID};
use crate::units::Units;
use motion::Motions;
use stamp::{MapEdit, Stamp};

/// The coupling's data: where each grain was last stamped, and the motion the fluid saw.
/// What the fluid exerts on one grain.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GrainHydro {
    /// Hydrodynamic force, N/m.
    pub force: [f64; 2],
    /// Hydrodynamic torque, N.
    pub torque: f64,
    /// Power F·V + T ω, W/m.
    pub power: f64,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Coupling {
    pub units: Units,
    /// SI position of node (0, 0), m.
    pub first_node_m: [f64; 2],
    /// r_h / r.
    pub radius_ratio: f64,
    pub nx: usize,
    pub ny: usize,
    /// Energy (kinetic + compression, J/m) of the fluid nodes uncovered by removed grains
    /// so far: a removed grain leaves fluid moving at its velocity, energy the fluid gets
    /// from no power term (the energy budget counts it as a source).
    pub removal_energy_j_m: f64,
    /// Per grain (in the order of `Grains`), where it was last stamped; empty before the
    /// first remap.
    stamps: Vec<Stamp>,
    /// The solid map as last given to the solver.
    map: Vec<u32>,
    /// Scratch: nodes already recorded in this remap's change list.
    seen: Vec<bool>,
    /// Contact bridges of the last remap: (node, owner).
    bridges: Vec<(usize, u32)>,
    /// Grain ids, positions (m) and angles (rad) at the last remap.
    last: (Vec<u32>, Vec<[f64; 2]>, Vec<f64>),
    /// Velocities (m/s) and angular velocities (rad/s) the fluid saw at the last remap.
    motion: Motions,
    /// The grains' own mean velocities and angular velocities over the last two fluid steps
    /// (newest first; before `fluid_velocity` and the filter), each empty while unknown.
    step_means: [Motions; 2],
    /// The same at the remap before (whose moving terms the links still carry).
    prev_motion: Motions,
    /// Weight α of the new mean velocity in the motion the fluid sees, V_f ← V_f + α (V̄ −
    /// V_f), applied after `fluid_velocity`; 1 = no filter (the default). α < 1 damps the
    /// fast grain vibrations the fluid would otherwise feed back on (measured with step
    /// means: α = 0.1 or 0.3 keeps a bonded run with r_h = 0.8 r stable that blows up at
    /// 0.6 s unfiltered; α ≥ 0.7 only delays it), at the price of a lag of about 1/α fluid
    /// steps in the motion the fluid sees.
    pub velocity_filter: f64,
    /// Which grain motion the fluid sees (see [`FluidVelocity`]).
    pub fluid_velocity: FluidVelocity,
    /// Which force the grains receive (see [`HydroForce`]).
    pub hydro_force: HydroForce,
    /// The frozen-flow diagnostic's forces (`grains.freeze_hydrodynamic_forces_s`).
    held: HeldForces,
    /// Grain ids, forces (N/m) and torques (N) handed over at the last step, for
    /// [`HydroForce::TwoStepMean`]; empty before the first step.
    last_force: (Vec<u32>, Vec<[f64; 2]>, Vec<f64>),
    /// The first `full_radius_grains` grains (the scenario's fixed disks, which a coupled
    /// run turns into fixed grains) are seen at their full radius, not at r_h.
    pub full_radius_grains: usize,
}

/// What a [`Coupling`] is built from, passed by value (`CouplingParams::new` gives the
/// defaults of the fields past `ny`).
#[derive(Clone, Copy, Debug)]
pub struct CouplingParams {
    pub units: Units,
    /// Position of node (0, 0), m.
    pub first_node_m: [f64; 2],
    /// r_h/r: the radius the fluid sees, as a fraction of the grain's.
    pub radius_ratio: f64,
    pub nx: usize,
    pub ny: usize,
    /// See [`Coupling::full_radius_grains`]; default 0.
    pub full_radius_grains: usize,
    /// See [`Coupling::velocity_filter`]; default 1 (no filter).
    pub velocity_filter: f64,
    /// See [`Coupling::fluid_velocity`].
    pub fluid_velocity: FluidVelocity,
    /// See [`Coupling::hydro_force`].
    pub hydro_force: HydroForce,
}

impl CouplingParams {
    /// An `nx` × `ny` lattice with node (0, 0) at `first_node_m` and grains seen at
    /// `radius_ratio` of their radius; the rest at its defaults.
    pub fn new(
        units: Units,
        first_node_m: [f64; 2],
        radius_ratio: f64,
        nx: usize,
        ny: usize,
    ) -> Self {
        CouplingParams {
            units,
            first_node_m,
            radius_ratio,
            nx,
            ny,
            full_radius_grains: 0,
            velocity_filter: 1.0,
            fluid_velocity: FluidVelocity::default(),
            hydro_force: HydroForce::default(),
        }
    }
}

impl Coupling {
    /// A coupling built from `p`; the grains are stamped at the first remap.
    pub fn new(p: CouplingParams) -> Self {
        let CouplingParams {
            units,
            first_node_m,
            radius_ratio,
            nx,
            ny,
            full_radius_grains,
            velocity_filter,
            fluid_velocity,
            hydro_force,
        } = p;
        Coupling {
            units,
            first_node_m,
            radius_ratio,
            nx,
            ny,
            stamps: Vec::new(),
            map: Vec::new(),
            seen: vec![false; nx * ny],
            bridges: Vec::new(),
            last: (Vec::new(), Vec::new(), Vec::new()),
            motion: (Vec::new(), Vec::new()),
            step_means: Default::default(),
            prev_motion: (Vec::new(), Vec::new()),
            full_radius_grains,
            removal_energy_j_m: 0.0,
            velocity_filter,
            fluid_velocity,
            hydro_force,
            last_force: Default::default(),
            held: HeldForces::default(),
        }
    }

    /// r_h/r of grain `k`.
    pub fn hydrodynamic_ratio(&self, k: usize) -> f64 {
        if k < self.full_radius_grains {
            1.0
        } else {
            self.radius_ratio
        }
    }

    /// Lattice coordinates of an SI point (node (x, y) is at (x, y)).
    fn to_lattice(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.first_node_m[0]) / self.units.h,
            (p[1] - self.first_node_m[1]) / self.units.h,
        ]
    }

    /// Stage "remap": grain k owns the nodes strictly inside its hydrodynamic radius (owner
    /// k); moves the fluid's obstacles accordingly (see the module notes for the local
    /// update). Returns the momentum (lattice units) each grain gained from covered and
    /// uncovered nodes.
    ///
    /// `pairs` are the DEM's candidate pairs: grains whose hydrodynamic disks touch or
    /// overlap are joined by a bridge of solid nodes around their contact point, so no
    /// water passes between grains in contact when r_h = r; with r_h < r the disks of
    /// grains in contact never touch and no bridge is made. Grains removed since the last
    /// remap must have been passed to [`Self::remove`]; grains changed otherwise (added,
    /// or removed unannounced) make the remap whole.
    pub fn map_grains<T: Real>(
        &mut self,
        fluid: &mut Solver<T>,
        grains: &Grains,
        pairs: &[PairEnds],
    ) -> Result<Vec<[f64; 2]>, SolverError> {
        if !self.stamps.is_empty() && self.last.0 != grains.id {
            self.stamps.clear();
        }
        let h = self.units.h;
        let centers: Vec<[f64; 2]> = grains.pos.iter().map(|&p| self.to_lattice(p)).collect();
        let stamps: Vec<Stamp> = centers
            .iter()
            .zip(&grains.radius)
            .enumerate()
            .map(|(k, (&c, &r))| {
                Stamp::new(c, self.hydrodynamic_ratio(k) * r / h, self.nx, self.ny)
            })
            .collect();
        let full = self.stamps.len() != grains.len();
        let map = if full {
            vec![FLUID; self.nx * self.ny]
        } else {
            std::mem::take(&mut self.map)
        };
        let mut edit = MapEdit::new(map, std::mem::take(&mut self.seen));
        let (moved, entangled) = self.to_restamp(&stamps, pairs, full);
        if !full {
            self.unstamp(&mut edit, &moved, &entangled);
        }
        let stamped = if full {
            stamps.clone()
        } else {
            std::mem::take(&mut self.stamps)
        };
        self.stamps = self.restamp(&mut edit, &stamps, stamped, &moved, &entangled, full);
        let bridges = self.bridge(&mut edit, &stamps, pairs);
        let bridges_before = std::mem::replace(&mut self.bridges, bridges);
        self.update_motion(grains);
        // Nothing moved and nothing moves: links, moving terms (zero) and centres are as
        // they were; only the (zero) impulses are due.
        if !full && moved.is_empty() && self.bridges == bridges_before && self.seen_at_rest() {
            (self.map, self.seen) = edit.finish();
            return Ok(vec![[0.0; 2]; grains.len()]);
        }
        let motion = self.rigid_motions(grains, &centers);
        // The circles the interpolated links see (halfway links ignore them: not built
        // at every remap for nothing).
        if fluid.boundary_scheme().interpolates() {
            fluid.set_disks(
                stamps
                    .iter()
                    .map(|s| [s.center[0], s.center[1], s.radius])
                    .collect(),
            );
        }
        let impulse = if full {
            fluid.update_obstacles(edit.map.clone(), motion)
        } else {
            fluid.update_obstacle_nodes(&edit.changes(), motion)
        };
        (self.map, self.seen) = edit.finish();
        impulse.inspect_err(|_| {
            // The solver kept its old map: forget the stamps so the next remap is whole.
            self.stamps.clear();
        })
    }

    /// The grains' rigid motions in lattice units, as the fluid sees them (a fixed grain's
    /// motion is prescribed: its link damping is not needed).
    fn rigid_motions(&self, grains: &Grains, centers: &[[f64; 2]]) -> Vec<RigidMotion> {
        let u = &self.units;
        (0..grains.len())
            .map(|k| {
                let v = self.motion.0[k];
                RigidMotion {
                    center: centers[k],
                    velocity: [u.velocity_to_lattice(v[0]), u.velocity_to_lattice(v[1])],
                    omega: u.angular_velocity_to_lattice(self.motion.1[k]),
                    prescribed: grains.fixed[k],
                }
            })
            .collect()
    }

    /// The grain that moved most since the last remap: (index, distance in lattice
    /// spacings); None before the first remap or when the grains changed.
    pub fn largest_step_displacement(&self, grains: &Grains) -> Option<(usize, f64)> {
        if self.last.0 != grains.id {
            return None;
        }
        grains
            .pos
            .iter()
            .zip(&self.last.1)
            .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]) / self.units.h)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Velocities (m/s) and angular velocities (rad/s) of the grains as the fluid saw them
    /// at the last remap: the ones to pair with the hydrodynamic force and torque in the
    /// power I_G = Σ (F·V + T ω).
    pub fn grain_motion_seen(&self) -> (&[[f64; 2]], &[f64]) {
        (&self.motion.0, &self.motion.1)
    }

    /// Stage "hydrodynamic forces → grains": the momentum exchanged in the last fluid step
    /// plus the remap impulse, in SI per metre of depth, becomes each grain's external force
    /// and torque for the DEM substeps that follow, except its self-damping part (Ladd's
    /// term −β V, −β_r ω from [`Solver::obstacle_link_damping`]), which the DEM applies at
    /// the current velocity in every substep.
    /// With [`HydroForce::TwoStepMean`] each grain gets the mean of this step's and the last
    /// step's (the last step's is taken as this one's for a grain that had none).
    pub fn transfer_forces<T: Real>(
        &mut self,
        fluid: &Solver<T>,
        dem: &mut Dem,
        impulse: &[[f64; 2]],
    ) {
        let u = self.units;
        let damping = fluid.obstacle_link_damping();
        let (v_seen, w_seen) = (&self.motion.0, &self.motion.1);
        let n = dem.grains.len();
        let (mut forces, mut torques) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut dampings = Vec::with_capacity(n);
        for k in 0..n {
            let f = fluid.obstacle_force(k);
            let j = impulse.get(k).copied().unwrap_or([0.0; 2]);
            let mut force = [u.force_to_si(f[0] + j[0]), u.force_to_si(f[1] + j[1])];
            let mut torque = u.torque_to_si(fluid.obstacle_torque(k));
            // The part due to the grain's own motion (Ladd's term, −β V_seen) acts in the
            // substeps on the current velocity instead: held over the substeps it would be
            // a feedback lagged by a step, which drives the bonded grains' rotational
            // vibrations (periods of a few fluid steps) instead of damping them
            // (docs/validation.md, "Coupled runs: stability"). The momentum difference,
            // −β V_seen Δt given against about −β ΔX received, telescopes over the steps
            // and does not drift (tests/coupling.rs).
            let d = damping.get(k).copied().unwrap_or([0.0; 4]);
            let b_si = [
                u.damping_to_si(d[0]),
                u.damping_to_si(d[1]),
                u.damping_to_si(d[2]),
                u.rotational_damping_to_si(d[3]),
            ];
            if let (Some(v), Some(w)) = (v_seen.get(k), w_seen.get(k)) {
                force[0] += b_si[0] * v[0] + b_si[1] * v[1];
                force[1] += b_si[1] * v[0] + b_si[2] * v[1];
                torque += b_si[3] * w;
            }
            forces.push(force);
            torques.push(torque);
            dampings.push(b_si);
        }
        let ids = dem.grains.id.clone();
        let averaged = self.hydro_force == HydroForce::TwoStepMean;
        // The last step's entry of each grain: the same index unless grains were removed.
        let same = averaged && self.last_force.0 == ids;
        let last: std::collections::HashMap<u32, usize> = if averaged && !same {
            self.last_force
                .0
                .iter()
                .enumerate()
                .map(|(k, &id)| (id, k))
                .collect()
        } else {
            Default::default()
        };
        for k in 0..ids.len() {
            let (mut f, mut t) = (forces[k], torques[k]);
            let j = if same {
                Some(k)
            } else {
                last.get(&ids[k]).copied()
            };
            if let Some(j) = j {
                let (pf, pt) = (self.last_force.1[j], self.last_force.2[j]);
                f = [0.5 * (f[0] + pf[0]), 0.5 * (f[1] + pf[1])];
                t = 0.5 * (t + pt);
            }
            // External force first, then damping (the DEM's running force sums are
            // updated in that order).
            dem.set_external(k, f, t);
            dem.set_damping(k, dampings[k]);
        }
        if averaged {
            self.last_force = (ids, forces, torques);
        }
    }
}
