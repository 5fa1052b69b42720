//! `erosim yade …`: the paper's engine side by side (coupling::yade_lbm).

use anyhow::bail;

use super::YadeHeldArgs;
use crate::analysis::engine_comparison::compare_forces;
use crate::coupling::yade_lbm::held_ramp;
use crate::io::yade::{read_held_forces, read_velocity_field, write_held_forces, YadeExport};
use crate::lbm::shell::ShellRules;

/// The engine's rules less those named (`--without`), and whether the two-step mean stays.
pub(super) fn rules_without(names: &[String]) -> anyhow::Result<(ShellRules, bool)> {
    let mut rules = ShellRules::ENGINE;
    let mut mean = true;
    for n in names {
        match n.as_str() {
            "shell_density" => rules.shell_density = false,
            "crowded_switch_off" => rules.crowded_switch_off = false,
            "absolute_pressure" => rules.absolute_pressure = false,
            "two_step_mean" => mean = false,
            other => bail!(
                "--without `{other}`: not a rule; allowed: shell_density, crowded_switch_off, absolute_pressure, two_step_mean"
            ),
        }
    }
    Ok((rules, mean))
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

pub(super) fn cmd_held(a: YadeHeldArgs) -> anyhow::Result<()> {
    let e = YadeExport::read(&a.dir)?;
    let (rules, mean) = rules_without(&a.without)?;
    let out = a.out.unwrap_or_else(|| a.dir.join("erosim_engine"));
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
    let run = held_ramp(&e, rules, mean, flow_step)?;
    let path = out.join("held_forces.csv");
    write_held_forces(&path, &run.forces)?;
    outln!(
        "engine-compatible held ramp: {} LB steps in {:.2} s ({:.3} ms per LB step); {}",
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
