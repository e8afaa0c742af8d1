//! The free-surface lattice Boltzmann method (D3Q19, BGK, Guo forcing) with a relaxation
//! time per node from a rheology (physics.md section 2).
//!
//! - [`lattice`]: velocities, weights, equilibrium, forcing, strain rate;
//! - [`lanes`]: the numbers of its node formulas, for one node or several at once;
//! - [`rheology`]: Newtonian, Bingham, frictional, Voellmy, mu(I), Smagorinsky;
//! - [`features`]: the parts a scene switches on and the kernel that runs them;
//! - [`params`]: lattice-unit parameters and the config checks (tau, Mach);
//! - [`state`]: cell types, topology, the f64 state;
//! - [`cpu`]: the CPU reference, one function per GPU pass;
//! - [`gpu`]: the WGSL driver;
//! - [`tiles`]: the active tiles a free-surface step visits;
//! - [`storage`]: how the GPU stores the populations (f32, or f16 pairs);
//! - [`step`]: a step as a list of passes, the backend interface;
//! - [`measure`]: H, L, mass, energies from the fields;
//! - [`run`]: the LBM's glue to the run driver;
//! - [`checkpoint`]: the lattice state in a checkpoint.

pub mod checkpoint;
pub mod cpu;
pub mod features;
pub mod gpu;
pub mod lanes;
pub mod lattice;
pub mod measure;
pub mod params;
pub mod rheology;
pub mod run;
pub mod state;
pub mod step;
pub mod storage;
pub mod tiles;
