//! Discrete element method: spheres with linear or Hertzian contacts, Cundall-Strack
//! friction with contact history, rolling resistance, walls and obstacles, cell binning and
//! Gear predictor-corrector integration (physics.md section 1).
//!
//! A step is a list of named stages (see [`step`]): `gear_predict`, `bin`, `contacts` (with
//! the rolling moment when c > 0), `gear_correct`; with Verlet `verlet_drift`, `bin`,
//! `contacts`, `verlet_kick`. Each stage exists twice, as a WGSL shader
//! in `shaders/dem/` and as its f64 CPU twin in [`cpu`]. Both paths find contacts in
//! lists with a skin that `bin` rebuilds only when a grain has moved half the skin: the
//! CPU step in a pair list (each pair once, `cpu::neighbours`), the GPU in per-grain
//! neighbour lists (`list_neighbours`, each pair from both sides).

pub mod checkpoint;
pub mod contact_law;
pub mod cpu;
pub mod gear;
pub mod geometry;
pub mod gpu;
pub mod grid;
pub mod measure;
pub mod params;
pub mod run;
pub mod state;
pub mod verlet;
pub mod step;
