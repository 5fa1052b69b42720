//! Mutated scenarios thrown at the resolver (issue 18): random keys of the shipped
//! scenarios deleted, or their values replaced by NaN, ±inf, negatives, zero, huge and tiny
//! numbers, or values of the wrong type. The resolver must never panic, and whatever it
//! accepts must be a runnable set-up: a non-finite number is never accepted, and every
//! derived quantity is finite and in range.

use std::path::Path;

use erosim::scenario::{resolve, Scenario, CHANNEL_SCENARIO, DEFAULT_SCENARIO};
use proptest::prelude::*;

/// Every leaf of `v` as a path of table keys and array indices.
fn leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(k.clone());
                leaves(v, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(format!("#{i}"));
                leaves(v, path, out);
                path.pop();
            }
            out.push(path.clone());
        }
        _ => out.push(path.clone()),
    }
}

/// The value at `path` (None: delete it) replaces the one there.
fn put(v: &mut toml::Value, path: &[String], new: Option<toml::Value>) {
    let (last, parents) = path.split_last().unwrap();
    let mut cur = v;
    for p in parents {
        cur = match p.strip_prefix('#') {
            Some(i) => &mut cur.as_array_mut().unwrap()[i.parse::<usize>().unwrap()],
            None => cur.as_table_mut().unwrap().get_mut(p).unwrap(),
        };
    }
    match (last.strip_prefix('#'), new) {
        (Some(i), Some(n)) => cur.as_array_mut().unwrap()[i.parse::<usize>().unwrap()] = n,
        (Some(i), None) => {
            cur.as_array_mut()
                .unwrap()
                .remove(i.parse::<usize>().unwrap());
        }
        (None, Some(n)) => {
            cur.as_table_mut().unwrap().insert(last.clone(), n);
        }
        (None, None) => {
            cur.as_table_mut().unwrap().remove(last);
        }
    }
}

/// The replacement for a value `old`: kind 0 deletes it.
fn mutation(kind: u8, old: Option<&toml::Value>) -> Option<toml::Value> {
    let x = old
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
        .unwrap_or(1.0);
    Some(match kind {
        0 => return None,
        1 => toml::Value::Float(f64::NAN),
        2 => toml::Value::Float(f64::INFINITY),
        3 => toml::Value::Float(f64::NEG_INFINITY),
        4 => toml::Value::Float(-x),
        5 => toml::Value::Float(0.0),
        6 => toml::Value::Float(x * 1e12),
        7 => toml::Value::Float(1e300),
        8 => toml::Value::Float(x * 1e-12),
        9 => toml::Value::Integer(-1),
        10 => toml::Value::String("x".into()),
        11 => toml::Value::Boolean(true),
        12 => toml::Value::Array(vec![1.0.into(), 2.0.into(), 3.0.into()]),
        _ => toml::Value::Integer(i64::MAX),
    })
}

fn value_at<'a>(v: &'a toml::Value, path: &[String]) -> Option<&'a toml::Value> {
    let mut cur = v;
    for p in path {
        cur = match p.strip_prefix('#') {
            Some(i) => cur.as_array()?.get(i.parse::<usize>().ok()?)?,
            None => cur.as_table()?.get(p)?,
        };
    }
    Some(cur)
}

fn check(base: &str, picks: &[(usize, u8)]) -> Result<(), TestCaseError> {
    let mut v: toml::Value = toml::from_str(base).unwrap();
    // The optional vector keys, written out so that they are mutated too.
    let zero = || toml::Value::Array(vec![0.0.into(), 0.0.into()]);
    for (table, key) in [
        ("fluid", "body_force_n_m3"),
        ("initial", "velocity_m_s"),
        ("grains", "gravity_m_s2"),
    ] {
        let t = v.as_table_mut().unwrap();
        if table != "grains" || t.contains_key("grains") {
            t.entry(table)
                .or_insert_with(|| toml::Value::Table(Default::default()))
                .as_table_mut()
                .unwrap()
                .insert(key.into(), zero());
        }
    }
    let mut all = Vec::new();
    leaves(&v, &mut Vec::new(), &mut all);
    for &(pick, kind) in picks {
        let path = &all[pick % all.len()];
        let Some(old) = value_at(&v, path).cloned() else {
            continue;
        };
        put(&mut v, path, mutation(kind, Some(&old)));
    }
    let mut now = Vec::new();
    leaves(&v, &mut Vec::new(), &mut now);
    let non_finite = now.iter().any(|p| {
        value_at(&v, p)
            .and_then(|x| x.as_float())
            .is_some_and(|f| !f.is_finite())
    });
    let text = toml::to_string(&v).unwrap();
    let Ok(sc) = Scenario::from_toml_str(&text, "mutated") else {
        return Ok(());
    };
    let Ok(r) = resolve(
        &sc,
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .as_path(),
        Some(1),
    ) else {
        return Ok(());
    };
    // A non-finite number set anywhere must have been refused.
    prop_assert!(!non_finite, "accepted a non-finite value:\n{text}");
    // What was accepted is what runs: every value of the input is in the filled scenario
    // as given (a third vector element was once dropped silently). The obstacle file is
    // inlined by the resolver.
    let filled = toml::Value::try_from(&r.scenario).unwrap();
    let number = |x: &toml::Value| x.as_float().or(x.as_integer().map(|i| i as f64));
    for p in now.iter().filter(|p| p[0] != "obstacles") {
        let (a, b) = (value_at(&v, p), value_at(&filled, p));
        let same = match (a, b) {
            (Some(toml::Value::Array(x)), Some(toml::Value::Array(y))) => x.len() == y.len(),
            (Some(a), Some(b)) => a == b || (number(a).is_some() && number(a) == number(b)),
            (a, b) => a == b,
        };
        prop_assert!(
            same,
            "`{}`: given {a:?}, run with {b:?}:\n{text}",
            p.join(".")
        );
    }
    let d = &r.derived;
    for (name, x) in [
        ("h", d.lattice_spacing_m),
        ("dt", d.time_step_s),
        ("tau", d.tau),
        ("duration", d.duration_s),
        ("sound speed", d.sound_speed_m_s),
        ("u_max", d.max_velocity_estimate_m_s),
        ("Mach", d.max_mach_estimate),
        ("Reynolds", d.reynolds_estimate),
        ("rho0", r.fluid.density_kg_m3),
        ("nu", r.fluid.kinematic_viscosity_m2_s),
    ] {
        prop_assert!(x.is_finite() && x >= 0.0, "{name} = {x}:\n{text}");
    }
    prop_assert!(
        d.tau > 0.5 && d.nx >= 2 && d.ny >= 2 && d.steps >= 1,
        "{d:?}"
    );
    prop_assert!(d.max_mach_estimate < 1.0);
    if let Some(g) = &d.grains {
        prop_assert!(g.substeps >= 1 && g.time_step_s > 0.0 && g.time_step_s.is_finite());
        prop_assert!(g.mean_diameter_m > 0.0 && g.smallest_diameter_m > 0.0);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_default_scenarios_never_panic_nor_pass_bad_values(
        picks in proptest::collection::vec((any::<usize>(), 0u8..14), 1..4)
    ) {
        check(DEFAULT_SCENARIO, &picks)?;
    }

    #[test]
    fn mutated_channel_scenarios_never_panic_nor_pass_bad_values(
        picks in proptest::collection::vec((any::<usize>(), 0u8..14), 1..4)
    ) {
        check(CHANNEL_SCENARIO, &picks)?;
    }
}
