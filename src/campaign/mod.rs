//! Parametric campaigns (`erosim campaign`): a base scenario and the values to vary; every
//! combination runs into its own folder, several at a time on the local cores, resumable;
//! or a Slurm job-array script runs them on a cluster (`--emit slurm`), and
//! `erosim campaign collect` gathers the results. At the end, the table over runs and the
//! fitted laws (crate::analysis).
//!
//! Campaign file (TOML, docs/campaign.md):
//!
//! ```toml
//! name = "paper"
//! base = "hole_erosion.toml"   # relative to this file; "default" = the built-in scenario
//! out = "out/paper"            # optional, relative to the working directory
//! threads_per_run = 1
//! runs_at_once = 0             # 0: cores / threads_per_run
//! set = { "run.duration_s" = 50.0 }   # optional overrides for every run
//! [[vary]]
//! keys = ["grains.contact.cohesion_n_over_d_n_m", "grains.contact.cohesion_s_over_d_n_m"]
//! values = [0.253, 1.27]
//! [[vary]]
//! keys = ["boundaries.left.pressure_pa"]
//! values = [0.1, 0.2]
//! ```

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::Context;
use serde::Deserialize;

use crate::run::files::{RunDir, RunState, RunStatus};
use crate::run::{RunEnd, RunOptions};
use crate::scenario::overrides::set_dotted_key;
use crate::scenario::{resolve, Resolved, Scenario, DEFAULT_SCENARIO};

mod slurm;
pub use slurm::emit_slurm;

/// The campaign file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    pub name: String,
    /// Base scenario, relative to the campaign file; `default` for the built-in one.
    pub base: String,
    /// Output folder (default `out/<name>`).
    pub out: Option<PathBuf>,
    #[serde(default = "one")]
    pub threads_per_run: usize,
    /// Runs at once; 0 = available cores / threads_per_run.
    #[serde(default)]
    pub runs_at_once: usize,
    /// Overrides applied to every run: dotted scenario key → value.
    #[serde(default)]
    pub set: toml::Table,
    /// What to vary: every combination of the lists is run.
    #[serde(default)]
    pub vary: Vec<Vary>,
    /// Runs of each combination, with assembly seeds `grains.assembly.seed` + 0, 1, …
    /// (replicates of one random assembly draw); 1: the combination once, as given.
    #[serde(default = "one")]
    pub replicates: usize,
}

fn one() -> usize {
    1
}

/// One varied quantity: the same value goes to every key of `keys` (e.g. the normal and
/// shear cohesions).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    pub keys: Vec<String>,
    pub values: Vec<toml::Value>,
}

/// One combination: its folder and its resolved scenario.
pub struct CampaignRun {
    pub index: usize,
    /// Which replicate of its combination (0 … replicates − 1) and its assembly seed (None
    /// when the campaign has no replicates).
    pub replicate: usize,
    pub seed: Option<u64>,
    pub dir: PathBuf,
    /// The varied values, in the order of `vary`.
    pub values: Vec<toml::Value>,
    /// The scenario text of this run (base + set + values).
    pub text: String,
    pub resolved: Resolved,
}

/// A loaded campaign: the spec, its folder and every combination, checked.
pub struct Campaign {
    pub spec: CampaignSpec,
    pub out: PathBuf,
    pub runs: Vec<CampaignRun>,
    /// Folder the base scenario's relative paths are relative to.
    pub base_dir: PathBuf,
}

/// Every combination of the varied lists, the first varying slowest.
fn combinations(vary: &[Vary]) -> Vec<Vec<toml::Value>> {
    let mut out: Vec<Vec<toml::Value>> = vec![Vec::new()];
    for v in vary {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                v.values.iter().map(move |x| {
                    let mut p = prefix.clone();
                    p.push(x.clone());
                    p
                })
            })
            .collect();
    }
    out
}

/// Each key of a campaign is set once: in `set` or in one `[[vary]]` entry, and every
/// `[[vary]]` entry has a key and a value.
fn check_keys_set_once(spec: &CampaignSpec) -> anyhow::Result<()> {
    let mut seen: Vec<(&str, String)> = spec
        .set
        .keys()
        .map(|k| (k.as_str(), "`set`".to_string()))
        .collect();
    for (n, v) in spec.vary.iter().enumerate() {
        if v.keys.is_empty() || v.values.is_empty() {
            crate::invalid_input!(
                "campaign `vary` entry {:?}: needs at least one key and one value",
                v.keys
            );
        }
        for key in &v.keys {
            if let Some((_, first)) = seen.iter().find(|(k, _)| k == key) {
                crate::invalid_input!(
                    "campaign key `{key}` is set in {first} and again in `[[vary]]` entry {}: each key may be set once (campaign.csv would report one value and the run use another)",
                    n + 1
                );
            }
            seen.push((key, format!("`[[vary]]` entry {}", n + 1)));
        }
    }
    Ok(())
}

/// The base scenario's table and the folder its relative paths start from (`scenarios`
/// for the built-in `default`).
fn base_table(spec: &CampaignSpec, here: &Path) -> anyhow::Result<(toml::Table, PathBuf)> {
    let (base_text, base_dir) = if spec.base == "default" {
        (DEFAULT_SCENARIO.to_string(), PathBuf::from("scenarios"))
    } else {
        let p = here.join(&spec.base);
        (
            std::fs::read_to_string(&p)
                .with_context(|| format!("campaign `base` = {}: cannot read it", p.display()))?,
            p.parent().unwrap_or(Path::new(".")).to_path_buf(),
        )
    };
    let base: toml::Table = toml::from_str(&base_text).map_err(|e| {
        crate::scenario::error::InvalidInput(format!("base scenario {}: {e}", spec.base))
    })?;
    Ok((base, base_dir))
}

impl Campaign {
    /// Reads the campaign file and resolves every combination (an invalid one is an error
    /// naming the run and the key).
    pub fn load(path: &Path) -> anyhow::Result<Campaign> {
        Self::load_with(path, None)
    }

    /// As [`Self::load`], with `threads_per_run` overriding the file's.
    pub fn load_with(path: &Path, threads_per_run: Option<usize>) -> anyhow::Result<Campaign> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read campaign file {}", path.display()))?;
        let mut spec: CampaignSpec = toml::from_str(&text).map_err(|e| {
            crate::scenario::error::InvalidInput(format!("campaign file {}: {e}", path.display()))
        })?;
        if let Some(t) = threads_per_run {
            spec.threads_per_run = t;
        }
        let here = path.parent().unwrap_or(Path::new("."));
        if spec.threads_per_run == 0 {
            crate::invalid_input!("campaign `threads_per_run` = 0: must be ≥ 1");
        }
        if spec.name.is_empty() || spec.name.chars().any(|c| c.is_control() || c == '/') {
            crate::invalid_input!(
                "campaign `name` = {:?}: must be non-empty, without control characters or `/` (it names the output folder)",
                spec.name
            );
        }
        check_keys_set_once(&spec)?;
        let (base, base_dir) = base_table(&spec, here)?;
        let out = spec
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&spec.name));
        if spec.replicates == 0 {
            crate::invalid_input!("campaign `replicates` = 0: must be ≥ 1");
        }
        const SEED: &str = "grains.assembly.seed";
        if spec.replicates > 1 && spec.vary.iter().any(|v| v.keys.iter().any(|k| k == SEED)) {
            crate::invalid_input!("campaign `replicates` = {} with `{SEED}` varied: the replicates set the seeds; vary one or the other", spec.replicates);
        }
        let mut runs = Vec::new();
        for values in combinations(&spec.vary) {
            for replicate in 0..spec.replicates {
                let index = runs.len();
                let mut table = base.clone();
                for (k, v) in &spec.set {
                    set_dotted_key(&mut table, k, v.clone(), "campaign key")?;
                }
                for (vary, value) in spec.vary.iter().zip(&values) {
                    for key in &vary.keys {
                        set_dotted_key(&mut table, key, value.clone(), "campaign key")?;
                    }
                }
                let seed = if spec.replicates > 1 {
                    let seed = replicate_seed(&table, replicate)?;
                    set_dotted_key(
                        &mut table,
                        SEED,
                        toml::Value::Integer(seed as i64),
                        "campaign key",
                    )?;
                    Some(seed)
                } else {
                    None
                };
                let text = toml::to_string(&table)?;
                let label = format!("campaign run {index} ({})", describe(&spec.vary, &values));
                let sc = Scenario::from_toml_str(&text, &label)?;
                let resolved = resolve(&sc, &base_dir, Some(spec.threads_per_run))
                    .with_context(|| label.clone())?;
                runs.push(CampaignRun {
                    index,
                    replicate,
                    seed,
                    dir: out.join(format!("run_{index:03}")),
                    values: values.clone(),
                    text,
                    resolved,
                });
            }
        }
        Ok(Campaign {
            spec,
            out,
            runs,
            base_dir,
        })
    }

    /// `campaign.csv`: run folder and varied values, one row per run.
    pub fn index_csv(&self) -> String {
        let mut s = String::from("run");
        for v in &self.spec.vary {
            s.push(',');
            s.push_str(&v.keys.join("|"));
        }
        let replicated = self.spec.replicates > 1;
        if replicated {
            s.push_str(",replicate,grains.assembly.seed");
        }
        s.push('\n');
        for r in &self.runs {
            s.push_str(&format!("run_{:03}", r.index));
            for v in &r.values {
                s.push(',');
                s.push_str(&v.to_string());
            }
            if let (true, Some(seed)) = (replicated, r.seed) {
                s.push_str(&format!(",{},{seed}", r.replicate));
            }
            s.push('\n');
        }
        s
    }
}

/// The assembly seed of replicate `r` of a run whose scenario is `table`: its
/// `grains.assembly.seed` (default 1) + r; replicates need a generated assembly.
fn replicate_seed(table: &toml::Table, r: usize) -> anyhow::Result<u64> {
    let assembly = table
        .get("grains")
        .and_then(|g| g.get("assembly"))
        .and_then(|a| a.as_table())
        .filter(|a| a.contains_key("d_mean_m"))
        .ok_or_else(|| {
            anyhow::anyhow!("campaign `replicates`: the scenario needs a generated assembly (`grains.assembly.d_mean_m`), whose seed the replicates vary")
        })?;
    let base = match assembly.get("seed") {
        None => 1,
        Some(v) => v
            .as_integer()
            .filter(|&s| s >= 0)
            .ok_or_else(|| anyhow::anyhow!("campaign `replicates`: `grains.assembly.seed` = {v} is not a seed (an integer ≥ 0)"))? as u64,
    };
    Ok(base + r as u64)
}

fn describe(vary: &[Vary], values: &[toml::Value]) -> String {
    vary.iter()
        .zip(values)
        .map(|(v, x)| format!("{} = {x}", v.keys[0]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The campaign's index of runs (`campaign.csv`), in the campaign folder.
pub const CAMPAIGN_INDEX: &str = "campaign.csv";

/// How a local campaign went.
#[derive(Debug, Default)]
pub struct CampaignOutcome {
    pub finished: usize,
    pub skipped: usize,
    pub stopped: usize,
    pub failed: Vec<(usize, String)>,
}

/// A run of the campaign in progress: its progress line, and its line under the bar.
struct RunningRun {
    index: usize,
    slot: crate::run::ProgressSlot,
    line: Option<indicatif::ProgressBar>,
}

/// Locks `m`, also after a panic elsewhere (the data are progress counters and lines).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs every combination locally: finished runs are skipped, interrupted ones resumed
/// from their checkpoints. `runs_at_once` and `threads_per_run` override the file;
/// `stop_at_step` stops every run there with a checkpoint (tests, splitting by hand).
pub fn run_local(
    c: &Campaign,
    runs_at_once: Option<usize>,
    stop_at_step: Option<u64>,
    progress: bool,
) -> anyhow::Result<CampaignOutcome> {
    // One campaign process per folder (each run also locks its own).
    let _lock = RunDir::new(&c.out).lock()?;
    crate::io::atomic::write_string_atomic(&c.out.join(CAMPAIGN_INDEX), &c.index_csv())?;
    let threads = c.runs.first().map_or(1, |r| r.resolved.derived.threads);
    let cores = crate::threads::effective_threads(0);
    let at_once = match runs_at_once.unwrap_or(c.spec.runs_at_once) {
        0 => (cores / threads).max(1),
        n => n,
    }
    .min(c.runs.len().max(1));
    let display = CampaignDisplay::new(progress, c.runs.len(), at_once, threads);
    let next = AtomicUsize::new(0);
    let outcome = Mutex::new(CampaignOutcome::default());
    let workers_left = AtomicUsize::new(at_once);
    std::thread::scope(|s| {
        for _ in 0..at_once {
            s.spawn(|| {
                while !crate::run::stop_requested() {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(r) = c.runs.get(k) else { break };
                    let state = RunDir::new(&r.dir).state();
                    let slot = crate::run::ProgressSlot::default();
                    if state != RunState::Finished {
                        display.started(r.index, slot.clone());
                    }
                    let result = run_or_resume(r, state, slot, stop_at_step);
                    let mut o = lock(&outcome);
                    let line = record_outcome(&mut o, r.index, result);
                    display.ended(r.index, line, |running| counts(c, &o, running));
                }
                workers_left.fetch_sub(1, Ordering::SeqCst);
            });
        }
        if progress {
            s.spawn(|| display.refresh_while(&workers_left, &outcome, c));
        }
    });
    display.finish();
    Ok(outcome.into_inner().expect("threads joined"))
}

/// "d done, r running, l left" for a campaign of `c`'s runs.
fn counts(c: &Campaign, o: &CampaignOutcome, running: usize) -> String {
    let done = o.finished + o.skipped + o.stopped + o.failed.len();
    format!(
        "{done} done, {running} running, {} left",
        c.runs.len().saturating_sub(done + running)
    )
}

/// Runs `r`, or resumes it from its checkpoint; `None` when it had already finished.
fn run_or_resume(
    r: &CampaignRun,
    state: RunState,
    slot: crate::run::ProgressSlot,
    stop_at_step: Option<u64>,
) -> anyhow::Result<Option<crate::run::RunSummary>> {
    if state == RunState::Finished {
        return Ok(None);
    }
    let opts = RunOptions {
        out_dir: r.dir.clone(),
        overwrite: true,
        progress: crate::run::ProgressMode::Shared(slot),
        stop_at_step,
    };
    if state == RunState::Interrupted {
        crate::run::resume(r.resolved.clone(), &opts)
    } else {
        crate::run::run(r.resolved.clone(), &opts)
    }
    .map(Some)
}

/// Counts run `index`'s result into `o`; returns the line that reports it.
fn record_outcome(
    o: &mut CampaignOutcome,
    index: usize,
    result: anyhow::Result<Option<crate::run::RunSummary>>,
) -> String {
    match result {
        Ok(None) => {
            o.skipped += 1;
            format!("run_{index:03} already finished")
        }
        Ok(Some(s)) if matches!(s.end, RunEnd::Stopped(_)) => {
            o.stopped += 1;
            format!(
                "run_{index:03} stopped at step {} (checkpoint written)",
                s.steps
            )
        }
        Ok(Some(s)) => {
            o.finished += 1;
            format!(
                "run_{index:03} done in {:.1} s: {}",
                s.wall_s,
                s.summary
                    .erosion
                    .as_ref()
                    .map_or(String::new(), |e| format!(
                        "M_e/M_0 = {:.3}",
                        e.eroded_fraction
                    ))
            )
        }
        Err(e) => {
            o.failed.push((index, format!("{e:#}")));
            format!("run_{index:03} FAILED: {e:#}")
        }
    }
}

/// A campaign's progress: on a terminal a bar with a line per running run under it;
/// plain lines otherwise (a hidden bar would swallow them).
struct CampaignDisplay {
    multi: indicatif::MultiProgress,
    bar: Option<indicatif::ProgressBar>,
    /// Plain lines (progress asked for, no terminal).
    plain: bool,
    /// The running runs: index, progress slot, and its line under the bar.
    running: Mutex<Vec<RunningRun>>,
}

impl CampaignDisplay {
    fn new(progress: bool, runs: usize, at_once: usize, threads: usize) -> Self {
        let multi = indicatif::MultiProgress::new();
        let bar = (progress && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
            let pb = multi.add(indicatif::ProgressBar::new(runs as u64));
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "campaign {bar:30.cyan/blue} {pos}/{len} runs  {msg}  ETA {eta}",
                )
                .expect("valid template"),
            );
            pb.set_message(format!("{at_once} at once × {threads} thread(s)"));
            pb
        });
        let plain = progress && bar.is_none();
        CampaignDisplay {
            multi,
            bar,
            plain,
            running: Mutex::new(Vec::new()),
        }
    }

    /// Run `index` starts (or resumes), reporting through `slot`.
    fn started(&self, index: usize, slot: crate::run::ProgressSlot) {
        let line = self.bar.as_ref().map(|_| {
            let pb = self.multi.add(indicatif::ProgressBar::new_spinner());
            pb.set_style(
                indicatif::ProgressStyle::with_template("  {prefix} {msg}")
                    .expect("valid template"),
            );
            pb.set_prefix(format!("run_{index:03}"));
            pb.set_message("starting");
            pb
        });
        lock(&self.running).push(RunningRun { index, slot, line });
    }

    /// Run `index` ended with `line`; `status` gives the campaign's counts from the number
    /// of runs still running.
    fn ended(&self, index: usize, line: String, status: impl FnOnce(usize) -> String) {
        let mut run_list = lock(&self.running);
        if let Some(pos) = run_list.iter().position(|x| x.index == index) {
            if let Some(pb) = run_list.remove(pos).line {
                pb.finish_and_clear();
                self.multi.remove(&pb);
            }
        }
        let status = status(run_list.len());
        drop(run_list);
        match &self.bar {
            Some(pb) => {
                let _ = self.multi.println(line);
                pb.inc(1);
            }
            None if self.plain => errln!("{line} ({status})"),
            None => errln!("{line}"),
        }
    }

    /// The running runs' states, until no worker is left: under the bar, refreshed 4
    /// times a second; in plain lines, every minute.
    fn refresh_while(
        &self,
        workers_left: &AtomicUsize,
        outcome: &Mutex<CampaignOutcome>,
        c: &Campaign,
    ) {
        let mut last_plain = std::time::Instant::now();
        while workers_left.load(Ordering::SeqCst) > 0 {
            std::thread::sleep(std::time::Duration::from_millis(250));
            // Locked in the workers' order (outcome, then the running runs).
            let o = lock(outcome);
            let run_list = lock(&self.running);
            for r in run_list.iter() {
                if let Some(pb) = &r.line {
                    pb.set_message(lock(&r.slot).clone());
                }
            }
            if self.plain && last_plain.elapsed().as_secs() >= 60 && !run_list.is_empty() {
                last_plain = std::time::Instant::now();
                let states: Vec<String> = run_list
                    .iter()
                    .map(|r| format!("run_{:03}: {}", r.index, lock(&r.slot)))
                    .collect();
                let status = counts(c, &o, run_list.len());
                errln!("campaign: {status}; {}", states.join("; "));
            } else if let Some(pb) = &self.bar {
                pb.set_message(counts(c, &o, run_list.len()));
            }
        }
    }

    fn finish(self) {
        if let Some(pb) = self.bar {
            pb.finish_and_clear();
        }
    }
}

/// Gathers the finished runs: the table and the laws (crate::analysis::runs) in the
/// campaign folder. Returns the files written and the runs missing.
pub fn collect(c: &Campaign) -> anyhow::Result<(Vec<PathBuf>, Vec<usize>)> {
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for r in &c.runs {
        let dir = RunDir::new(&r.dir);
        // Finished runs, and runs the physics stopped (they are in the table with their
        // outcome, outside the fits); runs still to run or to resume are missing.
        let ended = dir.state() == RunState::Finished
            || dir
                .read_status()
                .is_some_and(|st| st.outcome != RunStatus::STOPPED);
        match ended.then(|| crate::analysis::runs::analyze_run(&r.dir)) {
            Some(Ok(mut row)) => {
                row.run = format!("run_{:03}", r.index);
                rows.push(row);
            }
            Some(Err(e)) if dir.state() == RunState::Finished => return Err(e),
            _ => missing.push(r.index),
        }
    }
    let laws = crate::analysis::runs::fit_laws(&rows);
    // The plots in the format of the runs' figures (the first run's: a campaign that varies
    // `output.figure_format` gets the first value).
    let format = c
        .runs
        .first()
        .map(|r| r.resolved.scenario.output.figure_format)
        .unwrap_or_default();
    let mut files = crate::analysis::runs_report::write_report(&rows, &laws, &c.out, format)?;
    let dirs: Vec<PathBuf> = c.runs.iter().map(|r| r.dir.clone()).collect();
    files.push(crate::analysis::reproduce::write_ensemble_curves(
        &dirs, &c.out,
    )?);
    Ok((files, missing))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::CHANNEL_SCENARIO;

    #[test]
    fn combinations_are_the_cartesian_product_first_slowest() {
        let v = |keys: &[&str], vals: &[i64]| Vary {
            keys: keys.iter().map(|k| k.to_string()).collect(),
            values: vals.iter().map(|&x| toml::Value::Integer(x)).collect(),
        };
        let c = combinations(&[v(&["a"], &[1, 2]), v(&["b", "c"], &[10, 20, 30])]);
        assert_eq!(c.len(), 6);
        assert_eq!(
            c[0],
            vec![toml::Value::Integer(1), toml::Value::Integer(10)]
        );
        assert_eq!(
            c[3],
            vec![toml::Value::Integer(2), toml::Value::Integer(10)]
        );
    }

    #[test]
    fn dotted_keys_are_set_and_bad_paths_named() {
        let mut t: toml::Table = toml::from_str("[a]\nb = 1\nc = 2").unwrap();
        let set = |t: &mut toml::Table, k: &str, v: i64| {
            set_dotted_key(t, k, toml::Value::Integer(v), "campaign key")
        };
        set(&mut t, "a.b", 5).unwrap();
        set(&mut t, "x.y.z", 7).unwrap();
        assert_eq!(t["a"]["b"].as_integer(), Some(5));
        assert_eq!(t["x"]["y"]["z"].as_integer(), Some(7));
        let e = set(&mut t, "a.c.d", 1).unwrap_err();
        assert!(e.to_string().contains("`a.c` is not a table"), "{e}");
    }

    /// `replicates = 3` runs each of two cohesions with the assembly seeds 7, 8, 9 (the base
    /// seed 7 + 0, 1, 2), indexed combination by combination, and lists replicate and seed
    /// in `campaign.csv`; replicates with the seed varied, or of a loaded assembly, are
    /// refused.
    #[test]
    fn replicates_run_each_combination_with_successive_seeds() {
        let dir = tempfile::tempdir().unwrap();
        let base = DEFAULT_SCENARIO.replace("seed = 1", "seed = 7");
        std::fs::write(dir.path().join("base.toml"), base).unwrap();
        let write = |extra: &str| {
            let path = dir.path().join("c.toml");
            std::fs::write(
                &path,
                format!(
                    "name = \"r\"\nbase = \"base.toml\"\nreplicates = 3\n{extra}\n[[vary]]\nkeys = [\"grains.contact.cohesion_n_over_d_n_m\"]\nvalues = [0.253, 0.506]\n"
                ),
            )
            .unwrap();
            path
        };
        let c = Campaign::load(&write("")).unwrap();
        assert_eq!(c.runs.len(), 6);
        let seeds: Vec<u64> = c.runs.iter().map(|r| r.seed.unwrap()).collect();
        assert_eq!(seeds, [7, 8, 9, 7, 8, 9]);
        for r in &c.runs {
            let a = &r.resolved.scenario.grains.as_ref().unwrap().assembly;
            assert_eq!(Some(a.seed), r.seed);
        }
        let csv = c.index_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert!(
            lines[0].ends_with(",replicate,grains.assembly.seed"),
            "{csv}"
        );
        assert_eq!(lines[5], "run_004,0.506,1,8");
        let varied = dir.path().join("varied.toml");
        std::fs::write(
            &varied,
            "name = \"r\"\nbase = \"base.toml\"\nreplicates = 2\n[[vary]]\nkeys = [\"grains.assembly.seed\"]\nvalues = [1, 2]\n",
        )
        .unwrap();
        let e = Campaign::load(&varied).err().unwrap().to_string();
        assert!(e.contains("vary one or the other"), "{e}");
        std::fs::write(dir.path().join("base.toml"), CHANNEL_SCENARIO).unwrap();
        let e = Campaign::load(&write("")).err().unwrap().to_string();
        assert!(e.contains("generated assembly"), "{e}");
    }
}
