//! CSV time series written line by line (flushed, so a stopped run keeps what it wrote).
//! A series is append-only: a resumed run cuts it back to the length its checkpoint
//! recorded and goes on from there, so no row is lost or written twice.

use std::io::{Seek, Write};
use std::path::Path;

use crate::error::{Error, Result};

/// A CSV file with a fixed header. Each row goes to the file in one write; a row that
/// cannot be written whole (a full disk) is cut off again, so the file always ends with a
/// complete row.
pub struct CsvSeries {
    file: std::fs::File,
    columns: usize,
    name: String,
    len: u64,
}

impl CsvSeries {
    /// Create the file and write the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let f = std::fs::File::create(path).map_err(|e| Error::Io(format!("creating {}", path.display()), e))?;
        let mut s = Self { file: f, columns: header.len(), name: path.display().to_string(), len: 0 };
        s.line(&header.join(","))?;
        Ok(s)
    }

    /// Open an existing series and cut it back to its first `len` bytes (the length a
    /// checkpoint recorded), to append after them.
    pub fn resume(path: &Path, columns: usize, len: u64) -> Result<Self> {
        let io = |e| Error::Io(format!("resuming {}", path.display()), e);
        let mut f = std::fs::OpenOptions::new().write(true).open(path).map_err(io)?;
        let have = f.metadata().map_err(io)?.len();
        if have < len {
            return Err(Error::Input(format!("{} holds {have} bytes, fewer than the {len} its checkpoint recorded", path.display())));
        }
        f.set_len(len).map_err(io)?;
        f.seek(std::io::SeekFrom::Start(len)).map_err(io)?;
        Ok(Self { file: f, columns, name: path.display().to_string(), len })
    }

    /// Append one row (must have as many values as the header).
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        assert_eq!(values.len(), self.columns, "CSV row width");
        let line: Vec<String> = values.iter().map(|v| format!("{v:.9e}")).collect();
        self.line(&line.join(","))
    }

    fn line(&mut self, text: &str) -> Result<()> {
        let row = format!("{text}\n");
        if let Err(e) = self.file.write_all(row.as_bytes()) {
            // back to the last complete row
            let _ = self.file.set_len(self.len);
            let _ = self.file.seek(std::io::SeekFrom::Start(self.len));
            return Err(Error::Io(format!("writing {}", self.name), e));
        }
        self.len += row.len() as u64;
        Ok(())
    }

    /// Bytes written so far (header included).
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True before the header is written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Make the rows written so far durable (before a checkpoint records the length).
    pub fn sync(&mut self) -> Result<()> {
        self.file.sync_data().map_err(|e| Error::Io(format!("syncing {}", self.name), e))
    }
}

/// The columns of a per-obstacle series: `t_s`, then `NAME_COMPONENT` for each obstacle and
/// component (`obstacle_force.csv` of both solvers).
pub fn per_obstacle_columns(names: &[String], components: &[&str]) -> Vec<String> {
    std::iter::once("t_s".to_string()).chain(names.iter().flat_map(|n| components.iter().map(move |c| format!("{n}_{c}")))).collect()
}
