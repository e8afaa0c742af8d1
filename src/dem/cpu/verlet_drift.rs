//! CPU twin of `verlet_drift` in `shaders/dem/verlet.wgsl`: velocity Verlet's first half
//! kick and drift.

use crate::dem::state::Grains;
use crate::dem::verlet;

/// `verlet_drift`: `u += dt/2 a`, `w += dt/2 w'`, `x += dt u` for every grain.
pub fn verlet_drift(grains: &mut Grains) {
    super::for_each_grain(&mut grains.x, &mut grains.w, |_, x, w| verlet::drift(x, w));
}
