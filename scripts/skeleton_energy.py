#!/usr/bin/env python3
"""Where the skeleton's energy sits and where the fluid feeds it: the grains' translational
and rotational kinetic energy, and the fluid-to-grain power I_G, near the hole and in the
bulk, at each `grains.csv` sample of a run (output.grains on).

    python3 scripts/skeleton_energy.py RUN_DIR [RUN_DIR ...] [--csv]

Near the hole: centre within 2 d_mean of the initial hole band (the scenario's
grains.assembly.remove_band), as the breakage diagnostics count "near" (docs/outputs.md).
Per metre of depth: KE_t = Σ ½ m v², KE_r = Σ ½ I ω² (J/m; m = ρ_s π r², I = ½ m r²),
I_G = Σ F_h·v + T_h ω (W/m; F_h, T_h the hydrodynamic force and torque of the sample).
Prints one table per run; with --csv writes RUN_DIR/skeleton_energy.csv with the columns
time_s, grains_near, grains_bulk, then kinetic_translational_, kinetic_rotational_ (J/m)
and fluid_to_grain_power_ (W/m), each _near and _bulk.
"""
import math
import pathlib
import sys
import tomllib

import pandas as pd


def analyse(run):
    run = pathlib.Path(run)
    sc = tomllib.loads((run / "scenario.toml").read_text())
    g = sc["grains"]
    a = g["assembly"]
    band = a.get("remove_band", {"y_m": 0.0, "width_m": 0.0})
    y0, half = band["y_m"] + a.get("y_m", 0.0), 0.5 * band["width_m"]
    dm = a.get("d_mean_m", 4.72e-4)
    df = pd.read_csv(run / "grains.csv")
    df = df[df.fixed == 0].copy()
    m = g.get("density_kg_m3", 2600.0) * math.pi * df.radius_m**2
    df["kt"] = 0.5 * m * (df.vx_m_s**2 + df.vy_m_s**2)
    df["kr"] = 0.25 * m * df.radius_m**2 * df.omega_rad_s**2
    df["ig"] = (df.fx_hydro_n_m * df.vx_m_s + df.fy_hydro_n_m * df.vy_m_s
                + df.torque_hydro_n * df.omega_rad_s)
    df["region"] = (abs(df.y_m - y0) < half + 2 * dm).map({True: "near", False: "bulk"})
    t = df.pivot_table(index="time_s", columns="region", values=["kt", "kr", "ig"],
                       aggfunc="sum", fill_value=0.0)
    n = df.pivot_table(index="time_s", columns="region", values="id", aggfunc="count",
                       fill_value=0)
    out = pd.DataFrame({"grains_near": n.get("near", 0), "grains_bulk": n.get("bulk", 0)})
    for key, name in [("kt", "kinetic_translational"), ("kr", "kinetic_rotational"),
                      ("ig", "fluid_to_grain_power")]:
        for r in ["near", "bulk"]:
            out[f"{name}_{r}"] = t[key][r] if r in t[key] else 0.0
    return out


if __name__ == "__main__":
    for run in [a for a in sys.argv[1:] if not a.startswith("--")]:
        out = analyse(run)
        print(f"# {run}")
        print(out.to_string(float_format=lambda x: f"{x:.3e}"))
        if "--csv" in sys.argv:
            out.to_csv(pathlib.Path(run) / "skeleton_energy.csv")
