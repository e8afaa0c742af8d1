//! CPU reference of the DEM passes, in f64: one module per shader of `shaders/dem/`, with
//! the same name and the same shape (`bin.wgsl` <-> `bin.rs`, ...).

pub mod bin;
pub mod contacts;
pub mod gear_correct;
pub mod gear_predict;
pub mod neighbours;
pub mod pairs;
pub mod team;
pub mod verlet_drift;
pub mod verlet_kick;

/// Below this many grains a pass runs on the calling thread. Measured on the settled
/// column (1275 grains, 2 cores, `granflow-gpu bench`): one thread 181 us/step, two threads
/// 258-310 us/step, since each parallel stage wakes the other worker and the two cores slow
/// each other (two single-thread runs side by side: 214 -> 300 us/step each).
pub const PARALLEL_MIN: usize = 8192;

/// From this many grains, with two or more threads, the CPU solver steps with a team of
/// threads in lockstep (`team`) below [`PARALLEL_MIN`].
pub const TEAM_MIN: usize = 512;
