//! The engine-compatible coupling against the paper's engine itself (YADE's
//! `HydrodynamicsLawLBM`, Lominé et al. 2013) on the same assembly.
//!
//! `tests/data/yade/tiny_rf*` are exports of `../shared/yade/hole_erosion.py` (YADE 2023.02a,
//! Debian) with `L=0.003 H=0.003 DH=0.001 DP=0.05 RADFACTOR=… LBSTEPS=0 SAVE=velXY
//! ITERSAVE=1088`: 19 discs on 157 × 111 nodes, ΔP ramped over 1088 LB steps with the discs
//! held, the engine's per-disc forces after it (`held_forces.csv`) and its x-velocity field
//! at LB step 1088. The engine computes in double precision, as erosim's engine lattice
//! does, with the same operations: the forces agree to rounding (1e-12 measured), the flow
//! rate to the 6 digits the engine prints its velocities with.
//!
//! `held_comparison_with_yade_itself` runs the harness when `yade` is on the PATH
//! (`scripts/compare_yade.sh` installs it) and is skipped, saying so, when it is not.

mod common;

use std::path::Path;

use erosim::analysis::engine_comparison::compare_forces;
use erosim::io::yade::{read_held_forces, read_velocity_field, YadeExport};
use erosim::lbm::shell::ShellRules;
use erosim::simulation::harness::held_ramp;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/yade")
        .join(name)
}

/// `erosim import yade` of the RadFactor 0.6 export into `dir/case.toml`.
fn import_tiny(dir: &Path) -> std::path::PathBuf {
    import_export(dir, "tiny_rf0.6")
}

/// `erosim import yade` of export `name` into `dir/case.toml`.
fn import_export(dir: &Path, name: &str) -> std::path::PathBuf {
    let file = dir.join("case.toml");
    common::erosim()
        .args(["import", "yade"])
        .arg(data(name))
        .arg("--out")
        .arg(&file)
        .assert()
        .success();
    file
}

/// Held ramp of an export with the engine's rules; per-disc forces and flow rate against
/// the engine's.
fn check_against_engine(dir: &Path) {
    let e = YadeExport::read(dir).unwrap();
    let vx = read_velocity_field(&dir.join("lbm-nodes/Vx_0000005440")).unwrap();
    let run = held_ramp(&e, ShellRules::ENGINE, true, 1088).unwrap();
    assert_eq!(run.lb_steps, 1089);
    let yade = read_held_forces(&dir.join("held_forces.csv")).unwrap();
    let c = compare_forces(&run.forces, &yade);
    assert_eq!(c.discs, e.discs.len());
    assert!(c.median_relative_force_difference < 1e-9, "{c:?}");
    assert!(c.p90_relative_force_difference < 1e-9, "{c:?}");
    assert!(c.total_fx_relative_difference.abs() < 1e-9, "{c:?}");
    assert!(c.median_relative_torque_difference < 1e-9, "{c:?}");
    // The flow rate behind the assembly (the harness's removal line).
    let i = (e.removal_x / e.dx).round() as usize;
    let q_yade: f64 = vx.iter().map(|row| row[i]).sum::<f64>() * e.dx;
    let q = run.flow_rate[i];
    assert!(((q - q_yade) / q_yade).abs() < 1e-5, "{q} vs {q_yade}");
}

#[test]
fn held_forces_equal_the_engines_at_radfactor_1() {
    check_against_engine(&data("tiny_rf1.0"));
}

#[test]
fn held_forces_equal_the_engines_at_radfactor_0_6() {
    check_against_engine(&data("tiny_rf0.6"));
}

#[test]
fn the_absolute_pressure_is_what_makes_touching_discs_feel_thousands_of_times_the_flow() {
    // At RadFactor 1 the discs' shells touch; the engine's forces are ~2000× those at 0.6
    // (median 7.4e-3 against 3.4e-6 N/m). Counted from f − w, they fall back to the flow's.
    let e = YadeExport::read(&data("tiny_rf1.0")).unwrap();
    let rules = ShellRules {
        absolute_pressure: false,
        ..ShellRules::ENGINE
    };
    let engine = held_ramp(&e, ShellRules::ENGINE, true, 0).unwrap();
    let excess = held_ramp(&e, rules, true, 0).unwrap();
    let yade = read_held_forces(&data("tiny_rf1.0/held_forces.csv")).unwrap();
    let (c_engine, c_excess) = (
        compare_forces(&engine.forces, &yade),
        compare_forces(&excess.forces, &yade),
    );
    assert!(c_engine.median_force[0] > 1e-3, "{c_engine:?}");
    assert!(
        c_excess.median_force[0] < 1e-2 * c_engine.median_force[0],
        "{c_excess:?}"
    );
    // The flow does not change: the rule acts on the forces only.
    assert_eq!(engine.lb_steps, excess.lb_steps);
}

#[test]
fn the_held_command_writes_the_harness_format_and_the_comparison() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("engine");
    let assert = common::erosim()
        .args(["yade", "held"])
        .arg(data("tiny_rf0.6"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&assert.get_output().stdout).to_string();
    assert!(text.contains("against the engine (19 discs)"), "{text}");
    assert!(text.contains("flow rate at LB step 1088"), "{text}");
    let forces = read_held_forces(&out.join("held_forces.csv")).unwrap();
    assert_eq!(forces.len(), 19);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("comparison.json")).unwrap())
            .unwrap();
    assert!(
        report["forces"]["median_relative_force_difference"]
            .as_f64()
            .unwrap()
            < 1e-9
    );
    // A rule that does not exist is refused, naming the allowed ones.
    common::erosim()
        .args(["yade", "held"])
        .arg(data("tiny_rf0.6"))
        .args(["--out"])
        .arg(&out)
        .args(["--without", "refill"])
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "--without `refill`: not a rule; allowed: shell_density",
        ));
}

#[test]
fn held_comparison_with_yade_itself() {
    let Ok(yade) = which_yade() else {
        eprintln!("skipped: `yade` is not on the PATH (scripts/compare_yade.sh installs it)");
        return;
    };
    let harness = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/yade/hole_erosion.py");
    if !harness.exists() {
        eprintln!("skipped: {} is not there", harness.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rf0.8");
    let status = std::process::Command::new(yade)
        .args(["-j1", "-n", "-x"])
        .arg(&harness)
        .arg(&out)
        .args([
            "L=0.003",
            "H=0.003",
            "DH=0.001",
            "DP=0.05",
            "RADFACTOR=0.8",
            "LBSTEPS=0",
            "SAVE=velXY",
            "ITERSAVE=1088",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    check_against_engine(&out);
}

fn which_yade() -> Result<std::path::PathBuf, ()> {
    let path = std::env::var_os("PATH").ok_or(())?;
    std::env::split_paths(&path)
        .map(|p| p.join("yade"))
        .find(|p| p.is_file())
        .ok_or(())
}

#[test]
fn import_writes_a_scenario_of_the_same_case_and_erosims_model_runs_it() {
    // `erosim import yade`: the engine's lattice, the discs and exactly the bonds.
    let dir = tempfile::tempdir().unwrap();
    let file = import_tiny(dir.path());
    let check = common::erosim().arg("check").arg(&file).assert().success();
    let text = String::from_utf8_lossy(&check.get_output().stdout).to_string();
    let e = YadeExport::read(&data("tiny_rf0.6")).unwrap();
    let (jb, jt) = e.wall_rows();
    assert!(
        text.contains(&format!("{} × {} nodes", e.nx, jt - jb - 1)),
        "{text}"
    );
    assert!(
        text.contains(&format!("{} per fluid step", e.ratio)),
        "{text}"
    );
    let sc = erosim::scenario::Scenario::from_file(&file).unwrap();
    let resolved = erosim::scenario::resolve(&sc, dir.path(), Some(1)).unwrap();
    let sim = erosim::simulation::Simulation::<f64>::new(resolved).unwrap();
    let dem = sim.grains.as_ref().unwrap();
    assert_eq!(dem.grains.len(), e.discs.len());
    assert_eq!(dem.contact_counts().bonded, e.bonds.len());
    assert_eq!(sim.initial_bonds, e.bonds.len());
    // Held, erosim's own model feels the engine's forces at RadFactor 0.6 (no touching
    // shells there): measured 6e-4 median on the small case.
    let out = dir.path().join("model");
    let assert = common::erosim()
        .args(["yade", "held"])
        .arg(data("tiny_rf0.6"))
        .args(["--model", "erosim", "--out"])
        .arg(&out)
        .assert()
        .success();
    let _ = assert;
    let erosim_model = read_held_forces(&out.join("held_forces.csv")).unwrap();
    let yade = read_held_forces(&data("tiny_rf0.6/held_forces.csv")).unwrap();
    let c = compare_forces(&erosim_model, &yade);
    assert!(c.median_relative_force_difference < 1e-2, "{c:?}");
    assert!(c.total_fx_relative_difference.abs() < 5e-3, "{c:?}");
}

/// The harness's `DAMP`, `MOMENT`, `ALPHAKR` and `ETAROLL` come over into erosim's keys
/// (`local_damping`, `bond_rolling_ratio`, `bond_rolling_eta`), both in the imported
/// scenario and in the DEM that `yade held` / `yade free` build; an export without them
/// (older harness) or with YADE's defaults gives none.
#[test]
fn import_carries_the_harness_damping_and_bond_moment() {
    let dir = tempfile::tempdir().unwrap();
    let export = dir.path().join("export");
    std::fs::create_dir(&export).unwrap();
    for f in ["setup.json", "LBM.log", "assembly.csv", "bonds.csv"] {
        std::fs::copy(data("tiny_rf0.6").join(f), export.join(f)).unwrap();
    }
    let setup = std::fs::read_to_string(export.join("setup.json")).unwrap();
    let setup = setup.replace(
        "\"DAMP\": 0.0,",
        "\"DAMP\": 0.2, \"MOMENT\": 1, \"ALPHAKR\": 1.5, \"ETAROLL\": 0.1,",
    );
    std::fs::write(export.join("setup.json"), setup).unwrap();
    let file = dir.path().join("case.toml");
    common::erosim()
        .args(["import", "yade"])
        .arg(&export)
        .arg("--out")
        .arg(&file)
        .assert()
        .success();
    let sc = erosim::scenario::Scenario::from_file(&file).unwrap();
    let g = sc.grains.as_ref().unwrap();
    assert_eq!(g.local_damping, 0.2);
    assert_eq!(g.contact.bond_rolling_ratio, 1.5);
    assert_eq!(g.contact.bond_rolling_eta, Some(0.1));
    let dem =
        erosim::simulation::harness::dem_of_export(&YadeExport::read(&export).unwrap()).unwrap();
    assert_eq!(dem.local_damping, 0.2);
    assert_eq!(dem.law.bond_rolling_ratio, 1.5);
    assert_eq!(dem.law.bond_rolling_eta, Some(0.1));
    // The committed export (DAMP 0, no MOMENT key): none of them.
    let plain =
        erosim::simulation::harness::dem_of_export(&YadeExport::read(&data("tiny_rf0.6")).unwrap())
            .unwrap();
    assert_eq!(plain.local_damping, 0.0);
    assert_eq!(plain.law.bond_rolling_ratio, 0.0);
    assert_eq!(plain.law.bond_rolling_eta, None);
}

#[test]
fn a_bond_list_naming_an_unknown_grain_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = import_tiny(dir.path());
    std::fs::write(
        dir.path().join("case.bonds.csv"),
        "id1,id2,cohesion_n\n0,999,1e-4\n",
    )
    .unwrap();
    common::erosim()
        .arg("check")
        .arg(&file)
        .assert()
        .failure()
        .stderr(predicates::str::contains("grains.bonds_csv"))
        .stderr(predicates::str::contains("`id2` = `999` is not an id"));
}

/// The imported case under `grains.coupling_model = "yade_lbm"` (overrides on top of
/// `erosim import yade`'s scenario), resolved.
fn engine_scenario(
    dir: &Path,
    export: &str,
    more: &[(&str, toml::Value)],
) -> erosim::scenario::Resolved {
    let file = import_export(dir, export);
    let mut overrides = vec![(
        "grains.coupling_model".to_string(),
        toml::Value::String("yade_lbm".into()),
    )];
    overrides.extend(more.iter().map(|(k, v)| (k.to_string(), v.clone())));
    erosim::scenario::overrides::load_with_overrides(Some(&file), &overrides, Some(1)).unwrap()
}

#[test]
fn the_engine_model_as_a_scenario_key_runs_the_engines_lattice() {
    same_forces_as_the_exports_lattice("tiny_rf0.6", &[], ShellRules::ENGINE);
    // At RadFactor 1 the shells touch, and the absolute pressure on the hidden links is
    // most of the force (the_absolute_pressure_is_what_makes_…).
    same_forces_as_the_exports_lattice("tiny_rf1.0", &[], ShellRules::ENGINE);
}

#[test]
fn a_rule_switched_off_in_the_scenario_is_off_in_the_engine() {
    // `grains.engine_rules_off = ["absolute_pressure"]`: the links count f − w.
    let rules = ShellRules {
        absolute_pressure: false,
        ..ShellRules::ENGINE
    };
    same_forces_as_the_exports_lattice("tiny_rf1.0", &["absolute_pressure"], rules);
}

fn same_forces_as_the_exports_lattice(export: &str, off: &[&str], rules: ShellRules) {
    // `erosim run` with `grains.coupling_model = "yade_lbm"` on the imported case, discs
    // held during the ramp, against the engine's lattice of the export itself stepped by
    // hand with the same ΔP schedule (erosim's ramp, ΔP·(n + 1)/ramp at LB step n): the
    // scenario's lattice is the export's less its wall rows beyond the first, shifted by
    // whole rows, so the forces agree to rounding.
    use erosim::coupling::yade_lbm::{DiscState, EngineCoupling};
    let dir = tempfile::tempdir().unwrap();
    let off = toml::Value::Array(
        off.iter()
            .map(|r| toml::Value::String(r.to_string()))
            .collect(),
    );
    let resolved = engine_scenario(dir.path(), export, &[("grains.engine_rules_off", off)]);
    let ramp = resolved.derived.ramp_steps;
    let mut sim = erosim::simulation::Simulation::<f64>::new(resolved).unwrap();
    assert!(sim.fluid_model.coupling().is_none() && sim.fluid_model.engine().is_some());
    let steps = 300;
    assert!(steps < ramp, "the discs stay held: {ramp}");
    sim.advance(steps).unwrap();
    assert_eq!(sim.steps(), steps);

    let e = YadeExport::read(&data(export)).unwrap();
    let mut cpl = EngineCoupling::from_export(&e, rules).unwrap();
    let discs = DiscState::of_export(&e);
    let dp = e.param("DP").unwrap();
    for n in 0..steps {
        cpl.lb_step(&discs, dp * ((n + 1) as f64 / ramp as f64).min(1.0));
    }
    let engine = &sim.fluid_model.engine().unwrap().coupling;
    let scale = cpl
        .force
        .iter()
        .map(|f| f[0].hypot(f[1]))
        .fold(0.0, f64::max);
    assert!(
        scale > 1e-7,
        "the flow has reached the discs: {scale:e} N/m"
    );
    // Rounding: 1e-12 of the largest force, and one rounding of an O(1) population per
    // link (≲ 100 links a disc) in SI (2ρc²h per lattice unit of momentum).
    let per_population =
        erosim::lbm::shell::SI_FORCE_FACTOR * cpl.rho_f * cpl.c() * cpl.c() * cpl.dx;
    let tol = 1e-12 * scale + 100.0 * f64::EPSILON * per_population;
    for (k, (a, b)) in engine.force.iter().zip(&cpl.force).enumerate() {
        let d = (a[0] - b[0]).hypot(a[1] - b[1]);
        assert!(d < tol, "{export} disc {k}: {a:?} against {b:?}");
        // A torque is a force times at most a radius.
        let (ta, tb) = (engine.torque[k], cpl.torque[k]);
        let r_max = e.discs.iter().map(|d| d.radius).fold(0.0, f64::max);
        assert!(
            (ta - tb).abs() < tol * r_max,
            "disc {k}: {ta:e} against {tb:e}"
        );
    }
    // The grains were held: the DEM has not moved them.
    let g = &sim.grains.as_ref().unwrap().grains;
    assert!(g.vel.iter().all(|v| *v == [0.0; 2]));
}

#[test]
fn an_engine_model_run_resumes_bit_identically_and_refuses_what_the_engine_lacks() {
    // The imported case with `coupling_model = "yade_lbm"`: 100 LB steps of ramp (discs
    // held), then free; stopped at step 250 and resumed, the time series is the
    // uninterrupted run's byte for byte (the engine's map is rebuilt from the discs).
    let dir = tempfile::tempdir().unwrap();
    let file = import_tiny(dir.path());
    let text = std::fs::read_to_string(&file).unwrap();
    let r = erosim::scenario::overrides::load_with_overrides(Some(&file), &[], Some(1)).unwrap();
    let dt = r.units.dt;
    let text = text
        .replace(
            "hydrodynamic_force = \"two_step_mean\"",
            "coupling_model = \"yade_lbm\"",
        )
        .replace(
            &format!("ramp_s = {:e}", r.scenario.boundaries.ramp_s),
            &format!("ramp_s = {:e}", 100.5 * dt),
        )
        .replace(
            &format!("duration_s = {:e}", r.scenario.run.duration_s.unwrap()),
            &format!("duration_s = {:e}", 500.5 * dt),
        );
    assert!(text.contains("coupling_model = \"yade_lbm\""));
    let engine_file = dir.path().join("engine.toml");
    std::fs::write(&engine_file, &text).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    common::run_quiet(&engine_file, &a, &[]).success();
    common::run_quiet(&engine_file, &b, &["--stop-at-step", "250"]).success();
    common::erosim()
        .arg("resume")
        .arg(&b)
        .arg("-q")
        .assert()
        .success();
    let series = |d: &Path| std::fs::read_to_string(d.join("time_series.csv")).unwrap();
    assert_eq!(series(&a), series(&b), "stop + resume");
    // A row per step and step 0; the grains move in the free phase (kinetic energy), not
    // in the ramp.
    let steps = erosim::scenario::overrides::load_with_overrides(Some(&engine_file), &[], None)
        .unwrap()
        .derived
        .steps;
    let rows = series(&a);
    assert_eq!(rows.lines().count() as u64, 2 + steps);
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|c| *c == "grain_kinetic_energy_j_m")
        .unwrap();
    let kinetic = |row: usize| -> f64 {
        rows.lines()
            .nth(1 + row)
            .unwrap()
            .split(',')
            .nth(col)
            .unwrap()
            .parse()
            .unwrap()
    };
    assert_eq!(kinetic(50), 0.0);
    assert!(kinetic(400) > 0.0);

    // The rules of the engine are the engine's: named off without it, refused.
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        text.replace(
            "coupling_model = \"yade_lbm\"",
            "engine_rules_off = [\"shell_density\"]",
        ),
    )
    .unwrap();
    common::erosim()
        .arg("check")
        .arg(&bad)
        .assert()
        .failure()
        .stderr(predicates::str::contains("grains.engine_rules_off"));
    // What the engine has no counterpart for is refused, naming the key.
    for (from, to, key) in [
        (
            "collision = \"bgk\"",
            "collision = \"trt\"",
            "numerics.collision",
        ),
        (
            "precision = \"f64\"",
            "precision = \"f32\"",
            "numerics.precision",
        ),
        (
            "right = { type = \"pressure\", pressure_pa = 0.0 }",
            "right = { type = \"pressure\", pressure_pa = 0.01 }",
            "boundaries.right",
        ),
        (
            "bottom = { type = \"wall\" }",
            "bottom = { type = \"wall\", velocity_m_s = [0.001, 0] }",
            "boundaries.bottom",
        ),
        (
            "hold_during_ramp = true",
            "hold_during_ramp = true\nfluid_velocity_filter = 0.5",
            "grains.fluid_velocity_filter",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        common::erosim()
            .arg("check")
            .arg(&bad)
            .assert()
            .failure()
            .stderr(predicates::str::contains(key))
            .stderr(predicates::str::contains("yade_lbm"));
    }
}
