//! Frames written beside the solver: the solver hands over a [`Frame`] that owns a copy
//! of its data, a background thread writes it and adds it to the `.pvd` collection, and
//! the solver goes on. At most one frame waits while another is written (bounded memory:
//! the solver blocks on a third), and a frame is listed in the collection only once its
//! files are complete.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

use super::pvd::PvdCollection;
use crate::error::{Error, Result};

/// A frame ready to be written: its time, its entry in the collection and the writer of
/// its files (which owns the data).
pub struct Frame {
    /// Time [s].
    pub t: f64,
    /// File listed in the collection, relative to the run folder (`vtk/grains_...vtu`).
    pub name: String,
    /// Writes the frame's files into the run folder; returns their size [bytes].
    pub write: Box<dyn FnOnce(&Path) -> Result<u64> + Send>,
}

/// Write the pieces of a parallel frame: `count` files `p0000.EXT` ... in the folder
/// `out/vtk/STEM/`, each by `write(k, path)`; returns their sources relative to `vtk/`
/// (as the `.pvtu` / `.pvti` lists them) and their bytes.
pub fn write_pieces(out: &Path, stem: &str, ext: &str, count: usize, mut write: impl FnMut(usize, &Path) -> Result<u64>) -> Result<(Vec<String>, u64)> {
    let dir = out.join("vtk").join(stem);
    std::fs::create_dir_all(&dir).map_err(|e| Error::Io(format!("creating {}", dir.display()), e))?;
    let mut sources = Vec::with_capacity(count);
    let mut bytes = 0;
    for k in 0..count {
        let piece = format!("p{k:04}.{ext}");
        bytes += write(k, &dir.join(&piece))?;
        sources.push(format!("{stem}/{piece}"));
    }
    Ok((sources, bytes))
}

/// What the frame writer has done so far (`frames` in summary.json).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameStats {
    /// Frames written.
    pub written: u64,
    /// Seconds spent writing them (on the writer's thread when in the background).
    pub write_s: f64,
    /// Bytes written.
    pub bytes: u64,
    /// Bytes of the largest frame.
    pub largest_bytes: u64,
    /// Seconds of the slowest frame.
    pub slowest_s: f64,
}

impl FrameStats {
    fn add(&mut self, bytes: u64, s: f64) {
        self.written += 1;
        self.write_s += s;
        self.bytes += bytes;
        self.largest_bytes = self.largest_bytes.max(bytes);
        self.slowest_s = self.slowest_s.max(s);
    }
}

/// Frames in flight and the first error of the background thread.
#[derive(Default)]
struct Pending {
    count: usize,
    error: Option<Error>,
    stats: FrameStats,
}

type Shared = Arc<(Mutex<Pending>, Condvar)>;

/// Writes frames into a run folder, on a background thread (`output.background`) or in
/// the caller's, and keeps the collection.
pub struct FrameWriter {
    out: PathBuf,
    pvd: Arc<Mutex<PvdCollection>>,
    worker: Option<(SyncSender<Frame>, JoinHandle<()>)>,
    pending: Shared,
}

impl FrameWriter {
    /// A writer into `out` that adds to `pvd`; `background` starts the writing thread.
    pub fn new(out: &Path, pvd: PvdCollection, background: bool) -> Self {
        let pvd = Arc::new(Mutex::new(pvd));
        let pending: Shared = Arc::default();
        let worker = background.then(|| {
            let (tx, rx) = sync_channel::<Frame>(0);
            let (out, pvd, pending) = (out.to_path_buf(), pvd.clone(), pending.clone());
            let handle = std::thread::Builder::new()
                .name("frame-writer".into())
                .spawn(move || {
                    for f in rx {
                        let t0 = std::time::Instant::now();
                        let r = write_and_list(&out, &pvd, f);
                        let (m, cv) = &*pending;
                        let mut p = m.lock().expect("frame writer state");
                        match r {
                            Ok(bytes) => p.stats.add(bytes, t0.elapsed().as_secs_f64()),
                            Err(e) if p.error.is_none() => p.error = Some(e),
                            Err(_) => {}
                        }
                        p.count -= 1;
                        cv.notify_all();
                    }
                })
                .expect("start the frame writer thread");
            (tx, handle)
        });
        Self { out: out.to_path_buf(), pvd, worker, pending }
    }

    /// Start from the counts of an earlier part of the run (resume).
    pub fn with_stats(self, stats: FrameStats) -> Self {
        self.pending.0.lock().expect("frame writer state").stats = stats;
        self
    }

    /// Hand over a frame. In the background it waits while the thread still holds a
    /// frame not yet started; an error of an earlier frame is returned here.
    pub fn submit(&mut self, frame: Frame) -> Result<()> {
        let Some((tx, _)) = &self.worker else {
            let t0 = std::time::Instant::now();
            let bytes = write_and_list(&self.out, &self.pvd, frame)?;
            self.pending.0.lock().expect("frame writer state").stats.add(bytes, t0.elapsed().as_secs_f64());
            return Ok(());
        };
        self.take_error()?;
        self.pending.0.lock().expect("frame writer state").count += 1;
        if tx.send(frame).is_err() {
            return Err(Error::Output("the frame writer thread has stopped".into()));
        }
        Ok(())
    }

    /// Wait until every frame handed over is written and listed; the first error.
    pub fn flush(&mut self) -> Result<()> {
        let (m, cv) = &*self.pending;
        let mut p = m.lock().expect("frame writer state");
        while p.count > 0 {
            p = cv.wait(p).expect("frame writer state");
        }
        match p.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// What has been written so far.
    pub fn stats(&self) -> FrameStats {
        self.pending.0.lock().expect("frame writer state").stats
    }

    /// The collection's entries (time [s], file) written so far.
    pub fn entries(&self) -> Vec<(f64, String)> {
        self.pvd.lock().expect("collection").entries().to_vec()
    }

    fn take_error(&self) -> Result<()> {
        match self.pending.0.lock().expect("frame writer state").error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl Drop for FrameWriter {
    fn drop(&mut self) {
        if let Some((tx, handle)) = self.worker.take() {
            drop(tx);
            let _ = handle.join();
        }
    }
}

/// Write a frame, then list it; its size [bytes].
fn write_and_list(out: &Path, pvd: &Mutex<PvdCollection>, f: Frame) -> Result<u64> {
    let bytes = (f.write)(out)?;
    pvd.lock().expect("collection").add(f.t, &f.name)?;
    Ok(bytes)
}
