//! One run driver for both solvers: output folder, progress, series, frames, checkpoints,
//! stop reasons and the summary. A solver plugs in through [`Solver`] (`dem::run`,
//! `lbm::run`); everything here is the same for both.
//!
//! - [`folder`]: the run folder, `run.json` (program, commit, config, status);
//! - [`checkpoint`]: the checkpoint file format;
//! - [`memory`]: host memory checked before allocation;
//! - [`signals`]: SIGINT / SIGTERM end the run at the next sample with a checkpoint;
//! - [`driver`]: the loop (advance, sample, frame, checkpoint, stop).

pub mod checkpoint;
pub mod driver;
pub mod folder;
pub mod memory;
pub mod signals;

pub use driver::{drive, Finished, RunEnd, Sample, Solver};
pub use folder::prepare_out_dir;

use std::path::PathBuf;

use crate::config::LoadedConfig;
use crate::error::{Error, Result};
use folder::{RunRecord, Status, CHECKPOINT};

/// Which solver path runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// WGSL compute shaders through wgpu (f32, positions hi + lo).
    Gpu,
    /// The f64 CPU reference.
    Cpu,
}

/// Options of `granflow-gpu run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Solver path.
    pub backend: Backend,
    /// Output folder (must be new or empty; for a resume, the run's folder).
    pub out: PathBuf,
    /// Adapter name filter.
    pub adapter: Option<String>,
    /// No progress bar.
    pub quiet: bool,
    /// Continue the interrupted run in `out` from its checkpoint.
    pub resume: bool,
    /// The `--set` overrides of the command line (recorded in `run.json`).
    pub overrides: Vec<String>,
}

impl RunOptions {
    /// Options for a new run in `out`.
    pub fn new(backend: Backend, out: PathBuf) -> Self {
        Self { backend, out, adapter: None, quiet: true, resume: false, overrides: Vec::new() }
    }
}

/// Run a solver in a run folder: for a new run, create the folder (new or empty) with the
/// effective `config.toml` and `run.json` before the solver is prepared; for a resume,
/// check that the run was interrupted. Then drive the solver and record how the run ended
/// in `run.json` (a finished run's checkpoint is removed). Returns the solver with the
/// driver's result (the summary, or why the run stopped).
pub fn execute<S: Solver>(l: &LoadedConfig, opts: &RunOptions, open: impl FnOnce(&LoadedConfig, &RunOptions) -> Result<S>) -> Result<(S, Result<Finished>)> {
    let out = &opts.out;
    let config_hash = checkpoint::text_hash(&l.resolved_toml());
    let mut prior = Status::Running;
    let mut record = if opts.resume {
        let mut r = RunRecord::read(out)?;
        prior = r.status;
        if r.status == Status::Finished {
            return Err(Error::Config(format!("--resume {}: this run has finished; nothing to continue", out.display())));
        }
        if !out.join(CHECKPOINT).exists() {
            return Err(Error::Config(format!(
                "--resume {}: no {CHECKPOINT}: the run stopped before its first checkpoint (run.checkpoint_interval = {} s of wall time); start it again",
                out.display(),
                l.config.run.checkpoint_interval
            )));
        }
        // the checkpoint must belong to this run before anything is touched
        let solver = if l.config.solvers.lbm { "lbm" } else { "dem" };
        let backend = match opts.backend {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
        };
        checkpoint::read_header(&out.join(CHECKPOINT))?.matches(solver, backend, &config_hash, out)?;
        r.resumed += 1;
        r
    } else {
        prepare_out_dir(out)?;
        crate::output::atomic::write_bytes(&out.join("config.toml"), config_text(l).as_bytes())?;
        RunRecord {
            program: folder::program(),
            commit: folder::commit(),
            config_path: folder::absolute(&l.path),
            overrides: opts.overrides.clone(),
            backend: opts.backend,
            adapter: opts.adapter.clone(),
            status: Status::Running,
            resumed: 0,
        }
    };
    record.set_status(out, Status::Running)?;
    let mut solver = open(l, opts)?;
    let d = driver::DriveOptions { out, run: &l.config.run, quiet: opts.quiet, config_hash, resume: opts.resume };
    let result = drive(&mut solver, &d);
    let status = match &result {
        Ok(_) => Status::Finished,
        Err(Error::Interrupted(_)) => Status::Interrupted,
        // a resume refused by its checkpoint leaves the run as it was
        Err(Error::Config(_) | Error::Input(_)) if opts.resume => prior,
        Err(_) => Status::Stopped,
    };
    if status == Status::Finished {
        let _ = std::fs::remove_file(out.join(CHECKPOINT));
    }
    let _ = record.set_status(out, status);
    Ok((solver, result))
}

/// The run folder's `config.toml`: every key with its value, defaults included, after a
/// header naming the source and the overrides.
fn config_text(l: &LoadedConfig) -> String {
    format!("# The effective configuration of this run, every default included.\n# From {}\n\n{}", l.path.display(), l.resolved_toml())
}

/// Read a run folder for `run --resume`: its record and the text of its effective
/// config (load it with the config path of the record, so that relative paths in it
/// resolve against the folder of the config it was started from), and the options of the
/// resumed run.
pub fn resume_options(dir: &std::path::Path, quiet: bool) -> Result<(String, PathBuf, RunOptions)> {
    let record = RunRecord::read(dir)?;
    let cfg = dir.join("config.toml");
    let text = std::fs::read_to_string(&cfg).map_err(|e| Error::Config(format!("--resume {}: cannot read config.toml: {e}", dir.display())))?;
    let opts = RunOptions { backend: record.backend, out: dir.to_path_buf(), adapter: record.adapter.clone(), quiet, resume: true, overrides: record.overrides.clone() };
    Ok((text, record.config_path, opts))
}

/// The final deposit as printed after a run.
pub fn deposit_line(h_i: f64, h_f: f64, l_f: f64, angle_deg: f64, t_stop: Option<f64>) -> String {
    format!(
        "H_i = {h_i:.4} m  H_f = {h_f:.4} m  L_f = {l_f:.4} m  angle = {angle_deg:.2} deg  t_stop = {}",
        t_stop.map(|t| format!("{t:.3} s")).unwrap_or_else(|| "-".into())
    )
}

/// The adapter name of the f64 CPU path, as `summary.json` and the run line give it:
/// `CPU reference, f64, N thread(s)` and the solver's `detail` (e.g. ", plain kernel").
pub fn cpu_reference_name(threads: usize, detail: &str) -> String {
    format!("CPU reference, f64, {threads} thread{}{detail}", if threads == 1 { "" } else { "s" })
}
