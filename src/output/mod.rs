//! Run output: VTK particle files and their `.pvd` collection, CSV time series, summary.

pub mod csv;
pub mod summary;
pub mod vtk;
