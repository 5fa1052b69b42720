"""lbmpy's generated AA kernel on erosim's bare benchmark box (docs/performance.md,
"The bare step against lbmpy"): D2Q9 BGK (SRT) at τ = 0.76, periodic N × N, in-place AA
pattern, structure-of-arrays layout (fzyx), the kernel compiled by pystencils with its
default flags (-Ofast -march=native -fopenmp).

Usage: python scripts/bench_lbmpy.py PRECISION THREADS [N] [MODEL]
  PRECISION f64 | f32; MODEL c (compressible, erosim's equilibrium; default) | i
  (lbmpy's incompressible equilibrium: no 1/ρ).
Prints the best of 5 runs of 200 steps (MLUPS, million node updates per second), once with
lbmpy's periodicity handling (LBMPeriodicityHandling, the whole step) and once for the
kernel alone. Needs `pip install lbmpy==1.3.7` (not an erosim dependency).
"""

import sys
import time

import pystencils as ps
from lbmpy import LBMConfig, LBMOptimisation, LBStencil, Method, Stencil, create_lb_function
from lbmpy.advanced_streaming import LBMPeriodicityHandling, Timestep


def main():
    prec, threads = sys.argv[1], int(sys.argv[2])
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 1000
    model = sys.argv[4] if len(sys.argv) > 4 else "c"
    dtype = {"f64": "float64", "f32": "float32"}[prec]
    stencil = LBStencil(Stencil.D2Q9)
    dh = ps.create_data_handling(
        domain_size=(n, n), periodicity=True, default_target=ps.Target.CPU
    )
    pdfs = dh.add_array("pdfs", values_per_cell=9, dtype=dtype, layout="fzyx")
    dh.fill("pdfs", 1.0 / 9)
    config = ps.CreateKernelConfig(target=ps.Target.CPU, cpu_openmp=threads, data_type=dtype)
    kernels = {}
    for ts in (Timestep.EVEN, Timestep.ODD):
        lbm = LBMConfig(
            stencil=stencil,
            method=Method.SRT,
            relaxation_rate=1 / 0.76,
            streaming_pattern="aa",
            timestep=ts,
            compressible=model == "c",
        )
        opt = LBMOptimisation(symbolic_field=pdfs, cse_global=True)
        kernels[ts] = create_lb_function(lbm_config=lbm, lbm_optimisation=opt, config=config)
    periodicity = LBMPeriodicityHandling(stencil, dh, "pdfs", streaming_pattern="aa")
    array = dh.cpu_arrays["pdfs"]

    def step(i, whole):
        ts = Timestep.EVEN if i % 2 == 0 else Timestep.ODD
        kernels[ts](pdfs=array)
        if whole:
            periodicity(ts)

    for i in range(20):
        step(i, True)
    for whole in (True, False):
        best = 0.0
        for _ in range(5):
            steps = 200
            t = time.perf_counter()
            for i in range(steps):
                step(i, whole)
            best = max(best, n * n * steps / (time.perf_counter() - t) / 1e6)
        what = "whole step" if whole else "kernel alone"
        print(f"lbmpy 1.3.7 AA {model} {prec} {threads} thread(s) {n}x{n} {what}: {best:.0f} MLUPS")


if __name__ == "__main__":
    main()
