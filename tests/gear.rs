//! Gear predictor-corrector: order of accuracy and the choice of c_0 (physics.md 1.6).

use granflow::dem::gear::{correct_first, correct_second, predict, GEAR_C0};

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
