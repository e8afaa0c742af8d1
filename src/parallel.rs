//! Threads for the CPU path's short parallel loops, which a pool that puts its workers to
//! sleep serves badly: a free-surface LBM step runs four passes over a few thousand active
//! nodes (about 0.1 ms each), and rayon's fork-join woke a sleeping worker for each, about
//! 75 us per pass on this project's 2-core machines (the column's 5000 steps in 3.5 s on
//! two threads against 2.0 s on one).
//!
//! [`for_each_chunk`] hands the chunks of a loop to the calling thread and to helper
//! threads that spin between loops ([`SPIN`]) and only then park, so that the loops of a
//! step follow one another without a wake-up. [`SpinBarrier`] is the barrier of teams that
//! step in lockstep (`crate::dem::cpu::team`).

use std::cell::UnsafeCell;
use std::hint::spin_loop;
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::thread::Thread;
use std::time::{Duration, Instant};

/// How long a helper keeps spinning for the next loop before it parks.
pub const SPIN: Duration = Duration::from_millis(2);

/// A barrier for a fixed number of threads that spins (with `spin_loop`) instead of sleeping.
pub struct SpinBarrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    /// A barrier for `threads` threads.
    pub fn new(threads: usize) -> Self {
        Self { threads, arrived: AtomicUsize::new(0), generation: AtomicUsize::new(0) }
    }

    /// Wait until all threads have arrived.
    pub fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
        } else {
            let mut spins = 0u32;
            while self.generation.load(Ordering::Acquire) == generation {
                spin_loop();
                spins += 1;
                if spins > 1 << 12 {
                    std::thread::yield_now();
                }
            }
        }
    }
}

/// The loop body of the current job, its lifetime erased (see [`for_each_chunk`]).
type Body = *const (dyn Fn(Range<usize>) + Sync);

/// The job the helpers share: one loop at a time.
struct Job {
    /// Bumped for every new loop; helpers wait for it to change.
    epoch: AtomicU64,
    /// The loop body (valid while the loop is open, see `closed`).
    body: UnsafeCell<Body>,
    /// Helpers that take part (the first `workers`, by index).
    workers: AtomicUsize,
    /// Items and chunk size of the loop.
    len: AtomicUsize,
    chunk: AtomicUsize,
    /// The chunks not yet handed out, `front | back << 32`: the caller takes them from the
    /// front, the helpers from the back, so that each thread keeps about the same nodes from
    /// one loop to the next (and their cache lines) while the split still follows the
    /// threads' speed.
    next: AtomicU64,
    /// Set by the caller once every chunk is done; a helper that sees it leaves the body
    /// alone.
    closed: AtomicBool,
    /// Helpers inside the body of the loop (the caller returns only at zero).
    inside: AtomicUsize,
    /// A helper's body panicked.
    panicked: AtomicBool,
    /// Helpers that parked (the caller unparks them).
    parked: AtomicUsize,
}

// SAFETY: `body` is written by the caller holding `Pool::dispatch` before the epoch is
// published (Release) and read by helpers after they see the epoch (Acquire) and before the
// loop is closed (the `inside` / `closed` handshake).
unsafe impl Sync for Job {}

/// The helper threads and their job.
struct Pool {
    job: &'static Job,
    helpers: Vec<Thread>,
    /// One loop at a time; a loop started while another runs (or inside one) runs serially.
    dispatch: Mutex<()>,
}

static POOL: OnceLock<Pool> = OnceLock::new();

fn pool() -> &'static Pool {
    POOL.get_or_init(|| {
        let job: &'static Job = Box::leak(Box::new(Job {
            epoch: AtomicU64::new(0),
            body: UnsafeCell::new(std::ptr::null::<fn(Range<usize>)>() as Body),
            workers: AtomicUsize::new(0),
            len: AtomicUsize::new(0),
            chunk: AtomicUsize::new(1),
            next: AtomicU64::new(0),
            closed: AtomicBool::new(true),
            inside: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            parked: AtomicUsize::new(0),
        }));
        // one helper per further thread of rayon's global pool (`RAYON_NUM_THREADS`, else the
        // cores); a smaller pool around a later loop lets fewer of them take part
        let helpers = (0..rayon::current_num_threads().saturating_sub(1))
            .map(|i| std::thread::Builder::new().name(format!("granflow-spin-{i}")).spawn(move || helper(job, i)).expect("spawn a helper thread").thread().clone())
            .collect();
        Pool { job, helpers, dispatch: Mutex::new(()) }
    })
}

/// Take chunks of the open loop until none is left: from the front (the caller) or from the
/// back (a helper).
fn take_chunks(job: &Job, body: &(dyn Fn(Range<usize>) + Sync), front: bool) {
    let (len, chunk) = (job.len.load(Ordering::Relaxed), job.chunk.load(Ordering::Relaxed));
    loop {
        let mut claimed = None;
        let _ = job.next.fetch_update(Ordering::AcqRel, Ordering::Acquire, |v| {
            let (f, b) = (v & 0xffff_ffff, v >> 32);
            if f >= b {
                claimed = None;
                return None;
            }
            if front {
                claimed = Some(f);
                Some((f + 1) | (b << 32))
            } else {
                claimed = Some(b - 1);
                Some(f | ((b - 1) << 32))
            }
        });
        let Some(c) = claimed else { return };
        let a = c as usize * chunk;
        body(a..(a + chunk).min(len));
    }
}

fn helper(job: &'static Job, index: usize) {
    let mut seen = job.epoch.load(Ordering::Acquire);
    loop {
        let since = Instant::now();
        let mut spins = 0u32;
        while job.epoch.load(Ordering::Acquire) == seen {
            spin_loop();
            spins += 1;
            if spins.is_multiple_of(1 << 10) && since.elapsed() > SPIN {
                job.parked.fetch_add(1, Ordering::SeqCst);
                if job.epoch.load(Ordering::SeqCst) == seen {
                    std::thread::park_timeout(Duration::from_millis(100));
                }
                job.parked.fetch_sub(1, Ordering::SeqCst);
            }
        }
        seen = job.epoch.load(Ordering::Acquire);
        if index >= job.workers.load(Ordering::Relaxed) {
            continue;
        }
        job.inside.fetch_add(1, Ordering::SeqCst);
        if !job.closed.load(Ordering::SeqCst) {
            // SAFETY: the loop is open and `inside` holds the caller until we leave
            let body = unsafe { &**job.body.get() };
            if catch_unwind(AssertUnwindSafe(|| take_chunks(job, body, false))).is_err() {
                job.panicked.store(true, Ordering::SeqCst);
            }
        }
        job.inside.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Run `body` over `0..len` in chunks of `chunk` items, on the calling thread and on the
/// spinning helpers, when rayon's pool (`RAYON_NUM_THREADS`) has more than one thread;
/// serially otherwise, or when another loop holds the helpers. The caller takes chunks
/// from the front, the helpers from the back (`Job::next`), so a helper that arrives late
/// (or a core that another program holds) takes fewer of them; where the two meet varies
/// from call to call, so `body` must give the same result in any order (each item written
/// by its own chunk).
pub fn for_each_chunk(len: usize, chunk: usize, body: &(dyn Fn(Range<usize>) + Sync)) {
    let chunk = chunk.max(1);
    if len <= chunk || rayon::current_num_threads() < 2 {
        body(0..len);
        return;
    }
    let pool = pool();
    let Ok(_guard) = pool.dispatch.try_lock() else {
        body(0..len);
        return;
    };
    if pool.helpers.is_empty() {
        body(0..len);
        return;
    }
    let job = pool.job;
    // SAFETY: the lifetime is erased only until this function returns: the loop is closed
    // and no helper is inside the body by then (below)
    let erased: Body = unsafe { std::mem::transmute::<&(dyn Fn(Range<usize>) + Sync), &'static (dyn Fn(Range<usize>) + Sync)>(body) };
    // SAFETY: helpers read `body` only between the epoch below and the closing
    unsafe { *job.body.get() = erased };
    job.workers.store(rayon::current_num_threads() - 1, Ordering::Relaxed);
    job.len.store(len, Ordering::Relaxed);
    job.chunk.store(chunk, Ordering::Relaxed);
    job.next.store((len.div_ceil(chunk) as u64) << 32, Ordering::Relaxed);
    job.closed.store(false, Ordering::SeqCst);
    job.epoch.fetch_add(1, Ordering::SeqCst);
    if job.parked.load(Ordering::SeqCst) > 0 {
        for h in &pool.helpers {
            h.unpark();
        }
    }
    let mine = catch_unwind(AssertUnwindSafe(|| take_chunks(job, body, true)));
    job.closed.store(true, Ordering::SeqCst);
    while job.inside.load(Ordering::SeqCst) != 0 {
        spin_loop();
    }
    if let Err(e) = mine {
        std::panic::resume_unwind(e);
    }
    if job.panicked.swap(false, Ordering::SeqCst) {
        panic!("a helper thread panicked in a parallel loop");
    }
}
