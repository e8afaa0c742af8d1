//! CPU reference of the DEM passes, in f64: one module per shader of `shaders/dem/`, with
//! the same name and the same shape (`bin.wgsl` <-> `bin.rs`, ...).

pub mod bin;
pub mod contacts;
pub mod gear_correct;
pub mod gear_lanes;
pub mod gear_predict;
pub mod list_neighbours;
pub mod neighbours;
pub mod contact_lanes;
pub mod pairs;
pub mod sort_grains;
pub mod team;
pub mod verlet_drift;
pub mod verlet_kick;

/// From this many grains the passes run on the rayon pool instead of the team. Measured on
/// 2 cores (`granflow-gpu bench`): on the settled column (1275 grains) one thread 181
/// us/step, two threads on the pool 258-310 us/step, since each parallel stage wakes the
/// other worker; on the 3D channel of configs/large/ the team beats the pool at every size
/// measured: 1884 against 2554 us/step at 10 648 grains, 23 605 against 38 978 at 97 336
/// (docs/large.md). So the pool runs a step only with one thread, or past this bound
/// (never, until a machine measures otherwise).
pub const PARALLEL_MIN: usize = usize::MAX;

/// Whether a pass over `grains` grains runs on the rayon pool (from [`PARALLEL_MIN`]).
#[inline]
#[allow(clippy::absurd_extreme_comparisons)] // the bound is usize::MAX until measured otherwise
pub fn on_pool(grains: usize) -> bool {
    grains >= PARALLEL_MIN
}

/// From this many grains, with two or more threads, the CPU solver steps with a team of
/// threads in lockstep (`team`), below [`PARALLEL_MIN`].
pub const TEAM_MIN: usize = 512;

/// Translational acceleration of a grain of radius [m] and mass [kg] under its contact
/// force [N], gravity and the Stokes drag `3 pi eta d u` (`dem.numerical_viscosity`), with
/// `x1 = dt u`: `a = (F - 3 pi eta d u) / m + g`. Shared by `gear_correct` and
/// `verlet_kick` (WGSL twin: `grain_acceleration` in `shaders/dem/common.wgsl`).
#[inline]
pub fn acceleration(p: &crate::dem::params::DemParams, radius: f64, mass: f64, force: glam::DVec3, x1: glam::DVec3) -> glam::DVec3 {
    let drag = x1 * (p.inv_dt * p.drag * 2.0 * radius);
    (force - drag) / mass + p.gravity
}

/// The implicit factors `1 / (1 + c dt Lambda)` of translation and rotation for the
/// grain's damping rates (`gear::implicit_factor`) with the weights `c` of the integrator,
/// or 1 with `dem.implicit_damping` off.
#[inline]
pub fn damping_factors(p: &crate::dem::params::DemParams, weights: [f64; 2], rates: [f64; 2]) -> (f64, f64) {
    if p.implicit_damping {
        (crate::dem::gear::implicit_factor(weights[0], p.dt, rates[0]), crate::dem::gear::implicit_factor(weights[1], p.dt, rates[1]))
    } else {
        (1.0, 1.0)
    }
}

/// Run `f(first, x, w)` over the grains' Gear values of position and angular velocity in
/// ranges (`x[k]`, `w[k]` of grain `first + k`): all in one on a single thread, in chunks on
/// the thread pool from [`PARALLEL_MIN`] grains. The loop of the passes that run a grain's
/// values through lanes (`gear_predict`, `gear_correct`).
pub fn for_each_range(x: &mut [[glam::DVec3; 6]], w: &mut [[glam::DVec3; 6]], f: impl Fn(usize, &mut [[glam::DVec3; 6]], &mut [[glam::DVec3; 6]]) + Sync + Send) {
    use rayon::prelude::*;
    /// Grains per chunk on the pool.
    const CHUNK: usize = 256;
    if on_pool(x.len()) {
        x.par_chunks_mut(CHUNK).zip(w.par_chunks_mut(CHUNK)).enumerate().for_each(|(c, (x, w))| f(c * CHUNK, x, w));
    } else {
        f(0, x, w);
    }
}

/// Run `f(i, x_i, w_i)` for every grain (its Gear values of position and angular velocity),
/// on the thread pool from [`PARALLEL_MIN`] grains: the loop of the per-grain passes
/// `verlet_drift` and `verlet_kick`.
/// `x` and `w` are `Grains::x` and `Grains::w`, borrowed apart from the grains' other fields
/// so that `f` may read those.
pub fn for_each_grain(x: &mut [[glam::DVec3; 6]], w: &mut [[glam::DVec3; 6]], f: impl Fn(usize, &mut [glam::DVec3; 6], &mut [glam::DVec3; 6]) + Sync + Send) {
    use rayon::prelude::*;
    let body = |(i, (x, w)): (usize, (&mut [glam::DVec3; 6], &mut [glam::DVec3; 6]))| f(i, x, w);
    if on_pool(x.len()) {
        x.par_iter_mut().zip(w.par_iter_mut()).enumerate().for_each(body);
    } else {
        x.iter_mut().zip(w.iter_mut()).enumerate().for_each(body);
    }
}
