//! Run output: VTK particle files (DEM) and image data (LBM) with their `.pvd`
//! collections, CSV time series, summary.

pub mod atomic;
pub mod csv;
pub mod progress;
pub mod summary;
pub mod vti;
pub mod vtk;
