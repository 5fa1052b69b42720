//! A campaign for a cluster: per-run scenario files and a Slurm job-array script.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::{Campaign, CAMPAIGN_INDEX};

/// Writes, for a cluster, one scenario file per run (`scenarios/run_XXX.toml`, relative
/// data paths made absolute), `campaign.csv` and `campaign.slurm`, a Slurm job-array script
/// in which array task k runs (or resumes) combination k with `erosim`. Returns the script.
pub fn emit_slurm(c: &Campaign) -> anyhow::Result<PathBuf> {
    let dir = c.out.join("scenarios");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let base = std::fs::canonicalize(&c.base_dir).unwrap_or(c.base_dir.clone());
    for r in &c.runs {
        let mut table: toml::Table = toml::from_str(&r.text)?;
        for key in ["obstacles.csv", "grains.assembly.csv"] {
            absolutize(&mut table, key, &base);
        }
        crate::io::atomic::write_string_atomic(
            &dir.join(format!("run_{:03}.toml", r.index)),
            &toml::to_string(&table)?,
        )?;
    }
    crate::io::atomic::write_string_atomic(&c.out.join(CAMPAIGN_INDEX), &c.index_csv())?;
    let out = std::fs::canonicalize(&c.out).unwrap_or(c.out.clone());
    let threads = c.spec.threads_per_run;
    let script = format!(
        r#"#!/bin/bash
# Slurm job array for the erosim campaign "{name}" ({n} runs), written by
# `erosim campaign --emit slurm`. Submit with `sbatch {script}`; when the tasks are done,
# `erosim campaign collect CAMPAIGN.toml` writes the table and the fitted laws.
# A task finds its run finished (skips), interrupted (resumes from its checkpoint) or new.
# Needs `erosim` on the PATH of the compute nodes (`cargo install --path .` in the
# repository). Set the time limit and partition for your cluster.
# Two minutes before the time limit Slurm sends SIGTERM to erosim (the batch shell is
# erosim, by `exec`): it writes its checkpoint and exits 143. A task's exit code (sacct)
# then tells the runs apart: 0 done; 130 or 143 stopped with its checkpoint (resubmit the
# task: it resumes); 3 stopped by its physics (status.json says why; resubmitting does
# not help); 2 invalid input; 1 or 4 failed (see slurm-*.out).
#SBATCH --signal=B:TERM@120
#SBATCH --job-name=erosim-{name}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={threads}
#SBATCH --output={out}/slurm-%A_%a.out
##SBATCH --time=24:00:00
##SBATCH --partition=...
set -euo pipefail
i=$(printf "%03d" "$SLURM_ARRAY_TASK_ID")
dir="{out}/run_$i"
if [ -f "$dir/summary.json" ]; then
  echo "run_$i already finished"; exit 0
elif [ -f "$dir/checkpoint.bin" ]; then
  exec erosim resume "$dir" --threads "$SLURM_CPUS_PER_TASK"
else
  exec erosim run "{out}/scenarios/run_$i.toml" --out "$dir" --overwrite --threads "$SLURM_CPUS_PER_TASK"
fi
"#,
        name = c.spec.name,
        n = c.runs.len(),
        script = out.join("campaign.slurm").display(),
        last = c.runs.len().saturating_sub(1),
        out = out.display(),
    );
    let path = c.out.join("campaign.slurm");
    crate::io::atomic::write_string_atomic(&path, &script)?;
    Ok(path)
}

fn absolutize(table: &mut toml::Table, key: &str, base: &Path) {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        match t.get_mut(*p).and_then(|v| v.as_table_mut()) {
            Some(next) => t = next,
            None => return,
        }
    }
    if let Some(toml::Value::String(s)) = t.get_mut(parts[parts.len() - 1]) {
        if Path::new(s.as_str()).is_relative() {
            *s = base.join(&*s).display().to_string();
        }
    }
}
