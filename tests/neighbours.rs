//! The CPU solver's pair list (each pair once, springs per pair) against the per-grain
//! gather that is the twin of `contacts.wgsl` (physics.md 1.1-1.5).

mod common;

use common::*;
use glam::DVec3;
use granflow::dem::cpu::bin::bin_particles;
use granflow::dem::cpu::contacts::contacts;
use granflow::dem::cpu::neighbours::PairList;
use granflow::dem::cpu::pairs::{contacts_from_pairs, pair_forces, PairForce};
use granflow::dem::geometry::Geometry;
use granflow::dem::grid::{CellBins, Grid};
use granflow::dem::state::{ContactTable, GrainForces, Grains};

const SIZE: [f64; 3] = PILE_BOX;

fn scene() -> (Grains, Geometry) {
    loose_pile(11)
}

fn close(name: &str, a: &[DVec3], b: &[DVec3]) {
    let scale = b.iter().map(|v| v.length()).fold(0.0, f64::max);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((*x - *y).length() <= 1e-9 * scale, "{name}[{i}]: {x:?} vs {y:?}");
    }
}

/// Forces, moments (with rolling), damping rates, contact counts and obstacle forces of the
/// pair path equal those of the gather twin, on the first evaluation and on the second,
/// which reads the springs each path stored (per pair, seen from the first grain; per
/// grain and partner).
#[test]
fn pair_path_matches_the_gather_twin() {
    for static_friction in [true, false] {
        let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
            c.static_friction = static_friction;
            c.critical_ratio = 0.005;
        });
        let (mut g, geom) = scene();
        g.set_dt(p.dt);
        let (_, r_max) = g.radius_range();
        let grid = Grid::new(SIZE, r_max, g.len());
        let mut bins = CellBins::default();
        bin_particles(&mut bins, &grid, &g);
        let mc = if static_friction { p.max_contacts } else { 0 };
        let n = g.len();
        let mut list = PairList::new(2e-4, SIZE, r_max, n);
        list.build(&g);
        let mut results: Vec<PairForce> = Vec::new();
        let (mut ta, mut tb) = (ContactTable::new(n, mc), ContactTable::new(n, mc));
        let (mut pa, mut pb) = (ContactTable::new(n, mc), ContactTable::new(n, mc));
        for round in 0..2 {
            let mut gather = GrainForces::new(n);
            contacts(&p, &geom, &grid, &bins, &g, &ta, &mut tb, &mut gather);
            let mut pairs = GrainForces::new(n);
            pair_forces(&p, &g, &mut list, &mut results);
            contacts_from_pairs(&p, &geom, &g, &list, &results, &pa, &mut pb, &mut pairs);
            assert_eq!(pairs.contacts, gather.contacts, "round {round}: contact counts");
            assert!(gather.contacts.iter().sum::<u32>() > 300, "the scene must have many contacts");
            close("force", &pairs.force, &gather.force);
            close("torque", &pairs.torque, &gather.torque);
            let d = |f: &GrainForces| f.damping.iter().map(|x| DVec3::new(x[0], x[1], 0.0)).collect::<Vec<_>>();
            close("damping", &d(&pairs), &d(&gather));
            close("obstacle force", &pairs.obstacle_force, &gather.obstacle_force);
            std::mem::swap(&mut ta, &mut tb);
            std::mem::swap(&mut pa, &mut pb);
            list.springs.swap(0, 1);
        }
        if static_friction {
            assert!(list.springs[0].iter().any(|e| e.length() > 0.0), "pairs must carry springs");
        }
    }
}

/// Every overlapping pair (brute force over all pairs) is in the list, once, as (i, j), i < j.
#[test]
fn pair_list_holds_every_contact_once() {
    let (g, _) = scene();
    let (_, r_max) = g.radius_range();
    let mut list = PairList::new(2e-4, SIZE, r_max, g.len());
    list.build(&g);
    let mut listed: Vec<[u32; 2]> = list.pairs.clone();
    listed.sort();
    listed.dedup();
    assert_eq!(listed.len(), list.pairs.len(), "no pair twice");
    let mut touching = 0;
    for i in 0..g.len() {
        for j in i + 1..g.len() {
            let gap = (g.pos(j) - g.pos(i)).length() - g.radius[i] - g.radius[j];
            if gap < 2e-4 {
                touching += (gap < 0.0) as usize;
                assert!(listed.binary_search(&[i as u32, j as u32]).is_ok(), "pair ({i}, {j}) at gap {gap:e} not listed");
            }
        }
    }
    assert!(touching > 100);
    for i in 0..g.len() {
        let seen: usize = list.adjacent(i).len();
        let expect = list.pairs.iter().filter(|p| p[0] as usize == i || p[1] as usize == i).count();
        assert_eq!(seen, expect, "adjacency of grain {i}");
    }
}

/// A rebuild keeps the spring of every pair that stays listed, and the list is stale only
/// after some grain has moved half the skin.
#[test]
fn springs_survive_a_rebuild() {
    let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| c.critical_ratio = 0.005);
    let (mut g, _) = scene();
    g.set_dt(p.dt);
    let (_, r_max) = g.radius_range();
    let mut list = PairList::new(2e-4, SIZE, r_max, g.len());
    list.build(&g);
    let mut results = Vec::new();
    pair_forces(&p, &g, &mut list, &mut results);
    list.springs.swap(0, 1);
    let before: Vec<([u32; 2], DVec3)> = list.pairs.iter().copied().zip(list.springs[0].iter().copied()).collect();
    assert!(before.iter().filter(|(_, e)| e.length() > 0.0).count() > 100);
    assert!(!list.stale(&g));
    g.x[0][0].x += 0.4 * 2e-4;
    assert!(!list.stale(&g), "0.4 skin is less than half the skin");
    g.x[0][0].x += 0.2 * 2e-4;
    assert!(list.stale(&g), "0.6 skin is more than half the skin");
    assert!(list.update(&g));
    for (pair, eps) in before {
        if let Some(k) = list.pairs.iter().position(|q| *q == pair) {
            assert_eq!(list.springs[0][k], eps, "spring of pair {pair:?}");
        }
    }
    assert_eq!(list.builds, 2);
}

/// The team of threads in lockstep (`cpu::team`) gives the serial step's results bit for
/// bit (same arithmetic in the same order per grain and per pair), with Verlet and with
/// Gear at two corrector iterations, through pair-list rebuilds.
#[test]
fn team_steps_equal_serial_steps() {
    use granflow::config::Integrator;
    use granflow::dem::step::CpuDem;
    for (integrator, iters) in [(Integrator::Verlet, 1), (Integrator::Gear, 2)] {
        let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
            c.integrator = integrator;
            c.corrector_iterations = iters;
            c.critical_ratio = 0.02;
        });
        let (g, geom) = scene();
        let (_, r_max) = g.radius_range();
        let grid = Grid::new(SIZE, r_max, g.len());
        let mut serial = CpuDem::new(p.clone(), geom.clone(), grid, g.clone());
        let mut team = CpuDem::new(p, geom, grid, g);
        for _ in 0..400 {
            serial.step();
        }
        // from a never-built list, then in two calls with another team size
        granflow::dem::cpu::team::advance(&mut team, 150, 2);
        granflow::dem::cpu::team::advance(&mut team, 250, 3);
        assert!(serial.pairs.builds > 2, "the steps must rebuild the pair list ({} builds)", serial.pairs.builds);
        assert_eq!(team.pairs.builds, serial.pairs.builds, "{integrator:?}: builds");
        for i in 0..serial.grains.len() {
            assert_eq!(team.grains.x[i], serial.grains.x[i], "{integrator:?}: grain {i}");
            assert_eq!(team.grains.w[i], serial.grains.w[i], "{integrator:?}: grain {i}");
        }
        assert_eq!(team.forces.force, serial.forces.force);
        assert_eq!(team.forces.contacts, serial.forces.contacts);
    }
}
