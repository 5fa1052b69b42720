//! End-to-end tests of the `erosim` binary: the commands a user types, their files, their
//! errors, and determinism across thread counts.

use std::path::Path;

use predicates::prelude::*;

mod common;
use common::{erosim, run_quiet};

fn tiny() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ci/tiny.toml")
}

/// `erosim run tiny.toml --out OUT --threads N` plus `extra` arguments.
fn run_tiny(out: &Path, threads: &str, extra: &[&str]) -> assert_cmd::assert::Assert {
    erosim()
        .arg("run")
        .arg(tiny())
        .arg("--out")
        .arg(out)
        .arg("--threads")
        .arg(threads)
        .args(extra)
        .assert()
}

#[test]
fn help_documents_every_command() {
    erosim().arg("--help").assert().success().stdout(
        predicate::str::contains("run")
            .and(predicate::str::contains("check"))
            .and(predicate::str::contains("bench"))
            .and(predicate::str::contains("campaign"))
            .and(predicate::str::contains("analyze"))
            .and(predicate::str::contains("lab")),
    );
    erosim()
        .args(["bench", "lbm", "--help"])
        .assert()
        .success()
        .stdout(predicate::str::contains("--precision").and(predicate::str::contains("--threads")));
}

#[test]
fn check_prints_derived_quantities() {
    erosim().arg("check").arg(tiny()).assert().success().stdout(
        predicate::str::contains("time step Δt")
            .and(predicate::str::contains("lattice spacing h"))
            .and(predicate::str::contains("Mach"))
            .and(predicate::str::contains("Reynolds"))
            .and(predicate::str::contains("memory"))
            .and(predicate::str::contains("41 × 20 nodes")),
    );
}

/// `erosim check` says which grain motion the fluid sees, and warns about one-node fluid
/// layers next to bonded grains only where the step means would feed them
/// (docs/validation.md, "Coupled runs: stability").
#[test]
fn check_names_the_grain_motion_the_fluid_sees() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = |name: &str, extra: &str| {
        let text = erosim::scenario::DEFAULT_SCENARIO.replace(
            "hydrodynamic_radius_ratio = 0.6",
            &format!("hydrodynamic_radius_ratio = 0.8\n{extra}"),
        );
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    erosim()
        .arg("check")
        .arg(scenario("default.toml", ""))
        .assert()
        .success()
        .stdout(
            predicate::str::contains("(odd_even_filtered)")
                .and(predicate::str::contains("warning").not()),
        );
    erosim()
        .arg("check")
        .arg(scenario("step.toml", "fluid_velocity = \"step_mean\""))
        .assert()
        .success()
        .stdout(
            predicate::str::contains("(step_mean)")
                .and(predicate::str::contains("warning"))
                .and(predicate::str::contains("one node thin")),
        );
}

#[test]
fn invalid_scenario_fails_with_the_key_named() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(tiny())
        .unwrap()
        .replace("tau = 0.9", "tau = 0.45");
    std::fs::write(&bad, text).unwrap();
    erosim()
        .arg("check")
        .arg(&bad)
        .assert()
        .failure()
        .stderr(predicate::str::contains("numerics.tau").and(predicate::str::contains("0.45")));
    erosim()
        .arg("run")
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("o"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("numerics.tau"));
    erosim()
        .arg("check")
        .arg(dir.path().join("missing.toml"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("missing.toml"));
}

/// A rolling strength without rolling stiffness would cap a moment that does not exist:
/// refused, naming the key, its value and what it needs; a negative one likewise.
#[test]
fn a_rolling_strength_needs_a_rolling_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ci/grains_box.toml");
    let text = std::fs::read_to_string(&scenario).unwrap();
    for (edit, needle) in [
        (
            "bond_rolling_strength_ratio = 0.01",
            "needs grains.contact.bond_rolling_ratio > 0",
        ),
        (
            "bond_rolling_ratio = 0.1, bond_rolling_eta = -0.5",
            "must be ≥ 0",
        ),
    ] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(
            &bad,
            text.replace("contact = { ", &format!("contact = {{ {edit}, ")),
        )
        .unwrap();
        erosim().arg("check").arg(&bad).assert().failure().stderr(
            predicate::str::contains("grains.contact.bond_rolling")
                .and(predicate::str::contains(needle)),
        );
    }
}

#[test]
fn run_writes_every_output_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    run_tiny(&out, "2", &[]).success();
    for f in [
        "scenario.toml",
        "derived.toml",
        "time_series.csv",
        "fields.pvd",
        "fields_000000150.vti",
        "fields_000000300.vti",
        "speed_000000300.png",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    // Time series: header with units, one row per 20 steps plus the initial one.
    let mut rdr = csv::Reader::from_path(out.join("time_series.csv")).unwrap();
    let header = rdr.headers().unwrap().clone();
    assert_eq!(&header[0], "time_s");
    assert!(header.iter().any(|h| h == "fx_disk0_n_m"));
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 300 / 20 + 1);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let last = rows.last().unwrap();
    let q: f64 = last[col("flow_rate_in_m2_s")].parse().unwrap();
    assert!(q > 0.0, "flow runs from the high-pressure side: Q = {q}");
    let fx: f64 = last[col("fx_disk0_n_m")].parse().unwrap();
    assert!(fx > 0.0, "drag points downstream: {fx}");
    // The VTK file is valid XML image data that a VTK reader loads.
    let vtk = vtkio::Vtk::import(out.join("fields_000000300.vti")).expect("readable VTK");
    match vtk.data {
        vtkio::model::DataSet::ImageData { pieces, .. } => assert_eq!(pieces.len(), 1),
        other => panic!("expected image data, got {other:?}"),
    }
    let png = std::fs::read(out.join("speed_000000300.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // The resolved scenario re-runs as it is.
    erosim()
        .arg("check")
        .arg(out.join("scenario.toml"))
        .assert()
        .success();
    // A folder holding a run is refused without --overwrite.
    erosim()
        .arg("run")
        .arg(tiny())
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--overwrite"));
    erosim()
        .arg("run")
        .arg(tiny())
        .arg("--out")
        .arg(&out)
        .arg("--overwrite")
        .arg("-q")
        .assert()
        .success();
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let mut series = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = dir.path().join(format!("t{threads}"));
        run_tiny(&out, threads, &["-q"]).success();
        series.push(std::fs::read(out.join("time_series.csv")).unwrap());
    }
    assert_eq!(series[0], series[1], "1 vs 2 threads");
    assert_eq!(series[0], series[2], "1 vs 3 threads");
}

#[test]
fn no_arguments_runs_the_builtin_default() {
    let dir = tempfile::tempdir().unwrap();
    erosim()
        .current_dir(dir.path())
        .assert()
        .success()
        .stdout(predicate::str::contains("done"));
    let out = dir.path().join("out/default");
    for f in [
        "time_series.csv",
        "summary.json",
        "profiles.csv",
        "bond_breaks.csv",
        "erosion.png",
        "energy.png",
        "near_grain_dissipation.csv",
        "near_grain_dissipation_mean.csv",
        "grains.pvd",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let pictures = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            let n = e
                .as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .into_owned();
            n.starts_with("speed_") && n.ends_with(".png")
        })
        .count();
    assert!(pictures >= 2, "speed pictures: {pictures}");
    // The default is the small hole erosion test: it erodes (docs/science.md §3).
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let eroded = summary["erosion"]["eroded_fraction"].as_f64().unwrap();
    assert!(
        eroded > 0.1,
        "the default scenario erodes: M_e/M_0 = {eroded}"
    );
    // The wall time split by stage: every stage of a coupled run is measured, and the
    // parts add up to the run's wall time (the outputs are the remainder).
    let b = &summary["time_breakdown_s"];
    let stages = [
        "stream_collide_s",
        "boundaries_s",
        "remap_s",
        "forces_s",
        "dem_s",
        "diagnostics_s",
        "outputs_s",
    ];
    let parts: Vec<f64> = stages.iter().map(|k| b[k].as_f64().unwrap()).collect();
    let wall = summary["wall_s"].as_f64().unwrap();
    assert!(parts.iter().take(6).all(|&p| p > 0.0), "{b}");
    let sum: f64 = parts.iter().sum();
    assert!(
        (sum / wall - 1.0).abs() < 1e-6,
        "stages {sum} s vs wall {wall} s"
    );
    // Issue 6: the cumulative energy balance of this low-cohesion eroding run (Ma up to
    // 0.075) closes within the paper's figure for its lowest cohesion, 12 ‰ (measured
    // −10.4 ‰, moving by ~0.5 ‰ with round-off in this chaotic run: the kinetic energy carried through the sides, 4.7 ‰, and O(Ma²) terms;
    // docs/validation.md; the high-cohesion run of tests/energy.rs closes within 2.5 ‰).
    let e = &summary["energy"];
    let balance = e["balance_error"].as_f64().unwrap();
    assert!(balance.abs() < 12e-3, "energy balance error {balance}");
    let (ef, ev, eg) = (
        e["flow_energy_j_m"].as_f64().unwrap(),
        e["viscous_energy_j_m"].as_f64().unwrap(),
        e["fluid_to_solid_energy_j_m"].as_f64().unwrap(),
    );
    assert!(ef > 0.0 && ev > 0.0 && ev < ef && eg > 0.0 && eg < ef);
    let near = e["near_grain_fraction_d"].as_f64().unwrap();
    assert!(near > 0.0 && near < 1.0, "near-grain fraction {near}");
}

#[test]
fn coupled_and_dem_benches_run() {
    erosim()
        .args([
            "bench", "coupled", "--grains", "16", "--steps", "2", "--moving",
        ])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("MLUPS")
                .and(predicate::str::contains("remap"))
                .and(predicate::str::contains(
                    "of the same channel without grains",
                ))
                .and(predicate::str::contains("coupled (f64)")),
        );
    erosim()
        .args([
            "bench",
            "coupled",
            "--grains",
            "16",
            "--steps",
            "2",
            "--precision",
            "f32",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("coupled (f32)"));
    erosim()
        .args([
            "bench", "dem", "--grains", "100", "--steps", "5", "--repeat", "1",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("grain-steps/s"));
    erosim()
        .args(["bench", "coupled", "--radius-ratio", "1.5"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--radius-ratio"));
}

#[test]
fn bench_prints_mlups() {
    erosim()
        .args([
            "bench",
            "lbm",
            "--nx",
            "64",
            "--ny",
            "32",
            "--steps",
            "20",
            "--repeat",
            "1",
            "--precision",
            "f32",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("MLUPS"));
    erosim()
        .args(["bench", "lbm", "--nx", "1", "--ny", "32"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--nx"));
}

#[test]
fn grains_scenario_runs_and_reports_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ci/grains_box.toml");
    erosim()
        .arg("check")
        .arg(&scenario)
        .assert()
        .success()
        .stdout(
            predicate::str::contains("DEM time step, substeps")
                .and(predicate::str::contains("DEM critical time step")),
        );
    let out = dir.path().join("g");
    erosim()
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("bonds made at the start"));
    let mut rdr = csv::Reader::from_path(out.join("time_series.csv")).unwrap();
    let header = rdr.headers().unwrap().clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    let first = &rows[0];
    let bonds: f64 = first[col("bonds")].parse().unwrap();
    let contacts: f64 = first[col("contacts")].parse().unwrap();
    assert!(
        bonds > 50.0 && bonds == contacts,
        "all initial contacts bonded: {bonds} of {contacts}"
    );
    // The lid drags the water over the bonded assembly: the fluid moves, stays at low Mach,
    // the grains feel it (kinetic energy > 0) and the bonds, far stronger than the viscous
    // drag, all hold.
    let last = rows.last().unwrap();
    let mach: f64 = last[col("max_mach")].parse().unwrap();
    assert!(mach > 0.01 && mach < 0.1, "max Mach {mach}");
    let ke: f64 = last[col("grain_kinetic_energy_j_m")].parse().unwrap();
    assert!(ke > 0.0, "the coupled grains move a little: KE {ke}");
    assert_eq!(&last[col("broken_bonds")], "0");
    // Grains in VTK poly data, with a ParaView collection.
    assert!(out.join("grains.pvd").exists());
    let vtk = vtkio::Vtk::import(out.join("grains_000000040.vtp")).expect("readable VTK poly data");
    match vtk.data {
        vtkio::model::DataSet::PolyData { pieces, .. } => match &pieces[0] {
            vtkio::model::Piece::Inline(p) => assert_eq!(
                p.num_points(),
                first[col("grains")].parse::<f64>().unwrap() as usize
            ),
            other => panic!("inline piece expected, got {other:?}"),
        },
        other => panic!("expected poly data, got {other:?}"),
    }
}

/// The default scenario shortened (0.5 s, no cohesion, 0.2 Pa, removal plane close to the
/// assembly: grains erode within the run), checkpoints every 300 steps.
fn resumable_scenario(dir: &Path) -> std::path::PathBuf {
    let text = erosim::scenario::DEFAULT_SCENARIO
        .replace("duration_s = 5.0", "duration_s = 0.5")
        .replace("vtk = { every_s = 1.0 }", "vtk = { every_s = 0.1 }")
        .replace(
            "png = { every_s = 1.0 }",
            "png = { enabled = false }\ncheckpoint = { every_steps = 300 }",
        )
        .replace("removal_plane_x_m = 0.010", "removal_plane_x_m = 0.0083")
        .replace("pressure_pa = 0.1 }", "pressure_pa = 0.2 }")
        .replace("tau = 0.8", "tau = 0.8\nmax_mach = 0.15")
        .replace(
            "cohesion_n_over_d_n_m = 0.506, cohesion_s_over_d_n_m = 0.506",
            "cohesion_n_over_d_n_m = 0.0, cohesion_s_over_d_n_m = 0.0",
        );
    let path = dir.join("resumable.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A command-line error is printed with one "error:" prefix, not clap's and ours (issue 18),
/// and a closed stdout (`erosim check F | true`) ends the program by SIGPIPE, as any Unix
/// tool, not by a panic (rc 101).
#[test]
fn cli_errors_have_one_prefix_and_a_closed_pipe_is_no_panic() {
    let out = erosim().args(["run", "--no-such-flag"]).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(
        err.starts_with("error: ") && !err.contains("error: error"),
        "{err}"
    );
    use std::process::{Command, Stdio};
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("erosim"))
        .args(["check"])
        .arg(tiny())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() != Some(101) && !err.contains("panicked"),
        "{:?}: {err}",
        out.status
    );
}

fn same_outputs(a: &Path, b: &Path, what: &str) {
    for f in [
        "time_series.csv",
        "profiles.csv",
        "bond_breaks.csv",
        "fields.pvd",
        "grains.pvd",
    ] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{what}: {f} differs from the uninterrupted run"
        );
    }
}

/// N + N steps with a stop and `erosim resume` in the middle give the same time series and
/// profiles, byte for byte, as 2N steps straight (grains eroding meanwhile).
#[test]
fn resume_continues_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    let sc = resumable_scenario(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run_quiet(&sc, &a, &[]).success();
    run_quiet(&sc, &b, &["--stop-at-step", "2000"])
        .success()
        .stderr(predicate::str::contains("stopped at step 2000"));
    let stopped = std::fs::read(b.join("checkpoint.bin")).unwrap();
    erosim().arg("resume").arg(&b).arg("-q").assert().success();
    same_outputs(&a, &b, "stop + resume");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["erosion"]["eroded_grains"].as_u64().unwrap() > 0,
        "grains eroded"
    );
    // A folder without a checkpoint cannot be resumed.
    erosim()
        .arg("resume")
        .arg(dir.path().join("nothing"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("does not hold a run"));
    // A checkpoint of another format (with a valid checksum, as a later build writes it) is
    // refused with its version, one without the format tag as such, and one with a flipped
    // bit anywhere (header, payload, checksum) or cut short as corrupt: never misread. Put
    // back as written (the checkpoint of the stop), it resumes to the same outputs again.
    assert_eq!(&stopped[..8], b"erosimck");
    let mut other = stopped[..stopped.len() - 32].to_vec();
    other[8..12].copy_from_slice(&999u32.to_le_bytes());
    let sum = <sha2::Sha256 as sha2::Digest>::digest(&other);
    other.extend_from_slice(&sum);
    let flipped = |at: usize| {
        let mut c = stopped.clone();
        c[at] ^= 0x04;
        c
    };
    let n = stopped.len();
    for (bytes, message) in [
        (other, "has checkpoint format 999"),
        (stopped[12..].to_vec(), "no checkpoint format tag"),
        (flipped(3), "no checkpoint format tag"),
        (flipped(9), "corrupt checkpoint"),
        (flipped(13), "corrupt checkpoint"),
        (flipped(n / 3), "corrupt checkpoint"),
        (flipped(n / 2 + 7), "corrupt checkpoint"),
        (flipped(n - 40), "corrupt checkpoint"),
        (flipped(n - 1), "corrupt checkpoint"),
        (stopped[..n - 1000].to_vec(), "corrupt checkpoint"),
    ] {
        std::fs::write(b.join("checkpoint.bin"), bytes).unwrap();
        erosim()
            .arg("resume")
            .arg(&b)
            .assert()
            .failure()
            .stderr(predicate::str::contains(message));
    }
    std::fs::write(b.join("checkpoint.bin"), &stopped).unwrap();
    erosim().arg("resume").arg(&b).arg("-q").assert().success();
    same_outputs(&a, &b, "resume of a restored checkpoint");
}

/// A run killed with SIGKILL (no chance to clean up, possibly mid-write) resumes from its
/// last periodic checkpoint; a run stopped with SIGINT writes a checkpoint and exits
/// cleanly. Both end with the outputs of the uninterrupted run.
#[test]
fn killed_and_interrupted_runs_resume_from_their_checkpoints() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let sc = resumable_scenario(dir.path());
    let straight = dir.path().join("straight");
    common::run_quiet(&sc, &straight, &[]).success();
    let exe = assert_cmd::cargo::cargo_bin("erosim");
    for (name, signal) in [("killed", libc::SIGKILL), ("interrupted", libc::SIGINT)] {
        let out = dir.path().join(name);
        let mut child = std::process::Command::new(&exe)
            .arg("run")
            .arg(&sc)
            .arg("--out")
            .arg(&out)
            .arg("-q")
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for the first periodic checkpoint, then signal.
        let t0 = std::time::Instant::now();
        while !out.join("checkpoint.bin").exists() {
            assert!(
                t0.elapsed().as_secs() < 60,
                "{name}: no checkpoint appeared"
            );
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        // SAFETY: plain kill(2) on our own child.
        unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        let status = child.wait().unwrap();
        let mut stderr = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
        if signal == libc::SIGINT {
            if stderr.contains("stopped at step") {
                // Stopped with its checkpoint: 128 + SIGINT, as an interrupted job.
                assert_eq!(status.code(), Some(130), "{name}: {stderr}");
            } else {
                // The run may have finished before the signal arrived.
                assert!(status.success(), "{name}: {stderr}");
            }
        }
        erosim()
            .arg("resume")
            .arg(&out)
            .arg("-q")
            .assert()
            .success();
        same_outputs(&straight, &out, name);
    }
}

/// Every time-series column a run can write (`run::series`, where each name is bound to
/// the function computing it) is documented, with its unit, in docs/outputs.md.
#[test]
fn every_time_series_column_is_documented() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/outputs.md"))
            .unwrap();
    let columns = erosim::run::series::documented_columns();
    assert!(columns.len() > 40, "{} columns", columns.len());
    for (name, unit, _) in columns {
        assert!(
            doc.contains(&format!("`{name}`")),
            "column `{name}` ({unit}) is not in docs/outputs.md"
        );
    }
}

/// A run the physics stops (here the Mach limit, set far below the flow's Mach number)
/// fails with the reason, records it in `status.json`, and `erosim analyze` lists it with
/// that outcome but fits nothing on it (it is neither an eroding point nor a bound); a
/// finished run records `finished`.
#[test]
fn runs_stopped_early_are_classified_and_left_out_of_the_fits() {
    let dir = tempfile::tempdir().unwrap();
    let text = erosim::scenario::DEFAULT_SCENARIO
        .replace("[numerics]", "[numerics]\nstop_mach = 1e-6")
        .replace("duration_s = 5.0", "duration_s = 0.05");
    let scenario = dir.path().join("mach.toml");
    std::fs::write(&scenario, text).unwrap();
    let stopped = dir.path().join("stopped");
    erosim()
        .args(["run", "-q"])
        .arg(&scenario)
        .arg("--out")
        .arg(&stopped)
        .assert()
        .failure()
        .stderr(predicate::str::contains("numerics.stop_mach"));
    let status: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stopped.join("status.json")).unwrap())
            .unwrap();
    assert_eq!(status["outcome"], "mach_limit", "{status}");
    assert!(status["message"].as_str().unwrap().contains("Mach number"));
    assert!(!stopped.join("summary.json").exists());
    let finished = dir.path().join("finished");
    run_tiny(&finished, "1", &[]).success();
    let status = std::fs::read_to_string(finished.join("status.json")).unwrap();
    assert!(status.contains("\"finished\""), "{status}");
    let report = dir.path().join("analysis");
    erosim()
        .arg("analyze")
        .arg(&stopped)
        .arg("--out")
        .arg(&report)
        .assert()
        .success();
    let mut rdr = csv::Reader::from_path(report.join("runs.csv")).unwrap();
    let header = rdr.headers().unwrap().clone();
    let row = rdr.records().next().unwrap().unwrap();
    let outcome = header.iter().position(|h| h == "outcome").unwrap();
    assert_eq!(&row[outcome], "mach_limit");
    let laws: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("laws.json")).unwrap()).unwrap();
    assert_eq!(
        laws["per_cohesion"].as_array().unwrap().len(),
        0,
        "a stopped run enters no fit: {laws}"
    );
}

/// `output.grains` (issue 19): `grains.csv` holds every grain at each sample, with the
/// hydrodynamic force whose sum over the grains is the time series' total; a stopped and
/// resumed run writes the same file byte for byte.
#[test]
fn grains_csv_holds_every_grain_and_resumes_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let sc = resumable_scenario(dir.path());
    let text = std::fs::read_to_string(&sc)
        .unwrap()
        .replace("[output]", "[output]\ngrains = { every_steps = 387 }");
    std::fs::write(&sc, text).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run_quiet(&sc, &a, &[]).success();
    run_quiet(&sc, &b, &["--stop-at-step", "1700"]).success();
    erosim().arg("resume").arg(&b).arg("-q").assert().success();
    let grains = std::fs::read_to_string(a.join("grains.csv")).unwrap();
    assert_eq!(
        grains,
        std::fs::read_to_string(b.join("grains.csv")).unwrap()
    );
    let rows: Vec<Vec<f64>> = grains
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let times: Vec<f64> = {
        let mut t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        t.dedup();
        t
    };
    // Samples at steps 0, 387, …, 3096 (with the time series, every 129 steps) and the
    // last step (3232).
    assert_eq!(times.len(), 10, "{times:?}");
    let (header, series) =
        erosim::run::files::read_numeric_csv(&a.join("time_series.csv")).unwrap();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (tc, fx) = (col("time_s"), col("hydro_force_x_n_m"));
    let mut compared = 0;
    for &t in &times {
        let at: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == t).collect();
        let mut ids: Vec<u64> = at.iter().map(|r| r[1] as u64).collect();
        ids.dedup();
        assert_eq!(ids.len(), at.len(), "an id twice at t = {t}");
        if let Some(s) = series.iter().find(|s| s[tc] == t) {
            let sum: f64 = at.iter().map(|r| r[10]).sum();
            assert!(
                (sum - s[fx]).abs() <= 1e-9 * s[fx].abs().max(1e-30),
                "t = {t}: Σ fx = {sum}, series {}",
                s[fx]
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 10, "samples compared");
}

/// Issue 21's command-line habits: `erosim --overwrite` without a subcommand is
/// `erosim run --overwrite` (before: "unexpected argument"); `check` of a campaign file
/// says what it is and what to run (before: "unknown field `base`"); `pack` does not
/// overwrite without `--overwrite`; `--version` names the commit; and
/// `output.keep_checkpoint = false` deletes the checkpoint of a finished run, whose resume
/// then still says it finished.
#[test]
fn command_line_habits() {
    let dir = tempfile::tempdir().unwrap();
    let quick = ["-q", "--stop-at-step", "5"];
    erosim()
        .current_dir(dir.path())
        .args(quick)
        .assert()
        .success();
    erosim()
        .current_dir(dir.path())
        .args(quick)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("pass --overwrite"));
    erosim()
        .current_dir(dir.path())
        .arg("--overwrite")
        .args(quick)
        .assert()
        .success()
        .stderr(predicate::str::contains("stopped at step 5"));
    erosim()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["check", "scenarios/campaign_small.toml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "is a campaign file (it has `base` and `vary`/`set`), not a scenario: run it with `erosim campaign scenarios/campaign_small.toml`",
        ));
    let csv = dir.path().join("a.csv");
    std::fs::write(&csv, "keep me").unwrap();
    let pack = |extra: &[&str]| {
        erosim()
            .args(["pack", "--width", "0.002", "--height", "0.002", "--out"])
            .arg(&csv)
            .args(extra)
            .assert()
    };
    pack(&[])
        .code(1)
        .stderr(predicate::str::contains("pass --overwrite"));
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "keep me");
    pack(&["--overwrite"]).success();
    assert!(std::fs::read_to_string(&csv)
        .unwrap()
        .starts_with("id,x_m,y_m,r_m"));
    erosim().arg("--version").assert().success().stdout(
        predicate::str::contains("erosim 0.1.0 (").and(
            predicate::str::contains("commit").or(predicate::str::contains("no git checkout")),
        ),
    );
    let sc = dir.path().join("tiny.toml");
    std::fs::write(
        &sc,
        std::fs::read_to_string(tiny())
            .unwrap()
            .replace(
                "csv = \"tiny_disks.csv\"",
                &format!(
                    "csv = \"{}\"",
                    Path::new(env!("CARGO_MANIFEST_DIR"))
                        .join("scenarios/ci/tiny_disks.csv")
                        .display()
                ),
            )
            .replace(
                "[output]",
                "[output]\nkeep_checkpoint = false\ncheckpoint = { every_steps = 100 }",
            ),
    )
    .unwrap();
    let out = dir.path().join("tiny");
    common::run_quiet(&sc, &out, &[]).success();
    assert!(!out.join("checkpoint.bin").exists());
    assert!(out.join("summary.json").exists());
    erosim()
        .arg("resume")
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("already finished"));
}

/// Issue 21: the progress of a hole erosion run shows what matters: simulated time, M_e/M_0,
/// the intact bonds, the max Mach number, and the time left (plain lines off a terminal).
#[test]
fn progress_shows_the_erosion_state() {
    let dir = tempfile::tempdir().unwrap();
    let sc = resumable_scenario(dir.path());
    erosim()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(dir.path().join("p"))
        .assert()
        .success()
        .stderr(
            predicate::str::contains("t = ")
                .and(predicate::str::contains("M_e/M_0 = "))
                .and(predicate::str::contains("bonds "))
                .and(predicate::str::contains("Ma 0."))
                .and(predicate::str::contains("s left")),
        );
}
