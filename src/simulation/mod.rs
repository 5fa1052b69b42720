//! The simulation: owns the fluid, the grains and the coupling. [`Simulation::step`] is the
//! explicit list of stages of one time step. A fluid-only run is the same pipeline with no
//! grains attached.

mod build;
pub mod engine;
pub mod harness;

use crate::counters::{StageTimes, Stopwatch};
use crate::coupling::{Coupling, FreezePhase};
use crate::dem::Dem;
use crate::diagnostics::breakage::{HoleMap, LocatedBreak};
use crate::diagnostics::energy::{self, EnergyBudget};
use crate::diagnostics::erosion::{self, ErosionTracker, Profile};
use crate::lbm::{Real, Side, SideCondition, Solver};
use crate::scenario::Resolved;

/// Why a run stopped before its end, when the physics (not the user) stopped it: the
/// messages say what to change. `run` records the kind in `status.json`, and the analysis
/// of runs never counts such a run as eroded or as a bound.
#[derive(Debug, thiserror::Error)]
pub enum EarlyStop {
    #[error(
        "grain {id} moved {moved:.2} lattice spacings in one fluid step (limit \
         `grains.max_step_displacement_h` = {limit}) at step {step}, t = {time_s:.4e} s, at \
         ({:.4e}, {:.4e}) m with speed {speed:.3e} m/s: the moving boundary would skip nodes; \
         lower the pressure drop or Δt (`numerics.tau`), or raise the cohesion",
        position[0],
        position[1]
    )]
    GrainDisplacement {
        id: u32,
        moved: f64,
        limit: f64,
        step: u64,
        time_s: f64,
        position: [f64; 2],
        speed: f64,
    },
    #[error("the fluid diverged (non-finite density) at step {step}, t = {time_s:.4e} s: reduce the velocity (Mach number), move τ away from 0.5, or refine the resolution")]
    Diverged { step: u64, time_s: f64 },
    #[error(
        "the Mach number reached {mach:.3} at step {step}, t = {time_s:.4e} s (limit \
         `numerics.stop_mach` = {limit}): the flow is too fast for the lattice; lower the \
         pressure drop, lower τ or Δt (`numerics.tau`), or refine the resolution; the \
         outputs written so far are valid"
    )]
    MachLimit {
        mach: f64,
        limit: f64,
        step: u64,
        time_s: f64,
    },
}

impl EarlyStop {
    /// The kind, as `status.json` names it.
    pub fn kind(&self) -> &'static str {
        match self {
            EarlyStop::GrainDisplacement { .. } => "grain_displacement_limit",
            EarlyStop::Diverged { .. } => "diverged",
            EarlyStop::MachLimit { .. } => "mach_limit",
        }
    }
}

/// What a checkpoint of a simulation holds (written with bincode).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct SimState<G> {
    pub fluid: crate::lbm::solver::SolverState,
    pub grains: Option<G>,
    pub coupling: Option<Coupling>,
    pub erosion: Option<ErosionTracker>,
    pub initial_bonds: usize,
    pub energy: EnergyBudget,
    pub pending_removal: Option<Vec<Option<usize>>>,
    /// The engine-compatible coupling's state (`grains.coupling_model = "yade_lbm"`).
    pub engine: Option<crate::coupling::yade_lbm::EngineSnapshot>,
}

/// A running simulation.
pub struct Simulation<T: Real> {
    pub resolved: Resolved,
    pub fluid: Solver<T>,
    /// The grains, if the scenario has any.
    pub grains: Option<Dem>,
    /// Bonds made at the start.
    pub initial_bonds: usize,
    /// How the fluid and the grains meet: not at all, through erosim's coupling, or
    /// through the paper's engine.
    pub fluid_model: FluidModel,
    /// Eroded mass bookkeeping, when `[erosion]` is set.
    pub erosion: Option<ErosionTracker>,
    /// The energy budget (diagnostics::energy).
    pub energy: EnergyBudget,
    /// Mean diameter of the free grains at the start, m (0 without grains): the d_mean of
    /// the near-grain dissipation curve.
    pub initial_mean_diameter_m: f64,
    /// Grains removed from the DEM at the end of the last step whose nodes the coupling
    /// frees at the start of the next (`Dem::remove_grains`' mapping), so that what is
    /// sampled after a step sees the fluid as the step left it.
    pending_removal: Option<Vec<Option<usize>>>,
    /// Wall time spent in the coupling and grain stages of [`Simulation::step`] (not part
    /// of a checkpoint; the fluid's own stages are in `fluid.times()`).
    pub times: StageTimes,
    /// The energy terms the last step evaluated, with the step they belong to (not part of
    /// a checkpoint: after a resume they are evaluated afresh).
    evaluated: EvaluatedTerms,
    /// Long steps only (the last one took more than `signals::LONG_STEP_S`): the state
    /// before the step in progress, with its step, which a stop inside it checkpoints.
    state_before_step: Option<(u64, Vec<u8>)>,
    /// Wall time of the last step, s.
    last_step_wall_s: f64,
}

/// How the fluid and the grains meet.
pub enum FluidModel {
    /// No grains, or grains beside the fluid without interacting (`grains.coupled = false`).
    Bare,
    /// erosim's coupling: the grains resolved on `fluid` as moving obstacles.
    Resolved(Box<Coupling>),
    /// The paper's engine in place of the coupling and of stepping `fluid`, with
    /// `grains.coupling_model = "yade_lbm"` ([`engine`]).
    Engine(Box<engine::EngineFluid>),
}

impl FluidModel {
    /// erosim's coupling, when the grains are coupled with it.
    pub fn coupling(&self) -> Option<&Coupling> {
        match self {
            FluidModel::Resolved(c) => Some(c.as_ref()),
            _ => None,
        }
    }

    /// The paper's engine, with `grains.coupling_model = "yade_lbm"`.
    pub fn engine(&self) -> Option<&engine::EngineFluid> {
        match self {
            FluidModel::Engine(e) => Some(e.as_ref()),
            _ => None,
        }
    }
}

/// The energy terms of the energy budget last evaluated by a step, with that step.
#[derive(Clone, Copy, Debug, Default)]
struct EvaluatedTerms {
    surface: Option<(u64, energy::SurfacePowers)>,
    volume: Option<(u64, energy::VolumeTerms)>,
}

impl<T: Real> Simulation<T> {
    /// Builds the lattice (fluid at its initial state) and the grains (assembly generated
    /// or loaded, bonded if asked) from a resolved scenario.
    pub fn new(resolved: Resolved) -> anyhow::Result<Self> {
        let mut fluid =
            Solver::<T>::with_boundaries(resolved.solver_config(), resolved.boundary_config())?;
        let (rho, u) = (resolved.initial_density, resolved.initial_velocity_lattice);
        fluid.initialize(|_, _| (rho, u));
        let grains = match &resolved.grains {
            Some(g) => Some(build::dem(g, &resolved.disks)?.0),
            None => None,
        };
        let initial_bonds = grains.as_ref().map_or(0, |g| g.contact_counts().bonded);
        let engine_model = resolved.grains.as_ref().is_some_and(|g| {
            g.spec.coupled
                && g.spec.coupling_model == crate::scenario::config::CouplingModel::YadeLbm
        });
        let fluid_model = if engine_model {
            FluidModel::Engine(Box::new(engine::EngineFluid::new(&resolved)?))
        } else {
            build::coupling(&resolved)
                .map_or(FluidModel::Bare, |c| FluidModel::Resolved(Box::new(c)))
        };
        let erosion = build::erosion_tracker(&resolved, grains.as_ref());
        let mut sim = Simulation {
            resolved,
            fluid,
            grains,
            initial_bonds,
            fluid_model,
            erosion,
            energy: EnergyBudget::default(),
            initial_mean_diameter_m: 0.0,
            times: StageTimes::default(),
            state_before_step: None,
            last_step_wall_s: 0.0,
            pending_removal: None,
            evaluated: EvaluatedTerms::default(),
        };
        if let Some(dem) = &sim.grains {
            let g = &dem.grains;
            let free: Vec<f64> = (0..g.len())
                .filter(|&k| !g.fixed[k])
                .map(|k| 2.0 * g.radius[k])
                .collect();
            if !free.is_empty() {
                sim.initial_mean_diameter_m = free.iter().sum::<f64>() / free.len() as f64;
            }
        }
        sim.energy = EnergyBudget::new(
            0.0,
            sim.surface_powers(),
            energy::volume_terms(&sim.fluid, &sim.resolved.units),
        );
        Ok(sim)
    }

    /// Serialises the state (fluid, grains with their contacts and bonds, coupling history,
    /// eroded mass) for a checkpoint.
    pub fn checkpoint_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let state = SimState {
            fluid: self.fluid.state(),
            grains: self.grains.as_ref(),
            coupling: self.fluid_model.coupling().cloned(),
            erosion: self.erosion.clone(),
            initial_bonds: self.initial_bonds,
            energy: self.energy.clone(),
            pending_removal: self.pending_removal.clone(),
            engine: self.fluid_model.engine().map(|e| e.snapshot()),
        };
        Ok(bincode::serialize(&state)?)
    }

    /// Restores a state written by [`Self::checkpoint_bytes`] into a simulation built from
    /// the same resolved scenario.
    pub fn restore_bytes(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        let state: SimState<Dem> = bincode::deserialize(bytes)?;
        self.fluid.restore(state.fluid)?;
        self.grains = state.grains;
        self.erosion = state.erosion;
        self.initial_bonds = state.initial_bonds;
        self.energy = state.energy;
        self.pending_removal = state.pending_removal;
        match (&mut self.fluid_model, state.coupling, state.engine) {
            (FluidModel::Resolved(c), Some(saved), None) => **c = saved,
            (FluidModel::Engine(e), None, Some(snapshot)) => e.restore(snapshot)?,
            (FluidModel::Bare, None, None) => {}
            _ => anyhow::bail!(
                "the checkpoint and the scenario differ in `grains.coupled` or `grains.coupling_model`"
            ),
        }
        self.evaluated = EvaluatedTerms::default();
        Ok(())
    }

    /// The surface powers of the energy budget now (P_F, moving walls, I_G).
    pub fn surface_powers(&self) -> energy::SurfacePowers {
        energy::surface_powers(
            &self.fluid,
            &self.resolved.units,
            self.grains
                .as_ref()
                .map(|d| (d, self.fluid_model.coupling())),
        )
    }

    /// The cumulative energies now (diagnostics::energy), from the budget and the present
    /// powers (`surface` from [`Self::surface_powers`], `volume` the volume terms).
    pub fn energy_totals(
        &self,
        surface: energy::SurfacePowers,
        volume: energy::VolumeTerms,
    ) -> energy::EnergyTotals {
        let mut t = self.energy.totals(self.time_s(), surface, volume);
        t.removal = self
            .fluid_model
            .coupling()
            .map_or(0.0, |c| c.removal_energy_j_m);
        t
    }

    /// The grains as the fluid sees them (centres and hydrodynamic radii, m), for the
    /// near-grain dissipation curve; None unless the grains are coupled.
    pub fn hydrodynamic_disks(&self) -> Option<Vec<([f64; 2], f64)>> {
        let dem = self.grains.as_ref()?;
        let g = &dem.grains;
        let ratio = |k| match &self.fluid_model {
            FluidModel::Resolved(c) => Some(c.hydrodynamic_ratio(k)),
            FluidModel::Engine(e) => Some(e.coupling.rad_factor),
            FluidModel::Bare => None,
        };
        (0..g.len())
            .map(|k| Some((g.pos[k], g.radius[k] * ratio(k)?)))
            .collect()
    }

    /// r_h/r of the free grains as the fluid sees them (1 without a coupling).
    pub fn hydrodynamic_radius_ratio(&self) -> f64 {
        match &self.fluid_model {
            FluidModel::Resolved(c) => c.radius_ratio,
            FluidModel::Engine(e) => e.coupling.rad_factor,
            FluidModel::Bare => 1.0,
        }
    }

    /// The near-grain dissipation curve of `fields` (diagnostics::energy); None unless the
    /// grains are coupled, and at the start (fluid at rest).
    pub fn near_grain_curve(&self, fields: &crate::lbm::macroscopic::Fields) -> Option<Vec<f64>> {
        let disks = self.hydrodynamic_disks()?;
        if self.initial_mean_diameter_m <= 0.0 || self.steps() == 0 {
            return None;
        }
        Some(energy::near_grain_dissipation(
            fields,
            |x, y| self.fluid.node_weight(x, y),
            self.resolved.derived.first_node_m,
            self.resolved.units.h,
            &disks,
            self.initial_mean_diameter_m,
        ))
    }

    /// Energy budget after a step: the surface terms (every step when `every_step`), the
    /// volume terms every `output.energy_every_steps` steps.
    fn observe_energy(&mut self, every_step: bool) {
        let due = self
            .steps()
            .is_multiple_of(self.resolved.derived.energy_every_steps);
        let t = self.time_s();
        if every_step || due {
            self.add_surface_powers(t);
        }
        if due {
            let v = energy::volume_terms(&self.fluid, &self.resolved.units);
            self.energy.add_volume(t, v);
            self.evaluated.volume = Some((self.steps(), v));
        }
        if self
            .steps()
            .is_multiple_of(self.resolved.derived.lattice_energy_every_steps)
        {
            let lattice = std::mem::take(&mut self.energy.lattice_pending);
            self.energy.add_lattice(t, lattice, &self.resolved.units);
        }
    }

    /// Whether the next step is measured for the lattice energy balance: the two steps
    /// before each multiple of `output.lattice_energy_every_steps`, so that the balance
    /// spans both parities of the step.
    fn measures_next_step(&self) -> bool {
        let every = self.resolved.derived.lattice_energy_every_steps;
        let k = self.steps();
        self.fluid_model.engine().is_none()
            && ((k + 1).is_multiple_of(every) || (k + 2).is_multiple_of(every))
    }

    /// Adds the surface powers of the present state to the budget at `time`.
    fn add_surface_powers(&mut self, time: f64) {
        let s = self.surface_powers();
        self.energy.add_surface(time, s);
        self.evaluated.surface = Some((self.steps(), s));
    }

    /// The surface powers and volume terms of the present state: those the step evaluated
    /// when it evaluated them at this step (the fluid has not changed since), else
    /// evaluated now. I_G is the step's, before its removals.
    pub fn present_energy_terms(&self) -> (energy::SurfacePowers, energy::VolumeTerms) {
        fn at<V>(step: u64, t: Option<(u64, V)>) -> Option<V> {
            t.filter(|(s, _)| *s == step).map(|(_, v)| v)
        }
        let step = self.steps();
        let surface = at(step, self.evaluated.surface).unwrap_or_else(|| self.surface_powers());
        let volume = at(step, self.evaluated.volume)
            .unwrap_or_else(|| energy::volume_terms(&self.fluid, &self.resolved.units));
        (surface, volume)
    }

    /// The hole-averaged velocity profile of `fields` (`[erosion]` set-ups; the whole
    /// length otherwise).
    pub fn hole_profile(&self, fields: &crate::lbm::macroscopic::Fields) -> Profile {
        let r = &self.resolved;
        let hole = r
            .erosion
            .as_ref()
            .map_or([0.0, f64::INFINITY], |e| e.hole_x_m);
        let sides = self.fluid.sides();
        let wall = |s: Side| matches!(sides.get(s), SideCondition::Wall { .. });
        erosion::hole_profile(
            fields,
            &r.units,
            r.derived.first_node_m,
            hole,
            (wall(Side::Bottom), wall(Side::Top)),
        )
    }

    /// The bonds broken since the last call, located against the hole as the grains are
    /// now ([`Simulation::hole_map`]) and counted in the erosion bookkeeping; none without
    /// `[erosion]`. Called
    /// at each time-series sample, so a bond is located up to one sample interval after
    /// it broke (its time is exact).
    pub fn locate_bond_breaks(&mut self) -> Vec<LocatedBreak> {
        let breaks = match (self.grains.as_mut(), &self.erosion) {
            (Some(dem), Some(_)) => dem.take_bond_breaks(),
            _ => return Vec::new(),
        };
        // Most samples have none: no hole map then.
        let hole = match (breaks.is_empty(), self.hole_map()) {
            (false, Some(hole)) => hole,
            _ => return Vec::new(),
        };
        let tracker = self.erosion.as_mut().expect("checked above");
        tracker.breakage.record(&breaks, &hole)
    }

    /// The hole as the grains are now (`diagnostics::breakage`: bins and minimum hole
    /// height of one mean diameter at the start, near within two), with `[erosion]` and
    /// grains.
    pub fn hole_map(&self) -> Option<HoleMap> {
        let (dem, _) = (self.grains.as_ref()?, self.erosion.as_ref()?);
        let d = &self.resolved.derived;
        let (h, o) = (d.lattice_spacing_m, d.first_node_m);
        let x = [o[0] - 0.5 * h, o[0] + (d.nx as f64 - 0.5) * h];
        let y = [o[1] - 0.5 * h, o[1] + (d.ny as f64 - 0.5) * h];
        let dm = self.initial_mean_diameter_m;
        if dm <= 0.0 {
            return None;
        }
        Some(HoleMap::new(&dem.grains, x, y, dm, dm, 2.0 * dm))
    }

    /// DEM substeps per fluid step.
    fn substeps(&self) -> u64 {
        self.resolved
            .derived
            .grains
            .as_ref()
            .map_or(1, |g| g.substeps)
    }

    /// One time step, in this order (with erosim's coupling; [`FluidModel`] says which
    /// stages a run has):
    /// 1. the open sides' ramp for this step;
    /// 2. the grains' largest displacement since the last remap against its limit;
    /// 3. removal: the grains removed at the end of the last step leave the fluid;
    /// 4. remap: nodes covered and uncovered by the grains, links carrying the grains'
    ///    surface velocities;
    /// 5. fluid: stream and collide, then the boundary passes (walls, obstacles and grains
    ///    by bounce-back, with the momentum exchanged on each link);
    /// 6. hydrodynamic force and torque → grains (held from the freeze on with
    ///    `grains.freeze_hydrodynamic_forces_s`);
    /// 7. grains: `substeps` DEM steps (contacts, bonds, velocity Verlet) with that force
    ///    held constant (none while the grains are held during the ramp);
    /// 8. the energy budget's terms, then the grains past the removal plane are removed.
    ///
    /// With the paper's engine, stages 2–6 are one LB step of the engine, and the engine's
    /// state is mirrored into `fluid` after the DEM substeps.
    pub fn step(&mut self) -> anyhow::Result<()> {
        self.step_mirroring(true)
    }

    /// [`Self::step`]; with the engine-compatible coupling, `whole_mirror` asks for the
    /// whole lattice to be mirrored into `fluid` after it (else only where the step's
    /// diagnostics read it).
    fn step_mirroring(&mut self, whole_mirror: bool) -> anyhow::Result<()> {
        let started = std::time::Instant::now();
        self.set_ramp();
        let n = self.substeps();
        let limits = self.resolved.limits;
        let held =
            limits.hold_grains_during_ramp && self.steps() < self.resolved.derived.ramp_steps;
        let measure = self.measures_next_step();
        let freeze = FreezePhase::at(
            self.time_s(),
            self.resolved
                .grains
                .as_ref()
                .and_then(|g| g.spec.freeze_hydrodynamic_forces_s),
        );
        match (&mut self.grains, &mut self.fluid_model) {
            (Some(dem), FluidModel::Engine(engine)) => {
                let t = Stopwatch::start();
                let scale = ramp_scale(self.fluid.steps(), self.resolved.derived.ramp_steps);
                engine.lb_step(dem, scale);
                t.add_to(&mut self.times.forces_s);
                if !held {
                    let t = Stopwatch::start();
                    // The engine's first LB step is followed by two LB steps' worth of DEM
                    // iterations (its LB clock lags by one LB step).
                    let n = if self.fluid.steps() == 0 { 2 * n } else { n };
                    run_substeps(dem, n, started, self.fluid.steps() + 1)?;
                    t.add_to(&mut self.times.dem_s);
                }
                let t = Stopwatch::start();
                let every = self.resolved.derived.energy_every_steps;
                let whole = (self.fluid.steps() + 1).is_multiple_of(every) || whole_mirror;
                engine.mirror(&mut self.fluid, dem, whole)?;
                t.add_to(&mut self.times.remap_s);
            }
            (Some(dem), FluidModel::Resolved(coupling)) => {
                if let Some((k, moved)) = coupling.largest_step_displacement(&dem.grains) {
                    let limit = limits.max_step_displacement_h;
                    if moved > limit {
                        let g = &dem.grains;
                        return Err(EarlyStop::GrainDisplacement {
                            id: g.id[k],
                            moved,
                            limit,
                            step: self.fluid.steps(),
                            time_s: self.fluid.steps() as f64 * self.resolved.units.dt,
                            position: g.pos[k],
                            speed: g.vel[k][0].hypot(g.vel[k][1]),
                        }
                        .into());
                    }
                }
                let t = Stopwatch::start();
                if let Some(mapping) = self.pending_removal.take() {
                    coupling.remove(&mapping, &mut self.fluid)?;
                }
                let impulse =
                    coupling.map_grains(&mut self.fluid, &dem.grains, dem.pairs().ends())?;
                t.add_to(&mut self.times.remap_s);
                step_fluid(
                    &mut self.fluid,
                    &mut self.energy,
                    measure,
                    &mut self.times.diagnostics_s,
                );
                let t = Stopwatch::start();
                match freeze {
                    FreezePhase::Frozen => coupling.hold_forces(dem),
                    FreezePhase::Averaging => {
                        coupling.transfer_forces(&self.fluid, dem, &impulse);
                        coupling.sum_held_forces(dem);
                    }
                    FreezePhase::Coupled => coupling.transfer_forces(&self.fluid, dem, &impulse),
                }
                t.add_to(&mut self.times.forces_s);
                if !held {
                    let t = Stopwatch::start();
                    run_substeps(dem, n, started, self.fluid.steps())?;
                    t.add_to(&mut self.times.dem_s);
                }
            }
            (Some(dem), FluidModel::Bare) => {
                step_fluid(
                    &mut self.fluid,
                    &mut self.energy,
                    measure,
                    &mut self.times.diagnostics_s,
                );
                if !held {
                    let t = Stopwatch::start();
                    run_substeps(dem, n, started, self.fluid.steps())?;
                    t.add_to(&mut self.times.dem_s);
                }
            }
            (None, _) => step_fluid(
                &mut self.fluid,
                &mut self.energy,
                measure,
                &mut self.times.diagnostics_s,
            ),
        }
        let t = Stopwatch::start();
        // Before the removal: I_G pairs each grain's force with its motion.
        self.observe_energy(true);
        self.remove_eroded();
        t.add_to(&mut self.times.diagnostics_s);
        Ok(())
    }

    /// Grains whose centres passed the removal plane leave the simulation; their mass is
    /// added to the eroded mass (each grain once: it is gone afterwards).
    fn remove_eroded(&mut self) {
        let (Some(dem), Some(tracker), Some(e)) =
            (&mut self.grains, &mut self.erosion, &self.resolved.erosion)
        else {
            return;
        };
        let t = self.fluid.steps() as f64 * self.resolved.units.dt;
        let gone: Vec<usize> = (0..dem.grains.len())
            .filter(|&k| !dem.grains.fixed[k] && dem.grains.pos[k][0] > e.removal_plane_x_m)
            .collect();
        if gone.is_empty() {
            return;
        }
        for &k in &gone {
            tracker.record(t, dem.grains.mass[k]);
        }
        let ids: Vec<u32> = gone.iter().map(|&k| dem.grains.id[k]).collect();
        let mapping = dem.remove_grains(&ids);
        if self.fluid_model.coupling().is_some() {
            // Composed with a removal the coupling has not seen yet.
            self.pending_removal = Some(match self.pending_removal.take() {
                Some(first) => first.iter().map(|m| m.and_then(|i| mapping[i])).collect(),
                None => mapping,
            });
        }
    }

    /// Advances `n` steps. Without grains the fluid may fuse pairs of steps (bit-identical
    /// to single steps, see `Solver::run`).
    pub fn advance(&mut self, n: u64) -> anyhow::Result<()> {
        let advanced = self.advance_steps(n);
        // The engine's state, whole, for whatever reads the fluid next.
        if let (FluidModel::Engine(e), Some(dem)) = (&mut self.fluid_model, &self.grains) {
            e.mirror(&mut self.fluid, dem, true)?;
        }
        advanced
    }

    fn advance_steps(&mut self, n: u64) -> anyhow::Result<()> {
        let mut left = n;
        // Step by step while the open sides are ramped or grains move; then fused.
        // A signal ends the advance between two steps (the caller checkpoints there).
        while left > 0
            && (self.grains.is_some() || self.steps() < self.resolved.derived.ramp_steps)
            && crate::signals::requested().is_none()
        {
            self.state_before_step = if self.last_step_wall_s > crate::signals::LONG_STEP_S {
                Some((self.steps(), self.checkpoint_bytes()?))
            } else {
                None
            };
            let t = std::time::Instant::now();
            self.step_mirroring(false)?;
            self.last_step_wall_s = t.elapsed().as_secs_f64();
            self.state_before_step = None;
            left -= 1;
        }
        // Fused runs stop at every evaluation of the energy budget, and one step before it
        // for the surface terms alone: the trapezoid intervals then join steps of opposite
        // parity, which averages out the staggered mode a pressure step excites (the
        // surface terms oscillate with period two steps, docs/validation.md).
        let every = self.resolved.derived.energy_every_steps;
        let lattice_every = self.resolved.derived.lattice_energy_every_steps;
        while left > 0 && crate::signals::requested().is_none() {
            let r = self.steps() % every;
            // Steps to the next stop: the step before a multiple of `every`, or the multiple.
            let to_next = if r + 1 < every { every - 1 - r } else { 1 };
            // The two steps before a multiple of `lattice_every` are taken one by one,
            // measured for the lattice energy balance.
            let measure = self.measures_next_step();
            let to_measured = lattice_every - 2 - self.steps() % lattice_every;
            // Chunks of at most ~LONG_STEP_S of wall time, so that a signal is seen soon
            // (fused runs are bit-identical to single steps: any chunking gives the same).
            let per_signal_check =
                (crate::signals::LONG_STEP_S / self.last_step_wall_s.max(1e-9)) as u64;
            let chunk = if measure {
                1
            } else {
                left.min(to_next)
                    .min(to_measured)
                    .min(per_signal_check.max(2))
            };
            self.set_ramp();
            let t = std::time::Instant::now();
            if measure {
                step_fluid(
                    &mut self.fluid,
                    &mut self.energy,
                    true,
                    &mut self.times.diagnostics_s,
                );
            } else {
                self.fluid.run(chunk);
            }
            self.last_step_wall_s = t.elapsed().as_secs_f64() / chunk as f64;
            left -= chunk;
            let t0 = std::time::Instant::now();
            if every > 1 && self.steps() % every == every - 1 {
                self.add_surface_powers(self.time_s());
            }
            self.observe_energy(false);
            self.times.diagnostics_s += t0.elapsed().as_secs_f64();
        }
        Ok(())
    }

    /// The state before the step a signal interrupted, with its step (see
    /// [`crate::signals`]), if that step was long enough to keep one.
    pub fn take_state_before_step(&mut self) -> Option<(u64, Vec<u8>)> {
        self.state_before_step.take()
    }

    /// Open-boundary targets for the coming step: the fraction (step + 1)/ramp_steps of the
    /// way from the initial state, capped at 1.
    fn set_ramp(&mut self) {
        let scale = ramp_scale(self.steps(), self.resolved.derived.ramp_steps);
        self.fluid.set_open_ramp(crate::lbm::solver::OpenRamp {
            scale,
            reference_density: self.resolved.initial_density,
        });
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.fluid.steps()
    }

    /// Physical time, s.
    pub fn time_s(&self) -> f64 {
        self.fluid.steps() as f64 * self.resolved.units.dt
    }
}

/// One fluid step; `measure`: with the lattice energy balance over it, added to the steps
/// measured towards the next evaluation of the volume terms (`EnergyBudget::lattice_pending`).
/// The step itself is booked by the solver's own timers, the passes that measure its balance
/// before and after it in `diagnostics_s`.
fn step_fluid<T: Real>(
    fluid: &mut Solver<T>,
    budget: &mut EnergyBudget,
    measure: bool,
    diagnostics_s: &mut f64,
) {
    if measure {
        let stepped = |t: crate::counters::SolverTimes| t.stream_collide_s + t.boundaries_s;
        let (before, started) = (stepped(fluid.times()), std::time::Instant::now());
        let step = fluid.step_measuring_energy();
        let passes = started.elapsed().as_secs_f64() - (stepped(fluid.times()) - before);
        *diagnostics_s += passes.max(0.0);
        budget.lattice_pending = budget.lattice_pending.then(&step);
    } else {
        fluid.step();
    }
}

/// The open sides' fraction of their targets for the step after `steps` steps: (steps +
/// 1)/`ramp` of the way from the initial state, capped at 1 (1 without a ramp).
fn ramp_scale(steps: u64, ramp: u64) -> f64 {
    if ramp == 0 {
        1.0
    } else {
        ((steps + 1) as f64 / ramp as f64).min(1.0)
    }
}

/// `n` DEM substeps (as `Dem::run`), abandoned when a signal asks to stop and the step
/// begun at `started` has run longer than `signals::LONG_STEP_S` (`step`: the fluid steps
/// taken, for the message); a short step is finished first.
fn run_substeps(
    dem: &mut Dem,
    n: u64,
    started: std::time::Instant,
    step: u64,
) -> Result<(), crate::signals::StoppedBySignal> {
    for k in 0..n {
        if k % 64 == 63
            && crate::signals::requested().is_some()
            && started.elapsed().as_secs_f64() > crate::signals::LONG_STEP_S
        {
            crate::signals::check(|| {
                format!("inside step {step} (after {k} of its {n} DEM substeps)")
            })?;
        }
        dem.step();
    }
    Ok(())
}
