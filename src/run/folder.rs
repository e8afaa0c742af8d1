//! The run folder: created new or empty, never overwriting a finished run; `run.json`
//! records the program version, the git commit it was built from (when known), the
//! config the run came from, the backend and the run's status, so that `run --resume DIR`
//! can continue it in place.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::Backend;
use crate::error::{Error, Result};

/// Name of the checkpoint file inside the run folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Name of the record file inside the run folder.
pub const RECORD: &str = "run.json";

/// Where a run stands (`run.json`'s `status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Running, or killed without a chance to say so.
    Running,
    /// Ended normally.
    Finished,
    /// Stopped by a signal after a checkpoint.
    Interrupted,
    /// Stopped by a divergence or an output failure (see `summary.json`'s `stopped`).
    Stopped,
}

/// `run.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    /// Program name and version.
    pub program: String,
    /// Git commit the program was built from, when known.
    pub commit: Option<String>,
    /// The config file the run was started from (absolute); relative paths in the config
    /// resolve against its folder. The effective config is `config.toml` here.
    pub config_path: PathBuf,
    /// The `--set` overrides of the command line (already part of `config.toml`).
    pub overrides: Vec<String>,
    /// Backend.
    pub backend: Backend,
    /// Adapter filter of the command line.
    pub adapter: Option<String>,
    /// Status.
    pub status: Status,
    /// How many times the run was resumed.
    pub resumed: u32,
}

/// Program name and version, as recorded in run folders and checkpoints.
pub fn program() -> String {
    format!("granflow-gpu {}", env!("CARGO_PKG_VERSION"))
}

/// The git commit of the build, when the build could read it.
pub fn commit() -> Option<String> {
    option_env!("GRANFLOW_GIT_COMMIT").filter(|c| !c.is_empty()).map(String::from)
}

impl RunRecord {
    /// Read `run.json` of a run folder.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(RECORD);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Error::Config(format!("--resume {}: cannot read {RECORD} ({e}): not a run folder of this program", dir.display())))?;
        serde_json::from_str(&text).map_err(|e| Error::Config(format!("--resume {}: {RECORD}: {e}", dir.display())))
    }

    /// Write `run.json` into a run folder.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Output(e.to_string()))?;
        crate::output::atomic::write_bytes(&dir.join(RECORD), text.as_bytes())
    }

    /// Set the status and write the record.
    pub fn set_status(&mut self, dir: &Path, status: Status) -> Result<()> {
        self.status = status;
        self.write(dir)
    }
}

/// Prepare the output folder: it must not exist or be empty (nothing already written is
/// overwritten).
pub fn prepare_out_dir(out: &Path) -> Result<()> {
    if out.exists() {
        let mut it = std::fs::read_dir(out).map_err(|e| Error::Io(format!("reading {}", out.display()), e))?;
        if it.next().is_some() {
            let hint = if out.join(CHECKPOINT).exists() { format!("; to continue it, run --resume {}", out.display()) } else { String::new() };
            return Err(Error::Output(format!(
                "output folder {} is not empty; choose another with --out (nothing was overwritten){hint}",
                out.display()
            )));
        }
    }
    std::fs::create_dir_all(out.join("vtk")).map_err(|e| Error::Io(format!("creating {}", out.display()), e))
}

/// Tidy a run folder for a resume: remove the frames in `vtk/` that the collection does
/// not list (written after the checkpoint the run resumes from) and the temporary files a
/// killed process left in the folder (`.NAME.PID.tmp` of a write it did not finish).
pub fn tidy_for_resume(out: &Path, listed: &[(f64, String)]) -> Result<()> {
    let remove = |p: &Path| std::fs::remove_file(p).map_err(|err| Error::Io(format!("removing {}", p.display()), err));
    if let Ok(entries) = std::fs::read_dir(out.join("vtk")) {
        for e in entries.flatten() {
            let name = format!("vtk/{}", e.file_name().to_string_lossy());
            // a folder of pieces belongs to the `.pvtu` / `.pvti` of the same stem
            let is_dir = e.path().is_dir();
            let kept = listed.iter().any(|(_, f)| if is_dir { Path::new(f).with_extension("") == Path::new(&name) } else { *f == name });
            if kept {
                continue;
            }
            if is_dir {
                std::fs::remove_dir_all(e.path()).map_err(|err| Error::Io(format!("removing {}", e.path().display()), err))?;
            } else {
                remove(&e.path())?;
            }
        }
    }
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with('.') && name.ends_with(".tmp") && e.path().is_file() {
                remove(&e.path())?;
            }
        }
    }
    Ok(())
}

/// The absolute form of a path (for `run.json`).
pub fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
