//! The pair evaluations of `pair_forces` for [`LANES`] touching pairs at a time: the
//! arithmetic of [`super::pairs::pair_force`] (physics.md 1.2-1.5, linear law,
//! Cundall-Strack friction), operation for operation, with each branch replaced by a
//! choice between both results, so that a lane gives the same bits as the scalar function
//! (`tests/neighbours.rs`, `pair_lanes_equal_pair_force`). A pair's chain of divisions and
//! square roots (normal, spring rotation, trial force, slip) is long and serial; in
//! `f64x4` lanes four chains run side by side.
//!
//! First the listed pairs that do not touch are written as such and the touching ones
//! collected (in a settled column about a third of the listed pairs touch); then the
//! touching ones go through the lanes, the last few through `pair_force`. Specialised for
//! the linear law with static friction; other laws and the viscous friction take the
//! scalar function for every pair.
//!
//! The lanes are any [`Lane`]: `wide`'s `f64x4` (two SSE2 halves in a portable build),
//! one 256-bit register where the processor has AVX2 ([`avx::F64x4`]), or eight pairs in
//! one 512-bit register where it has AVX-512 ([`avx512::F64x8`]): the pairs in the widest it
//! has, chosen at run time ([`LaneWidth::best`]), the wall contacts in at most AVX2
//! ([`LaneWidth::for_walls`], measured faster here). All run the same IEEE operations lane
//! by lane, so they give the same bits.

use std::ops::{Add, BitOr, Div, Mul, Neg, Not, Sub};

use glam::DVec3;
use wide::f64x4;

use super::contacts::{contact_force, fixed_contact, wall_overlap, ContactForce, PairConstants};
use super::pairs::{pair_force, PairForce};
use crate::dem::contact_law::{rolling_moment, Coefficients, ROLLING_CAP};
use crate::dem::geometry::{Wall, WALL_ID};
use crate::dem::params::DemParams;
use crate::dem::state::{ContactTable, Grains};

/// Pairs (and wall contacts) evaluated side by side in `wide`'s portable lanes and in AVX2
/// registers.
pub const LANES: usize = 4;

/// Pairs evaluated side by side in AVX-512 registers.
pub const LANES_512: usize = 8;

/// Which lanes the contact kernels run in: the widest the processor has
/// ([`LaneWidth::best`], what the solver takes) or another it has (the tests compare them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneWidth {
    /// `wide`'s `f64x4`, whatever the processor.
    Portable,
    /// Four f64 in a 256-bit register ([`avx::F64x4`]).
    Avx2,
    /// Eight f64 in a 512-bit register ([`avx512::F64x8`]).
    Avx512,
}

impl LaneWidth {
    /// Every width, narrowest first.
    pub const ALL: [LaneWidth; 3] = [LaneWidth::Portable, LaneWidth::Avx2, LaneWidth::Avx512];

    /// Whether this processor runs the width (detected once; the standard library caches
    /// the answer).
    pub fn available(self) -> bool {
        match self {
            LaneWidth::Portable => true,
            LaneWidth::Avx2 => avx2(),
            LaneWidth::Avx512 => avx512(),
        }
    }

    /// The widest width this processor runs.
    pub fn best() -> Self {
        if avx512() {
            LaneWidth::Avx512
        } else if avx2() {
            LaneWidth::Avx2
        } else {
            LaneWidth::Portable
        }
    }

    /// The width the wall contacts run in: [`LaneWidth::best`], but AVX2 where the processor
    /// has AVX-512. Eight wall contacts at a time ran 1.35 times slower than four on this
    /// processor (`cargo run --release --example lane_widths`; docs/validation.md), where
    /// eight pairs ran 1.13 times faster.
    pub fn for_walls() -> Self {
        match Self::best() {
            LaneWidth::Avx512 => LaneWidth::Avx2,
            w => w,
        }
    }
}

/// f64 lanes of any width and the operations the contact kernels take of them: IEEE
/// arithmetic per lane, comparisons that give all-ones or all-zero lanes, and a choice by
/// such a mask.
pub trait LaneOps: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// `v` in every lane.
    fn splat(v: f64) -> Self;
    /// Square root per lane.
    fn sqrt(self) -> Self;
    /// `self > o` per lane (false where either is NaN).
    fn simd_gt(self, o: Self) -> Self;
    /// `self <= o` per lane (false where either is NaN).
    fn simd_le(self, o: Self) -> Self;
    /// Per lane of the mask `self`: `a` where set, else `b`.
    fn select(self, a: Self, b: Self) -> Self;
    /// The smaller of `self` and `o` per lane; `self` where `o` is NaN (`wide`'s `min`).
    fn min(self, o: Self) -> Self;
}

/// `N` f64 lanes ([`LaneOps`]) to and from arrays and memory.
pub trait Lane<const N: usize>: LaneOps {
    /// The lanes `v[0..N]`.
    fn from_array(v: [f64; N]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; N];
    /// Three consecutive f64 at each of `v[0..N]`, by lane: `[v[l][0]], [v[l][1]], [v[l][2]]`.
    ///
    /// # Safety
    /// Each `v[l]` must be valid for reads of three f64.
    #[inline(always)]
    unsafe fn load3(v: [*const f64; N]) -> [Self; 3] {
        [Self::from_array(v.map(|a| *a)), Self::from_array(v.map(|a| *a.add(1))), Self::from_array(v.map(|a| *a.add(2)))]
    }
    /// Write lane l of `c[0..3]` to the three consecutive f64 at `out[l]`.
    ///
    /// # Safety
    /// Each `out[l]` must be valid for writes of three f64.
    #[inline(always)]
    unsafe fn store3(c: [Self; 3], out: [*mut f64; N]) {
        let [x, y, z] = c.map(Self::to_array);
        for l in 0..N {
            out[l].write(x[l]);
            out[l].add(1).write(y[l]);
            out[l].add(2).write(z[l]);
        }
    }
}

impl LaneOps for f64x4 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x4::splat(v)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn simd_gt(self, o: Self) -> Self {
        f64x4::simd_gt(self, o)
    }
    #[inline(always)]
    fn simd_le(self, o: Self) -> Self {
        f64x4::simd_le(self, o)
    }
    #[inline(always)]
    fn select(self, a: Self, b: Self) -> Self {
        f64x4::select(self, a, b)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64x4::min(self, o)
    }
}

impl Lane<LANES> for f64x4 {
    #[inline(always)]
    fn from_array(v: [f64; LANES]) -> Self {
        f64x4::from(v)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        f64x4::to_array(self)
    }
}

/// `impl $tr for $lanes` by the intrinsic `$op` on the wrapped registers, for the register
/// lanes of [`avx`] and [`avx512`]. Their operations are only reached from functions
/// compiled with the register's instructions (see each type).
#[cfg(target_arch = "x86_64")]
macro_rules! binary {
    ($lanes:ident, $tr:ident, $f:ident, $op:ident) => {
        impl $tr for $lanes {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                // SAFETY: only reached from code compiled with the register's instructions
                Self(unsafe { $op(self.0, o.0) })
            }
        }
    };
}

/// The lanes as one AVX register, for the kernels compiled with AVX2 ([`lanes_apply`],
/// [`wall_forces`]): the intrinsics `wide` takes in a build for AVX, operation for operation.
#[cfg(target_arch = "x86_64")]
pub mod avx {
    use std::arch::x86_64::*;
    use std::ops::{Add, BitOr, Div, Mul, Neg, Not, Sub};

    use super::{Lane, LaneOps, LANES};

    /// Four f64 in a 256-bit register. Its operations are only called from functions
    /// compiled with AVX2 (`#[target_feature(enable = "avx2")]`, after run-time detection):
    /// they are inlined there.
    #[derive(Clone, Copy)]
    pub struct F64x4(__m256d);

    binary!(F64x4, Add, add, _mm256_add_pd);
    binary!(F64x4, Sub, sub, _mm256_sub_pd);
    binary!(F64x4, Mul, mul, _mm256_mul_pd);
    binary!(F64x4, Div, div, _mm256_div_pd);
    binary!(F64x4, BitOr, bitor, _mm256_or_pd);

    impl Neg for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            // `wide`'s negation: the sign bit flipped
            Self(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Not for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn not(self) -> Self {
            Self(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
        }
    }

    impl LaneOps for F64x4 {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Self(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn simd_gt(self, o: Self) -> Self {
            Self(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn simd_le(self, o: Self) -> Self {
            Self(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn select(self, a: Self, b: Self) -> Self {
            Self(unsafe { _mm256_blendv_pd(b.0, a.0, self.0) })
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            // `_mm256_min_pd(a, b)` is `a < b ? a : b`: where `o` is NaN it gives `o`, so
            // those lanes take `self`, as `wide` does
            unsafe {
                let nan = _mm256_cmp_pd::<_CMP_UNORD_Q>(o.0, o.0);
                Self(_mm256_blendv_pd(_mm256_min_pd(self.0, o.0), self.0, nan))
            }
        }
    }

    impl F64x4 {
        /// The register.
        #[inline(always)]
        pub(super) fn raw(self) -> __m256d {
            self.0
        }
        /// A register as lanes.
        #[inline(always)]
        pub(super) fn of(v: __m256d) -> Self {
            Self(v)
        }
    }

    impl Lane<LANES> for F64x4 {
        #[inline(always)]
        fn from_array(v: [f64; LANES]) -> Self {
            Self(unsafe { _mm256_loadu_pd(v.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; LANES] {
            let mut v = [0.0; LANES];
            unsafe { _mm256_storeu_pd(v.as_mut_ptr(), self.0) };
            v
        }
        /// Two pairs of (x, y) in 128-bit halves, interleaved, and the z gathered in halves:
        /// eleven instructions where the scalar loads take twenty, nothing read past the
        /// three values.
        #[inline(always)]
        unsafe fn load3(v: [*const f64; LANES]) -> [Self; 3] {
            // a.x a.y c.x c.y, b.x b.y d.x d.y
            let ac = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(_mm_loadu_pd(v[0])), _mm_loadu_pd(v[2]));
            let bd = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(_mm_loadu_pd(v[1])), _mm_loadu_pd(v[3]));
            let z01 = _mm_loadh_pd(_mm_load_sd(v[0].add(2)), v[1].add(2));
            let z23 = _mm_loadh_pd(_mm_load_sd(v[2].add(2)), v[3].add(2));
            [Self(_mm256_unpacklo_pd(ac, bd)), Self(_mm256_unpackhi_pd(ac, bd)), Self(_mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(z01), z23))]
        }
        /// The inverse of `load3`: (x, y) pairs in 128-bit halves, the z one by one.
        #[inline(always)]
        unsafe fn store3(c: [Self; 3], out: [*mut f64; LANES]) {
            let [x, y, z] = c.map(|c| c.0);
            // x0 y0 x2 y2, x1 y1 x3 y3
            let (t0, t1) = (_mm256_unpacklo_pd(x, y), _mm256_unpackhi_pd(x, y));
            _mm_storeu_pd(out[0], _mm256_castpd256_pd128(t0));
            _mm_storeu_pd(out[1], _mm256_castpd256_pd128(t1));
            _mm_storeu_pd(out[2], _mm256_extractf128_pd::<1>(t0));
            _mm_storeu_pd(out[3], _mm256_extractf128_pd::<1>(t1));
            let (z01, z23) = (_mm256_castpd256_pd128(z), _mm256_extractf128_pd::<1>(z));
            _mm_store_sd(out[0].add(2), z01);
            _mm_storeh_pd(out[1].add(2), z01);
            _mm_store_sd(out[2].add(2), z23);
            _mm_storeh_pd(out[3].add(2), z23);
        }
    }

}

/// The lanes as one AVX-512 register, eight pairs at a time, for the kernels compiled with
/// AVX-512 ([`lanes_apply`], [`wall_forces`]): the operations of [`avx::F64x4`] on twice the
/// lanes, the masks of the comparisons widened to all-ones lanes as there.
#[cfg(target_arch = "x86_64")]
pub mod avx512 {
    use std::arch::x86_64::*;
    use std::ops::{Add, BitOr, Div, Mul, Neg, Not, Sub};

    use super::avx::F64x4;
    use super::{Lane, LaneOps, LANES, LANES_512};

    /// Eight f64 in a 512-bit register. Its operations are only called from functions
    /// compiled with AVX-512 (`#[target_feature(enable = "avx512f")]`, after run-time
    /// detection): they are inlined there.
    #[derive(Clone, Copy)]
    pub struct F64x8(__m512d);

    binary!(F64x8, Add, add, _mm512_add_pd);
    binary!(F64x8, Sub, sub, _mm512_sub_pd);
    binary!(F64x8, Mul, mul, _mm512_mul_pd);
    binary!(F64x8, Div, div, _mm512_div_pd);

    /// The bits of a register as integers, and back.
    #[inline(always)]
    fn int(v: __m512d) -> __m512i {
        unsafe { _mm512_castpd_si512(v) }
    }
    #[inline(always)]
    fn float(v: __m512i) -> __m512d {
        unsafe { _mm512_castsi512_pd(v) }
    }

    impl BitOr for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn bitor(self, o: Self) -> Self {
            Self(float(unsafe { _mm512_or_si512(int(self.0), int(o.0)) }))
        }
    }

    impl Neg for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            // the sign bit flipped, as `F64x4`
            Self(float(unsafe { _mm512_xor_si512(int(self.0), _mm512_set1_epi64(i64::MIN)) }))
        }
    }

    impl Not for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn not(self) -> Self {
            Self(float(unsafe { _mm512_xor_si512(int(self.0), _mm512_set1_epi64(-1)) }))
        }
    }

    impl F64x8 {
        /// All-ones lanes where `m` is set, zero lanes elsewhere.
        #[inline(always)]
        fn widen(m: __mmask8) -> Self {
            Self(float(unsafe { _mm512_maskz_mov_epi64(m, _mm512_set1_epi64(-1)) }))
        }
    }

    impl LaneOps for F64x8 {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Self(unsafe { _mm512_set1_pd(v) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn simd_gt(self, o: Self) -> Self {
            Self::widen(unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn simd_le(self, o: Self) -> Self {
            Self::widen(unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn select(self, a: Self, b: Self) -> Self {
            // bit by bit `mask ? a : b` (truth table 0xCA), so that a lane takes all of `a`
            // or all of `b`, as `blendv` does for all-ones or all-zero lanes
            Self(float(unsafe { _mm512_ternarylogic_epi64::<0xCA>(int(self.0), int(a.0), int(b.0)) }))
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            // `_mm512_min_pd(a, b)` is `a < b ? a : b`, as `_mm256_min_pd`; the lanes where
            // `o` is NaN take `self`
            unsafe {
                let nan = _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(o.0, o.0);
                Self(_mm512_mask_blend_pd(nan, _mm512_min_pd(self.0, o.0), self.0))
            }
        }
    }

    /// The four lanes `h` (0: 0-3, 1: 4-7) of `v`.
    #[inline(always)]
    fn half<T: Copy>(v: [T; LANES_512], h: usize) -> [T; LANES] {
        std::array::from_fn(|l| v[LANES * h + l])
    }

    impl Lane<LANES_512> for F64x8 {
        #[inline(always)]
        fn from_array(v: [f64; LANES_512]) -> Self {
            Self(unsafe { _mm512_loadu_pd(v.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; LANES_512] {
            let mut v = [0.0; LANES_512];
            unsafe { _mm512_storeu_pd(v.as_mut_ptr(), self.0) };
            v
        }
        /// [`F64x4`]'s `load3` of each four lanes, joined.
        #[inline(always)]
        unsafe fn load3(v: [*const f64; LANES_512]) -> [Self; 3] {
            let (lo, hi) = (F64x4::load3(half(v, 0)), F64x4::load3(half(v, 1)));
            std::array::from_fn(|c| Self(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo[c].raw()), hi[c].raw())))
        }
        /// [`F64x4`]'s `store3` of each four lanes.
        #[inline(always)]
        unsafe fn store3(c: [Self; 3], out: [*mut f64; LANES_512]) {
            F64x4::store3(c.map(|c| F64x4::of(_mm512_castpd512_pd256(c.0))), half(out, 0));
            F64x4::store3(c.map(|c| F64x4::of(_mm512_extractf64x4_pd::<1>(c.0))), half(out, 1));
        }
    }
}

// the lanes read and write a `DVec3` as three f64 in a row
const _: () = assert!(std::mem::size_of::<DVec3>() == 24 && std::mem::align_of::<DVec3>() == 8);

/// A vector per lane, by component.
#[derive(Clone, Copy)]
struct V3<L> {
    x: L,
    y: L,
    z: L,
}

impl<L: LaneOps> V3<L> {
    #[inline(always)]
    fn zero() -> Self {
        Self { x: L::splat(0.0), y: L::splat(0.0), z: L::splat(0.0) }
    }

    /// The vectors `v` by lane.
    #[inline(always)]
    fn load<const N: usize>(v: [&DVec3; N]) -> Self
    where
        L: Lane<N>,
    {
        // SAFETY: a `DVec3` is three f64 in a row (`repr(C)`; its size and alignment are
        // checked above `V3`)
        let [x, y, z] = unsafe { L::load3(v.map(|v| (v as *const DVec3).cast::<f64>())) };
        Self { x, y, z }
    }
    /// Write lane l to `out[l]`.
    ///
    /// # Safety
    /// Each `out[l]` must be valid for a write of a `DVec3`.
    #[inline(always)]
    unsafe fn store<const N: usize>(self, out: [*mut DVec3; N])
    where
        L: Lane<N>,
    {
        L::store3([self.x, self.y, self.z], out.map(|o| o.cast::<f64>()))
    }
    /// The lanes as `N` vectors.
    #[inline(always)]
    fn get<const N: usize>(&self) -> [DVec3; N]
    where
        L: Lane<N>,
    {
        let mut v = [DVec3::ZERO; N];
        // SAFETY: the `N` vectors of `v`
        unsafe { self.store(std::array::from_fn(|l| &mut v[l] as *mut DVec3)) };
        v
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
    /// `self * s` per lane (glam's `DVec3 * f64`).
    #[inline(always)]
    fn scale(self, s: L) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Self { x: -self.x, y: -self.y, z: -self.z }
    }
    /// glam's `dot`: `(x x' + y y') + z z'`.
    #[inline(always)]
    fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// glam's `cross`.
    #[inline(always)]
    fn cross(self, o: Self) -> Self {
        Self { x: self.y * o.z - o.y * self.z, y: self.z * o.x - o.z * self.x, z: self.x * o.y - o.x * self.y }
    }
    /// `if c { a } else { b }` per lane.
    #[inline(always)]
    fn pick(c: L, a: Self, b: Self) -> Self {
        Self { x: c.select(a.x, b.x), y: c.select(a.y, b.y), z: c.select(a.z, b.z) }
    }
}

/// Whether the lanes kernel covers these parameters (linear law, static friction);
/// otherwise `lanes_apply` takes the scalar `pair_force`.
pub fn lanes_cover(p: &DemParams) -> bool {
    Coefficients::constant(p) && p.static_friction
}

/// `pair_forces` of the listed pairs `pairs` with their constants and springs `old`:
/// whether each touches (`flags`), the results of those that do, and the new springs (zero
/// where a pair does not touch; its result is then left as it was). Where [`lanes_cover`]
/// holds, the touching pairs are collected in `touching` (scratch, kept between calls so
/// that a step allocates nothing) and evaluated a register's width at a time, in the widest
/// lanes the processor has ([`LaneWidth::best`]); otherwise every pair by the scalar
/// [`pair_force`]. All slices are as long.
#[allow(clippy::too_many_arguments)]
pub fn lanes_apply(p: &DemParams, g: &Grains, pairs: &[[u32; 2]], constants: &[PairConstants], old: &[DVec3], results: &mut [PairForce], flags: &mut [bool], new: &mut [DVec3], touching: &mut Vec<u32>) {
    lanes_apply_in(LaneWidth::best(), p, g, pairs, constants, old, results, flags, new, touching)
}

/// Whether the processor has AVX2 (detected once; the result is cached by the standard
/// library).
#[inline]
pub(crate) fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the processor has AVX-512's foundation instructions, which [`avx512::F64x8`]
/// takes; detected once.
#[inline]
pub(crate) fn avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`lanes_apply`] in the lanes of `width` (the tests compare every width the processor
/// has).
///
/// # Panics
/// If the processor lacks `width` ([`LaneWidth::available`]).
#[allow(clippy::too_many_arguments)]
pub fn lanes_apply_in(width: LaneWidth, p: &DemParams, g: &Grains, pairs: &[[u32; 2]], constants: &[PairConstants], old: &[DVec3], results: &mut [PairForce], flags: &mut [bool], new: &mut [DVec3], touching: &mut Vec<u32>) {
    assert!(width.available(), "this processor lacks the {width:?} lanes");
    if !lanes_cover(p) {
        for k in 0..pairs.len() {
            let r = pair_force(p, g, pairs[k], &constants[k], old[k]);
            flags[k] = r.is_some();
            match r {
                Some((r, eps)) => (results[k], new[k]) = (r, eps),
                None => new[k] = DVec3::ZERO,
            }
        }
        return;
    }
    match width {
        // SAFETY: the processor has AVX-512 or AVX2 (asserted above)
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx512 => unsafe { touching_pairs_avx512(p, g, pairs, constants, old, results, flags, new, touching) },
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx2 => unsafe { touching_pairs_avx2(p, g, pairs, constants, old, results, flags, new, touching) },
        _ => touching_pairs::<LANES, f64x4>(p, g, pairs, constants, old, results, flags, new, touching),
    }
}

/// [`touching_pairs`] compiled for AVX2, in [`avx::F64x4`] lanes.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn touching_pairs_avx2(p: &DemParams, g: &Grains, pairs: &[[u32; 2]], constants: &[PairConstants], old: &[DVec3], results: &mut [PairForce], flags: &mut [bool], new: &mut [DVec3], touching: &mut Vec<u32>) {
    touching_pairs::<LANES, avx::F64x4>(p, g, pairs, constants, old, results, flags, new, touching)
}

/// [`touching_pairs`] compiled for AVX-512, in [`avx512::F64x8`] lanes.
///
/// # Safety
/// The processor must have AVX-512 (`avx512f`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn touching_pairs_avx512(p: &DemParams, g: &Grains, pairs: &[[u32; 2]], constants: &[PairConstants], old: &[DVec3], results: &mut [PairForce], flags: &mut [bool], new: &mut [DVec3], touching: &mut Vec<u32>) {
    touching_pairs::<LANES_512, avx512::F64x8>(p, g, pairs, constants, old, results, flags, new, touching)
}

/// The grains' positions, angular velocities and radii, read without bounds checks by the
/// pair lanes once the indices they use were checked against `len` (`touching_pairs`).
#[derive(Clone, Copy)]
struct GrainView<'a> {
    x: &'a [[DVec3; 6]],
    w: &'a [[DVec3; 6]],
    radius: &'a [f64],
    len: usize,
}

impl<'a> GrainView<'a> {
    #[inline(always)]
    fn new(g: &'a Grains) -> Self {
        let len = g.radius.len();
        assert!(g.x.len() == len && g.w.len() == len, "the grains' vectors must be as long");
        Self { x: &g.x, w: &g.w, radius: &g.radius, len }
    }
    /// # Safety
    /// `i < self.len`.
    #[inline(always)]
    unsafe fn x(&self, i: usize) -> &'a [DVec3; 6] {
        self.x.get_unchecked(i)
    }
    /// # Safety
    /// `i < self.len`.
    #[inline(always)]
    unsafe fn w(&self, i: usize) -> &'a [DVec3; 6] {
        self.w.get_unchecked(i)
    }
    /// # Safety
    /// `i < self.len`.
    #[inline(always)]
    unsafe fn radius(&self, i: usize) -> f64 {
        *self.radius.get_unchecked(i)
    }
}

/// The lanes part of [`lanes_apply`]: mark the touching pairs, evaluate them `N` at a time
/// in lanes `L`, the last few by [`pair_force`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn touching_pairs<const N: usize, L: Lane<N>>(p: &DemParams, g: &Grains, pairs: &[[u32; 2]], constants: &[PairConstants], old: &[DVec3], results: &mut [PairForce], flags: &mut [bool], new: &mut [DVec3], touching: &mut Vec<u32>) {
    if touching.len() < pairs.len() {
        touching.resize(pairs.len(), 0);
    }
    // every slice as long as `pairs`, and every grain a pair names below the grains'
    // count: checked once here, so that the loops below read without bounds checks
    let n = pairs.len();
    assert!(results.len() == n && new.len() == n && old.len() == n && constants.len() == n && flags.len() == n && touching.len() >= n);
    let view = GrainView::new(g);
    assert!(pairs.iter().fold(0u32, |m, q| m.max(q[0]).max(q[1])) < view.len as u32 || pairs.is_empty(), "a pair names a grain past the last");
    // every pair's index written, kept where it touches (no branch: about a third touch, in
    // no order a predictor could learn); the new spring zeroed, overwritten below where it
    // touches. (Eight pairs at a time in AVX-512, the positions gathered and the indices
    // compressed, this ran 1.7 times slower on this processor: docs/validation.md.)
    let mut m = 0;
    for k in 0..n {
        // SAFETY: k < n and the pair's grains below the count (both checked above)
        unsafe {
            let [i, j] = *pairs.get_unchecked(k);
            let (i, j) = (i as usize, j as usize);
            // `separation`
            let d = view.x(j)[0] - view.x(i)[0];
            let dist2 = d.length_squared();
            // `constants[k].reach` from the radii (the same sum; the radii stay in the
            // nearest cache, the constants would stream through it)
            let reach = view.radius(i) + view.radius(j);
            let touches = !(dist2 >= reach * reach || dist2 <= 0.0);
            *flags.get_unchecked_mut(k) = touches;
            *new.get_unchecked_mut(k) = DVec3::ZERO;
            *touching.get_unchecked_mut(m) = k as u32;
            m += touches as usize;
        }
    }
    let touching = &touching[..m];
    let whole = touching.len() - touching.len() % N;
    let rolling = p.rolling_on();
    for ks in touching[..whole].chunks_exact(N) {
        let ks: [usize; N] = std::array::from_fn(|l| ks[l] as usize);
        // SAFETY: the `N` indices are distinct touching pairs of these slices (asserted as
        // long as `pairs`), whose grains lie below the count (checked above)
        unsafe {
            if rolling {
                block::<N, L, true>(p, view, pairs, constants, old, ks, results.as_mut_ptr(), new.as_mut_ptr())
            } else {
                block::<N, L, false>(p, view, pairs, constants, old, ks, results.as_mut_ptr(), new.as_mut_ptr())
            }
        }
    }
    for &k in &touching[whole..] {
        let k = k as usize;
        (results[k], new[k]) = pair_force(p, g, pairs[k], &constants[k], old[k]).expect("a pair the first pass found touching");
    }
}

/// `pair_force` of the touching pairs `ks`, as its scalar code does it, written to
/// `results[ks[l]]` and the new springs to `new[ks[l]]`.
///
/// # Safety
/// `ks` are `N` distinct indices below the length of `pairs`, `constants`, `old` and the
/// slices at `results` and `new`; the grains of those pairs lie below the count of `g`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn block<const N: usize, L: Lane<N>, const ROLLING: bool>(p: &DemParams, g: GrainView, pairs: &[[u32; 2]], constants: &[PairConstants], old: &[DVec3], ks: [usize; N], results: *mut PairForce, new: *mut DVec3) {
    let i = ks.map(|k| pairs.get_unchecked(k)[0] as usize);
    let j = ks.map(|k| pairs.get_unchecked(k)[1] as usize);
    let k = ks.map(|k| constants.get_unchecked(k));
    let xi0 = V3::<L>::load(i.map(|i| &g.x(i)[0]));
    let xi1 = V3::load(i.map(|i| &g.x(i)[1]));
    let xj0 = V3::load(j.map(|j| &g.x(j)[0]));
    let xj1 = V3::load(j.map(|j| &g.x(j)[1]));
    let wi = V3::load(i.map(|i| &g.w(i)[0]));
    let wj = V3::load(j.map(|j| &g.w(j)[0]));
    let ri = L::from_array(i.map(|i| g.radius(i)));
    let rj = L::from_array(j.map(|j| g.radius(j)));
    // the constants three f64 at a time (`PairConstants` and `Coefficients` are `repr(C)`):
    // [reach, m_eff, r_eff], [inv_j_i, inv_j_j, k_n], [c_n, k_t, c_t]
    let [reach, _, r_eff] = L::load3(k.map(|k| std::ptr::addr_of!(k.reach)));
    let [inv_j_i, inv_j_j, k_n] = L::load3(k.map(|k| std::ptr::addr_of!(k.inv_j_i)));
    let [c_n, k_t, c_t] = L::load3(k.map(|k| std::ptr::addr_of!(k.coef.c_n)));
    let coef = LaneCoefficients { k_n, c_n, k_t, c_t };

    // `separation`, `pair_contact`
    let d = xj0.sub(xi0);
    let dist = d.dot(d).sqrt();
    let xi = reach - dist;
    let n = d.scale(L::splat(1.0) / dist);
    let u_partner = xj1.scale(L::splat(p.inv_dt)).add(wj.cross(n.scale(-rj)));
    let c = contact_lanes(p, ri, xi1, wi, n, xi, &coef, u_partner, L::splat(p.mu_p), V3::load(ks.map(|k| old.get_unchecked(k))));

    // `pair_force`
    let arm = n.cross(c.force.add(n.scale(c.f_n)));
    let (rolling, c_r) = if ROLLING { rolling_lanes(p, wi.sub(wj), c.f_n, r_eff, inv_j_i + inv_j_j) } else { (V3::zero(), L::splat(0.0)) };
    let r = ks.map(|k| results.add(k));
    c.force.store(r.map(|r| std::ptr::addr_of_mut!((*r).force)));
    arm.store(r.map(|r| std::ptr::addr_of_mut!((*r).moment_arm)));
    rolling.store(r.map(|r| std::ptr::addr_of_mut!((*r).rolling)));
    c.spring.store(ks.map(|k| new.add(k)));
    let (c_n, c_t, c_r) = (c.c_n.to_array(), c.c_t.to_array(), c_r.to_array());
    for l in 0..N {
        let r = &mut *r[l];
        (r.c_v, r.c_t, r.c_r) = (c_n[l].max(c_t[l]), c_t[l], c_r[l]);
    }
}

/// The coefficients of a lane's contacts, by lane.
struct LaneCoefficients<L> {
    k_n: L,
    c_n: L,
    k_t: L,
    c_t: L,
}

/// What `contact_force` returns, by lane.
struct LaneForce<L> {
    force: V3<L>,
    moment: V3<L>,
    f_n: L,
    spring: V3<L>,
    c_n: L,
    c_t: L,
}

/// `contact_force` of grains of radii `ri`, velocities times dt `xi1` and angular
/// velocities `wi` (grain 1 of each lane), with unit normals `n`, overlaps `xi`, the
/// partners' surface velocities `u_partner`, friction coefficients `mu` and springs `eps0`:
/// `normal_force_and_damping` and `cundall_strack`, as their scalar code does them.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn contact_lanes<L: LaneOps>(p: &DemParams, ri: L, xi1: V3<L>, wi: V3<L>, n: V3<L>, xi: L, k: &LaneCoefficients<L>, u_partner: V3<L>, mu: L, eps0: V3<L>) -> LaneForce<L> {
    let zero = L::splat(0.0);
    let u_i = xi1.scale(L::splat(p.inv_dt)).add(wi.cross(n.scale(ri)));
    let u_rel = u_partner.sub(u_i);
    let un = u_rel.dot(n);
    // `normal_force_and_damping`
    let f_trial = k.k_n * xi + k.c_n * -un;
    let pushes = f_trial.simd_gt(zero);
    let f_n = pushes.select(f_trial, zero);
    let c_n = pushes.select(k.c_n, zero);
    let u_t = u_rel.sub(n.scale(un));
    // `cundall_strack`
    let len2 = eps0.dot(eps0);
    let eps = eps0.sub(n.scale(eps0.dot(n)));
    let l2 = eps.dot(eps);
    let eps = V3::pick(l2.simd_gt(zero), eps.scale((len2 / l2).sqrt()), eps);
    let eps = eps.add(u_t.scale(L::splat(p.dt)));
    let damp = u_t.scale(k.c_t);
    let trial = eps.scale(k.k_t).add(damp);
    let tmag = trial.dot(trial).sqrt();
    let limit = mu * f_n;
    let sticks = tmag.simd_le(limit);
    let slip = L::splat(p.dynamic_ratio) * limit / tmag;
    let f_slide = trial.scale(slip);
    let slid = f_slide.sub(damp);
    let spring_slide = V3 { x: slid.x / k.k_t, y: slid.y / k.k_t, z: slid.z / k.k_t };
    let f_t = V3::pick(sticks, trial, f_slide);
    LaneForce {
        force: n.neg().scale(f_n).add(f_t),
        moment: n.scale(ri).cross(f_t),
        f_n,
        spring: V3::pick(sticks, eps, spring_slide),
        c_n,
        c_t: sticks.select(k.c_t, k.c_t * slip),
    }
}

/// `rolling_moment` by lane: relative angular velocities `w_rel`, normal forces, levers
/// `a_r` and `1/J_1 + 1/J_2`.
#[inline(always)]
fn rolling_lanes<L: LaneOps>(p: &DemParams, w_rel: V3<L>, f_n: L, a_r: L, inv_j: L) -> (V3<L>, L) {
    let zero = L::splat(0.0);
    let s = w_rel.dot(w_rel).sqrt();
    let rolls = !(s.simd_le(zero) | f_n.simd_le(zero));
    let cap = L::splat(ROLLING_CAP) * s / (L::splat(p.dt) * inv_j);
    let mag = (L::splat(p.rolling_coefficient) * f_n * a_r).min(cap);
    let per_s = mag / s;
    (V3::pick(rolls, w_rel.neg().scale(per_s), V3::zero()), rolls.select(per_s, zero))
}

/// A touching contact of grain `grain` with a wall, collected by the gather
/// (`pairs::gather_range`) for [`wall_forces`].
#[derive(Debug, Clone, Copy)]
pub struct WallTouch {
    /// The grain.
    pub grain: u32,
    /// The wall's partner id (`WALL_ID + k`).
    pub partner: u32,
    /// Unit normal from the grain towards the wall.
    pub n: DVec3,
    /// Overlap xi [m].
    pub xi: f64,
    /// Grain-wall friction coefficient.
    pub mu: f64,
    /// The contact's spring at the step's start [m].
    pub eps_old: DVec3,
    /// The contact's coefficients at its overlap (`Coefficients::at` of the grain's mass and
    /// radius, as `fixed_contact` finds them).
    pub coef: Coefficients,
    /// The grain's `1 / J` [1/(kg m^2)].
    pub inv_j: f64,
}

impl WallTouch {
    /// The contact of grain `grain` with the wall of partner id `partner` (normal `n` towards
    /// it, overlap `xi` [m], friction `mu`, spring `eps_old` [m]), its coefficients and the
    /// grain's `1 / J` computed here (the gather takes both from the pair list's per-grain
    /// values, the same to the bit).
    #[allow(clippy::too_many_arguments)]
    pub fn new(p: &DemParams, g: &Grains, grain: usize, partner: u32, n: DVec3, xi: f64, mu: f64, eps_old: DVec3) -> Self {
        let coef = Coefficients::at(p, xi, g.mass[grain], g.radius[grain]);
        Self { grain: grain as u32, partner, n, xi, mu, eps_old, coef, inv_j: 1.0 / g.inertia[grain] }
    }

    /// Every grain's contacts with the walls `walls` it overlaps, grain by grain and each
    /// grain's in the order of the walls, springs from `table` (the contacts a gather of all
    /// walls finds; the tests and `examples/lane_widths.rs` take them).
    pub fn all(p: &DemParams, g: &Grains, walls: &[Wall], table: &ContactTable) -> Vec<Self> {
        let mut touches = Vec::new();
        for i in 0..g.len() {
            for (k, w) in walls.iter().enumerate() {
                if let Some(xi) = wall_overlap(w, g.pos(i), g.radius[i]) {
                    let partner = WALL_ID + k as u32;
                    touches.push(Self::new(p, g, i, partner, -w.normal, xi, w.friction, table.spring(i, partner)));
                }
            }
        }
        touches
    }
}

/// The force of each wall contact of `touches` on its grain, and its rolling moment and
/// coefficient with rolling on, as `contact_force` and `rolling_moment` give them for
/// `fixed_contact`: a register's width of contacts at a time with static friction on, in
/// the lanes of [`LaneWidth::for_walls`], the rest by the scalar functions. `out` is cleared
/// first.
pub fn wall_forces(p: &DemParams, g: &Grains, touches: &[WallTouch], out: &mut Vec<(ContactForce, (DVec3, f64))>) {
    wall_forces_of_width(LaneWidth::for_walls(), p, g, touches, out)
}

/// [`wall_forces`] in the lanes of `width` (the tests compare every width the processor
/// has).
///
/// # Panics
/// If the processor lacks `width` ([`LaneWidth::available`]).
pub fn wall_forces_of_width(width: LaneWidth, p: &DemParams, g: &Grains, touches: &[WallTouch], out: &mut Vec<(ContactForce, (DVec3, f64))>) {
    out.clear();
    wall_forces_each_in(width, p, g, touches, |_, cf, r| out.push((*cf, r)));
}

/// [`wall_forces`] handed to `each` contact by contact, in the order of `touches`:
/// `each(t, force, (rolling moment, coefficient))` for `touches[t]`. The gather adds them
/// to the grains' sums as they come (`pairs::gather_range`).
#[inline]
pub fn wall_forces_each(p: &DemParams, g: &Grains, touches: &[WallTouch], each: impl FnMut(usize, &ContactForce, (DVec3, f64))) {
    wall_forces_each_in(LaneWidth::for_walls(), p, g, touches, each)
}

/// [`wall_forces_each`] in the lanes of `width`, which the processor must have.
#[inline]
fn wall_forces_each_in(width: LaneWidth, p: &DemParams, g: &Grains, touches: &[WallTouch], each: impl FnMut(usize, &ContactForce, (DVec3, f64))) {
    assert!(width.available(), "this processor lacks the {width:?} lanes");
    match width {
        // SAFETY: the processor has AVX-512 or AVX2 (asserted above)
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx512 => unsafe { wall_forces_avx512(p, g, touches, each) },
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx2 => unsafe { wall_forces_avx2(p, g, touches, each) },
        _ => wall_forces_in::<LANES, f64x4>(p, g, touches, each),
    }
}

/// [`wall_forces_in`] compiled for AVX2, in [`avx::F64x4`] lanes.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn wall_forces_avx2(p: &DemParams, g: &Grains, touches: &[WallTouch], each: impl FnMut(usize, &ContactForce, (DVec3, f64))) {
    wall_forces_in::<LANES, avx::F64x4>(p, g, touches, each)
}

/// [`wall_forces_in`] compiled for AVX-512, in [`avx512::F64x8`] lanes.
///
/// # Safety
/// The processor must have AVX-512 (`avx512f`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2")]
unsafe fn wall_forces_avx512(p: &DemParams, g: &Grains, touches: &[WallTouch], each: impl FnMut(usize, &ContactForce, (DVec3, f64))) {
    wall_forces_in::<LANES_512, avx512::F64x8>(p, g, touches, each)
}

/// [`wall_forces`] in lanes `L`, `N` contacts at a time.
#[inline(always)]
fn wall_forces_in<const N: usize, L: Lane<N>>(p: &DemParams, g: &Grains, touches: &[WallTouch], mut each: impl FnMut(usize, &ContactForce, (DVec3, f64))) {
    let rolling = p.rolling_on();
    let whole = if p.static_friction { touches.len() - touches.len() % N } else { 0 };
    for (b, t) in touches[..whole].chunks_exact(N).enumerate() {
        let t: &[WallTouch; N] = t.try_into().expect("a chunk of N");
        let i = t.map(|t| t.grain as usize);
        // (`Coefficients` is `repr(C)`: k_n, then [c_n, k_t, c_t])
        // SAFETY: three f64 in a row of each touch
        let [c_n, k_t, c_t] = unsafe { L::load3(t.each_ref().map(|t| std::ptr::addr_of!(t.coef.c_n))) };
        let coef = LaneCoefficients { k_n: L::from_array(t.map(|t| t.coef.k_n)), c_n, k_t, c_t };
        let n = V3::<L>::load(t.each_ref().map(|t| &t.n));
        let wi = V3::load(i.map(|i| &g.w[i][0]));
        let (ri, xi1) = (L::from_array(i.map(|i| g.radius[i])), V3::load(i.map(|i| &g.x[i][1])));
        let c = contact_lanes(p, ri, xi1, wi, n, L::from_array(t.map(|t| t.xi)), &coef, V3::zero(), L::from_array(t.map(|t| t.mu)), V3::load(t.each_ref().map(|t| &t.eps_old)));
        let (m, c_r) = if rolling {
            let inv_j = L::from_array(t.map(|t| t.inv_j));
            rolling_lanes(p, wi.sub(V3::zero()), c.f_n, ri, inv_j)
        } else {
            (V3::zero(), L::splat(0.0))
        };
        let (force, moment, spring, m) = (c.force.get(), c.moment.get(), c.spring.get(), m.get());
        let (f_n, c_n, c_t, c_r) = (c.f_n.to_array(), c.c_n.to_array(), c.c_t.to_array(), c_r.to_array());
        for l in 0..N {
            each(b * N + l, &ContactForce { force: force[l], moment: moment[l], f_n: f_n[l], spring: spring[l], c_n: c_n[l], c_t: c_t[l] }, (m[l], c_r[l]));
        }
    }
    for (k, t) in touches.iter().enumerate().skip(whole) {
        let i = t.grain as usize;
        let c = fixed_contact(p, g, i, t.partner, t.n, t.xi, g.radius[i], t.mu, None);
        let cf = contact_force(p, g, i, &c, t.eps_old);
        let r = if rolling { rolling_moment(p, g.w[i][0] - c.w_partner, cf.f_n, c.a_r, 1.0 / g.inertia[i], c.inv_j_partner) } else { (DVec3::ZERO, 0.0) };
        each(k, &cf, r);
    }
}
