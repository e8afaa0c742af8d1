//! CPU twin of `gear_correct` and `gear_correct_predict` in `shaders/dem/gear.wgsl`: Gear
//! corrector for every grain, alone or followed by the next step's prediction.

use glam::DVec3;

use crate::dem::gear;
use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};

/// `gear_correct`: `a = F/m + g - 3 pi eta d u / m`, `w' = M / J`, then the second-order
/// corrector on positions and the first-order corrector on angular velocities; with
/// `dem.implicit_damping` each `Delta` is scaled by `gear::implicit_factor` of the grain's
/// damping rates.
pub fn gear_correct(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let Grains { radius, mass, inertia, x, w, .. } = grains;
    super::for_each_grain(x, w, |i, x, w| gear_correct_grain(p, radius[i], mass[i], inertia[i], f, i, x, w));
}

/// `gear_correct` of grain i (radius [m], mass [kg], moment of inertia [kg m^2]).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn gear_correct_grain(p: &DemParams, radius: f64, mass: f64, inertia: f64, f: &GrainForces, i: usize, x: &mut [DVec3; 6], w: &mut [DVec3; 6]) {
    let a = super::acceleration(p, radius, mass, f.force[i], x[1]);
    let (fv, fw) = super::damping_factors(p, [gear::IMPLICIT_WEIGHT_VELOCITY, gear::IMPLICIT_WEIGHT_ANGULAR], f.damping[i]);
    gear::correct_second_damped(x, a, p.dt, p.gear_c0, fv);
    gear::correct_first_damped(w, f.torque[i] / inertia, p.dt, fw);
}

/// `gear_correct_predict`: [`gear_correct`] of one step, then `gear_predict` of the next,
/// grain by grain (what the GPU runs between two steps of one submission).
pub fn gear_correct_predict(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let Grains { radius, mass, inertia, x, w, .. } = grains;
    super::for_each_grain(x, w, |i, x, w| {
        gear_correct_grain(p, radius[i], mass[i], inertia[i], f, i, x, w);
        gear::predict(x);
        gear::predict(w);
    });
}
