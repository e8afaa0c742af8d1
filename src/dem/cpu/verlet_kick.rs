//! CPU twin of `shaders/dem/verlet_kick.wgsl`: velocity Verlet's second half kick.

use crate::dem::gear::implicit_factor;
use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};
use crate::dem::verlet::{self, IMPLICIT_WEIGHT};
use rayon::prelude::*;

/// `verlet_kick`: `a = F/m + g - 3 pi eta d u / m`, `w' = M / J`, then `u += dt/2 a`,
/// `w += dt/2 w'`, each scaled by `1 / (1 + dt/2 Lambda)` with `dem.implicit_damping`.
pub fn verlet_kick(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let dt = p.dt;
    let (radius, mass, inertia) = (&grains.radius, &grains.mass, &grains.inertia);
    let body = |(i, (x, w)): (usize, (&mut [glam::DVec3; 6], &mut [glam::DVec3; 6]))| {
        let vel = x[1] / dt;
        let drag = vel * (p.drag * 2.0 * radius[i]);
        let a = (f.force[i] - drag) / mass[i] + p.gravity;
        let (fv, fw) = if p.implicit_damping {
            let [lv, lw] = f.damping[i];
            (implicit_factor(IMPLICIT_WEIGHT, dt, lv), implicit_factor(IMPLICIT_WEIGHT, dt, lw))
        } else {
            (1.0, 1.0)
        };
        verlet::kick(x, w, a, f.torque[i] / inertia[i], dt, fv, fw);
    };
    if grains.x.len() >= super::PARALLEL_MIN {
        grains.x.par_iter_mut().zip(grains.w.par_iter_mut()).enumerate().for_each(body);
    } else {
        grains.x.iter_mut().zip(grains.w.iter_mut()).enumerate().for_each(body);
    }
}
