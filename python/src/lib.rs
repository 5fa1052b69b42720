//! erosim from Python (pyo3): the library's runs, checks and a steppable simulation, with
//! the fields and grains handed out as little-endian buffers that the Python package
//! (`python/erosim/__init__.py`) views as numpy arrays without copying them again. SI units
//! throughout, as at every interface of erosim.

// pyo3 0.22's macros test a `gil-refs` feature this crate does not declare, and convert
// their own results (PyErr into PyErr).
#![allow(unexpected_cfgs, clippy::useless_conversion)]

use std::path::{Path, PathBuf};

use erosim::cli::exit;
use erosim::lbm::Real;
use erosim::run::{ProgressMode, RunOptions};
use erosim::scenario::config::Precision;
use erosim::scenario::overrides::load_with_overrides;
use erosim::scenario::Resolved;
use erosim::simulation::Simulation as Sim;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString};

pyo3::create_exception!(
    _core,
    ErosimError,
    PyRuntimeError,
    "An erosim command failed (the CLI's exit status 1)."
);
pyo3::create_exception!(
    _core,
    ScenarioError,
    PyValueError,
    "Invalid input (the CLI's exit status 2): the message names the key, its value and what is allowed."
);
pyo3::create_exception!(
    _core,
    NumericalStop,
    ErosimError,
    "A run stopped by its physics (the CLI's exit status 3: Mach limit, divergence, a grain moving too far)."
);

/// The Python exception of an erosim error, by the CLI's exit class, with the CLI's message
/// (the error and its causes).
fn py_err(e: anyhow::Error) -> PyErr {
    let msg = format!("{e:#}");
    match erosim::cli::exit_code(&e) {
        exit::INVALID_INPUT => ScenarioError::new_err(msg),
        exit::NUMERICAL_STOP => NumericalStop::new_err(msg),
        exit::IO => PyOSError::new_err(msg),
        c if c >= exit::SIGNAL_BASE => PyKeyboardInterrupt::new_err(msg),
        _ => ErosimError::new_err(msg),
    }
}

/// A Python value as a TOML value (bool, int, float, str, list, dict).
fn toml_of(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = v.downcast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract::<i64>()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract::<f64>()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract::<String>()?));
    }
    if let Ok(l) = v.downcast::<PyList>() {
        return l
            .iter()
            .map(|x| toml_of(key, &x))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract::<String>()?, toml_of(key, &x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    Err(ScenarioError::new_err(format!(
        "override `{key}` = {v}: allowed are bool, int, float, str, and lists or dicts of them"
    )))
}

/// `overrides` ({"key.path": value}) in their order.
fn overrides_of(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, toml::Value)>> {
    let Some(d) = overrides else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(k, v)| {
            let key = k.extract::<String>()?;
            let value = toml_of(&key, &v)?;
            Ok((key, value))
        })
        .collect()
}

fn load(
    path: Option<&Path>,
    overrides: Option<&Bound<'_, PyDict>>,
    threads: Option<usize>,
) -> PyResult<Resolved> {
    let ov = overrides_of(overrides)?;
    load_with_overrides(path, &ov, threads).map_err(py_err)
}

/// The derived numbers of a scenario (`erosim check`), as JSON text.
#[pyfunction]
#[pyo3(signature = (path=None, overrides=None))]
fn check_json(path: Option<PathBuf>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    let r = load(path.as_deref(), overrides, None)?;
    serde_json::to_string(&r.derived).map_err(|e| ErosimError::new_err(e.to_string()))
}

/// Runs a scenario as `erosim run` does, into `out`; returns the output folder. The GIL is
/// released while it runs; Ctrl-C stops it with its checkpoint, as in the CLI (then
/// KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (path=None, out=None, overrides=None, threads=None, quiet=true, overwrite=false, force=false))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    path: Option<PathBuf>,
    out: Option<PathBuf>,
    overrides: Option<&Bound<'_, PyDict>>,
    threads: Option<usize>,
    quiet: bool,
    overwrite: bool,
    force: bool,
) -> PyResult<String> {
    let resolved = load(path.as_deref(), overrides, threads)?;
    resolved
        .ensure_feasible(force)
        .map_err(|e| py_err(e.into()))?;
    let out_dir = out.unwrap_or_else(|| erosim::run::default_out_dir(path.as_deref()));
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        overwrite,
        progress: if quiet {
            ProgressMode::Quiet
        } else {
            ProgressMode::Auto
        },
        stop_at_step: None,
    };
    // erosim's own SIGINT/SIGTERM handlers while it runs (a stop writes the checkpoint),
    // Python's again afterwards.
    let result =
        py.allow_threads(|| erosim::signals::with_handlers(|| erosim::run::run(resolved, &opts)));
    result.map_err(py_err)?;
    Ok(out_dir.display().to_string())
}

/// Runs an `erosim` command line (the words after `erosim`) in this process, as the CLI
/// does, with erosim's signal handlers while it runs; the GIL is released.
#[pyfunction]
fn cli(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    py.allow_threads(|| {
        erosim::signals::with_handlers(|| {
            erosim::cli::main_with_args(std::iter::once("erosim".to_string()).chain(args))
        })
    })
    .map_err(py_err)
}

/// The output folder of a campaign file.
#[pyfunction]
fn campaign_out(path: PathBuf) -> PyResult<String> {
    let c = erosim::campaign::Campaign::load(&path).map_err(py_err)?;
    Ok(c.out.display().to_string())
}

/// The simulation in either storage precision.
enum AnySim {
    F32(Box<Sim<f32>>),
    F64(Box<Sim<f64>>),
}

macro_rules! with_sim {
    ($s:expr, $sim:ident => $body:expr) => {
        match $s {
            AnySim::F32($sim) => $body,
            AnySim::F64($sim) => $body,
        }
    };
}

/// A simulation stepped from Python, in its own pool of worker threads (as `erosim run`
/// runs in one: the stepping thread is then a worker, and each parallel pass of a step
/// starts without a hand-over).
#[pyclass(module = "erosim._core")]
struct Simulation {
    sim: AnySim,
    pool: rayon::ThreadPool,
}

/// Little-endian bytes of f64 values.
fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let mut b = Vec::with_capacity(8 * v.len());
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
    PyBytes::new_bound(py, &b)
}

/// The fields in SI: (nx, ny, density, velocity (interleaved x, y), pressure, solid).
fn fluid_of<'py, T: Real>(
    py: Python<'py>,
    pool: &rayon::ThreadPool,
    sim: &Sim<T>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = pool.install(|| sim.fluid.fields());
    let u = &sim.resolved.units;
    let n = f.nx * f.ny;
    let density: Vec<f64> = f.rho.iter().map(|r| r * u.rho0).collect();
    let mut velocity = Vec::with_capacity(2 * n);
    for k in 0..n {
        velocity.push(u.velocity_to_si(f.ux[k]));
        velocity.push(u.velocity_to_si(f.uy[k]));
    }
    let pressure: Vec<f64> = (0..n)
        .map(|k| {
            if f.fluid[k] {
                u.density_to_pressure(f.rho[k])
            } else {
                f64::NAN
            }
        })
        .collect();
    let solid: Vec<u8> = f.fluid.iter().map(|&fl| u8::from(!fl)).collect();
    let d = PyDict::new_bound(py);
    d.set_item("nx", f.nx)?;
    d.set_item("ny", f.ny)?;
    d.set_item("density", f64_bytes(py, &density))?;
    d.set_item("velocity", f64_bytes(py, &velocity))?;
    d.set_item("pressure", f64_bytes(py, &pressure))?;
    d.set_item("solid", PyBytes::new_bound(py, &solid))?;
    d.set_item("spacing_m", u.h)?;
    d.set_item("first_node_m", sim.resolved.derived.first_node_m.to_vec())?;
    Ok(d)
}

/// The grains in SI, one buffer per column.
fn grains_of<'py, T: Real>(py: Python<'py>, sim: &Sim<T>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new_bound(py);
    let Some(dem) = &sim.grains else {
        return Ok(d);
    };
    let g = &dem.grains;
    let ids: Vec<u8> = g.id.iter().flat_map(|i| i.to_le_bytes()).collect();
    d.set_item("id", PyBytes::new_bound(py, &ids))?;
    let col = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..g.len()).map(f).collect() };
    let hydro: Vec<[f64; 2]> = g.ext_force.clone();
    for (name, v) in [
        ("x", col(&|k| g.pos[k][0])),
        ("y", col(&|k| g.pos[k][1])),
        ("vx", col(&|k| g.vel[k][0])),
        ("vy", col(&|k| g.vel[k][1])),
        ("omega", col(&|k| g.omega[k])),
        ("r", col(&|k| g.radius[k])),
        ("fx", col(&|k| g.force[k][0])),
        ("fy", col(&|k| g.force[k][1])),
        ("torque", col(&|k| g.torque[k])),
        ("hydro_fx", col(&|k| hydro[k][0])),
        ("hydro_fy", col(&|k| hydro[k][1])),
    ] {
        d.set_item(name, f64_bytes(py, &v))?;
    }
    let fixed: Vec<u8> = g.fixed.iter().map(|&f| u8::from(f)).collect();
    d.set_item("fixed", PyBytes::new_bound(py, &fixed))?;
    Ok(d)
}

/// The intact bonds: grain ids a, b (b = −1 for a wall) and whether b is a wall.
fn bonds_of<'py, T: Real>(py: Python<'py>, sim: &Sim<T>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new_bound(py);
    let (mut a, mut b, mut wall) = (Vec::new(), Vec::new(), Vec::new());
    if let Some(dem) = &sim.grains {
        let pairs = dem.pairs();
        for (k, e) in pairs.ends().iter().enumerate() {
            if !pairs.is_bonded(k) {
                continue;
            }
            a.extend_from_slice(&(dem.grains.id[e.a as usize] as i64).to_le_bytes());
            let other = if e.wall {
                -1
            } else {
                dem.grains.id[e.b as usize] as i64
            };
            b.extend_from_slice(&other.to_le_bytes());
            wall.push(u8::from(e.wall));
        }
    }
    d.set_item("a", PyBytes::new_bound(py, &a))?;
    d.set_item("b", PyBytes::new_bound(py, &b))?;
    d.set_item("wall", PyBytes::new_bound(py, &wall))?;
    Ok(d)
}

/// The time-series row of the present state, as a run writes it at a sample.
fn sample_of<'py, T: Real>(
    py: Python<'py>,
    pool: &rayon::ThreadPool,
    sim: &Sim<T>,
) -> PyResult<Bound<'py, PyDict>> {
    use erosim::run::series;
    let row = pool.install(|| series::sample(sim, &sim.fluid.fields()));
    let header = series::header(
        sim.resolved.disks.len(),
        sim.resolved.scenario.output.probes.len(),
        sim.grains.is_some(),
        sim.erosion.is_some(),
    );
    let d = PyDict::new_bound(py);
    for (name, v) in header.iter().zip(row) {
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// Steps chunk by chunk with the GIL released, checking Python's signals between chunks.
fn step_chunks<T: Real>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    sim: &mut Sim<T>,
    n: u64,
) -> PyResult<()> {
    let mut left = n;
    while left > 0 {
        let chunk = left.min(100);
        py.allow_threads(|| pool.install(|| sim.advance(chunk)))
            .map_err(py_err)?;
        left -= chunk;
        py.check_signals()?;
    }
    Ok(())
}

/// The simulation of a resolved scenario, in a pool of its threads.
fn build_simulation(resolved: Resolved) -> PyResult<Simulation> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(resolved.derived.threads)
        .build()
        .map_err(|e| ErosimError::new_err(e.to_string()))?;
    let sim = pool.install(|| -> PyResult<AnySim> {
        Ok(match resolved.scenario.numerics.precision {
            Precision::F32 => AnySim::F32(Box::new(Sim::<f32>::new(resolved).map_err(py_err)?)),
            Precision::F64 => AnySim::F64(Box::new(Sim::<f64>::new(resolved).map_err(py_err)?)),
        })
    })?;
    Ok(Simulation { sim, pool })
}

#[pymethods]
impl Simulation {
    /// The simulation of a scenario file (the built-in default without one), with
    /// `overrides` {"key.path": value} and `threads` worker threads.
    #[staticmethod]
    #[pyo3(signature = (path=None, overrides=None, threads=None))]
    fn from_file(
        path: Option<PathBuf>,
        overrides: Option<&Bound<'_, PyDict>>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let resolved = load(path.as_deref(), overrides, threads)?;
        build_simulation(resolved)
    }

    /// Advances `n` steps (the GIL released; Ctrl-C stops between chunks of 100 steps).
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let pool = &self.pool;
        with_sim!(&mut self.sim, s => step_chunks(py, pool, s, n))
    }

    /// Steps done.
    #[getter]
    fn steps(&self) -> u64 {
        with_sim!(&self.sim, s => s.steps())
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        with_sim!(&self.sim, s => s.time_s())
    }

    /// Time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        with_sim!(&self.sim, s => s.resolved.units.dt)
    }

    /// The fluid fields now, SI (raw buffers; `erosim.Simulation.fluid()` gives arrays).
    fn fluid_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pool = &self.pool;
        with_sim!(&self.sim, s => fluid_of(py, pool, s))
    }

    /// The grains now, SI (raw buffers; `erosim.Simulation.grains()` gives arrays).
    fn grains_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        with_sim!(&self.sim, s => grains_of(py, s))
    }

    /// The time-series row now, as a run writes it at a sample: {column: value}, the
    /// columns and units of docs/outputs.md.
    fn sample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pool = &self.pool;
        with_sim!(&self.sim, s => sample_of(py, pool, s))
    }

    /// The intact bonds now (raw buffers; `erosim.Simulation.bonds()` gives arrays).
    fn bonds_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        with_sim!(&self.sim, s => bonds_of(py, s))
    }

    /// Writes the state to `path` in the format of a run's `checkpoint.bin` (atomically,
    /// with its checksum and the resolved scenario).
    fn checkpoint(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let pool = &self.pool;
        let (steps, bytes, scenario) = with_sim!(&self.sim, s => (
            s.steps(),
            pool.install(|| s.checkpoint_bytes()).map_err(py_err)?,
            toml::to_string(&s.resolved.scenario).map_err(|e| ErosimError::new_err(e.to_string()))?,
        ));
        let c = erosim::run::checkpoint::RunCheckpoint {
            step: steps,
            sim: bytes,
            rows: Vec::new(),
            vtk_entries: Vec::new(),
            grain_entries: Vec::new(),
            files: Vec::new(),
            scenario_toml: scenario,
        };
        py.allow_threads(|| c.write(&path)).map_err(py_err)
    }

    /// The simulation a checkpoint holds (one of [`Self::checkpoint`] or a run's
    /// `checkpoint.bin`), built from the scenario saved in it (relative data paths from
    /// `base`, default the working folder) and restored to its state.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, threads=None))]
    fn resume(path: PathBuf, base: Option<PathBuf>, threads: Option<usize>) -> PyResult<Self> {
        let c = erosim::run::checkpoint::RunCheckpoint::read(&path).map_err(py_err)?;
        let sc = erosim::scenario::Scenario::from_toml_str(
            &c.scenario_toml,
            &format!("the scenario of {}", path.display()),
        )
        .map_err(|e| py_err(e.into()))?;
        let base = base.unwrap_or_else(|| PathBuf::from("."));
        let resolved =
            erosim::scenario::resolve(&sc, &base, threads).map_err(|e| py_err(e.into()))?;
        let mut sim = build_simulation(resolved)?;
        let pool = &sim.pool;
        with_sim!(&mut sim.sim, s => pool.install(|| s.restore_bytes(&c.sim)).map_err(py_err)?);
        Ok(sim)
    }

    /// The derived numbers of its scenario (`erosim check`), as JSON text.
    fn derived_json(&self) -> PyResult<String> {
        with_sim!(&self.sim, s => serde_json::to_string(&s.resolved.derived)
            .map_err(|e| ErosimError::new_err(e.to_string())))
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_json, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(campaign_out, m)?)?;
    m.add_class::<Simulation>()?;
    m.add("ErosimError", m.py().get_type_bound::<ErosimError>())?;
    m.add("ScenarioError", m.py().get_type_bound::<ScenarioError>())?;
    m.add("NumericalStop", m.py().get_type_bound::<NumericalStop>())?;
    Ok(())
}
