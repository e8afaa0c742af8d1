//! The spinning helpers of `granflow::parallel`: every item of a loop is run exactly once,
//! whatever the chunking, loops follow one another, a loop inside a loop runs serially,
//! and a panic in a chunk reaches the caller and leaves the helpers usable.

use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};

use granflow::parallel::{for_each_chunk, SpinBarrier};

fn visits(len: usize, chunk: usize) -> Vec<u32> {
    let seen: Vec<AtomicU32> = (0..len).map(|_| AtomicU32::new(0)).collect();
    for_each_chunk(len, chunk, &|r| {
        for i in r {
            seen[i].fetch_add(1, Ordering::Relaxed);
        }
    });
    seen.into_iter().map(|a| a.into_inner()).collect()
}

#[test]
fn every_item_is_run_once() {
    for len in [0, 1, 7, 255, 256, 257, 1000, 65_537] {
        for chunk in [1, 3, 64, 256, 100_000] {
            let v = visits(len, chunk);
            assert!(v.iter().all(|&k| k == 1), "len {len}, chunk {chunk}: counts {:?}", v.iter().filter(|&&k| k != 1).count());
        }
    }
    // many short loops back to back (the passes of LBM steps)
    for _ in 0..2000 {
        assert!(visits(300, 16).iter().all(|&k| k == 1));
    }
}

#[test]
fn a_loop_inside_a_loop_runs_serially() {
    let total = AtomicUsize::new(0);
    for_each_chunk(64, 8, &|outer| {
        for _ in outer {
            for_each_chunk(10, 2, &|inner| {
                total.fetch_add(inner.len(), Ordering::Relaxed);
            });
        }
    });
    assert_eq!(total.into_inner(), 640);
}

#[test]
fn a_panic_reaches_the_caller_and_the_helpers_stay_usable() {
    let r = std::panic::catch_unwind(|| {
        for_each_chunk(4096, 16, &|r| {
            if r.contains(&4000) {
                panic!("chunk with item 4000");
            }
        })
    });
    assert!(r.is_err());
    assert!(visits(5000, 32).iter().all(|&k| k == 1));
}

#[test]
fn the_barrier_holds_every_thread() {
    let threads = 3;
    let barrier = SpinBarrier::new(threads);
    let phase = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                for round in 0..200 {
                    // nobody passes the barrier before all have counted this round
                    phase.fetch_add(1, Ordering::SeqCst);
                    barrier.wait();
                    assert!(phase.load(Ordering::SeqCst) >= threads * (round + 1));
                    barrier.wait();
                }
            });
        }
    });
    assert_eq!(phase.into_inner(), threads * 200);
}
