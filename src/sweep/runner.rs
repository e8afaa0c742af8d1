//! The runs of a sweep, as separate `granflow-gpu run` processes (so that a run that
//! diverges or is killed does not take the sweep with it), up to `jobs` at a time, each
//! with one thread (`RAYON_NUM_THREADS=1`). A run whose folder records `finished` is
//! skipped; one that was interrupted is continued with `--resume`; one that stopped
//! (diverged) is kept as it is: its stop is a result. A run the config checks refuse (in a
//! stability sweep) is not started.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::spec::SweepRun;
use crate::error::{Error, Result};
use crate::run::folder::{RunRecord, Status};

/// What happened to one run in this invocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Finished earlier; skipped.
    Skipped,
    /// Ran (or was resumed) to its end now.
    Ran,
    /// Stopped early (diverged, or failed): the status and summary say why.
    Stopped,
}

/// Run every run of the sweep into `out/runs/`, `jobs` at a time; prints a line when a run
/// starts and ends, with the overall ETA. Returns the outcome of each run.
pub fn run_all(exe: &Path, base: &Path, runs: &[SweepRun], out: &Path, jobs: usize) -> Result<Vec<Outcome>> {
    std::fs::create_dir_all(out.join("runs")).map_err(|e| Error::Io(format!("creating {}", out.display()), e))?;
    let next = Arc::new(Mutex::new(0usize));
    let outcomes = Arc::new(Mutex::new(vec![Outcome::Skipped; runs.len()]));
    let walls = Arc::new(Mutex::new(Vec::<f64>::new()));
    let start = Instant::now();
    let todo = runs.iter().filter(|r| r.refused.is_none() && !matches!(status(&out.join("runs").join(&r.name)), Some(Status::Finished | Status::Stopped))).count();
    eprintln!("sweep: {} runs, {} to do, {jobs} at a time", runs.len(), todo);
    for r in runs.iter().filter(|r| r.refused.is_some()) {
        eprintln!("  refused {}: {}", r.name, r.refused.as_deref().unwrap_or_default());
    }
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            let (next, outcomes, walls) = (next.clone(), outcomes.clone(), walls.clone());
            scope.spawn(move || loop {
                let k = {
                    let mut n = next.lock().unwrap();
                    let k = *n;
                    *n += 1;
                    k
                };
                let Some(r) = runs.get(k) else { break };
                let dir = out.join("runs").join(&r.name);
                let outcome = match status(&dir) {
                    _ if r.refused.is_some() => Outcome::Stopped,
                    Some(Status::Finished) => Outcome::Skipped,
                    Some(Status::Stopped) => Outcome::Stopped,
                    st => {
                        let t = Instant::now();
                        eprintln!("  start {}", r.name);
                        let ok = one(exe, base, r, &dir, st.is_some() && dir.join(crate::run::folder::CHECKPOINT).exists());
                        let wall = t.elapsed().as_secs_f64();
                        let mut w = walls.lock().unwrap();
                        w.push(wall);
                        let left = todo.saturating_sub(w.len()) as f64;
                        let per = start.elapsed().as_secs_f64() / w.len() as f64;
                        eprintln!("  {} {} in {wall:.1} s ({} of {todo} done, ETA {:.0} s)", if ok { "done " } else { "STOP " }, r.name, w.len(), left * per);
                        if ok {
                            Outcome::Ran
                        } else {
                            Outcome::Stopped
                        }
                    }
                };
                outcomes.lock().unwrap()[k] = outcome;
            });
        }
    });
    let v = outcomes.lock().unwrap().clone();
    Ok(v)
}

fn status(dir: &Path) -> Option<Status> {
    RunRecord::read(dir).ok().map(|r| r.status)
}

/// One run (a new one, or a resume); true when it finished.
fn one(exe: &Path, base: &Path, r: &SweepRun, dir: &PathBuf, resume: bool) -> bool {
    let mut cmd = Command::new(exe);
    cmd.env("RAYON_NUM_THREADS", "1").arg("run");
    if resume {
        cmd.arg("--resume").arg(dir);
    } else {
        // a folder without a checkpoint (killed before its first one) starts again
        let _ = std::fs::remove_dir_all(dir);
        cmd.arg(base).arg("--backend").arg(&r.backend).arg("--out").arg(dir);
        for o in &r.overrides {
            cmd.arg("--set").arg(o);
        }
    }
    cmd.arg("--quiet").stdout(std::process::Stdio::null());
    let log = std::fs::File::create(dir.parent().unwrap_or(Path::new(".")).join(format!("{}.log", r.name))).ok();
    if let Some(f) = log {
        cmd.stderr(f);
    }
    cmd.status().map(|s| s.success()).unwrap_or(false)
}
