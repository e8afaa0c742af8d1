//! CPU twin of `shaders/dem/gear_correct.wgsl`: Gear corrector for every grain.

use crate::dem::gear;
use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};
use rayon::prelude::*;

/// `gear_correct`: `a = F/m + g - 3 pi eta d u / m`, `w' = M / J`, then the second-order
/// corrector on positions and the first-order corrector on angular velocities; with
/// `dem.implicit_damping` each `Delta` is scaled by `gear::implicit_factor` of the grain's
/// damping rates.
pub fn gear_correct(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let dt = p.dt;
    let (radius, mass, inertia) = (&grains.radius, &grains.mass, &grains.inertia);
    let body = |(i, (x, w)): (usize, (&mut [glam::DVec3; 6], &mut [glam::DVec3; 6]))| {
        let vel = x[1] / dt;
        let drag = vel * (p.drag * 2.0 * radius[i]);
        let a = (f.force[i] - drag) / mass[i] + p.gravity;
        let (fv, fw) = if p.implicit_damping {
            let [lv, lw] = f.damping[i];
            (gear::implicit_factor(gear::IMPLICIT_WEIGHT_VELOCITY, dt, lv), gear::implicit_factor(gear::IMPLICIT_WEIGHT_ANGULAR, dt, lw))
        } else {
            (1.0, 1.0)
        };
        gear::correct_second_damped(x, a, dt, p.gear_c0, fv);
        gear::correct_first_damped(w, f.torque[i] / inertia[i], dt, fw);
    };
    if grains.x.len() >= super::PARALLEL_MIN {
        grains.x.par_iter_mut().zip(grains.w.par_iter_mut()).enumerate().for_each(body);
    } else {
        grains.x.iter_mut().zip(grains.w.iter_mut()).enumerate().for_each(body);
    }
}
