#!/usr/bin/env python3
"""Where the skeleton's kinetic energy sits: translational against rotational, near the
hole against the bulk, at each `grains.csv` sample of a run (output.grains on).

    python3 scripts/skeleton_energy.py RUN_DIR [RUN_DIR ...]

Near the hole: centre within 2 d_mean of the initial hole band (scenario's
grains.assembly.remove_band), as the breakage diagnostics count "near" (docs/outputs.md).
Energies in J/m (per metre of depth): ½ m v², ½ I ω² with m = ρ_s π r², I = ½ m r².
Prints one table per run; with --csv writes RUN_DIR/skeleton_energy.csv.
"""
import sys, csv, math, tomllib, pathlib
import numpy as np

def analyse(run):
    run = pathlib.Path(run)
    sc = tomllib.loads((run / "scenario.toml").read_text())
    g = sc["grains"]; a = g["assembly"]
    rho = g.get("density_kg_m3", 2600.0)
    band = a.get("remove_band", {"y_m": 0.0, "width_m": 0.0})
    y0, half = band["y_m"] + a.get("y_m", 0.0), 0.5 * band["width_m"]
    dm = a.get("d_mean_m", 4.72e-4)
    cols = None; rows = {}
    with open(run / "grains.csv") as f:
        r = csv.reader(f); head = next(r); ix = {k: i for i, k in enumerate(head)}
        data = np.array([[float(v) for v in row] for row in r])
    t = data[:, ix["time_s"]]
    out = []
    for ti in np.unique(t):
        d = data[t == ti]
        free = d[:, ix["fixed"]] == 0
        d = d[free]
        rr = d[:, ix["radius_m"]]; m = rho * math.pi * rr**2
        v2 = d[:, ix["vx_m_s"]]**2 + d[:, ix["vy_m_s"]]**2
        w = d[:, ix["omega_rad_s"]]
        kt = 0.5 * m * v2; kr = 0.25 * m * rr**2 * w**2
        near = np.abs(d[:, ix["y_m"]] - y0) < half + 2 * dm
        out.append((ti, near.sum(), (~near).sum(), kt[near].sum(), kr[near].sum(), kt[~near].sum(), kr[~near].sum(),
                    np.sqrt(np.mean(w[~near]**2)), np.sqrt(np.mean(v2[~near]))))
    return out

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    for run in args:
        out = analyse(run)
        print(f"# {run}")
        print("time_s  n_near n_bulk  KEt_near   KEr_near   KEt_bulk   KEr_bulk  (J/m)  rms_w_bulk(rad/s) rms_v_bulk(m/s)")
        for o in out:
            print(f"{o[0]:6.2f} {o[1]:6d} {o[2]:6d}  {o[3]:.3e}  {o[4]:.3e}  {o[5]:.3e}  {o[6]:.3e}  {o[7]:.3e} {o[8]:.3e}")
        if "--csv" in sys.argv:
            with open(pathlib.Path(run) / "skeleton_energy.csv", "w") as f:
                f.write("time_s,grains_near,grains_bulk,kinetic_translational_near_j_m,kinetic_rotational_near_j_m,kinetic_translational_bulk_j_m,kinetic_rotational_bulk_j_m,rms_omega_bulk_rad_s,rms_speed_bulk_m_s\n")
                for o in out:
                    f.write(",".join(str(x) for x in o) + "\n")
