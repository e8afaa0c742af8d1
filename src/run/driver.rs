//! The run loop shared by both solvers: advance a sample interval, sample (measure, check
//! for divergence, keep the state as the last good one), write the series rows and the
//! frames that fall due, checkpoint, and stop with a reason: the end time, rest, a
//! divergence, a failed write or a signal. The last good state is always written, with
//! its own step and time.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::checkpoint::{self, Header, Sections};
use super::folder::{tidy_for_resume, CHECKPOINT};
use crate::config::RunConfig;
use crate::error::{Error, Result};
use crate::output::csv::CsvSeries;
use crate::output::frames::{Frame, FrameWriter};
use crate::output::pvd::PvdCollection;

/// What a solver reports after each sample interval.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Simulated time of the sample [s].
    pub t: f64,
    /// One row per series of [`Solver::series`] (None: no row this time).
    pub rows: Vec<Option<Vec<f64>>>,
    /// The material is still moving (kinetic energy above `run.rest_energy_ratio` of the
    /// initial potential energy).
    pub moving: bool,
    /// The measurements of the progress line ("H = ... L = ...").
    pub line: String,
}

/// How a run ended, handed to [`Solver::finish`] for the summary.
#[derive(Debug, Clone)]
pub struct RunEnd {
    /// Step of the last good sample.
    pub step: u64,
    /// Simulated time of the last good sample [s].
    pub t_end: f64,
    /// Wall-clock time of the stepping, over all parts of a resumed run [s].
    pub wall_s: f64,
    /// Time the flow came to rest [s], if it did.
    pub t_stop: Option<f64>,
    /// Why the run stopped before its end, if it did.
    pub stopped: Option<String>,
}

/// What a finished run hands back: its summary (also in `summary.json`) and the lines
/// printed for the user.
#[derive(Debug, Clone)]
pub struct Finished {
    /// The summary as JSON.
    pub summary: serde_json::Value,
    /// Lines for the terminal.
    pub lines: Vec<String>,
}

/// A solver as the run driver sees it: prepare (its constructor), advance, measure
/// (`sample`), snapshot (`frame`), checkpoint (`save`), restore, finish.
pub trait Solver {
    /// "dem" or "lbm".
    fn solver(&self) -> &'static str;
    /// "cpu" or "gpu".
    fn backend(&self) -> &'static str;
    /// Time step [s].
    fn dt(&self) -> f64;
    /// Steps of the whole run.
    fn total_steps(&self) -> u64;
    /// Steps between samples.
    fn sample_steps(&self) -> u64;
    /// Steps between frames (`u64::MAX`: the first and the last only).
    fn frame_steps(&self) -> u64;
    /// File name of the frame collection (`grains.pvd`, `fluid.pvd`).
    fn collection(&self) -> &'static str;
    /// The series: file name and column names of each.
    fn series(&self) -> Vec<(&'static str, Vec<String>)>;
    /// Advance `steps` steps.
    fn advance(&mut self, steps: u64) -> Result<()>;
    /// Read the state at `step` back, measure it and check it. `Err(Error::Diverged)` when
    /// it diverged (the last good state stays the previous one); otherwise it becomes the
    /// last good state. Solver-specific files that fall due (restart particles, maps) are
    /// written into `out` here.
    fn sample(&mut self, step: u64, out: &Path) -> Result<Sample>;
    /// The last good state as a frame (a copy of its output fields, written into
    /// `out/vtk` by the frame writer, maybe on its own thread).
    fn frame(&mut self) -> Result<Frame>;
    /// Write the frames on a background thread (`output.background`).
    fn background_frames(&self) -> bool;
    /// Put the state and the running measurements into a checkpoint.
    fn save(&mut self, s: &mut Sections) -> Result<()>;
    /// Take the state and the running measurements from a checkpoint of the same scene.
    fn restore(&mut self, s: &Sections) -> Result<()>;
    /// The summary of the run as it ended (`stopped` included).
    fn finish(&mut self, end: &RunEnd) -> Finished;
    /// Write the solver's final files from the last good state (`final.particles`,
    /// `topography_final.csv`).
    fn write_final(&mut self, out: &Path) -> Result<()>;
}

/// The driver's own place in a run, saved in every checkpoint.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct DriverState {
    step: u64,
    moving_seen: bool,
    t_stop: Option<f64>,
    wall_s: f64,
    next_line: f64,
    series_len: Vec<u64>,
    frames: Vec<(f64, String)>,
    /// What the frame writer had done by the checkpoint.
    #[serde(default)]
    frame_stats: crate::output::frames::FrameStats,
}

/// What the driver needs besides the solver.
pub struct DriveOptions<'a> {
    /// The run folder.
    pub out: &'a Path,
    /// The config's `[run]` section.
    pub run: &'a RunConfig,
    /// No progress output.
    pub quiet: bool,
    /// Hash of the effective config (checkpoints are refused for another config).
    pub config_hash: String,
    /// Continue from the checkpoint in `out`.
    pub resume: bool,
}

/// Run a solver to its end, or until it diverges, comes to rest (with
/// `run.stop_at_rest`), fails to write, or is interrupted. Returns the summary; a run that
/// stops early writes its summary with the cause and returns the error.
pub fn drive(solver: &mut dyn Solver, o: &DriveOptions) -> Result<Finished> {
    super::signals::install();
    let out = o.out;
    // room for the summary and the record when the disk fills up (released at the end)
    let reserve = out.join(RESERVE);
    if std::fs::write(&reserve, vec![0u8; RESERVE_BYTES]).is_err() {
        let _ = std::fs::remove_file(&reserve);
    }
    match run_loop(solver, o, &reserve) {
        Err(e) => {
            // a failure before the first sample: a new run's summary says why, where it
            // can; a resume leaves the summary of the part before it as it was
            let _ = std::fs::remove_file(&reserve);
            if !o.resume {
                let _ = crate::output::summary::write(&out.join("summary.json"), &serde_json::json!({ "solver": solver.solver(), "stopped": e.to_string() }));
            }
            Err(e)
        }
        Ok(r) => r,
    }
}

/// The loop of [`drive`]: `Err` for a failure before the first sample, else the run's
/// result after its summary is written.
fn run_loop(solver: &mut dyn Solver, o: &DriveOptions, reserve: &Path) -> Result<Result<Finished>> {
    let out = o.out;
    let specs = solver.series();
    let dt = solver.dt();
    let total = solver.total_steps();
    let (mut st, mut series, mut frames) = if o.resume {
        let (header, sections) = checkpoint::read(&out.join(CHECKPOINT))?;
        header.matches(solver.solver(), solver.backend(), &o.config_hash, out)?;
        let st: DriverState = sections.get_json("driver")?;
        solver.restore(&sections)?;
        if st.series_len.len() != specs.len() {
            return Err(Error::Input(format!("checkpoint in {} lists {} series, the run writes {}", out.display(), st.series_len.len(), specs.len())));
        }
        let series = specs
            .iter()
            .zip(&st.series_len)
            .map(|((name, cols), len)| CsvSeries::resume(&out.join(name), cols.len(), *len))
            .collect::<Result<Vec<_>>>()?;
        let pvd = PvdCollection::with_entries(out.join(solver.collection()), st.frames.clone());
        pvd.write()?;
        tidy_for_resume(out, &st.frames)?;
        let frames = FrameWriter::new(out, pvd, solver.background_frames()).with_stats(st.frame_stats);
        if !o.quiet {
            eprintln!("resuming at step {} (t = {:.6} s) from {}", header.step, header.t, out.join(CHECKPOINT).display());
        }
        (st, series, frames)
    } else {
        let mut series = specs
            .iter()
            .map(|(name, cols)| CsvSeries::create(&out.join(name), &cols.iter().map(|c| c.as_str()).collect::<Vec<_>>()))
            .collect::<Result<Vec<_>>>()?;
        let first = solver.sample(0, out)?;
        for (s, row) in series.iter_mut().zip(&first.rows) {
            if let Some(r) = row {
                s.row(r)?;
            }
        }
        let mut frames = FrameWriter::new(out, PvdCollection::new(out.join(solver.collection())), solver.background_frames());
        frames.submit(solver.frame()?)?;
        (DriverState { next_line: o.run.screen_interval, ..Default::default() }, series, frames)
    };

    let sample_steps = solver.sample_steps().max(1);
    let frame_steps = solver.frame_steps().max(1);
    let bar = crate::output::progress::steps_bar(total, o.quiet);
    bar.set_position(st.step);
    // without a terminal (a log file, a batch job) a plain line every screen_interval instead
    let plain_lines = !o.quiet && !std::io::IsTerminal::is_terminal(&std::io::stderr()) && o.run.screen_interval > 0.0;
    let wall0 = st.wall_s;
    let t_start = Instant::now();
    let mut last_checkpoint = Instant::now();
    let mut stop: Option<Error> = None;
    let checkpoint = |solver: &mut dyn Solver, st: &mut DriverState, series: &mut [CsvSeries], frames: &mut FrameWriter| -> Result<()> {
        for s in series.iter_mut() {
            s.sync()?;
        }
        frames.flush()?;
        st.series_len = series.iter().map(|s| s.len()).collect();
        st.frames = frames.entries();
        st.frame_stats = frames.stats();
        st.wall_s = wall0 + t_start.elapsed().as_secs_f64();
        let mut sections = Sections::default();
        sections.put_json("driver", st)?;
        solver.save(&mut sections)?;
        let header = Header {
            version: checkpoint::VERSION,
            program: super::folder::program(),
            solver: solver.solver().into(),
            backend: solver.backend().into(),
            config_hash: o.config_hash.clone(),
            step: st.step,
            t: st.step as f64 * dt,
        };
        checkpoint::write(&out.join(CHECKPOINT), &header, &sections)
    };
    while st.step < total {
        let k = sample_steps.min(total - st.step);
        let step = st.step + k;
        let sample = match solver.advance(k).and_then(|_| solver.sample(step, out)) {
            Ok(s) => s,
            Err(e) => {
                stop = Some(e);
                break;
            }
        };
        st.step = step;
        let t = sample.t;
        let written = (|| -> Result<()> {
            for (s, row) in series.iter_mut().zip(&sample.rows) {
                if let Some(r) = row {
                    s.row(r)?;
                }
            }
            if step / frame_steps != (step - k) / frame_steps {
                frames.submit(solver.frame()?)?;
            }
            Ok(())
        })();
        if let Err(e) = written {
            stop = Some(e);
            break;
        }
        if sample.moving {
            st.moving_seen = true;
            st.t_stop = None;
        } else if st.moving_seen && st.t_stop.is_none() {
            st.t_stop = Some(t);
        }
        bar.set_position(step);
        bar.set_message(format!("{t:.4} s"));
        if plain_lines && t >= st.next_line {
            st.next_line = (t / o.run.screen_interval).floor() * o.run.screen_interval + o.run.screen_interval;
            let el = wall0 + t_start.elapsed().as_secs_f64();
            let done = step as f64 / total as f64;
            eprintln!("t = {t:.3} s  step {step}/{total}  {}  elapsed {el:.0} s  ETA {:.0} s", sample.line, el * (1.0 - done) / done.max(1e-9));
        }
        if o.run.stop_at_rest && st.t_stop.is_some() {
            break;
        }
        if super::signals::requested() {
            stop = Some(match checkpoint(solver, &mut st, &mut series, &mut frames) {
                Ok(()) => Error::Interrupted(format!(
                    "stopped by a signal at step {step} (t = {t:.6} s); checkpoint written: continue with `granflow-gpu run --resume {}`",
                    out.display()
                )),
                Err(e) => e,
            });
            break;
        }
        let every = o.run.checkpoint_interval;
        if every > 0.0 && last_checkpoint.elapsed().as_secs_f64() >= every && st.step < total {
            if let Err(e) = checkpoint(solver, &mut st, &mut series, &mut frames) {
                stop = Some(e);
                break;
            }
            last_checkpoint = Instant::now();
        }
    }
    bar.finish_and_clear();
    let _ = std::fs::remove_file(reserve);
    let wall_s = wall0 + t_start.elapsed().as_secs_f64();
    let mut end = RunEnd { step: st.step, t_end: st.step as f64 * dt, wall_s, t_stop: st.t_stop, stopped: stop.as_ref().map(|e| e.to_string()) };
    // the summary first (the space reserve is free now), then the last good state, always
    // kept: its frame and the solver's final files. A failure there is recorded in the
    // summary when nothing failed before.
    let summary_path = out.join("summary.json");
    let with_frames = |mut v: serde_json::Value, stats: crate::output::frames::FrameStats| {
        if let Some(o) = v.as_object_mut() {
            o.insert("frames".into(), serde_json::to_value(stats).unwrap_or_default());
        }
        v
    };
    let mut written = crate::output::summary::write(&summary_path, &with_frames(solver.finish(&end).summary, frames.stats()));
    // an error of an earlier frame written in the background shows here, after the last
    // (the last sample's frame may be written already: then it is not written again)
    let earlier = frames.flush();
    let last = solver
        .frame()
        .and_then(|f| if frames.entries().last().is_some_and(|(_, name)| *name == f.name) { Ok(()) } else { frames.submit(f) })
        .and_then(|_| frames.flush())
        .and(earlier)
        .and_then(|_| solver.write_final(out));
    if let (Err(e), None) = (&last, &stop) {
        end.stopped = Some(e.to_string());
        written = crate::output::summary::write(&summary_path, &with_frames(solver.finish(&end).summary, frames.stats()));
    }
    let stats = frames.stats();
    if let (Ok(()), None) = (&last, &stop) {
        // the summary again, with the last frame counted
        written = written.and_then(|_| crate::output::summary::write(&summary_path, &with_frames(solver.finish(&end).summary, stats)));
    }
    let mut finished = solver.finish(&end);
    finished.lines.push(format!(
        "frames: {} written, {:.1} MiB, {:.2} s of writing (largest {:.1} MiB, slowest {:.2} s)",
        stats.written,
        stats.bytes as f64 / 1048576.0,
        stats.write_s,
        stats.largest_bytes as f64 / 1048576.0,
        stats.slowest_s
    ));
    Ok(match (stop, last, written) {
        (Some(e), _, w) => {
            if let Err(w) = w {
                eprintln!("error: {w}");
            }
            Err(e)
        }
        (None, Err(e), _) | (None, Ok(()), Err(e)) => Err(e),
        (None, Ok(()), Ok(())) => Ok(finished),
    })
}

/// A file kept in the run folder while the run goes on, removed at its end so that the
/// summary can still be written when the disk has filled up.
const RESERVE: &str = ".space-reserve";

/// Size of [`RESERVE`] [bytes].
const RESERVE_BYTES: usize = 64 * 1024;
