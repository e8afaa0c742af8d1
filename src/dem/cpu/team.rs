//! A team of threads stepping the CPU solver in lockstep: each thread owns a range of grains
//! (predict or drift, gather, correct or kick) and a range of rows of the pair list (pair
//! forces); both are drawn at the start and at each rebuild of the pair list so that each
//! holds about the same work (`Balance`: a cost model of each phase, scaled by the time
//! each thread took for its part since the last draw); spin barriers separate the phases,
//! and a rebuild of the pair list searches on every thread (each its grains' rows,
//! `PairList::build_rows`) between the binning and the joining on one. On the 2 cores of
//! the build machines a pool that wakes a sleeping worker for every parallel stage was
//! slower than one thread for the 1275-grain column (`PARALLEL_MIN`); the team's threads
//! never sleep between phases.
//!
//! The same stages and arithmetic as `CpuDem::step`, in the same order per grain and per
//! pair, so both give identical results (`tests/neighbours.rs`, `team_steps_equal_serial_steps`).

use std::ops::Range;
use std::sync::atomic::{AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use glam::DVec3;

use super::gear_correct::{gear_correct_range, GrainConstants};
use super::gear_predict::gear_predict_range;
use super::contact_lanes::lanes_apply;
use super::pairs::{gather_range, GatherOut, GatherScratch, PairForce};
use super::verlet_kick::verlet_kick_grain;
use crate::config::Integrator;
use crate::dem::geometry::MAX_OBSTACLES;
use super::neighbours::{PairList, RowsPart};
use crate::dem::state::ContactSlot;
use crate::dem::step::CpuDem;
use crate::dem::verlet;
use crate::parallel::SpinBarrier;

/// Raw pointers to the solver's buffers, shared by the team. In every phase below each
/// buffer is either only read (through shared references) or only written (through these
/// pointers, at the indices of the writing thread's own grains or pairs); phases that read
/// what another writes are separated by a barrier. The pair list is begun and finished
/// (`PairList::begin_build`, `finish_build`), the ping-pong buffers swapped and the
/// pair-sized pointers republished by thread 0 alone, while no other thread touches them;
/// in between every thread reads the list and writes only its own part of the rows.
struct Shared {
    dem: *mut CpuDem,
    x: *mut [DVec3; 6],
    w: *mut [DVec3; 6],
    force: *mut DVec3,
    torque: *mut DVec3,
    damping: *mut [f64; 2],
    count: *mut u32,
    overflow: *mut u32,
    obstacle: *mut DVec3,
    /// Slots of the two contact tables as they were at the start (tables swap every step).
    slots: [*mut ContactSlot; 2],
    /// Pair results, their touching flags and the two spring buffers, republished after
    /// each rebuild.
    results: AtomicPtr<PairForce>,
    flags: AtomicPtr<bool>,
    springs: [AtomicPtr<DVec3>; 2],
    /// The threads' ranges of grains, `bounds[t]..bounds[t + 1]`, and of pair-list rows,
    /// `rows[t]..rows[t + 1]` (set at the start and at each rebuild by thread 0, [`Balance`]).
    bounds: Vec<AtomicUsize>,
    rows: Vec<AtomicUsize>,
    /// Each thread's busy seconds so far (f64 bits) in the grain phases (gather, correct or
    /// kick, predict or drift, skin check) and in the pair phase, stored by the thread before
    /// each step's first barrier.
    busy: Vec<[AtomicU64; 2]>,
    /// Each thread's rows of a rebuild of the pair list (`PairList::build_rows`), joined by
    /// thread 0.
    parts: Vec<Mutex<RowsPart>>,
}

// SAFETY: see the phase discipline above; the buffers outlive the scoped threads.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// Set the threads' ranges for the current pair list and the last contact counts
    /// (thread 0, while no other thread reads them, writes the counts or stores its busy
    /// time).
    unsafe fn balance(&self, balance: &mut Balance) {
        let d = self.dem;
        for (now, b) in balance.now.iter_mut().zip(&self.busy) {
            *now = b.each_ref().map(|v| f64::from_bits(v.load(Ordering::Acquire)));
        }
        balance.draw(&(*d).pairs, &(*d).forces.contacts, (*d).grains.len());
        self.keep(balance);
    }

    /// Publish the bounds of `balance` (thread 0, as [`Shared::balance`]).
    fn keep(&self, balance: &Balance) {
        for (b, &v) in self.bounds.iter().zip(&balance.bounds[0]) {
            b.store(v, Ordering::Release);
        }
        for (b, &v) in self.rows.iter().zip(&balance.bounds[1]) {
            b.store(v, Ordering::Release);
        }
    }

    /// Publish the pair-sized buffers (thread 0, while no other thread touches them).
    unsafe fn publish_pairs(&self) {
        let d = self.dem;
        self.results.store((*d).pair_results.force.as_mut_ptr(), Ordering::Release);
        self.flags.store((*d).pair_results.touching.as_mut_ptr(), Ordering::Release);
        for k in 0..2 {
            self.springs[k].store((*d).pairs.springs[k].as_mut_ptr(), Ordering::Release);
        }
    }
}

/// Advance `steps` steps with `threads` threads (the calling thread is thread 0).
pub fn advance(dem: &mut CpuDem, steps: u64, threads: usize) {
    let barrier = SpinBarrier::new(threads);
    // the step-and-iteration tag of the last check that found the pair list stale
    let stale = AtomicU64::new(0);
    // the list is rebuilt where the serial step rebuilds it (after the predictor or drift),
    // so that both paths build it at the same steps
    dem.pair_results.resize(dem.pairs.pairs.len());
    let f = &mut dem.forces;
    let shared = Shared {
        x: dem.grains.x.as_mut_ptr(),
        w: dem.grains.w.as_mut_ptr(),
        force: f.force.as_mut_ptr(),
        torque: f.torque.as_mut_ptr(),
        damping: f.damping.as_mut_ptr(),
        count: f.contacts.as_mut_ptr(),
        overflow: f.overflow.as_mut_ptr(),
        obstacle: f.obstacle_force.as_mut_ptr(),
        slots: [dem.tables[0].slots.as_mut_ptr(), dem.tables[1].slots.as_mut_ptr()],
        results: AtomicPtr::new(std::ptr::null_mut()),
        flags: AtomicPtr::new(std::ptr::null_mut()),
        springs: [AtomicPtr::new(std::ptr::null_mut()), AtomicPtr::new(std::ptr::null_mut())],
        bounds: (0..=threads).map(|_| AtomicUsize::new(0)).collect(),
        rows: (0..=threads).map(|_| AtomicUsize::new(0)).collect(),
        busy: (0..threads).map(|_| [AtomicU64::new(0), AtomicU64::new(0)]).collect(),
        parts: (0..threads).map(|_| Mutex::new(RowsPart::default())).collect(),
        dem: dem as *mut CpuDem,
    };
    // the shares of the last advance where they hold for this list, else drawn anew
    let mut balance = dem.team_balance.take().filter(|b| b.fits(threads, dem.grains.len())).unwrap_or_else(|| Balance::new(threads));
    unsafe {
        shared.publish_pairs();
        if !balance.fits(threads, (*shared.dem).grains.len()) {
            shared.balance(&mut balance);
        }
        shared.keep(&balance);
    }
    let [sp, tp] = std::thread::scope(|scope| {
        for t in 1..threads {
            let (b, s, sh) = (&barrier, &stale, &shared);
            scope.spawn(move || worker(sh, t, steps, b, s, None));
        }
        worker(&shared, 0, steps, &barrier, &stale, Some(&mut balance))
    });
    // every thread traded the buffers alike: leave the step's start in [0], as `CpuDem::step`
    if sp == 1 {
        dem.pairs.springs.swap(0, 1);
    }
    if tp == 1 {
        dem.tables.swap(0, 1);
    }
    // (the busy times restart with the next advance)
    balance.busy.iter_mut().chain(balance.now.iter_mut()).for_each(|b| *b = [0.0; 2]);
    dem.team_balance = Some(balance);
    dem.steps += steps;
}

/// The threads' shares of the grains and of the pair-list rows. Each phase has a cost model
/// per grain, in units of about 2.5 ns (measured shares of the step on the column):
/// - the grain phases: 8 per grain (drift, kick, skin check, its walls), 1 per pair of its
///   adjacency (the gather's test), 8 per contact it had at the last evaluation;
/// - the pair phase: 2 per pair of its rows (the touching test), 4 per contact (a touching
///   pair costs one of its grains' rows).
///
/// A draw scales each grain's cost by the time per unit that the thread owning it took
/// since the last draw (so the ranges follow what the model misses, such as where the wall
/// contacts lie), then cuts the grains into ranges of equal scaled cost; the new bounds are
/// the mean of the old and the cut (a time measured over a few steps is noisy). Which thread
/// does which grain does not change the results (each grain's and each pair's arithmetic
/// is the same on every thread).
pub(crate) struct Balance {
    /// Bounds of the last draw (grains, rows).
    bounds: [Vec<usize>; 2],
    /// Each thread's busy seconds (grain phases, pair phase) at the last draw, and now.
    busy: Vec<[f64; 2]>,
    now: Vec<[f64; 2]>,
    /// Scratch of a draw: the grains' scaled costs (kept, so that a rebuild allocates
    /// nothing).
    weight: Vec<f64>,
}

impl Balance {
    fn new(threads: usize) -> Self {
        Self { bounds: [Vec::new(), Vec::new()], busy: vec![[0.0; 2]; threads], now: vec![[0.0; 2]; threads], weight: Vec::new() }
    }

    /// Whether the bounds are drawn, for `threads` threads and `n` grains.
    fn fits(&self, threads: usize, n: usize) -> bool {
        self.busy.len() == threads && self.bounds.iter().all(|b| b.len() == threads + 1 && b[threads] == n)
    }

    /// Draw the bounds of the grains' and of the rows' ranges (`bounds`) for the list
    /// `list`, the last contact counts and each thread's busy seconds so far (`now`).
    fn draw(&mut self, list: &PairList, contacts: &[u32], n: usize) {
        let threads = self.busy.len();
        if list.row_start.len() != n + 1 || list.adj_start.len() != n + 1 || contacts.len() != n {
            for b in &mut self.bounds {
                b.clear();
                b.extend((0..=threads).map(|t| n * t / threads));
            }
            return;
        }
        let rows = |i: usize| (list.row_start[i + 1] - list.row_start[i]) as f64;
        let adj = |i: usize| (list.adj_start[i + 1] - list.adj_start[i]) as f64;
        let grain_cost = |i: usize| 8.0 + adj(i) + 8.0 * contacts[i] as f64;
        let pair_cost = |i: usize| 2.0 * rows(i) + 4.0 * contacts[i] as f64;
        let Self { bounds, busy, now, weight } = self;
        for (phase, cost) in [&grain_cost as &dyn Fn(usize) -> f64, &pair_cost].into_iter().enumerate() {
            let old = &mut bounds[phase];
            let measured = old.len() == threads + 1 && (0..threads).all(|t| now[t][phase] > busy[t][phase]);
            if !measured {
                old.clear();
                old.resize(threads + 1, 0);
            }
            weight.clear();
            weight.extend((0..n).map(cost));
            if measured {
                // each thread's seconds per unit of cost, applied to the grains it had
                for t in 0..threads {
                    let part = &mut weight[old[t]..old[t + 1]];
                    let scale = (now[t][phase] - busy[t][phase]) / part.iter().sum::<f64>().max(1.0);
                    part.iter_mut().for_each(|w| *w *= scale);
                }
            }
            // the cut of equal sums, the new bounds halfway to it from the old ones
            let total: f64 = weight.iter().sum();
            let (mut t, mut sum) = (1, 0.0);
            let mut cut = |t: usize, i: usize| old[t] = if measured { (old[t] + i) / 2 } else { i };
            for (i, w) in weight.iter().enumerate() {
                while t < threads && sum * threads as f64 >= total * t as f64 {
                    cut(t, i);
                    t += 1;
                }
                sum += w;
            }
            while t < threads {
                cut(t, n);
                t += 1;
            }
            (old[0], old[threads]) = (0, n);
        }
        busy.copy_from_slice(now);
    }
}

/// Thread t's range of grains.
fn own(sh: &Shared, t: usize) -> Range<usize> {
    sh.bounds[t].load(Ordering::Acquire)..sh.bounds[t + 1].load(Ordering::Acquire)
}

/// The Gear values of position and angular velocity of the grains `mine`.
///
/// # Safety
/// Only the thread that owns `mine` may hold them, in a phase where it writes its grains.
#[allow(clippy::mut_from_ref)]
unsafe fn own_values<'a>(sh: &'a Shared, mine: &Range<usize>) -> (&'a mut [[DVec3; 6]], &'a mut [[DVec3; 6]]) {
    (std::slice::from_raw_parts_mut(sh.x.add(mine.start), mine.len()), std::slice::from_raw_parts_mut(sh.w.add(mine.start), mine.len()))
}

/// Thread t's range of pair-list rows.
fn own_rows(sh: &Shared, t: usize) -> Range<usize> {
    sh.rows[t].load(Ordering::Acquire)..sh.rows[t + 1].load(Ordering::Acquire)
}

/// Thread t's steps (thread 0 with the team's `balance`); returns which buffers hold the
/// next step's start (springs, tables).
fn worker(sh: &Shared, t: usize, steps: u64, barrier: &SpinBarrier, stale: &AtomicU64, mut balance: Option<&mut Balance>) -> [usize; 2] {
    // every thread of the team as the serial step (`CpuDem::step`): subnormals flushed
    let _flush = crate::subnormals::FlushToZero::new();
    let d = sh.dem;
    // SAFETY (every block below): the phase discipline of `Shared`.
    let (n, k, verlet_on, mc, obstacles) = unsafe {
        let dem = &*d;
        let v = dem.params.integrator == Integrator::Verlet;
        (dem.grains.len(), if v { 1 } else { dem.params.corrector_iterations.max(1) as u64 }, v, dem.tables[0].max_contacts, dem.geom.n_obstacles() > 0)
    };
    let (mut mine, mut rows) = (own(sh, t), own_rows(sh, t));
    // this thread's busy seconds (grain phases, pair phase) and the start of the running one
    let mut busy = [0.0f64; 2];
    let mut since = Instant::now();
    // thread 0's scratch for joining the parts of a rebuild
    let mut joined: Vec<RowsPart> = Vec::with_capacity(sh.parts.len());
    // which of the two spring buffers and of the two contact tables hold the step's start
    // (they trade roles at the end of each step; a rebuild brings the springs back to 0)
    let (mut sp, mut tp) = (0usize, 0usize);
    // this thread's scratch of `lanes_apply` and `gather_range`
    let mut touching = Vec::new();
    let mut scratch = GatherScratch::default();
    let mut lap = Instant::now();
    let mut times = [0.0f64; 4];
    let mut mark = |stage: usize, times: &mut [f64; 4]| {
        let now = Instant::now();
        times[stage] += (now - lap).as_secs_f64();
        lap = now;
    };
    // drift grain i (the first of each Verlet step)
    let advance_grain = |i: usize| unsafe { verlet::drift(&mut *sh.x.add(i), &mut *sh.w.add(i)) };
    for step in 0..steps {
        // predict or drift own grains; after the first step they were, right after their
        // correction or kick of the step before (the same operations per grain: the drift
        // grain by grain after its kick, the prediction in a loop over the thread's grains
        // after their corrections, `gear_correct_range`; the time counts in that stage)
        if step == 0 {
            if verlet_on {
                mine.clone().for_each(advance_grain);
            } else {
                // SAFETY: the phase discipline of `Shared`
                let (x, w) = unsafe { own_values(sh, &mine) };
                gear_predict_range(x, w);
            }
        }
        mark(0, &mut times);
        for it in 0..k {
            // stale check of own grains; rebuild by thread 0 when any was stale
            let tag = step * 16 + it + 1;
            let moved = unsafe {
                let l = &(*d).pairs;
                l.built_at.len() != n || mine.clone().any(|i| l.moved(i, (*sh.x.add(i))[0]))
            };
            if moved {
                stale.store(tag, Ordering::Relaxed);
            }
            busy[0] += since.elapsed().as_secs_f64();
            for (b, v) in sh.busy[t].iter().zip(busy) {
                b.store(v.to_bits(), Ordering::Relaxed);
            }
            barrier.wait();
            if stale.load(Ordering::Relaxed) == tag {
                if t == 0 {
                    unsafe {
                        // the list carries the springs of springs[0]
                        if sp == 1 {
                            (*d).pairs.springs.swap(0, 1);
                        }
                        // renumbered in place (the buffers stay where `Shared` points),
                        // where and when the serial step sorts
                        if it == 0 {
                            let at = (*d).steps + step;
                            (*d).sort_if_due(at);
                        }
                        (*d).pairs.begin_build(&(*d).grains);
                    }
                }
                barrier.wait();
                // the rows of own grains, side by side
                unsafe {
                    let mut part = sh.parts[t].lock().expect("a part of the build");
                    (*d).pairs.build_rows(&(*d).params, &(*d).grains, &(*d).geom.walls, mine.clone(), &mut part);
                }
                barrier.wait();
                if t == 0 {
                    unsafe {
                        joined.extend(sh.parts.iter().map(|m| std::mem::take(&mut *m.lock().expect("a part of the build"))));
                        (*d).pairs.finish_build(&(*d).grains, &mut joined);
                        for (m, part) in sh.parts.iter().zip(joined.drain(..)) {
                            *m.lock().expect("a part of the build") = part;
                        }
                        (*d).pair_results.resize((*d).pairs.pairs.len());
                        sh.publish_pairs();
                        sh.balance(balance.as_deref_mut().expect("thread 0 holds the balance"));
                    }
                }
                barrier.wait();
                (mine, rows) = (own(sh, t), own_rows(sh, t));
                sp = 0;
            }
            mark(1, &mut times);
            since = Instant::now();
            // pair forces of own rows
            unsafe {
                let (p, g, l) = (&(*d).params, &(*d).grains, &(*d).pairs);
                let (res, new) = (sh.results.load(Ordering::Acquire), sh.springs[1 - sp].load(Ordering::Acquire));
                let old = sh.springs[sp].load(Ordering::Acquire);
                let (a, b) = (l.row_start[rows.start] as usize, l.row_start[rows.end] as usize);
                let old = std::slice::from_raw_parts(old.add(a), b - a);
                let res = std::slice::from_raw_parts_mut(res.add(a), b - a);
                let flags = std::slice::from_raw_parts_mut(sh.flags.load(Ordering::Acquire).add(a), b - a);
                let new = std::slice::from_raw_parts_mut(new.add(a), b - a);
                lanes_apply(p, g, &l.pairs[a..b], &l.constants[a..b], old, res, flags, new, &mut touching);
            }
            busy[1] += since.elapsed().as_secs_f64();
            barrier.wait();
            since = Instant::now();
            // gather own grains: pairs, walls, obstacles
            unsafe {
                let (p, geom, g, l, t_in) = (&(*d).params, &(*d).geom, &(*d).grains, &(*d).pairs, &(*d).tables[tp]);
                let res = sh.results.load(Ordering::Acquire);
                let results = std::slice::from_raw_parts(res, l.pairs.len());
                let touching = std::slice::from_raw_parts(sh.flags.load(Ordering::Acquire), l.pairs.len());
                let (a, m) = (mine.start, mine.len());
                let out = GatherOut {
                    force: std::slice::from_raw_parts_mut(sh.force.add(a), m),
                    torque: std::slice::from_raw_parts_mut(sh.torque.add(a), m),
                    damping: std::slice::from_raw_parts_mut(sh.damping.add(a), m),
                    count: std::slice::from_raw_parts_mut(sh.count.add(a), m),
                    overflow: std::slice::from_raw_parts_mut(sh.overflow.add(a), m),
                    obstacle: if obstacles { std::slice::from_raw_parts_mut(sh.obstacle.add(a * MAX_OBSTACLES), m * MAX_OBSTACLES) } else { &mut [] },
                    slots: std::slice::from_raw_parts_mut(sh.slots[1 - tp].add(a * mc), m * mc),
                };
                gather_range(p, geom, g, l, results, touching, t_in, a, out, &mut scratch);
            }
            mark(2, &mut times);
            if it + 1 == k {
                // the step's springs become the next step's: the buffers trade roles (no
                // barrier: a thread's gather reads only its own grains and the pair results,
                // so each may go on to kick its grains while the others gather)
                sp = 1 - sp;
                tp = 1 - tp;
            }
            // correct or kick own grains, then predict or drift them for the next step
            let next = it + 1 == k && step + 1 < steps;
            unsafe {
                let (p, g, f) = (&(*d).params, &(*d).grains, &(*d).forces);
                if verlet_on {
                    for i in mine.clone() {
                        verlet_kick_grain(p, g.radius[i], g.mass[i], g.inertia[i], f, i, &mut *sh.x.add(i), &mut *sh.w.add(i));
                        if next {
                            advance_grain(i);
                        }
                    }
                } else {
                    let (x, w) = own_values(sh, &mine);
                    let c = GrainConstants { radius: &g.radius, mass: &g.mass, inertia: &g.inertia };
                    gear_correct_range(p, c, f, mine.start, x, w, next);
                }
            }
            mark(3, &mut times);
        }
    }
    if t == 0 {
        unsafe { (*d).add_stage_seconds(&times) };
    }
    [sp, tp]
}
