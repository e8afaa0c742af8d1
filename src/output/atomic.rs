//! Safe writes: every output file is written under a temporary name in its own folder,
//! flushed, checked, fsynced and renamed into place, so a full disk, a read-only folder or
//! a killed process never leaves a truncated file under the final name, and the previous
//! complete version of the file stays where it was.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The temporary name of `path`: `.NAME.PID.tmp` beside it (hidden, not matched by the
/// `*.vtu` / `*.vti` / `*.csv` patterns of readers, and its own for each process, so that
/// two runs storing the same settled state at once do not write into one file).
pub fn temporary_name(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write `path` through `fill`: into the temporary file, then flush, fsync and rename. On
/// any failure the temporary file is removed, `path` keeps its previous content, and the
/// error names the file and the cause.
pub fn write_file(path: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<()> {
    let tmp = temporary_name(path);
    let fail = |e: std::io::Error| {
        let _ = std::fs::remove_file(&tmp);
        Error::Io(format!("writing {}", path.display()), e)
    };
    let file = File::create(&tmp).map_err(fail)?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    fill(&mut w).map_err(fail)?;
    w.flush().map_err(fail)?;
    let file = w.into_inner().map_err(|e| fail(e.into_error()))?;
    file.sync_all().map_err(fail)?;
    drop(file);
    std::fs::rename(&tmp, path).map_err(fail)?;
    sync_folder(path);
    Ok(())
}

/// Write bytes to `path` safely ([`write_file`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_file(path, |w| w.write_all(bytes))
}

/// Make a rename in the folder of `path` durable (best effort: not every platform can
/// open a folder).
pub fn sync_folder(path: &Path) {
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
}

