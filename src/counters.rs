//! Wall-time counters of the stages of a step (a leaf module, as rapier keeps its
//! counters): the fluid's own stages ([`SolverTimes`], kept by `lbm::Solver`), the coupling
//! and grain stages ([`StageTimes`], kept by `Simulation`), and their sum with the rest of
//! the run ([`TimeBreakdown`], written to `summary.json`). None of them is part of a
//! checkpoint.

use serde::Serialize;

/// Wall time a solver spent in its steps, s: the stream-and-collide kernel with the
/// bounce-back links (fused row by row; fused double steps count whole), then the rest of
/// the boundary passes (force sums, periodic and open sides).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SolverTimes {
    pub stream_collide_s: f64,
    pub boundaries_s: f64,
}

/// A stage's wall-time counter started: [`Stopwatch::add_to`] adds the time since to a
/// [`StageTimes`] field (or any counter, s).
#[derive(Clone, Copy, Debug)]
pub struct Stopwatch(std::time::Instant);

impl Stopwatch {
    pub fn start() -> Self {
        Stopwatch(std::time::Instant::now())
    }

    /// Adds the seconds since the start to `counter`.
    pub fn add_to(self, counter: &mut f64) {
        *counter += self.0.elapsed().as_secs_f64();
    }
}

/// Wall time spent in the coupling and grain stages of the steps so far, s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Remap: restamping moved grains, cover/refill, link rebuild, moving terms.
    pub remap_s: f64,
    /// Hydrodynamic forces → grains.
    pub forces_s: f64,
    /// DEM substeps.
    pub dem_s: f64,
    /// Energy budget terms (with the passes measuring the lattice's own balance around a
    /// measured step) and grain removal.
    pub diagnostics_s: f64,
}

/// Wall time per stage of the steps, s: what `erosim` measured around each stage (the
/// fields are flattened into one object in `summary.json`).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct TimeBreakdown {
    /// The fluid's own stages: kernel with the bounce-back, then the open sides and sums.
    #[serde(flatten)]
    pub fluid: SolverTimes,
    /// Remap, forces, DEM, energy terms.
    #[serde(flatten)]
    pub stages: StageTimes,
    /// The rest: time series, fields, pictures, checkpoints, progress.
    pub outputs_s: f64,
}

impl TimeBreakdown {
    /// The stages measured in a run of `wall_s` seconds; the rest counts as outputs.
    pub fn new(fluid: SolverTimes, stages: StageTimes, wall_s: f64) -> Self {
        let f = fluid.stream_collide_s + fluid.boundaries_s;
        let g = stages.remap_s + stages.forces_s + stages.dem_s + stages.diagnostics_s;
        TimeBreakdown {
            fluid,
            stages,
            outputs_s: (wall_s - f - g).max(0.0),
        }
    }
}
