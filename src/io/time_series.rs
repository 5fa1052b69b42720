//! The time-series CSV: one row per sample, a header naming each column with its unit
//! (columns documented in docs/outputs.md and in [`crate::run::series`]). Each
//! row is flushed as it is written, so a killed run keeps every row it produced.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

/// Appends rows to a CSV file. Each row goes to the file in one write; a write that fails
/// (disk full) is cut back off, so the file never ends in a truncated row.
pub struct CsvSeries {
    file: File,
    path: PathBuf,
    /// Bytes of whole rows in the file.
    len: u64,
}

impl CsvSeries {
    /// Creates `path` (truncating) and writes the header.
    pub fn create(path: &Path, header: &[String]) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut series = CsvSeries {
            file,
            path: path.to_path_buf(),
            len: 0,
        };
        series.write_record(header.iter().map(String::as_str))?;
        Ok(series)
    }

    /// Opens an existing series to append rows (its header is already there).
    pub fn append(path: &Path) -> anyhow::Result<Self> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open {} to append", path.display()))?;
        let len = file
            .metadata()
            .with_context(|| format!("cannot read {}", path.display()))?
            .len();
        Ok(CsvSeries {
            file,
            path: path.to_path_buf(),
            len,
        })
    }

    /// Writes one row of numbers: integers as integers, everything else in shortest
    /// round-trip scientific notation (exact, and readable by pandas/spreadsheets).
    pub fn push(&mut self, row: &[f64]) -> anyhow::Result<()> {
        let cells: Vec<String> = row.iter().map(|&v| format_number(v)).collect();
        self.write_record(cells.iter().map(String::as_str))
    }

    /// Writes one record in one write; on failure, cuts the file back to its whole rows.
    fn write_record<'a>(&mut self, cells: impl Iterator<Item = &'a str>) -> anyhow::Result<()> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(cells)?;
        let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
        let written = self.file.write_all(&bytes).and_then(|_| self.file.flush());
        if let Err(e) = written {
            // Best effort: the error is what the caller must see.
            self.file.set_len(self.len).ok();
            return Err(anyhow::Error::new(e).context(format!(
                "cannot write a row to {} (the rows before it are kept)",
                self.path.display()
            )));
        }
        self.len += bytes.len() as u64;
        Ok(())
    }
}
/// Formats one value of a time series.
pub fn format_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:e}")
    }
}
