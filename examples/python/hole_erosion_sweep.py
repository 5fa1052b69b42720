"""Three cohesions of the small default hole erosion test for 1 s each, from Python
(docs/python.md), at ΔP = 0.5 Pa (the default's 0.1 Pa erodes nothing within 1 s): M_e/M_0
over time with the erosion rate fitted on each run's active stretch, and the velocity
field at the end of one run.

    python -m venv .venv && .venv/bin/pip install . matplotlib
    .venv/bin/python examples/python/hole_erosion_sweep.py      # writes out/python_sweep/

Each run takes about 5 s on 2 cores.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import erosim  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "hole_erosion_small.toml"
OUT = Path("out") / "python_sweep"
COHESIONS = [0.00506, 0.0152, 0.0506]  # C/d, N/m
# 0.5 Pa gives an estimated Ma of 0.22 (`erosim.check` refuses above numerics.max_mach).
LOAD = {"boundaries.left.pressure_pa": 0.5, "numerics.max_mach": 0.3}

runs = {}
for c in COHESIONS:
    runs[c] = erosim.run(
        SCENARIO,
        out=OUT / f"cd_{c}",
        overrides={
            "run.duration_s": 1.0,
            "grains.contact.cohesion_n_over_d_n_m": c,
            "grains.contact.cohesion_s_over_d_n_m": c,
            **LOAD,
        },
        overwrite=True,
    )

fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
for c, r in runs.items():
    ts = r.time_series()
    t, m = ts["time_s"], ts["eroded_fraction"]
    line = a.plot(t, m, label=f"C/d = {c} N/m")[0]
    # The rate: a straight line through the stretch from 10 % to 90 % of the final mass.
    if m[-1] > 0:
        on = (m >= 0.1 * m[-1]) & (m <= 0.9 * m[-1])
        if on.sum() >= 2:
            rate, m0 = np.polyfit(t[on], m[on], 1)
            a.plot(t[on], rate * t[on] + m0, "--", color=line.get_color())
            print(f"C/d = {c} N/m: dM_e/dt = {rate:.3g} M_0 per s, M_e/M_0 = {m[-1]:.3f} at 1 s")
a.set_xlabel("t (s)")
a.set_ylabel("M_e/M_0")
a.legend()

# The velocity field at 1 s of the weakest assembly: a simulation stepped from Python.
sim = erosim.Simulation.from_file(
    SCENARIO,
    overrides={
        "grains.contact.cohesion_n_over_d_n_m": COHESIONS[0],
        "grains.contact.cohesion_s_over_d_n_m": COHESIONS[0],
        **LOAD,
    },
)
sim.step(int(round(1.0 / sim.dt)))
f = sim.fluid()
speed = np.linalg.norm(f["velocity"], axis=2)
speed[f["solid"]] = np.nan
extent = [1e3 * f["x"][0], 1e3 * f["x"][-1], 1e3 * f["y"][0], 1e3 * f["y"][-1]]
im = b.imshow(speed, origin="lower", extent=extent, cmap="viridis")
fig.colorbar(im, ax=b, label="|u| (m/s)")
b.set_xlabel("x (mm)")
b.set_ylabel("y (mm)")
b.set_title(f"t = {sim.time:.3f} s, C/d = {COHESIONS[0]} N/m")
fig.tight_layout()
fig.savefig(OUT / "sweep.png", dpi=120)

print(f"figure: {OUT / 'sweep.png'}")
