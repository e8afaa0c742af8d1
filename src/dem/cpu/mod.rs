//! CPU reference of the DEM passes, in f64: one module per shader of `shaders/dem/`, with
//! the same name and the same shape (`bin.wgsl` <-> `bin.rs`, ...).

pub mod bin;
pub mod contacts;
pub mod gear_correct;
pub mod gear_predict;
pub mod rolling;
pub mod verlet_drift;
pub mod verlet_kick;

/// Below this many grains a pass runs on the calling thread: handing a few hundred grains
/// to the thread pool costs more than it saves.
pub const PARALLEL_MIN: usize = 768;
