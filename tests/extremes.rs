//! The DEM at the extremes of scenes.md section 7, at small size: each case keeps its
//! invariants (no energy gained, no grain through a wall, a pile that rests) with both
//! integrators at their column settings (Verlet at cr 0.03; Gear at cr 0.01 with two
//! corrector iterations). The cases that stop instead (a critical ratio past the limit,
//! deep overlaps in a particle file) are in tests/cli.rs and tests/bad_input.rs.

mod common;

use common::*;
use glam::DVec3;
use granflow::config::{DemConfig, Integrator};
use granflow::dem::geometry::Geometry;
use granflow::dem::step::DemBackend;

/// The two integrator settings of the column configs.
fn settings() -> [(&'static str, fn(&mut DemConfig)); 2] {
    [
        ("verlet cr 0.03", |c: &mut DemConfig| {
            c.integrator = Integrator::Verlet;
            c.critical_ratio = 0.03;
        }),
        ("gear cr 0.01 x2", |c: &mut DemConfig| {
            c.integrator = Integrator::Gear;
            c.critical_ratio = 0.01;
            c.corrector_iterations = 2;
        }),
    ]
}

/// A grain hitting the floor at 10 m/s: the overlap stays below the radius (no grain
/// passes the wall), it leaves upwards no faster than it came (e = 0.9: at most 0.9 of
/// the speed plus 1%), and for the stiffness of the column (k = 3e4 N/m) the largest
/// overlap is about v sqrt(m / k) = 0.22 mm, 23% of the radius.
#[test]
fn a_10_m_s_impact_on_a_wall_rebounds_without_passing_it() {
    for (name, set) in settings() {
        let p = params([0.0; 3], 0.95e-3, |c| {
            set(c);
            c.restitution = 0.9;
        });
        let size = [0.01, 0.01, 0.01];
        let geom = Geometry::domain_box(size, [true; 6], 0.35);
        let r = 0.95e-3;
        let g = grains(&[(DVec3::new(0.005, 0.005, r + 1e-5), r, DVec3::new(0.0, 0.0, -10.0), DVec3::ZERO)]);
        let dt = p.dt;
        let mut s = cpu(p, geom, size, g);
        let mut z_min = f64::INFINITY;
        for _ in 0..(2e-4 / dt) as u64 {
            s.advance(1).unwrap();
            z_min = z_min.min(s.grains.pos(0).z);
        }
        let v = s.grains.vel(0);
        let overlap = r - z_min;
        eprintln!("{name}: largest overlap {overlap:.3e} m ({:.0}% of r), rebound {:.3} m/s", 100.0 * overlap / r, v.z);
        assert!(z_min > 0.0 && overlap < 0.5 * r, "{name}: overlap {overlap:.3e} m");
        assert!(v.z > 0.0 && v.z <= 0.9 * 10.0 * 1.01, "{name}: rebound {v}");
        assert!((overlap - 10.0 * (s.grains.mass[0] / 3e4f64).sqrt()).abs() < 0.1 * overlap, "{name}: overlap {overlap:.3e}");
    }
}

/// Elastic energy of the grains' overlaps with the walls of the small pile's cell (its
/// last column starts up to 28 um into the +x wall), linear springs of stiffness `k` [J].
fn wall_spring_energy(s: &granflow::dem::step::CpuDem, k: f64) -> f64 {
    let size = [0.0132, 0.0024, 0.03];
    let g = &s.grains;
    (0..g.len())
        .map(|i| {
            let (x, r) = (g.pos(i).to_array(), g.radius[i]);
            (0..3).map(|a| (r - x[a]).max(0.0).powi(2) + if a < 2 { (x[a] + r - size[a]).max(0.0).powi(2) } else { 0.0 }).sum::<f64>() * 0.5 * k
        })
        .sum()
}

/// The small pile at restitution 0.01 and 0.99 and friction 0 and 1 (grains and walls),
/// without rolling resistance, over 0.15 s of settling: kinetic plus potential energy never
/// rises above the start's total energy (kinetic, potential and the elastic energy of the
/// start's overlaps with a wall, 1.2e-2 of E_pot) by more than 1e-5 of E_pot, and ends below
/// it. (Without the elastic part the sum rises by up to 1.2e-2 of E_pot in the first 0.5
/// ms at e = 0.99, as the overlapping grains are pushed off the wall: that is the start's
/// spring energy, the same for every step.)
#[test]
fn restitution_and_friction_extremes_gain_no_energy() {
    for (name, set) in settings() {
        for e in [0.01, 0.99] {
            for mu in [0.0, 1.0] {
                let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
                    set(c);
                    c.restitution = e;
                    c.friction_particle = mu;
                    c.friction_wall = mu;
                    c.rolling_coefficient = 0.0;
                });
                let (mut s, dt) = small_pile(p);
                let (k0, p0) = energies(&s);
                let e0 = k0 + p0 + wall_spring_energy(&s, 3e4);
                let mut rise = f64::NEG_INFINITY;
                for _ in 0..30 {
                    s.advance((0.005 / dt) as u64).unwrap();
                    let (k, pe) = energies(&s);
                    rise = rise.max(k + pe - e0);
                    assert!(s.grains.pos(0).is_finite());
                }
                let (k1, p1) = energies(&s);
                eprintln!("{name}, e = {e}, mu = {mu}: largest rise {:.2e} of E_pot, end {:.3e} of the start", rise / p0, (k1 + p1) / e0);
                assert!(rise <= 1e-5 * p0, "{name}, e = {e}, mu = {mu}: energy rose by {rise:.3e} J ({:.2e} of E_pot)", rise / p0);
                assert!(k1 + p1 < e0, "{name}, e = {e}, mu = {mu}: no energy lost");
            }
        }
    }
}

/// Contact stiffness scaled by 0.01 and 100 (the step follows t_coll): the pile settles
/// without gaining energy (against the start's total, the wall overlaps' spring energy
/// included), the soft one with overlaps of its weight (larger, under 20% of
/// a radius), the stiff one with overlaps 100 times smaller than the column's.
#[test]
fn stiffness_from_x0_01_to_x100_settles_the_pile() {
    for (name, set) in settings() {
        let mut overlaps = Vec::new();
        for k in [300.0, 3e6] {
            let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
                set(c);
                c.linear_stiffness = k;
            });
            let (mut s, dt) = small_pile(p);
            let (k0, p0) = energies(&s);
            let e0 = k0 + p0 + wall_spring_energy(&s, k);
            let mut rise = f64::NEG_INFINITY;
            for _ in 0..10 {
                s.advance((0.01 / dt) as u64).unwrap();
                let (kk, pe) = energies(&s);
                rise = rise.max(kk + pe - e0);
            }
            let g = &s.grains;
            // the deepest floor overlap
            let deepest = (0..g.len()).map(|i| g.radius[i] - g.pos(i).z).fold(f64::NEG_INFINITY, f64::max);
            let (kin, pot) = energies(&s);
            eprintln!("{name}, k = {k}: deepest floor overlap {deepest:.3e} m, E_kin/E_pot {:.2e}, rise {:.2e}", kin / pot, rise / p0);
            assert!(rise <= 1e-5 * p0, "{name}, k = {k}: energy rose by {:.2e} of E_pot", rise / p0);
            assert!(deepest < 0.2 * 0.95e-3, "{name}, k = {k}: floor overlap {deepest:.3e} m");
            overlaps.push(deepest);
        }
        assert!(overlaps[0] > 100.0 * overlaps[1], "{name}: the soft pile's overlaps {:.3e} against the stiff one's {:.3e}", overlaps[0], overlaps[1]);
    }
}

/// The small pile settled for 0.5 s, then left alone for 10 s (Verlet at cr 0.05, the
/// column's setting), with rolling resistance and without: the energy does not grow after
/// settling (each 0.5 s it stays below the settled value plus 1e-6 of E_pot), and with
/// rolling resistance every grain creeps below 1 mm/s over the last second.
#[test]
fn a_settled_pile_left_for_10_s_creeps_below_1_mm_s_and_gains_no_energy() {
    for (rolling, t_end) in [(0.02, 10.0), (0.0, 5.0)] {
        let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
            c.integrator = Integrator::Verlet;
            c.critical_ratio = 0.05;
            c.rolling_coefficient = rolling;
        });
        let (mut s, dt) = small_pile(p);
        s.advance((0.5 / dt) as u64).unwrap();
        let (k, pe) = energies(&s);
        let settled = k + pe;
        let mut rise = f64::NEG_INFINITY;
        let mut creep: f64 = 0.0;
        let chunks = ((t_end - 0.5) / 0.5f64).round() as usize;
        for c in 0..chunks {
            s.advance((0.5 / dt) as u64).unwrap();
            let (k, pe) = energies(&s);
            rise = rise.max(k + pe - settled);
            if c + 2 >= chunks {
                creep = creep.max(max_speed(&s));
            }
        }
        eprintln!("rolling {rolling}, {t_end} s: largest energy rise after settling {:.2e} of E_pot, largest speed over the last second {creep:.2e} m/s", rise / pe);
        assert!(rise <= 1e-6 * pe, "rolling {rolling}: energy grew by {:.2e} of E_pot", rise / pe);
        if rolling > 0.0 {
            assert!(creep < 1e-3, "rolling {rolling}: creep {creep:.3e} m/s");
        }
    }
}
