//! The time-series CSV: one row per sample, a header naming each column with its unit
//! (columns documented in docs/outputs.md and in [`crate::run::series`]). Each
//! row is flushed as it is written, so a killed run keeps every row it produced.

use std::fs::File;
use std::path::Path;

use anyhow::Context;

/// Appends rows to a CSV file.
pub struct CsvSeries {
    writer: csv::Writer<File>,
}

impl CsvSeries {
    /// Creates `path` (truncating) and writes the header.
    pub fn create(path: &Path, header: &[String]) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut writer = csv::Writer::from_writer(file);
        writer.write_record(header)?;
        writer.flush()?;
        Ok(CsvSeries { writer })
    }

    /// Opens an existing series to append rows (its header is already there).
    pub fn append(path: &Path) -> anyhow::Result<Self> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open {} to append", path.display()))?;
        Ok(CsvSeries {
            writer: csv::Writer::from_writer(file),
        })
    }

    /// Writes one row of numbers and flushes: integers as integers, everything else in
    /// shortest round-trip scientific notation (exact, and readable by pandas/spreadsheets).
    pub fn push(&mut self, row: &[f64]) -> anyhow::Result<()> {
        self.writer
            .write_record(row.iter().map(|&v| format_number(v)))?;
        self.writer.flush()?;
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
