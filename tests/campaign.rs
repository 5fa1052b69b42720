//! Campaigns end to end (issue 7): folders, table, fits and plots from a small campaign; an
//! interrupted and resumed campaign gives the same table; the Slurm script and collect.

use std::path::Path;

mod common;
use common::erosim;

/// Two short runs of the default scenario: no cohesion and a very high one, ΔP = 0.1 Pa.
fn write_campaign(dir: &Path, name: &str) -> std::path::PathBuf {
    let text = format!(
        r#"name = "{name}"
base = "default"
out = "{out}"
threads_per_run = 1
runs_at_once = 2
set = {{ "run.duration_s" = 1.0, "output.vtk.enabled" = false, "output.png.enabled" = false }}
[[vary]]
keys = ["grains.contact.cohesion_n_over_d_n_m", "grains.contact.cohesion_s_over_d_n_m"]
values = [0.0, 12.7]
"#,
        out = dir.join(name).display()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn small_campaign_runs_resumes_and_collects() {
    let dir = tempfile::tempdir().unwrap();
    // The built-in default's relative paths resolve from the repository root.
    let root = env!("CARGO_MANIFEST_DIR");
    let straight = write_campaign(dir.path(), "straight");
    erosim()
        .current_dir(root)
        .args(["campaign", "-q"])
        .arg(&straight)
        .assert()
        .success();
    let out = dir.path().join("straight");
    for f in [
        "campaign.csv",
        "runs.csv",
        "runs.md",
        "laws.json",
        "laws.md",
        "erosion_law_shear.png",
        "erosion_law_cohesion.png",
        "erosion_law_power.png",
        "run_000/summary.json",
        "run_001/summary.json",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 3, "header + 2 runs:\n{table}");
    assert!(
        lines[1].starts_with("run_000,finished,0.000000e0,1.000000e-1,"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("run_001,finished,1.270000e1,1.000000e-1,false"),
        "high cohesion does not erode: {}",
        lines[2]
    );
    let laws: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("laws.json")).unwrap()).unwrap();
    assert_eq!(laws["per_cohesion"].as_array().unwrap().len(), 2);

    // Interrupted at step 1500 (every run stops with a checkpoint), then run again: the
    // runs resume and the table is the same, byte for byte.
    let split = write_campaign(dir.path(), "split");
    erosim()
        .current_dir(root)
        .args(["campaign", "-q", "--stop-at-step", "1500"])
        .arg(&split)
        .assert()
        .success()
        .stderr(predicates::str::contains("2 stopped"));
    assert!(dir.path().join("split/run_000/checkpoint.bin").exists());
    assert!(!dir.path().join("split/runs.csv").exists());
    erosim()
        .current_dir(root)
        .args(["campaign", "-q"])
        .arg(&split)
        .assert()
        .success();
    let again = std::fs::read_to_string(dir.path().join("split/runs.csv")).unwrap();
    assert_eq!(again, table);
    // A third time: everything is finished, nothing runs.
    erosim()
        .current_dir(root)
        .args(["campaign", "-q"])
        .arg(&split)
        .assert()
        .success()
        .stderr(predicates::str::contains("2 already done"));

    // Slurm: a job-array script over the two runs, their scenario files, and collect.
    erosim()
        .current_dir(root)
        .args(["campaign", "--emit", "slurm"])
        .arg(&straight)
        .assert()
        .success();
    let script = std::fs::read_to_string(out.join("campaign.slurm")).unwrap();
    assert!(script.contains("#SBATCH --array=0-1"), "{script}");
    assert!(script.contains("erosim resume"));
    let sc = std::fs::read_to_string(out.join("scenarios/run_001.toml")).unwrap();
    assert!(sc.contains("12.7"));
    erosim()
        .current_dir(root)
        .args(["campaign", "collect"])
        .arg(&straight)
        .assert()
        .success()
        .stdout(predicates::str::contains("runs.csv"));
}

#[test]
fn campaign_errors_name_the_run_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "name = \"bad\"\nbase = \"default\"\n[[vary]]\nkeys = [\"numerics.tau\"]\nvalues = [0.8, 0.4]\n",
    )
    .unwrap();
    erosim()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("campaign")
        .arg(&path)
        .assert()
        .failure()
        .stderr(predicates::str::contains("campaign run 1"))
        .stderr(predicates::str::contains("numerics.tau"));
}

/// The shipped campaigns load and every combination resolves: the paper's 7 cohesions × 10
/// pressure drops, and the small one.
#[test]
fn shipped_campaigns_resolve() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paper =
        erosim::campaign::Campaign::load(&root.join("scenarios/campaign_paper.toml")).unwrap();
    assert_eq!(paper.runs.len(), 70);
    let small =
        erosim::campaign::Campaign::load(&root.join("scenarios/campaign_small.toml")).unwrap();
    assert_eq!(small.runs.len(), 6);
    let c = &small.runs[5].resolved.scenario;
    assert_eq!(
        c.grains.as_ref().unwrap().contact.cohesion_s_over_d_n_m,
        0.506
    );
    assert_eq!(c.boundaries.pressure_drop_pa(), Some(0.1));
}

/// The reproduction protocol's campaigns (scenarios/reproduce/, docs/reproduction.md) load,
/// reduced and paper-scale, with the runs the protocol promises: Fig 8 3 cohesions × 3
/// replicates, no erosion 1, Fig 10 2 × 2, Figs 4/6 5 ΔP × 3; the reduced ones apply a third
/// of the paper-scale pressure drop (the same gradient on a third of the length), Fig 8
/// runs at paper scale in both, and all are faithful (BGK, r_h = 0.6 r, no overlap under a
/// bond, no dashpots, the two-step force).
#[test]
fn reproduction_campaigns_resolve() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/reproduce");
    for (name, runs) in erosim::analysis::reproduce::CAMPAIGNS
        .iter()
        .zip([9, 1, 4, 15])
    {
        let reduced = erosim::campaign::Campaign::load(&root.join(format!("{name}.toml"))).unwrap();
        let paper =
            erosim::campaign::Campaign::load(&root.join(format!("paper_scale/{name}.toml")))
                .unwrap();
        assert_eq!(
            (reduced.runs.len(), paper.runs.len()),
            (runs, runs),
            "{name}"
        );
        for (a, b) in reduced.runs.iter().zip(&paper.runs) {
            let (sa, sb) = (&a.resolved.scenario, &b.resolved.scenario);
            let (la, lb) = (sa.domain.length_m, sb.domain.length_m);
            let (pa, pb) = (
                sa.boundaries.pressure_drop_pa().unwrap(),
                sb.boundaries.pressure_drop_pa().unwrap(),
            );
            assert!(
                ((pa / la) / (pb / lb) - 1.0).abs() < 1e-5,
                "{name}: ΔP/L {pa}/{la} vs {pb}/{lb}"
            );
            // The protocol's Fig 8 is the paper-scale campaign itself.
            if *name == "fig8_mechanism" {
                assert_eq!((la, pa), (lb, pb), "{name}");
            }
            for s in [sa, sb] {
                let g = s.grains.as_ref().unwrap();
                assert_eq!(
                    s.numerics.collision,
                    erosim::scenario::config::CollisionKind::Bgk
                );
                assert_eq!((g.hydrodynamic_radius_ratio, g.restitution), (0.6, 1.0));
                assert!(g.remove_overlaps_before_bonding, "{name}");
                assert_eq!(
                    g.hydrodynamic_force,
                    Some(erosim::coupling::HydroForce::TwoStepMean)
                );
            }
        }
    }
}

/// `erosim lab` on the paper's Tables 2–3 inputs, `lab fit` on a synthetic series
/// q_s = 2·10⁻³ (P − 0.01) (two rows below the threshold at 0), and `analyze` of a run.
#[test]
fn lab_and_analyze_commands() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = tempfile::tempdir().unwrap();
    erosim()
        .current_dir(root)
        .args(["lab", "scenarios/lab/paper_tables_2_3.csv", "--out"])
        .arg(dir.path())
        .assert()
        .success()
        .stdout(predicates::str::contains("TF-2"));
    let table = std::fs::read_to_string(dir.path().join("lab_powers.csv")).unwrap();
    assert_eq!(table.lines().count(), 6);
    let mut series = String::from("flow_power_w,erosion_rate_kg_s\n0.002,0\n0.005,0\n");
    for k in 0..8 {
        let p = 0.02 + 0.01 * k as f64;
        series.push_str(&format!("{p},{}\n", 2e-3 * (p - 0.01)));
    }
    std::fs::write(dir.path().join("series.csv"), series).unwrap();
    erosim()
        .args(["lab", "fit"])
        .arg(dir.path().join("series.csv"))
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success()
        .stdout(predicates::str::contains(
            "linear with threshold: q_s = 2.0000e-3 (P_F − 1.0000e-2 W)",
        ));
    assert!(dir.path().join("lab_fit.png").exists());
    // analyze: a short run of the default scenario.
    let run = dir.path().join("run");
    std::fs::write(
        dir.path().join("short.toml"),
        erosim::scenario::DEFAULT_SCENARIO.replace("duration_s = 5.0", "duration_s = 0.3"),
    )
    .unwrap();
    erosim()
        .current_dir(root)
        .args(["run", "-q", "--out"])
        .arg(&run)
        .arg(dir.path().join("short.toml"))
        .assert()
        .success();
    erosim()
        .args(["analyze", "--out"])
        .arg(dir.path().join("analysis"))
        .arg(&run)
        .assert()
        .success();
    let rows = std::fs::read_to_string(dir.path().join("analysis/runs.csv")).unwrap();
    assert_eq!(rows.lines().count(), 2);
    assert!(rows.contains(",5.060000e-1,1.000000e-1,"), "{rows}");
}
