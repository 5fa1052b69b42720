//! The command line: parse (clap), call the library, report. No physics here.

mod bench;
mod runs;
mod study;
mod yade;

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::scenario::config::Precision;
use crate::scenario::{resolve, Resolved, Scenario};

/// `erosim --version`: the crate's version and the git commit it was built from.
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("EROSIM_GIT_COMMIT"),
    ")"
);

/// erosim — grain-scale simulation of internal erosion: discrete elements for the grains
/// coupled with a lattice Boltzmann fluid. Scenario files are TOML in SI units
/// (docs/scenario.md); outputs are CSV, VTK (ParaView) and PNG (docs/outputs.md).
#[derive(Parser, Debug)]
#[command(
    name = "erosim",
    version = VERSION,
    after_help = "Examples:\n  erosim                                   run the built-in default scenario into out/default\n  erosim --overwrite                       the same, replacing an earlier run there\n  erosim run scenarios/channel_disks.toml --out out/channel\n  erosim check scenarios/channel_disks.toml  validate and print the derived quantities\n  erosim bench lbm --threads 2 --precision f32\n\nDocumentation: docs/scenario.md (keys and units), docs/outputs.md (files and columns)."
)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Without a subcommand, `erosim [SCENARIO] [--overwrite] …` is `erosim run …`.
    #[command(flatten)]
    pub run: RunArgs,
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
    /// The reproduction protocol of the paper (docs/reproduction.md): runs the campaigns of
    /// `scenarios/reproduce/` (resumable: finished runs are kept), then writes the report
    /// (`out/reproduce/report.md`) with the ensemble curves and figures.
    Reproduce(ReproduceArgs),
    /// Laboratory tests read with the energy terms: `lab TESTS.csv` (P_F, P_k, P_t and their
    /// ratio per test), `lab fit SERIES.csv` (erosion rate against flow power).
    Lab(LabArgs),
    /// The paper's engine (YADE-LBM) side by side: run an export of
    /// `../shared/yade/hole_erosion.py` with the engine-compatible coupling and compare
    /// (`yade held DIR`).
    #[command(subcommand)]
    Yade(YadeCommand),
    /// Write a scenario from another code's case (`import yade DIR --out FILE`).
    #[command(subcommand)]
    Import(ImportCommand),
}

#[derive(Subcommand, Debug)]
pub enum ImportCommand {
    /// A scenario that runs the YADE harness's export in DIR with erosim's own coupling
    /// model: the same lattice, walls, discs (ids as in assembly.csv), exactly its bonds
    /// with their strengths, the same DEM Δt, ramp and hold, RadFactor as r_h/r, removal at
    /// the harness's line. Copies assembly.csv and bonds.csv beside the scenario.
    Yade {
        /// The harness's output folder.
        dir: PathBuf,
        /// The scenario file to write (default: DIR/erosim.toml).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand, Debug)]
pub enum YadeCommand {
    /// The harness's held ramp (discs held, ΔP ramped over `RAMP` LB steps) on the export in
    /// DIR with the engine-compatible coupling: writes `held_forces.csv` in the harness's
    /// format to --out and, where DIR has the engine's own `held_forces.csv` (and its saved
    /// `lbm-nodes/Vx_*`), compares per-disc force, torque, total F_x and flow rate.
    Held(YadeHeldArgs),
    /// The harness's coupled run (its RAMP, HOLD, LBSTEPS, SAMPLES, ERODE_EVERY) on the export
    /// in DIR with erosim's DEM under the engine-compatible coupling: writes `free.csv`
    /// (intact bonds, eroded mass, max speed and Mach over time) to --out and, where DIR has
    /// the engine's `eroded_mass.csv`, prints both side by side.
    Free(YadeFreeArgs),
}

#[derive(Args, Debug)]
pub struct YadeFreeArgs {
    /// The harness's output folder.
    pub dir: PathBuf,
    /// Where to write `free.csv` (default: DIR/erosim_engine).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// LB steps of the free phase (default: the export's LBSTEPS).
    #[arg(long)]
    pub lb_steps: Option<u64>,
    /// Switch one of the engine's rules off (repeatable), as for `yade held`.
    #[arg(long = "without", value_name = "RULE")]
    pub without: Vec<String>,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct YadeHeldArgs {
    /// The harness's output folder (setup.json, LBM.log, assembly.csv, bonds.csv).
    pub dir: PathBuf,
    /// Where to write erosim's `held_forces.csv` and `comparison.json` (default:
    /// DIR/erosim_engine).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Switch one of the engine's rules off (repeatable): shell_density, crowded_switch_off,
    /// absolute_pressure, two_step_mean.
    #[arg(long = "without", value_name = "RULE")]
    pub without: Vec<String>,
    /// Which coupling: `engine` (the engine-compatible one) or `erosim` (erosim's own model
    /// on the imported case, `erosim import yade`; forces at the end of the held ramp).
    #[arg(long, default_value = "engine")]
    pub model: String,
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
    /// Run even when the feasibility check refuses it (memory, grains, DEM substeps, steps,
    /// threads: docs/usage.md, "Limits").
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// The folder of the protocol's campaign files.
    #[arg(long, default_value = "scenarios/reproduce")]
    pub protocol: PathBuf,
    /// The paper-scale protocol (`<protocol>/paper_scale/`: hours per run; use with
    /// `--emit slurm` on a cluster).
    #[arg(long)]
    pub paper_scale: bool,
    /// Write a Slurm job array per campaign instead of running (`slurm`).
    #[arg(long)]
    pub emit: Option<String>,
    /// Only write the report from the runs already finished.
    #[arg(long)]
    pub report_only: bool,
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
    /// The plots' file format: png or svg.
    #[arg(long, default_value = "png")]
    pub figure_format: crate::io::figure::FigureFormat,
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
        /// The plot's file format: png or svg.
        #[arg(long, default_value = "png")]
        figure_format: crate::io::figure::FigureFormat,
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
    /// Replace the output file if it exists.
    #[arg(long)]
    pub overwrite: bool,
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
    /// Run even when the feasibility check refuses it (memory, grains, DEM substeps, steps,
    /// threads: docs/usage.md, "Limits").
    #[arg(long)]
    pub force: bool,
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
    /// Run even when the feasibility check refuses it (memory, grains, DEM substeps, steps,
    /// threads: docs/usage.md, "Limits").
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML). Without one, the built-in default scenario is checked.
    pub scenario: Option<PathBuf>,
    /// Report a run the feasibility check refuses without failing.
    #[arg(long)]
    pub force: bool,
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
    /// Where the links place the grains' surfaces (`numerics.boundary`).
    #[arg(long, value_enum, default_value_t = BoundaryArg::Halfway)]
    pub boundary: BoundaryArg,
}

/// The scenario's `numerics.boundary`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BoundaryArg {
    Halfway,
    Bouzidi,
    Cli,
    Quadratic,
}

impl From<BoundaryArg> for crate::lbm::boundary::BoundaryScheme {
    fn from(b: BoundaryArg) -> Self {
        match b {
            BoundaryArg::Halfway => Self::Halfway,
            BoundaryArg::Bouzidi => Self::Bouzidi,
            BoundaryArg::Cli => Self::Cli,
            BoundaryArg::Quadratic => Self::Quadratic,
        }
    }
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
        // clap's message starts with its own "error: ", which the caller prints too.
        Err(e) => {
            let text = e.to_string();
            let text = text.strip_prefix("error: ").unwrap_or(&text).trim_end();
            return Err(UsageError(text.to_string()).into());
        }
    };
    match cli.command.unwrap_or(Command::Run(cli.run)) {
        Command::Run(a) => runs::cmd_run(a),
        Command::Resume(a) => runs::cmd_resume(a),
        Command::Check(a) => runs::cmd_check(a),
        Command::Pack(a) => runs::cmd_pack(a),
        Command::Bench(BenchCommand::Lbm(a)) => bench::cmd_bench_lbm(a),
        Command::Bench(BenchCommand::Dem(a)) => bench::cmd_bench_dem(a),
        Command::Bench(BenchCommand::Coupled(a)) => bench::cmd_bench_coupled(a),
        Command::Bench(BenchCommand::Energy(a)) => bench::cmd_bench_energy(a),
        Command::Campaign(a) => study::cmd_campaign(a),
        Command::Analyze(a) => study::cmd_analyze(a),
        Command::Reproduce(a) => study::cmd_reproduce(a),
        Command::Lab(a) => study::cmd_lab(a),
        Command::Yade(YadeCommand::Held(a)) => yade::cmd_held(a),
        Command::Yade(YadeCommand::Free(a)) => yade::cmd_free(a),
        Command::Import(ImportCommand::Yade { dir, out }) => yade::cmd_import(&dir, out),
    }
}

/// For a scenario that does not parse: if the file is a campaign file (a `base` and what
/// campaigns vary), the error that says so and what to run instead.
fn campaign_file_hint(path: &Path) -> Option<anyhow::Error> {
    let table: toml::Table = toml::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let campaign = table.contains_key("base")
        && ["vary", "set", "replicates"]
            .iter()
            .any(|k| table.contains_key(*k));
    campaign.then(|| {
        crate::scenario::error::InvalidInput(format!(
            "{} is a campaign file (it has `base` and `vary`/`set`), not a scenario: run it \
             with `erosim campaign {}` (docs/campaign.md)",
            path.display(),
            path.display()
        ))
        .into()
    })
}

/// A command line clap refused (its message without clap's "error: ").
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The exit statuses of erosim (docs/usage.md, "Exit codes").
pub mod exit {
    /// Any other failure (a run that failed, a folder in use, a campaign with failed runs).
    pub const FAILED: u8 = 1;
    /// Invalid input: a bad command line, scenario, campaign or CSV file, or a run the
    /// feasibility check refuses.
    pub const INVALID_INPUT: u8 = 2;
    /// A run stopped by its physics (`mach_limit`, `diverged`, `grain_displacement_limit`).
    pub const NUMERICAL_STOP: u8 = 3;
    /// A file could not be read or written (disk full, permissions).
    pub const IO: u8 = 4;
    /// Stopped by a signal after writing checkpoints: 128 + the signal (130 SIGINT, 143
    /// SIGTERM).
    pub const SIGNAL_BASE: u8 = 128;
}

/// The exit status for the error `e` a command returned ([`exit`]).
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if let Some(s) = e.downcast_ref::<crate::signals::StoppedBySignal>() {
        return (exit::SIGNAL_BASE as i32 + s.signal).clamp(0, 255) as u8;
    }
    if e.downcast_ref::<crate::simulation::EarlyStop>().is_some() {
        return exit::NUMERICAL_STOP;
    }
    if e.downcast_ref::<crate::scenario::ScenarioError>().is_some()
        || e.downcast_ref::<crate::scenario::feasibility::NotFeasible>()
            .is_some()
        || e.downcast_ref::<UsageError>().is_some()
        || e.downcast_ref::<crate::scenario::error::InvalidInput>()
            .is_some()
        || e.downcast_ref::<crate::io::table::TableError>().is_some()
    {
        return exit::INVALID_INPUT;
    }
    if e.chain()
        .any(|c| c.downcast_ref::<std::io::Error>().is_some())
    {
        return exit::IO;
    }
    exit::FAILED
}

pub(crate) fn load(path: Option<&Path>, threads: Option<usize>) -> anyhow::Result<Resolved> {
    let (scenario, base) = match path {
        Some(p) => (
            Scenario::from_file(p).map_err(|e| campaign_file_hint(p).unwrap_or(e.into()))?,
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        None => (Scenario::builtin_default(), PathBuf::from(".")),
    };
    Ok(resolve(&scenario, &base, threads)?)
}
