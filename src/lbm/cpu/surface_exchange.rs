//! CPU twin of `surface_exchange` in `shaders/lbm/surface.wgsl`: the mass an interface cell
//! exchanges with its liquid and interface neighbours in this step (physics.md 2.4),
//!
//! dm = sum_i s_i (f_i(x - c_i) - f_opp(i)(x)),
//!
//! with the post-collision populations of the last step, s_i = 1 towards a liquid cell and
//! the mean fill (eps_x + eps_neighbour) / 2 towards an interface cell (at a slip face, the
//! mirrored cell's population times the slip coefficient). It is a pass of its own, before
//! `stream_collide`, because it reads the populations that a node sends out as well as
//! those it receives: with one copy of the populations (`shaders/lbm/populations_one.wgsl`)
//! `stream_collide` overwrites the first while its neighbours read them, and this pass only
//! reads.

use crate::lbm::lattice::{opp, Q};
use crate::lbm::params::LbmParams;
use crate::lbm::state::{CellState, Source, Surface, Topology, INTERFACE, LIQUID, TYPE_MASK};
use crate::lbm::tiles::{for_each_node, NodeSlice};

/// Weight of the mass exchange of an interface cell with a neighbour of type `st`
/// (physics.md 2.4): 1 for liquid, the mean fill (eps_self + eps_neighbour) / 2 for
/// interface.
#[inline]
pub fn exchange_share(st: u32, fill_self: f64, fill_neighbour: f64) -> f64 {
    if st == LIQUID {
        1.0
    } else {
        0.5 * (fill_self + fill_neighbour)
    }
}

/// The mass node `n` (an interface cell) exchanges in this step, summed over the 18
/// moving directions in order (the order of `stream_collide`'s streaming).
pub fn exchanged_mass(p: &LbmParams, topo: &Topology, f: &[[f64; Q]], flags: &[u32], surface: &[Surface], n: usize) -> f64 {
    let here = topo.around(n);
    let own = &f[n];
    let fill_self = surface[n].fill;
    let mut dm = 0.0;
    here.each_upstream(topo, |i, source| {
        let o = opp(i);
        match source {
            Source::Node(s) => {
                let st = flags[s] & TYPE_MASK;
                if st == LIQUID || st == INTERFACE {
                    dm += exchange_share(st, fill_self, surface[s].fill) * (f[s][i] - own[o]);
                }
            }
            Source::Face { out, slip } => {
                if slip && p.slip_coefficient > 0.0 {
                    // the mirrored population of the cell beside (stream_collide's slip pull)
                    if let Some((s, k)) = here.slip_source(topo, i, out) {
                        let st = flags[s] & TYPE_MASK;
                        if st == LIQUID || st == INTERFACE {
                            dm += exchange_share(st, fill_self, surface[s].fill) * p.slip_coefficient * (f[s][k] - own[o]);
                        }
                    }
                }
            }
        }
    });
    dm
}

/// Add the exchanged mass ([`exchanged_mass`]) to the mass of every interface cell of
/// `nodes`; the populations `f` are only read.
pub fn surface_exchange(p: &LbmParams, topo: &Topology, f: &[[f64; Q]], flags: &[u32], surface: &[Surface], nodes: &[u32], cell: &mut [CellState]) {
    let out = NodeSlice::new(cell);
    for_each_node(nodes, |n| {
        if flags[n] & TYPE_MASK != INTERFACE {
            return;
        }
        let dm = exchanged_mass(p, topo, f, flags, surface, n);
        // SAFETY: each node of the list is visited once (NodeSlice)
        let c = unsafe { out.at(n) };
        c.mass += dm;
    });
}
