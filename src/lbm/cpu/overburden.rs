//! CPU twin of `shaders/lbm/overburden.wgsl`: the overburden pressure that the frictional,
//! Voellmy and mu(I) laws read with `rheology.pressure = "overburden"` (physics.md 2.3).

use crate::lbm::tiles::NodeSlice;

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
/// original text's form. One column at a time from the top (the GPU pass: one column per
/// work item), the columns in chunks on the spinning helpers
/// ([`crate::parallel::for_each_chunk`]); the fill is that of the previous step (what
/// `stream_collide` reads).
pub fn overburden(p: &LbmParams, topo: &Topology, flags: &[u32], surface: &[Surface], pressure: &mut [f64]) {
    let layer = topo.dims[0] * topo.dims[1];
    let nz = topo.dims[2];
    let g = (-p.gravity[2]).max(0.0);
    let out = NodeSlice::new(pressure);
    crate::parallel::for_each_chunk(layer, 64, &|cols| {
        for col in cols {
            // fill above the node, carried down the column (node = x + nx (y + ny z))
            let mut above = 0.0;
            for z in (0..nz).rev() {
                let n = col + z * layer;
                // SAFETY: node n belongs to column `col` only, and each column to one chunk
                let pr = unsafe { out.at(n) };
                if flags[n] & TYPE_MASK == SOLID {
                    above = 0.0;
                    *pr = 0.0;
                } else {
                    let fill = surface[n].fill.clamp(0.0, 1.0);
                    *pr = g * (above + 0.5 * fill);
                    above += fill;
                }
            }
        }
    });
}
