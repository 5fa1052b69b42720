//! `checkpoint.bin`: a tag, the format's version, then the run's state in bincode. Written
//! atomically at the checkpoint interval and when a run is stopped; read by `resume`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::io::atomic::write_atomic;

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
/// region.
pub const CHECKPOINT_FORMAT: u32 = 6;

/// What `checkpoint.bin` holds besides the simulation: the time-series rows so far (for
/// the summary and plots) and the VTK collections.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct RunCheckpoint {
    pub step: u64,
    /// The simulation's state (`Simulation::checkpoint_bytes`).
    pub sim: Vec<u8>,
    pub rows: Vec<Vec<f64>>,
    pub vtk_entries: Vec<(f64, String)>,
    pub grain_entries: Vec<(f64, String)>,
    pub files: Vec<PathBuf>,
}

impl RunCheckpoint {
    /// Writes the checkpoint to `path` atomically: a killed write leaves the previous one.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        write_atomic(path, |w| {
            w.write_all(CHECKPOINT_TAG)?;
            w.write_all(&CHECKPOINT_FORMAT.to_le_bytes())?;
            Ok(w.write_all(&bincode::serialize(self)?)?)
        })
    }

    /// Reads the checkpoint at `path`; refuses a file without the tag or of another format.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let bytes = std::fs::read(path).with_context(|| {
            format!(
                "no checkpoint to resume from in {}",
                path.parent().unwrap_or(path).display()
            )
        })?;
        let header = CHECKPOINT_TAG.len() + 4;
        if bytes.len() < header || &bytes[..CHECKPOINT_TAG.len()] != CHECKPOINT_TAG {
            anyhow::bail!(
                "{} has no checkpoint format tag: it was written by an erosim older than \
                 checkpoint format {CHECKPOINT_FORMAT} (or is not a checkpoint), and this build \
                 cannot resume it; resume it with the erosim that wrote it, or rerun from the \
                 start (`erosim run ... --overwrite`)",
                path.display()
            );
        }
        let format = u32::from_le_bytes(
            bytes[CHECKPOINT_TAG.len()..header]
                .try_into()
                .expect("4 bytes"),
        );
        if format != CHECKPOINT_FORMAT {
            anyhow::bail!(
                "{} has checkpoint format {format}; this build reads format \
                 {CHECKPOINT_FORMAT}: resume it with the erosim that wrote it, or rerun from the \
                 start (`erosim run ... --overwrite`)",
                path.display()
            );
        }
        bincode::deserialize(&bytes[header..])
            .with_context(|| format!("{} is not a readable checkpoint", path.display()))
    }
}
