//! CSV time series written line by line (flushed, so a stopped run keeps what it wrote).

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// A CSV file with a fixed header.
pub struct CsvSeries {
    file: std::io::BufWriter<std::fs::File>,
    columns: usize,
    name: String,
}

impl CsvSeries {
    /// Create the file and write the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let f = std::fs::File::create(path).map_err(|e| Error::Io(format!("creating {}", path.display()), e))?;
        let mut s = Self { file: std::io::BufWriter::new(f), columns: header.len(), name: path.display().to_string() };
        writeln!(s.file, "{}", header.join(",")).map_err(|e| Error::Io(s.name.clone(), e))?;
        Ok(s)
    }

    /// Append one row (must have as many values as the header).
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        assert_eq!(values.len(), self.columns, "CSV row width");
        let line: Vec<String> = values.iter().map(|v| format!("{v:.9e}")).collect();
        writeln!(self.file, "{}", line.join(",")).map_err(|e| Error::Io(self.name.clone(), e))?;
        self.file.flush().map_err(|e| Error::Io(self.name.clone(), e))
    }
}
