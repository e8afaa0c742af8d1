//! CPU reference of the DEM passes, in f64: one module per shader of `shaders/dem/`, with
//! the same name and the same shape (`bin.wgsl` <-> `bin.rs`, ...).

pub mod bin;
pub mod contacts;
pub mod gear_correct;
pub mod gear_predict;
pub mod rolling;
