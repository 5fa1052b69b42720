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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressMode {
    /// Progress bar on a terminal, plain lines every 10 % otherwise.
    Auto,
    /// Nothing.
    Quiet,
}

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

/// Set by SIGINT/SIGTERM: the run writes a checkpoint and stops at its next event.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The signal that set [`STOP`] (0: none).
static STOP_SIGNAL: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    STOP_SIGNAL.store(signal, std::sync::atomic::Ordering::SeqCst);
    STOP.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether SIGINT or SIGTERM asked the runs of this process to stop.
pub fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::SeqCst)
}

/// The error a command returns when a signal stopped its runs (after their checkpoints
/// were written): the process then exits with 128 + the signal (130 for SIGINT, 143 for
/// SIGTERM), as a shell or a batch system expects of an interrupted job, not 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StoppedBySignal(pub i32);

impl std::fmt::Display for StoppedBySignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stopped by signal {}", self.0)
    }
}

impl std::error::Error for StoppedBySignal {}

/// `Err(StoppedBySignal)` when a signal asked the runs of this process to stop.
pub fn stopped_by_signal() -> anyhow::Result<()> {
    match STOP_SIGNAL.load(std::sync::atomic::Ordering::SeqCst) {
        0 => Ok(()),
        s => Err(StoppedBySignal(s).into()),
    }
}

fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    Finished,
    /// Stopped by a signal or `stop_at_step`, with a checkpoint at that step.
    Stopped(u64),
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

/// Runs a resolved scenario.
pub fn run(resolved: Resolved, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    RunDir::new(&opts.out_dir).prepare(opts.overwrite)?;
    in_pool(resolved, opts, false)
}

/// Continues the run in `opts.out_dir` from its `checkpoint.bin`: the scenario is the one
/// the run wrote (`scenario.toml`), `resolved` its resolution; rows written after the
/// checkpoint are dropped, so the outputs end up as those of a run never interrupted.
pub fn resume(resolved: Resolved, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    in_pool(resolved, opts, true)
}

fn in_pool(resolved: Resolved, opts: &RunOptions, resuming: bool) -> anyhow::Result<RunSummary> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(resolved.derived.threads)
        .build()?;
    pool.install(|| match resolved.precision() {
        Precision::F64 => run_typed::<f64>(resolved, opts, resuming),
        Precision::F32 => run_typed::<f32>(resolved, opts, resuming),
    })
}

/// Reads the checkpoint of the run in `dir` into `sim` and drops the rows the run wrote
/// after it (time series by step, profiles and near-grain curves by time).
fn restore<T: Real>(dir: &RunDir, sim: &mut Simulation<T>) -> anyhow::Result<RunCheckpoint> {
    let c = RunCheckpoint::read(&dir.file(files::CHECKPOINT))?;
    sim.restore_bytes(&c.sim)?;
    let (step, t) = (c.step, sim.time_s());
    dir.truncate_csv(files::TIME_SERIES, |r| {
        r.get(1).is_some_and(|&s| s <= step as f64)
    })?;
    for name in [files::NEAR_GRAIN, files::PROFILES, files::BOND_BREAKS] {
        if dir.file(name).exists() {
            dir.truncate_csv(name, |r| r.first().is_some_and(|&x| x <= t * (1.0 + 1e-12)))?;
        }
    }
    Ok(c)
}

/// Progress of the time loop: a bar on a terminal, a line every 10 % otherwise.
struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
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
        let bar = (mode == ProgressMode::Auto && std::io::stderr().is_terminal()).then(|| {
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
            plain: mode == ProgressMode::Auto && bar.is_none(),
            bar,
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

    fn report(&mut self, step: u64, time_s: f64) {
        let elapsed = self.start.elapsed().as_secs_f64().max(1e-9);
        let mlups = self.mlups(step, elapsed);
        if let Some(pb) = &self.bar {
            pb.set_position(step);
            pb.set_message(format!(
                "{:.0} steps/s  {mlups:.0} MLUPS  t = {time_s:.4} s",
                step as f64 / elapsed,
            ));
        } else if self.plain && (step >= self.next_line || step == self.steps) {
            eprintln!(
                "step {step}/{} ({:.0} %), t = {time_s:.4} s, {mlups:.0} MLUPS, {elapsed:.1} s elapsed",
                self.steps,
                100.0 * step as f64 / self.steps as f64,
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
    resuming: bool,
) -> anyhow::Result<RunSummary> {
    let dir = RunDir::new(&opts.out_dir);
    install_signal_handlers();
    if !resuming {
        dir.write_toml(files::SCENARIO, &resolved.scenario)?;
        dir.write_toml(files::DERIVED, &resolved.derived)?;
    }
    let schedule = Schedule::new(&resolved.derived, &resolved.scenario.output);
    let mut sim = Simulation::<T>::new(resolved)?;
    if let (Some(dem), ProgressMode::Auto) = (&sim.grains, opts.progress) {
        let c = dem.contact_counts();
        eprintln!(
            "grains: {} grains, {} contacts, {} bonds made at the start",
            dem.grains.len(),
            c.contacts,
            sim.initial_bonds
        );
    }
    let checkpoint = if resuming {
        Some(restore(&dir, &mut sim)?)
    } else {
        None
    };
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
    let mut progress = Progress::new(opts.progress, steps, sim.steps(), lattice_nodes);
    let end = match time_loop(&mut sim, &mut out, &schedule, opts, &mut progress) {
        Ok(end) => end,
        Err(e) => {
            let outcome = e
                .downcast_ref::<EarlyStop>()
                .map_or(RunStatus::FAILED, EarlyStop::kind);
            // Best effort: the error itself is what the caller must see.
            write_status(&dir, &sim, outcome, Some(format!("{e:#}"))).ok();
            return Err(e);
        }
    };
    let (wall_s, mlups) = progress.finish(sim.steps());
    if let RunEnd::Stopped(at) = end {
        out.files.push(dir.file(files::CHECKPOINT));
        write_status(&dir, &sim, RunStatus::STOPPED, None)?;
        return Ok(RunSummary {
            steps: at,
            simulated_s: sim.time_s(),
            wall_s,
            mlups,
            files: out.files,
            summary: Default::default(),
            end,
        });
    }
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
    out.finish(&sim, &mut summary)?;
    write_status(&dir, &sim, RunStatus::FINISHED, None)?;
    out.files.push(dir.file(files::STATUS));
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
    dir.write_json(
        files::STATUS,
        &RunStatus {
            outcome: outcome.into(),
            message,
            step: sim.steps(),
            time_s: sim.time_s(),
        },
    )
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
) -> anyhow::Result<RunEnd> {
    let steps = sim.resolved.derived.steps;
    let stop_mach = sim.resolved.limits.stop_mach;
    let mut step = sim.steps();
    while step < steps {
        let mut target = schedule.next_event(step);
        if let Some(stop) = opts.stop_at_step.filter(|&s| s > step) {
            target = target.min(stop);
        }
        sim.advance(target - step)?;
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
        let stop = stop_requested() || opts.stop_at_step.is_some_and(|s| step >= s && !last);
        if stop || schedule.checkpoint_at(step) {
            RunCheckpoint {
                step,
                sim: sim.checkpoint_bytes()?,
                rows: out.rows.clone(),
                vtk_entries: out.vtk_entries.clone(),
                grain_entries: out.grain_entries.clone(),
                files: out.files.clone(),
            }
            .write(&out.dir.file(files::CHECKPOINT))?;
        }
        if stop {
            return Ok(RunEnd::Stopped(step));
        }
        progress.report(step, sim.time_s());
    }
    Ok(RunEnd::Finished)
}
