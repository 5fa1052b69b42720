//! Running a resolved scenario into an output folder: the time loop, the outputs at their
//! intervals, and progress reporting (a progress bar on a terminal, plain lines otherwise).
//!
//! Files written (docs/outputs.md): `scenario.toml` (the scenario with every default
//! filled), `derived.toml` (derived quantities), `time_series.csv`, `fields_<step>.vti` and
//! `fields.pvd` (ParaView collection with physical times), `speed_<step>.png`, and with
//! grains `grains_<step>.vtp` + `grains.pvd`.

pub mod checkpoint;
pub mod files;
pub mod outputs;
pub mod plots;
pub mod series;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use crate::counters::TimeBreakdown;
use crate::diagnostics;
use crate::lbm::lattice::mach;
use crate::lbm::Real;
use crate::scenario::config::Precision;
use crate::scenario::Resolved;
use crate::simulation::{EarlyStop, Simulation};
use checkpoint::RunCheckpoint;
use files::{RunDir, RunStatus};
use outputs::{Outputs, Schedule};

/// How progress is shown.
#[derive(Clone, Debug)]
pub enum ProgressMode {
    /// Progress bar on a terminal, plain lines every 10 % otherwise.
    Auto,
    /// Nothing.
    Quiet,
    /// Nothing printed: the run keeps its state line (step, %, t, erosion state, time
    /// left) in the slot for whoever shows it (a campaign's progress).
    Shared(ProgressSlot),
}

/// A run's latest progress line, shared with the thread that shows it.
pub type ProgressSlot = std::sync::Arc<std::sync::Mutex<String>>;

/// Where and how to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    /// Replace the outputs of an earlier run in `out_dir`.
    pub overwrite: bool,
    pub progress: ProgressMode,
    /// Stop (with a checkpoint) once this step is reached, as an interrupt would (tests,
    /// and splitting a long run by hand).
    pub stop_at_step: Option<u64>,
}

pub use crate::signals::StoppedBySignal;

/// Where a run of `scenario` writes when no folder is given: `out/<file name>`, or
/// `out/default` for the built-in scenario.
pub fn default_out_dir(scenario: Option<&std::path::Path>) -> PathBuf {
    let stem = scenario
        .and_then(|p| p.file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "default".into());
    PathBuf::from("out").join(stem)
}

/// Whether SIGINT or SIGTERM asked the runs of this process to stop.
pub fn stop_requested() -> bool {
    crate::signals::requested().is_some()
}

/// `Err(StoppedBySignal)` when a signal asked the runs of this process to stop.
pub fn stopped_by_signal() -> anyhow::Result<()> {
    crate::signals::stopped()
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    Finished,
    /// Stopped by a signal or `stop_at_step`, with a checkpoint at that step.
    Stopped(u64),
    /// `resume` of a run that had finished after its checkpoint: nothing was changed.
    AlreadyFinished,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub steps: u64,
    pub simulated_s: f64,
    pub wall_s: f64,
    /// Million fluid-node updates per second over the whole run (outputs included).
    pub mlups: f64,
    pub files: Vec<PathBuf>,
    /// The figures written to `summary.json`.
    pub summary: crate::diagnostics::summary::Summary,
    pub end: RunEnd,
}

/// Runs a resolved scenario. The folder is locked ([`files::LOCK`]) while it runs.
pub fn run(resolved: Resolved, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    let dir = RunDir::new(&opts.out_dir);
    let _lock = dir.lock()?;
    dir.prepare(opts.overwrite)?;
    in_pool(resolved, opts, None)
}

/// Continues the run in `opts.out_dir` from its `checkpoint.bin`: the scenario is the one
/// the run wrote (`scenario.toml`), `resolved` its resolution; rows written after the
/// checkpoint are dropped, so the outputs end up as those of a run never interrupted.
/// Refuses a corrupt checkpoint and a scenario changed in other keys than
/// [`checkpoint::RESUME_SAFE_KEYS`]; a run that finished after its checkpoint is left as it
/// is ([`RunEnd::AlreadyFinished`]).
pub fn resume(resolved: Resolved, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    let dir = RunDir::new(&opts.out_dir);
    let _lock = dir.lock()?;
    let path = dir.file(files::CHECKPOINT);
    if let Some(status) = dir.read_status().filter(RunStatus::finished) {
        // Finished after this very checkpoint (or without one): nothing to do. A checkpoint
        // put back by hand is another file: the run continues from it.
        let id = checkpoint::checkpoint_id(&path);
        if id.is_none() || id == status.checkpoint {
            return Ok(RunSummary {
                steps: status.step,
                simulated_s: status.time_s,
                wall_s: 0.0,
                mlups: 0.0,
                files: Vec::new(),
                summary: Default::default(),
                end: RunEnd::AlreadyFinished,
            });
        }
    }
    let c = RunCheckpoint::read(&path)?;
    c.check_scenario(&resolved.scenario, dir.path())?;
    in_pool(resolved, opts, Some(c))
}

fn in_pool(
    resolved: Resolved,
    opts: &RunOptions,
    checkpoint: Option<RunCheckpoint>,
) -> anyhow::Result<RunSummary> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(resolved.derived.threads)
        .build()?;
    pool.install(|| match resolved.precision() {
        Precision::F64 => run_typed::<f64>(resolved, opts, checkpoint),
        Precision::F32 => run_typed::<f32>(resolved, opts, checkpoint),
    })
}

/// Restores the checkpoint `c` of the run in `dir` into `sim` and drops the rows the run
/// wrote after it (time series by step, profiles and near-grain curves by time).
fn restore<T: Real>(
    dir: &RunDir,
    sim: &mut Simulation<T>,
    c: &RunCheckpoint,
) -> anyhow::Result<()> {
    sim.restore_bytes(&c.sim)?;
    let (step, t) = (c.step, sim.time_s());
    dir.truncate_csv(files::TIME_SERIES, |r| {
        r.get(1).is_some_and(|&s| s <= step as f64)
    })?;
    for name in [
        files::NEAR_GRAIN,
        files::PROFILES,
        files::BOND_BREAKS,
        files::GRAINS_CSV,
    ] {
        if dir.file(name).exists() {
            dir.truncate_csv(name, |r| r.first().is_some_and(|&x| x <= t * (1.0 + 1e-12)))?;
        }
    }
    Ok(())
}

/// Progress of the time loop: a bar on a terminal, a line every 10 % otherwise.
struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    slot: Option<ProgressSlot>,
    start: Instant,
    steps: u64,
    first_step: u64,
    next_line: u64,
    /// MLUPS count every lattice node (as the benchmarks do), whatever the grains cover:
    /// the fluid-node count changes as grains are mapped, moved and removed.
    lattice_nodes: f64,
}

impl Progress {
    fn new(mode: ProgressMode, steps: u64, first_step: u64, lattice_nodes: f64) -> Self {
        let auto = matches!(mode, ProgressMode::Auto);
        let bar = (auto && std::io::stderr().is_terminal()).then(|| {
            let pb = ProgressBar::new(steps);
            pb.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} steps  {msg}  ETA {eta}",
                )
                .expect("valid template"),
            );
            pb
        });
        Progress {
            plain: auto && bar.is_none(),
            bar,
            slot: match mode {
                ProgressMode::Shared(slot) => Some(slot),
                _ => None,
            },
            start: Instant::now(),
            steps,
            first_step,
            next_line: (first_step / steps.div_ceil(10) + 1) * steps.div_ceil(10),
            lattice_nodes,
        }
    }

    fn mlups(&self, step: u64, elapsed: f64) -> f64 {
        self.lattice_nodes * (step - self.first_step) as f64 / elapsed / 1e6
    }

    /// Reports `step` at `time_s`; `state` is what the run shows of its physics (eroded
    /// fraction, intact bonds, max Ma), possibly empty.
    fn report(&mut self, step: u64, time_s: f64, state: impl FnOnce() -> String) {
        let elapsed = self.start.elapsed().as_secs_f64().max(1e-9);
        let mlups = self.mlups(step, elapsed);
        if let Some(slot) = &self.slot {
            let done = (step - self.first_step).max(1) as f64;
            let left_s = elapsed / done * (self.steps - step) as f64;
            let line = format!(
                "{:.0} %, t = {time_s:.3} s, {}~{left_s:.0} s left",
                100.0 * step as f64 / self.steps as f64,
                {
                    let s = state();
                    if s.is_empty() {
                        s
                    } else {
                        format!("{s}, ")
                    }
                }
            );
            *slot.lock().unwrap_or_else(|e| e.into_inner()) = line;
        } else if let Some(pb) = &self.bar {
            pb.set_position(step);
            pb.set_message(format!("t = {time_s:.4} s  {}  {mlups:.0} MLUPS", state()));
        } else if self.plain && (step >= self.next_line || step == self.steps) {
            let done = (step - self.first_step).max(1) as f64;
            let left_s = elapsed / done * (self.steps - step) as f64;
            errln!(
                "step {step}/{} ({:.0} %), t = {time_s:.4} s, {}{mlups:.0} MLUPS, {elapsed:.1} s elapsed, ~{left_s:.0} s left",
                self.steps,
                100.0 * step as f64 / self.steps as f64,
                {
                    let s = state();
                    if s.is_empty() { s } else { format!("{s}, ") }
                },
            );
            self.next_line += self.steps.div_ceil(10);
        }
    }

    /// Ends the report; returns the wall time of the loop and its MLUPS.
    fn finish(self, step: u64) -> (f64, f64) {
        if let Some(pb) = &self.bar {
            pb.finish();
        }
        let wall_s = self.start.elapsed().as_secs_f64();
        (wall_s, self.mlups(step, wall_s.max(1e-9)))
    }
}

fn run_typed<T: Real>(
    resolved: Resolved,
    opts: &RunOptions,
    checkpoint: Option<RunCheckpoint>,
) -> anyhow::Result<RunSummary> {
    let dir = RunDir::new(&opts.out_dir);
    crate::signals::install();
    let resuming = checkpoint.is_some();
    if !resuming {
        dir.write_toml(files::SCENARIO, &resolved.scenario)?;
        dir.write_toml(files::DERIVED, &resolved.derived)?;
    }
    let scenario_toml = toml::to_string(&resolved.scenario)?;
    let schedule = Schedule::new(&resolved.derived, &resolved.scenario.output);
    let dt = resolved.units.dt;
    let mut sim = open_simulation::<T>(resolved, &dir, resuming)?;
    if let (Some(dem), ProgressMode::Auto) = (&sim.grains, &opts.progress) {
        let c = dem.contact_counts();
        errln!(
            "grains: {} grains, {} contacts, {} bonds made at the start",
            dem.grains.len(),
            c.contacts,
            sim.initial_bonds
        );
    }
    if let Some(c) = &checkpoint {
        restore(&dir, &mut sim, c)?;
    }
    let mut out = Outputs::open(dir.clone(), &sim, resuming)?;
    if let Some(c) = checkpoint {
        out.rows = c.rows;
        out.vtk_entries = c.vtk_entries;
        out.grain_entries = c.grain_entries;
        out.files = c.files;
    } else {
        out.write(&sim, schedule.at_start(), &sim.fluid.fields(), &[])?;
    }
    let steps = sim.resolved.derived.steps;
    let lattice_nodes = sim.fluid.grid().interior_len() as f64;
    let mut progress = Progress::new(opts.progress.clone(), steps, sim.steps(), lattice_nodes);
    let looped = time_loop(
        &mut sim,
        &mut out,
        &schedule,
        opts,
        &mut progress,
        &scenario_toml,
    );
    let end = match looped {
        Ok(end) => end,
        Err(e) => return Err(loop_failed(&dir, &sim, e)),
    };
    let (wall_s, mlups) = progress.finish(sim.steps());
    if let RunEnd::Stopped(at) = end {
        out.files.push(dir.file(files::CHECKPOINT));
        let t = at as f64 * dt;
        write_status_at(&dir, at, t, RunStatus::STOPPED, None, None)?;
        return Ok(RunSummary {
            steps: at,
            simulated_s: t,
            wall_s,
            mlups,
            files: out.files,
            summary: Default::default(),
            end,
        });
    }
    finish_run(&dir, &sim, out, (wall_s, mlups), end)
}

/// Builds the simulation; stopped by a signal meanwhile, says so in `status.json`.
fn open_simulation<T: Real>(
    resolved: Resolved,
    dir: &RunDir,
    resuming: bool,
) -> anyhow::Result<Simulation<T>> {
    Simulation::<T>::new(resolved).inspect_err(|e| {
        if e.downcast_ref::<crate::signals::StoppedBySignal>()
            .is_some()
        {
            let message = if resuming {
                "stopped while the simulation was built; the checkpoint is unchanged"
            } else {
                "stopped before the first step: nothing to resume; run again"
            };
            write_status_at(dir, 0, 0.0, RunStatus::STOPPED, Some(message.into()), None).ok();
        }
    })
}

/// The time loop ended in error `e`: `status.json` says how (stopped, with the last
/// checkpoint, or the physics' or another failure), and `e` is returned.
fn loop_failed<T: Real>(dir: &RunDir, sim: &Simulation<T>, e: anyhow::Error) -> anyhow::Error {
    let (outcome, message) = match e.downcast_ref::<crate::signals::StoppedBySignal>() {
        Some(_) => (
            RunStatus::STOPPED,
            format!(
                "{e:#}; {}",
                match RunCheckpoint::read(&dir.file(files::CHECKPOINT)) {
                    Ok(c) => format!("the last checkpoint is at step {}", c.step),
                    Err(_) => "no checkpoint was written: nothing to resume".into(),
                }
            ),
        ),
        None => (
            e.downcast_ref::<EarlyStop>()
                .map_or(RunStatus::FAILED, EarlyStop::kind),
            format!("{e:#}"),
        ),
    };
    // Best effort: the error itself is what the caller must see.
    write_status(dir, sim, outcome, Some(message)).ok();
    e
}

/// A finished run's end: the summary, the end-of-run files, `status.json`, the checkpoint
/// kept or deleted.
fn finish_run<T: Real>(
    dir: &RunDir,
    sim: &Simulation<T>,
    mut out: Outputs,
    (wall_s, mlups): (f64, f64),
    end: RunEnd,
) -> anyhow::Result<RunSummary> {
    let steps = sim.resolved.derived.steps;
    let mut summary = diagnostics::summary::summarize(
        &out.header,
        &out.rows,
        (steps, sim.time_s(), wall_s, mlups),
        sim.resolved.fluid.kinematic_viscosity_m2_s,
        sim.resolved.erosion.as_ref().map(|e| e.hole_surface_m2),
    );
    summary.time_breakdown_s = TimeBreakdown::new(sim.fluid.times(), sim.times, wall_s);
    if let (Some(e), Some(t)) = (&mut summary.erosion, &sim.erosion) {
        e.first_bulk_failure_s = t.breakage.first_bulk_failure_s;
    }
    out.finish(sim, &mut summary)?;
    write_status_at(
        dir,
        sim.steps(),
        sim.time_s(),
        RunStatus::FINISHED,
        None,
        checkpoint::checkpoint_id(&dir.file(files::CHECKPOINT)),
    )?;
    out.files.push(dir.file(files::STATUS));
    if !sim.resolved.scenario.output.keep_checkpoint {
        let path = dir.file(files::CHECKPOINT);
        if path.exists() {
            std::fs::remove_file(&path)
                .with_context(|| format!("cannot delete {}", path.display()))?;
        }
        out.files.retain(|f| f != &path);
    }
    Ok(RunSummary {
        steps,
        simulated_s: sim.time_s(),
        wall_s,
        mlups,
        files: out.files,
        summary,
        end,
    })
}

/// Writes `status.json`: how the run ended, at the simulation's present step.
fn write_status<T: Real>(
    dir: &RunDir,
    sim: &Simulation<T>,
    outcome: &str,
    message: Option<String>,
) -> anyhow::Result<()> {
    write_status_at(dir, sim.steps(), sim.time_s(), outcome, message, None)
}

/// Writes `status.json`: how the run ended, at `step` (time `time_s`, s); `checkpoint`
/// the id of the checkpoint a finished run finished after.
fn write_status_at(
    dir: &RunDir,
    step: u64,
    time_s: f64,
    outcome: &str,
    message: Option<String>,
    checkpoint: Option<String>,
) -> anyhow::Result<()> {
    dir.write_json(
        files::STATUS,
        &RunStatus {
            outcome: outcome.into(),
            message,
            step,
            time_s,
            checkpoint,
        },
    )
}

/// What the progress shows of a run's physics: M_e/M_0 and the intact bonds of an erosion
/// run, the max Mach number of the last sample.
fn run_state<T: Real>(sim: &Simulation<T>, mach: Option<f64>) -> String {
    let mut parts = Vec::new();
    if let (Some(e), Some(dem)) = (&sim.erosion, &sim.grains) {
        parts.push(format!(
            "M_e/M_0 = {:.3}",
            e.eroded_mass_kg_m / e.initial_mass_kg_m.max(1e-300)
        ));
        parts.push(format!(
            "bonds {}/{}",
            dem.contact_counts().bonded,
            sim.initial_bonds
        ));
    }
    if let Some(m) = mach {
        parts.push(format!("Ma {m:.3}"));
    }
    parts.join(", ")
}

/// Advances from event to event (the next output, checkpoint or progress report), so the
/// solver can fuse pairs of steps in between; writes what falls due, checkpoints, stops on
/// a signal or at `opts.stop_at_step`.
fn time_loop<T: Real>(
    sim: &mut Simulation<T>,
    out: &mut Outputs,
    schedule: &Schedule,
    opts: &RunOptions,
    progress: &mut Progress,
    scenario_toml: &str,
) -> anyhow::Result<RunEnd> {
    let steps = sim.resolved.derived.steps;
    let stop_mach = sim.resolved.limits.stop_mach;
    let checkpoint_path = out.dir.file(files::CHECKPOINT);
    let checkpoint = |step: u64, sim_bytes: Vec<u8>, out: &Outputs| {
        RunCheckpoint {
            step,
            sim: sim_bytes,
            rows: out.rows.clone(),
            vtk_entries: out.vtk_entries.clone(),
            grain_entries: out.grain_entries.clone(),
            files: out.files.clone(),
            scenario_toml: scenario_toml.to_string(),
        }
        .write(&checkpoint_path)
    };
    let mut step = sim.steps();
    let mut last_mach = None;
    while step < steps {
        let mut target = schedule.next_event(step);
        if let Some(stop) = opts.stop_at_step.filter(|&s| s > step) {
            target = target.min(stop);
        }
        if let Err(e) = sim.advance(target - step) {
            // A long step abandoned for a signal: the state before it is the checkpoint
            // (no output falls between the two).
            if e.downcast_ref::<crate::signals::StoppedBySignal>()
                .is_some()
            {
                if let Some((at, bytes)) = sim.take_state_before_step() {
                    checkpoint(at, bytes, out)?;
                    return Ok(RunEnd::Stopped(at));
                }
            }
            return Err(e);
        }
        step = sim.steps();
        let last = step == steps;
        let due = schedule.at(step);
        if due.any() {
            let fields = sim.fluid.fields();
            if fields.rho.iter().any(|r| !r.is_finite()) {
                return Err(EarlyStop::Diverged {
                    step,
                    time_s: sim.time_s(),
                }
                .into());
            }
            let breaks = if due.time_series {
                sim.locate_bond_breaks()
            } else {
                Vec::new()
            };
            out.write(sim, due, &fields, &breaks)?;
            let mach = mach(fields.max_speed());
            last_mach = Some(mach);
            if mach > stop_mach {
                return Err(EarlyStop::MachLimit {
                    mach,
                    limit: stop_mach,
                    step,
                    time_s: sim.time_s(),
                }
                .into());
            }
        }
        let stop =
            (stop_requested() && !last) || opts.stop_at_step.is_some_and(|s| step >= s && !last);
        if stop || schedule.checkpoint_at(step) {
            checkpoint(step, sim.checkpoint_bytes()?, out)?;
        }
        if stop {
            return Ok(RunEnd::Stopped(step));
        }
        progress.report(step, sim.time_s(), || run_state(sim, last_mach));
    }
    Ok(RunEnd::Finished)
}
