//! TOML configuration: the schema (serde), one module per section, `--set` overrides,
//! loading and validation. Nothing here depends on a solver: the solvers' own checks
//! (lattice units, memory) run when a scene is loaded (`scene::load`).
//!
//! Every key of the original research code that concerns the DEM has a home here; the
//! mapping is in the README ("Configuration keys"). Unknown keys, wrong types and impossible
//! values are rejected with the file, the key, the value and the reason, before anything
//! runs or is written.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

mod run;
mod domain;
mod dem;
mod scene;
mod obstacles;
mod lbm;
mod rheology;
mod output;
mod load;
mod validate;

pub use run::*;
pub use domain::*;
pub use dem::*;
pub use scene::*;
pub use obstacles::*;
pub use lbm::*;
pub use rheology::*;
pub use output::*;
pub use load::*;
pub use validate::*;

/// The whole scene description of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Time, stopping criteria and output intervals.
    #[serde(default)]
    pub run: RunConfig,
    /// Which solvers run (`demSolve`, `lbSolve`, ...).
    #[serde(default)]
    pub solvers: SolverSwitches,
    /// The computational domain.
    pub domain: DomainConfig,
    /// DEM material and contact parameters.
    #[serde(default)]
    pub dem: DemConfig,
    /// The scene builder: how the initial grains are made.
    pub scene: SceneConfig,
    /// Obstacles in the flow path (`objectFile`, or boxes).
    #[serde(default)]
    pub obstacles: Vec<ObstacleConfig>,
    /// LBM lattice, units, boundaries and free surface (physics.md section 2).
    #[serde(default)]
    pub lbm: LbmConfig,
    /// LBM rheology: the apparent viscosity law (physics.md 2.3).
    #[serde(default)]
    pub rheology: RheologyConfig,
    /// VTK frames: fields, precision, compression, cropping, pieces.
    #[serde(default)]
    pub output: OutputConfig,
}

/// Solver switches of the original code (1 = on). Only what is on runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSwitches {
    /// `demSolve`: run the DEM.
    pub dem: bool,
    /// `lbSolve`: run the LBM.
    pub lbm: bool,
    /// `freeSurfaceSolve`: mass-tracking free surface (off: the box is full of fluid).
    pub free_surface: bool,
    /// `forceFieldsSolve`: body forces (gravity) on.
    pub body_forces: bool,
    /// `turbulenceSolve`: Smagorinsky eddy viscosity added to the rheology.
    pub turbulence: bool,
    /// `coriolisSolve`: rotating frame Coriolis term (not implemented: rejected when true).
    pub coriolis: bool,
    /// `centrifugalSolve`: rotating frame centrifugal term (not implemented: rejected when true).
    pub centrifugal: bool,
}

impl Default for SolverSwitches {
    fn default() -> Self {
        Self { dem: true, lbm: false, free_surface: true, body_forces: true, turbulence: false, coriolis: false, centrifugal: false }
    }
}
