//! Running a resolved scenario into an output folder: the time loop, the outputs at their
//! intervals, and progress reporting (a progress bar on a terminal, plain lines otherwise).
//!
//! Files written (docs/outputs.md): `scenario.toml` (the scenario with every default
//! filled), `derived.toml` (derived quantities), `time_series.csv`, `fields_<step>.vti` and
//! `fields.pvd` (ParaView collection with physical times), `speed_<step>.png`, and with
//! grains `grains_<step>.vtp` + `grains.pvd`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use crate::diagnostics;
use crate::io::atomic::write_string_atomic;
use crate::io::png::{write_speed_png, GrainOverlay};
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
}

const RUN_MARKER: &str = "time_series.csv";

fn is_run_output(name: &str) -> bool {
    name == RUN_MARKER
        || name == "scenario.toml"
        || name == "derived.toml"
        || name == "fields.pvd"
        || name == "grains.pvd"
        || (name.starts_with("fields_") && name.ends_with(".vti"))
        || (name.starts_with("grains_") && name.ends_with(".vtp"))
        || (name.starts_with("speed_") && name.ends_with(".png"))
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(resolved.derived.threads)
        .build()?;
    pool.install(|| match resolved.precision() {
        Precision::F64 => run_typed::<f64>(resolved, opts),
        Precision::F32 => run_typed::<f32>(resolved, opts),
    })
}

struct Outputs {
    dir: PathBuf,
    series: CsvSeries,
    vtk_entries: Vec<(f64, String)>,
    grain_entries: Vec<(f64, String)>,
    files: Vec<PathBuf>,
    title: String,
}

impl Outputs {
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
                write_grains_vtp(&path, dem, t, &self.title)?;
                self.grain_entries.push((t, name));
                self.files.push(path);
                write_string_atomic(
                    &self.dir.join("grains.pvd"),
                    &collection_xml(&self.grain_entries),
                )?;
            }
        }
        if png {
            let path = self.dir.join(format!("speed_{step:09}.png"));
            let overlay = sim.grains.as_ref().map(|dem| GrainOverlay {
                grains: &dem.grains,
                first_node_m: r.derived.first_node_m,
            });
            write_speed_png(
                &path,
                fields,
                &r.units,
                &format!("{} — t = {t:.3} s", self.title),
                overlay,
            )?;
            self.files.push(path);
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

fn run_typed<T: Real>(resolved: Resolved, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    let dir = opts.out_dir.clone();
    write_string_atomic(
        &dir.join("scenario.toml"),
        &toml::to_string_pretty(&resolved.scenario)?,
    )?;
    write_string_atomic(
        &dir.join("derived.toml"),
        &toml::to_string_pretty(&resolved.derived)?,
    )?;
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
    let series = CsvSeries::create(
        &dir.join(RUN_MARKER),
        &diagnostics::header(sim.resolved.disks.len(), sim.grains.is_some()),
    )?;
    let mut out = Outputs {
        dir: dir.clone(),
        series,
        vtk_entries: Vec::new(),
        grain_entries: Vec::new(),
        files: vec![dir.join(RUN_MARKER)],
        title,
    };
    let (vtk_on, png_on) = (out_cfg.vtk.enabled, out_cfg.png.enabled);

    let fields = sim.fluid.fields();
    if out_cfg.time_series.enabled {
        out.series.push(&diagnostics::sample(&sim, &fields))?;
    }
    out.fields(
        &sim,
        vtk_on && d.vtk_every_steps.is_some(),
        png_on && d.png_every_steps.is_some(),
        &fields,
    )?;

    let bar = (opts.progress == ProgressMode::Auto && std::io::stderr().is_terminal()).then(|| {
        let pb = ProgressBar::new(d.steps);
        pb.set_style(
            ProgressStyle::with_template("{bar:40.cyan/blue} {pos}/{len} steps  {msg}  ETA {eta}")
                .expect("valid template"),
        );
        pb
    });
    let plain = opts.progress == ProgressMode::Auto && bar.is_none();
    let fluid_nodes = sim.fluid.fluid_nodes() as f64;
    let start = Instant::now();
    let mut next_line = d.steps.div_ceil(10);
    // Advance from event to event (the next output or progress report), so the solver can
    // fuse pairs of steps in between.
    let mut step = 0u64;
    while step < d.steps {
        let target = next_event(step, &d, d.steps.div_ceil(1000).max(64));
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
                out.series.push(&diagnostics::sample(&sim, &fields))?;
            }
            out.fields(&sim, vtk, png, &fields)?;
        }
        let elapsed = start.elapsed().as_secs_f64().max(1e-9);
        let mlups = fluid_nodes * step as f64 / elapsed / 1e6;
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
    Ok(RunSummary {
        steps: d.steps,
        simulated_s: sim.time_s(),
        wall_s,
        mlups: fluid_nodes * d.steps as f64 / wall_s.max(1e-9) / 1e6,
        files: out.files,
    })
}
