//! `grains.coupling_model = "yade_lbm"`: a scenario's grains under the paper's engine
//! (`coupling::yade_lbm` on `lbm::shell`) inside the simulation's pipeline.
//!
//! The engine's lattice is the scenario's, with one solid wall row below and above the
//! fluid rows (the halfway walls of the scenario lie where the engine's bounce-back puts
//! them, half a spacing beyond the first and last fluid rows). Each step is one LB step
//! of the engine, then the DEM substeps with its force, the first step's doubled (the
//! engine's LB clock lags the DEM's by one LB step). The solver (`Simulation::fluid`) is
//! not stepped: it mirrors the engine's populations and shells, so that every output, the
//! energy budget included, reads the engine's state as it reads erosim's own. The edge
//! columns (the open sides' powers) are mirrored at every step, the whole lattice where
//! the volume terms are due and at the end of each advance.

use crate::coupling::yade_lbm::{DiscState, EngineCoupling, EngineSnapshot};
use crate::dem::Dem;
use crate::lbm::lattice::W;
use crate::lbm::shell::{EngineRule, ShellLattice};
use crate::lbm::{Real, RigidMotion, Solver, FLUID};
use crate::scenario::Resolved;

/// The engine's fluid and coupling of a simulation.
pub struct EngineFluid {
    pub coupling: EngineCoupling,
    /// Gauge pressure of the left side at the end of its ramp, Pa (the right side's is 0).
    inlet_pressure_pa: f64,
    discs: Vec<DiscState>,
    /// The solver mirrors the whole lattice as of this step.
    mirrored: Option<u64>,
}

impl EngineFluid {
    /// The engine's lattice of a resolved scenario (checked by `scenario::grains` to suit
    /// it: BGK, walls below and above, pressure sides left and right).
    pub fn new(r: &Resolved) -> anyhow::Result<Self> {
        let d = &r.derived;
        let g = r
            .grains
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the engine-compatible coupling needs grains"))?;
        let (rules, mean) = EngineRule::engine_without(&g.spec.engine_rules_off);
        let lattice = ShellLattice::new(d.nx, d.ny + 2, d.tau, [0.0, (d.ny + 1) as f64], rules);
        let h = r.units.h;
        let mut coupling = EngineCoupling::new(
            lattice,
            [h, r.units.dt, r.fluid.density_kg_m3],
            g.spec.hydrodynamic_radius_ratio,
            [d.first_node_m[0], d.first_node_m[1] - h],
        );
        coupling.two_step_mean = mean
            && g.spec
                .hydrodynamic_force
                .unwrap_or(crate::coupling::HydroForce::TwoStepMean)
                == crate::coupling::HydroForce::TwoStepMean;
        let inlet_pressure_pa = r.inlet_pressure_pa();
        Ok(EngineFluid {
            coupling,
            inlet_pressure_pa,
            discs: Vec::new(),
            mirrored: None,
        })
    }

    /// One LB step with the grains where they are and the inlet at `scale` of its pressure;
    /// the engine's force and torque are then applied to every grain (held until the next
    /// LB step, as the engine re-applies them at every DEM step).
    pub fn lb_step(&mut self, dem: &mut Dem, scale: f64) {
        let g = &dem.grains;
        DiscState::fill_from_grains(g, &mut self.discs);
        self.coupling
            .lb_step(&self.discs, scale * self.inlet_pressure_pa);
        for k in 0..self.discs.len() {
            dem.set_external(k, self.coupling.force[k], self.coupling.torque[k]);
        }
        self.mirrored = None;
    }

    /// Copies the engine's state into `fluid`: its populations (all nodes with `whole`, the
    /// first and last columns otherwise), and with `whole` its shells as `fluid`'s
    /// obstacles (owner: the grain's index) moving with the grains' motion; the step count.
    pub fn mirror<T: Real>(
        &mut self,
        fluid: &mut Solver<T>,
        dem: &Dem,
        whole: bool,
    ) -> anyhow::Result<()> {
        let lat = &self.coupling.lattice;
        let steps = lat.steps();
        fluid.set_steps(steps);
        if self.mirrored == Some(steps) {
            return Ok(());
        }
        let (nx, ny) = (lat.nx, lat.ny - 2);
        let copy = |fluid: &mut Solver<T>, i: usize, j: usize| {
            let g: [f64; 9] = std::array::from_fn(|d| lat.population(i, j + 1, d) - W[d]);
            fluid.set_populations(i, j, &g);
        };
        if !whole {
            for j in 0..ny {
                copy(fluid, 0, j);
                copy(fluid, nx - 1, j);
            }
            return Ok(());
        }
        let mut solid = vec![FLUID; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                if let Some(k) = lat.shell_owner(i, j + 1) {
                    solid[j * nx + i] = k;
                }
            }
        }
        let (h, o) = (self.coupling.dx, self.coupling.origin);
        let c = self.coupling.c();
        let g = &dem.grains;
        let motion = (0..g.len())
            .map(|k| RigidMotion {
                center: [(g.pos[k][0] - o[0]) / h, (g.pos[k][1] - o[1]) / h - 1.0],
                velocity: [g.vel[k][0] / c, g.vel[k][1] / c],
                omega: g.omega[k] * self.coupling.dt,
                prescribed: false,
            })
            .collect();
        fluid.update_obstacles(solid, motion)?;
        for j in 0..ny {
            for i in 0..nx {
                copy(fluid, i, j);
            }
        }
        self.mirrored = Some(steps);
        Ok(())
    }

    pub fn snapshot(&self) -> EngineSnapshot {
        self.coupling.snapshot()
    }

    pub fn restore(&mut self, s: EngineSnapshot) -> anyhow::Result<()> {
        self.mirrored = None;
        self.coupling.restore(s)
    }
}
