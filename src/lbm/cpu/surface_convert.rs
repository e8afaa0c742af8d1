//! CPU twin of `surface_convert` in `shaders/lbm/surface.wgsl`: the new cell types after
//! the marks, and the populations of gas cells that become interface (physics.md 2.4).

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use crate::lbm::tiles::{for_each_node, NodeSlice, NODE_CHUNK};
use crate::lbm::lattice::{feq_dev, C, Q};
use crate::lbm::state::{CellState, Source, Topology, GAS, INTERFACE, LIQUID, MARK_EMPTY, MARK_FILL, MARK_MASK, NEAR_EMPTY, NEAR_FILL, TYPE_MASK};

/// A cell marked to empty empties unless a neighbour fills (the filling wins: its gas
/// neighbours become interface, and an emptying one would leave liquid next to gas).
#[inline]
pub fn empties(word: u32) -> bool {
    word & MARK_MASK == MARK_EMPTY && word & NEAR_FILL == 0
}

/// The type of node `n` after the conversions:
/// - interface marked to fill -> liquid; marked to empty (and not cancelled) -> gas;
/// - liquid next to a cell that empties -> interface (its mass stays rho);
/// - gas next to a cell that fills -> interface (mass 0, populations from its neighbours).
pub fn converted_type(topo: &Topology, flag: u32, n: usize, mark: &[AtomicU32]) -> u32 {
    let w = mark[n].load(Ordering::Relaxed);
    match flag & TYPE_MASK {
        INTERFACE if w & MARK_MASK == MARK_FILL => LIQUID,
        INTERFACE if empties(w) => GAS,
        LIQUID if w & NEAR_EMPTY != 0 => {
            let here = topo.around(n);
            let next_to_empty = (1..Q).any(|i| matches!(here.step(topo, C[i]), Source::Node(s) if empties(mark[s].load(Ordering::Relaxed))));
            if next_to_empty {
                INTERFACE
            } else {
                LIQUID
            }
        }
        GAS if w & NEAR_FILL != 0 => INTERFACE,
        _ => flag,
    }
}

/// Write the new types into `flags_next`; a gas cell that becomes interface gets the
/// equilibrium of the mean density and velocity of its liquid and interface neighbours
/// (as post-collision populations), their mean tau, and the mass the gas cell holds
/// (0, or what a lone droplet left there).
/// Visits the active nodes `nodes` only; elsewhere `flags_next` keeps the types of
/// `flags` (nothing converts far from the material). Returns whether any node's word
/// changed (when none did, the step keeps its active tiles as they are).
pub fn surface_convert(topo: &Topology, flags: &[u32], mark: &[AtomicU32], nodes: &[u32], flags_next: &mut [u32], f: &mut [[f64; Q]], cell: &mut [CellState]) -> bool {
    let changed = AtomicBool::new(false);
    {
        let next = NodeSlice::new(flags_next);
        for_each_node(nodes, |n| {
            let t = converted_type(topo, flags[n], n, mark);
            if t != flags[n] {
                changed.store(true, Ordering::Relaxed);
            }
            // SAFETY: each node of the list is visited once (NodeSlice)
            unsafe { *next.at(n) = t };
        });
    }
    if !changed.into_inner() {
        return false;
    }
    let flags_next = &*flags_next;
    let born = |n: usize| flags[n] & TYPE_MASK == GAS && flags_next[n] == INTERFACE;
    let fresh = |n: usize| {
            let (mut rho, mut u, mut tau, mut k) = (0.0, [0.0; 3], 0.0, 0.0);
            let here = topo.around(n);
            for i in 1..Q {
                if let Source::Node(s) = here.step(topo, C[i]) {
                    let t = flags[s] & TYPE_MASK;
                    if t == LIQUID || t == INTERFACE {
                        let c = &cell[s];
                        rho += c.rho;
                        tau += c.tau;
                        for a in 0..3 {
                            u[a] += c.u[a];
                        }
                        k += 1.0;
                    }
                }
            }
            (n, CellState { mass: cell[n].mass, tau: tau / k, rho: rho / k, u: u.map(|v| v / k) })
    };
    // the new interface cells and their state, found in chunks on the spinning helpers
    // (each from the neighbours' state before any is written)
    let new = std::sync::Mutex::new(Vec::new());
    crate::parallel::for_each_chunk(nodes.len(), NODE_CHUNK, &|r| {
        let found: Vec<(usize, CellState)> = nodes[r].iter().map(|&n| n as usize).filter(|&n| born(n)).map(fresh).collect();
        if !found.is_empty() {
            new.lock().expect("no panic while held").extend(found);
        }
    });
    let new = new.into_inner().expect("no panic while held");
    for (n, c) in new {
        for i in 0..Q {
            f[n][i] = feq_dev(i, c.rho, c.u);
        }
        cell[n] = c;
    }
    true
}
