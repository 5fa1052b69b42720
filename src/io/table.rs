//! Reading the CSV files users write (assemblies, obstacles, lab tests and series): every
//! error names the file, the row (1 = the first row after the header), the column and the
//! value, and what is allowed.

use std::path::{Path, PathBuf};

/// A CSV file read whole: its header and rows (cells trimmed).
pub struct Table {
    pub path: PathBuf,
    pub header: Vec<String>,
    pub rows: Vec<csv::StringRecord>,
}

/// An error in a user's CSV file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct TableError {
    pub path: PathBuf,
    pub message: String,
}

impl Table {
    /// Reads `path`; refuses a file without a header or without rows, rows of another
    /// width than the header, and a header without each of `required`.
    pub fn read(path: &Path, required: &[&str]) -> Result<Table, TableError> {
        let err = |message: String| TableError {
            path: path.into(),
            message,
        };
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| err(format!("cannot read: {e}")))?;
        let header: Vec<String> = r
            .headers()
            .map_err(|e| err(format!("cannot read the header: {e}")))?
            .iter()
            .map(String::from)
            .collect();
        if header.iter().all(|h| h.is_empty()) {
            return Err(err(format!(
                "the file is empty: it needs a header naming {} and one row per entry",
                required.join(", ")
            )));
        }
        for (k, h) in header.iter().enumerate() {
            if header[..k].contains(h) {
                return Err(err(format!("column `{h}` appears twice in the header")));
            }
        }
        for col in required {
            if !header.iter().any(|h| h == col) {
                return Err(err(format!(
                    "missing column `{col}`; the header must name {} (found: {})",
                    required.join(", "),
                    header.join(", ")
                )));
            }
        }
        let mut rows = Vec::new();
        for (k, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| err(format!("row {}: {e}", k + 1)))?;
            rows.push(rec);
        }
        if rows.is_empty() {
            return Err(err("the file has a header but no rows".into()));
        }
        Ok(Table {
            path: path.into(),
            header,
            rows,
        })
    }

    /// The error for `row` (0-based), `column`, with `message`.
    pub fn error(&self, row: usize, column: &str, message: impl std::fmt::Display) -> TableError {
        TableError {
            path: self.path.clone(),
            message: format!("row {}, column `{column}`: {message}", row + 1),
        }
    }

    /// The text of `column` in `row` (0-based; "" where the column is absent).
    pub fn text(&self, row: usize, column: &str) -> &str {
        self.header
            .iter()
            .position(|h| h == column)
            .and_then(|c| self.rows[row].get(c))
            .unwrap_or("")
    }

    /// The number in `column` of `row`, None for an empty cell; refuses text that is not a
    /// number and non-finite values, naming the value.
    pub fn number(&self, row: usize, column: &str) -> Result<Option<f64>, TableError> {
        let text = self.text(row, column);
        if text.is_empty() {
            return Ok(None);
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) => Err(self.error(row, column, format!("`{text}` must be a finite number"))),
            Err(_) => Err(self.error(row, column, format!("`{text}` is not a number"))),
        }
    }

    /// The number in `column` of `row`, which must be there and pass `ok` (`allowed` says
    /// what passes).
    pub fn required(
        &self,
        row: usize,
        column: &str,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64, TableError> {
        let v = self
            .number(row, column)?
            .ok_or_else(|| self.error(row, column, "the cell is empty; a number is needed"))?;
        self.check(row, column, v, ok, allowed)
    }

    /// The number in `column` of `row` if there, passing `ok`.
    pub fn optional(
        &self,
        row: usize,
        column: &str,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<Option<f64>, TableError> {
        self.number(row, column)?
            .map(|v| self.check(row, column, v, ok, allowed))
            .transpose()
    }

    fn check(
        &self,
        row: usize,
        column: &str,
        v: f64,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64, TableError> {
        if ok(v) {
            Ok(v)
        } else {
            Err(self.error(row, column, format!("{v} {allowed}")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Result<Table, TableError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, text).unwrap();
        Table::read(&path, &["a", "b"])
    }

    #[test]
    fn errors_name_the_row_the_column_and_the_value() {
        let t = table("a,b\n1,x\n2,inf\n,3\n").unwrap();
        let e = t.number(0, "b").unwrap_err().to_string();
        assert!(e.ends_with("row 1, column `b`: `x` is not a number"), "{e}");
        let e = t.number(1, "b").unwrap_err().to_string();
        assert!(
            e.contains("row 2, column `b`: `inf` must be a finite number"),
            "{e}"
        );
        assert_eq!(t.number(2, "a").unwrap(), None);
        let e = t
            .required(2, "a", |v| v > 0.0, "must be > 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 3, column `a`: the cell is empty"), "{e}");
        let e = t
            .required(0, "a", |v| v > 1.0, "must be > 1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1, column `a`: 1 must be > 1"), "{e}");
        for (text, message) in [
            ("", "the file is empty"),
            ("a,b\n", "a header but no rows"),
            ("a,c\n1,2\n", "missing column `b`"),
            ("a,b,a\n1,2,3\n", "column `a` appears twice"),
            ("a,b\n1,2,3\n", "row 1"),
        ] {
            let e = table(text).err().expect(text).to_string();
            assert!(e.contains(message), "{text:?}: {e}");
        }
    }
}
