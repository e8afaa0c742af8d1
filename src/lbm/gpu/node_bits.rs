//! The node bits of the GPU passes: a node's type, its type after the step and its
//! free-surface marks in 16 bits, two nodes to a 32-bit word (`node_bits` in
//! `shaders/lbm/common.wgsl`, binding 3; node n in the low half of word n / 2 when n is
//! even, the high half when odd). The CPU path keeps the same things in three arrays of
//! `u32` (flags, new flags, marks; `src/lbm/state.rs`): these functions convert between
//! the two.
//!
//! Bits of a node's half: 0-1 its type in this step ([`TYPE_MASK`]), 2-3 its type after the
//! step (`surface_convert` writes it, `surface_finalize` makes it the type; where no pass
//! visits a node the two are the same), 4-8 its marks (`MARK_FILL` ... `FRAGMENT_CORE` of
//! `state.rs`, set by `surface_mark` and `stream_collide`, cleared by `surface_finalize`),
//! 9 whether the node holds excess mass to hand its neighbours ([`EXCESS_BIT`]; the CPU
//! path reads `Surface::massex` itself). The obstacle index of a solid node stays on the
//! host: no pass reads it, and solid nodes never change.

use super::super::state::{FRAGMENT_CORE, MARK_MASK, NEAR_EMPTY, NEAR_FILL, SOLID, TYPE_MASK};

/// First bit of a node's type after the step.
pub const NEW_TYPE_SHIFT: u32 = 2;
/// First bit of a node's marks.
pub const MARK_SHIFT: u32 = 4;
/// The marks' bits, after [`MARK_SHIFT`] (`MARK_MASK | NEAR_FILL | NEAR_EMPTY | FRAGMENT_CORE`).
pub const MARK_BITS: u32 = 0x1f;
const _: () = assert!(MARK_MASK | NEAR_FILL | NEAR_EMPTY | FRAGMENT_CORE == MARK_BITS);

/// The bit of a node's half that says it holds excess mass (`cell.z` on the GPU, the
/// `massex` of `state.rs`): `surface_finalize` sets it with the excess, and
/// `stream_collide` reads a neighbour's excess only where it is set.
pub const EXCESS_BIT: u32 = 1 << 9;

/// Bytes per node on the GPU.
pub const BYTES_PER_NODE: u64 = 2;

/// The words for `flags` (a node's type twice, no marks) and the excess mass of each node
/// (`massex`, f32 as the GPU keeps it: [`EXCESS_BIT`] where it is not zero).
pub fn pack(flags: &[u32], massex: impl Iterator<Item = f64>) -> Vec<u32> {
    let mut words = vec![0u32; flags.len().div_ceil(2)];
    for ((n, f), ex) in flags.iter().enumerate().zip(massex) {
        let t = f & TYPE_MASK;
        let excess = if ex as f32 != 0.0 { EXCESS_BIT } else { 0 };
        words[n / 2] |= (t | t << NEW_TYPE_SHIFT | excess) << half_shift(n);
    }
    words
}

fn half_shift(n: usize) -> u32 {
    16 * (n as u32 & 1)
}

fn half(words: &[u32], n: usize) -> u32 {
    (words[n / 2] >> half_shift(n)) & 0xffff
}

/// The flag words of the step from the GPU's words, with the obstacle index of each solid
/// node taken from `like` (the lattice's flags when the solver was made).
pub fn flags(words: &[u32], like: &[u32]) -> Vec<u32> {
    (0..like.len()).map(|n| with_obstacle(half(words, n) & TYPE_MASK, like[n])).collect()
}

/// The flag words after the step (the new types), obstacle indices as [`flags`].
pub fn new_flags(words: &[u32], like: &[u32]) -> Vec<u32> {
    (0..like.len()).map(|n| with_obstacle((half(words, n) >> NEW_TYPE_SHIFT) & TYPE_MASK, like[n])).collect()
}

/// The mark words (in the CPU path's bits).
pub fn marks(words: &[u32], nodes: usize) -> Vec<u32> {
    (0..nodes).map(|n| (half(words, n) >> MARK_SHIFT) & MARK_BITS).collect()
}

fn with_obstacle(t: u32, like: u32) -> u32 {
    if t == SOLID && like & TYPE_MASK == SOLID {
        like
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lbm::state::{FRAGMENT_CORE, GAS, INTERFACE, LIQUID, NEAR_EMPTY};

    #[test]
    fn packed_types_come_back_with_their_obstacles_and_each_half_keeps_to_its_node() {
        let like = [GAS, INTERFACE, LIQUID, SOLID | 3 << 8, LIQUID];
        let mut words = pack(&like, [0.0, 0.0, 1e-3, 0.0, 0.0].into_iter());
        assert_eq!(words.len(), 3);
        // node 2 (low half of word 1) holds excess mass, which no decoding shows
        assert_eq!(words[1] & 0xffff, LIQUID | LIQUID << NEW_TYPE_SHIFT | EXCESS_BIT);
        assert_eq!(flags(&words, &like), like.to_vec());
        assert_eq!(new_flags(&words, &like), like.to_vec());
        assert_eq!(marks(&words, like.len()), vec![0; 5]);
        // node 1 (high half of word 0) becomes liquid and is marked; node 4 (low half of
        // word 2) is marked as a fragment core
        words[0] ^= ((INTERFACE ^ LIQUID) << NEW_TYPE_SHIFT) << 16;
        words[0] |= (NEAR_EMPTY << MARK_SHIFT) << 16;
        words[2] |= FRAGMENT_CORE << MARK_SHIFT;
        assert_eq!(flags(&words, &like), like.to_vec());
        assert_eq!(new_flags(&words, &like), vec![GAS, LIQUID, LIQUID, SOLID | 3 << 8, LIQUID]);
        assert_eq!(marks(&words, like.len()), vec![0, NEAR_EMPTY, 0, 0, FRAGMENT_CORE]);
    }
}
