//! Grains re-sorted by cell on the CPU path (`dem.sort_interval`, `src/dem/cpu/sort_grains.rs`):
//! the renumbering changes where each grain's values lie, not what they are. The springs
//! ride along with their pairs, the team of threads sorts where the serial step sorts, a
//! checkpoint resumes in the same slots, and snapshots speak of grains in the input's order.

mod common;

use common::*;
use glam::DVec3;
use granflow::dem::cpu::sort_grains::cell_key;
use granflow::dem::grid::Grid;
use granflow::dem::state::Grains;
use granflow::dem::step::{CpuDem, DemBackend};
use rand::seq::SliceRandom;
use rand::SeedableRng;

const SIZE: [f64; 3] = PILE_BOX;

/// The loose pile of `common::loose_pile` with its grains listed in a random order (as a
/// particle file written by another program may list them), and the order used:
/// `order[k]` is the pile's index of the k-th grain.
fn shuffled_pile() -> (Grains, granflow::dem::geometry::Geometry, Vec<usize>) {
    let (g, geom) = loose_pile(11);
    let mut order: Vec<usize> = (0..g.len()).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(5));
    let mut s = Grains::default();
    for &i in &order {
        s.push(g.pos(i), g.radius[i], RHO, g.vel(i), g.omega(i));
    }
    (s, geom, order)
}

fn solver(interval: u32, integrator: granflow::config::Integrator, iters: u32) -> CpuDem {
    let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
        c.sort_interval = interval;
        c.integrator = integrator;
        c.corrector_iterations = iters;
        c.critical_ratio = 0.02;
    });
    let (g, geom, _) = shuffled_pile();
    let (_, r_max) = g.radius_range();
    CpuDem::new(p, geom, Grid::new(SIZE, r_max, g.len()), g)
}

fn bits(v: &[[DVec3; 6]]) -> Vec<[u64; 18]> {
    v.iter().map(|x| std::array::from_fn(|k| x[k / 3][k % 3].to_bits())).collect()
}

/// A sort moves the grains, not the physics: the shuffled pile stepped with a sort every
/// 40 steps follows the same pile never sorted, grain by grain in the input's order, to
/// round-off (the sums over a grain's contacts change order; 300 steps of a loose pile
/// falling onto its floor keep the difference below 1e-12 m), and the slots end in the
/// order of their cells.
#[test]
fn sorted_grains_follow_the_unsorted_run() {
    use granflow::config::Integrator;
    for (integrator, iters) in [(Integrator::Verlet, 1), (Integrator::Gear, 2)] {
        let mut sorted = solver(40, integrator, iters);
        let mut plain = solver(0, integrator, iters);
        for _ in 0..300 {
            sorted.step();
            plain.step();
        }
        assert!(sorted.order.sorts >= 3, "{integrator:?}: the run must sort several times ({})", sorted.order.sorts);
        assert_eq!(plain.order.sorts, 0);
        assert!(!sorted.order.is_identity(), "a shuffled pile cannot be in cell order");
        let (a, b) = (sorted.snapshot().unwrap(), plain.snapshot().unwrap());
        let input = shuffled_pile().0;
        assert_eq!(a.grains.radius, input.radius, "snapshots list the grains in the input's order");
        assert_eq!(b.grains.radius, input.radius);
        let mut worst = 0.0f64;
        for i in 0..a.grains.len() {
            worst = worst.max((a.grains.pos(i) - b.grains.pos(i)).length());
            let dv = (a.grains.vel(i) - b.grains.vel(i)).length();
            assert!(dv < 1e-8, "{integrator:?}: grain {i} velocity differs by {dv} m/s");
        }
        assert!(worst < 1e-12, "{integrator:?}: positions differ by {worst} m");
        assert_eq!(a.forces.contacts, b.forces.contacts, "{integrator:?}: contact counts per grain");
        assert!(a.forces.contacts.iter().sum::<u32>() > 200, "the pile must be in contact");
        // the last sort left the slots in cell order; the grains have moved a little since
        let grid = sorted.pairs.grid;
        let keys: Vec<u64> = (0..sorted.grains.len()).map(|k| cell_key(&grid, grid.coords(sorted.pairs.built_at[k]))).collect();
        let out_of_order = keys.windows(2).filter(|w| w[0] > w[1]).count();
        assert!(out_of_order * 10 < keys.len(), "{integrator:?}: {out_of_order} of {} slots out of cell order", keys.len());
    }
}

/// The springs ride along with their pairs: after a sort and the build that follows, every
/// listed pair's spring is the one it had before, seen from the same grain (negated where
/// the renumbering put the pair's grains the other way round).
#[test]
fn a_sort_carries_every_spring_to_its_pair() {
    use std::collections::HashMap;
    let mut dem = solver(0, granflow::config::Integrator::Verlet, 1);
    for _ in 0..150 {
        dem.step();
    }
    let seen = |d: &CpuDem| -> HashMap<(usize, usize), DVec3> {
        d.pairs
            .pairs
            .iter()
            .zip(&d.pairs.springs[0])
            .map(|(&[i, j], &eps)| {
                let (a, b) = (d.order.id_of(i as usize), d.order.id_of(j as usize));
                if a < b {
                    ((a, b), eps)
                } else {
                    ((b, a), -eps)
                }
            })
            .collect()
    };
    let before = seen(&dem);
    let loaded = before.values().filter(|e| e.length() > 0.0).count();
    assert!(loaded > 50, "the pile must have many loaded springs ({loaded})");
    dem.params.sort_interval = 1;
    // a sort needs a stale list: the grains have not moved, so mark it so
    dem.pairs.built_at.clear();
    assert!(dem.sort_if_due(dem.steps));
    let p = dem.params.clone();
    dem.pairs.build(&p, &dem.grains, &dem.geom.walls.clone());
    let after = seen(&dem);
    let mut swapped = 0;
    for (&[i, j], _) in dem.pairs.pairs.iter().zip(&dem.pairs.springs[0]) {
        swapped += (dem.order.id_of(i as usize) > dem.order.id_of(j as usize)) as usize;
    }
    assert!(swapped > 0, "some pairs must have changed order");
    assert_eq!(after.len(), before.len(), "the same pairs are listed");
    for (k, eps) in &before {
        assert_eq!(after.get(k).map(|e| e.to_array().map(f64::to_bits)), Some(eps.to_array().map(f64::to_bits)), "pair {k:?}");
    }
}

/// The team of threads sorts where the serial step sorts: bit for bit the same slots,
/// values, springs and tables, with a sort every 25 steps, Verlet and Gear x2.
#[test]
fn the_team_sorts_where_the_serial_step_sorts() {
    use granflow::config::Integrator;
    for (integrator, iters) in [(Integrator::Verlet, 1), (Integrator::Gear, 2)] {
        let mut serial = solver(25, integrator, iters);
        let mut team = solver(25, integrator, iters);
        for _ in 0..300 {
            serial.step();
        }
        granflow::dem::cpu::team::advance(&mut team, 113, 2);
        granflow::dem::cpu::team::advance(&mut team, 187, 2);
        assert!(serial.order.sorts >= 3, "{integrator:?}: sorts {}", serial.order.sorts);
        assert_eq!(team.order.sorts, serial.order.sorts, "{integrator:?}: sorts");
        assert_eq!(team.order.id, serial.order.id, "{integrator:?}: slots");
        assert_eq!(bits(&team.grains.x), bits(&serial.grains.x), "{integrator:?}: positions");
        assert_eq!(bits(&team.grains.w), bits(&serial.grains.w), "{integrator:?}: spins");
        assert_eq!(team.pairs.springs[0], serial.pairs.springs[0], "{integrator:?}: springs");
        assert_eq!(team.tables[0].slots, serial.tables[0].slots, "{integrator:?}: contact tables");
    }
}

/// A checkpoint taken after sorts resumes in the same slots: 150 steps, save, a fresh
/// solver of the same scene restored, 150 more, equal to 300 uninterrupted steps to the bit.
#[test]
fn a_checkpoint_resumes_in_the_sorted_slots() {
    use granflow::run::checkpoint::Sections;
    let integrator = granflow::config::Integrator::Gear;
    let mut whole = solver(30, integrator, 2);
    let mut first = solver(30, integrator, 2);
    for _ in 0..150 {
        whole.step();
        first.step();
    }
    assert!(first.order.sorts >= 2 && !first.order.is_identity());
    let mut s = Sections::default();
    first.save(&mut s).unwrap();
    let mut resumed = solver(30, integrator, 2);
    resumed.restore(&s).unwrap();
    for _ in 0..150 {
        whole.step();
        resumed.step();
    }
    assert!(whole.order.sorts > first.order.sorts, "the second half must sort again");
    assert_eq!(resumed.order.id, whole.order.id);
    assert_eq!(bits(&resumed.grains.x), bits(&whole.grains.x));
    assert_eq!(bits(&resumed.grains.w), bits(&whole.grains.w));
    assert_eq!(resumed.pairs.springs[0], whole.pairs.springs[0]);
    // an order that names a grain twice is refused
    let mut bad = Sections::default();
    first.save(&mut bad).unwrap();
    let mut id: Vec<u32> = (0..first.grains.len() as u32).collect();
    id[1] = 0;
    bad.put("dem.order.id", &id);
    let e = solver(30, integrator, 2).restore(&bad).unwrap_err().to_string();
    assert!(e.contains("dem.order.id") && e.contains("once"), "{e}");
}
