//! A team of threads stepping the CPU solver in lockstep: each thread owns a range of grains
//! (predict or drift, gather, correct or kick) and the pairs of those grains' rows (pair
//! forces); the ranges are drawn at the start and at each rebuild of the pair list so that
//! each holds about the same work (`balanced_bounds`); spin barriers separate the phases,
//! and one thread rebuilds the pair list while
//! the others wait. On the 2 cores of the build machines a pool that wakes a sleeping worker
//! for every parallel stage was slower than one thread for the 1275-grain column
//! (`PARALLEL_MIN`); the team's threads never sleep between phases.
//!
//! The same stages and arithmetic as `CpuDem::step`, in the same order per grain and per
//! pair, so both give identical results (`tests/neighbours.rs`, `team_steps_equal_serial_steps`).

use std::ops::Range;
use std::sync::atomic::{AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use glam::DVec3;

use super::gear_correct::gear_correct_grain;
use super::contact_lanes::lanes_apply;
use super::pairs::{gather_range, GatherOut, GatherScratch, PairForce};
use super::verlet_kick::verlet_kick_grain;
use crate::config::Integrator;
use crate::dem::geometry::MAX_OBSTACLES;
use super::neighbours::PairList;
use crate::dem::state::ContactSlot;
use crate::dem::step::CpuDem;
use crate::dem::{gear, verlet};
use crate::parallel::SpinBarrier;

/// Raw pointers to the solver's buffers, shared by the team. In every phase below each
/// buffer is either only read (through shared references) or only written (through these
/// pointers, at the indices of the writing thread's own grains or pairs); phases that read
/// what another writes are separated by a barrier. The pair list is rebuilt, the ping-pong
/// buffers swapped and the pair-sized pointers republished by thread 0 alone, while no
/// other thread touches them.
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
    /// The threads' ranges of grains, `bounds[t]..bounds[t + 1]` (set at the start and at
    /// each rebuild by thread 0, [`balanced_bounds`]).
    bounds: Vec<AtomicUsize>,
}

// SAFETY: see the phase discipline above; the buffers outlive the scoped threads.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// Set the threads' ranges for the current pair list and the last contact counts
    /// (thread 0, while no other thread reads them or writes the counts).
    unsafe fn balance(&self) {
        let d = self.dem;
        for (b, v) in self.bounds.iter().zip(balanced_bounds(&(*d).pairs, &(*d).forces.contacts, (*d).grains.len(), self.bounds.len() - 1)) {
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
        dem: dem as *mut CpuDem,
    };
    unsafe {
        shared.publish_pairs();
        shared.balance();
    }
    let [sp, tp] = std::thread::scope(|scope| {
        for t in 1..threads {
            let (b, s, sh) = (&barrier, &stale, &shared);
            scope.spawn(move || worker(sh, t, steps, b, s));
        }
        worker(&shared, 0, steps, &barrier, &stale)
    });
    // every thread traded the buffers alike: leave the step's start in [0], as `CpuDem::step`
    if sp == 1 {
        dem.pairs.springs.swap(0, 1);
    }
    if tp == 1 {
        dem.tables.swap(0, 1);
    }
    dem.steps += steps;
}

/// Bounds of `threads` ranges of grains with about equal work, in units of about 2.5 ns
/// (measured shares of the step on the column): a grain costs 8 (drift, kick, skin check,
/// its walls), 2 per pair of its rows (the touching test), 1 per pair of its adjacency (the
/// gather's test) and 8 per contact it had at the last evaluation (`contacts`: a touching
/// pair costs both its grains, a wall its grain); equal counts of grains before the list is
/// built.
fn balanced_bounds(list: &PairList, contacts: &[u32], n: usize, threads: usize) -> Vec<usize> {
    if list.row_start.len() != n + 1 || list.adj_start.len() != n + 1 || contacts.len() != n {
        return (0..=threads).map(|t| n * t / threads).collect();
    }
    let cost = |i: usize| 8 + 2 * (list.row_start[i + 1] - list.row_start[i]) as u64 + (list.adj_start[i + 1] - list.adj_start[i]) as u64 + 8 * contacts[i] as u64;
    let total: u64 = (0..n).map(cost).sum();
    let mut bounds = vec![n; threads + 1];
    bounds[0] = 0;
    let (mut t, mut sum) = (1, 0u64);
    for i in 0..n {
        while t < threads && sum * threads as u64 >= total * t as u64 {
            bounds[t] = i;
            t += 1;
        }
        sum += cost(i);
    }
    bounds
}

/// Thread t's range of grains.
fn own(sh: &Shared, t: usize) -> Range<usize> {
    sh.bounds[t].load(Ordering::Acquire)..sh.bounds[t + 1].load(Ordering::Acquire)
}

/// Thread t's steps; returns which buffers hold the next step's start (springs, tables).
fn worker(sh: &Shared, t: usize, steps: u64, barrier: &SpinBarrier, stale: &AtomicU64) -> [usize; 2] {
    let d = sh.dem;
    // SAFETY (every block below): the phase discipline of `Shared`.
    let (n, k, verlet_on, mc, obstacles) = unsafe {
        let dem = &*d;
        let v = dem.params.integrator == Integrator::Verlet;
        (dem.grains.len(), if v { 1 } else { dem.params.corrector_iterations.max(1) as u64 }, v, dem.tables[0].max_contacts, dem.geom.n_obstacles() > 0)
    };
    let mut mine = own(sh, t);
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
    for step in 0..steps {
        // predict or drift, own grains
        for i in mine.clone() {
            unsafe {
                if verlet_on {
                    verlet::drift(&mut *sh.x.add(i), &mut *sh.w.add(i));
                } else {
                    gear::predict(&mut *sh.x.add(i));
                    gear::predict(&mut *sh.w.add(i));
                }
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
                        (*d).pairs.build(&(*d).params, &(*d).grains, &(*d).geom.walls);
                        (*d).pair_results.resize((*d).pairs.pairs.len());
                        sh.publish_pairs();
                        sh.balance();
                    }
                }
                barrier.wait();
                mine = own(sh, t);
                sp = 0;
            }
            mark(1, &mut times);
            // pair forces of the rows of own grains
            unsafe {
                let (p, g, l) = (&(*d).params, &(*d).grains, &(*d).pairs);
                let (res, new) = (sh.results.load(Ordering::Acquire), sh.springs[1 - sp].load(Ordering::Acquire));
                let old = sh.springs[sp].load(Ordering::Acquire);
                let (a, b) = (l.row_start[mine.start] as usize, l.row_start[mine.end] as usize);
                let old = std::slice::from_raw_parts(old.add(a), b - a);
                let res = std::slice::from_raw_parts_mut(res.add(a), b - a);
                let flags = std::slice::from_raw_parts_mut(sh.flags.load(Ordering::Acquire).add(a), b - a);
                let new = std::slice::from_raw_parts_mut(new.add(a), b - a);
                lanes_apply(p, g, &l.pairs[a..b], &l.constants[a..b], old, res, flags, new, &mut touching);
            }
            barrier.wait();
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
            // correct or kick own grains
            unsafe {
                let (p, g, f) = (&(*d).params, &(*d).grains, &(*d).forces);
                for i in mine.clone() {
                    let (r, m, j) = (g.radius[i], g.mass[i], g.inertia[i]);
                    if verlet_on {
                        verlet_kick_grain(p, r, m, j, f, i, &mut *sh.x.add(i), &mut *sh.w.add(i));
                    } else {
                        gear_correct_grain(p, r, m, j, f, i, &mut *sh.x.add(i), &mut *sh.w.add(i));
                    }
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
