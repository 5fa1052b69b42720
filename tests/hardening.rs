//! Issue 18's hostile inputs and faults, end to end: checkpoints that cannot lie (scenario
//! edits, finished runs), the folder lock, the feasibility check, stops by signal in every
//! phase, exit codes, and output errors (a full disk, /dev/full).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use predicates::prelude::*;

mod common;
use common::{erosim, run_quiet};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The tiny channel (scenarios/ci/tiny.toml) written into `dir` with its disk file's path
/// made absolute, `edits` applied as (from, to) replacements.
fn tiny_in(dir: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("scenarios/ci/tiny.toml"))
        .unwrap()
        .replace(
            "csv = \"tiny_disks.csv\"",
            &format!(
                "csv = \"{}\"",
                root().join("scenarios/ci/tiny_disks.csv").display()
            ),
        );
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The small hole erosion test with `edits` applied, written into `dir` as `name`.
fn small_in(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = erosim::scenario::DEFAULT_SCENARIO.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length.
    unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..end]).into_owned()
}

/// A resume refuses a scenario edited in a key that changes the run, naming each key with
/// both values (before: a silent hybrid run, or "solid map has N entries"); it continues
/// through edits of the keys documented as safe, to the outputs of the uninterrupted run;
/// and a resume of a finished run says so and changes nothing (before: summary.json's wall
/// time was rewritten).
#[test]
fn resume_refuses_changed_scenarios_and_leaves_finished_runs_alone() {
    let dir = tempfile::tempdir().unwrap();
    let sc = tiny_in(
        dir.path(),
        &[(
            "png = { every_steps = 150 }",
            "png = { every_steps = 150 }\ncheckpoint = { every_steps = 100 }",
        )],
    );
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run_quiet(&sc, &a, &[]).success();
    run_quiet(&sc, &b, &["--stop-at-step", "150"]).success();
    let written = std::fs::read_to_string(b.join("scenario.toml")).unwrap();
    for (from, to, key) in [
        (
            "pressure_pa = 0.02",
            "pressure_pa = 0.01",
            "`boundaries.left.pressure_pa` 0.02 → 0.01",
        ),
        (
            "length_m = 0.004",
            "length_m = 0.005",
            "`domain.length_m` 0.004 → 0.005",
        ),
        ("steps = 300", "steps = 600", "`run.steps` 300 → 600"),
    ] {
        assert!(written.contains(from), "{from}");
        std::fs::write(b.join("scenario.toml"), written.replace(from, to)).unwrap();
        erosim().arg("resume").arg(&b).assert().code(1).stderr(
            predicate::str::contains(key).and(predicate::str::contains("numerics.threads")),
        );
    }
    // Safe keys: the thread count and the VTK interval.
    let safe = written.replace("threads = 0", "threads = 2").replace(
        "[output.vtk]\nenabled = true\nevery_steps = 150",
        "[output.vtk]\nenabled = true\nevery_steps = 75",
    );
    assert!(
        written.contains("threads = 0") && safe.contains("every_steps = 75"),
        "{written}"
    );
    std::fs::write(b.join("scenario.toml"), safe).unwrap();
    erosim().arg("resume").arg(&b).arg("-q").assert().success();
    assert_eq!(
        std::fs::read(a.join("time_series.csv")).unwrap(),
        std::fs::read(b.join("time_series.csv")).unwrap()
    );
    let before: Vec<(String, Vec<u8>)> = std::fs::read_dir(&b)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    erosim()
        .arg("resume")
        .arg(&b)
        .assert()
        .success()
        .stderr(predicate::str::contains("already finished"));
    for (name, bytes) in before {
        assert_eq!(
            std::fs::read(b.join(&name)).unwrap(),
            bytes,
            "{name} changed"
        );
    }
}

/// Two processes never write one folder: a live holder of the lock is named and refused
/// (before: both rc 0); a lock left by a dead process is taken over; the lock is gone
/// after the run.
#[test]
fn an_output_folder_is_locked_while_a_process_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let sc = tiny_in(dir.path(), &[]);
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // This test process is alive: its lock holds.
    std::fs::write(
        out.join("erosim.lock"),
        format!("{} {}", std::process::id(), host_name()),
    )
    .unwrap();
    erosim()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .args(["-q", "--overwrite"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains(format!(
            "in use by erosim process {}",
            std::process::id()
        )));
    assert!(!out.join("time_series.csv").exists());
    // A finished child's pid is dead: its lock is stale.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    std::fs::write(out.join("erosim.lock"), format!("{dead} {}", host_name())).unwrap();
    run_quiet(&sc, &out, &[]).success();
    assert!(
        !out.join("erosim.lock").exists(),
        "the lock outlived its run"
    );
    // Two real runs at once: the second, even with --overwrite, is refused.
    let slow = small_in(
        dir.path(),
        "slow.toml",
        &[("duration_s = 5.0", "duration_s = 2.0")],
    );
    let busy = dir.path().join("busy");
    let mut first = Command::new(assert_cmd::cargo::cargo_bin("erosim"))
        .arg("run")
        .arg(&slow)
        .arg("--out")
        .arg(&busy)
        .arg("-q")
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !busy.join("erosim.lock").exists() {
        assert!(t0.elapsed() < Duration::from_secs(30), "no lock appeared");
        std::thread::sleep(Duration::from_millis(5));
    }
    erosim()
        .arg("run")
        .arg(&slow)
        .arg("--out")
        .arg(&busy)
        .args(["-q", "--overwrite"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("in use by erosim process"));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(first.id() as libc::pid_t, libc::SIGTERM) };
    let status = first.wait().unwrap();
    assert!(status.code() == Some(143) || status.success(), "{status:?}");
}

/// `check` refuses (exit 2) what cannot run here, naming the key, the number and the limit
/// (before: "valid", then an abort, hours of packing or no progress), and passes with
/// `--force`; `run` refuses before it writes anything.
#[test]
fn runs_that_cannot_work_are_refused_before_they_start() {
    let dir = tempfile::tempdir().unwrap();
    // A lattice larger than memory is invalid, --force or not (before: an abort on
    // allocation, rc 134).
    let sc = small_in(
        dir.path(),
        "memory.toml",
        &[("cells_per_length = 12", "cells_per_length = 2500")],
    );
    for force in [false, true] {
        erosim()
            .arg("check")
            .arg(&sc)
            .args(force.then_some("--force"))
            .assert()
            .code(2)
            .stderr(
                predicate::str::contains("`resolution.cells_per_length` = 2500")
                    .and(predicate::str::contains("GiB of memory")),
            );
    }
    type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a str);
    let cases: [Case; 3] = [
        (
            "stiff.toml",
            &[("kn_over_d_n_m2 = 150e6", "kn_over_d_n_m2 = 1e30")],
            "DEM substeps per fluid step",
        ),
        (
            "threads.toml",
            &[("[numerics]", "[numerics]\nthreads = 5000")],
            "`numerics.threads`: 5000",
        ),
        (
            "grains.toml",
            &[
                ("[grains]", "[grains]\ncoupled = false"),
                ("d_mean_m = 4.72e-4", "d_mean_m = 2e-6"),
            ],
            "grains (at most 1000000",
        ),
    ];
    for (name, edits, message) in cases {
        let sc = small_in(dir.path(), name, edits);
        erosim()
            .arg("check")
            .arg(&sc)
            .assert()
            .code(2)
            .stdout(predicate::str::contains("cannot run on this machine"))
            .stderr(predicate::str::contains(message).and(predicate::str::contains("--force")));
        erosim()
            .arg("check")
            .arg(&sc)
            .arg("--force")
            .assert()
            .success();
        let out = dir.path().join(format!("out_{name}"));
        erosim()
            .arg("run")
            .arg(&sc)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(message));
        assert!(
            !out.exists(),
            "{name}: the refused run wrote {}",
            out.display()
        );
    }
}

/// SIGINT is honoured while the assembly is generated (before: ignored until packing
/// ended) and inside a step that runs long: the run stops within a fraction of a second,
/// checkpoints the state before that step, exits 130, and resumes from it.
#[test]
fn signals_stop_packing_and_long_steps() {
    let dir = tempfile::tempdir().unwrap();
    let exe = assert_cmd::cargo::cargo_bin("erosim");
    let wait_exit = |child: &mut std::process::Child| {
        let t0 = Instant::now();
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                return (status, t0.elapsed());
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "no exit after the signal"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    };
    // Packing ~50 000 grains takes minutes.
    let mut pack = Command::new(&exe)
        .args([
            "pack",
            "--width",
            "0.05",
            "--height",
            "0.05",
            "--d-mean",
            "2e-4",
            "--threads",
            "1",
            "--out",
        ])
        .arg(dir.path().join("big.csv"))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(pack.id() as libc::pid_t, libc::SIGINT) };
    let (status, waited) = wait_exit(&mut pack);
    let mut err = String::new();
    std::io::Read::read_to_string(pack.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(waited < Duration::from_secs(3), "{waited:?}");
    assert!(err.contains("while generating the assembly"), "{err}");
    assert!(!dir.path().join("big.csv").exists());

    // Steps of ~1 s: 470 000 DEM substeps each (refused without --force).
    let sc = small_in(
        dir.path(),
        "long.toml",
        &[
            ("[grains]", "[grains]\ndt_fraction = 5e-6"),
            ("duration_s = 5.0", "steps = 50"),
            (
                "time_series = { every_s = 0.02 }",
                "time_series = { every_steps = 1 }",
            ),
        ],
    );
    let out = dir.path().join("long");
    let mut run = Command::new(&exe)
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .args(["-q", "--force", "--threads", "1"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Rows of steps 0, 1 and 2 written: step 3 is under way; signal well inside it.
    let t0 = Instant::now();
    loop {
        let rows = std::fs::read_to_string(out.join("time_series.csv"))
            .map_or(0, |t| t.lines().count().saturating_sub(1));
        if rows >= 3 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(10));
    }
    let step_wall = t0.elapsed();
    std::thread::sleep(Duration::from_millis(700));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(run.id() as libc::pid_t, libc::SIGINT) };
    let (status, waited) = wait_exit(&mut run);
    let mut err = String::new();
    std::io::Read::read_to_string(run.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    let status_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("status.json")).unwrap()).unwrap();
    assert_eq!(status_json["outcome"], "stopped", "{status_json}");
    let at = status_json["step"].as_u64().unwrap();
    // Stopped inside the step (not after finishing it), unless the machine ran the whole
    // step in the 0.7 s the test waited.
    assert!(at >= 2, "{status_json}");
    assert!(
        waited < Duration::from_secs(1) || step_wall < Duration::from_secs(1),
        "{waited:?}"
    );
    assert!(err.contains(&format!("stopped at step {at}")), "{err}");
    erosim()
        .arg("resume")
        .arg(&out)
        .args(["-q", "--force", "--stop-at-step"])
        .arg((at + 1).to_string())
        .assert()
        .success()
        .stderr(predicate::str::contains(format!(
            "stopped at step {}",
            at + 1
        )));
    // Without --force the resume is refused as the run was.
    erosim().arg("resume").arg(&out).assert().code(2);
}

/// A full disk (here a file-size limit, `ulimit -f`) names the file and leaves only whole
/// rows in the time series; stdout to /dev/full is an I/O error (exit 4), not a panic.
#[test]
fn output_errors_name_the_file_and_leave_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let sc = tiny_in(
        dir.path(),
        &[
            ("steps = 300", "steps = 20000"),
            (
                "time_series = { every_steps = 20 }",
                "time_series = { every_steps = 1 }",
            ),
            ("vtk = { every_steps = 150 }", "vtk = { enabled = false }"),
            (
                "png = { every_steps = 150 }",
                "png = { enabled = false }\ncheckpoint = { enabled = false }",
            ),
        ],
    );
    let out = dir.path().join("out");
    let exe = assert_cmd::cargo::cargo_bin("erosim");
    // 64 blocks of 512 bytes; SIGXFSZ ignored, so a write past the limit fails (EFBIG).
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 64; exec '{}' run '{}' --out '{}' -q",
            exe.display(),
            sc.display(),
            out.display()
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(err.contains("time_series.csv"), "{err}");
    let text = std::fs::read_to_string(out.join("time_series.csv")).unwrap();
    assert!(text.ends_with('\n'));
    let width = text.lines().next().unwrap().split(',').count();
    assert!(text.lines().count() > 10);
    assert!(text.lines().all(|l| l.split(',').count() == width));
    let status: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("status.json")).unwrap()).unwrap();
    assert_eq!(status["outcome"], "failed");
    assert!(!out.join("summary.json").exists());

    let full = std::fs::File::create("/dev/full").unwrap();
    let o = Command::new(&exe)
        .arg("check")
        .arg(&sc)
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write to standard output"));
}

/// A full standard error (progress lines, the error message) panicked in `eprintln!` (exit
/// 101); it now loses the messages, not the run: a run finishes with its outputs (exit 0),
/// a bad scenario still exits 2.
#[test]
fn a_full_standard_error_loses_messages_not_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sc = tiny_in(dir.path(), &[]);
    let out = dir.path().join("out");
    let exe = assert_cmd::cargo::cargo_bin("erosim");
    let full = || std::fs::File::create("/dev/full").unwrap();
    let o = Command::new(&exe)
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(out.join("summary.json").exists());
    let o = Command::new(&exe)
        .arg("run")
        .arg(dir.path().join("missing.toml"))
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// The same key in two `[[vary]]` lists (or in `set` and a list): campaign.csv reported a
/// value other than the one run. Now refused, naming the key and both places (exit 2).
#[test]
fn campaign_keys_set_twice_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (text, place) in [
        (
            "[[vary]]\nkeys = [\"boundaries.left.pressure_pa\"]\nvalues = [0.1]\n[[vary]]\nkeys = [\"boundaries.left.pressure_pa\"]\nvalues = [0.2]\n",
            "`[[vary]]` entry 1 and again in `[[vary]]` entry 2",
        ),
        (
            "set = { \"boundaries.left.pressure_pa\" = 0.3 }\n[[vary]]\nkeys = [\"boundaries.left.pressure_pa\"]\nvalues = [0.2]\n",
            "`set` and again in `[[vary]]` entry 1",
        ),
    ] {
        let path = dir.path().join("c.toml");
        std::fs::write(&path, format!("name = \"c\"\nbase = \"default\"\n{text}")).unwrap();
        erosim()
            .current_dir(root())
            .arg("campaign")
            .arg(&path)
            .assert()
            .code(2)
            .stderr(predicate::str::contains("boundaries.left.pressure_pa").and(predicate::str::contains(place)));
    }
}

/// `lab` accepted an empty or header-only file, inf gradients, porosity 0 or 1.5, negative
/// conductivities and rates, and both area and diameter; `lab fit` dropped NaN rows,
/// printed "R² = 1.0000" from 2 points, fitted identical rows to "± NaN", and exited 0
/// with null fits on 1 row or all-zero rates. Each is now an error naming the row, the
/// column and the value, or how many rows a law needs.
#[test]
fn lab_inputs_and_fits_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let header = "name,kind,length_m,area_m2,diameter_m,porosity,gradient,head_loss_m,flow_rate_m3_s,conductivity_m_s,erosion_rate_kg_s,hole_area_m2,hole_diameter_m\n";
    let good = "a,seepage,0.05,,0.05,0.33,8,,,5e-6,0.9e-6,,\n";
    for (text, message) in [
        (String::new(), "the file is empty".to_string()),
        (header.to_string(), "a header but no rows".into()),
        (
            format!("{header}{}", good.replace(",8,", ",inf,")),
            "row 1, column `gradient`: `inf` must be a finite number".into(),
        ),
        (
            format!("{header}{}", good.replace("0.33", "0")),
            "row 1, column `porosity`: 0 must lie in (0, 1)".into(),
        ),
        (
            format!("{header}{}", good.replace("0.33", "1.5")),
            "column `porosity`: 1.5".into(),
        ),
        (
            format!("{header}{}", good.replace("5e-6", "-5e-6")),
            "column `conductivity_m_s`: -0.000005 must be > 0".into(),
        ),
        (
            format!("{header}{}", good.replace("0.9e-6", "-1")),
            "column `erosion_rate_kg_s`: -1 must be ≥ 0".into(),
        ),
        (
            format!("{header}{}", good.replace(",,0.05,", ",0.002,0.05,")),
            "give either `area_m2` or `diameter_m`, not both".into(),
        ),
    ] {
        let path = dir.path().join("tests.csv");
        std::fs::write(&path, text).unwrap();
        erosim()
            .arg("lab")
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out"))
            .assert()
            .code(2)
            .stderr(predicate::str::contains(message));
    }
    let fit = |rows: &str| {
        let path = dir.path().join("series.csv");
        std::fs::write(&path, format!("flow_power_w,erosion_rate_kg_s\n{rows}")).unwrap();
        erosim()
            .args(["lab", "fit"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("fit"))
            .assert()
    };
    fit("0.1,1e-4\nNaN,2e-4\n0.3,3e-4\n0.4,4e-4\n")
        .code(2)
        .stderr(predicate::str::contains(
            "row 2, column `flow_power_w`: `NaN` must be a finite number",
        ));
    for rows in [
        "0.1,1e-4\n0.2,2e-4\n",
        "0.1,1e-4\n",
        "0.1,0\n0.2,0\n0.3,0\n",
        "0.2,1e-4\n0.2,1e-4\n0.2,1e-4\n",
    ] {
        fit(rows).code(2).stderr(predicate::str::contains(
            "needs at least 3 such rows at distinct flow powers",
        ));
    }
    // Three distinct eroding points: the linear law, and the power law said to need four.
    fit("0.0,0\n0.1,1e-4\n0.2,3e-4\n0.3,5e-4\n")
        .success()
        .stdout(predicate::str::contains("linear with threshold"))
        .stderr(predicate::str::contains("power law not fitted: it needs 4"));
}

/// `analyze` accepted unfinished runs without a word, corrupt summaries, NaN times,
/// fluid-only runs and the same folder twice: now it refuses a folder given twice, skips
/// unusable ones with a warning saying why, and says which runs are left out of the fits.
#[test]
fn analyze_skips_unusable_runs_and_refuses_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let short = small_in(
        dir.path(),
        "short.toml",
        &[("duration_s = 5.0", "duration_s = 0.1")],
    );
    let finished = dir.path().join("finished");
    run_quiet(&short, &finished, &[]).success();
    let stopped = dir.path().join("stopped");
    erosim()
        .arg("run")
        .arg(&short)
        .arg("--out")
        .arg(&stopped)
        .args(["-q", "--stop-at-step", "200"])
        .assert()
        .success();
    let fluid = dir.path().join("fluid");
    erosim()
        .arg("run")
        .arg(tiny_in(dir.path(), &[]))
        .arg("--out")
        .arg(&fluid)
        .arg("-q")
        .assert()
        .success();
    let corrupt = dir.path().join("corrupt");
    run_quiet(&short, &corrupt, &[]).success();
    std::fs::write(corrupt.join("summary.json"), "{ not json").unwrap();
    let nan_times = dir.path().join("nan_times");
    run_quiet(&short, &nan_times, &[]).success();
    let ts = std::fs::read_to_string(nan_times.join("time_series.csv")).unwrap();
    let mut lines: Vec<String> = ts.lines().map(String::from).collect();
    let cells: Vec<&str> = lines[3].split(',').collect();
    lines[3] = std::iter::once("NaN")
        .chain(cells[1..].iter().copied())
        .collect::<Vec<_>>()
        .join(",");
    std::fs::write(nan_times.join("time_series.csv"), lines.join("\n") + "\n").unwrap();
    let out = dir.path().join("analysis");
    erosim()
        .arg("analyze")
        .arg(&finished)
        .arg(dir.path().join("finished/."))
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("are the same run folder"));
    erosim()
        .arg("analyze")
        .args([
            &finished,
            &stopped,
            &fluid,
            &corrupt,
            &nan_times,
            &dir.path().join("nothing"),
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(
            predicate::str::contains("fluid skipped: a run without grains")
                .and(predicate::str::contains(
                    "corrupt skipped: it finished, but its summary.json",
                ))
                .and(predicate::str::contains(
                    "nan_times skipped: its time_series.csv has missing, non-finite",
                ))
                .and(predicate::str::contains("nothing skipped: no run here"))
                .and(predicate::str::contains(
                    "outcome `stopped`: listed with it, left out of the fits",
                )),
        )
        // Issue 21: a missing law says what it needs and what it has.
        .stdout(predicate::str::contains(
            "no flow-power law: needs ≥ 4 finished runs, ≥ 3 of them eroding; C/d = 0.506 has 1 finished",
        ));
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
    erosim()
        .arg("analyze")
        .arg(&fluid)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("none of the 1 folder(s)"));
}
