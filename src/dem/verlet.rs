//! Velocity Verlet (physics.md 1.6), the integrator of LIGGGHTS and LAMMPS, as a second
//! point of the speed-accuracy trade beside Gear.
//!
//! It keeps Gear's storage: `x[0]` position, `x[1] = dt u`, `x[2] = dt^2/2 a` (the last
//! acceleration), `w[0]` angular velocity, `w[1] = dt w'`. One step:
//! `drift` (`u += dt/2 a`, `w += dt/2 w'`, `x += dt u`), forces at the new positions and
//! half-step velocities, `kick` (`u += dt/2 a_new`, `w += dt/2 w'_new`).
//!
//! With `dem.implicit_damping` the second half kick takes the part of the force linear in
//! the grain's own velocity at the end of the step: the kick is scaled by
//! `1 / (1 + dt/2 Lambda)` ([`IMPLICIT_WEIGHT`]), and the scaled acceleration is the one the
//! next drift uses. On w' = -lambda w this is the trapezoidal rule, stable for every
//! lambda dt (explicitly: lambda dt < 2; `tests/gear.rs`, `verlet_stability_limits`).

use glam::DVec3;

/// Weight of the implicit damping in the second half kick: `dt/2`.
pub const IMPLICIT_WEIGHT: f64 = 0.5;

/// First half kick and drift of one grain: `x1 += x2`, `x0 += x1`, `w0 += w1 / 2`.
pub fn drift(x: &mut [DVec3; 6], w: &mut [DVec3; 6]) {
    x[1] += x[2];
    x[0] += x[1];
    w[0] += 0.5 * w[1];
}

/// Second half kick of one grain with acceleration `accel` [m/s^2] and angular
/// acceleration `alpha` [rad/s^2], scaled by the implicit factors `fv`, `fw`
/// (`gear::implicit_factor` with [`IMPLICIT_WEIGHT`], or 1).
pub fn kick(x: &mut [DVec3; 6], w: &mut [DVec3; 6], accel: DVec3, alpha: DVec3, dt: f64, fv: f64, fw: f64) {
    x[2] = accel * (0.5 * dt * dt * fv);
    x[1] += x[2];
    w[1] = alpha * (dt * fw);
    w[0] += 0.5 * w[1];
}
