//! The `.pvd` collection of a run's frames: the files with their times, rewritten
//! atomically after each added frame (ParaView opens it as one time series).

use std::path::PathBuf;

use crate::error::Result;

/// A `.pvd` collection, rewritten (atomically) after every added file.
pub struct PvdCollection {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdCollection {
    /// A collection written at `path`.
    pub fn new(path: PathBuf) -> Self {
        Self { path, entries: Vec::new() }
    }

    /// A collection with the entries of an earlier part of the run (resume).
    pub fn with_entries(path: PathBuf, entries: Vec<(f64, String)>) -> Self {
        Self { path, entries }
    }

    /// The (time [s], file) entries so far.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Add a data file (relative to the collection) at time `t` [s] and rewrite the
    /// collection. A file already listed is listed once, with its latest time.
    pub fn add(&mut self, t: f64, file: &str) -> Result<()> {
        self.entries.retain(|(_, f)| f != file);
        self.entries.push((t, file.to_string()));
        self.write()
    }

    /// Write the collection as it stands.
    pub fn write(&self) -> Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in &self.entries {
            s.push_str(&format!("    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        super::atomic::write_bytes(&self.path, s.as_bytes())
    }
}
