"""Tests of the Python API (docs/python.md), run by .ci/run after `pip install .`.

The CLI they compare with is EROSIM_CLI (set by .ci/run), else target/release/erosim.
"""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import erosim

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "scenarios" / "hole_erosion_small.toml"
TINY = ROOT / "scenarios" / "ci" / "tiny.toml"


def cli() -> str:
    exe = os.environ.get("EROSIM_CLI") or str(ROOT / "target" / "release" / "erosim")
    if not Path(exe).exists():
        if "EROSIM_CLI" in os.environ:
            pytest.fail(f"EROSIM_CLI={exe} does not exist")
        pytest.skip(f"no erosim CLI at {exe} (build it with cargo build --release)")
    return exe


def test_run_with_an_override_writes_the_cli_time_series(tmp_path):
    # The goal of issue 31: erosim.run with overrides={"run.duration_s": 0.2} on the small
    # default writes a time_series.csv byte-identical to the CLI's on the same scenario.
    text = SMALL.read_text()
    lines = [
        "duration_s = 0.2" if line.startswith("duration_s =") else line
        for line in text.splitlines()
    ]
    assert "duration_s = 0.2" in lines
    edited = tmp_path / "small_02.toml"
    edited.write_text("\n".join(lines) + "\n")
    subprocess.run(
        [cli(), "run", str(edited), "--out", str(tmp_path / "cli"), "-q"], check=True
    )
    r = erosim.run(SMALL, out=tmp_path / "py", overrides={"run.duration_s": 0.2})
    a = (tmp_path / "cli" / "time_series.csv").read_bytes()
    b = (Path(r.dir) / "time_series.csv").read_bytes()
    assert a == b
    ts = r.time_series()
    assert ts["time_s"][-1] == pytest.approx(0.2, abs=2 * r.summary["dt_s"] if "dt_s" in r.summary else 2e-3)
    assert set(ts) >= {"time_s", "eroded_fraction", "max_mach"}
    assert all(len(v) == len(ts["time_s"]) for v in ts.values())


def test_check_gives_the_derived_numbers():
    d = erosim.check(TINY)
    assert d["nx"] > 0 and d["ny"] > 0 and d["steps"] > 0
    d2 = erosim.check(TINY, overrides={"run.steps": 7})
    assert d2["steps"] == 7


def test_a_bad_value_raises_scenario_error_with_the_cli_message(tmp_path):
    with pytest.raises(erosim.ScenarioError) as err:
        erosim.check(TINY, overrides={"numerics.tau": 0.4})
    assert isinstance(err.value, ValueError)
    msg = str(err.value)
    assert "numerics.tau" in msg and "0.4" in msg
    # The CLI says the same about the same file.
    bad = tmp_path / "bad.toml"
    text = TINY.read_text()
    assert "tau = 0.9" in text
    bad.write_text(text.replace("tau = 0.9", "tau = 0.4", 1))
    o = subprocess.run([cli(), "check", str(bad)], capture_output=True, text=True)
    assert o.returncode == 2
    assert msg.split(": ", 1)[-1] in o.stderr
    with pytest.raises(erosim.ScenarioError):
        erosim.check(TINY, overrides={"run..steps": 1})
    with pytest.raises(erosim.ScenarioError):
        erosim.check(TINY, overrides={"run.steps": object()})


def test_simulation_hands_out_fields_and_grains_in_si():
    s = erosim.Simulation.from_file(SMALL, overrides={"run.duration_s": 0.05})
    d = s.derived()
    nx, ny = d["nx"], d["ny"]
    s.step(150)
    assert s.steps == 150
    assert s.time == pytest.approx(150 * s.dt, rel=1e-12)
    f = s.fluid()
    assert f["density"].shape == (ny, nx)
    assert f["velocity"].shape == (ny, nx, 2)
    assert f["pressure"].shape == (ny, nx) and f["solid"].dtype == bool
    fluid = ~f["solid"]
    assert 0 < fluid.mean() < 1
    # SI: water near 1000 kg/m³, compressed by p/c_s² (the weakly compressible lattice,
    # c_s = h/(√3 Δt)), the gauge pressure finite in the fluid and NaN in solids.
    rho, p = f["density"][fluid], f["pressure"][fluid]
    assert np.all(np.abs(rho / 1000.0 - 1.0) < 0.01)
    h = f["x"][1] - f["x"][0]
    cs2 = h * h / (3.0 * s.dt * s.dt)
    assert np.allclose((rho - 1000.0) * cs2, p, rtol=1e-9, atol=1e-12 * cs2 * 1000.0)
    assert np.all(np.isfinite(p))
    assert np.all(np.isnan(f["pressure"][f["solid"]]))
    assert f["x"].shape == (nx,) and f["y"].shape == (ny,)
    g = s.grains()
    n = len(g["x"])
    assert n > 0 and all(len(v) == n for v in g.values())
    assert np.all(g["r"] > 1e-5) and np.all(g["r"] < 1e-3)  # m
    assert g["id"].dtype == np.uint32 and g["fixed"].dtype == bool


def test_stepping_in_chunks_gives_the_same_state():
    a = erosim.Simulation.from_file(TINY)
    b = erosim.Simulation.from_file(TINY)
    a.step(120)
    for _ in range(4):
        b.step(30)
    fa, fb = a.fluid(), b.fluid()
    for k in ("density", "velocity"):
        assert np.array_equal(fa[k], fb[k])
    ga, gb = a.grains(), b.grains()
    for k in ga:
        assert np.array_equal(ga[k], gb[k], equal_nan=True)


def test_checkpoint_and_resume_continue_exactly(tmp_path):
    a = erosim.Simulation.from_file(SMALL, overrides={"run.duration_s": 0.05})
    a.step(60)
    a.checkpoint(tmp_path / "state.bin")
    b = erosim.Simulation.resume(tmp_path / "state.bin", base=SMALL.parent)
    assert b.steps == 60 and b.time == a.time
    a.step(40)
    b.step(40)
    fa, fb = a.fluid(), b.fluid()
    assert np.array_equal(fa["velocity"], fb["velocity"])
    for k, v in a.grains().items():
        assert np.array_equal(v, b.grains()[k])
    # A damaged checkpoint is refused with the CLI's message, not resumed.
    (tmp_path / "cut.bin").write_bytes((tmp_path / "state.bin").read_bytes()[:-10])
    with pytest.raises(erosim.ErosimError) as err:
        erosim.Simulation.resume(tmp_path / "cut.bin")
    assert "checksum" in str(err.value)


def test_bonds_are_the_runs_bonds(tmp_path):
    s = erosim.Simulation.from_file(SMALL)
    bonds = s.bonds()
    n = len(bonds["a"])
    assert n > 0 and len(bonds["b"]) == n and bonds["wall"].dtype == bool
    assert np.all(bonds["b"][bonds["wall"]] == -1)
    ids = set(s.grains()["id"].tolist())
    assert set(bonds["a"].tolist()) <= ids
    r = erosim.run(SMALL, out=tmp_path / "r", overrides={"run.duration_s": 0.01})
    ts = r.time_series()
    assert ts["bonds"][0] == n
    assert ts["wall_bonds"][0] == bonds["wall"].sum()


def test_analyze_and_campaign_return_the_cli_tables(tmp_path):
    runs = []
    for k, c in enumerate([0.0506, 0.506]):
        runs.append(
            erosim.run(
                SMALL,
                out=tmp_path / f"run_{k}",
                overrides={"run.duration_s": 0.02, "grains.contact.cohesion_n_over_d_n_m": c},
            ).dir
        )
    t = erosim.analyze(runs, out=tmp_path / "analysis")
    assert list(t["runs"]["run"]) and len(t["runs"]["run"]) == 2
    assert "per_cohesion" in t["laws"]
    # A campaign of the same two runs: the same table as `erosim campaign` writes.
    camp = tmp_path / "c.toml"
    camp.write_text(
        f'name = "py"\nout = "{tmp_path / "camp"}"\nbase = "{SMALL}"\n'
        'set = { "run.duration_s" = 0.02 }\n[[vary]]\nkeys = ["grains.contact.cohesion_n_over_d_n_m"]\nvalues = [0.0506, 0.506]\n'
    )
    c = erosim.campaign(camp)
    assert Path(c["dir"]) == tmp_path / "camp"
    assert len(c["runs"]["run"]) == 2 and all(c["runs"]["outcome"] == "finished")
    with pytest.raises(erosim.ScenarioError):
        erosim.analyze([tmp_path / "nothing_here"], out=tmp_path / "a2")


def test_sample_is_the_row_a_run_writes(tmp_path):
    r = erosim.run(SMALL, out=tmp_path / "r", overrides={"run.duration_s": 0.1})
    ts = r.time_series()
    k = len(ts["step"]) // 2
    step = int(ts["step"][k])
    s = erosim.Simulation.from_file(SMALL, overrides={"run.duration_s": 0.1})
    s.step(step)
    row = s.sample()
    assert list(row) == list(ts)
    for name, v in row.items():
        assert v == ts[name][k] or (np.isnan(v) and np.isnan(ts[name][k])), name


def test_the_engine_coupling_runs_through_the_same_api():
    # `grains.coupling_model = "yade_lbm"` (the paper's engine): the solver mirrors the
    # engine's state, so fields and grains come out as with erosim's own model; the disc
    # interiors are fluid there, only their one-node shells are solid.
    over = {
        "run.duration_s": 0.02,
        "grains.coupling_model": "yade_lbm",
        "numerics.collision": "bgk",
        "numerics.precision": "f64",
    }
    engine = erosim.Simulation.from_file(SMALL, overrides=over)
    own = erosim.Simulation.from_file(
        SMALL, overrides={k: v for k, v in over.items() if k != "grains.coupling_model"}
    )
    for s in (engine, own):
        s.step(60)
        assert s.steps == 60
    fe, fo = engine.fluid(), own.fluid()
    assert fe["density"].shape == fo["density"].shape
    assert 0 < fe["solid"].mean() < fo["solid"].mean()
    fluid = ~fe["solid"]
    assert np.all(np.abs(fe["density"][fluid] / 1000.0 - 1.0) < 0.01)
    assert engine.sample()["bonds"] == own.sample()["bonds"]
    # Refused where the engine has no counterpart, naming the key.
    with pytest.raises(erosim.ScenarioError, match="numerics.collision"):
        erosim.Simulation.from_file(
            SMALL, overrides={**over, "numerics.collision": "trt"}
        )
