//! The command line: parse (clap), call the library, report. No physics here.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::bench::{run_lbm_bench, LbmBench};
use crate::lbm::{Collision, Kernel};
use crate::run::files::{self, RunDir};
use crate::run::{run, ProgressMode, RunOptions};
use crate::scenario::config::Precision;
use crate::scenario::{resolve, Resolved, Scenario};

/// erosim — grain-scale simulation of internal erosion: discrete elements for the grains
/// coupled with a lattice Boltzmann fluid. Scenario files are TOML in SI units
/// (docs/scenario.md); outputs are CSV, VTK (ParaView) and PNG (docs/outputs.md).
#[derive(Parser, Debug)]
#[command(
    name = "erosim",
    version,
    after_help = "Examples:\n  erosim                                   run the built-in default scenario into out/default\n  erosim run scenarios/channel_disks.toml --out out/channel\n  erosim check scenarios/channel_disks.toml  validate and print the derived quantities\n  erosim bench lbm --threads 2 --precision f32\n\nDocumentation: docs/scenario.md (keys and units), docs/outputs.md (files and columns)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scenario (default: the built-in one) and write its outputs.
    Run(RunArgs),
    /// Continue a run from its last checkpoint (`checkpoint.bin`, written periodically and
    /// on Ctrl-C); the outputs end up as those of an uninterrupted run.
    Resume(ResumeArgs),
    /// Validate a scenario and print every derived quantity (h, Δt, τ, lattice size, Mach,
    /// Reynolds, memory) without running it.
    Check(CheckArgs),
    /// Generate a dense, jammed assembly of disks in a rectangle and save it as CSV
    /// (`id,x_m,y_m,r_m`); prints solid fraction, coordination and overlaps.
    Pack(PackArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Run a parametric campaign (a base scenario and the values to vary) locally, several
    /// runs at a time, resumable; or write a Slurm job array (`--emit slurm`); `campaign
    /// collect` gathers the results. Ends with the table over runs and the fitted laws.
    Campaign(CampaignArgs),
    /// Per-run figures of finished runs (active erosion window, mean ṁ and ε̇ with their
    /// uncertainty, τ_s, P_F, P_V^FB, I_G/P_F), a table over runs (CSV, Markdown) and the
    /// fitted erosion laws with plots.
    Analyze(AnalyzeArgs),
    /// Laboratory tests read with the energy terms: `lab TESTS.csv` (P_F, P_k, P_t and their
    /// ratio per test), `lab fit SERIES.csv` (erosion rate against flow power).
    Lab(LabArgs),
}

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct CampaignArgs {
    #[command(subcommand)]
    pub action: Option<CampaignAction>,
    /// Campaign file (TOML, docs/campaign.md).
    pub file: Option<PathBuf>,
    /// Write a cluster job script instead of running (`slurm`).
    #[arg(long)]
    pub emit: Option<String>,
    /// Runs at once (default: the file's `runs_at_once`; 0 = cores / threads per run).
    #[arg(long)]
    pub runs_at_once: Option<usize>,
    /// Worker threads of each run (default: the file's `threads_per_run`).
    #[arg(long)]
    pub threads_per_run: Option<usize>,
    /// Stop every run at this step with a checkpoint (continue by running the campaign
    /// again).
    #[arg(long, hide = true)]
    pub stop_at_step: Option<u64>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Subcommand, Debug)]
pub enum CampaignAction {
    /// Gather the finished runs of a campaign: the table and the laws in its folder.
    Collect { file: PathBuf },
}

#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Run folders (each with time_series.csv, scenario.toml, summary.json).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Where to write the table, the laws and the plots.
    #[arg(long, default_value = "out/analysis")]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct LabArgs {
    #[command(subcommand)]
    pub action: Option<LabAction>,
    /// Tests CSV (docs/lab.md).
    pub tests: Option<PathBuf>,
    /// Where to write the table.
    #[arg(long, default_value = "out/lab")]
    pub out: PathBuf,
}

#[derive(Subcommand, Debug)]
pub enum LabAction {
    /// Fit erosion rate against flow power for a series (`flow_power_w,erosion_rate_kg_s`):
    /// linear with a threshold and power law with a threshold, with plots.
    Fit {
        series: PathBuf,
        #[arg(long, default_value = "out/lab")]
        out: PathBuf,
    },
}

#[derive(Args, Debug)]
pub struct PackArgs {
    /// Box width (x), m.
    #[arg(long)]
    pub width: f64,
    /// Box height (y), m.
    #[arg(long)]
    pub height: f64,
    /// Mean grain diameter, m.
    #[arg(long, default_value_t = 4.72e-4)]
    pub d_mean: f64,
    /// d_max / d_min.
    #[arg(long, default_value_t = 1.93)]
    pub size_ratio: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output CSV file.
    #[arg(long, default_value = "assembly.csv")]
    pub out: PathBuf,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

#[derive(Args, Debug, Default)]
pub struct RunArgs {
    /// Scenario file (TOML, SI units). Without one, the built-in default scenario runs.
    pub scenario: Option<PathBuf>,
    /// Output folder [default: out/<scenario file name>, or out/default].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (overrides `numerics.threads`; 0 = all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Replace the outputs of an earlier run in the output folder.
    #[arg(long)]
    pub overwrite: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Stop at this step with a checkpoint, as Ctrl-C would (continue with `resume`).
    #[arg(long, hide = true)]
    pub stop_at_step: Option<u64>,
}

#[derive(Args, Debug)]
pub struct ResumeArgs {
    /// Output folder of the run to continue (holds `scenario.toml` and `checkpoint.bin`).
    pub dir: PathBuf,
    /// Worker threads (0 = all cores; results do not depend on it).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Stop again at this step with a checkpoint.
    #[arg(long, hide = true)]
    pub stop_at_step: Option<u64>,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML). Without one, the built-in default scenario is checked.
    pub scenario: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Throughput of the bare fluid step on a periodic box, in MLUPS (million lattice
    /// node updates per second).
    Lbm(LbmBenchArgs),
    /// Throughput of the grains: a dense, bonded assembly (paper's contact parameters),
    /// time per step and grain-steps per second.
    Dem(DemBenchArgs),
    /// Throughput of the coupled step: a channel filled with a bonded assembly, MLUPS
    /// counting all nodes, with the share of fluid, remap, forces and DEM.
    Coupled(CoupledBenchArgs),
    /// Cost of the energy budget relative to a step of a scenario: the volume terms (a
    /// pass over the fluid) and the surface terms.
    Energy(EnergyBenchArgs),
}

#[derive(Args, Debug)]
pub struct EnergyBenchArgs {
    /// Scenario file (default: the built-in default scenario).
    pub scenario: Option<PathBuf>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Untimed steps first (the flow and the grains get going).
    #[arg(long, default_value_t = 2000)]
    pub warmup: u64,
    /// Timed steps.
    #[arg(long, default_value_t = 500)]
    pub steps: u64,
}

#[derive(Args, Debug)]
pub struct CoupledBenchArgs {
    /// Number of grains.
    #[arg(long, default_value_t = 2000)]
    pub grains: usize,
    /// Lattice spacings per grain diameter.
    #[arg(long, default_value_t = 8.0)]
    pub cells_per_diameter: f64,
    /// Hydrodynamic radius ratio r_h/r (0.7 leaves about 40 % of the nodes solid).
    #[arg(long, default_value_t = 0.7)]
    pub radius_ratio: f64,
    /// Let the grains move (default: all fixed).
    #[arg(long)]
    pub moving: bool,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Timed coupled steps.
    #[arg(long, default_value_t = 100)]
    pub steps: u64,
    /// Storage precision of the populations (the paper-scale preset uses f32).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
}

#[derive(Args, Debug)]
pub struct DemBenchArgs {
    /// Number of grains (rounded to a square arrangement).
    #[arg(long, default_value_t = 10_000)]
    pub grains: usize,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Timed steps.
    #[arg(long, default_value_t = 2000)]
    pub steps: u64,
    /// Repetitions; the best is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
}

/// Storage precision of the populations (the scenario's `numerics.precision`).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PrecisionArg {
    F64,
    F32,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Self {
        match p {
            PrecisionArg::F64 => Precision::F64,
            PrecisionArg::F32 => Precision::F32,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CollisionArg {
    Bgk,
    Trt,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum KernelArg {
    /// The fast in-place AA-pattern kernel.
    Aa,
    /// The plain two-lattice reference kernel.
    Reference,
}

#[derive(Args, Debug)]
pub struct LbmBenchArgs {
    /// Nodes along x.
    #[arg(long, default_value_t = 1000)]
    pub nx: usize,
    /// Nodes along y.
    #[arg(long, default_value_t = 1000)]
    pub ny: usize,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Storage precision.
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
    /// Collision operator.
    #[arg(long, value_enum, default_value_t = CollisionArg::Bgk)]
    pub collision: CollisionArg,
    /// Kernel.
    #[arg(long, value_enum, default_value_t = KernelArg::Aa)]
    pub kernel: KernelArg,
    /// Timed steps [default: about 2·10⁸ node updates].
    #[arg(long)]
    pub steps: Option<u64>,
    /// Time single steps instead of fused pairs of steps (a coupled run with moving grains
    /// steps one at a time).
    #[arg(long)]
    pub single_steps: bool,
    /// Repetitions; the best is reported with the spread.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
}

/// Parses the command line and runs it.
pub fn main_with_args(args: impl IntoIterator<Item = String>) -> anyhow::Result<()> {
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        // Help and version are not errors: printed, and the command succeeds (a closed
        // stdout, as with `erosim --help | head -1`, is no error either).
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            e.print().ok();
            return Ok(());
        }
        Err(e) => return Err(anyhow::anyhow!("{e}")),
    };
    match cli.command.unwrap_or(Command::Run(RunArgs::default())) {
        Command::Run(a) => cmd_run(a),
        Command::Resume(a) => cmd_resume(a),
        Command::Check(a) => cmd_check(a),
        Command::Pack(a) => cmd_pack(a),
        Command::Bench(BenchCommand::Lbm(a)) => cmd_bench_lbm(a),
        Command::Bench(BenchCommand::Dem(a)) => cmd_bench_dem(a),
        Command::Bench(BenchCommand::Coupled(a)) => cmd_bench_coupled(a),
        Command::Bench(BenchCommand::Energy(a)) => cmd_bench_energy(a),
        Command::Campaign(a) => cmd_campaign(a),
        Command::Analyze(a) => cmd_analyze(a),
        Command::Lab(a) => cmd_lab(a),
    }
}

fn load(path: Option<&Path>, threads: Option<usize>) -> anyhow::Result<Resolved> {
    let (scenario, base) = match path {
        Some(p) => (
            Scenario::from_file(p)?,
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        None => (Scenario::builtin_default(), PathBuf::from(".")),
    };
    Ok(resolve(&scenario, &base, threads)?)
}

fn cmd_run(a: RunArgs) -> anyhow::Result<()> {
    let resolved = load(a.scenario.as_deref(), a.threads)?;
    let out_dir = a.out.unwrap_or_else(|| {
        let stem = a
            .scenario
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "default".into());
        PathBuf::from("out").join(stem)
    });
    if !a.quiet {
        eprintln!(
            "erosim: running \"{}\" — {} × {} nodes, {} steps ({:.4} s), {} thread(s) → {}",
            resolved.scenario.name,
            resolved.derived.nx,
            resolved.derived.ny,
            resolved.derived.steps,
            resolved.derived.duration_s,
            resolved.derived.threads,
            out_dir.display()
        );
    }
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        overwrite: a.overwrite,
        progress: if a.quiet {
            ProgressMode::Quiet
        } else {
            ProgressMode::Auto
        },
        stop_at_step: a.stop_at_step,
    };
    let summary =
        run(resolved, &opts).with_context(|| format!("run into {} failed", out_dir.display()))?;
    report_run(&summary, &out_dir, a.quiet);
    Ok(())
}

fn cmd_resume(a: ResumeArgs) -> anyhow::Result<()> {
    let sc = RunDir::new(&a.dir)
        .read_scenario()
        .with_context(|| format!("{} does not hold a run to resume", a.dir.display()))?;
    let resolved = resolve(&sc, &a.dir, a.threads)?;
    if !a.quiet {
        eprintln!(
            "erosim: resuming \"{}\" in {} ({} steps in all)",
            resolved.scenario.name,
            a.dir.display(),
            resolved.derived.steps
        );
    }
    let opts = RunOptions {
        out_dir: a.dir.clone(),
        overwrite: false,
        progress: if a.quiet {
            ProgressMode::Quiet
        } else {
            ProgressMode::Auto
        },
        stop_at_step: a.stop_at_step,
    };
    let summary = crate::run::resume(resolved, &opts)
        .with_context(|| format!("resuming {} failed", a.dir.display()))?;
    report_run(&summary, &a.dir, a.quiet);
    Ok(())
}

fn report_run(summary: &crate::run::RunSummary, out_dir: &std::path::Path, quiet: bool) {
    if let crate::run::RunEnd::Stopped(step) = summary.end {
        eprintln!(
            "stopped at step {step} (t = {:.4} s); checkpoint written: continue with `erosim resume {}`",
            summary.simulated_s,
            out_dir.display()
        );
        return;
    }
    if !quiet {
        println!("done: {} steps, {:.4} s simulated in {:.1} s wall ({:.0} MLUPS incl. outputs); outputs in {}:", summary.steps, summary.simulated_s, summary.wall_s, summary.mlups, out_dir.display());
        let names: Vec<String> = summary
            .files
            .iter()
            .filter_map(|f| f.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .collect();
        let count = |kind: &str| files::count_step_files(names.iter().map(String::as_str), kind);
        let extra: Vec<&str> = files::OPTIONAL_FILES
            .into_iter()
            .filter(|f| names.iter().any(|n| n == f))
            .collect();
        println!(
            "  {}, {}, {}, {}, {} × fields_*.vti (open {} in ParaView), {} × grains_*.vtp, {} × speed_*.png, {} × dissipation_*.png{}",
            files::TIME_SERIES,
            files::SUMMARY,
            files::SCENARIO,
            files::DERIVED,
            count("fields"),
            files::FIELDS_PVD,
            count("grains"),
            count("speed"),
            count("dissipation"),
            extra.iter().map(|e| format!(", {e}")).collect::<String>()
        );
        println!("{}", summary.summary.report());
    }
}

fn cmd_check(a: CheckArgs) -> anyhow::Result<()> {
    let r = load(a.scenario.as_deref(), None)?;
    let what = a
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or("(built-in default)".into());
    println!("{what}: \"{}\" is valid", r.scenario.name);
    print!("{}", r.check_report());
    Ok(())
}

fn cmd_pack(a: PackArgs) -> anyhow::Result<()> {
    for (name, v) in [
        ("--width", a.width),
        ("--height", a.height),
        ("--d-mean", a.d_mean),
    ] {
        if !(v.is_finite() && v > 0.0) {
            anyhow::bail!("{name} {v}: must be a length > 0 (m)");
        }
    }
    if !(a.size_ratio.is_finite() && a.size_ratio >= 1.0) {
        anyhow::bail!("--size-ratio {}: d_max/d_min must be ≥ 1", a.size_ratio);
    }
    let spec = crate::dem::packing::PackingSpec {
        width: a.width,
        height: a.height,
        d_mean: a.d_mean,
        size_ratio: a.size_ratio,
        seed: a.seed,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()?;
    let (packing, st) = pool.install(|| crate::dem::packing::generate(&spec))?;
    packing.save_csv(&a.out)?;
    println!(
        "{} grains in {:.3e} × {:.3e} m: solid fraction {:.4}, coordination {:.3} ({:.3} without {} rattlers), overlap mean {:.2e} max {:.2e} d_mean, mean diameter {:.4e} m; {:.1} s → {}",
        st.grains, a.width, a.height, st.solid_fraction, st.coordination, st.coordination_without_rattlers, st.rattlers, st.mean_overlap, st.max_overlap, st.mean_diameter_m, st.seconds, a.out.display()
    );
    Ok(())
}

/// [`crate::bench::run_coupled_bench`] for one storage type.
type CoupledBench =
    fn(usize, f64, f64, bool, usize, u64) -> anyhow::Result<crate::bench::CoupledBenchResult>;

fn cmd_bench_coupled(a: CoupledBenchArgs) -> anyhow::Result<()> {
    if !(a.radius_ratio > 0.0 && a.radius_ratio <= 1.0) {
        anyhow::bail!("--radius-ratio {}: must lie in (0, 1]", a.radius_ratio);
    }
    if a.grains < 4 || a.cells_per_diameter.is_nan() || a.cells_per_diameter < 3.0 {
        anyhow::bail!(
            "--grains {} --cells-per-diameter {}: need ≥ 4 grains and ≥ 3 cells per diameter",
            a.grains,
            a.cells_per_diameter
        );
    }
    let threads = crate::threads::effective_threads(a.threads);
    let (bench, precision): (CoupledBench, &str) = match Precision::from(a.precision) {
        Precision::F64 => (crate::bench::run_coupled_bench::<f64>, "f64"),
        Precision::F32 => (crate::bench::run_coupled_bench::<f32>, "f32"),
    };
    let r = bench(
        a.grains,
        a.cells_per_diameter,
        a.radius_ratio,
        a.moving,
        threads,
        a.steps.max(1),
    )?;
    let total = r.fluid_s + r.remap_s + r.forces_s + r.dem_s;
    let pct = |x: f64| 100.0 * x / total;
    println!(
        "coupled ({}): {} nodes ({:.0} % solid, {:.2} links per node), {} {} grains, {} DEM substeps per step, {} thread(s), {} steps: {:.1} MLUPS (all nodes) = {:.0} % of the same channel without grains ({:.1} MLUPS); time: fluid {:.0} %, remap {:.0} %, forces {:.0} %, DEM {:.0} %",
        precision, r.nodes, 100.0 * r.solid_fraction, r.links_per_node, r.grains, if a.moving { "moving" } else { "fixed" }, r.substeps, threads, a.steps, r.mlups, 100.0 * r.mlups / r.bare_mlups, r.bare_mlups, pct(r.fluid_s), pct(r.remap_s), pct(r.forces_s), pct(r.dem_s)
    );
    Ok(())
}

fn cmd_campaign(a: CampaignArgs) -> anyhow::Result<()> {
    use crate::campaign::{collect, emit_slurm, run_local, Campaign};
    let report = |c: &Campaign| -> anyhow::Result<()> {
        let (files, missing) = collect(c)?;
        if !missing.is_empty() {
            eprintln!(
                "{} of {} runs not finished yet: {:?}",
                missing.len(),
                c.runs.len(),
                missing
            );
        }
        println!("table and laws in {}:", c.out.display());
        for f in files {
            println!("  {}", f.display());
        }
        Ok(())
    };
    if let Some(CampaignAction::Collect { file }) = a.action {
        let c = Campaign::load(&file)?;
        return report(&c);
    }
    let file = a
        .file
        .ok_or_else(|| anyhow::anyhow!("campaign: give a campaign file (see docs/campaign.md)"))?;
    let c = Campaign::load_with(&file, a.threads_per_run)?;
    match a.emit.as_deref() {
        Some("slurm") => {
            let script = emit_slurm(&c)?;
            println!(
                "{} runs: submit with `sbatch {}`, then `erosim campaign collect {}`",
                c.runs.len(),
                script.display(),
                file.display()
            );
            return Ok(());
        }
        Some(other) => anyhow::bail!("--emit {other}: allowed is `slurm`"),
        None => {}
    }
    eprintln!(
        "erosim: campaign \"{}\": {} runs into {}",
        c.spec.name,
        c.runs.len(),
        c.out.display()
    );
    let o = run_local(&c, a.runs_at_once, a.stop_at_step, !a.quiet)?;
    eprintln!(
        "campaign: {} finished, {} already done, {} stopped, {} failed",
        o.finished,
        o.skipped,
        o.stopped,
        o.failed.len()
    );
    if !o.failed.is_empty() {
        for (k, e) in &o.failed {
            eprintln!("  run_{k:03}: {e}");
        }
        anyhow::bail!("{} run(s) failed", o.failed.len());
    }
    if o.stopped > 0 || crate::run::stop_requested() {
        eprintln!("stopped: run the same command again to continue");
        return Ok(());
    }
    report(&c)
}

fn cmd_analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
    let rows = a
        .runs
        .iter()
        .map(|d| crate::analysis::runs::analyze_run(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let laws = crate::analysis::runs::fit_laws(&rows);
    let files = crate::analysis::runs::write_report(&rows, &laws, &a.out)?;
    println!("{} runs analysed; written:", rows.len());
    for f in files {
        println!("  {}", f.display());
    }
    Ok(())
}

fn cmd_lab(a: LabArgs) -> anyhow::Result<()> {
    use crate::analysis::lab;
    if let Some(LabAction::Fit { series, out }) = a.action {
        return crate::analysis::lab::fit_series(&series, &out);
    }
    let path = a
        .tests
        .ok_or_else(|| anyhow::anyhow!("lab: give a tests CSV (see docs/lab.md)"))?;
    let tests = lab::read_tests(&path)?;
    let rows = tests
        .iter()
        .map(lab::powers)
        .collect::<anyhow::Result<Vec<_>>>()?;
    let files = lab::write_table(&rows, &a.out)?;
    print!("{}", lab::markdown(&rows));
    for f in files {
        println!("written: {}", f.display());
    }
    Ok(())
}

fn cmd_bench_energy(a: EnergyBenchArgs) -> anyhow::Result<()> {
    let threads = crate::threads::effective_threads(a.threads);
    let resolved = load(a.scenario.as_deref(), Some(threads))?;
    let name = resolved.scenario.name.clone();
    let every = resolved.derived.energy_every_steps;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let r = pool.install(|| crate::bench::run_energy_bench(resolved, a.warmup, a.steps.max(1)))?;
    println!(
        "energy: \"{name}\", {} fluid nodes, {threads} thread(s): step {:.1} µs, volume terms {:.1} µs, surface terms {:.2} µs; budget cost evaluated every step {:.1} % of a step, with the volume terms every {every} steps (output.energy_every_steps) {:.1} %; single steps timed (fluid-only runs fuse pairs of steps, which are faster)",
        r.fluid_nodes,
        1e6 * r.step_s,
        1e6 * r.volume_s,
        1e6 * r.surface_s,
        100.0 * r.overhead(1),
        100.0 * r.overhead(every),
    );
    Ok(())
}

fn cmd_bench_dem(a: DemBenchArgs) -> anyhow::Result<()> {
    if a.grains < 4 {
        anyhow::bail!("--grains {}: need at least 4 grains", a.grains);
    }
    let threads = crate::threads::effective_threads(a.threads);
    let mut best: Option<crate::bench::DemBenchResult> = None;
    for _ in 0..a.repeat.max(1) {
        let r = crate::bench::run_dem_bench(a.grains, threads, a.steps.max(1))?;
        if best.is_none_or(|b| r.grain_steps_per_s > b.grain_steps_per_s) {
            best = Some(r);
        }
    }
    let r = best.expect("at least one run");
    println!(
        "dem: {} grains, {} bonded contacts, {} thread(s), {} steps × {} runs: {:.2} µs per step, {:.1} M grain-steps/s (best run)",
        r.grains, r.contacts, threads, a.steps, a.repeat.max(1), r.seconds_per_step * 1e6, r.grain_steps_per_s / 1e6
    );
    Ok(())
}

fn cmd_bench_lbm(a: LbmBenchArgs) -> anyhow::Result<()> {
    let threads = crate::threads::effective_threads(a.threads);
    let collision = match a.collision {
        CollisionArg::Bgk => Collision::Bgk { tau: 0.8 },
        CollisionArg::Trt => Collision::Trt {
            tau: 0.8,
            magic: 3.0 / 16.0,
        },
    };
    let kernel = match a.kernel {
        KernelArg::Aa => Kernel::AaPattern,
        KernelArg::Reference => Kernel::Reference,
    };
    if a.nx < 2 || a.ny < 2 {
        anyhow::bail!(
            "--nx {} --ny {}: the box needs at least 2 × 2 nodes",
            a.nx,
            a.ny
        );
    }
    let nodes = (a.nx * a.ny) as u64;
    let steps = a.steps.unwrap_or((200_000_000 / nodes).clamp(2, 100_000)) & !1;
    let steps = steps.max(2);
    let b = LbmBench {
        nx: a.nx,
        ny: a.ny,
        threads,
        collision,
        kernel,
        steps,
        warmup: 4,
        fused: !a.single_steps && kernel == Kernel::AaPattern,
    };
    let mut results = Vec::new();
    for _ in 0..a.repeat.max(1) {
        let r = match Precision::from(a.precision) {
            Precision::F64 => run_lbm_bench::<f64>(&b)?,
            Precision::F32 => run_lbm_bench::<f32>(&b)?,
        };
        results.push(r.mlups);
    }
    let best = results.iter().cloned().fold(0.0, f64::max);
    let worst = results.iter().cloned().fold(f64::INFINITY, f64::min);
    let bytes = if matches!(Precision::from(a.precision), Precision::F64) {
        8.0
    } else {
        4.0
    } * 9.0
        * 2.0;
    println!(
        "lbm {}x{} periodic, {:?}, {:?}, {:?} kernel, {}, {} thread(s), {} steps × {} runs: {:.1} MLUPS (slowest run {:.1}); {:.1} GB/s if every step moved all populations through memory",
        a.nx, a.ny, a.collision, a.precision, a.kernel,
        if b.fused { "fused pairs of steps" } else { "single steps" },
        threads, steps, results.len(), best, worst, best * bytes / 1e3
    );
    Ok(())
}
