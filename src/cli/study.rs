//! `erosim campaign`, `analyze` and `lab`: from runs to erosion laws.

use super::{AnalyzeArgs, CampaignAction, CampaignArgs, LabAction, LabArgs};

pub(super) fn cmd_campaign(a: CampaignArgs) -> anyhow::Result<()> {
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

pub(super) fn cmd_analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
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

pub(super) fn cmd_lab(a: LabArgs) -> anyhow::Result<()> {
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
