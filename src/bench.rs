//! Throughput benchmark of the fluid step (`erosim bench lbm`, `cargo bench`): a fully
//! periodic box initialised with a shear wave, timed over whole steps, reported in MLUPS
//! (million lattice-node updates per second).

use std::time::Instant;

use crate::lbm::{Collision, Kernel, Real, Solver, SolverConfig};

/// What to benchmark.
#[derive(Clone, Copy, Debug)]
pub struct LbmBench {
    pub nx: usize,
    pub ny: usize,
    pub threads: usize,
    pub collision: Collision,
    pub kernel: Kernel,
    /// Timed steps (after `warmup` untimed ones).
    pub steps: u64,
    pub warmup: u64,
    /// Fuse pairs of steps (temporal blocking) where the kernel allows it; `false` times
    /// single steps, the mode a coupled run with moving grains uses.
    pub fused: bool,
}

/// Result of one benchmark.
#[derive(Clone, Copy, Debug)]
pub struct LbmBenchResult {
    pub seconds: f64,
    pub node_updates: f64,
    pub mlups: f64,
}

/// A periodic box with a shear wave, ready to be stepped.
pub fn periodic_box<T: Real>(
    nx: usize,
    ny: usize,
    collision: Collision,
    kernel: Kernel,
) -> Solver<T> {
    let mut cfg = SolverConfig::periodic(nx, ny, collision);
    cfg.kernel = kernel;
    let mut s = Solver::<T>::new(cfg).expect("a periodic box is always valid");
    let k = 2.0 * std::f64::consts::PI / ny as f64;
    s.initialize(|_, y| (1.0, [0.01 * (k * y as f64).sin(), 0.0]));
    s
}

/// Runs the benchmark in a thread pool of `threads` threads.
pub fn run_lbm_bench<T: Real>(b: &LbmBench) -> anyhow::Result<LbmBenchResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(b.threads)
        .build()?;
    pool.install(|| {
        let mut s = periodic_box::<T>(b.nx, b.ny, b.collision, b.kernel);
        s.run(b.warmup);
        let t0 = Instant::now();
        if b.fused {
            s.run(b.steps);
        } else {
            s.run_unfused(b.steps);
        }
        let seconds = t0.elapsed().as_secs_f64();
        let node_updates = (b.nx * b.ny) as f64 * b.steps as f64;
        Ok(LbmBenchResult {
            seconds,
            node_updates,
            mlups: node_updates / seconds / 1e6,
        })
    })
}

/// A dense, bonded assembly of about `n` grains for the DEM benchmark: a hexagonal
/// arrangement (spacing d = 4.72e-4 m, radii uniform in [0.95, 1] d/2), walls on four
/// sides, every neighbour pair bonded (paper's parameters, C/d = 1.27 N/m), small random
/// velocities so the contacts work. Built directly rather than generated, so the benchmark
/// starts at once.
pub fn dense_bonded_assembly(n: usize, seed: u64) -> crate::dem::Dem {
    use crate::dem::{ContactLaw, Dem, Grains, Wall};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let side = (n as f64).sqrt().ceil() as usize;
    let d = 4.72e-4;
    let row = d * 3f64.sqrt() / 2.0;
    let mut g = Grains::new();
    for j in 0..side {
        for i in 0..side {
            let r = 0.5 * d * rng.random_range(0.95..1.0);
            let x = 0.5 * d + (i as f64 + 0.5 * (j % 2) as f64) * d;
            let y = 0.5 * d + j as f64 * row;
            let id = g.push([x, y], r, 2600.0, false);
            g.vel[id as usize] = [rng.random_range(-1e-4..1e-4), rng.random_range(-1e-4..1e-4)];
        }
    }
    let (w, h) = ((side as f64 + 0.5) * d, d + (side - 1) as f64 * row);
    let walls = vec![
        Wall::new([0.0, 0.0], [1.0, 0.0]),
        Wall::new([w, 0.0], [-1.0, 0.0]),
        Wall::new([0.0, 0.0], [0.0, 1.0]),
        Wall::new([0.0, h], [0.0, -1.0]),
    ];
    let mut dem = Dem::new(g, walls, ContactLaw::paper(1.27));
    dem.bond_all(0.06 * d);
    dem
}

/// Result of the DEM benchmark.
#[derive(Clone, Copy, Debug)]
pub struct DemBenchResult {
    pub grains: usize,
    pub contacts: usize,
    pub seconds_per_step: f64,
    pub grain_steps_per_s: f64,
}

/// Times `steps` DEM steps of [`dense_bonded_assembly`] on `threads` threads.
pub fn run_dem_bench(n: usize, threads: usize, steps: u64) -> anyhow::Result<DemBenchResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let mut dem = dense_bonded_assembly(n, 1);
        dem.run(10);
        let t0 = Instant::now();
        dem.run(steps);
        let s = t0.elapsed().as_secs_f64();
        let grains = dem.grains.len();
        Ok(DemBenchResult {
            grains,
            contacts: dem.contact_counts().contacts,
            seconds_per_step: s / steps as f64,
            grain_steps_per_s: grains as f64 * steps as f64 / s,
        })
    })
}

/// Result of the coupled benchmark: throughput counting all lattice nodes, and where the
/// time goes.
#[derive(Clone, Copy, Debug)]
pub struct CoupledBenchResult {
    pub nodes: usize,
    pub solid_fraction: f64,
    pub grains: usize,
    pub mlups: f64,
    /// The same channel without grains, stepped the same way (one step at a time): the
    /// issue's reference for the coupled throughput.
    pub bare_mlups: f64,
    /// Bounce-back links per lattice node (at the end).
    pub links_per_node: f64,
    /// DEM substeps per fluid step.
    pub substeps: u64,
    pub fluid_s: f64,
    pub remap_s: f64,
    pub forces_s: f64,
    pub dem_s: f64,
    /// The fluid stage of one coupled step (kernel, links, boundary passes), median over
    /// the timed steps, s: less sensitive to a shared host's noise than the totals.
    pub fluid_step_median_s: f64,
    /// The bare channel's single step, median, s.
    pub bare_step_median_s: f64,
}

/// The median of `times` (seconds per step; 0 when empty).
fn median_s(mut times: Vec<f64>) -> f64 {
    if times.is_empty() {
        return 0.0;
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// About `n` grains of diameter `d` in a hexagonal packing (radii 0.95–1 of d/2, seeded),
/// kept `h` inside the right end; all fixed unless `moving`. Returns the grains and the
/// packing's width and height (m).
fn hexagonal_assembly(n: usize, d: f64, h: f64, moving: bool) -> (crate::dem::Grains, f64, f64) {
    use rand::{Rng, SeedableRng};
    let side = (n as f64).sqrt().ceil() as usize;
    let row = d * 3f64.sqrt() / 2.0;
    let (w, ht) = ((side as f64 + 0.5) * d, d + (side - 1) as f64 * row);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut g = crate::dem::Grains::new();
    for j in 0..side {
        for i in 0..side {
            let r = 0.5 * d * rng.random_range(0.95..1.0);
            let x = (0.5 + i as f64 + 0.5 * (j % 2) as f64) * d;
            g.push(
                [x.min(w - r - h), 0.5 * d + j as f64 * row],
                r,
                2600.0,
                !moving,
            );
        }
    }
    (g, w, ht)
}

/// The duration (s) of each of `steps` single steps of the bare solver built from `cfg`.
fn time_bare_steps<T: Real>(cfg: crate::lbm::SolverConfig, steps: u64) -> anyhow::Result<Vec<f64>> {
    let mut bare = Solver::<T>::new(cfg)?;
    bare.initialize(|_, _| (1.0, [0.0, 0.0]));
    Ok((0..steps)
        .map(|_| {
            let t = Instant::now();
            bare.step();
            t.elapsed().as_secs_f64()
        })
        .collect())
}

/// A periodic-in-x channel (walls top and bottom) filled with a hexagonal, bonded assembly
/// of about `n` grains of diameter `cells` lattice spacings (radii 0.95–1 of d/2) seen by the
/// fluid with `radius_ratio`, driven by a body force; `moving`: grains free, else all fixed. Times `steps` coupled steps (DEM
/// substeps included) and splits the time into fluid, remap, force transfer and DEM;
/// `boundary` places the grains' surfaces on the links.
pub fn run_coupled_bench<T: Real>(
    n: usize,
    cells: f64,
    radius_ratio: f64,
    moving: bool,
    threads: usize,
    steps: u64,
    boundary: crate::lbm::boundary::BoundaryScheme,
) -> anyhow::Result<CoupledBenchResult> {
    use crate::coupling::{Coupling, CouplingParams};
    use crate::dem::{ContactLaw, Dem, Wall};
    use crate::lbm::{Side, SideCondition, Sides, FLUID};
    use crate::units::Units;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let d = 4.72e-4;
        let h = d / cells;
        let (g, w, ht) = hexagonal_assembly(n, d, h, moving);
        let (nx, ny) = ((w / h).round() as usize, (ht / h).round() as usize);
        let units = Units {
            h,
            dt: Units::dt_from_tau(h, 1e-6, 0.8),
            rho0: 1000.0,
        };
        let walls = vec![
            Wall::new([0.0, 0.0], [0.0, 1.0]),
            Wall::new([0.0, ht], [0.0, -1.0]),
        ];
        let mut dem = Dem::new(g, walls, ContactLaw::paper(1.27));
        dem.bond_all(0.06 * d);
        let substeps = (units.dt / dem.critical_time_step().min(1.0) / 0.1)
            .ceil()
            .max(1.0) as u64;
        dem.dt = units.dt / substeps as f64;
        let mut sides = Sides::periodic();
        *sides.get_mut(Side::Bottom) = SideCondition::Wall { velocity: [0.0; 2] };
        *sides.get_mut(Side::Top) = SideCondition::Wall { velocity: [0.0; 2] };
        let cfg = crate::lbm::SolverConfig {
            nx,
            ny,
            collision: Collision::Trt {
                tau: 0.8,
                magic: 3.0 / 16.0,
            },
            body_force: [1e-7, 0.0],
            sides,
            solid: vec![FLUID; nx * ny],
            kernel: Kernel::AaPattern,
        };
        let bare_cfg = cfg.clone();
        let links = crate::lbm::BoundaryConfig {
            scheme: boundary,
            span_gap_max: crate::lbm::DENSE_SPAN_GAP_MAX,
            ..Default::default()
        };
        let mut fluid = Solver::<T>::with_boundaries(cfg, links)?;
        fluid.initialize(|_, _| (1.0, [0.0, 0.0]));
        let mut coupling = Coupling::new(CouplingParams::new(
            units,
            [0.5 * h, 0.5 * h],
            radius_ratio,
            nx,
            ny,
        ));
        let (mut fluid_s, mut remap_s, mut forces_s, mut dem_s) = (0.0, 0.0, 0.0, 0.0);
        let mut fluid_steps = Vec::with_capacity(steps as usize);
        coupling.map_grains(&mut fluid, &dem.grains, dem.pairs().ends())?;
        let solid_fraction = 1.0 - fluid.fluid_nodes() as f64 / (nx * ny) as f64;
        let total = Instant::now();
        for _ in 0..steps {
            let t = Instant::now();
            let impulse = coupling.map_grains(&mut fluid, &dem.grains, dem.pairs().ends())?;
            remap_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            fluid.step();
            let dt = t.elapsed().as_secs_f64();
            fluid_s += dt;
            fluid_steps.push(dt);
            let t = Instant::now();
            coupling.transfer_forces(&fluid, &mut dem, &impulse);
            forces_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            dem.run(substeps);
            dem_s += t.elapsed().as_secs_f64();
        }
        let seconds = total.elapsed().as_secs_f64();
        // Built only now, so that it shares no cache or memory with the timed coupled steps.
        let bare_steps = time_bare_steps::<T>(bare_cfg, steps)?;
        let bare_s: f64 = bare_steps.iter().sum();
        Ok(CoupledBenchResult {
            nodes: nx * ny,
            solid_fraction,
            grains: dem.grains.len(),
            mlups: (nx * ny) as f64 * steps as f64 / seconds / 1e6,
            bare_mlups: (nx * ny) as f64 * steps as f64 / bare_s / 1e6,
            links_per_node: fluid.bounce_links().count() as f64 / (nx * ny) as f64,
            substeps,
            fluid_s,
            remap_s,
            forces_s,
            dem_s,
            fluid_step_median_s: median_s(fluid_steps),
            bare_step_median_s: median_s(bare_steps),
        })
    })
}

/// What the energy budget costs (`erosim bench energy`), seconds per step.
#[derive(Clone, Copy, Debug)]
pub struct EnergyBenchResult {
    /// One step without any energy term.
    pub step_s: f64,
    /// One evaluation of the volume terms (P_V, P_V^FB, E_k, body force: a pass over the
    /// fluid).
    pub volume_s: f64,
    /// One evaluation of the surface terms (P_F, walls, I_G).
    pub surface_s: f64,
    pub fluid_nodes: usize,
    /// Whether a run of this scenario steps one by one (grains), evaluating the surface
    /// terms every step; otherwise they are evaluated with the volume terms.
    pub surface_every_step: bool,
}

impl EnergyBenchResult {
    /// Cost of the budget relative to a step, with the volume terms every `every` steps.
    pub fn overhead(&self, every: u64) -> f64 {
        let surface = if self.surface_every_step {
            self.surface_s
        } else {
            self.surface_s / every as f64
        };
        (self.volume_s / every as f64 + surface) / self.step_s
    }
}

/// Times `steps` steps of the scenario (after `warmup`), then the energy terms on the
/// state reached, in the current thread pool.
pub fn run_energy_bench(
    mut resolved: crate::scenario::Resolved,
    warmup: u64,
    steps: u64,
) -> anyhow::Result<EnergyBenchResult> {
    use crate::diagnostics::energy;
    // The volume terms never fall due while the steps are timed.
    resolved.derived.energy_every_steps = u64::MAX;
    let mut sim = crate::simulation::Simulation::<f64>::new(resolved)?;
    sim.advance(warmup)?;
    let reps = 20u32;
    let t0 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(sim.surface_powers());
    }
    let surface_s = t0.elapsed().as_secs_f64() / reps as f64;
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step()?;
    }
    // A step with grains already evaluates the surface terms (`Simulation::step`).
    let with_surface = if sim.grains.is_some() { surface_s } else { 0.0 };
    let step_s = (t0.elapsed().as_secs_f64() / steps as f64 - with_surface).max(1e-12);
    let t0 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(energy::volume_terms(&sim.fluid, &sim.resolved.units));
    }
    let volume_s = t0.elapsed().as_secs_f64() / reps as f64;
    Ok(EnergyBenchResult {
        step_s,
        volume_s,
        surface_s,
        fluid_nodes: sim.fluid.fluid_nodes(),
        surface_every_step: sim.grains.is_some(),
    })
}
