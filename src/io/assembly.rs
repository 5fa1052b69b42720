//! The assembly file (`erosim pack`, `grains.assembly.csv`): `id,x_m,y_m,r_m`, one grain a
//! row, positions relative to the assembly's lower left corner (m).

use std::path::Path;

use crate::dem::packing::Packing;
use crate::io::table::Table;

impl Packing {
    /// Writes `id,x_m,y_m,r_m` (atomically).
    pub fn save_csv(&self, path: &Path) -> anyhow::Result<()> {
        crate::io::atomic::write_atomic(path, |w| {
            let mut wr = csv::Writer::from_writer(w);
            wr.write_record(["id", "x_m", "y_m", "r_m"])?;
            for (k, (p, r)) in self.pos.iter().zip(&self.radius).enumerate() {
                wr.write_record([
                    k.to_string(),
                    format!("{:e}", p[0]),
                    format!("{:e}", p[1]),
                    format!("{r:e}"),
                ])?;
            }
            wr.flush()?;
            Ok(())
        })
    }

    /// Reads `id,x_m,y_m,r_m` into the box [0, width] × [0, height]; refuses bad numbers,
    /// duplicate ids, grains outside the box and grains that overlap by more than
    /// [`MAX_CSV_OVERLAP`] of the smaller radius (coincident ones included), naming the rows.
    pub fn load_csv(path: &Path, width: f64, height: f64) -> anyhow::Result<Self> {
        let t = Table::read(path, &["id", "x_m", "y_m", "r_m"])?;
        let mut p = Packing {
            width,
            height,
            ..Default::default()
        };
        let mut ids = std::collections::HashMap::new();
        for k in 0..t.rows.len() {
            let id = t.text(k, "id");
            let Ok(id) = id.parse::<u64>() else {
                return Err(t
                    .error(k, "id", format!("`{id}` must be a whole number ≥ 0"))
                    .into());
            };
            if let Some(first) = ids.insert(id, k) {
                return Err(t
                    .error(
                        k,
                        "id",
                        format!(
                            "{id} is also the id of row {}: ids must be unique",
                            first + 1
                        ),
                    )
                    .into());
            }
            let x = t.required(k, "x_m", |_| true, "")?;
            let y = t.required(k, "y_m", |_| true, "")?;
            let r = t.required(k, "r_m", |r| r > 0.0, "must be > 0 (m)")?;
            // Generated assemblies press on their walls by up to ~1e-3 d: allow 1 % of r.
            let tol = 1e-2 * r;
            if x - r < -tol || x + r > width + tol || y - r < -tol || y + r > height + tol {
                return Err(t
                    .error(k, "x_m", format!("the grain at ({x}, {y}) m of radius {r} m lies outside the box [0, {width}] × [0, {height}] m"))
                    .into());
            }
            p.pos.push([x, y]);
            p.radius.push(r);
        }
        if let Some((i, j, overlap)) = p.worst_overlap() {
            let what = if overlap >= 1.0 - 1e-9 {
                "is at the same position as".to_string()
            } else {
                format!("overlaps by {:.1} % of the smaller radius", 100.0 * overlap)
            };
            return Err(t
                .error(j, "x_m", format!("the grain {what} the grain of row {} (at most {:.0} % allowed: grains of an assembly may touch, not overlap)", i + 1, 100.0 * MAX_CSV_OVERLAP))
                .into());
        }
        Ok(p)
    }

    /// The first pair (i < j, by j) whose overlap, relative to the smaller radius, exceeds
    /// [`MAX_CSV_OVERLAP`], with that overlap (≥ 1 for coincident centres). Cell lists of
    /// the largest diameter: O(n).
    fn worst_overlap(&self) -> Option<(usize, usize, f64)> {
        let r_max = self.radius.iter().cloned().fold(0.0, f64::max);
        let cell = 2.0 * r_max;
        let key = |q: &[f64; 2]| ((q[0] / cell).floor() as i64, (q[1] / cell).floor() as i64);
        let mut cells: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
        for (j, q) in self.pos.iter().enumerate() {
            let (cx, cy) = key(q);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for &i in cells.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                        let (a, b) = (self.pos[i], self.pos[j]);
                        let dist = (a[0] - b[0]).hypot(a[1] - b[1]);
                        let smaller = self.radius[i].min(self.radius[j]);
                        let overlap = ((self.radius[i] + self.radius[j] - dist) / smaller).min(1.0);
                        if overlap > MAX_CSV_OVERLAP {
                            return Some((i, j, overlap));
                        }
                    }
                }
            }
            cells.entry((cx, cy)).or_default().push(j);
        }
        None
    }
}

/// The largest overlap of two grains of an assembly file, as a fraction of the smaller
/// radius (generated assemblies stay below ~0.5 %).
pub const MAX_CSV_OVERLAP: f64 = 0.05;
