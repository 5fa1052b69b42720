//! `erosim run`, `resume`, `check` and `pack`.

use anyhow::Context;

use super::{load, CheckArgs, PackArgs, ResumeArgs, RunArgs};
use crate::run::files::{self, RunDir};
use crate::run::{run, ProgressMode, RunOptions};
use crate::scenario::resolve;

pub(super) fn cmd_run(a: RunArgs) -> anyhow::Result<()> {
    let resolved = load(a.scenario.as_deref(), a.threads)?;
    resolved.ensure_feasible(a.force)?;
    let out_dir = a
        .out
        .unwrap_or_else(|| crate::run::default_out_dir(a.scenario.as_deref()));
    if !a.quiet {
        errln!(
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
    report_run(&summary, &out_dir, a.quiet)?;
    crate::run::stopped_by_signal()?;
    Ok(())
}

pub(super) fn cmd_resume(a: ResumeArgs) -> anyhow::Result<()> {
    let sc = RunDir::new(&a.dir)
        .read_scenario()
        .with_context(|| format!("{} does not hold a run to resume", a.dir.display()))?;
    let resolved = resolve(&sc, &a.dir, a.threads)?;
    resolved.ensure_feasible(a.force)?;
    if !a.quiet {
        errln!(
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
    report_run(&summary, &a.dir, a.quiet)?;
    crate::run::stopped_by_signal()?;
    Ok(())
}

fn report_run(
    summary: &crate::run::RunSummary,
    out_dir: &std::path::Path,
    quiet: bool,
) -> anyhow::Result<()> {
    if summary.end == crate::run::RunEnd::AlreadyFinished {
        errln!(
            "the run in {} already finished (step {}, t = {:.4} s) after its last checkpoint: nothing to resume, nothing changed",
            out_dir.display(),
            summary.steps,
            summary.simulated_s
        );
        return Ok(());
    }
    if let crate::run::RunEnd::Stopped(step) = summary.end {
        errln!(
            "stopped at step {step} (t = {:.4} s); checkpoint written: continue with `erosim resume {}`",
            summary.simulated_s,
            out_dir.display()
        );
        return Ok(());
    }
    if !quiet {
        outln!("done: {} steps, {:.4} s simulated in {:.1} s wall ({:.0} MLUPS incl. outputs); outputs in {}:", summary.steps, summary.simulated_s, summary.wall_s, summary.mlups, out_dir.display());
        let names: Vec<String> = summary
            .files
            .iter()
            .filter_map(|f| f.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .collect();
        let count = |kind: &str| files::count_step_files(names.iter().map(String::as_str), kind);
        // The plots are `.svg` with `output.figure_format = "svg"`.
        let extra: Vec<&String> = names
            .iter()
            .filter(|n| {
                let as_png = n.replace(".svg", ".png");
                files::OPTIONAL_FILES.contains(&n.as_str())
                    || files::OPTIONAL_FILES.contains(&as_png.as_str())
            })
            .collect();
        let ext = if names.iter().any(|n| n.ends_with(".svg")) {
            "svg"
        } else {
            "png"
        };
        outln!(
            "  {}, {}, {}, {}, {} × fields_*.vti (open {} in ParaView), {} × grains_*.vtp, {} × speed_*.{ext}, {} × dissipation_*.{ext}{}",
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
        outln!("{}", summary.summary.report());
    }
    Ok(())
}

pub(super) fn cmd_check(a: CheckArgs) -> anyhow::Result<()> {
    let r = load(a.scenario.as_deref(), None)?;
    let what = a
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or("(built-in default)".into());
    let reasons = r.infeasibilities(crate::threads::effective_threads(0));
    if reasons.is_empty() {
        outln!("{what}: \"{}\" is valid", r.scenario.name);
    } else {
        outln!(
            "{what}: \"{}\" is valid, but cannot run on this machine{}:",
            r.scenario.name,
            if a.force { " (--force)" } else { "" }
        );
        for reason in &reasons {
            outln!("  {reason}");
        }
    }
    out!("{}", r.check_report());
    if !a.force && !reasons.is_empty() {
        return Err(crate::scenario::feasibility::NotFeasible(reasons).into());
    }
    Ok(())
}

pub(super) fn cmd_pack(a: PackArgs) -> anyhow::Result<()> {
    if a.out.exists() && !a.overwrite {
        anyhow::bail!(
            "{} exists: pass --overwrite to replace it, or choose another file with --out",
            a.out.display()
        );
    }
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
    crate::signals::install();
    let (packing, st) = pool.install(|| crate::dem::packing::generate(&spec))?;
    packing.save_csv(&a.out)?;
    outln!(
        "{} grains in {:.3e} × {:.3e} m: solid fraction {:.4}, coordination {:.3} ({:.3} without {} rattlers), overlap mean {:.2e} max {:.2e} d_mean, mean diameter {:.4e} m; {:.1} s → {}",
        st.grains, a.width, a.height, st.solid_fraction, st.coordination, st.coordination_without_rattlers, st.rattlers, st.mean_overlap, st.max_overlap, st.mean_diameter_m, st.seconds, a.out.display()
    );
    Ok(())
}
