//! Run output: VTK frames of the grains (`.vtu`) and of the lattice (`.vti`), written by
//! this program's appended, compressed VTK XML writer, with their `.pvd` collections and a
//! background writer; CSV time series; progress; summary.

pub mod atomic;
pub mod csv;
pub mod figure;
pub mod fluid_vti;
pub mod frames;
pub mod grains_vtu;
pub mod progress;
pub mod pvd;
pub mod summary;
pub mod vtk_read;
pub mod vtk_xml;
