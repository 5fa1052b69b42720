//! The `[obstacles]` section: fixed disks (inline and from a CSV file), checked against the
//! domain and the open sides, and rasterised into the interior solid map.

use std::path::Path;

use super::config::{Boundaries, Disk, Obstacles};
use super::error::{finite, invalid, positive, ScenarioError};
use super::sides::{is_open, side_key, spec_of, Lattice};
use crate::lbm::boundary::Side;
use crate::lbm::FLUID;

/// The fixed disks, every one checked, and the solid map they make.
pub(super) struct ResolvedObstacles {
    pub disks: Vec<Disk>,
    /// Interior solid map: [`FLUID`] or the disk index.
    pub solid: Vec<u32>,
    pub fluid_nodes: usize,
}

/// Reads, checks and rasterises the obstacles of `spec` (CSV paths relative to `base_dir`).
pub(super) fn resolve_obstacles(
    spec: &Obstacles,
    b: &Boundaries,
    lattice: &Lattice,
    base_dir: &Path,
) -> Result<ResolvedObstacles, ScenarioError> {
    let Lattice { h, nx, ny, eff, .. } = *lattice;
    let mut disks = spec.disks.clone();
    let inline = disks.len();
    if let Some(csv_path) = &spec.csv {
        disks.extend(read_disks_csv(&base_dir.join(csv_path))?);
    }
    let mut solid = vec![FLUID; nx * ny];
    for (k, d) in disks.iter().enumerate() {
        let key = if k < inline {
            format!("obstacles.disks[{k}]")
        } else {
            format!("obstacles.csv (row {})", k - inline + 1)
        };
        let cx = finite(&format!("{key}.x_m"), d.x_m)?;
        let cy = finite(&format!("{key}.y_m"), d.y_m)?;
        let rad = positive(&format!("{key}.radius_m"), d.radius_m)?;
        if cx - rad < 0.0 || cx + rad > eff[0] || cy - rad < 0.0 || cy + rad > eff[1] {
            return Err(invalid(
                key,
                format!("{{ x_m = {cx}, y_m = {cy}, radius_m = {rad} }}"),
                format!(
                    "the disk must lie inside the domain [0, {:.6e}] × [0, {:.6e}] m",
                    eff[0], eff[1]
                ),
            ));
        }
        // Open sides carry Zou–He nodes: keep a clearance of one lattice spacing so that no
        // boundary node is solid or closed in by a solid.
        let clear = [
            (Side::Left, cx - rad),
            (Side::Right, eff[0] - cx - rad),
            (Side::Bottom, cy - rad),
            (Side::Top, eff[1] - cy - rad),
        ];
        if let Some((s, gap)) = clear
            .iter()
            .find(|(s, gap)| is_open(spec_of(b, *s)) && *gap < h)
        {
            return Err(invalid(key, format!("{{ x_m = {cx}, y_m = {cy}, radius_m = {rad} }}"), format!("the disk is {gap:.3e} m from the open side `{}`: keep obstacles at least one lattice spacing (h = {h:e} m) away from pressure/velocity boundaries", side_key(*s))));
        }
        if rasterise_disk(&mut solid, lattice, [cx, cy], rad, k as u32) == 0 {
            return Err(invalid(format!("{key}.radius_m"), rad, format!("the disk covers no lattice node at h = {h:e} m: use a radius of at least h or refine the resolution")));
        }
    }
    let fluid_nodes = solid.iter().filter(|&&o| o == FLUID).count();
    if fluid_nodes == 0 {
        return Err(invalid(
            "obstacles",
            format!("{} disks", disks.len()),
            "the obstacles cover every node: no fluid left",
        ));
    }
    Ok(ResolvedObstacles {
        disks,
        solid,
        fluid_nodes,
    })
}

/// Marks the nodes strictly inside the disk at `center` (m) of radius `radius` (m) as
/// owned by `owner`; returns how many it covers.
fn rasterise_disk(
    solid: &mut [u32],
    lattice: &Lattice,
    center: [f64; 2],
    radius: f64,
    owner: u32,
) -> usize {
    let Lattice {
        h, nx, ny, first, ..
    } = *lattice;
    let [cx, cy] = center;
    let mut covered = 0;
    let (x0, x1) = (
        ((cx - radius - first[0]) / h).floor().max(0.0) as usize,
        (((cx + radius - first[0]) / h).ceil() as usize).min(nx - 1),
    );
    let (y0, y1) = (
        ((cy - radius - first[1]) / h).floor().max(0.0) as usize,
        (((cy + radius - first[1]) / h).ceil() as usize).min(ny - 1),
    );
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (first[0] + x as f64 * h, first[1] + y as f64 * h);
            if (px - cx).powi(2) + (py - cy).powi(2) < radius * radius {
                solid[y * nx + x] = owner;
                covered += 1;
            }
        }
    }
    covered
}

/// Reads disks from a CSV file with header `x_m,y_m,radius_m`.
fn read_disks_csv(path: &Path) -> Result<Vec<Disk>, ScenarioError> {
    let err = |e: crate::io::table::TableError| ScenarioError::ObstacleCsv {
        path: path.into(),
        message: e.message,
    };
    let t = crate::io::table::Table::read(path, &["x_m", "y_m", "radius_m"]).map_err(err)?;
    (0..t.rows.len())
        .map(|k| {
            Ok(Disk {
                x_m: t.required(k, "x_m", |_| true, "").map_err(err)?,
                y_m: t.required(k, "y_m", |_| true, "").map_err(err)?,
                radius_m: t
                    .required(k, "radius_m", |r| r > 0.0, "must be > 0 (m)")
                    .map_err(err)?,
            })
        })
        .collect()
}
