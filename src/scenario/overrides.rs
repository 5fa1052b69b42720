//! Scenario keys set from outside the file, by their dotted paths (`run.duration_s`): a
//! campaign's `set` and `[[vary]]`, and the Python API's `overrides`.

use std::path::{Path, PathBuf};

use super::{resolve, Resolved, Scenario, DEFAULT_SCENARIO};

/// Sets the key at dotted path `key` (`grains.contact.cohesion_n_over_d_n_m`) of a scenario
/// table to `value`, making the tables on the way; `what` names the key's origin in errors
/// ("campaign key", "override").
pub fn set_dotted_key(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
    what: &str,
) -> anyhow::Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        crate::invalid_input!("{what} `{key}`: empty part in the dotted key");
    }
    let mut t = table;
    for (k, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = match entry.as_table_mut() {
            Some(t) => t,
            None => crate::invalid_input!(
                "{what} `{key}`: `{}` is not a table in the base scenario",
                parts[..=k].join(".")
            ),
        };
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// The scenario of file `path` (the built-in default without one) with `overrides` set,
/// resolved as `erosim run` resolves it (relative paths from the file's folder).
pub fn load_with_overrides(
    path: Option<&Path>,
    overrides: &[(String, toml::Value)],
    threads: Option<usize>,
) -> anyhow::Result<Resolved> {
    let (scenario, base) = match path {
        Some(p) => {
            let base = p.parent().map(Path::to_path_buf).unwrap_or_default();
            if overrides.is_empty() {
                (Scenario::from_file(p)?, base)
            } else {
                let text =
                    std::fs::read_to_string(p).map_err(|source| super::ScenarioError::Read {
                        path: p.into(),
                        source,
                    })?;
                (
                    with_overrides(&text, &p.display().to_string(), overrides)?,
                    base,
                )
            }
        }
        None => (
            with_overrides(DEFAULT_SCENARIO, "(built-in default)", overrides)?,
            PathBuf::from("."),
        ),
    };
    Ok(resolve(&scenario, &base, threads)?)
}

/// Scenario text `text` (from `origin`) with `overrides` set.
fn with_overrides(
    text: &str,
    origin: &str,
    overrides: &[(String, toml::Value)],
) -> anyhow::Result<Scenario> {
    if overrides.is_empty() {
        return Ok(Scenario::from_toml_str(text, origin)?);
    }
    let mut table: toml::Table = toml::from_str(text).map_err(|e| super::ScenarioError::Parse {
        origin: origin.into(),
        message: e.to_string(),
    })?;
    for (k, v) in overrides {
        set_dotted_key(&mut table, k, v.clone(), "override")?;
    }
    let keys: Vec<&str> = overrides.iter().map(|(k, _)| k.as_str()).collect();
    Ok(Scenario::from_toml_str(
        &toml::to_string(&table)?,
        &format!("{origin} with {}", keys.join(", ")),
    )?)
}
