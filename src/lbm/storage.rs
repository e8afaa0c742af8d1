//! How the GPU stores a copy of the 19 populations (`lbm.population_storage`): the layout
//! of the buffers of the general pass, and the host's encoding and decoding of them. The
//! WGSL side is `shaders/lbm/populations_f32.wgsl` and `shaders/lbm/populations_f16.wgsl`
//! (`f_load`, `f_store_rest`, `f_store_pair`, `fields_store`).
//!
//! - `f32`: direction-major, `f[i * N + node]`, directions 0..10 in the first buffer of a
//!   copy and 10..19 in the second (no binding holds all 19).
//! - `f32`, one copy (the general pass on the GPU where it can, [`encode_one_copy`]): the
//!   same buffers once, in the AA pattern's local or streamed layout.
//! - `f16`: the deviation f_i - w_i times [`F16_SCALE`] as IEEE binary16 (FluidX3D's FP16S),
//!   two directions per 32-bit word: word 0 holds direction 0 (low half), word k = 1..9 the
//!   pair of opposite directions (2k - 1, 2k) (low, high half), which one node writes
//!   together. Words 0..5 go in the first buffer, 5..10 in the second (`w * N + node`).
//!   The scale keeps deviations of 1e-9 ... 2 in binary16's normal range; a deviation
//!   beyond +-65504 / F16_SCALE is clamped there (the Mach limit stops such a run).

use crate::config::PopulationStorage;

use super::lattice::{opp, C, Q};
use super::state::{Source, Topology};

/// Scale of the deviations before rounding to binary16 (2^15, as FluidX3D's FP16S).
pub const F16_SCALE: f64 = 32768.0;

/// 32-bit words per node and copy with `f16` storage (direction 0 alone, then 9 pairs).
pub const F16_WORDS: usize = 10;

/// Words of a copy in the first of its two buffers with `f16` storage.
pub const F16_LOW_WORDS: usize = 5;

/// Directions of a copy in the first of its two buffers with `f32` storage (`F_LO` in
/// `shaders/lbm/populations_f32.wgsl`).
pub const F32_LOW_DIRECTIONS: usize = 10;

/// Largest binary16 value.
const F16_MAX: f64 = 65504.0;

/// The word that holds direction `i` with `f16` storage, and whether it is the high half.
pub fn f16_word_of(i: usize) -> (usize, bool) {
    (i.div_ceil(2), i > 0 && i.is_multiple_of(2))
}

/// Bits of one scaled, clamped binary16 deviation (round to nearest even).
fn f16_bits(dev: f64) -> u16 {
    half::f16::from_f64((dev * F16_SCALE).clamp(-F16_MAX, F16_MAX)).to_bits()
}

/// The deviation a binary16 half holds.
fn f16_value(bits: u16) -> f64 {
    half::f16::from_bits(bits).to_f64() / F16_SCALE
}

/// A deviation as `f16` storage keeps it (what the GPU reads back after the host wrote it).
pub fn f16_rounded(dev: f64) -> f64 {
    f16_value(f16_bits(dev))
}

/// Bytes of one population copy per node.
pub fn copy_bytes_per_node(s: PopulationStorage) -> u64 {
    match s {
        PopulationStorage::F32 => Q as u64 * 4,
        PopulationStorage::F16 => F16_WORDS as u64 * 4,
    }
}

/// Bytes per node of the larger of a copy's two buffers (the binding limit's measure).
pub fn low_buffer_bytes_per_node(s: PopulationStorage) -> u64 {
    match s {
        PopulationStorage::F32 => F32_LOW_DIRECTIONS as u64 * 4,
        PopulationStorage::F16 => F16_LOW_WORDS as u64 * 4,
    }
}

/// One copy of the populations as the GPU holds it: the 32-bit words of its first and its
/// second buffer.
pub fn encode(s: PopulationStorage, f: &[[f64; Q]]) -> (Vec<u32>, Vec<u32>) {
    let n = f.len();
    match s {
        PopulationStorage::F32 => {
            let mut v = vec![0u32; Q * n];
            for (node, fi) in f.iter().enumerate() {
                for (i, &dev) in fi.iter().enumerate() {
                    v[i * n + node] = (dev as f32).to_bits();
                }
            }
            let hi = v.split_off(F32_LOW_DIRECTIONS * n);
            (v, hi)
        }
        PopulationStorage::F16 => {
            let mut v = vec![0u32; F16_WORDS * n];
            for (node, fi) in f.iter().enumerate() {
                for (i, &dev) in fi.iter().enumerate() {
                    let (w, high) = f16_word_of(i);
                    v[w * n + node] |= u32::from(f16_bits(dev)) << if high { 16 } else { 0 };
                }
            }
            let hi = v.split_off(F16_LOW_WORDS * n);
            (v, hi)
        }
    }
}

/// The populations of `n` nodes from the words of a copy's two buffers ([`encode`]'s
/// inverse, exact for what `encode` wrote).
pub fn decode(s: PopulationStorage, lo: &[u32], hi: &[u32], n: usize) -> Vec<[f64; Q]> {
    let word = |w: usize, node: usize, low_words: usize| if w < low_words { lo[w * n + node] } else { hi[(w - low_words) * n + node] };
    match s {
        PopulationStorage::F32 => (0..n).map(|node| std::array::from_fn(|i| f32::from_bits(word(i, node, F32_LOW_DIRECTIONS)) as f64)).collect(),
        PopulationStorage::F16 => (0..n)
            .map(|node| {
                std::array::from_fn(|i| {
                    let (w, high) = f16_word_of(i);
                    let bits = word(w, node, F16_LOW_WORDS);
                    f16_value(if high { (bits >> 16) as u16 } else { bits as u16 })
                })
            })
            .collect(),
    }
}

/// The node `m + c_k` (across periodic faces), or None where the step leaves the lattice:
/// where node m's post-collision population k lies in the streamed layout of one copy.
fn one_copy_dest(topo: &Topology, m: usize, k: usize) -> Option<usize> {
    match topo.around(m).step(topo, C[k]) {
        Source::Node(d) => Some(d),
        Source::Face { .. } => None,
    }
}

/// One f32 copy of the populations in the AA pattern's local layout
/// (`shaders/lbm/populations_one.wgsl`): node m's post-collision population k in slot
/// (opp(k), m), slot (k, x) at `k * N + x` of the first (k < 10) or second buffer.
pub fn encode_one_copy(f: &[[f64; Q]]) -> (Vec<u32>, Vec<u32>) {
    let local: Vec<[f64; Q]> = f.iter().map(|fi| std::array::from_fn(|k| fi[opp(k)])).collect();
    encode(PopulationStorage::F32, &local)
}

/// The post-collision populations of every node from one f32 copy in the AA pattern,
/// in the local layout or (`streamed`) the streamed one: node m's population k in slot
/// (k, m + c_k), or in slot (opp(k), m) where m + c_k is outside the lattice.
pub fn decode_one_copy(lo: &[u32], hi: &[u32], topo: &Topology, streamed: bool) -> Vec<[f64; Q]> {
    let slots = decode(PopulationStorage::F32, lo, hi, topo.len());
    (0..topo.len())
        .map(|m| {
            std::array::from_fn(|k| match (streamed, one_copy_dest(topo, m, k)) {
                (true, Some(d)) => slots[d][k],
                _ => slots[m][opp(k)],
            })
        })
        .collect()
}

/// Where the eight output fields of node `k` lie in the population copy they borrow
/// (`fields_store`): f32 storage puts them at `8 k ..` of the first buffer; f16 storage,
/// whose first buffer holds 5 words per node, puts the first four at `4 k ..` of the first
/// buffer and the other four at `4 k ..` of the second. Returns the 8 values.
pub fn fields_of(s: PopulationStorage, lo: &[u32], hi: &[u32], k: usize) -> [f32; 8] {
    match s {
        PopulationStorage::F32 => std::array::from_fn(|j| f32::from_bits(lo[8 * k + j])),
        PopulationStorage::F16 => std::array::from_fn(|j| f32::from_bits(if j < 4 { lo[4 * k + j] } else { hi[4 * k + j - 4] })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f16_words_hold_each_direction_once_and_decode_what_they_encode() {
        let mut seen = [[false; 2]; F16_WORDS];
        for i in 0..Q {
            let (w, high) = f16_word_of(i);
            assert!(!seen[w][usize::from(high)], "direction {i} shares a half");
            seen[w][usize::from(high)] = true;
        }
        // opposite directions share a word
        for i in 1..Q {
            assert_eq!(f16_word_of(i).0, f16_word_of(super::super::lattice::opp(i)).0);
        }
        let f: Vec<[f64; Q]> = (0..7).map(|n| std::array::from_fn(|i| (i as f64 - 9.0) * 1e-3 * (n as f64 + 0.5) + 1e-7)).collect();
        for s in [PopulationStorage::F32, PopulationStorage::F16] {
            let (lo, hi) = encode(s, &f);
            let back = decode(s, &lo, &hi, f.len());
            for (a, b) in f.iter().zip(&back) {
                for i in 0..Q {
                    let tol = if s == PopulationStorage::F16 { a[i].abs() * 2f64.powi(-11) + 1e-12 } else { a[i].abs() * 1e-7 };
                    assert!((a[i] - b[i]).abs() <= tol, "{s:?} direction {i}: {} -> {}", a[i], b[i]);
                }
            }
            // what was decoded encodes to the same words
            assert_eq!(encode(s, &back), (lo, hi));
        }
        assert_eq!(f16_rounded(3.0), 65504.0 / F16_SCALE);
    }
}
