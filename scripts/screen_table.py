#!/usr/bin/env python3
"""Screening table of hole erosion runs: intact bonds over time, bonds broken near the hole
and in the bulk, and M_e/M_0 at the end, one row per run, from each run's time_series.csv.

    scripts/screen_table.py OUT_DIR [OUT_DIR ...] [--times 0.5,1,2,3,4,5] [--csv FILE]

OUT_DIR: a campaign folder (its run_* folders) or a run folder. Columns: the run, ΔP (Pa),
seed, `bonds0` (bonds at the start), `bonds@t` (intact bonds at the first sample at or
after t, s), `near`, `bulk` (broken_bonds_near_hole, broken_bonds_bulk at the last sample),
`Me/M0`, `eroded` (grains removed) and `t_end` (s) at the last sample.
"""
import argparse
import json
import pathlib

import pandas as pd


def runs_of(path):
    p = pathlib.Path(path)
    if (p / "time_series.csv").exists():
        return [p]
    return sorted(q for q in p.glob("run_*") if (q / "time_series.csv").exists())


def row(run, times):
    ts = pd.read_csv(run / "time_series.csv")
    sc = {}
    try:
        import tomllib

        sc = tomllib.loads((run / "scenario.toml").read_text())
    except Exception:
        pass
    g = sc.get("grains", {})
    r = {
        "run": f"{run.parent.name}/{run.name}",
        "dP_pa": sc.get("boundaries", {}).get("left", {}).get("pressure_pa"),
        "seed": g.get("assembly", {}).get("seed"),
        "bonds0": int(ts.bonds.iloc[0] + ts.broken_bonds.iloc[0]),
    }
    for t in times:
        at = ts[ts.time_s >= t - 1e-9]
        r[f"bonds@{t:g}"] = int(at.bonds.iloc[0]) if len(at) else None
    last = ts.iloc[-1]
    r["near"] = int(last.broken_bonds_near_hole)
    r["bulk"] = int(last.broken_bonds_bulk)
    r["Me/M0"] = round(float(last.eroded_fraction), 4)
    r["eroded"] = int(last.eroded_grains)
    r["t_end"] = round(float(last.time_s), 2)
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--times", default="0.5,1,2,3,4,5")
    ap.add_argument("--csv")
    a = ap.parse_args()
    times = [float(t) for t in a.times.split(",")]
    rows = [row(r, times) for d in a.dirs for r in runs_of(d)]
    df = pd.DataFrame(rows)
    print(df.to_string(index=False))
    if a.csv:
        df.to_csv(a.csv, index=False)


if __name__ == "__main__":
    main()
