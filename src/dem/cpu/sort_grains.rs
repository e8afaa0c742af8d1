//! Grains re-sorted by cell for locality (the CPU path only; LAMMPS's `atom_modify sort`):
//! every `dem.sort_interval` steps, at the next rebuild of the pair list, the grains are
//! renumbered in the order of the cells of the pair list's grid (x fastest, then y, then z),
//! so that grains that touch lie near each other in memory and the grains of neighbouring
//! cells are read as a few streams that the processor's prefetchers follow. A particle file
//! in arbitrary order, or a flow that has mixed its grains, otherwise makes every pair a
//! cache miss: on the 97,336-grain channel of `configs/large/` read from a shuffled particle
//! file, the step took 2.4-2.8x as long as in the generator's row order (docs/validation.md,
//! "Grains sorted by cell", where the Morton order, tried, was 20% slower than this one).
//!
//! The renumbering moves every per-grain array of the solver (the grains' values, the last
//! forces, both contact tables' rows) and tells the pair list the previous slot of each grain,
//! so that its next build carries the springs over ([`super::neighbours::PairList::renumber`]:
//! a pair whose two grains swap order takes the negated spring, the same spring seen from
//! the other grain). [`GrainOrder::id`] keeps each slot's grain as the input numbered it:
//! snapshots, frames and checkpoints speak of grains by that number. The GPU path keeps the
//! input order (its bins are rebuilt every step).

use crate::dem::grid::Grid;
use crate::dem::state::{ContactTable, GrainForces, Grains};

/// The grain in each slot of the solver's arrays, as the input numbered it, and when the
/// grains were last sorted.
#[derive(Debug, Clone, Default)]
pub struct GrainOrder {
    /// `id[slot]`: the input's index of the grain in that slot (empty: the input's order).
    pub id: Vec<u32>,
    /// Step of the last sort (`None`: never sorted).
    pub sorted_at: Option<u64>,
    /// Number of sorts so far.
    pub sorts: u64,
}

impl GrainOrder {
    /// Whether a sort is due at step `step` with `interval` steps between sorts (0: never):
    /// at the first chance, then `interval` steps after the last.
    pub fn due(&self, step: u64, interval: u64) -> bool {
        interval > 0 && self.sorted_at.is_none_or(|s| step >= s + interval)
    }

    /// Whether the slots hold the grains in the input's order.
    pub fn is_identity(&self) -> bool {
        self.id.is_empty() || self.id.iter().enumerate().all(|(k, &i)| k == i as usize)
    }

    /// The input's index of the grain in `slot`.
    #[inline]
    pub fn id_of(&self, slot: usize) -> usize {
        if self.id.is_empty() {
            slot
        } else {
            self.id[slot] as usize
        }
    }
}

/// Sort key of integer cell coordinates: the linear cell index, x fastest, then y, then z
/// (in 64 bits, so that no grid overflows it).
pub fn cell_key(grid: &Grid, c: [i32; 3]) -> u64 {
    c[0] as u64 + grid.dims[0] as u64 * (c[1] as u64 + grid.dims[1] as u64 * c[2] as u64)
}

/// The slots in their new order: `prev[new_slot]` is the slot the grain held before, sorted
/// by the linear index of its cell on `grid` ([`cell_key`]), ties in the previous order
/// (deterministic).
pub fn cell_order(grid: &Grid, g: &Grains, keys: &mut Vec<(u64, u32)>, prev: &mut Vec<u32>) {
    keys.clear();
    keys.extend(g.x.iter().enumerate().map(|(k, x)| (cell_key(grid, grid.coords(x[0])), k as u32)));
    keys.sort_unstable();
    prev.clear();
    prev.extend(keys.iter().map(|&(_, k)| k));
}

/// Rows of `width` values, moved so that row `new` holds what row `prev[new]` held, in
/// place by following the permutation's cycles (the allocation stays, as the team of
/// threads holds pointers into it, and no copy of the array is made: a sort of 1e6 grains
/// needs a bit per grain beside the arrays, not a second table of contacts). `seen` is
/// scratch of one flag per row.
pub fn permute_rows<T: Copy>(v: &mut [T], width: usize, prev: &[u32], seen: &mut Vec<bool>) {
    if width == 0 || v.is_empty() {
        return;
    }
    debug_assert_eq!(v.len(), width * prev.len());
    seen.clear();
    seen.resize(prev.len(), false);
    let mut held: Vec<T> = Vec::with_capacity(width);
    for start in 0..prev.len() {
        if seen[start] || prev[start] as usize == start {
            continue;
        }
        // the cycle start <- prev[start] <- prev[prev[start]] ... <- start
        held.clear();
        held.extend_from_slice(&v[start * width..(start + 1) * width]);
        let mut j = start;
        loop {
            seen[j] = true;
            let src = prev[j] as usize;
            if src == start {
                v[j * width..(j + 1) * width].copy_from_slice(&held);
                break;
            }
            v.copy_within(src * width..(src + 1) * width, j * width);
            j = src;
        }
    }
}

/// [`permute_rows`] of one value per grain.
pub fn permute<T: Copy>(v: &mut [T], prev: &[u32], seen: &mut Vec<bool>) {
    permute_rows(v, 1, prev, seen);
}

/// Scratch of [`sort_grains`]: 21 bytes per grain while sorting, of which the slot map and
/// the flags (5 bytes) are kept between sorts and the keys are released.
#[derive(Debug, Default)]
pub struct SortScratch {
    keys: Vec<(u64, u32)>,
    /// The previous slot of each slot after the last sort.
    pub prev: Vec<u32>,
    seen: Vec<bool>,
}

/// `sort_grains`: renumber the grains in the order of their cells on `grid`, moving
/// the grains' values, their last forces and the rows of both contact tables, and
/// recording each grain's input index in `order`. Returns the previous slot of each slot
/// (`scratch.prev`) for the pair list's next build.
pub fn sort_grains<'a>(grid: &Grid, g: &mut Grains, f: &mut GrainForces, tables: &mut [ContactTable; 2], order: &mut GrainOrder, step: u64, scratch: &'a mut SortScratch) -> &'a [u32] {
    let n = g.len();
    cell_order(grid, g, &mut scratch.keys, &mut scratch.prev);
    let (prev, seen) = (&scratch.prev, &mut scratch.seen);
    if order.id.len() != n {
        order.id = (0..n as u32).collect();
    }
    permute(&mut order.id, prev, seen);
    permute(&mut g.radius, prev, seen);
    permute(&mut g.mass, prev, seen);
    permute(&mut g.inertia, prev, seen);
    permute(&mut g.x, prev, seen);
    permute(&mut g.w, prev, seen);
    if f.force.len() == n {
        permute(&mut f.force, prev, seen);
        permute(&mut f.torque, prev, seen);
        permute(&mut f.damping, prev, seen);
        permute(&mut f.contacts, prev, seen);
        permute(&mut f.overflow, prev, seen);
        let width = f.obstacle_force.len() / n.max(1);
        permute_rows(&mut f.obstacle_force, width, prev, seen);
    }
    for t in tables.iter_mut() {
        let mc = t.max_contacts;
        if t.slots.len() == n * mc {
            permute_rows(&mut t.slots, mc, prev, seen);
        }
    }
    scratch.keys = Vec::new();
    order.sorted_at = Some(step);
    order.sorts += 1;
    &scratch.prev
}

/// Values kept per slot, put back in the input's order: `out[order.id[k]] = v[k]`.
pub fn in_input_order<T: Copy + Default>(v: &[T], width: usize, order: &GrainOrder) -> Vec<T> {
    if order.is_identity() || width == 0 {
        return v.to_vec();
    }
    let mut out = vec![T::default(); v.len()];
    for (k, &id) in order.id.iter().enumerate() {
        let id = id as usize;
        out[id * width..(id + 1) * width].copy_from_slice(&v[k * width..(k + 1) * width]);
    }
    out
}

/// Values given in the input's order, put in the slots of `order`: `out[k] = v[order.id[k]]`.
pub fn in_slot_order<T: Copy>(v: &[T], width: usize, order: &GrainOrder) -> Vec<T> {
    if order.is_identity() || width == 0 {
        return v.to_vec();
    }
    order.id.iter().flat_map(|&id| v[id as usize * width..(id as usize + 1) * width].iter().copied()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_move_in_place_and_back() {
        let prev = [2u32, 0, 3, 1];
        let mut v: Vec<u32> = (0..8).collect();
        let ptr = v.as_ptr();
        permute_rows(&mut v, 2, &prev, &mut Vec::new());
        assert_eq!(v, [4, 5, 0, 1, 6, 7, 2, 3]);
        assert_eq!(ptr, v.as_ptr());
        // a longer cycle, a fixed point and a swap
        let prev3 = [3u32, 1, 4, 0, 2, 6, 5];
        let mut w: Vec<u32> = (0..7).collect();
        permute(&mut w, &prev3, &mut Vec::new());
        assert_eq!(w, prev3);
        let order = GrainOrder { id: prev.to_vec(), sorted_at: Some(0), sorts: 1 };
        assert_eq!(in_input_order(&v, 2, &order), (0..8).collect::<Vec<u32>>());
        assert_eq!(in_slot_order(&in_input_order(&v, 2, &order), 2, &order), v);
    }
}
