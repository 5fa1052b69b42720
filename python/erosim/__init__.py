"""erosim from Python: run scenarios, step a simulation and read its fields and grains
as numpy arrays, in SI units (docs/python.md).

The same Rust library as the `erosim` command: a run through `erosim.run` writes the
files `erosim run` writes, byte for byte. Errors are exceptions carrying the CLI's
message: `ScenarioError` (a ValueError) for invalid input, `NumericalStop` for a run
stopped by its physics, `ErosimError` for the other failures, OSError for files.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any, Dict, Mapping, Optional

import numpy as np

from . import _core
from ._core import ErosimError, NumericalStop, ScenarioError

__all__ = [
    "run",
    "check",
    "campaign",
    "analyze",
    "read_table",
    "Run",
    "Simulation",
    "read_time_series",
    "ErosimError",
    "ScenarioError",
    "NumericalStop",
]


def _path(path) -> Optional[str]:
    return None if path is None else os.fspath(path)


def read_table(path, as_frame: bool = False):
    """Any CSV table erosim writes (runs.csv, ensembles.csv, ...) as a dict of column ->
    numpy array (float where every cell is a number or empty, str otherwise), or a
    pandas DataFrame with `as_frame=True`."""
    path = os.fspath(path)
    if as_frame:
        import pandas as pd

        return pd.read_csv(path)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out = {}
    for k, name in enumerate(header):
        cells = [r[k] if k < len(r) else "" for r in body]
        try:
            out[name] = np.array([float(c) if c != "" else np.nan for c in cells])
        except ValueError:
            out[name] = np.array(cells, dtype=str)
    return out


def read_time_series(path, as_frame: bool = False):
    """A `time_series.csv` as a dict of column -> float array (docs/outputs.md gives
    each column and its unit), or a pandas DataFrame with `as_frame=True`."""
    return read_table(path, as_frame)


def _tables(directory: str, as_frame: bool) -> Dict[str, Any]:
    d = Path(directory)
    out: Dict[str, Any] = {"dir": str(d)}
    for name in ("runs", "ensembles"):
        if (d / f"{name}.csv").exists():
            out[name] = read_table(d / f"{name}.csv", as_frame)
    if (d / "laws.json").exists():
        out["laws"] = json.loads((d / "laws.json").read_text())
    return out


def campaign(
    path,
    threads_per_run: Optional[int] = None,
    runs_at_once: Optional[int] = None,
    quiet: bool = True,
    force: bool = False,
    as_frame: bool = False,
) -> Dict[str, Any]:
    """Runs a campaign file as `erosim campaign` does (resumable: finished runs are kept)
    and returns its tables: {"dir", "runs" (runs.csv), "ensembles" (ensembles.csv),
    "laws" (laws.json)}, tables as dicts of arrays or DataFrames (`as_frame=True`)."""
    args = ["campaign", os.fspath(path)]
    if threads_per_run is not None:
        args += ["--threads-per-run", str(threads_per_run)]
    if runs_at_once is not None:
        args += ["--runs-at-once", str(runs_at_once)]
    if quiet:
        args.append("-q")
    if force:
        args.append("--force")
    _core.cli(args)
    return _tables(_core.campaign_out(os.fspath(path)), as_frame)


def analyze(dirs, out="out/analysis", as_frame: bool = False) -> Dict[str, Any]:
    """`erosim analyze` of run folders `dirs`: the table over runs and the fitted laws
    written to `out`, returned as for `campaign`."""
    _core.cli(["analyze", *[os.fspath(d) for d in dirs], "--out", os.fspath(out)])
    return _tables(os.fspath(out), as_frame)


class Run:
    """A finished run: its folder `dir`, `summary` (summary.json as a dict) and
    `time_series()`."""

    def __init__(self, directory: str):
        self.dir = directory
        with open(os.path.join(directory, "summary.json")) as f:
            self.summary: Dict[str, Any] = json.load(f)

    def time_series(self, as_frame: bool = False):
        """time_series.csv: dict of column -> numpy array (or a DataFrame)."""
        return read_time_series(os.path.join(self.dir, "time_series.csv"), as_frame)

    def __repr__(self) -> str:
        return f"erosim.Run({self.dir!r})"


def run(
    path=None,
    out=None,
    overrides: Optional[Mapping[str, Any]] = None,
    threads: Optional[int] = None,
    quiet: bool = True,
    overwrite: bool = False,
    force: bool = False,
) -> Run:
    """Runs a scenario as `erosim run` does (the built-in default without `path`), each
    entry of `overrides` setting one scenario key by its dotted path
    ({"run.duration_s": 0.2}); writes into `out` (default out/<file name>). Returns the
    `Run`."""
    d = _core.run(
        _path(path),
        _path(out),
        dict(overrides) if overrides else None,
        threads,
        quiet,
        overwrite,
        force,
    )
    return Run(d)


def check(path=None, overrides: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """The derived numbers of a scenario (`erosim check`: lattice, time step, steps,
    Reynolds and Mach estimates, ...), as a dict; raises ScenarioError for invalid
    input."""
    return json.loads(_core.check_json(_path(path), dict(overrides) if overrides else None))


class Simulation:
    """A simulation stepped from Python. `Simulation.from_file(path, overrides=...,
    threads=N)`; `.step(n)`, `.time` (s), `.steps`, `.fluid()`, `.grains()`, `.bonds()`,
    `.sample()`,
    `.checkpoint(path)`, `Simulation.resume(path)`."""

    def __init__(self, inner):
        self._sim = inner

    @classmethod
    def from_file(cls, path=None, overrides: Optional[Mapping[str, Any]] = None, threads=None):
        return cls(
            _core.Simulation.from_file(
                _path(path), dict(overrides) if overrides else None, threads
            )
        )

    def step(self, n: int = 1) -> None:
        """Advances n steps (GIL released; Ctrl-C stops between chunks of 100 steps)."""
        self._sim.step(n)

    @property
    def time(self) -> float:
        return self._sim.time

    @property
    def steps(self) -> int:
        return self._sim.steps

    @property
    def dt(self) -> float:
        return self._sim.dt

    def derived(self) -> Dict[str, Any]:
        """The derived numbers of its scenario, as `erosim.check` gives them."""
        return json.loads(self._sim.derived_json())

    def fluid(self) -> Dict[str, np.ndarray]:
        """The fluid now, SI, arrays indexed [j, i] (row j = y): `density` (ny, nx) kg/m³,
        `velocity` (ny, nx, 2) m/s, `pressure` (ny, nx) Pa gauge (NaN in solids),
        `solid` (ny, nx) bool; `x`, `y` (m) the node coordinates. Read-only views of one
        copy of the fields."""
        raw = self._sim.fluid_raw()
        nx, ny = raw["nx"], raw["ny"]
        f64 = np.dtype("<f8")
        h = raw["spacing_m"]
        x0, y0 = raw["first_node_m"]
        return {
            "density": np.frombuffer(raw["density"], f64).reshape(ny, nx),
            "velocity": np.frombuffer(raw["velocity"], f64).reshape(ny, nx, 2),
            "pressure": np.frombuffer(raw["pressure"], f64).reshape(ny, nx),
            "solid": np.frombuffer(raw["solid"], np.uint8).reshape(ny, nx).view(bool),
            "x": x0 + h * np.arange(nx),
            "y": y0 + h * np.arange(ny),
        }

    def grains(self) -> Dict[str, np.ndarray]:
        """The grains now, SI, one array per column: `id`, `x`, `y` (m), `vx`, `vy`
        (m/s), `omega` (rad/s), `r` (m), `fx`, `fy` (N/m, the total force of the last
        evaluation), `torque` (N), `hydro_fx`, `hydro_fy` (N/m, the fluid's force),
        `fixed` (bool). Empty without grains."""
        raw = self._sim.grains_raw()
        out: Dict[str, np.ndarray] = {}
        for k, v in raw.items():
            if k == "id":
                out[k] = np.frombuffer(v, np.dtype("<u4"))
            elif k == "fixed":
                out[k] = np.frombuffer(v, np.uint8).view(bool)
            else:
                out[k] = np.frombuffer(v, np.dtype("<f8"))
        return out

    def sample(self) -> Dict[str, float]:
        """The time-series row of the present state, {column: value}, as a run writes it
        at a sample (docs/outputs.md gives each column and its unit)."""
        return dict(self._sim.sample())

    def bonds(self) -> Dict[str, np.ndarray]:
        """The intact bonds now: `a`, `b` (grain ids; b = -1 for a bond to a wall), `wall`
        (bool). A bond that broke is gone from the list (its grains may still touch)."""
        raw = self._sim.bonds_raw()
        return {
            "a": np.frombuffer(raw["a"], np.dtype("<i8")),
            "b": np.frombuffer(raw["b"], np.dtype("<i8")),
            "wall": np.frombuffer(raw["wall"], np.uint8).view(bool),
        }

    def checkpoint(self, path) -> None:
        """Writes the state to `path` (the format of a run's checkpoint.bin, written
        atomically, with its checksum and the resolved scenario)."""
        self._sim.checkpoint(os.fspath(path))

    @classmethod
    def resume(cls, path, base=None, threads=None) -> "Simulation":
        """The simulation a checkpoint holds (`checkpoint()`'s or a run's checkpoint.bin),
        rebuilt from the scenario saved in it (relative data paths from `base`, default the
        working folder) and restored exactly: stepping on gives the same numbers as never
        stopping."""
        return cls(_core.Simulation.resume(os.fspath(path), _path(base), threads))

    def __repr__(self) -> str:
        return f"erosim.Simulation(steps={self.steps}, time={self.time:.6g} s)"
