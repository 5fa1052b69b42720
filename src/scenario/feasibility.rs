//! Whether a valid scenario can run on this machine in reasonable time: the work (grains,
//! DEM substeps per step, steps, threads) against stated limits. `check`, `run`, `resume`
//! and `campaign` refuse an infeasible run before anything is allocated, unless `--force`
//! (docs/usage.md, "Limits"). The memory a lattice needs is checked by `resolve` against the
//! memory available ([`available_memory_bytes`]), before its maps are built.

use super::Resolved;

/// The most grains of an assembly (the paper's test has ~1 000).
pub const MAX_GRAINS: usize = 1_000_000;
/// The most DEM substeps per fluid step (the paper-size test takes 11).
pub const MAX_SUBSTEPS: u64 = 10_000;
/// The most fluid steps of a run (the paper-scale test takes ~3 million).
pub const MAX_STEPS: u64 = 1_000_000_000;
/// The most worker threads per core: more only adds switching.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// One reason a run cannot work here: the key to change, its value, the limit.
#[derive(Clone, Debug, PartialEq)]
pub struct Infeasible {
    pub key: &'static str,
    pub value: String,
    pub limit: String,
}

impl std::fmt::Display for Infeasible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}`: {} ({})", self.key, self.value, self.limit)
    }
}

/// The refusal of an infeasible run: every reason, and how to override.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("this run cannot work on this machine: {}. Change those keys, or pass --force to run it anyway (docs/usage.md, \"Limits\")", .0.iter().map(|r| r.to_string()).collect::<Vec<_>>().join("; "))]
pub struct NotFeasible(pub Vec<Infeasible>);

/// Bytes of memory available to a new process (`MemAvailable` of /proc/meminfo), if known.
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

impl Resolved {
    /// Every reason this run cannot work here (empty: it can), against the limits above on
    /// a machine of `cores` cores. (Memory is checked by `resolve`, before the lattice's
    /// maps are built.)
    pub fn infeasibilities(&self, cores: usize) -> Vec<Infeasible> {
        let d = &self.derived;
        let mut out = Vec::new();
        if let Some(g) = &d.grains {
            if g.grains > MAX_GRAINS {
                out.push(Infeasible {
                    key: "grains.assembly.d_mean_m",
                    value: format!(
                        "{}{} grains",
                        if g.grains_is_estimate { "≈ " } else { "" },
                        g.grains
                    ),
                    limit: format!("at most {MAX_GRAINS}: larger grains or a smaller assembly"),
                });
            }
            if g.substeps > MAX_SUBSTEPS {
                out.push(Infeasible {
                    key: "grains.contact.kn_over_d_n_m2",
                    value: format!("{} DEM substeps per fluid step", g.substeps),
                    limit: format!("at most {MAX_SUBSTEPS}: a softer contact (`grains.contact.kn_over_d_n_m2`), a larger `grains.dt_fraction`, or a smaller fluid step"),
                });
            }
        }
        if d.steps > MAX_STEPS {
            out.push(Infeasible {
                key: "run.duration_s",
                value: format!("{} steps", d.steps),
                limit: format!(
                    "at most {MAX_STEPS:.0e} steps: a shorter run or a larger time step"
                ),
            });
        }
        if d.threads > MAX_THREADS_PER_CORE * cores {
            out.push(Infeasible {
                key: "numerics.threads",
                value: d.threads.to_string(),
                limit: format!(
                    "at most {} on this machine's {cores} core(s) ({MAX_THREADS_PER_CORE} per core; 0 = one per core)",
                    MAX_THREADS_PER_CORE * cores
                ),
            });
        }
        out
    }

    /// `Err(NotFeasible)` unless this run can work here (or `force`).
    pub fn ensure_feasible(&self, force: bool) -> Result<(), NotFeasible> {
        let reasons = self.infeasibilities(crate::threads::effective_threads(0));
        if force || reasons.is_empty() {
            Ok(())
        } else {
            Err(NotFeasible(reasons))
        }
    }
}
