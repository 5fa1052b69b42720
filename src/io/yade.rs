//! The export of the YADE-LBM harness (`../shared/yade/hole_erosion.py`): `setup.json`
//! (parameters, geometry, predicted lattice), `LBM.log` (the engine's own lattice, which
//! wins), `assembly.csv` (`id,x_m,y_m,r_m`, relative to `assembly_corner_m`), `bonds.csv`
//! (`id1,id2,cohesion_n`; −1 the bottom wall, −2 the top wall) and, after a held ramp,
//! `held_forces.csv` (`id,fx_n_m,fy_n_m,torque_n`, per metre of depth). Every length is in
//! m, forces per metre of depth (the engine is 2D, its discs cylinders 1 m long).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::io::table::Table;

/// One disc of the export, SI (absolute position in the harness's frame, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExportDisc {
    pub id: u32,
    pub pos: [f64; 2],
    pub radius: f64,
}

/// A bonded pair at the start; `None` on a side is a wall (`Some(false)` bottom).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExportBond {
    pub a: u32,
    pub b: BondEnd,
    pub cohesion_n: f64,
}

/// The second end of a bond: a disc or one of the two walls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BondEnd {
    Disc(u32),
    BottomWall,
    TopWall,
}

/// A disc's hydrodynamic force and torque as the harness wrote them (per m of depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldForce {
    pub id: u32,
    pub force: [f64; 2],
    pub torque: f64,
}

/// The case the harness exported, with the engine's lattice.
#[derive(Clone, Debug)]
pub struct YadeExport {
    pub dir: PathBuf,
    /// The harness's parameters (`setup.json: params`), by key.
    pub params: serde_json::Map<String, serde_json::Value>,
    pub nx: usize,
    pub ny: usize,
    /// Lattice spacing, m (the engine's arithmetic, checked against `LBM.log`).
    pub dx: f64,
    /// LB time step, s.
    pub dt_lb: f64,
    /// DEM substeps per LB step (`DemIterLbmIterRatio`).
    pub ratio: u64,
    pub dem_dt: f64,
    /// Wall thickness t (the boxes y < t and y > t + H), m.
    pub t_wall: f64,
    pub height: f64,
    pub assembly_length: f64,
    pub fluid_length: f64,
    pub assembly_corner: [f64; 2],
    pub removal_x: f64,
    /// The clear hole's lower and upper edges (y, m).
    pub hole_y: [f64; 2],
    pub mass0_kg_per_m: f64,
    pub discs: Vec<ExportDisc>,
    pub bonds: Vec<ExportBond>,
}

impl YadeExport {
    /// A parameter of the harness (`setup.json: params.KEY`) as a number.
    pub fn param(&self, key: &str) -> anyhow::Result<f64> {
        self.params
            .get(key)
            .and_then(|v| v.as_f64())
            .with_context(|| {
                format!(
                    "{}: setup.json has no number `params.{key}`",
                    self.dir.display()
                )
            })
    }

    /// RadFactor: the radius the fluid sees over the DEM radius.
    pub fn rad_factor(&self) -> anyhow::Result<f64> {
        self.param("RADFACTOR")
    }

    /// LB steps of the harness's ramp (`RAMP`; −1: four acoustic crossings of the predicted
    /// lattice, as the harness computes it).
    pub fn ramp_lb_steps(&self) -> anyhow::Result<u64> {
        let ramp = self.param("RAMP")?;
        if ramp >= 0.0 {
            return Ok(ramp as u64);
        }
        let nx_pred = self.nx as f64;
        Ok((4.0 * nx_pred * 3f64.sqrt()).round() as u64)
    }

    /// Reads an export folder; errors name the file and what is wrong.
    pub fn read(dir: &Path) -> anyhow::Result<Self> {
        let setup_path = dir.join("setup.json");
        let text = std::fs::read_to_string(&setup_path).with_context(|| {
            format!(
                "cannot read {} (is {} a harness export?)",
                setup_path.display(),
                dir.display()
            )
        })?;
        let setup: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not JSON", setup_path.display()))?;
        let num = |key: &str| -> anyhow::Result<f64> {
            let mut v = &setup;
            for part in key.split('.') {
                v = v
                    .get(part)
                    .with_context(|| format!("{}: no `{key}`", setup_path.display()))?;
            }
            v.as_f64()
                .with_context(|| format!("{}: `{key}` is not a number", setup_path.display()))
        };
        let pair = |key: &str| -> anyhow::Result<[f64; 2]> {
            let a = setup
                .get(key)
                .and_then(|v| v.as_array())
                .filter(|a| a.len() == 2)
                .with_context(|| {
                    format!("{}: `{key}` is not a pair of numbers", setup_path.display())
                })?;
            let g = |k: usize| {
                a[k].as_f64().with_context(|| {
                    format!("{}: `{key}` is not a pair of numbers", setup_path.display())
                })
            };
            Ok([g(0)?, g(1)?])
        };
        let params = setup
            .get("params")
            .and_then(|p| p.as_object())
            .cloned()
            .with_context(|| format!("{}: no `params` object", setup_path.display()))?;
        let dx_pred = num("lattice_predicted.dx_m")?;
        let (mut nx, mut ny) = (
            num("lattice_predicted.Nx")? as usize,
            num("lattice_predicted.Ny")? as usize,
        );
        let mut dt_lb = num("lattice_predicted.dt_s")?;
        let mut ratio = num("dem_substeps_per_lb_step")? as u64;
        let mut dx = dx_pred;
        let log_path = dir.join("LBM.log");
        if let Ok(log) = std::fs::read_to_string(&log_path) {
            let grab = |key: &str| -> Option<f64> {
                log.lines().find_map(|l| {
                    let l = l.trim();
                    let rest = l.strip_prefix(key)?.trim_start().strip_prefix('=')?;
                    rest.split_whitespace().next()?.parse().ok()
                })
            };
            let (lnx, lny) = (grab("Nx"), grab("Ny"));
            if let (Some(a), Some(b)) = (lnx, lny) {
                (nx, ny) = (a as usize, b as usize);
            }
            if let Some(d) = grab("dx") {
                // LBM.log prints six digits: the prediction (same arithmetic) keeps all.
                if ((d - dx_pred) / dx_pred).abs() > 1e-5 {
                    dx = d;
                }
            }
            if let Some(t) = grab("LBM dt") {
                if ((t - dt_lb) / dt_lb).abs() > 1e-5 {
                    dt_lb = t;
                }
            }
            if let Some(r) = grab("DemIterLbmIterRatio") {
                ratio = r as u64;
            }
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if nx < 3 || ny < 3 || !positive(dx) || !positive(dt_lb) || ratio == 0 {
            bail!("{}: the lattice ({nx} × {ny}, dx = {dx} m, Δt = {dt_lb} s, ratio {ratio}) is not usable", dir.display());
        }
        let corner = pair("assembly_corner_m")?;
        let discs = read_discs(&dir.join("assembly.csv"), corner)?;
        let bonds = read_bonds(&dir.join("bonds.csv"), &discs)?;
        Ok(YadeExport {
            dir: dir.to_path_buf(),
            params,
            nx,
            ny,
            dx,
            dt_lb,
            ratio,
            dem_dt: dt_lb / ratio as f64,
            t_wall: num("t_wall")?,
            height: num("height_m")?,
            assembly_length: num("assembly_length_m")?,
            fluid_length: num("fluid_length_m")?,
            assembly_corner: corner,
            removal_x: num("removal_x_m")?,
            hole_y: pair("hole_y_m")?,
            mass0_kg_per_m: num("mass0_kg_per_m")?,
            discs,
            bonds,
        })
    }
}

fn read_discs(path: &Path, corner: [f64; 2]) -> anyhow::Result<Vec<ExportDisc>> {
    let t = Table::read(path, &["id", "x_m", "y_m", "r_m"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        let id = t.required(
            k,
            "id",
            |v| v >= 0.0 && v.fract() == 0.0,
            "must be a whole number ≥ 0",
        )?;
        let x = t.required(k, "x_m", |_| true, "")?;
        let y = t.required(k, "y_m", |_| true, "")?;
        let r = t.required(k, "r_m", |v| v > 0.0, "must be > 0")?;
        out.push(ExportDisc {
            id: id as u32,
            pos: [x + corner[0], y + corner[1]],
            radius: r,
        });
    }
    Ok(out)
}

fn read_bonds(path: &Path, discs: &[ExportDisc]) -> anyhow::Result<Vec<ExportBond>> {
    let t = Table::read(path, &["id1", "id2", "cohesion_n"])?;
    let known = |v: f64| {
        v.fract() == 0.0 && (v == -1.0 || v == -2.0 || discs.iter().any(|d| d.id as f64 == v))
    };
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        let allowed = "must be the id of a disc of assembly.csv, −1 (bottom wall) or −2 (top wall)";
        let a = t.required(k, "id1", known, allowed)?;
        let b = t.required(k, "id2", known, allowed)?;
        let c = t.required(k, "cohesion_n", |v| v > 0.0, "must be > 0")?;
        let end = |v: f64| match v as i64 {
            -1 => BondEnd::BottomWall,
            -2 => BondEnd::TopWall,
            id => BondEnd::Disc(id as u32),
        };
        // A wall end always second.
        let (a, b) = if a < 0.0 { (b, a) } else { (a, b) };
        if a < 0.0 {
            return Err(t.error(k, "id2", "a bond between two walls").into());
        }
        out.push(ExportBond {
            a: a as u32,
            b: end(b),
            cohesion_n: c,
        });
    }
    Ok(out)
}

/// Reads `held_forces.csv` (`id,fx_n_m,fy_n_m,torque_n`).
pub fn read_held_forces(path: &Path) -> anyhow::Result<Vec<HeldForce>> {
    let t = Table::read(path, &["id", "fx_n_m", "fy_n_m", "torque_n"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        out.push(HeldForce {
            id: t.required(
                k,
                "id",
                |v| v >= 0.0 && v.fract() == 0.0,
                "must be a whole number ≥ 0",
            )? as u32,
            force: [
                t.required(k, "fx_n_m", |_| true, "")?,
                t.required(k, "fy_n_m", |_| true, "")?,
            ],
            torque: t.required(k, "torque_n", |_| true, "")?,
        });
    }
    Ok(out)
}

/// Writes `held_forces.csv` in the harness's format (atomically).
pub fn write_held_forces(path: &Path, forces: &[HeldForce]) -> anyhow::Result<()> {
    crate::io::atomic::write_atomic(path, |w| {
        let mut wr = csv::Writer::from_writer(w);
        wr.write_record(["id", "fx_n_m", "fy_n_m", "torque_n"])?;
        for f in forces {
            wr.write_record([
                f.id.to_string(),
                format!("{:e}", f.force[0]),
                format!("{:e}", f.force[1]),
                format!("{:e}", f.torque),
            ])?;
        }
        wr.flush()?;
        Ok(())
    })
}

/// The engine's saved x-velocity field (`lbm-nodes/Vx_NNNNNNNNNN`: `ny` lines of `nx`
/// values, m/s), as rows.
pub fn read_velocity_field(path: &Path) -> anyhow::Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(j, l)| {
            l.split_whitespace()
                .map(|v| {
                    v.parse::<f64>().with_context(|| {
                        format!("{}: line {}: `{v}` is not a number", path.display(), j + 1)
                    })
                })
                .collect()
        })
        .collect()
}
