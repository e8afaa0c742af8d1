//! Gear's 6-value predictor-corrector (physics.md 1.6).
//!
//! Values are the scaled Taylor derivatives `x_k = dt^k / k! d^k x / dt^k`, k = 0..5.
//! Predict: Pascal-triangle Taylor step. Correct: `x_k += c_k Delta` with
//! `Delta = dt^2/2 a - x2_p` (second order, positions) or `Delta = dt w' - w1_p` (first
//! order, angular velocity).

/// c_0 of the second-order corrector. Published sources give 3/16 (position-only forces)
/// or 3/20 (velocity-dependent forces). Decided by `tests/gear.rs`
/// (`gear_c0_is_settled_by_the_damped_oscillator`): on the damped oscillator 3/16 keeps the
/// scheme's order while 3/20 drops to first order in the velocity-dependent error, and on
/// the undamped oscillator both are stable with 3/16 the more accurate.
pub const GEAR_C0: f64 = 3.0 / 16.0;

/// Corrector coefficients c_1..c_5 of the second-order 6-value set.
pub const GEAR2_C: [f64; 5] = [251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0];

/// Corrector coefficients c_0..c_5 of the first-order 6-value set.
pub const GEAR1_C: [f64; 6] = [95.0 / 288.0, 1.0, 25.0 / 24.0, 35.0 / 72.0, 5.0 / 48.0, 1.0 / 120.0];

/// Pascal-triangle predictor on 6 scaled derivatives (any element type with + and scalar *).
pub fn predict<T>(x: &mut [T; 6])
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    x[0] = x[0] + x[1] + x[2] + x[3] + x[4] + x[5];
    x[1] = x[1] + x[2] * 2.0 + x[3] * 3.0 + x[4] * 4.0 + x[5] * 5.0;
    x[2] = x[2] + x[3] * 3.0 + x[4] * 6.0 + x[5] * 10.0;
    x[3] = x[3] + x[4] * 4.0 + x[5] * 10.0;
    x[4] = x[4] + x[5] * 5.0;
}

/// Second-order corrector: `Delta = dt^2/2 a - x2_p`, `x_k += c_k Delta`.
pub fn correct_second<T>(x: &mut [T; 6], accel: T, dt: f64, c0: f64)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let delta = accel * (0.5 * dt * dt) - x[2];
    x[0] = x[0] + delta * c0;
    for k in 1..6 {
        x[k] = x[k] + delta * GEAR2_C[k - 1];
    }
}

/// First-order corrector: `Delta = dt w' - w1_p`, `w_k += c_k Delta`.
pub fn correct_first<T>(w: &mut [T; 6], rate: T, dt: f64)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let delta = rate * dt - w[1];
    for k in 0..6 {
        w[k] = w[k] + delta * GEAR1_C[k];
    }
}

/// Rescale the scaled derivatives when the step changes from `dt_old` to `dt_new`:
/// `x_k *= (dt_new / dt_old)^k`.
pub fn rescale<T>(x: &mut [T; 6], dt_old: f64, dt_new: f64)
where
    T: Copy + std::ops::Mul<f64, Output = T>,
{
    let r = dt_new / dt_old;
    let mut f = 1.0;
    for v in x.iter_mut().skip(1) {
        f *= r;
        *v = *v * f;
    }
}
