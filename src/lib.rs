//! granflow-gpu: granular flows with a discrete element method (DEM) and a free-surface
//! lattice Boltzmann method (LBM) on the GPU through wgpu compute shaders, checked against
//! an f64 CPU reference of every pass.
//!
//! Layout: [`config`] (TOML schema and validation), [`dem`] (the solver: laws, passes, CPU
//! twin, GPU driver), [`lbm`] (lattice, rheologies, kernels chosen by the scene's parts,
//! CPU twins, GPU driver), [`gpu`] (device, shaders, readback), [`scene`] (scene builders and
//! particle files), [`output`] (VTK, CSV, summary, safe writes),
//! [`parallel`] (spinning helper threads for short loops, the spin barrier), [`subnormals`]
//! (subnormal values flushed to zero while the CPU path steps),
//! [`run`] (the run driver both solvers plug into: checkpoints, stop reasons), [`compare`] (speed against accuracy over run folders), [`sweep`] (runs over a grid of
//! settings and seeds, and their error against cost).

pub mod compare;
pub mod config;
pub mod dem;
pub mod error;
pub mod gpu;
pub mod lbm;
pub mod output;
pub mod parallel;
pub mod run;
pub mod scene;
pub mod subnormals;
pub mod sweep;
pub mod units;
