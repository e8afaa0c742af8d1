//! CPU twin of `surface_mark` in `shaders/lbm/surface.wgsl`: which interface cells fill or
//! empty after the mass exchange (physics.md 2.4), told to their neighbours.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use crate::lbm::tiles::for_each_node;

use crate::lbm::params::LbmParams;
use crate::lbm::state::{CellState, Source, Topology, FRAGMENT_CORE, GAS, INTERFACE, LIQUID, MARK_EMPTY, MARK_FILL, NEAR_EMPTY, NEAR_FILL, TYPE_MASK};

/// Fill below which an interface cell without a liquid neighbour empties.
pub const STRAY_FILL: f64 = 0.1;

/// Mark each interface cell in its mark word: `MARK_FILL` when m > (1 + k) rho, or when it
/// has no gas neighbour left (an enclosed pocket, at any fill: the gas of a granular
/// material escapes through its pores; the deficit rho - m is handed on as mass, not
/// density, and walks through the liquid to the surface), in both cases only with a liquid
/// or interface neighbour to take the excess;
/// `MARK_EMPTY` when m < -k rho; when it holds less than [`STRAY_FILL`] and has no liquid
/// neighbour (a stray, nearly empty surface cell: nothing but its reconstructed populations
/// acts on it, at p = 0 its tau is tau_min, and its velocity grows without bound); when
/// all its liquid neighbours are fragment cores ([`FRAGMENT_CORE`], set by
/// `stream_collide`: the fragment empties, its core turns interface next to the emptied
/// cells and then, alone, empties too); or when it has no liquid or interface neighbour at
/// all: a
/// lone droplet cell cannot exchange mass, and left alone it would only gain speed under
/// gravity. Its mass stays in the gas cell (counted, and taken up again when the material
/// returns there: `surface_convert`). A marked cell sets `NEAR_FILL` or
/// `NEAR_EMPTY` in the mark words of its 18 neighbours (atomic OR: the GPU does the same),
/// so that the conversion pass reads only its own word.
/// Returns whether it marked a cell (when none, no type changes in this step).
pub fn surface_mark(p: &LbmParams, topo: &Topology, flags: &[u32], cell: &[CellState], nodes: &[u32], mark: &[AtomicU32]) -> bool {
    let marked = AtomicBool::new(false);
    for_each_node(nodes, |n| {
        if flags[n] & TYPE_MASK != INTERFACE {
            return;
        }
        let here = topo.around(n);
        let mut has_gas = false;
        let mut has_fluid = false;
        let mut has_liquid = false;
        let mut has_body_liquid = false;
        here.each_downstream(topo, |_, s| {
            if let Source::Node(s) = s {
                match flags[s] & TYPE_MASK {
                    GAS => has_gas = true,
                    INTERFACE => has_fluid |= s != n,
                    LIQUID => {
                        has_fluid = true;
                        has_liquid = true;
                        has_body_liquid |= mark[s].load(Ordering::Relaxed) & FRAGMENT_CORE == 0;
                    }
                    _ => {}
                }
            }
        });
        let c = &cell[n];
        let k = p.mass_margin;
        let full = c.mass > (1.0 + k) * c.rho;
        let enclosed = !has_gas;
        // a full cell of a fragment (no liquid neighbour): as interface it cannot pass mass
        // to the gas around it, so it would hang in place gaining speed; as liquid its gas
        // neighbours become interface and it moves
        let full_fragment = !has_liquid && c.mass >= (1.0 - k) * c.rho;
        let m = if has_fluid && (full || enclosed || full_fragment) {
            MARK_FILL
        } else if !has_fluid || c.mass < -k * c.rho || (!has_liquid && c.mass < STRAY_FILL * c.rho) || (has_liquid && !has_body_liquid) {
            MARK_EMPTY
        } else {
            return;
        };
        mark[n].fetch_or(m, Ordering::Relaxed);
        marked.store(true, Ordering::Relaxed);
        let near = if m == MARK_FILL { NEAR_FILL } else { NEAR_EMPTY };
        here.each_downstream(topo, |_, s| {
            if let Source::Node(s) = s {
                mark[s].fetch_or(near, Ordering::Relaxed);
            }
        });
    });
    marked.into_inner()
}
