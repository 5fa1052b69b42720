//! `erosim bench lbm | dem | coupled | energy`.

use super::{
    load, CollisionArg, CoupledBenchArgs, DemBenchArgs, EnergyBenchArgs, KernelArg, LbmBenchArgs,
};
use crate::bench::{run_lbm_bench, LbmBench};
use crate::lbm::{Collision, Kernel};
use crate::scenario::config::Precision;

/// [`crate::bench::run_coupled_bench`] for one storage type.
type CoupledBench = fn(
    usize,
    f64,
    f64,
    bool,
    usize,
    u64,
    crate::lbm::boundary::BoundaryScheme,
) -> anyhow::Result<crate::bench::CoupledBenchResult>;

pub(super) fn cmd_bench_coupled(a: CoupledBenchArgs) -> anyhow::Result<()> {
    if !(a.radius_ratio > 0.0 && a.radius_ratio <= 1.0) {
        anyhow::bail!("--radius-ratio {}: must lie in (0, 1]", a.radius_ratio);
    }
    if a.grains < 4 || a.cells_per_diameter.is_nan() || a.cells_per_diameter < 3.0 {
        anyhow::bail!(
            "--grains {} --cells-per-diameter {}: need ≥ 4 grains and ≥ 3 cells per diameter",
            a.grains,
            a.cells_per_diameter
        );
    }
    let threads = crate::threads::effective_threads(a.threads);
    let (bench, precision): (CoupledBench, &str) = match Precision::from(a.precision) {
        Precision::F64 => (crate::bench::run_coupled_bench::<f64>, "f64"),
        Precision::F32 => (crate::bench::run_coupled_bench::<f32>, "f32"),
    };
    let r = bench(
        a.grains,
        a.cells_per_diameter,
        a.radius_ratio,
        a.moving,
        threads,
        a.steps.max(1),
        a.boundary.into(),
    )?;
    let total = r.fluid_s + r.remap_s + r.forces_s + r.dem_s;
    let pct = |x: f64| 100.0 * x / total;
    outln!(
        "coupled ({}): {} links, {} nodes ({:.0} % solid, {:.2} links per node), {} {} grains, {} DEM substeps per step, {} thread(s), {} steps: {:.1} MLUPS (all nodes) = {:.0} % of the same channel without grains ({:.1} MLUPS); time: fluid {:.0} %, remap {:.0} %, forces {:.0} %, DEM {:.0} %; median fluid stage {:.3} ms per step = {:.2}× the bare step's median ({:.3} ms)",
        precision, clap::ValueEnum::to_possible_value(&a.boundary).map_or_else(String::new, |v| v.get_name().to_string()), r.nodes, 100.0 * r.solid_fraction, r.links_per_node, r.grains, if a.moving { "moving" } else { "fixed" }, r.substeps, threads, a.steps, r.mlups, 100.0 * r.mlups / r.bare_mlups, r.bare_mlups, pct(r.fluid_s), pct(r.remap_s), pct(r.forces_s), pct(r.dem_s), 1e3 * r.fluid_step_median_s, r.fluid_step_median_s / r.bare_step_median_s, 1e3 * r.bare_step_median_s
    );
    Ok(())
}

pub(super) fn cmd_bench_energy(a: EnergyBenchArgs) -> anyhow::Result<()> {
    let threads = crate::threads::effective_threads(a.threads);
    let resolved = load(a.scenario.as_deref(), Some(threads))?;
    let name = resolved.scenario.name.clone();
    let every = resolved.derived.energy_every_steps;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let r = pool.install(|| crate::bench::run_energy_bench(resolved, a.warmup, a.steps.max(1)))?;
    outln!(
        "energy: \"{name}\", {} fluid nodes, {threads} thread(s): step {:.1} µs, volume terms {:.1} µs, surface terms {:.2} µs; budget cost evaluated every step {:.1} % of a step, with the volume terms every {every} steps (output.energy_every_steps) {:.1} %; single steps timed (fluid-only runs fuse pairs of steps, which are faster)",
        r.fluid_nodes,
        1e6 * r.step_s,
        1e6 * r.volume_s,
        1e6 * r.surface_s,
        100.0 * r.overhead(1),
        100.0 * r.overhead(every),
    );
    Ok(())
}

pub(super) fn cmd_bench_dem(a: DemBenchArgs) -> anyhow::Result<()> {
    if a.grains < 4 {
        anyhow::bail!("--grains {}: need at least 4 grains", a.grains);
    }
    let threads = crate::threads::effective_threads(a.threads);
    let mut best: Option<crate::bench::DemBenchResult> = None;
    for _ in 0..a.repeat.max(1) {
        let r = crate::bench::run_dem_bench(a.grains, threads, a.steps.max(1))?;
        if best.is_none_or(|b| r.grain_steps_per_s > b.grain_steps_per_s) {
            best = Some(r);
        }
    }
    let r = best.expect("at least one run");
    outln!(
        "dem: {} grains, {} bonded contacts, {} thread(s), {} steps × {} runs: {:.2} µs per step, {:.1} M grain-steps/s (best run)",
        r.grains, r.contacts, threads, a.steps, a.repeat.max(1), r.seconds_per_step * 1e6, r.grain_steps_per_s / 1e6
    );
    Ok(())
}

pub(super) fn cmd_bench_lbm(a: LbmBenchArgs) -> anyhow::Result<()> {
    let threads = crate::threads::effective_threads(a.threads);
    let collision = match a.collision {
        CollisionArg::Bgk => Collision::Bgk { tau: 0.8 },
        CollisionArg::Trt => Collision::Trt {
            tau: 0.8,
            magic: 3.0 / 16.0,
        },
    };
    let kernel = match a.kernel {
        KernelArg::Aa => Kernel::AaPattern,
        KernelArg::Reference => Kernel::Reference,
    };
    if a.nx < 2 || a.ny < 2 {
        anyhow::bail!(
            "--nx {} --ny {}: the box needs at least 2 × 2 nodes",
            a.nx,
            a.ny
        );
    }
    let nodes = (a.nx * a.ny) as u64;
    let steps = a.steps.unwrap_or((200_000_000 / nodes).clamp(2, 100_000)) & !1;
    let steps = steps.max(2);
    let b = LbmBench {
        nx: a.nx,
        ny: a.ny,
        threads,
        collision,
        kernel,
        steps,
        warmup: 4,
        fused: !a.single_steps && kernel == Kernel::AaPattern,
    };
    let mut results = Vec::new();
    for _ in 0..a.repeat.max(1) {
        let r = match Precision::from(a.precision) {
            Precision::F64 => run_lbm_bench::<f64>(&b)?,
            Precision::F32 => run_lbm_bench::<f32>(&b)?,
        };
        results.push(r.mlups);
    }
    let best = results.iter().cloned().fold(0.0, f64::max);
    let worst = results.iter().cloned().fold(f64::INFINITY, f64::min);
    let bytes = if matches!(Precision::from(a.precision), Precision::F64) {
        8.0
    } else {
        4.0
    } * 9.0
        * 2.0;
    outln!(
        "lbm {}x{} periodic, {:?}, {:?}, {:?} kernel, {}, {} thread(s), {} steps × {} runs: {:.1} MLUPS (slowest run {:.1}); {:.1} GB/s if every step moved all populations through memory",
        a.nx, a.ny, a.collision, a.precision, a.kernel,
        if b.fused { "fused pairs of steps" } else { "single steps" },
        threads, steps, results.len(), best, worst, best * bytes / 1e3
    );
    Ok(())
}
