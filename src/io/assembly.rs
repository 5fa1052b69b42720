//! The assembly file (`erosim pack`, `grains.assembly.csv`): `id,x_m,y_m,r_m`, one grain a
//! row, positions relative to the assembly's lower left corner (m).

use std::path::Path;

use anyhow::Context;

use crate::dem::packing::Packing;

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

    /// Reads `id,x_m,y_m,r_m` into the box [0, width] × [0, height].
    pub fn load_csv(path: &Path, width: f64, height: f64) -> anyhow::Result<Self> {
        #[derive(serde::Deserialize)]
        struct Row {
            #[allow(dead_code)]
            id: u64,
            x_m: f64,
            y_m: f64,
            r_m: f64,
        }
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .with_context(|| format!("cannot read assembly {}", path.display()))?;
        let mut p = Packing {
            width,
            height,
            ..Default::default()
        };
        for (k, row) in rdr.deserialize::<Row>().enumerate() {
            let row = row.with_context(|| format!("{}: row {}", path.display(), k + 1))?;
            anyhow::ensure!(
                row.r_m > 0.0 && row.r_m.is_finite(),
                "{}: row {}: radius r_m = {} must be > 0",
                path.display(),
                k + 1,
                row.r_m
            );
            // Generated assemblies press on their walls by up to ~1e-3 d: allow 1 % of r.
            let tol = 1e-2 * row.r_m;
            anyhow::ensure!(
                row.x_m - row.r_m >= -tol && row.x_m + row.r_m <= width + tol && row.y_m - row.r_m >= -tol && row.y_m + row.r_m <= height + tol,
                "{}: row {}: grain at ({}, {}) m of radius {} m lies outside the box [0, {width}] × [0, {height}] m",
                path.display(),
                k + 1,
                row.x_m,
                row.y_m,
                row.r_m
            );
            p.pos.push([row.x_m, row.y_m]);
            p.radius.push(row.r_m);
        }
        Ok(p)
    }
}
