//! CPU twin of `gear_correct` and `gear_correct_predict` in `shaders/dem/gear.wgsl`: Gear
//! corrector for every grain, alone or followed by the next step's prediction.

use glam::DVec3;

use super::contact_lanes::{Lane, LANES};
use super::gear_lanes;
use crate::dem::gear;
use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};

/// `gear_correct`: `a = F/m + g - 3 pi eta d u / m`, `w' = M / J`, then the second-order
/// corrector on positions and the first-order corrector on angular velocities; with
/// `dem.implicit_damping` each `Delta` is scaled by `gear::implicit_factor` of the grain's
/// damping rates.
pub fn gear_correct(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let Grains { radius, mass, inertia, x, w, .. } = grains;
    let g = GrainConstants { radius, mass, inertia };
    super::for_each_range(x, w, |first, x, w| gear_correct_range(p, g, f, first, x, w, false));
}

/// `gear_correct_predict`: [`gear_correct`] of one step, then `gear_predict` of the next
/// (what the GPU runs between two steps of one submission, grain by grain; here the
/// predictions follow the corrections of a range, [`gear_correct_range`]).
pub fn gear_correct_predict(p: &DemParams, grains: &mut Grains, f: &GrainForces) {
    let Grains { radius, mass, inertia, x, w, .. } = grains;
    let g = GrainConstants { radius, mass, inertia };
    super::for_each_range(x, w, |first, x, w| gear_correct_range(p, g, f, first, x, w, true));
}

/// The grains' radii [m], masses [kg] and moments of inertia [kg m^2], by grain.
#[derive(Clone, Copy)]
pub struct GrainConstants<'a> {
    /// Radius [m].
    pub radius: &'a [f64],
    /// Mass [kg].
    pub mass: &'a [f64],
    /// Moment of inertia [kg m^2].
    pub inertia: &'a [f64],
}

/// `gear_correct` of grains `first .. first + x.len()` (their values `x` and `w`), each
/// followed by the next step's prediction with `predict_next` (`gear_correct_predict`); in
/// AVX2 lanes where the processor has them (`gear_lanes`: the same bits either way).
#[allow(clippy::too_many_arguments)]
pub fn gear_correct_range(p: &DemParams, g: GrainConstants, f: &GrainForces, first: usize, x: &mut [[DVec3; 6]], w: &mut [[DVec3; 6]], predict_next: bool) {
    #[cfg(target_arch = "x86_64")]
    if super::contact_lanes::avx2() {
        // SAFETY: the processor has AVX2
        return unsafe { correct_avx2(p, g, f, first, x, w, predict_next) };
    }
    correct_in::<wide::f64x4>(p, g, f, first, x, w, predict_next)
}

/// [`gear_correct_range`] compiled for AVX2.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn correct_avx2(p: &DemParams, g: GrainConstants, f: &GrainForces, first: usize, x: &mut [[DVec3; 6]], w: &mut [[DVec3; 6]], predict_next: bool) {
    correct_in::<super::contact_lanes::avx::F64x4>(p, g, f, first, x, w, predict_next)
}

/// [`gear_correct_range`] in lanes `L`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn correct_in<L: Lane<LANES>>(p: &DemParams, g: GrainConstants, f: &GrainForces, first: usize, x: &mut [[DVec3; 6]], w: &mut [[DVec3; 6]], predict_next: bool) {
    let cx = gear::second_coefficients(p.gear_c0);
    for (o, (x, w)) in x.iter_mut().zip(w.iter_mut()).enumerate() {
        let i = first + o;
        let (dx, dw) = gear_correct_deltas(p, g.radius[i], g.mass[i], g.inertia[i], f, i, x, w);
        // `gear::correct_second_damped` and `gear::correct_first_damped`, value by value
        gear_lanes::update::<L>(x, dx, &cx);
        gear_lanes::update::<L>(w, dw, &gear::GEAR1_C);
    }
    // the prediction in a loop of its own: its loads straddle the update's stores, which a
    // processor hands on from store to load only when one store holds the whole load, so
    // grain by grain each would wait for the stores to reach the cache
    if predict_next {
        super::gear_predict::predict_in::<L>(x, w);
    }
}

/// The correctors' Deltas of grain i (radius [m], mass [kg], moment of inertia [kg m^2]):
/// `gear::second_delta` of `a = F/m + g - 3 pi eta d u / m` and `gear::first_delta` of
/// `w' = M / J`, each scaled by its implicit factor with `dem.implicit_damping`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn gear_correct_deltas(p: &DemParams, radius: f64, mass: f64, inertia: f64, f: &GrainForces, i: usize, x: &[DVec3; 6], w: &[DVec3; 6]) -> (DVec3, DVec3) {
    let a = super::acceleration(p, radius, mass, f.force[i], x[1]);
    let (fv, fw) = super::damping_factors(p, [gear::IMPLICIT_WEIGHT_VELOCITY, gear::IMPLICIT_WEIGHT_ANGULAR], f.damping[i]);
    (gear::second_delta(x[2], a, p.dt, fv), gear::first_delta(w[1], f.torque[i] / inertia, p.dt, fw))
}
