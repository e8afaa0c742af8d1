//! CPU twin of `gear_predict` in `shaders/dem/gear.wgsl`: Gear predictor for every grain.

use glam::DVec3;

use super::contact_lanes::{Lane, LANES};
use super::gear_lanes;
use crate::dem::state::Grains;

/// `gear_predict`: Pascal-triangle Taylor step of positions and angular velocities
/// (`gear::predict`, in lanes: `gear_lanes::predict`).
pub fn gear_predict(grains: &mut Grains) {
    super::for_each_range(&mut grains.x, &mut grains.w, |_, x, w| gear_predict_range(x, w));
}

/// `gear_predict` of the grains whose values are `x` and `w` (a range of them), in AVX2
/// lanes where the processor has them.
pub fn gear_predict_range(x: &mut [[DVec3; 6]], w: &mut [[DVec3; 6]]) {
    #[cfg(target_arch = "x86_64")]
    if super::contact_lanes::avx2() {
        // SAFETY: the processor has AVX2
        return unsafe { predict_avx2(x, w) };
    }
    predict_in::<wide::f64x4>(x, w)
}

/// [`gear_predict_range`] compiled for AVX2.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn predict_avx2(x: &mut [[DVec3; 6]], w: &mut [[DVec3; 6]]) {
    predict_in::<super::contact_lanes::avx::F64x4>(x, w)
}

/// [`gear_predict_range`] in lanes `L` (also the prediction that follows the corrections of
/// `gear_correct_predict`).
#[inline(always)]
pub(crate) fn predict_in<L: Lane<LANES>>(x: &mut [[DVec3; 6]], w: &mut [[DVec3; 6]]) {
    for (x, w) in x.iter_mut().zip(w.iter_mut()) {
        gear_lanes::predict::<L>(x);
        gear_lanes::predict::<L>(w);
    }
}
