//! Running a resolved scenario into an output folder: the time loop, the outputs at their
//! intervals, and progress reporting (a progress bar on a terminal, plain lines otherwise).
//!
//! Files written (docs/outputs.md): `scenario.toml` (the scenario with every default
//! filled), `derived.toml` (derived quantities), `time_series.csv`, `fields_<step>.vti` and
//! `fields.pvd` (ParaView collection with physical times), `speed_<step>.png`, and with
//! grains `grains_<step>.vtp` + `grains.pvd`.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use crate::diagnostics;
use crate::io::atomic::write_string_atomic;
use crate::io::png::{write_dissipation_png, write_speed_png, GrainOverlay};
use crate::io::time_series::CsvSeries;
use crate::io::vtk::{collection_xml, write_fields_vti, write_grains_vtp};
use crate::lbm::Real;
use crate::scenario::config::Precision;
use crate::scenario::Resolved;
use crate::simulation::Simulation;

/// Worker threads for a request: 0 means all cores.
pub fn effective_threads(requested: usize) -> usize {
    match requested {
        0 => std::thread::available_parallelism()
            .map(|p| p.get())
            .unwrap_or(1),
        t => t,
    }
}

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

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether SIGINT or SIGTERM asked the runs of this process to stop.
pub fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::SeqCst)
}

fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Every checkpoint file starts with this tag and its format's version (little-endian
/// u32). The payload is bincode, which is positional: a checkpoint is readable only by a
/// build that saves the same structures, so the version is raised whenever one changes,
/// and a checkpoint of another version is refused instead of misread.
const CHECKPOINT_TAG: &[u8; 8] = b"erosimck";
/// 1: the first versioned format (pairs as a list of `Pair`, stamps with edge nodes,
/// `RigidMotion::prescribed`); 2: the coupling keeps the grains' last two step means
/// (`Coupling::step_means`, for `FluidVelocity::OddEvenFiltered`).
const CHECKPOINT_FORMAT: u32 = 2;

/// What `checkpoint.bin` holds besides the simulation: the time-series rows so far (for
/// the summary and plots) and the VTK collections.
#[derive(serde::Serialize, serde::Deserialize)]
struct RunCheckpoint {
    step: u64,
    sim: Vec<u8>,
    rows: Vec<Vec<f64>>,
    vtk_entries: Vec<(f64, String)>,
    grain_entries: Vec<(f64, String)>,
    files: Vec<PathBuf>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    Finished,
    /// Stopped by a signal or `stop_at_step`, with a checkpoint at that step.
    Stopped(u64),
}

const CHECKPOINT: &str = "checkpoint.bin";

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

const RUN_MARKER: &str = "time_series.csv";
const NEAR_GRAIN: &str = "near_grain_dissipation.csv";
const NEAR_GRAIN_MEAN: &str = "near_grain_dissipation_mean.csv";

fn is_run_output(name: &str) -> bool {
    name == RUN_MARKER
        || name == "scenario.toml"
        || name == "derived.toml"
        || name == "fields.pvd"
        || name == "grains.pvd"
        || name == "summary.json"
        || name == "profiles.csv"
        || name == NEAR_GRAIN
        || name == NEAR_GRAIN_MEAN
        || name == "energy.png"
        || name == "erosion.png"
        || name == CHECKPOINT
        || (name.starts_with("fields_") && name.ends_with(".vti"))
        || (name.starts_with("grains_") && name.ends_with(".vtp"))
        || (name.starts_with("speed_") && name.ends_with(".png"))
        || (name.starts_with("dissipation_") && name.ends_with(".png"))
}

/// Creates the output folder; refuses one that already holds a run unless `overwrite`,
/// in which case the earlier run's files are removed first.
fn prepare_out_dir(dir: &Path, overwrite: bool) -> anyhow::Result<()> {
    if dir.join(RUN_MARKER).exists() {
        if !overwrite {
            anyhow::bail!("output folder {} already holds a run ({RUN_MARKER}); pass --overwrite to replace it, or choose another folder with --out", dir.display());
        }
        for entry in std::fs::read_dir(dir)? {
            let entry = entry?;
            if is_run_output(&entry.file_name().to_string_lossy()) {
                std::fs::remove_file(entry.path())?;
            }
        }
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))
}

/// Runs a resolved scenario.
pub fn run(resolved: Resolved, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    prepare_out_dir(&opts.out_dir, opts.overwrite)?;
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

/// Keeps the header and the rows of a CSV file whose numbers pass `keep` (atomically).
fn truncate_csv(path: &Path, keep: impl Fn(&[f64]) -> bool) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let mut out = String::new();
    if let Some(h) = lines.next() {
        out.push_str(h);
        out.push('\n');
    }
    for line in lines {
        let values: Vec<f64> = line
            .split(',')
            .map(|v| v.parse().unwrap_or(f64::NAN))
            .collect();
        if keep(&values) {
            out.push_str(line);
            out.push('\n');
        }
    }
    write_string_atomic(path, &out)
}

struct Outputs {
    dir: PathBuf,
    series: CsvSeries,
    vtk_entries: Vec<(f64, String)>,
    grain_entries: Vec<(f64, String)>,
    files: Vec<PathBuf>,
    title: String,
    /// The time-series rows written so far (for the summary and the plots).
    rows: Vec<Vec<f64>>,
    /// The near-grain dissipation curves (coupled grains).
    near_grain: Option<CsvSeries>,
}

impl Outputs {
    /// Writes a time-series row (and the hole profile) and keeps it.
    fn sample<T: Real>(
        &mut self,
        sim: &Simulation<T>,
        fields: &crate::lbm::macroscopic::Fields,
        profiles: &mut Option<CsvSeries>,
    ) -> anyhow::Result<()> {
        let row = diagnostics::sample(sim, fields);
        self.series.push(&row)?;
        self.rows.push(row);
        if let Some(p) = profiles {
            let profile = diagnostics::hole_profile(sim, fields);
            for (y, u) in profile.y_m.iter().zip(&profile.ux_m_s) {
                p.push(&[sim.time_s(), *y, *u])?;
            }
        }
        Ok(())
    }

    fn fields<T: Real>(
        &mut self,
        sim: &Simulation<T>,
        vtk: bool,
        png: bool,
        fields: &crate::lbm::macroscopic::Fields,
    ) -> anyhow::Result<()> {
        let step = sim.steps();
        let t = sim.time_s();
        let r = &sim.resolved;
        if vtk {
            let name = format!("fields_{step:09}.vti");
            let path = self.dir.join(&name);
            write_fields_vti(
                &path,
                fields,
                &r.units,
                r.derived.first_node_m,
                t,
                &self.title,
            )?;
            self.vtk_entries.push((t, name));
            self.files.push(path);
            write_string_atomic(
                &self.dir.join("fields.pvd"),
                &collection_xml(&self.vtk_entries),
            )?;
            if let Some(dem) = &sim.grains {
                let name = format!("grains_{step:09}.vtp");
                let path = self.dir.join(&name);
                let hydro = diagnostics::energy::grain_hydrodynamics(dem, sim.coupling.as_ref());
                write_grains_vtp(&path, dem, &hydro, t, &self.title)?;
                self.grain_entries.push((t, name));
                self.files.push(path);
                write_string_atomic(
                    &self.dir.join("grains.pvd"),
                    &collection_xml(&self.grain_entries),
                )?;
            }
        }
        if png {
            let overlay = || {
                sim.grains.as_ref().map(|dem| GrainOverlay {
                    grains: &dem.grains,
                    first_node_m: r.derived.first_node_m,
                })
            };
            let path = self.dir.join(format!("speed_{step:09}.png"));
            write_speed_png(
                &path,
                fields,
                &r.units,
                &format!("{} — t = {t:.3} s", self.title),
                overlay(),
            )?;
            self.files.push(path);
            let path = self.dir.join(format!("dissipation_{step:09}.png"));
            write_dissipation_png(
                &path,
                fields,
                &r.units,
                &format!("{} — viscous dissipation, t = {t:.3} s", self.title),
                overlay(),
            )?;
            self.files.push(path);
        }
        if let (true, Some(series)) = (vtk || png, &mut self.near_grain) {
            if let Some(curve) = sim.near_grain_curve(fields) {
                let d = sim.initial_mean_diameter_m;
                for (level, frac) in diagnostics::energy::near_grain_levels().iter().zip(curve) {
                    series.push(&[t, *level, level * d, frac])?;
                }
            }
        }
        Ok(())
    }
}

/// The first step after `step` at which something is written or reported: the next
/// multiple of an output interval, of `report_every`, or the end of the run.
fn next_event(step: u64, d: &crate::scenario::Derived, report_every: u64) -> u64 {
    let next_multiple = |every: u64| (step / every + 1) * every;
    [
        Some(d.time_series_every_steps),
        d.vtk_every_steps,
        d.png_every_steps,
        d.checkpoint_every_steps,
        Some(report_every),
    ]
    .into_iter()
    .flatten()
    .map(next_multiple)
    .fold(d.steps, u64::min)
}

fn due(step: u64, every: Option<u64>) -> bool {
    every.is_some_and(|e| step.is_multiple_of(e))
}

fn run_typed<T: Real>(
    resolved: Resolved,
    opts: &RunOptions,
    resuming: bool,
) -> anyhow::Result<RunSummary> {
    let dir = opts.out_dir.clone();
    install_signal_handlers();
    if !resuming {
        write_string_atomic(
            &dir.join("scenario.toml"),
            &toml::to_string_pretty(&resolved.scenario)?,
        )?;
        write_string_atomic(
            &dir.join("derived.toml"),
            &toml::to_string_pretty(&resolved.derived)?,
        )?;
    }
    let d = resolved.derived.clone();
    let out_cfg = resolved.scenario.output.clone();
    let title = resolved.scenario.name.clone();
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
    let header = diagnostics::header(
        sim.resolved.disks.len(),
        sim.grains.is_some(),
        sim.erosion.is_some(),
    );
    let checkpoint: Option<RunCheckpoint> = if resuming {
        let bytes = std::fs::read(dir.join(CHECKPOINT))
            .with_context(|| format!("no checkpoint to resume from in {}", dir.display()))?;
        let path = dir.join(CHECKPOINT);
        let header = CHECKPOINT_TAG.len() + 4;
        if bytes.len() < header || &bytes[..CHECKPOINT_TAG.len()] != CHECKPOINT_TAG {
            anyhow::bail!(
                "{} has no checkpoint format tag: it was written by an erosim older than \
                 checkpoint format {CHECKPOINT_FORMAT} (or is not a checkpoint), and this build \
                 cannot resume it; resume it with the erosim that wrote it, or rerun from the \
                 start (`erosim run ... --overwrite`)",
                path.display()
            );
        }
        let format = u32::from_le_bytes(
            bytes[CHECKPOINT_TAG.len()..header]
                .try_into()
                .expect("4 bytes"),
        );
        if format != CHECKPOINT_FORMAT {
            anyhow::bail!(
                "{} has checkpoint format {format}; this build reads format \
                 {CHECKPOINT_FORMAT}: resume it with the erosim that wrote it, or rerun from the \
                 start (`erosim run ... --overwrite`)",
                path.display()
            );
        }
        let c: RunCheckpoint = bincode::deserialize(&bytes[header..])
            .with_context(|| format!("{} is not a readable checkpoint", path.display()))?;
        sim.restore_bytes(&c.sim)?;
        let (step, t) = (c.step, sim.time_s());
        truncate_csv(&dir.join(RUN_MARKER), |r| {
            r.get(1).is_some_and(|&s| s <= step as f64)
        })?;
        if dir.join(NEAR_GRAIN).exists() {
            truncate_csv(&dir.join(NEAR_GRAIN), |r| {
                r.first().is_some_and(|&x| x <= t * (1.0 + 1e-12))
            })?;
        }
        if dir.join("profiles.csv").exists() {
            truncate_csv(&dir.join("profiles.csv"), |r| {
                r.first().is_some_and(|&x| x <= t * (1.0 + 1e-12))
            })?;
        }
        Some(c)
    } else {
        None
    };
    let open = |path: &Path, head: &[String]| {
        if resuming {
            CsvSeries::append(path)
        } else {
            CsvSeries::create(path, head)
        }
    };
    let series = open(&dir.join(RUN_MARKER), &header)?;
    let mut profiles = match &sim.resolved.erosion {
        Some(e) if e.save_profiles => Some(open(
            &dir.join("profiles.csv"),
            &["time_s".into(), "y_m".into(), "ux_m_s".into()],
        )?),
        _ => None,
    };
    let near_grain = match sim.hydrodynamic_disks() {
        Some(_) => Some(open(
            &dir.join(NEAR_GRAIN),
            &[
                "time_s".into(),
                "d_limit_over_d_mean".into(),
                "d_limit_m".into(),
                "dissipation_fraction".into(),
            ],
        )?),
        None => None,
    };
    let mut out = Outputs {
        dir: dir.clone(),
        series,
        vtk_entries: Vec::new(),
        grain_entries: Vec::new(),
        files: vec![dir.join(RUN_MARKER)],
        title,
        rows: Vec::new(),
        near_grain,
    };
    if profiles.is_some() {
        out.files.push(dir.join("profiles.csv"));
    }
    if out.near_grain.is_some() {
        out.files.push(dir.join(NEAR_GRAIN));
    }
    if let Some(c) = checkpoint {
        out.rows = c.rows;
        out.vtk_entries = c.vtk_entries;
        out.grain_entries = c.grain_entries;
        out.files = c.files;
    }
    let stop_mach = sim.resolved.scenario.numerics.stop_mach;
    let (vtk_on, png_on) = (out_cfg.vtk.enabled, out_cfg.png.enabled);

    if !resuming {
        let fields = sim.fluid.fields();
        if out_cfg.time_series.enabled {
            out.sample(&sim, &fields, &mut profiles)?;
        }
        out.fields(
            &sim,
            vtk_on && d.vtk_every_steps.is_some(),
            png_on && d.png_every_steps.is_some(),
            &fields,
        )?;
    }

    let bar = (opts.progress == ProgressMode::Auto && std::io::stderr().is_terminal()).then(|| {
        let pb = ProgressBar::new(d.steps);
        pb.set_style(
            ProgressStyle::with_template("{bar:40.cyan/blue} {pos}/{len} steps  {msg}  ETA {eta}")
                .expect("valid template"),
        );
        pb
    });
    let plain = opts.progress == ProgressMode::Auto && bar.is_none();
    // MLUPS count every lattice node (as the benchmarks do), whatever the grains cover:
    // the fluid-node count changes as grains are mapped, moved and removed.
    let lattice_nodes = sim.fluid.grid().interior_len() as f64;
    let start = Instant::now();
    let mut step = sim.steps();
    let first_step = step;
    let mut next_line = (step / d.steps.div_ceil(10) + 1) * d.steps.div_ceil(10);
    let mut end = RunEnd::Finished;
    // Advance from event to event (the next output, checkpoint or progress report), so
    // the solver can fuse pairs of steps in between.
    while step < d.steps {
        let mut target = next_event(step, &d, d.steps.div_ceil(1000).max(64));
        if let Some(stop) = opts.stop_at_step.filter(|&s| s > step) {
            target = target.min(stop);
        }
        sim.advance(target - step)?;
        step = sim.steps();
        let last = step == d.steps;
        let ts =
            out_cfg.time_series.enabled && (step.is_multiple_of(d.time_series_every_steps) || last);
        let vtk = vtk_on && (due(step, d.vtk_every_steps) || last);
        let png = png_on && (due(step, d.png_every_steps) || last);
        if ts || vtk || png {
            let fields = sim.fluid.fields();
            if fields.rho.iter().any(|r| !r.is_finite()) {
                anyhow::bail!("the fluid diverged (non-finite density) at step {step}, t = {:.4e} s: reduce the velocity (Mach number), move τ away from 0.5, or refine the resolution", sim.time_s());
            }
            if ts {
                out.sample(&sim, &fields, &mut profiles)?;
            }
            out.fields(&sim, vtk, png, &fields)?;
            let mach = fields.max_speed() * 3f64.sqrt();
            if mach > stop_mach {
                anyhow::bail!(
                    "the Mach number reached {mach:.3} at step {step}, t = {:.4e} s (limit \
                     `numerics.stop_mach` = {stop_mach}): the flow is too fast for the lattice; \
                     lower the pressure drop, lower τ or Δt (`numerics.tau`), or refine the \
                     resolution; the outputs written so far are valid",
                    sim.time_s()
                );
            }
        }
        let stop = STOP.load(std::sync::atomic::Ordering::SeqCst)
            || opts.stop_at_step.is_some_and(|s| step >= s && !last);
        if stop || (due(step, d.checkpoint_every_steps) && !last) {
            let c = RunCheckpoint {
                step,
                sim: sim.checkpoint_bytes()?,
                rows: out.rows.clone(),
                vtk_entries: out.vtk_entries.clone(),
                grain_entries: out.grain_entries.clone(),
                files: out.files.clone(),
            };
            crate::io::atomic::write_atomic(&dir.join(CHECKPOINT), |w| {
                w.write_all(CHECKPOINT_TAG)?;
                w.write_all(&CHECKPOINT_FORMAT.to_le_bytes())?;
                Ok(w.write_all(&bincode::serialize(&c)?)?)
            })?;
        }
        if stop {
            end = RunEnd::Stopped(step);
            break;
        }
        let elapsed = start.elapsed().as_secs_f64().max(1e-9);
        let mlups = lattice_nodes * (step - first_step) as f64 / elapsed / 1e6;
        if let Some(pb) = &bar {
            pb.set_position(step);
            pb.set_message(format!(
                "{:.0} steps/s  {mlups:.0} MLUPS  t = {:.4} s",
                step as f64 / elapsed,
                sim.time_s()
            ));
        } else if plain && (step >= next_line || last) {
            eprintln!(
                "step {step}/{} ({:.0} %), t = {:.4} s, {mlups:.0} MLUPS, {:.1} s elapsed",
                d.steps,
                100.0 * step as f64 / d.steps as f64,
                sim.time_s(),
                elapsed
            );
            next_line += d.steps.div_ceil(10);
        }
    }
    if let Some(pb) = bar {
        pb.finish();
    }
    let wall_s = start.elapsed().as_secs_f64();
    let mlups = lattice_nodes * (step - first_step) as f64 / wall_s.max(1e-9) / 1e6;
    if let RunEnd::Stopped(at) = end {
        out.files.push(dir.join(CHECKPOINT));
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
        &header,
        &out.rows,
        (d.steps, sim.time_s(), wall_s, mlups),
        sim.resolved.scenario.fluid.kinematic_viscosity_m2_s,
        sim.resolved.erosion.as_ref().map(|e| e.hole_surface_m2),
    );
    summary.time_breakdown_s =
        diagnostics::summary::TimeBreakdown::new(sim.fluid.times(), sim.times, wall_s);
    if out.near_grain.take().is_some() {
        if let Some(mean) = write_near_grain_mean(&dir, sim.initial_mean_diameter_m)? {
            let at = |level: f64| {
                mean.iter()
                    .find(|(l, _)| (l - level).abs() < 1e-9)
                    .map(|(_, f)| *f)
            };
            summary.energy.near_grain_fraction_third_d = at(0.35).zip(at(0.3)).map(|(a, b)| {
                // Linear interpolation to 1/3 between the levels 0.30 and 0.35.
                b + (a - b) * (1.0 / 3.0 - 0.3) / 0.05
            });
            summary.energy.near_grain_fraction_d = at(1.0);
            out.files.push(dir.join(NEAR_GRAIN_MEAN));
        }
    }
    write_string_atomic(
        &dir.join("summary.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    out.files.push(dir.join("summary.json"));
    if out.rows.len() > 1 {
        let path = dir.join("energy.png");
        crate::io::png::write_panels_png(
            &path,
            &format!("{} — energy", out.title),
            &energy_panels(&header, &out.rows),
        )?;
        out.files.push(path);
    }
    if sim.erosion.is_some() && out.rows.len() > 1 {
        let path = dir.join("erosion.png");
        crate::io::png::write_panels_png(
            &path,
            &format!("{} — erosion", out.title),
            &erosion_panels(&header, &out.rows),
        )?;
        out.files.push(path);
    }
    Ok(RunSummary {
        steps: d.steps,
        simulated_s: sim.time_s(),
        wall_s,
        mlups,
        files: out.files,
        summary,
        end,
    })
}

/// Averages the near-grain curves of `near_grain_dissipation.csv` over the saved times into
/// `near_grain_dissipation_mean.csv`; returns (d_limit/d_mean, mean fraction) pairs, None
/// when no curve was saved.
fn write_near_grain_mean(dir: &Path, d_mean: f64) -> anyhow::Result<Option<Vec<(f64, f64)>>> {
    let text = std::fs::read_to_string(dir.join(NEAR_GRAIN))?;
    let mut sums: Vec<(f64, f64, usize)> = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
        if v.len() != 4 {
            continue;
        }
        match sums.iter_mut().find(|(l, _, _)| (*l - v[1]).abs() < 1e-9) {
            Some(s) => {
                s.1 += v[3];
                s.2 += 1;
            }
            None => sums.push((v[1], v[3], 1)),
        }
    }
    if sums.is_empty() {
        return Ok(None);
    }
    let mean: Vec<(f64, f64)> = sums.iter().map(|(l, s, n)| (*l, s / *n as f64)).collect();
    let mut csv = String::from("d_limit_over_d_mean,d_limit_m,mean_dissipation_fraction,times\n");
    for ((l, f), (_, _, n)) in mean.iter().zip(&sums) {
        csv.push_str(&format!("{l},{},{f},{n}\n", l * d_mean));
    }
    write_string_atomic(&dir.join(NEAR_GRAIN_MEAN), &csv)?;
    Ok(Some(mean))
}

/// A panel against time: title, y label, and (legend, time-series column) per line.
type TimePanel<'a> = (&'a str, &'a str, &'a [(&'a str, &'a str)]);

/// Panels against time from the time-series columns; columns the series lacks are left out.
fn time_panels(
    header: &[String],
    rows: &[Vec<f64>],
    panels: &[TimePanel<'_>],
) -> Vec<crate::io::png::Panel> {
    use crate::diagnostics::summary::column;
    let t = column(header, rows, "time_s").unwrap_or_default();
    panels
        .iter()
        .map(|(title, y, series)| crate::io::png::Panel {
            title: title.to_string(),
            x_label: "t (s)".into(),
            y_label: y.to_string(),
            series: series
                .iter()
                .filter_map(|(name, c)| {
                    let v = column(header, rows, c)?;
                    Some((name.to_string(), t.iter().copied().zip(v).collect()))
                })
                .collect(),
            ..Default::default()
        })
        .collect()
}

/// The energy plots (the paper's Figs 9–10): the powers, the cumulative energies, and the
/// balance error against time.
fn energy_panels(header: &[String], rows: &[Vec<f64>]) -> Vec<crate::io::png::Panel> {
    time_panels(
        header,
        rows,
        &[
            (
                "powers",
                "W/m",
                &[
                    ("P_F", "flow_power_w_m"),
                    ("P_V", "viscous_dissipation_w_m"),
                    ("P_V^FB", "boundary_dissipation_w_m"),
                    ("I_G", "fluid_to_solid_power_w_m"),
                ],
            ),
            (
                "cumulative energies",
                "J/m",
                &[
                    ("E_F", "flow_energy_j_m"),
                    ("E_V", "viscous_energy_j_m"),
                    ("E_G", "fluid_to_solid_energy_j_m"),
                    ("ΔE_k", "kinetic_energy_change_j_m"),
                ],
            ),
            (
                "balance error",
                "(E_F + E_ext + E_R − E_G − E_V − ΔE_k)/(E_F + E_ext + E_R)",
                &[("error", "energy_balance_error")],
            ),
        ],
    )
}

/// The erosion plots of the paper (Figs 4, 5, 8 over time): M_e/M_0, ṁ, τ_s and N_cφ/N_c.
fn erosion_panels(header: &[String], rows: &[Vec<f64>]) -> Vec<crate::io::png::Panel> {
    time_panels(
        header,
        rows,
        &[
            (
                "eroded mass ratio",
                "M_e/M_0 (-)",
                &[("M_e/M_0", "eroded_fraction")],
            ),
            (
                "erosion rate",
                "ṁ (kg/(m·s))",
                &[("ṁ", "erosion_rate_kg_m_s")],
            ),
            (
                "hydraulic shear stress",
                "τ_s (Pa)",
                &[
                    ("lower", "shear_stress_lower_pa"),
                    ("upper", "shear_stress_upper_pa"),
                ],
            ),
            (
                "broken bonds",
                "N_cφ/N_c (-)",
                &[("N_cφ/N_c", "frictional_ratio")],
            ),
        ],
    )
}
