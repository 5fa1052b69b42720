//! `checkpoint.bin`: a tag, the format's version, the run's state in bincode, then the
//! SHA-256 of everything before it. Written atomically at the checkpoint interval and when
//! a run is stopped; read by `resume`, which refuses a file whose checksum does not match
//! (one flipped bit anywhere) and a scenario changed since the checkpoint.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use sha2::{Digest, Sha256};

use crate::io::atomic::write_atomic;
use crate::scenario::Scenario;

/// Every checkpoint file starts with this tag and its format's version (little-endian
/// u32). The payload is bincode, which is positional: a checkpoint is readable only by a
/// build that saves the same structures, so the version is raised whenever one changes,
/// and a checkpoint of another version is refused instead of misread.
const CHECKPOINT_TAG: &[u8; 8] = b"erosimck";
/// 1: the first versioned format (pairs as a list of `Pair`, stamps with edge nodes,
/// `RigidMotion::prescribed`); 2: the coupling keeps the grains' last two step means
/// (`Coupling::step_means`, for `FluidVelocity::OddEvenFiltered`); 3: the coupling without
/// a fixed-obstacle map (owner k = grain k), the simulation with its pending removal; 4: the
/// DEM counts its broken grain–wall bonds; 5: the contact law has grain–wall cohesions; 6:
/// the DEM keeps its bond breaks until located, the erosion bookkeeping counts them by
/// region; 7: a SHA-256 trailer over the whole file, the resolved scenario inside; 8: the
/// engine-compatible coupling's state (`grains.coupling_model = "yade_lbm"`); 9: the energy
/// budget keeps the lattice energy balance (`EnergyBudget::lattice`); 10: with its rounding
/// term; 11: the budget integrates the equilibrium's transport through the open sides and
/// keeps the equilibrium's energy among its volume terms; 12: the coupling keeps the
/// frozen-flow diagnostic's force sums.
pub const CHECKPOINT_FORMAT: u32 = 12;

/// Length of the SHA-256 trailer, bytes.
const CHECKSUM_LEN: usize = 32;

/// The scenario keys a resume may find changed (in the run folder's `scenario.toml`) and
/// still continue: they change neither the physics nor the time series. A key ending in
/// `.` stands for every key under it.
pub const RESUME_SAFE_KEYS: [&str; 7] = [
    "name",
    "numerics.threads",
    "output.keep_checkpoint",
    "output.vtk.",
    "output.png.",
    "output.figure_format",
    "output.checkpoint.",
];

/// What `checkpoint.bin` holds besides the simulation: the time-series rows so far (for
/// the summary and plots), the VTK collections, and the resolved scenario the state
/// belongs to.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct RunCheckpoint {
    pub step: u64,
    /// The simulation's state (`Simulation::checkpoint_bytes`).
    pub sim: Vec<u8>,
    pub rows: Vec<Vec<f64>>,
    pub vtk_entries: Vec<(f64, String)>,
    pub grain_entries: Vec<(f64, String)>,
    pub files: Vec<PathBuf>,
    /// The resolved scenario of the run (TOML), compared with the one a resume is given.
    pub scenario_toml: String,
}

impl RunCheckpoint {
    /// Writes the checkpoint to `path` atomically: a killed write leaves the previous one.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut bytes = Vec::with_capacity(self.sim.len() + 1024);
        bytes.extend_from_slice(CHECKPOINT_TAG);
        bytes.extend_from_slice(&CHECKPOINT_FORMAT.to_le_bytes());
        bincode::serialize_into(&mut bytes, self)?;
        let sum = Sha256::digest(&bytes);
        write_atomic(path, |w| {
            w.write_all(&bytes)?;
            Ok(w.write_all(&sum)?)
        })
    }

    /// Reads the checkpoint at `path`; refuses a file whose checksum does not match, one
    /// without the tag, and one of another format.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let bytes = std::fs::read(path).with_context(|| {
            format!(
                "no checkpoint to resume from in {}",
                path.parent().unwrap_or(path).display()
            )
        })?;
        let header = CHECKPOINT_TAG.len() + 4;
        let tagged = bytes.len() >= header && &bytes[..CHECKPOINT_TAG.len()] == CHECKPOINT_TAG;
        let format = tagged.then(|| {
            u32::from_le_bytes(
                bytes[CHECKPOINT_TAG.len()..header]
                    .try_into()
                    .expect("4 bytes"),
            )
        });
        let intact = bytes.len() >= header + CHECKSUM_LEN && {
            let (body, sum) = bytes.split_at(bytes.len() - CHECKSUM_LEN);
            Sha256::digest(body).as_slice() == sum
        };
        match (intact, format) {
            (true, Some(CHECKPOINT_FORMAT)) => {}
            (true, Some(f)) => anyhow::bail!(
                "{} has checkpoint format {f}; this build reads format {CHECKPOINT_FORMAT}: \
                 resume it with the erosim that wrote it, or rerun from the start (`erosim run \
                 ... --overwrite`)",
                path.display()
            ),
            // Formats before 7 carry no checksum: such a file reads as one without a match.
            (false, Some(f)) if (1..CHECKPOINT_FORMAT).contains(&f) => anyhow::bail!(
                "{} has checkpoint format {f} (no checksum; or it is a corrupt checkpoint); \
                 this build reads format {CHECKPOINT_FORMAT}: resume it with the erosim that \
                 wrote it, or rerun from the start (`erosim run ... --overwrite`)",
                path.display()
            ),
            (false, Some(_)) => anyhow::bail!(
                "corrupt checkpoint {}: its SHA-256 checksum does not match its contents (the \
                 file was damaged or cut short after it was written); it cannot be resumed: \
                 rerun from the start (`erosim run ... --overwrite`), or put back a copy",
                path.display()
            ),
            (_, None) => anyhow::bail!(
                "{} has no checkpoint format tag: it is not a checkpoint, a corrupt one, or one \
                 written by an erosim older than checkpoint format {CHECKPOINT_FORMAT}, and this \
                 build cannot resume it; rerun from the start (`erosim run ... --overwrite`)",
                path.display()
            ),
        }
        bincode::deserialize(&bytes[header..bytes.len() - CHECKSUM_LEN])
            .with_context(|| format!("{} is not a readable checkpoint", path.display()))
    }

    /// Refuses to continue with `scenario` when it differs from the checkpoint's in a key
    /// that is not in [`RESUME_SAFE_KEYS`]; names every changed key with both values.
    pub fn check_scenario(&self, scenario: &Scenario, dir: &Path) -> anyhow::Result<()> {
        let saved: toml::Table = toml::from_str(&self.scenario_toml)
            .context("the checkpoint's scenario is not readable")?;
        let now = toml::Table::try_from(scenario)?;
        let changed: Vec<String> = scenario_changes(&saved, &now)
            .into_iter()
            .filter(|(key, _, _)| !resume_safe(key))
            .map(|(key, was, is)| format!("`{key}` {was} → {is}"))
            .collect();
        if !changed.is_empty() {
            anyhow::bail!(
                "the scenario of the run in {dir} differs from the one its checkpoint was made \
                 with: {}. A resume continues a run with the scenario it started with; only {} \
                 may change. Put those keys back in {dir}/{}, or start a new run from the \
                 edited scenario (`erosim run {dir}/{} --out NEW_FOLDER`)",
                changed.join(", "),
                RESUME_SAFE_KEYS
                    .iter()
                    .map(|k| format!(
                        "`{}`",
                        k.strip_suffix('.')
                            .map_or(k.to_string(), |p| format!("{p}.*"))
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                super::files::SCENARIO,
                super::files::SCENARIO,
                dir = dir.display(),
            );
        }
        Ok(())
    }
}

/// The last 32 bytes of a checkpoint file (its SHA-256), in hex: what a finished run
/// records in `status.json` to recognise the checkpoint it finished after.
pub fn checkpoint_id(path: &Path) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    let sum = bytes.get(bytes.len().checked_sub(CHECKSUM_LEN)?..)?;
    Some(sum.iter().map(|b| format!("{b:02x}")).collect())
}

/// Whether `key` may change between a checkpoint and its resume.
fn resume_safe(key: &str) -> bool {
    RESUME_SAFE_KEYS
        .iter()
        .any(|k| key == *k || (k.ends_with('.') && key.starts_with(k)))
}

/// Every dotted key whose value differs between `a` and `b`, with both values ("(unset)"
/// where one lacks it), in key order.
pub fn scenario_changes(a: &toml::Table, b: &toml::Table) -> Vec<(String, String, String)> {
    let (mut fa, mut fb) = (BTreeMap::new(), BTreeMap::new());
    flatten("", &toml::Value::Table(a.clone()), &mut fa);
    flatten("", &toml::Value::Table(b.clone()), &mut fb);
    let keys: std::collections::BTreeSet<&String> = fa.keys().chain(fb.keys()).collect();
    let unset = || "(unset)".to_string();
    keys.into_iter()
        .filter(|k| fa.get(*k) != fb.get(*k))
        .map(|k| {
            (
                k.clone(),
                fa.get(k).cloned().unwrap_or_else(unset),
                fb.get(k).cloned().unwrap_or_else(unset),
            )
        })
        .collect()
}

/// The leaves of `v` by dotted key (array elements as `key[i]`), each as TOML text.
fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        toml::Value::Array(items) if items.iter().any(|i| i.is_table()) => {
            for (i, item) in items.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), item, out);
            }
            out.insert(format!("{prefix}.len"), items.len().to_string());
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changed_keys_are_named_and_safe_ones_allowed() {
        let a: toml::Table = toml::from_str(
            "name = \"a\"\n[fluid]\ndensity_kg_m3 = 1000.0\n[numerics]\nthreads = 1\n\
             [output.vtk]\nevery_s = 0.1\n[[obstacles.disks]]\nx_m = 1.0\n",
        )
        .unwrap();
        let b: toml::Table = toml::from_str(
            "name = \"b\"\n[fluid]\ndensity_kg_m3 = 900.0\n[numerics]\nthreads = 2\n\
             [output.vtk]\nevery_s = 0.2\n[[obstacles.disks]]\nx_m = 2.0\n[[obstacles.disks]]\nx_m = 3.0\n",
        )
        .unwrap();
        let changes = scenario_changes(&a, &b);
        let keys: Vec<&str> = changes.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(
            keys,
            [
                "fluid.density_kg_m3",
                "name",
                "numerics.threads",
                "obstacles.disks.len",
                "obstacles.disks[0].x_m",
                "obstacles.disks[1].x_m",
                "output.vtk.every_s"
            ]
        );
        assert_eq!(changes[0].1, "1000.0");
        assert_eq!(changes[5].1, "(unset)");
        let unsafe_keys: Vec<&str> = keys.into_iter().filter(|k| !resume_safe(k)).collect();
        assert_eq!(
            unsafe_keys,
            [
                "fluid.density_kg_m3",
                "obstacles.disks.len",
                "obstacles.disks[0].x_m",
                "obstacles.disks[1].x_m"
            ]
        );
    }
}
