//! `erosim campaign`, `analyze` and `lab`: from runs to erosion laws.

use anyhow::Context;

use super::{AnalyzeArgs, CampaignAction, CampaignArgs, LabAction, LabArgs, ReproduceArgs};

pub(super) fn cmd_campaign(a: CampaignArgs) -> anyhow::Result<()> {
    use crate::campaign::{collect, emit_slurm, run_local, Campaign};
    let report = |c: &Campaign| -> anyhow::Result<()> {
        let (files, missing) = collect(c)?;
        if !missing.is_empty() {
            errln!(
                "{} of {} runs not finished yet: {:?}",
                missing.len(),
                c.runs.len(),
                missing
            );
        }
        outln!("table and laws in {}:", c.out.display());
        for f in files {
            outln!("  {}", f.display());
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
    for r in &c.runs {
        r.resolved
            .ensure_feasible(a.force)
            .with_context(|| format!("run_{:03} of the campaign", r.index))?;
    }
    match a.emit.as_deref() {
        Some("slurm") => {
            let script = emit_slurm(&c)?;
            outln!(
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
    errln!(
        "erosim: campaign \"{}\": {} runs into {}",
        c.spec.name,
        c.runs.len(),
        c.out.display()
    );
    let o = run_local(&c, a.runs_at_once, a.stop_at_step, !a.quiet)?;
    errln!(
        "campaign: {} finished, {} already done, {} stopped, {} failed",
        o.finished,
        o.skipped,
        o.stopped,
        o.failed.len()
    );
    if !o.failed.is_empty() {
        for (k, e) in &o.failed {
            errln!("  run_{k:03}: {e}");
        }
        anyhow::bail!("{} run(s) failed", o.failed.len());
    }
    if o.stopped > 0 || crate::run::stop_requested() {
        errln!("stopped: run the same command again to continue");
        return crate::run::stopped_by_signal();
    }
    report(&c)
}

pub(super) fn cmd_analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
    let mut seen = Vec::new();
    let mut dirs = Vec::new();
    for d in &a.runs {
        let same = d.canonicalize().unwrap_or_else(|_| d.clone());
        if let Some(first) = seen.iter().position(|s| s == &same) {
            crate::invalid_input!(
                "analyze: {} and {} are the same run folder: give each run once",
                a.runs[first].display(),
                d.display()
            );
        }
        seen.push(same);
        match crate::analysis::runs::unusable(d) {
            Some(why) => errln!("warning: {} skipped: {why}", d.display()),
            None => dirs.push(d.clone()),
        }
    }
    if dirs.is_empty() {
        crate::invalid_input!(
            "analyze: none of the {} folder(s) holds a run to analyze (see the warnings)",
            a.runs.len()
        );
    }
    let rows = dirs
        .iter()
        .map(|d| crate::analysis::runs::analyze_run(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for r in rows
        .iter()
        .filter(|r| r.outcome != crate::run::files::RunStatus::FINISHED)
    {
        errln!(
            "warning: {}: outcome `{}`: listed with it, left out of the fits",
            r.run,
            r.outcome
        );
    }
    let laws = crate::analysis::runs::fit_laws(&rows);
    let mut files =
        crate::analysis::runs_report::write_report(&rows, &laws, &a.out, a.figure_format)?;
    files.push(crate::analysis::reproduce::write_ensemble_curves(
        &dirs, &a.out,
    )?);
    for c in &laws.per_cohesion {
        for why in crate::analysis::runs_report::missing_law_reasons(c) {
            outln!("no {why}");
        }
    }
    outln!("{} runs analysed; written:", rows.len());
    for f in files {
        outln!("  {}", f.display());
    }
    Ok(())
}

pub(super) fn cmd_lab(a: LabArgs) -> anyhow::Result<()> {
    use crate::analysis::lab;
    if let Some(LabAction::Fit {
        series,
        out,
        figure_format,
    }) = a.action
    {
        return crate::analysis::lab::fit_series(&series, &out, figure_format);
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
    out!("{}", lab::markdown(&rows));
    for f in files {
        outln!("written: {}", f.display());
    }
    Ok(())
}

/// The paper-scale preset's domain length, m (`scenarios/hole_erosion.toml`): a protocol on
/// a domain of length L applies ΔP_paper·L/L_paper, the same pressure gradient.
const PAPER_DOMAIN_LENGTH_M: f64 = 0.045;

pub(super) fn cmd_reproduce(a: ReproduceArgs) -> anyhow::Result<()> {
    use crate::analysis::reproduce::{write_report, CAMPAIGNS};
    use crate::campaign::{collect, emit_slurm, run_local, Campaign};
    let dir = if a.paper_scale {
        a.protocol.join("paper_scale")
    } else {
        a.protocol.clone()
    };
    let campaigns: Vec<Campaign> = CAMPAIGNS
        .iter()
        .map(|name| Campaign::load(&dir.join(format!("{name}.toml"))))
        .collect::<anyhow::Result<_>>()?;
    match a.emit.as_deref() {
        Some("slurm") => {
            for c in &campaigns {
                let script = emit_slurm(c)?;
                outln!(
                    "{}: {} runs, submit with `sbatch {}`",
                    c.spec.name,
                    c.runs.len(),
                    script.display()
                );
            }
            outln!(
                "when they are done: `erosim reproduce --protocol {}{} --report-only`",
                a.protocol.display(),
                if a.paper_scale { " --paper-scale" } else { "" }
            );
            return Ok(());
        }
        Some(other) => anyhow::bail!("--emit {other}: allowed is `slurm`"),
        None => {}
    }
    let total: usize = campaigns.iter().map(|c| c.runs.len()).sum();
    if !a.report_only {
        errln!(
            "erosim: reproduction protocol {}: {} campaigns, {total} runs",
            dir.display(),
            campaigns.len()
        );
        for c in &campaigns {
            errln!(
                "campaign \"{}\": {} runs into {}",
                c.spec.name,
                c.runs.len(),
                c.out.display()
            );
            let o = run_local(c, None, None, !a.quiet)?;
            for (k, e) in &o.failed {
                errln!("  run_{k:03} failed: {e}");
            }
            if crate::run::stop_requested() {
                errln!("stopped: run `erosim reproduce` again to continue");
                return crate::run::stopped_by_signal();
            }
        }
    }
    for c in &campaigns {
        collect(c)?;
    }
    let root = campaigns[0]
        .out
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    // Each campaign's ΔP_paper/ΔP from its own domain (the protocol mixes both scales).
    let dp_scales: Vec<f64> = campaigns
        .iter()
        .map(|c| {
            c.runs.first().map_or(1.0, |r| {
                PAPER_DOMAIN_LENGTH_M / r.resolved.scenario.domain.length_m
            })
        })
        .collect();
    let files = write_report(&root, &dp_scales)?;
    outln!("report and figures:");
    for f in files {
        outln!("  {}", f.display());
    }
    Ok(())
}
