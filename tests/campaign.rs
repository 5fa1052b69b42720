//! Campaigns end to end (issue 7): folders, table, fits and plots from a small campaign; an
//! interrupted and resumed campaign gives the same table; the Slurm script and collect.

use std::path::Path;

use assert_cmd::Command;

fn erosim() -> Command {
    Command::cargo_bin("erosim").unwrap()
}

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
        lines[1].starts_with("run_000,0.000000e0,1.000000e-1,"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("run_001,1.270000e1,1.000000e-1,false"),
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
