//! CPU twin of `shaders/dem/verlet_drift.wgsl`: velocity Verlet's first half kick and drift.

use crate::dem::state::Grains;
use crate::dem::verlet;
use rayon::prelude::*;

/// `verlet_drift`: `u += dt/2 a`, `w += dt/2 w'`, `x += dt u` for every grain.
pub fn verlet_drift(grains: &mut Grains) {
    let body = |(x, w): (&mut [glam::DVec3; 6], &mut [glam::DVec3; 6])| verlet::drift(x, w);
    if grains.len() >= super::PARALLEL_MIN {
        grains.x.par_iter_mut().zip(grains.w.par_iter_mut()).for_each(body);
    } else {
        grains.x.iter_mut().zip(grains.w.iter_mut()).for_each(body);
    }
}
