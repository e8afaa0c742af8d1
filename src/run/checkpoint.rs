//! Checkpoint files: a versioned header (JSON) and named binary sections, written
//! atomically. A checkpoint holds everything a run needs to continue bit for bit on the
//! CPU path: the solver's state (all six Gear values and the contact springs of the DEM;
//! the populations, mass, types, tau and fill of the LBM), its running measurements, and
//! the driver's place in the output series.
//!
//! Layout: the magic line `granflow checkpoint\n`, a little-endian u32 format version, a
//! u64 header length, the header (JSON: metadata and the section table), then the sections'
//! bytes back to back.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::error::{Error, Result};

/// First bytes of every checkpoint file.
pub const MAGIC: &[u8] = b"granflow checkpoint\n";

/// Format version; a checkpoint of another version is refused.
pub const VERSION: u32 = 1;

/// The checkpoint's identity, checked on resume against the run it continues.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// Format version ([`VERSION`]).
    pub version: u32,
    /// Program version that wrote it.
    pub program: String,
    /// "dem" or "lbm".
    pub solver: String,
    /// "cpu" or "gpu".
    pub backend: String,
    /// FNV-1a hash of the effective config text: a resume must use the same config.
    pub config_hash: String,
    /// Step and simulated time [s] of the state.
    pub step: u64,
    /// Simulated time [s].
    pub t: f64,
}

impl Header {
    /// `Err` naming the first of solver, backend and config hash in which this checkpoint
    /// differs from the run that wants to continue from it (in `out`).
    pub fn matches(&self, solver: &str, backend: &str, config_hash: &str, out: &Path) -> Result<()> {
        for (what, have, want) in [("solver", self.solver.as_str(), solver), ("backend", self.backend.as_str(), backend), ("config hash", self.config_hash.as_str(), config_hash)] {
            if have != want {
                let why = if what == "config hash" { " (config.toml was changed)" } else { "" };
                return Err(Error::Config(format!(
                    "--resume {}: the checkpoint's {what} is {have}, this run's is {want}{why}: nothing was changed; start a new run instead",
                    out.display()
                )));
            }
        }
        Ok(())
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Table {
    header: Header,
    /// Section name -> (offset, length) in bytes after the header.
    sections: BTreeMap<String, (u64, u64)>,
}

/// Named sections being collected for one checkpoint.
#[derive(Debug, Default)]
pub struct Sections {
    map: BTreeMap<String, Vec<u8>>,
}

impl Sections {
    /// Store plain numbers (f64, u32, u64, ...) under `name`.
    pub fn put<T: bytemuck::Pod>(&mut self, name: &str, values: &[T]) {
        self.map.insert(name.to_string(), bytemuck::cast_slice(values).to_vec());
    }

    /// Store a serialisable value as JSON under `name` (f64 values round-trip exactly).
    pub fn put_json<T: Serialize>(&mut self, name: &str, value: &T) -> Result<()> {
        let text = serde_json::to_vec(value).map_err(|e| Error::Output(format!("checkpoint section {name}: {e}")))?;
        self.map.insert(name.to_string(), text);
        Ok(())
    }

    /// The numbers stored under `name`.
    pub fn get<T: bytemuck::Pod>(&self, name: &str) -> Result<Vec<T>> {
        let b = self.bytes(name)?;
        let size = std::mem::size_of::<T>();
        if b.len() % size != 0 {
            return Err(Error::Input(format!("checkpoint section {name}: {} bytes is not a whole number of {size}-byte values", b.len())));
        }
        // copy: the bytes need not be aligned for T
        let mut v = vec![T::zeroed(); b.len() / size];
        bytemuck::cast_slice_mut(&mut v).copy_from_slice(b);
        Ok(v)
    }

    /// The numbers stored under `name`, which must be `len` of them.
    pub fn get_len<T: bytemuck::Pod>(&self, name: &str, len: usize) -> Result<Vec<T>> {
        let v = self.get(name)?;
        if v.len() != len {
            return Err(Error::Input(format!("checkpoint section {name} holds {} values, the run needs {len}: the checkpoint is of another scene", v.len())));
        }
        Ok(v)
    }

    /// The value stored as JSON under `name`.
    pub fn get_json<T: DeserializeOwned>(&self, name: &str) -> Result<T> {
        serde_json::from_slice(self.bytes(name)?).map_err(|e| Error::Input(format!("checkpoint section {name}: {e}")))
    }

    fn bytes(&self, name: &str) -> Result<&[u8]> {
        self.map.get(name).map(|v| v.as_slice()).ok_or_else(|| Error::Input(format!("checkpoint has no section `{name}`")))
    }
}

/// FNV-1a 64 of a text, as 16 hex digits (identifies the effective config).
pub fn text_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Write a checkpoint atomically (temporary file, flushed, fsynced, renamed).
pub fn write(path: &Path, header: &Header, sections: &Sections) -> Result<()> {
    let mut offset = 0u64;
    let mut table = Table { header: header.clone(), sections: BTreeMap::new() };
    for (name, b) in &sections.map {
        table.sections.insert(name.clone(), (offset, b.len() as u64));
        offset += b.len() as u64;
    }
    let head = serde_json::to_vec(&table).map_err(|e| Error::Output(format!("checkpoint header: {e}")))?;
    crate::output::atomic::write_file(path, |w| {
        w.write_all(MAGIC)?;
        w.write_all(&VERSION.to_le_bytes())?;
        w.write_all(&(head.len() as u64).to_le_bytes())?;
        w.write_all(&head)?;
        for b in sections.map.values() {
            w.write_all(b)?;
        }
        Ok(())
    })
}

/// Read only the header of a checkpoint (to check it before a resume touches anything).
pub fn read_header(path: &Path) -> Result<Header> {
    let bad = |m: String| Error::Input(format!("checkpoint {}: {m}", path.display()));
    let mut f = std::fs::File::open(path).map_err(|e| Error::Io(format!("reading checkpoint {}", path.display()), e))?;
    let mut head = vec![0u8; MAGIC.len() + 12];
    f.read_exact(&mut head).map_err(|_| bad("truncated".into()))?;
    if !head.starts_with(MAGIC) {
        return Err(bad("not a granflow checkpoint".into()));
    }
    let rest = &head[MAGIC.len()..];
    let version = u32::from_le_bytes(rest[0..4].try_into().unwrap());
    if version != VERSION {
        return Err(bad(format!("format version {version}, this program reads version {VERSION}")));
    }
    let hlen = u64::from_le_bytes(rest[4..12].try_into().unwrap());
    if hlen > 1 << 30 {
        return Err(bad("header too long".into()));
    }
    let mut text = vec![0u8; hlen as usize];
    f.read_exact(&mut text).map_err(|_| bad("truncated header".into()))?;
    let table: Table = serde_json::from_slice(&text).map_err(|e| bad(format!("header: {e}")))?;
    Ok(table.header)
}

/// Read a checkpoint: its header and sections. A file of another format version, a
/// truncated file or one that is not a checkpoint is refused with the reason.
pub fn read(path: &Path) -> Result<(Header, Sections)> {
    let bad = |m: String| Error::Input(format!("checkpoint {}: {m}", path.display()));
    let mut f = std::fs::File::open(path).map_err(|e| Error::Io(format!("reading checkpoint {}", path.display()), e))?;
    let mut all = Vec::new();
    f.read_to_end(&mut all).map_err(|e| Error::Io(format!("reading checkpoint {}", path.display()), e))?;
    if !all.starts_with(MAGIC) {
        return Err(bad("not a granflow checkpoint".into()));
    }
    let rest = &all[MAGIC.len()..];
    if rest.len() < 12 {
        return Err(bad("truncated".into()));
    }
    let version = u32::from_le_bytes(rest[0..4].try_into().unwrap());
    if version != VERSION {
        return Err(bad(format!("format version {version}, this program reads version {VERSION}")));
    }
    let hlen = u64::from_le_bytes(rest[4..12].try_into().unwrap()) as usize;
    let body = &rest[12..];
    if body.len() < hlen {
        return Err(bad("truncated header".into()));
    }
    let table: Table = serde_json::from_slice(&body[..hlen]).map_err(|e| bad(format!("header: {e}")))?;
    let data = &body[hlen..];
    let mut sections = Sections::default();
    for (name, (off, len)) in table.sections {
        let (off, len) = (off as usize, len as usize);
        if off.checked_add(len).is_none_or(|end| end > data.len()) {
            return Err(bad(format!("truncated in section {name}")));
        }
        sections.map.insert(name, data[off..off + len].to_vec());
    }
    Ok((table.header, sections))
}
