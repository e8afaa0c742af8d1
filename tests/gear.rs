//! Gear predictor-corrector: order of accuracy and the choice of c_0 (physics.md 1.6).

use glam::DVec3;
use granflow::dem::gear::{correct_first, correct_second, predict, GEAR_C0};
use rand::{Rng, SeedableRng};

mod common;

/// Integrate x'' = -w^2 x - 2 zeta w x' from x = 1, x' = 0 to t_end with one force
/// evaluation per step from the predicted state; returns the error in x at t_end.
fn oscillator_error(c0: f64, zeta: f64, dt: f64, t_end: f64) -> f64 {
    oscillator_error_iterated(c0, zeta, dt, t_end, 1)
}

/// [`oscillator_error`] with `iters` corrector iterations per step.
fn oscillator_error_iterated(c0: f64, zeta: f64, dt: f64, t_end: f64, iters: usize) -> f64 {
    let w = 2.0 * std::f64::consts::PI;
    let accel = |x: f64, v: f64| -w * w * x - 2.0 * zeta * w * v;
    let mut s = [0.0f64; 6];
    s[0] = 1.0;
    // consistent start: higher derivatives of the exact solution
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let exact = |t: f64| (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
    // exact derivatives: x = Re(A e^(lambda t)), lambda = -zeta w + i wd, A = 1 - i zeta w / wd
    let (lr, li) = (-zeta * w, wd);
    let (mut pr, mut pi) = (1.0, -zeta * w / wd);
    let mut fact = 1.0;
    for k in 1..6 {
        let (nr, ni) = (pr * lr - pi * li, pr * li + pi * lr);
        pr = nr;
        pi = ni;
        fact *= k as f64;
        s[k] = pr * dt.powi(k as i32) / fact;
    }
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        predict(&mut s);
        for _ in 0..iters {
            let a = accel(s[0], s[1] / dt);
            correct_second(&mut s, a, dt, c0);
        }
    }
    (s[0] - exact(steps as f64 * dt)).abs()
}

fn order(c0: f64, zeta: f64) -> (f64, f64) {
    let e1 = oscillator_error(c0, zeta, 0.01, 2.0);
    let e2 = oscillator_error(c0, zeta, 0.005, 2.0);
    ((e1 / e2).log2(), e2)
}

/// The decision recorded at `GEAR_C0`: measured orders and errors of both candidates.
#[test]
fn gear_c0_is_settled_by_the_damped_oscillator() {
    for zeta in [0.0, 0.1, 0.5] {
        let (p16, e16) = order(3.0 / 16.0, zeta);
        let (p20, e20) = order(3.0 / 20.0, zeta);
        eprintln!("zeta {zeta}: c0 = 3/16 order {p16:.2} err {e16:.2e}; c0 = 3/20 order {p20:.2} err {e20:.2e}");
        // both keep (at least) fourth order in x; 3/20 is never less accurate
        assert!(p16 > 4.5 && p20 > 4.5, "orders {p16} {p20}");
        assert!(e20 <= e16, "zeta {zeta}: 3/20 error {e20:e} above 3/16 error {e16:e}");
    }
    assert_eq!(GEAR_C0, 3.0 / 20.0, "the measured choice");
}

/// First-order set on w' = -w: error falls with dt at the scheme's order.
#[test]
fn gear_first_order_set_converges() {
    let run = |dt: f64| {
        let mut w = [0.0f64; 6];
        let mut fact = 1.0;
        w[0] = 1.0;
        for k in 1..6 {
            fact *= k as f64;
            w[k] = (-1.0f64).powi(k as i32) * dt.powi(k as i32) / fact;
        }
        let steps = (1.0 / dt).round() as usize;
        for _ in 0..steps {
            predict(&mut w);
            let rate = -w[0];
            correct_first(&mut w, rate, dt);
        }
        (w[0] - (-1.0f64).exp()).abs()
    };
    let (e1, e2) = (run(0.02), run(0.01));
    let p = (e1 / e2).log2();
    eprintln!("first-order set: errors {e1:.3e} {e2:.3e}, order {p:.2}");
    assert!(p > 3.5, "order {p}");
}

/// Whether x'' = -w^2 x - 2 zeta w x' stays bounded (|x| < 2) for 200 periods from x = 1 at
/// rest, with `iters` corrector iterations per step, P(EC)^iters: each further evaluation
/// reads the corrected state and applies the corrector again to it, as `CpuDem::step` does
/// with `dem.corrector_iterations`.
fn bounded_iterated(c0: f64, zeta: f64, wdt: f64, iters: usize) -> bool {
    let w = 1.0;
    let dt = wdt / w;
    let mut s = [0.0f64; 6];
    s[0] = 1.0;
    s[2] = -0.5 * w * w * dt * dt;
    let steps = (200.0 * 2.0 * std::f64::consts::PI / wdt) as usize;
    for _ in 0..steps {
        predict(&mut s);
        for _ in 0..iters {
            let a = -w * w * s[0] - 2.0 * zeta * w * s[1] / dt;
            correct_second(&mut s, a, dt, c0);
        }
        if !(s[0].abs() < 2.0) {
            return false;
        }
    }
    true
}

/// Largest w dt (scanned in steps of 0.01) for which the oscillator stays bounded.
fn stability_limit(c0: f64, zeta: f64) -> f64 {
    stability_limit_iterated(c0, zeta, 1)
}

/// [`stability_limit`] with `iters` corrector iterations per step.
fn stability_limit_iterated(c0: f64, zeta: f64, iters: usize) -> f64 {
    (1..250).map(|k| 0.01 * k as f64).take_while(|&wdt| bounded_iterated(c0, zeta, wdt, iters)).last().unwrap_or(0.0)
}

/// Stability of both candidates on undamped, damped and overdamped oscillators (the
/// tangential spring-dashpot of a contact is overdamped: zeta ~ 1.9 for alpha_t = 1).
#[test]
fn gear_stability_limits() {
    for zeta in [0.0, 0.1, 0.59, 1.0, 1.9] {
        let (a, b) = (stability_limit(3.0 / 16.0, zeta), stability_limit(3.0 / 20.0, zeta));
        eprintln!("zeta {zeta}: bounded up to w dt = {a:.2} (c0 = 3/16), {b:.2} (c0 = 3/20)");
        assert!(b >= a - 0.02, "zeta {zeta}: 3/20 less stable ({b}) than 3/16 ({a})");
        assert!(b > 0.03, "zeta {zeta}: stability limit {b}");
    }
}

/// The first-order set on w' = -lambda w is stable for lambda dt up to 0.07 and unstable
/// from 0.09: the bound behind ROLLING_CAP and the critical_ratio limits in gear.rs.
#[test]
fn gear_first_order_stability_limit() {
    let decays = |ldt: f64| {
        let mut w = [0.0f64; 6];
        w[0] = 1.0;
        for _ in 0..2000 {
            predict(&mut w);
            let rate = -ldt * w[0];
            correct_first(&mut w, rate, 1.0);
        }
        w[0].abs() < 1e-6
    };
    for ldt in [0.01, 0.03, 0.05, 0.07] {
        assert!(decays(ldt), "lambda dt = {ldt} must be stable");
    }
    for ldt in [0.09, 0.15, 0.3] {
        assert!(!decays(ldt), "lambda dt = {ldt} was expected unstable");
    }
}

/// A second corrector iteration (`dem.corrector_iterations = 2`) widens the stability limits
/// of both sets about fivefold: the reason the column configs use it. Measured here:
/// second-order set w dt = 0.51 -> 1.52 (zeta 0), 0.13 -> 0.67 (0.59), 0.08 -> 0.44 (1),
/// 0.04 -> 0.25 (1.9); first-order set lambda dt < 0.09 -> < 0.7.
#[test]
fn gear_iterated_corrector_widens_stability() {
    for zeta in [0.0, 0.59, 1.0, 1.9] {
        let one = stability_limit_iterated(GEAR_C0, zeta, 1);
        let two = stability_limit_iterated(GEAR_C0, zeta, 2);
        eprintln!("zeta {zeta}: bounded up to w dt = {one:.2} (1 correction), {two:.2} (2)");
        assert!(two >= 2.9 * one, "zeta {zeta}: {two} with 2 iterations against {one} with 1");
    }
    let decays = |ldt: f64, iters: usize| {
        let mut w = [0.0f64; 6];
        w[0] = 1.0;
        for _ in 0..2000 {
            predict(&mut w);
            for _ in 0..iters {
                let rate = -ldt * w[0];
                correct_first(&mut w, rate, 1.0);
            }
        }
        w[0].abs() < 1e-6
    };
    for ldt in [0.1, 0.3, 0.5, 0.65] {
        assert!(decays(ldt, 2), "lambda dt = {ldt} must be stable with 2 iterations");
        assert!(!decays(ldt, 1), "lambda dt = {ldt} was expected unstable with 1");
    }
    assert!(!decays(0.8, 2), "lambda dt = 0.8 was expected unstable with 2 iterations");
}

/// The iterated corrector keeps the order of accuracy of the single one (undamped and
/// damped oscillators, dt halved, consistent start).
#[test]
fn gear_iterated_corrector_keeps_the_order() {
    for zeta in [0.0, 0.1, 0.5] {
        let e = |dt: f64, k: usize| oscillator_error_iterated(GEAR_C0, zeta, dt, 2.0, k);
        let (a1, a2) = (e(0.01, 1), e(0.005, 1));
        let (b1, b2) = (e(0.01, 2), e(0.005, 2));
        let (p1, p2) = ((a1 / a2).log2(), (b1 / b2).log2());
        eprintln!("zeta {zeta}: 1 correction order {p1:.2} err {a2:.2e}; 2 iterations order {p2:.2} err {b2:.2e}");
        assert!(p2 > 3.5, "zeta {zeta}: order {p2} with 2 iterations");
    }
}

/// Largest `lambda dt` (scanned up to `max`) for which the first-order set decays on
/// w' = -lambda w, with the implicit factor computed from `estimate * lambda`.
fn first_order_limit(implicit: bool, estimate: f64, max: f64) -> f64 {
    use granflow::dem::gear::{correct_first_damped, implicit_factor, IMPLICIT_WEIGHT_ANGULAR};
    let decays = |ldt: f64| {
        let mut w = [0.0f64; 6];
        w[0] = 1.0;
        let f = if implicit { implicit_factor(IMPLICIT_WEIGHT_ANGULAR, 1.0, estimate * ldt) } else { 1.0 };
        for _ in 0..3000 {
            predict(&mut w);
            let rate = -ldt * w[0];
            correct_first_damped(&mut w, rate, 1.0, f);
            if !(w[0].abs() < 1e3) {
                return false;
            }
        }
        w[0].abs() < 1e-3
    };
    (1..=(max / 0.01) as usize).map(|k| 0.01 * k as f64).take_while(|&l| decays(l)).last().unwrap_or(0.0)
}

/// Largest w dt for which x'' = -w^2 x - 2 zeta w x' stays bounded with one correction
/// per step and the implicit factor of the exact damping rate 2 zeta w.
fn second_order_limit_implicit(zeta: f64) -> f64 {
    use granflow::dem::gear::{correct_second_damped, implicit_factor, IMPLICIT_WEIGHT_VELOCITY};
    let bounded = |wdt: f64| {
        let dt = wdt;
        let mut s = [0.0f64; 6];
        s[0] = 1.0;
        s[2] = -0.5 * dt * dt;
        let f = implicit_factor(IMPLICIT_WEIGHT_VELOCITY, dt, 2.0 * zeta);
        for _ in 0..(200.0 * 2.0 * std::f64::consts::PI / wdt) as usize {
            predict(&mut s);
            let a = -s[0] - 2.0 * zeta * s[1] / dt;
            correct_second_damped(&mut s, a, dt, GEAR_C0, f);
            if !(s[0].abs() < 2.0) {
                return false;
            }
        }
        true
    };
    (1..250).map(|k| 0.01 * k as f64).take_while(|&w| bounded(w)).last().unwrap_or(0.0)
}

/// Implicit damping in the corrector (`gear::implicit_factor`, physics.md 1.6) widens the
/// limits set by dissipation about tenfold: the first-order set on w' = -lambda w from
/// lambda dt < 0.07 to < 1.0; the second-order set at zeta = 0.59 / 1 / 1.9 from
/// w dt = 0.13 / 0.08 / 0.04 to 0.64 / 0.54 / 0.38. It stops short of unconditional
/// stability (Gear's 6-value sets are of Adams type, not stiffly stable), and an estimate
/// of the rate that is off by 2x in either direction gives back most of the gain: so
/// cr 0.05 (lambda dt of 2-4 for a grain in the pile) is out of reach of Gear with one
/// force evaluation (`tests/physics.rs`, `pile_at_cr_0_05_rests_with_verlet_not_with_gear`).
#[test]
fn implicit_damping_widens_the_dissipative_limits() {
    let explicit = first_order_limit(false, 1.0, 3.0);
    let implicit = first_order_limit(true, 1.0, 3.0);
    let (over, under) = (first_order_limit(true, 2.0, 3.0), first_order_limit(true, 0.5, 3.0));
    eprintln!("first-order set: lambda dt < {explicit:.2} explicit, {implicit:.2} implicit (rate estimated 2x: {over:.2}, 0.5x: {under:.2})");
    assert!((0.06..0.09).contains(&explicit), "explicit limit {explicit}");
    assert!((0.9..1.2).contains(&implicit), "implicit limit {implicit}");
    assert!(over < 0.5 && under < 0.5, "a rate estimate off by 2x: {over} {under}");
    for (zeta, lo, hi) in [(0.59, 0.6, 0.7), (1.0, 0.5, 0.6), (1.9, 0.35, 0.42)] {
        let (e, i) = (stability_limit(GEAR_C0, zeta), second_order_limit_implicit(zeta));
        eprintln!("zeta {zeta}: w dt < {e:.2} explicit, {i:.2} implicit");
        assert!((lo..hi).contains(&i) && i > 4.0 * e, "zeta {zeta}: implicit {i}, explicit {e}");
    }
}

/// Velocity Verlet as `CpuDem` runs it (`dem::verlet`): on x'' = -w^2 x - 2 zeta w x' with
/// the damping read at the half-step velocity, and optionally implicit in the second kick.
/// Returns whether |x| stays below 10 for 200 periods (near w dt = 2 the bounded orbit of
/// an undamped spring reaches 1 / sqrt(1 - (w dt / 2)^2)), or decays below 1e-3 when w = 0.
fn verlet_bounded(w: f64, lambda: f64, dt: f64, implicit: bool) -> bool {
    use granflow::dem::verlet::{drift, kick, IMPLICIT_WEIGHT};
    use glam::DVec3;
    let mut x = [DVec3::ZERO; 6];
    let mut r = [DVec3::ZERO; 6];
    x[0].x = if w > 0.0 { 1.0 } else { 0.0 };
    x[1].x = if w > 0.0 { 0.0 } else { dt };
    let f = if implicit { granflow::dem::gear::implicit_factor(IMPLICIT_WEIGHT, dt, lambda) } else { 1.0 };
    let periods = if w > 0.0 { 200.0 * 2.0 * std::f64::consts::PI / (w * dt) } else { 3000.0 };
    for _ in 0..periods as usize {
        drift(&mut x, &mut r);
        let a = -w * w * x[0].x - lambda * x[1].x / dt;
        kick(&mut x, &mut r, DVec3::new(a, 0.0, 0.0), DVec3::ZERO, dt, f, 1.0);
        let v = if w > 0.0 { x[0].x } else { x[1].x / dt };
        if !(v.abs() < 10.0) {
            return false;
        }
    }
    w > 0.0 || (x[1].x / dt).abs() < 1e-3
}

/// Velocity Verlet's limits: an undamped spring to w dt < 2; pure damping u' = -lambda u
/// to lambda dt < 2 explicitly and for every lambda dt with the implicit second kick
/// (trapezoidal rule); a damped spring at zeta = 1.9 (the tangential spring-dashpot) to
/// w dt < 0.49 explicitly and 2.0 implicitly, against Gear's 0.04 / 0.38.
#[test]
fn verlet_stability_limits() {
    let scan = |f: &dyn Fn(f64) -> bool| (1..1000).map(|k| 0.01 * k as f64).take_while(|&s| f(s)).last().unwrap_or(0.0);
    let undamped = scan(&|wdt| verlet_bounded(1.0, 0.0, wdt, false));
    let damping = scan(&|ldt| verlet_bounded(0.0, ldt, 1.0, false));
    let damping_implicit = scan(&|ldt| verlet_bounded(0.0, ldt, 1.0, true));
    let zeta_explicit = scan(&|wdt| verlet_bounded(1.0, 3.8, wdt, false));
    let zeta_implicit = scan(&|wdt| verlet_bounded(1.0, 3.8, wdt, true));
    eprintln!(
        "Verlet: undamped w dt < {undamped:.2}; damping lambda dt < {damping:.2} explicit, {damping_implicit:.2} implicit (scan ends at 9.99); \\
         zeta 1.9: w dt < {zeta_explicit:.2} explicit, {zeta_implicit:.2} implicit"
    );
    assert!((1.95..2.0).contains(&undamped), "undamped {undamped}");
    assert!((1.9..2.01).contains(&damping), "explicit damping {damping}");
    assert!(damping_implicit > 9.9, "implicit damping {damping_implicit}");
    assert!(zeta_implicit > 3.0 * zeta_explicit, "zeta 1.9: {zeta_implicit} against {zeta_explicit}");
}

/// Velocity Verlet's order: second on the undamped oscillator; on a damped one first
/// order explicitly (the damping force reads the half-step velocity, as in LIGGGHTS), second
/// with the implicit second kick (it then reads the velocity at the end of the step).
#[test]
fn verlet_order_of_accuracy() {
    use granflow::dem::verlet::{drift, kick, IMPLICIT_WEIGHT};
    use glam::DVec3;
    let err = |dt: f64, implicit: bool, zeta: f64| {
        let w = 2.0 * std::f64::consts::PI;
        let mut x = [DVec3::ZERO; 6];
        let mut r = [DVec3::ZERO; 6];
        x[0].x = 1.0;
        x[2].x = -0.5 * w * w * dt * dt;
        let f = if implicit { granflow::dem::gear::implicit_factor(IMPLICIT_WEIGHT, dt, 2.0 * zeta * w) } else { 1.0 };
        let steps = (1.25 / dt).round() as usize; // a quarter period past a whole one: the phase error shows
        for _ in 0..steps {
            drift(&mut x, &mut r);
            let a = -w * w * x[0].x - 2.0 * zeta * w * x[1].x / dt;
            kick(&mut x, &mut r, DVec3::new(a, 0.0, 0.0), DVec3::ZERO, dt, f, 1.0);
        }
        let wd = w * (1.0f64 - zeta * zeta).sqrt();
        let t = steps as f64 * dt;
        (x[0].x - (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin())).abs()
    };
    let order = |implicit: bool, zeta: f64| (err(0.002, implicit, zeta) / err(0.001, implicit, zeta)).log2();
    let (undamped, explicit, implicit) = (order(false, 0.0), order(false, 0.1), order(true, 0.1));
    eprintln!("Verlet order: undamped {undamped:.2}; zeta 0.1: {explicit:.2} explicit, {implicit:.2} implicit");
    assert!((1.9..2.2).contains(&undamped), "undamped order {undamped}");
    assert!((0.9..1.2).contains(&explicit), "explicit damped order {explicit}");
    assert!((1.9..2.2).contains(&implicit), "implicit damped order {implicit}");
}

/// Gear values of one grain with the magnitudes a step meets (position, then ever smaller
/// scaled derivatives), some of them exactly +0, -0 or subnormal.
fn random_values(rng: &mut rand_chacha::ChaCha8Rng) -> [DVec3; 6] {
    std::array::from_fn(|k| {
        DVec3::from_array(std::array::from_fn(|_| match rng.random_range(0..12) {
            0 => 0.0,
            1 => -0.0,
            2 => f64::from_bits(rng.random_range(1..1u64 << 52)) * if rng.random() { 1.0 } else { -1.0 },
            _ => rng.random_range(-1.0..1.0) * 10f64.powi(-(4 * k as i32) + rng.random_range(-3..3)),
        }))
    })
}

/// The bits of a grain's values.
fn bits(x: &[DVec3; 6]) -> Vec<u64> {
    x.iter().flat_map(|v| v.to_array()).map(f64::to_bits).collect()
}

#[test]
fn gear_lanes_equal_the_generic_functions() {
    // the lanes of `gear_lanes` (the predictor and corrector of the CPU passes) against
    // `gear::predict`, `correct_second_damped` and `correct_first_damped`, bit for bit, in
    // the portable lanes and in the passes (AVX2 where this processor has it)
    use granflow::dem::cpu::{gear_correct, gear_lanes, gear_predict};
    use granflow::dem::gear;
    use granflow::dem::state::{GrainForces, Grains};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let n = 1000;
    let p = common::params([0.0, 0.0, -9.81], 1e-3, |c| c.implicit_damping = true);
    let mut g = Grains::default();
    for _ in 0..n {
        g.push(DVec3::ZERO, rng.random_range(0.9e-3..1.1e-3), common::RHO, DVec3::ZERO, DVec3::ZERO);
    }
    g.set_dt(p.dt);
    for i in 0..n {
        g.x[i] = random_values(&mut rng);
        g.w[i] = random_values(&mut rng);
    }
    let mut f = GrainForces::new(n);
    for i in 0..n {
        f.force[i] = DVec3::from_array(std::array::from_fn(|_| rng.random_range(-1e-3..1e-3)));
        f.torque[i] = DVec3::from_array(std::array::from_fn(|_| rng.random_range(-1e-7..1e-7)));
        f.damping[i] = [rng.random_range(0.0..1e4), rng.random_range(0.0..1e5)];
    }
    let generic_correct = |g: &mut Grains| {
        for i in 0..n {
            let a = granflow::dem::cpu::acceleration(&p, g.radius[i], g.mass[i], f.force[i], g.x[i][1]);
            let (fv, fw) = granflow::dem::cpu::damping_factors(&p, [gear::IMPLICIT_WEIGHT_VELOCITY, gear::IMPLICIT_WEIGHT_ANGULAR], f.damping[i]);
            gear::correct_second_damped(&mut g.x[i], a, p.dt, p.gear_c0, fv);
            gear::correct_first_damped(&mut g.w[i], f.torque[i] / g.inertia[i], p.dt, fw);
        }
    };
    let all_bits = |g: &Grains| g.x.iter().chain(&g.w).flat_map(bits).collect::<Vec<u64>>();
    // one grain's values in the portable lanes
    for i in 0..n {
        let (mut a, mut b) = (g.x[i], g.x[i]);
        predict(&mut a);
        gear_lanes::predict::<wide::f64x4>(&mut b);
        assert_eq!(bits(&a), bits(&b), "predictor, grain {i}");
        let d = DVec3::from_array(std::array::from_fn(|_| rng.random_range(-1e-9..1e-9)));
        let (mut a, mut b) = (g.w[i], g.w[i]);
        for (k, c) in gear::GEAR1_C.iter().enumerate() {
            a[k] += d * *c;
        }
        gear_lanes::update::<wide::f64x4>(&mut b, d, &gear::GEAR1_C);
        assert_eq!(bits(&a), bits(&b), "update, grain {i}");
    }
    // the passes
    let mut reference = g.clone();
    for x in reference.x.iter_mut().chain(reference.w.iter_mut()) {
        predict(x);
    }
    let mut lanes = g.clone();
    gear_predict::gear_predict(&mut lanes);
    assert_eq!(all_bits(&reference), all_bits(&lanes), "gear_predict");
    generic_correct(&mut reference);
    gear_correct::gear_correct(&p, &mut lanes, &f);
    assert_eq!(all_bits(&reference), all_bits(&lanes), "gear_correct");
    generic_correct(&mut reference);
    for x in reference.x.iter_mut().chain(reference.w.iter_mut()) {
        predict(x);
    }
    gear_correct::gear_correct_predict(&p, &mut lanes, &f);
    assert_eq!(all_bits(&reference), all_bits(&lanes), "gear_correct_predict");
}
