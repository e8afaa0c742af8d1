//! Gear's predictor and the correctors' update (`crate::dem::gear`, physics.md 1.6) on one
//! grain's six values as 18 f64 in a row (`[DVec3; 6]` is `x_0.x, x_0.y, x_0.z, x_1.x,
//! ...`), [`LANES`] at a time.
//!
//! Every value gets the operations of the generic functions, in their order: the
//! predictor's row k is `x_k + x_{k+1} C(k+1, k) + ... + x_5 C(5, k)` summed left to right,
//! the update `x_k + Delta c_k`. A lane whose row has fewer terms adds `-0 * (+0)`, which
//! leaves every value as it is, so the bits are those of `gear::predict`,
//! `gear::correct_second_damped` and `gear::correct_first_damped` (`tests/gear.rs`,
//! `gear_lanes_equal_the_generic_functions`).

use glam::DVec3;

use super::contact_lanes::{Lane, LANES};

/// Binomial coefficient C(n, k) for n <= 5.
const fn binomial(n: usize, k: usize) -> f64 {
    let mut c = 1.0;
    let mut j = 0;
    while j < k {
        c = c * (n - j) as f64 / (j + 1) as f64;
        j += 1;
    }
    c
}

/// The predictor's weight of the term `m` rows down for each of the four values of chunk
/// `b` (values `4b .. 4b + 4`): `C(k + m, k)` for a value of row k, -0 past row 5 (the
/// term read there is +0: [`load_partial`]).
const fn predictor_weights() -> [[[f64; LANES]; 6]; 4] {
    let mut w = [[[-0.0; LANES]; 6]; 4];
    let mut b = 0;
    while b < 4 {
        let mut m = 0;
        while m < 6 {
            let mut l = 0;
            while l < LANES {
                let k = (4 * b + l) / 3;
                if k + m <= 5 {
                    w[b][m][l] = binomial(k + m, k);
                }
                l += 1;
            }
            m += 1;
        }
        b += 1;
    }
    w
}

/// [`predictor_weights`], computed at compile time.
const WEIGHTS: [[[f64; LANES]; 6]; 4] = predictor_weights();

/// The terms each chunk sums: its first value's row k has 5 - k more.
const TERMS: [usize; 4] = [5, 4, 3, 1];

/// The grain's values as 18 f64 in a row.
#[inline(always)]
fn flat(x: &mut [DVec3; 6]) -> &mut [f64; 18] {
    // SAFETY: `DVec3` is `repr(C)` of three f64, so six of them are 18 f64 in a row
    unsafe { &mut *(x as *mut [DVec3; 6] as *mut [f64; 18]) }
}

/// Four values from `v[at..at + 4]`, +0 for those past the end.
#[inline(always)]
fn load<L: Lane<LANES>>(v: &[f64; 18], at: usize) -> L {
    if at + LANES <= v.len() {
        L::from_array(v[at..at + LANES].try_into().expect("four values"))
    } else {
        L::from_array(std::array::from_fn(|l| v.get(at + l).copied().unwrap_or(0.0)))
    }
}

/// `gear::predict` of one grain's values in lanes `L`: values 0..15 (rows 0 to 4) in four
/// chunks, row 5 as it is. All four chunks are summed before any is stored (each reads the
/// values as predicted from).
#[inline(always)]
pub fn predict<L: Lane<LANES>>(x: &mut [DVec3; 6]) {
    let v = flat(x);
    let mut out = [L::splat(0.0); 4];
    for (b, out) in out.iter_mut().enumerate() {
        let at = LANES * b;
        let mut acc: L = load(v, at);
        for m in 1..=TERMS[b] {
            acc = acc + load::<L>(v, at + 3 * m) * L::from_array(WEIGHTS[b][m]);
        }
        *out = acc;
    }
    for (b, out) in out.iter().enumerate() {
        let r = out.to_array();
        // the last chunk's fourth value is row 5's, which the predictor keeps
        let n = if b == 3 { 3 } else { LANES };
        v[LANES * b..LANES * b + n].copy_from_slice(&r[..n]);
    }
}

/// `x_k += c_k d` on one grain's 18 values in lanes `L` (the correctors' update,
/// `gear::correct_second_damped` with `c = [c0, GEAR2_C]` and `gear::correct_first_damped`
/// with `GEAR1_C`, `d` their Delta): four chunks of four and the last two values.
#[inline(always)]
pub fn update<L: Lane<LANES>>(x: &mut [DVec3; 6], d: DVec3, c: &[f64; 6]) {
    let v = flat(x);
    let d = [d.x, d.y, d.z];
    for b in 0..4 {
        let at = LANES * b;
        let dl = L::from_array(std::array::from_fn(|l| d[(at + l) % 3]));
        let cl = L::from_array(std::array::from_fn(|l| c[(at + l) / 3]));
        let r = (load::<L>(v, at) + dl * cl).to_array();
        v[at..at + LANES].copy_from_slice(&r);
    }
    for i in 16..18 {
        v[i] += d[i % 3] * c[i / 3];
    }
}
