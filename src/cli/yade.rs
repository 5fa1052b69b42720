//! `erosim yade …`: the paper's engine side by side (coupling::yade_lbm).

use anyhow::bail;

use super::{YadeFreeArgs, YadeHeldArgs};
use crate::analysis::engine_comparison::compare_forces;
use crate::io::yade::{read_held_forces, read_velocity_field, write_held_forces, YadeExport};
use crate::lbm::shell::{EngineRule, ShellRules};
use crate::simulation::harness::{free_run, held_ramp, FreeSample};

/// The engine's rules less those named (`--without`), and whether the two-step mean stays.
pub(super) fn rules_without(names: &[String]) -> anyhow::Result<(ShellRules, bool)> {
    let off = names
        .iter()
        .map(|n| {
            EngineRule::from_name(n).ok_or_else(|| {
                anyhow::anyhow!(
                    "--without `{n}`: not a rule; allowed: {}",
                    EngineRule::NAMES
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(EngineRule::engine_without(&off))
}

/// The step of the engine's last saved velocity field in DIR/lbm-nodes (`Vx_<DEM iter>`),
/// as an LB step count, with its path.
fn saved_velocity(e: &YadeExport) -> Option<(u64, std::path::PathBuf)> {
    let dir = e.dir.join("lbm-nodes");
    let mut best: Option<(u64, std::path::PathBuf)> = None;
    for entry in std::fs::read_dir(&dir).ok()?.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        let Some(iter) = name.strip_prefix("Vx_").and_then(|s| s.parse::<u64>().ok()) else {
            continue;
        };
        if iter > 0 && best.as_ref().is_none_or(|b| iter > b.0) {
            best = Some((iter, entry.path()));
        }
    }
    // The engine saves after its LB step at DEM iteration `iter`.
    best.map(|(iter, p)| {
        (
            crate::coupling::yade_lbm::lb_steps_before(iter + 1, e.ratio),
            p,
        )
    })
}

/// erosim's own model on the imported case: the held ramp (its RAMP + 1 LB steps), then
/// each grain's hydrodynamic force and torque as the DEM receives them, and the flow rate
/// through column i at LB step `flow_step` (erosim's lattice is the engine's).
fn held_with_erosim_model(
    e: &YadeExport,
    out: &std::path::Path,
    flow_step: u64,
) -> anyhow::Result<crate::simulation::harness::HeldRamp> {
    let scenario = out.join("imported.toml");
    e.write_erosim_scenario(&scenario)?;
    let resolved = super::load(Some(&scenario), Some(1))?;
    let mut sim = crate::simulation::Simulation::<f64>::new(resolved)?;
    let ramp = e.ramp_lb_steps()?;
    let t0 = std::time::Instant::now();
    let mut flow_rate = Vec::new();
    for n in 1..=ramp + 1 {
        sim.advance(1)?;
        if n == flow_step {
            // erosim's column i is the engine's column i (x = i h from the inlet node).
            let u = sim.resolved.units;
            flow_rate = (0..e.nx)
                .map(|i| u.flow_rate_to_si(sim.fluid.column_flux(i).flow_rate))
                .collect();
        }
    }
    let dem = sim.grains.as_ref().expect("the import has grains");
    let g = &dem.grains;
    let forces = (0..g.len())
        .map(|k| crate::io::yade::HeldForce {
            id: g.id[k],
            force: g.ext_force[k],
            torque: g.ext_torque[k],
        })
        .collect();
    Ok(crate::simulation::harness::HeldRamp {
        forces,
        lb_steps: sim.steps(),
        flow_rate,
        flow_step,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

pub(super) fn cmd_held(a: YadeHeldArgs) -> anyhow::Result<()> {
    let e = YadeExport::read(&a.dir)?;
    let (rules, mean) = rules_without(&a.without)?;
    let erosim_model = match a.model.as_str() {
        "engine" => false,
        "erosim" => true,
        other => bail!("--model `{other}`: allowed: engine, erosim"),
    };
    let default_out = if erosim_model {
        "erosim_model"
    } else {
        "erosim_engine"
    };
    let out = a.out.unwrap_or_else(|| a.dir.join(default_out));
    std::fs::create_dir_all(&out)?;
    let saved = saved_velocity(&e);
    let flow_step = saved.as_ref().map_or(0, |s| s.0);
    outln!(
        "export {}: {} discs, lattice {} × {}, h = {:.4e} m, Δt_LB = {:.4e} s, RadFactor {}, ramp {} LB steps",
        e.dir.display(),
        e.discs.len(),
        e.nx,
        e.ny,
        e.dx,
        e.dt_lb,
        e.rad_factor()?,
        e.ramp_lb_steps()?
    );
    let run = if erosim_model {
        held_with_erosim_model(&e, &out, flow_step)?
    } else {
        held_ramp(&e, rules, mean, flow_step)?
    };
    let path = out.join("held_forces.csv");
    write_held_forces(&path, &run.forces)?;
    outln!(
        "{} held ramp: {} LB steps in {:.2} s ({:.3} ms per LB step); {}",
        if erosim_model {
            "erosim's model:"
        } else {
            "engine-compatible"
        },
        run.lb_steps,
        run.wall_s,
        1e3 * run.wall_s / run.lb_steps as f64,
        path.display()
    );
    let mut report = serde_json::json!({
        "lb_steps": run.lb_steps,
        "wall_s": run.wall_s,
        "without": a.without,
    });
    let reference = e.dir.join("held_forces.csv");
    if reference.exists() {
        let yade = read_held_forces(&reference)?;
        let c = compare_forces(&run.forces, &yade);
        outln!(
            "against the engine ({} discs): median |ΔF|/|F| {:.3e} (90 % {:.3e}), ΣF_x {:.6e} vs {:.6e} N/m ({:+.3e}), median |ΔT|/|T| {:.3e}; median |F| {:.4e} vs {:.4e} N/m",
            c.discs,
            c.median_relative_force_difference,
            c.p90_relative_force_difference,
            c.total_fx[0],
            c.total_fx[1],
            c.total_fx_relative_difference,
            c.median_relative_torque_difference,
            c.median_force[0],
            c.median_force[1]
        );
        report["forces"] = serde_json::to_value(c)?;
    }
    if let Some((step, p)) = saved {
        let vx = read_velocity_field(&p)?;
        // Flow rate through the middle of the particle-free buffer behind the assembly (the
        // harness's removal line).
        let i = ((e.removal_x / e.dx).round() as usize).min(e.nx - 1);
        let q_yade: f64 = vx
            .iter()
            .map(|row| row.get(i).copied().unwrap_or(0.0))
            .sum::<f64>()
            * e.dx;
        let q = run.flow_rate.get(i).copied().unwrap_or(f64::NAN);
        outln!(
            "flow rate at LB step {step}, column {i} (x = {:.4e} m): {q:.6e} vs {q_yade:.6e} m²/s ({:+.3e})",
            i as f64 * e.dx,
            (q - q_yade) / q_yade
        );
        report["flow_rate"] = serde_json::json!({
            "lb_step": step, "column": i, "erosim_m2_s": q, "yade_m2_s": q_yade,
            "relative_difference": (q - q_yade) / q_yade,
        });
    }
    crate::io::atomic::write_atomic(&out.join("comparison.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &report)?;
        Ok(())
    })?;
    Ok(())
}

/// The engine's own samples (`eroded_mass.csv`): (LB step, intact bonds, M_e/M_0).
fn engine_samples(path: &std::path::Path) -> anyhow::Result<Vec<(u64, usize, f64)>> {
    let t = crate::io::table::Table::read(path, &["lb_step", "intact_bonds", "Me_over_M0"])?;
    (0..t.rows.len())
        .map(|k| {
            Ok((
                t.required(k, "lb_step", |v| v >= 0.0, "must be ≥ 0")? as u64,
                t.required(k, "intact_bonds", |v| v >= 0.0, "must be ≥ 0")? as usize,
                t.required(k, "Me_over_M0", |_| true, "")?,
            ))
        })
        .collect()
}

pub(super) fn cmd_free(a: YadeFreeArgs) -> anyhow::Result<()> {
    let e = YadeExport::read(&a.dir)?;
    let (rules, mean) = rules_without(&a.without)?;
    let out = a.out.unwrap_or_else(|| a.dir.join("erosim_engine"));
    std::fs::create_dir_all(&out)?;
    let t0 = std::time::Instant::now();
    let quiet = a.quiet;
    let samples = free_run(&e, rules, mean, a.lb_steps, |s: &FreeSample| {
        if !quiet {
            errln!(
                "  LB {:7}  t_rel = {:.4} s  bonds {:5}  eroded {:4}  M_e/M_0 = {:.4}  v_max {:.3e} m/s  Ma {:.3}  Q/ν {:.3}  ({:.0} s)",
                s.lb_step,
                s.time_since_release_s,
                s.intact_bonds,
                s.n_eroded,
                s.me_over_m0,
                s.max_speed_m_s,
                s.max_mach,
                s.reynolds_q,
                t0.elapsed().as_secs_f64()
            );
        }
    })?;
    let wall = t0.elapsed().as_secs_f64();
    let path = out.join("free.csv");
    crate::io::atomic::write_atomic(&path, |w| {
        let mut wr = csv::Writer::from_writer(w);
        for s in &samples {
            wr.serialize(s)?;
        }
        wr.flush()?;
        Ok(())
    })?;
    let last = samples.last().expect("at least the first sample");
    outln!(
        "engine-compatible run: {} LB steps in {wall:.1} s ({:.3} ms per LB step with the DEM); {}",
        last.lb_step,
        1e3 * wall / last.lb_step.max(1) as f64,
        path.display()
    );
    let reference = e.dir.join("eroded_mass.csv");
    if reference.exists() {
        let yade = engine_samples(&reference)?;
        outln!("LB step   intact bonds (erosim, YADE)   M_e/M_0 (erosim, YADE)");
        for s in &samples {
            if let Some(y) = yade.iter().find(|y| y.0 == s.lb_step) {
                outln!(
                    "{:7}   {:6} {:6}   {:.4} {:.4}",
                    s.lb_step,
                    s.intact_bonds,
                    y.1,
                    s.me_over_m0,
                    y.2
                );
            }
        }
    }
    Ok(())
}

pub(super) fn cmd_import(
    dir: &std::path::Path,
    out: Option<std::path::PathBuf>,
) -> anyhow::Result<()> {
    let e = YadeExport::read(dir)?;
    let path = out.unwrap_or_else(|| dir.join("erosim.toml"));
    e.write_erosim_scenario(&path)?;
    outln!(
        "{}: {} discs, {} bonds, lattice {} × {} (h = {:.4e} m); run it with `erosim run {}`",
        path.display(),
        e.discs.len(),
        e.bonds.len(),
        e.nx,
        e.wall_rows().1 - e.wall_rows().0 - 1,
        e.dx,
        path.display()
    );
    Ok(())
}
