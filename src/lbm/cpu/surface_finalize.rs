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
/// Visits the active nodes `nodes` only. The receivers are counted where the types changed
/// in this step (`types_changed`) and read from `counts` where they did not
/// ([`ReceiverCounts`]; the GPU counts them every step).
#[allow(clippy::too_many_arguments)]
pub fn surface_finalize(topo: &Topology, flags: &[u32], flags_next: &[u32], mark: &[AtomicU32], nodes: &[u32], cell: &mut [CellState], surface: &mut [Surface], counts: &mut ReceiverCounts, types_changed: bool) {
    let recount = types_changed || !counts.valid;
    if counts.counts.len() != flags.len() {
        counts.counts = vec![0; flags.len()];
    }
    let (cells, surfaces, kept) = (NodeSlice::new(cell), NodeSlice::new(surface), NodeSlice::new(&mut counts.counts));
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
        // SAFETY: as above
        let kept = unsafe { kept.at(n) };
        if recount && (new == LIQUID || excess != 0.0) {
            *kept = receivers(topo, flags_next, n) as u8;
        }
        if excess != 0.0 {
            // without a change of type only a liquid cell hands mass on, and its count was
            // kept in the last step that changed a type (or the first)
            debug_assert!(recount || (old == LIQUID && usize::from(*kept) == receivers(topo, flags_next, n)));
            let k = *kept;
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
    counts.valid = true;
}

/// The receiver count of each node ([`receivers`]: its liquid and interface neighbours
/// after the step), kept from step to step. It changes only where a type changes, which on
/// the column happens in about 2% of the steps: a step that changes a type (and the first)
/// counts at every node it visits that is liquid after it or hands mass on; a step that
/// changes none reads the counts. In such a step only a liquid cell that stays liquid hands
/// mass on (every other case that does is a conversion), and it was liquid, and so counted,
/// after the last step that changed a type.
#[derive(Debug, Clone, Default)]
pub struct ReceiverCounts {
    counts: Vec<u8>,
    valid: bool,
}

impl ReceiverCounts {
    /// Counts to be made in the next `surface_finalize` (after a change of the types that
    /// `surface_convert` did not report, e.g. a state set from outside).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// The kept count of each node, once a `surface_finalize` has run (valid for the
    /// liquid nodes).
    pub fn counts(&self) -> Option<&[u8]> {
        self.valid.then_some(&self.counts[..])
    }
}
