#!/usr/bin/env python3
"""Which grains moved, by the number of bonds they started with: the bond graph read off the
first `grains.csv` sample (pairs closer than grains.bond_gap_over_d × d_mean, the bottom
and top walls at y = 0 and the domain height), then, at each time asked, how many grains
of each bond count moved by more than 0.01 d_mean and how their rotation compares with
rolling without slip (θ r against the displacement).

    python3 scripts/bond_graph.py RUN_DIR [--times 1,3,5]

Prints, per bond count: grains, moved, and the median of |Δθ| r / |Δx| over the moved ones
(1: rolling without slip on a neighbour; 0: sliding or translation without rotation).
"""
import argparse
import pathlib
import tomllib

import numpy as np
import pandas as pd


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--times", default="1,3,5")
    a = ap.parse_args()
    run = pathlib.Path(a.run)
    sc = tomllib.loads((run / "scenario.toml").read_text())
    g = sc["grains"]
    dm = g["assembly"].get("d_mean_m", 4.72e-4)
    gap_max = g.get("bond_gap_over_d", 1e-3) * dm
    height = sc["domain"]["height_m"]
    df = pd.read_csv(run / "grains.csv")
    t0 = df[df.time_s == df.time_s.min()].set_index("id")
    free = t0[t0.fixed == 0]
    x, y, r = t0.x_m.values, t0.y_m.values, t0.radius_m.values
    ids = t0.index.values
    bonds = dict.fromkeys(free.index, 0)
    for i in range(len(ids)):
        d = np.hypot(x - x[i], y - y[i]) - r - r[i]
        for j in np.nonzero((d < gap_max) & (np.arange(len(ids)) > i))[0]:
            for k in (ids[i], ids[j]):
                if k in bonds:
                    bonds[k] += 1
        for wall_gap in (y[i] - r[i], height - y[i] - r[i]):
            if wall_gap < gap_max and ids[i] in bonds:
                bonds[ids[i]] += 1
    nb = pd.Series(bonds)
    print(f"# {run}: bond counts at the start:", dict(sorted(nb.value_counts().items())))
    for t in [float(s) for s in a.times.split(",")]:
        t1 = df[(df.time_s - t).abs() < 1e-3].set_index("id")
        if t1.empty:
            continue
        common = t1.index.intersection(free.index)
        dx = np.hypot(t1.x_m[common] - free.x_m[common], t1.y_m[common] - free.y_m[common])
        dth = (t1.theta_rad[common] - free.theta_rad[common]).abs()
        moved = dx > 0.01 * dm
        roll = (dth * free.radius_m[common] / dx)[moved]
        rows = []
        for n, grp in nb[common].groupby(nb[common]):
            m = moved[grp.index]
            rows.append((n, len(grp), int(m.sum()),
                         float(np.median(roll[m[m].index])) if m.any() else float("nan")))
        print(f"t = {t:g} s:  bonds grains moved  median(θr/Δx)")
        for n, cnt, mv, rr in rows:
            print(f"          {n:5d} {cnt:6d} {mv:5d}  {rr:.2f}")


if __name__ == "__main__":
    main()
