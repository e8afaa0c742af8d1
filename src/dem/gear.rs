//! Gear's 6-value predictor-corrector (physics.md 1.6).
//!
//! Values are the scaled Taylor derivatives `x_k = dt^k / k! d^k x / dt^k`, k = 0..5.
//! Predict: Pascal-triangle Taylor step. Correct: `x_k += c_k Delta` with
//! `Delta = dt^2/2 a - x2_p` (second order, positions) or `Delta = dt w' - w1_p` (first
//! order, angular velocity).

/// c_0 of the second-order corrector. Published sources give 3/16 or 3/20 and disagree on
/// which belongs to velocity-dependent forces; the reference code uses 3/16. Decided by
/// `tests/gear.rs` (`gear_c0_is_settled_by_the_damped_oscillator`, `gear_stability_limits`):
/// on x'' = -w^2 x - 2 zeta w x' both are fourth order or better in x, 3/20 has the smaller
/// error everywhere (150x smaller undamped, about 1.1-1.7x smaller at zeta = 0.1-0.5) and
/// the same stability limits (w dt = 0.51, 0.13, 0.08, 0.04 at zeta = 0, 0.59, 1, 1.9).
/// So 3/20.
///
/// Those limits also bound `critical_ratio`: with dt = cr t_coll, the normal mode has
/// w dt = 3.9 cr (zeta = 0.59 for e = 0.1: cr < 0.033) and the tangential spring-dashpot of a
/// grain pair with k_t = k_n and alpha_t = 1 is overdamped (zeta = 1.87) at 1.87 times the
/// normal frequency: cr < 0.0055. Above that the tangential force chatters.
///
/// The first-order set is stable on w' = -lambda w only for lambda dt < 0.075
/// (`gear_first_order_stability_limit`). Each tangential dashpot damps a grain's rotation at
/// lambda = 2 alpha_t sqrt(k_t m~) r^2 / J, i.e. lambda dt = 13.8 cr per wall contact
/// (k_t = k_n, alpha_t = 1), plus ROLLING_CAP from the rolling moment: a grain resting on
/// one contact needs cr < 0.004, a grain in a pile with n contacts cr < 0.004 / n. This is
/// why the reference study needed critical_ratio = 0.001 (see README, speed and accuracy).
///
/// Iterating the corrector, P(EC)^k (`dem.corrector_iterations`), widens these limits:
/// each further iteration evaluates the forces from the corrected state and applies the
/// same corrector to that state again (since c_2 = 1 for the second-order set and c_1 = 1
/// for the first-order set, `Delta` computed from the current values is exactly the
/// change from the previous iterate's Delta to the new one, so no predicted copy is kept).
/// With k = 2 the second-order set is stable to w dt = 1.52 / 0.67 / 0.44 / 0.24 at
/// zeta = 0 / 0.59 / 1 / 1.9 and the first-order set to lambda dt < 0.7
/// (`gear_iterated_corrector_widens_stability`), with the order kept
/// (`gear_iterated_corrector_keeps_the_order`).
pub const GEAR_C0: f64 = 3.0 / 20.0;

/// Corrector coefficients c_1..c_5 of the second-order 6-value set.
pub const GEAR2_C: [f64; 5] = [251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0];

/// Corrector coefficients c_0..c_5 of the first-order 6-value set.
pub const GEAR1_C: [f64; 6] = [95.0 / 288.0, 1.0, 25.0 / 24.0, 35.0 / 72.0, 5.0 / 48.0, 1.0 / 120.0];

/// Weight with which the second-order corrector's `Delta` changes the velocity per dt:
/// `dt u += c_1 Delta`, so `u` changes by `c_1 / dt Delta` and `dt^2/2 a` by `c_1/2 dt Lambda Delta`.
pub const IMPLICIT_WEIGHT_VELOCITY: f64 = 251.0 / 720.0;

/// Weight with which the first-order corrector's `Delta` changes the angular velocity: `c_0`.
pub const IMPLICIT_WEIGHT_ANGULAR: f64 = 95.0 / 288.0;

/// Implicit damping in the corrector (physics.md 1.6, stiff dissipation): `Delta` is scaled
/// by `1 / (1 + c dt Lambda)`, where `Lambda` [1/s] is the grain's summed damping rate
/// (`GrainForces::damping`) and c the weight with which `Delta` changes the damped value
/// ([`IMPLICIT_WEIGHT_VELOCITY`], [`IMPLICIT_WEIGHT_ANGULAR`]). The force is then evaluated,
/// in its part linear in the grain's own velocity, at the corrected rather than the
/// predicted velocity: exact for one linear dashpot. Measured limits
/// (`tests/gear.rs`, `implicit_damping_widens_the_dissipative_limits`): the first-order set
/// on w' = -lambda w goes from lambda dt < 0.07 to < 1.0; the second-order set at
/// zeta = 1.9 from w dt = 0.04 to 0.38.
pub fn implicit_factor(weight: f64, dt: f64, rate: f64) -> f64 {
    1.0 / (1.0 + weight * dt * rate)
}

/// Pascal-triangle predictor on 6 scaled derivatives (any element type with + and scalar *).
#[inline(always)]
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
    correct_second_damped(x, accel, dt, c0, 1.0);
}

/// [`correct_second`] with `Delta` scaled by `factor` ([`implicit_factor`]).
#[inline(always)]
pub fn correct_second_damped<T>(x: &mut [T; 6], accel: T, dt: f64, c0: f64, factor: f64)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let delta = second_delta(x[2], accel, dt, factor);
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
    correct_first_damped(w, rate, dt, 1.0);
}

/// [`correct_first`] with `Delta` scaled by `factor` ([`implicit_factor`]).
#[inline(always)]
pub fn correct_first_damped<T>(w: &mut [T; 6], rate: T, dt: f64, factor: f64)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let delta = first_delta(w[1], rate, dt, factor);
    for k in 0..6 {
        w[k] = w[k] + delta * GEAR1_C[k];
    }
}

/// The second-order corrector's `Delta = (dt^2/2 a - x2_p) factor` from the predicted
/// `x2` [m] and the acceleration `accel` [m/s^2] (`factor`: [`implicit_factor`], or 1).
#[inline(always)]
pub fn second_delta<T>(x2: T, accel: T, dt: f64, factor: f64) -> T
where
    T: Copy + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    (accel * (0.5 * dt * dt) - x2) * factor
}

/// The first-order corrector's `Delta = (dt w' - w1_p) factor` from the predicted `w1`
/// [rad/s] and the angular acceleration `rate` [rad/s^2].
#[inline(always)]
pub fn first_delta<T>(w1: T, rate: T, dt: f64, factor: f64) -> T
where
    T: Copy + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    (rate * dt - w1) * factor
}

/// The second-order set's coefficients c_0..c_5 with `c0` (`DemParams::gear_c0`) first.
pub fn second_coefficients(c0: f64) -> [f64; 6] {
    [c0, GEAR2_C[0], GEAR2_C[1], GEAR2_C[2], GEAR2_C[3], GEAR2_C[4]]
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
