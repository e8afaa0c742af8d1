//! Physics checks of the DEM on the CPU reference (physics.md section 1).

mod common;


use common::*;
use glam::DVec3;
use granflow::dem::contact_law::linear_contact_time;
use granflow::dem::geometry::Geometry;
use granflow::dem::step::DemBackend;

const R: f64 = 1.0e-3;

/// Two grains approach head-on at 0.1 m/s each, linear model, no friction or gravity:
/// the rebound speed ratio is the requested restitution within 1%, and the contact lasts
/// t_coll.
#[test]
fn binary_collision_restitution_and_contact_time() {
    for &e in &[0.9, 0.5, 0.1] {
        let p = params([0.0; 3], R, |c| {
            c.restitution = e;
            c.friction_particle = 0.0;
            c.rolling_coefficient = 0.0;
            c.critical_ratio = 0.005;
        });
        let size = [0.02, 0.02, 0.02];
        let v0 = 0.1;
        let g = grains(&[
            (DVec3::new(0.01 - 1.05 * R, 0.01, 0.01), R, DVec3::new(v0, 0.0, 0.0), DVec3::ZERO),
            (DVec3::new(0.01 + 1.05 * R, 0.01, 0.01), R, DVec3::new(-v0, 0.0, 0.0), DVec3::ZERO),
        ]);
        let m = g.mass[0];
        let t_coll = linear_contact_time(30000.0, 0.5 * m, p.alpha_n);
        let dt = p.dt;
        let mut s = cpu(p, Geometry::default(), size, g);
        let mut t = 0.0;
        let mut t_in = None;
        let mut t_out = None;
        for _ in 0..200_000 {
            s.advance(1).unwrap();
            t += dt;
            let touching = s.forces.contacts[0] > 0;
            if touching && t_in.is_none() {
                t_in = Some(t);
            }
            if !touching && t_in.is_some() {
                t_out = Some(t);
                break;
            }
        }
        let duration = t_out.unwrap() - t_in.unwrap();
        let v_rel = s.grains.vel(1).x - s.grains.vel(0).x;
        let e_meas = v_rel / (2.0 * v0);
        eprintln!("e = {e}: measured {e_meas:.4}, contact {duration:.4e} s, t_coll {t_coll:.4e} s");
        if e >= 0.9 {
            // weak damping: the force never wants to pull, the formula holds exactly
            assert!((e_meas - e).abs() / e < 0.01, "e = {e}: measured {e_meas}");
            assert!((duration - t_coll).abs() / t_coll < 0.01, "e = {e}: contact {duration:.4e} s, t_coll {t_coll:.4e} s");
        } else {
            // strong damping: the dashpot would pull near the end of the contact; the clamp
            // (F_n >= 0, physics.md 1.2) releases the grains early, with more than e of the
            // speed (Schwager & Poeschel 2007). Measured: e = 0.5 -> 0.552, e = 0.1 -> 0.251.
            assert!(e_meas > e && e_meas < e + 0.16, "e = {e}: measured {e_meas}");
            assert!(duration < t_coll, "e = {e}: contact {duration:.4e} s, t_coll {t_coll:.4e} s");
        }
    }
}

/// Friction opposes slip in both models: grain 2 slides tangentially over grain 1; the
/// friction on grain 2 points against its slip and grain 1 is dragged along.
#[test]
fn friction_opposes_slip() {
    use granflow::dem::cpu::contacts::{contact_force, for_each_contact, CellWalk};
    use granflow::dem::cpu::bin::bin_particles;
    use granflow::dem::grid::CellBins;
    for sf in [true, false] {
        let p = params([0.0; 3], R, |c| {
            c.static_friction = sf;
            c.rolling_coefficient = 0.0;
        });
        let size = [0.02, 0.02, 0.02];
        let slip = DVec3::new(0.0, 0.03, 0.0);
        let mut g = grains(&[
            (DVec3::new(0.01, 0.01, 0.01), R, DVec3::ZERO, DVec3::ZERO),
            (DVec3::new(0.01 + 1.999 * R, 0.01, 0.01), R, slip, DVec3::ZERO),
        ]);
        g.set_dt(p.dt);
        let s = cpu(p.clone(), Geometry::default(), size, g);
        let mut bins = CellBins::default();
        bin_particles(&mut bins, &s.grid, &s.grains);
        for (i, sign) in [(0usize, 1.0), (1usize, -1.0)] {
            let mut seen = false;
            for_each_contact(&p, &s.geom, &CellWalk { grid: &s.grid, bins: &bins }, &s.grains, i, |c| {
                let cf = contact_force(&p, &s.grains, i, c, DVec3::ZERO);
                let (f, m, f_n) = (cf.force, cf.moment, cf.f_n);
                let f_t = f + c.n * f_n;
                assert!(f_t.dot(slip) * sign > 0.0, "sf {sf}: grain {i} tangential force {f_t:?}");
                assert!(f_t.length() <= p.mu_p * f_n * 1.000001, "Coulomb limit");
                assert!(m.length() > 0.0, "friction spins the grain");
                seen = true;
            });
            assert!(seen);
        }
    }
}

/// A block-like grain (rotation locked by a huge moment of inertia) on a plane tilted by
/// theta sticks when tan(theta) < mu and slides with a = g (sin - mu_d cos) when above.
#[test]
fn block_on_incline_sticks_below_and_slides_above_friction_angle() {
    let mu = 0.35;
    for (tan_theta, slides) in [(0.30, false), (0.40, true)] {
        let th = f64::atan(tan_theta);
        let g0 = 9.81;
        let gravity = [g0 * th.sin(), 0.0, -g0 * th.cos()];
        let p = params(gravity, R, |c| {
            c.friction_wall = mu;
            c.rolling_coefficient = 0.0;
            c.critical_ratio = 0.005;
        });
        let size = [0.2, 0.01, 0.01];
        let geom = Geometry::domain_box(size, [false, false, false, false, true, false], mu);
        let mut g = grains(&[(DVec3::new(0.02, 0.005, R - 5e-9), R, DVec3::ZERO, DVec3::ZERO)]);
        g.inertia[0] *= 1e9;
        let dt = p.dt;
        let mut s = cpu(p, geom, size, g);
        s.advance((0.02 / dt) as u64).unwrap();
        let (x1, v1) = (s.grains.pos(0).x, s.grains.vel(0).x);
        s.advance((0.1 / dt) as u64).unwrap();
        let (x2, v2) = (s.grains.pos(0).x, s.grains.vel(0).x);
        if slides {
            let a = (v2 - v1) / (((0.1 / dt) as u64) as f64 * dt);
            let expect = g0 * (th.sin() - 0.9 * mu * th.cos());
            assert!((a - expect).abs() / expect < 0.02, "tan {tan_theta}: a = {a}, expected {expect}");
        } else {
            assert!((x2 - x1).abs() < 1e-7, "tan {tan_theta}: crept by {:.3e} m", x2 - x1);
            assert!(v2.abs() < 1e-5, "tan {tan_theta}: v = {v2}");
        }
    }
}

/// A sphere rolling on a plane with rolling resistance decelerates at c g / 1.4 (within 2%)
/// and then stays at rest: no chatter of the constant moment.
#[test]
fn rolling_sphere_decelerates_at_c_g_over_1_4_and_stays_at_rest() {
    let c_roll = 0.02;
    let g0 = 9.81;
    // cr = 0.003: inside the first-order Gear stability limit of a resting contact (gear.rs)
    let p = params([0.0, 0.0, -g0], R, |c| {
        c.rolling_coefficient = c_roll;
        c.critical_ratio = 0.003;
    });
    let size = [0.2, 0.01, 0.01];
    let geom = Geometry::domain_box(size, [false, false, false, false, true, false], 0.35);
    let v0 = 0.02;
    let g = grains(&[(DVec3::new(0.02, 0.005, R - 5.1e-9), R, DVec3::new(v0, 0.0, 0.0), DVec3::new(0.0, v0 / R, 0.0))]);
    let dt = p.dt;
    let mut s = cpu(p, geom, size, g);
    let chunk = (0.01 / dt) as u64;
    s.advance(chunk).unwrap();
    let v_a = s.grains.vel(0).x;
    s.advance(5 * chunk).unwrap();
    let v_b = s.grains.vel(0).x;
    let a = (v_a - v_b) / (5.0 * chunk as f64 * dt);
    let expect = c_roll * g0 / 1.4;
    assert!((a - expect).abs() / expect < 0.02, "deceleration {a}, expected {expect}");
    // stops after v0 / a = 0.143 s; watch it for 0.2 s more
    s.advance((0.15 / dt) as u64).unwrap();
    let x_stop = s.grains.pos(0).x;
    let mut max_v: f64 = 0.0;
    let mut max_w: f64 = 0.0;
    for _ in 0..20 {
        s.advance(chunk).unwrap();
        max_v = max_v.max(s.grains.vel(0).length());
        max_w = max_w.max(s.grains.omega(0).length());
    }
    let creep = s.grains.pos(0).x - x_stop;
    eprintln!("after stopping: |v| up to {max_v:.2e} m/s, |w| up to {max_w:.2e} rad/s, creep {creep:.2e} m");
    assert!(max_v < 1e-6 && max_w < 1e-3, "at rest: |v| up to {max_v:.2e} m/s, |w| up to {max_w:.2e} rad/s");
    assert!(creep.abs() < 1e-8, "crept {creep:.2e} m after stopping");
}

/// With e = 1 and no friction or rolling, grains bouncing in a box under gravity keep their
/// mechanical energy (to the elastic energy in contacts at the sample times).
#[test]
fn energy_is_conserved_with_elastic_frictionless_contacts() {
    let p = params([0.0, 0.0, -9.81], R, |c| {
        c.restitution = 1.0;
        c.friction_particle = 0.0;
        c.friction_wall = 0.0;
        c.rolling_coefficient = 0.0;
        c.tangential_damping = 0.0;
        c.critical_ratio = 0.005;
    });
    let size = [0.02, 0.0024, 0.03];
    let geom = Geometry::domain_box(size, [true, true, true, true, true, false], 0.0);
    let mut list = Vec::new();
    for k in 0..4 {
        for i in 0..4 {
            list.push((DVec3::new(0.003 + 0.0045 * i as f64, 0.0012, 0.004 + 0.005 * k as f64), R, DVec3::new(0.05 * (i as f64 - 1.5), 0.0, 0.02 * k as f64), DVec3::ZERO));
        }
    }
    let g = grains(&list);
    let dt = p.dt;
    let mut s = cpu(p, geom, size, g);
    let energy = |s: &granflow::dem::step::CpuDem| {
        let g = &s.grains;
        (0..g.len()).map(|i| 0.5 * g.mass[i] * g.vel(i).length_squared() + 0.5 * g.inertia[i] * g.omega(i).length_squared() + g.mass[i] * 9.81 * g.pos(i).z).sum::<f64>()
    };
    let e0 = energy(&s);
    let mut max_up: f64 = 0.0;
    for _ in 0..20 {
        s.advance((0.01 / dt) as u64).unwrap();
        max_up = max_up.max((0..s.grains.len()).map(|i| s.grains.vel(i).z).fold(0.0, f64::max));
        let e = energy(&s);
        assert!((e - e0).abs() / e0 < 2e-3, "energy drifted from {e0:.6e} to {e:.6e} J");
    }
    // the bottom row falls 3 mm and bounces back up at sqrt(2 g h) = 0.24 m/s
    assert!(max_up > 0.15, "the grains must bounce (max upward speed {max_up})");
}

/// A too-large critical_ratio makes the total energy grow; the run loop detects it (see
/// `tests/cli.rs`); here the mechanism: at cr = 0.02 the tangential spring-dashpot of a
/// rolling sphere is outside Gear's stability region and the friction force chatters.
#[test]
fn tangential_force_chatters_only_above_the_stability_limit() {
    let run = |cr: f64, iters: u32| {
        let p = params([0.0, 0.0, -9.81], R, |c| {
            c.rolling_coefficient = 0.02;
            c.critical_ratio = cr;
            c.corrector_iterations = iters;
        });
        let size = [0.2, 0.01, 0.01];
        let geom = Geometry::domain_box(size, [false, false, false, false, true, false], 0.35);
        let g = grains(&[(DVec3::new(0.02, 0.005, R - 5.1e-9), R, DVec3::new(0.02, 0.0, 0.0), DVec3::new(0.0, 20.0, 0.0))]);
        let dt = p.dt;
        let mut s = cpu(p, geom, size, g);
        s.advance((0.01 / dt) as u64).unwrap();
        let mut flips = 0;
        let mut last = 0.0f64;
        for _ in 0..200 {
            s.advance(1).unwrap();
            let fx = s.forces.force[0].x;
            if fx * last < 0.0 {
                flips += 1;
            }
            last = fx;
        }
        flips
    };
    let (stable, unstable) = (run(0.005, 1), run(0.02, 1));
    let iterated = run(0.02, 2);
    eprintln!(
        "sign flips of the friction force in 200 steps: {stable} at cr = 0.005, {unstable} at cr = 0.02, {iterated} at cr = 0.02 with 2 corrector iterations"
    );
    assert_eq!(stable, 0, "stable: no sign flips of the friction force");
    assert!(unstable > 50, "unstable: the friction force flips sign step after step");
    assert_eq!(iterated, 0, "two corrector iterations: no sign flips at cr = 0.02");
}

/// Kinetic over potential energy of a small pile (60 grains in the column's narrow cell,
/// W = 2.4 mm) after `t1` and `t1 + 0.05` s of settling, at critical ratio `cr` with
/// `iters` corrector iterations and implicit damping on or off.
fn pile_energy(cr: f64, iters: u32, implicit: bool, t1: f64) -> (f64, f64) {
    pile_energy_with(granflow::config::Integrator::Gear, cr, iters, implicit, t1)
}

/// [`pile_energy`] with the given integrator.
fn pile_energy_with(integrator: granflow::config::Integrator, cr: f64, iters: u32, implicit: bool, t1: f64) -> (f64, f64) {
    pile_energy_cfg(
        |c| {
            c.integrator = integrator;
            c.critical_ratio = cr;
            c.corrector_iterations = iters;
            c.implicit_damping = implicit;
        },
        t1,
    )
}

/// [`pile_energy`] with the reference parameters changed by `f`.
fn pile_energy_cfg(f: impl FnOnce(&mut granflow::config::DemConfig), t1: f64) -> (f64, f64) {
    let (mut s, dt) = common::small_pile(params([0.0, 0.0, -9.81], 0.95e-3, f));
    let ratio = |s: &granflow::dem::step::CpuDem| {
        let (kin, pot) = common::energies(s);
        kin / pot
    };
    s.advance((t1 / dt) as u64).unwrap();
    let a = ratio(&s);
    s.advance((0.05 / dt) as u64).unwrap();
    (a, ratio(&s))
}

/// A small pile settling at critical_ratio 0.01 without implicit damping.
/// With one correction per step its grains keep spinning in place: the tangential
/// dashpots of several contacts damp rotation faster than the first-order set's limit
/// (gear.rs). With two corrector iterations the pile comes to rest and stays there.
/// (At cr = 0.02 two iterations leave a slowly growing jitter of ~1e-10 J.)
#[test]
fn pile_comes_to_rest_with_two_corrector_iterations() {
    let (one, two) = (pile_energy(0.01, 1, false, 0.15), pile_energy(0.01, 2, false, 0.15));
    eprintln!(
        "kinetic / potential energy at 0.15 and 0.2 s, cr = 0.01: {:.2e}, {:.2e} (1 correction); {:.2e}, {:.2e} (2 iterations)",
        one.0, one.1, two.0, two.1
    );
    assert!(two.1 < 1e-9, "two iterations: the pile must be at rest, kinetic energy ratio {:e}", two.1);
    assert!(two.1 < 2.0 * two.0 + 1e-12, "two iterations: the energy must not grow at rest: {two:?}");
    assert!(one.1 > 1e3 * two.1, "one correction was expected to jitter: {:e} against {:e}", one.1, two.1);
}

/// The column configs' setting: velocity Verlet with implicit damping at critical_ratio
/// 0.03 brings the pile to rest (kinetic energy 2e-14 of the potential energy at 0.45 s and
/// 0.5 s; one force evaluation per step, 1/6 of those of Gear at cr 0.01 with two
/// iterations). Explicit Verlet creeps there, as LIGGGHTS's does on the column with the
/// dashpot on (../shared/peers/liggghts), and Gear with implicit damping and one
/// correction is unstable (its first-order set holds only to lambda dt < 1,
/// `tests/gear.rs`). This one pile is no measure of Verlet's largest step: at cr 0.04 and
/// 0.05 it keeps a floor of 1e-9 to 1e-8 and slips once (an avalanche at 20 mm/s near 0.5 s),
/// as other piles do at cr 0.02 and 0.03 ([`verlet_piles_rest_at_cr_0_05_and_creep_at_0_1`]).
#[test]
fn pile_rests_with_verlet_at_cr_0_03_not_with_gear() {
    use granflow::config::Integrator::{Gear, Verlet};
    let verlet = pile_energy_with(Verlet, 0.03, 1, true, 0.45);
    let explicit = pile_energy_with(Verlet, 0.03, 1, false, 0.45);
    let gear = pile_energy_with(Gear, 0.03, 1, true, 0.45);
    eprintln!(
        "kinetic / potential energy at 0.45 and 0.5 s, cr = 0.03: Verlet implicit {:.2e} {:.2e}; Verlet explicit {:.2e} {:.2e}; Gear implicit {:.2e} {:.2e}",
        verlet.0, verlet.1, explicit.0, explicit.1, gear.0, gear.1
    );
    assert!(verlet.1 < 1e-12, "Verlet with implicit damping: the pile must be at rest, {:e}", verlet.1);
    assert!(verlet.1 < 2.0 * verlet.0 + 1e-15, "Verlet: the energy must not grow at rest: {verlet:?}");
    assert!(explicit.1 > 1e3 * verlet.1, "explicit Verlet was expected to creep: {explicit:?}");
    assert!(gear.1 > 1e-6, "Gear with one correction was expected unstable at cr 0.03: {gear:?}");
}

/// Verlet with implicit damping at the column's critical ratio 0.05: four piles (seeds 0-3
/// of `small_pile_seeded`) settle and are at rest after 2 s, every grain slower than 0.1
/// mm/s at 1.9 s and at 2 s; at cr 0.1 a pile keeps creeping. A pile may slip while it
/// settles at any step (an avalanche of up to 20-26 mm/s in some seeds, near 0.5-2 s, at cr
/// 0.02 as at 0.05), so the check is at the end. Measured over the same four seeds, the
/// largest grain speed at 2 s [mm/s]:
/// cr 0.02: 0.0002, 0.0014, 0.043, 2.7 (mid-slip); 0.03: 0.0004, 0.0087, 0.0026, 0.0003;
/// 0.05: 0.0004, 0.0000, 0.026, 0.0002; 0.06: at most 0.032; 0.07: 0.015, 0.015, 0.11, 0.004;
/// 0.08: 0.008, 0.12, 0.027, 0.016; 0.1: 0.36, 0.12, 0.40, 5.3 (0.1-1 mm/s all along).
#[test]
fn verlet_piles_rest_at_cr_0_05_and_creep_at_0_1() {
    // the largest grain speed [m/s] of pile `k` at 1.9 s and at 2 s
    let settle = |cr: f64, k: u64| {
        let p = params([0.0, 0.0, -9.81], 0.95e-3, |c| {
            c.integrator = granflow::config::Integrator::Verlet;
            c.critical_ratio = cr;
            c.implicit_damping = true;
        });
        let (mut s, dt) = common::small_pile_seeded(p, k);
        s.advance((1.9 / dt) as u64).unwrap();
        let before = common::max_speed(&s);
        s.advance((0.1 / dt) as u64).unwrap();
        (before, common::max_speed(&s))
    };
    for k in 0..4 {
        let (before, end) = settle(0.05, k);
        eprintln!("cr 0.05, pile {k}: largest grain speed {:.4} mm/s at 1.9 s, {:.4} mm/s at 2 s", before * 1e3, end * 1e3);
        assert!(before.max(end) < 1e-4, "cr 0.05, pile {k}: a grain moves at {:.3} mm/s after 1.9 s", before.max(end) * 1e3);
    }
    let creeping = (0..4).map(|k| settle(0.1, k)).find(|&(_, end)| end > 1e-4);
    eprintln!("cr 0.1: largest grain speeds at 1.9 and 2 s {creeping:?} m/s");
    assert!(creeping.is_some(), "at cr 0.1 a pile was expected to keep creeping above 0.1 mm/s");
}

/// The force on an obstacle is the sum of what the grains exert on it: a grain resting on
/// a box obstacle and one on a fixed sphere press with their weights.
#[test]
fn obstacle_force_equals_the_weight_of_resting_grains() {
    use granflow::dem::geometry::{BoxObstacle, ObstacleSphere, MAX_OBSTACLES};
    let p = params([0.0, 0.0, -9.81], R, |c| c.critical_ratio = 0.003);
    let size = [0.05, 0.01, 0.05];
    let mut geom = Geometry::default();
    geom.obstacle_names = vec!["box".into(), "sphere".into()];
    geom.boxes.push(BoxObstacle { min: DVec3::new(0.01, 0.0, 0.0), max: DVec3::new(0.02, 0.01, 0.01), friction: 0.35, obstacle: 0 });
    geom.spheres.push(ObstacleSphere { centre: DVec3::new(0.035, 0.005, 0.01), radius: 2e-3, friction: 0.35, obstacle: 1 });
    let g = grains(&[
        (DVec3::new(0.015, 0.005, 0.01 + R + 1e-6), R, DVec3::ZERO, DVec3::ZERO),
        (DVec3::new(0.035, 0.005, 0.01 + 3e-3 + 1e-6), R, DVec3::ZERO, DVec3::ZERO),
    ]);
    let weight = g.mass[0] * 9.81;
    let dt = p.dt;
    let mut s = cpu(p, geom, size, g);
    s.advance((0.05 / dt) as u64).unwrap();
    for k in 0..2 {
        let f = s.forces.obstacle_force[k * MAX_OBSTACLES + k];
        assert!((f.z + weight).abs() / weight < 0.01, "obstacle {k}: force {f:?}, weight {weight:e}");
        assert!(f.x.abs() < 1e-3 * weight);
    }
}

/// A grain resting on the floor with speeds of 1e-300 m/s and rad/s, as a long rest leaves
/// the grains of a settled pile (the settled column's state holds speeds of 1e-165 m/s and
/// spins of 1e-317 rad/s), under Gear's reference setting (two corrector iterations,
/// critical_ratio 0.01, implicit damping): the dashpots scale its velocity and its higher
/// derivatives down step after step, and without `subnormals::FlushToZero` they go on
/// below 2.2e-308 as subnormals, at tens of times the cost of each operation (on the
/// column after 5000 steps: `x_3` of about 700 of 1275 grains, `w_2` and `w_3` of 780).
/// Each step flushes them on the thread that steps: none is left, the grain still rests at
/// its static overlap, and the calling thread's mode is its own again.
#[test]
fn a_resting_grain_keeps_no_subnormal_values() {
    use granflow::subnormals::FlushToZero;
    let p = params([0.0, 0.0, -9.81], R, |c| {
        c.integrator = granflow::config::Integrator::Gear;
        c.critical_ratio = 0.01;
        c.corrector_iterations = 2;
        c.implicit_damping = true;
    });
    let size = [0.01, 0.01, 0.01];
    let geom = Geometry::domain_box(size, [true; 6], 0.35);
    let m = RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let overlap = m * 9.81 / granflow::config::DemConfig::default().linear_stiffness;
    let tiny = 1e-300;
    let g = grains(&[(DVec3::new(0.005, 0.005, R - overlap), R, DVec3::new(tiny, tiny, 0.0), DVec3::splat(tiny))]);
    let mut s = cpu(p, geom, size, g);
    let subnormal = |s: &granflow::dem::step::CpuDem| {
        let g = &s.grains;
        g.x.iter().chain(&g.w).flat_map(|v| v.iter().flat_map(|d| d.to_array())).filter(|v| *v != 0.0 && !v.is_normal()).count()
    };
    let mut most = 0;
    for _ in 0..20 {
        s.advance(500).unwrap();
        most = most.max(subnormal(&s));
    }
    eprintln!("subnormal values of the grain's 36 at the end of each 500 steps: at most {most}; speed {:e} m/s", s.grains.vel(0).length());
    assert_eq!(most, 0, "no subnormal value in the grain's Gear values");
    assert!((s.grains.pos(0).z - (R - overlap)).abs() < 0.1 * overlap, "the grain rests at its static overlap: z = {:e} m", s.grains.pos(0).z);
    // the guard holds the mode only while it lives, and only on its thread
    let min = std::hint::black_box(f64::MIN_POSITIVE);
    assert!(!FlushToZero::active() && min / 4.0 > 0.0, "the caller's thread keeps gradual underflow");
    if cfg!(target_arch = "x86_64") {
        let flush = FlushToZero::new();
        assert!(FlushToZero::active() && std::hint::black_box(min) / 4.0 == 0.0, "flushed while the guard lives");
        drop(flush);
        assert!(!FlushToZero::active() && std::hint::black_box(min) / 4.0 > 0.0, "restored on drop");
    }
}
