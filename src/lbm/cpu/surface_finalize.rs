//! CPU twin of `surface_finalize` in `shaders/lbm/surface.wgsl`: masses of converted
//! cells, the excess mass handed to the neighbours, and the new fill (physics.md 2.4).

use std::sync::atomic::{AtomicU32, Ordering};

use crate::lbm::tiles::{for_each_node, NodeSlice};

use crate::lbm::state::{receivers, CellState, Surface, Topology, GAS, INTERFACE, LIQUID, TYPE_MASK};

/// For each node: a cell that is liquid after the step (newly or still) keeps rho and hands
/// on m - rho (for a liquid cell that is the excess it took up from its neighbours: excess
/// mass walks through the liquid until interface cells keep it, as in FluidX3D); one that became
/// gas hands on all of m; a cell that just became interface clamps m to [0, rho] and hands
/// on the rest. An interface cell that stays interface keeps its mass as it is, also a
/// little above rho or below 0: it converts when it passes the margin of `surface_mark`
/// (Koerner et al. 2005). Clamping it every step instead would hand the inflow of a full
/// surface cell back to its neighbours each step, so that a front whose inflow per step is
/// below the margin `k rho` never advances and the handed-back mass piles up as density
/// (pressure) in the liquid behind it.
/// The excess is split evenly over the receivers (kept in the cell when there are none,
/// so that the total is conserved exactly). Fill = 1 liquid, m / rho interface, 0 gas.
/// The mark words are cleared for the next step.
/// Visits the active nodes `nodes` only.
pub fn surface_finalize(topo: &Topology, flags: &[u32], flags_next: &[u32], mark: &[AtomicU32], nodes: &[u32], cell: &mut [CellState], surface: &mut [Surface]) {
    let (cells, surfaces) = (NodeSlice::new(cell), NodeSlice::new(surface));
    for_each_node(nodes, |n| {
        // SAFETY: each node of the list is visited once (NodeSlice)
        let (c, s) = unsafe { (cells.at(n), surfaces.at(n)) };
        if mark[n].load(Ordering::Relaxed) != 0 {
            mark[n].store(0, Ordering::Relaxed);
        }
        let old = flags[n] & TYPE_MASK;
        let new = flags_next[n] & TYPE_MASK;
        let mut excess = 0.0;
        // a liquid cell held only the excess it took up (CellState::mass): its mass is rho
        // plus that, and a cell that stays liquid hands that on as it is
        let taken = if old == LIQUID { c.mass } else { 0.0 };
        if old == LIQUID {
            c.mass = c.rho + taken;
        }
        match (old, new) {
            (LIQUID, LIQUID) => {
                excess = taken;
                c.mass = c.rho;
            }
            (INTERFACE, LIQUID) => {
                excess = c.mass - c.rho;
                c.mass = c.rho;
            }
            (INTERFACE, GAS) => {
                excess = c.mass;
                c.mass = 0.0;
            }
            (INTERFACE, INTERFACE) => {}
            (_, INTERFACE) => {
                if c.mass > c.rho {
                    excess = c.mass - c.rho;
                    c.mass = c.rho;
                } else if c.mass < 0.0 {
                    excess = c.mass;
                    c.mass = 0.0;
                }
            }
            _ => {}
        }
        s.massex = 0.0;
        if excess != 0.0 {
            let k = receivers(topo, flags_next, n);
            if k > 0 {
                s.massex = excess / k as f64;
            } else {
                c.mass += excess;
            }
        }
        s.fill = match new {
            LIQUID => 1.0,
            INTERFACE => c.mass / c.rho,
            GAS => 0.0,
            _ => 0.0,
        };
    });
}
