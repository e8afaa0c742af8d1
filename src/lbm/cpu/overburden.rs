//! CPU twin of `shaders/lbm/overburden.wgsl`: the overburden pressure that the frictional,
//! Voellmy and mu(I) laws read with `rheology.pressure = "overburden"` (physics.md 2.3).

use rayon::prelude::*;

use crate::lbm::params::LbmParams;
use crate::lbm::state::{Surface, Topology, SOLID, TYPE_MASK};

/// Whether a scene runs the `overburden` pass: a pressure-dependent law with
/// `rheology.pressure = "overburden"`.
pub fn runs(p: &LbmParams) -> bool {
    let r = &p.rheology;
    r.overburden && matches!(r.model, crate::config::RheologyModel::Frictional | crate::config::RheologyModel::Voellmy | crate::config::RheologyModel::MuI)
}

/// For every node, `p = rho_0 |g_z| d` (lattice units, rho_0 = 1): `d` is the fill of the
/// cells above the node in its column (liquid 1, interface m / rho, gas 0) plus half its
/// own fill, so a liquid node under `k` full cells has `d = k + 1/2`. A solid node restarts
/// the sum (material on an obstacle carries only what lies above it). With gravity tilted
/// from -z, `g_z` is the component normal to the floor: `p = rho g h cos(theta)`, the
/// original text's form. Layer by layer from the top, the columns of a layer in parallel
/// (the GPU pass: one column per work item, top to bottom); the fill is that of the
/// previous step (what `stream_collide` reads).
pub fn overburden(p: &LbmParams, topo: &Topology, flags: &[u32], surface: &[Surface], pressure: &mut [f64]) {
    let layer = topo.dims[0] * topo.dims[1];
    let g = (-p.gravity[2]).max(0.0);
    // fill above each column, carried down layer by layer (a layer is contiguous: node =
    // x + nx (y + ny z)), so each layer is written in parallel without a scratch copy
    let mut above = vec![0.0; layer];
    for (z, out) in pressure.chunks_mut(layer).enumerate().rev() {
        let base = z * layer;
        out.par_iter_mut().zip(above.par_iter_mut()).enumerate().with_min_len(256).for_each(|(col, (pr, a))| {
            let n = base + col;
            if flags[n] & TYPE_MASK == SOLID {
                *a = 0.0;
                *pr = 0.0;
            } else {
                let fill = surface[n].fill.clamp(0.0, 1.0);
                *pr = g * (*a + 0.5 * fill);
                *a += fill;
            }
        });
    }
}
