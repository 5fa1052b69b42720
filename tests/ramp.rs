//! Ramped pressure boundaries: the inlet pressure rises linearly from the initial state to
//! its value over `boundaries.ramp_s`, then stays (Zou–He imposes the density exactly, so
//! the inlet column's mean pressure is the ramped target to round-off).

use std::path::Path;

use erosim::run::series::{header, sample};
use erosim::scenario::{resolve, Scenario, CHANNEL_SCENARIO};
use erosim::simulation::Simulation;

#[test]
fn inlet_pressure_follows_the_ramp() {
    let mut t: toml::Table = toml::from_str(CHANNEL_SCENARIO).unwrap();
    t["boundaries"]
        .as_table_mut()
        .unwrap()
        .insert("ramp_s".into(), 0.4.into());
    t["run"]
        .as_table_mut()
        .unwrap()
        .insert("duration_s".into(), 0.8.into());
    let sc = Scenario::from_toml_str(&toml::to_string(&t).unwrap(), "test").unwrap();
    let r = resolve(&sc, Path::new("."), Some(1)).unwrap();
    let ramp = r.derived.ramp_steps;
    assert_eq!(ramp, (0.4 / r.units.dt).round() as u64);
    let mut sim = Simulation::<f64>::new(r).unwrap();
    let col = header(3, 0, false, false)
        .iter()
        .position(|h| h == "pressure_in_pa")
        .unwrap();
    let p_in = |sim: &Simulation<f64>| sample(sim, &sim.fluid.fields())[col];
    sim.advance(ramp / 2).unwrap();
    let expected = 0.02 * (ramp / 2) as f64 / ramp as f64;
    assert!(
        (p_in(&sim) - expected).abs() < 1e-9 * 0.02,
        "half-way: {} vs {expected}",
        p_in(&sim)
    );
    sim.advance(ramp).unwrap();
    assert!(
        (p_in(&sim) - 0.02).abs() < 1e-9 * 0.02,
        "after the ramp: {}",
        p_in(&sim)
    );
}
