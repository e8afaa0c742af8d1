//! CPU twin of `verlet_kick` and `verlet_kick_drift` in `shaders/dem/verlet.wgsl`:
//! velocity Verlet's second half kick, alone or followed by the next step's drift.

use glam::DVec3;

use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};
use crate::dem::verlet::{self, IMPLICIT_WEIGHT};

/// `verlet_kick`: `a = F/m + g - 3 pi eta d u / m`, `w' = M / J`, then `u += dt/2 a`,
/// `w += dt/2 w'`, each scaled by `1 / (1 + dt/2 Lambda)` with `dem.implicit_damping`.
pub fn verlet_kick(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let Grains { radius, mass, inertia, x, w, .. } = grains;
    super::for_each_grain(x, w, |i, x, w| verlet_kick_grain(p, radius[i], mass[i], inertia[i], f, i, x, w));
}

/// `verlet_kick` of grain i (radius [m], mass [kg], moment of inertia [kg m^2]).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn verlet_kick_grain(p: &DemParams, radius: f64, mass: f64, inertia: f64, f: &GrainForces, i: usize, x: &mut [DVec3; 6], w: &mut [DVec3; 6]) {
    let a = super::acceleration(p, radius, mass, f.force[i], x[1]);
    let (fv, fw) = super::damping_factors(p, [IMPLICIT_WEIGHT; 2], f.damping[i]);
    verlet::kick(x, w, a, f.torque[i] / inertia, p.dt, fv, fw);
}

/// `verlet_kick_drift`: [`verlet_kick`] of one step, then `verlet_drift` of the next, grain
/// by grain (what the GPU runs between two force evaluations of one submission).
pub fn verlet_kick_drift(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let Grains { radius, mass, inertia, x, w, .. } = grains;
    super::for_each_grain(x, w, |i, x, w| {
        verlet_kick_grain(p, radius[i], mass[i], inertia[i], f, i, x, w);
        verlet::drift(x, w);
    });
}
