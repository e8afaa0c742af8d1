//! The CPU solver's pair list (each pair once, springs per pair) against the per-grain
//! gather that is the twin of `contacts.wgsl` (physics.md 1.1-1.5).

mod common;

use common::*;
use glam::DVec3;
use granflow::dem::cpu::bin::{bin_cells, bin_particles};
use granflow::dem::cpu::contacts::{contacts, CellWalk};
use granflow::dem::cpu::neighbours::PairList;
use granflow::dem::cpu::pairs::{contacts_from_pairs, pair_forces, GatherScratch, PairForce, PairResults};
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
        list.build(&p, &g, &geom.walls);
        let mut results = PairResults::default();
        let (mut ta, mut tb) = (ContactTable::new(n, mc), ContactTable::new(n, mc));
        let (mut pa, mut pb) = (ContactTable::new(n, mc), ContactTable::new(n, mc));
        for round in 0..2 {
            let mut gather = GrainForces::new(n);
            contacts(&p, &geom, &CellWalk { grid: &grid, bins: &bins }, &g, &ta, &mut tb, &mut gather);
            let mut pairs = GrainForces::new(n);
            pair_forces(&p, &g, &mut list, &mut results);
            contacts_from_pairs(&p, &geom, &g, &list, &results, &pa, &mut pb, &mut pairs, &mut GatherScratch::default());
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

/// Binning from the grains' cells (`bin_cells`, the pair list's build) gives the bins of the
/// shader's passes (`bin_particles`), on a grid with a bin per cell and on one whose cells
/// share hashed bins, with grains outside the box clamped to its border cells.
#[test]
fn binning_from_cells_equals_the_binning_passes() {
    let (mut g, _) = scene();
    g.x[0][0] = DVec3::new(-0.01, 0.5, -3e-3);
    g.x[1][0] = DVec3::new(f64::NAN, 0.0, 0.0);
    for size in [SIZE, [10.0, 10.0, 10.0]] {
        let (_, r_max) = g.radius_range();
        let grid = Grid::new(size, r_max, g.len());
        let (mut a, mut b) = (CellBins::default(), CellBins::default());
        bin_particles(&mut a, &grid, &g);
        let cells: Vec<[i32; 3]> = g.x.iter().map(|x| grid.coords(x[0])).collect();
        bin_cells(&mut b, &grid, &cells);
        assert_eq!(a.cell_start, b.cell_start, "grid of {} bins, direct {}", grid.n_bins, grid.direct());
        assert_eq!(a.sorted, b.sorted);
        assert_eq!(a.cell_count, b.cell_count);
        // the cells as `floor` gives them, clamped to the grid
        for p in g.x.iter().map(|x| x[0]).chain([DVec3::new(-0.5e-3, -2.0, 1e9), DVec3::splat(-1e-300), DVec3::new(grid.cell_size, 3.0 * grid.cell_size - 1e-18, f64::INFINITY)]) {
            let q = (p - grid.origin) / grid.cell_size;
            let want = [0, 1, 2].map(|a| (q[a].floor() as i64).clamp(0, grid.dims[a] as i64 - 1) as i32);
            assert_eq!(grid.coords(p), want, "cell of {p:?}");
        }
    }
}

/// Every overlapping pair (brute force over all pairs) is in the list, once, as (i, j), i < j.
#[test]
fn pair_list_holds_every_contact_once() {
    let p = params([0.0, 0.0, -9.81], 0.95e-3, |_| {});
    let (g, geom) = scene();
    let (_, r_max) = g.radius_range();
    let mut list = PairList::new(2e-4, SIZE, r_max, g.len());
    list.build(&p, &g, &geom.walls);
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
    let (mut g, geom) = scene();
    g.set_dt(p.dt);
    let (_, r_max) = g.radius_range();
    let mut list = PairList::new(2e-4, SIZE, r_max, g.len());
    list.build(&p, &g, &geom.walls);
    let mut results = PairResults::default();
    pair_forces(&p, &g, &mut list, &mut results);
    list.springs.swap(0, 1);
    let before: Vec<([u32; 2], DVec3)> = list.pairs.iter().copied().zip(list.springs[0].iter().copied()).collect();
    assert!(before.iter().filter(|(_, e)| e.length() > 0.0).count() > 100);
    assert!(!list.stale(&g));
    g.x[0][0].x += 0.4 * 2e-4;
    assert!(!list.stale(&g), "0.4 skin is less than half the skin");
    g.x[0][0].x += 0.2 * 2e-4;
    assert!(list.stale(&g), "0.6 skin is more than half the skin");
    assert!(list.update(&p, &g, &geom.walls));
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
        // from a never-built list, then in two calls with another team size (an odd count
        // first: the buffers that trade roles every step are handed back in order)
        granflow::dem::cpu::team::advance(&mut team, 151, 2);
        granflow::dem::cpu::team::advance(&mut team, 249, 3);
        assert!(serial.pairs.builds > 2, "the steps must rebuild the pair list ({} builds)", serial.pairs.builds);
        assert_eq!(team.pairs.builds, serial.pairs.builds, "{integrator:?}: builds");
        for i in 0..serial.grains.len() {
            assert_eq!(team.grains.x[i], serial.grains.x[i], "{integrator:?}: grain {i}");
            assert_eq!(team.grains.w[i], serial.grains.w[i], "{integrator:?}: grain {i}");
        }
        assert_eq!(team.forces.force, serial.forces.force);
        assert_eq!(team.forces.contacts, serial.forces.contacts);
        assert_eq!(team.pairs.springs[0], serial.pairs.springs[0], "{integrator:?}: springs of the next step");
        assert_eq!(team.tables[0].slots, serial.tables[0].slots, "{integrator:?}: contact table of the next step");
    }
}

/// The lanes kernels (`contact_lanes`) give the scalar functions' results to the bit: every
/// listed pair of a pile that has been stepping (springs carried, contacts sticking and
/// sliding, rolling on) through `lanes_apply` against `pair_force`, and every wall contact
/// through `wall_forces` against `contact_force` and `rolling_moment`; in every lane width
/// the processor has (the portable lanes, AVX2 and AVX-512 registers where it has them).
#[test]
fn contact_lanes_equal_the_scalar_functions() {
    use granflow::dem::contact_law::rolling_moment;
    use granflow::dem::cpu::contact_lanes::{lanes_apply_in, lanes_cover, wall_forces_of_width, LaneWidth, WallTouch, LANES_512};
    use granflow::dem::cpu::contacts::{contact_force, fixed_contact};
    use granflow::dem::cpu::pairs::pair_force;
    use granflow::dem::step::CpuDem;
    let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| c.critical_ratio = 0.02);
    assert!(lanes_cover(&p) && p.rolling_on());
    let (g, geom) = scene();
    let (_, r_max) = g.radius_range();
    let mut dem = CpuDem::new(p.clone(), geom.clone(), Grid::new(SIZE, r_max, g.len()), g);
    for _ in 0..300 {
        dem.step();
    }
    let (g, l) = (&dem.grains, &dem.pairs);
    let n = l.pairs.len();
    let widths: Vec<LaneWidth> = LaneWidth::ALL.into_iter().filter(|w| w.available()).collect();
    println!("lane widths of this processor: {widths:?}");
    // walls: every grain's touching walls, springs from the solver's table
    let touches = WallTouch::all(&p, g, &geom.walls, &dem.tables[0]);
    assert!(touches.len() >= 2 * LANES_512, "the pile must touch its walls ({} contacts)", touches.len());
    for &width in &widths {
        let (mut lanes, mut flags, mut lanes_eps) = (vec![PairForce::default(); n], vec![false; n], vec![DVec3::ZERO; n]);
        lanes_apply_in(width, &p, g, &l.pairs, &l.constants, &l.springs[0], &mut lanes, &mut flags, &mut lanes_eps, &mut Vec::new());
        let (mut touching, mut slides) = (0, 0);
        for k in 0..n {
            let scalar = pair_force(&p, g, l.pairs[k], &l.constants[k], l.springs[0][k]);
            let bits = |r: &PairForce| [r.force.to_array(), r.moment_arm.to_array(), r.rolling.to_array(), [r.c_v, r.c_t, r.c_r]].map(|a| a.map(f64::to_bits));
            assert_eq!(flags[k], scalar.is_some(), "{width:?}: pair {k}");
            let eps = scalar.map_or(DVec3::ZERO, |(_, eps)| eps);
            if let Some((r, _)) = scalar {
                assert_eq!(bits(&lanes[k]), bits(&r), "{width:?}: pair {k}: {:?}", l.pairs[k]);
                touching += 1;
                slides += (r.c_t < l.constants[k].coef.c_t) as usize;
            }
            assert_eq!(lanes_eps[k].to_array().map(f64::to_bits), eps.to_array().map(f64::to_bits), "{width:?}: spring of pair {k}");
        }
        assert!(touching >= 4 * LANES_512, "the pile must have many touching pairs ({touching})");
        assert!(slides > 0, "some pairs must slide");
        let mut out = Vec::new();
        wall_forces_of_width(width, &p, g, &touches, &mut out);
        assert_eq!(out.len(), touches.len());
        for (t, (cf, (m, c_r))) in touches.iter().zip(&out) {
            let i = t.grain as usize;
            let c = fixed_contact(&p, g, i, t.partner, t.n, t.xi, g.radius[i], t.mu, None);
            let want = contact_force(&p, g, i, &c, t.eps_old);
            let (wm, wc) = rolling_moment(&p, g.omega(i) - c.w_partner, want.f_n, c.a_r, 1.0 / g.inertia[i], c.inv_j_partner);
            let bits = |a: [f64; 3]| a.map(f64::to_bits);
            assert_eq!(bits(cf.force.to_array()), bits(want.force.to_array()), "{width:?}: wall contact of grain {i}");
            assert_eq!(bits(cf.moment.to_array()), bits(want.moment.to_array()), "{width:?}: wall contact of grain {i}");
            assert_eq!(bits(cf.spring.to_array()), bits(want.spring.to_array()), "{width:?}: wall contact of grain {i}");
            assert_eq!(bits([cf.f_n, cf.c_n, cf.c_t]), bits([want.f_n, want.c_n, want.c_t]), "{width:?}: wall contact of grain {i}");
            assert_eq!(bits(m.to_array()), bits(wm.to_array()), "{width:?}: rolling at the wall, grain {i}");
            assert_eq!(c_r.to_bits(), wc.to_bits(), "{width:?}: rolling at the wall, grain {i}");
        }
    }
}
