//! Scene builders: from a config to the initial grains and the fixed geometry
//! (FluidX3D's separation of scene from solver: a new scene is a config plus a builder).

pub mod column;
pub mod fluid;
pub mod obstacle;
pub mod particle_file;

use crate::config::{LoadedConfig, SceneKind};
use crate::dem::geometry::Geometry;
use crate::dem::state::Grains;
use crate::error::Result;

/// Load a config for a scene ([`crate::config::load`]) and run the checks of the solver it
/// switches on: the lattice's units, tau and Mach number (`lbm::params::validate`), the
/// grains' memory (`dem::params::validate`). `run`, `check` and `bench` load this way.
pub fn load(path: &std::path::Path, overrides: &[String]) -> Result<LoadedConfig> {
    solver_checks(crate::config::load(path, overrides)?)
}

/// As [`load`], from text ([`crate::config::load_str`]).
pub fn load_str(text: &str, path: &std::path::Path, overrides: &[String]) -> Result<LoadedConfig> {
    solver_checks(crate::config::load_str(text, path, overrides)?)
}

fn solver_checks(l: LoadedConfig) -> Result<LoadedConfig> {
    let checked = if l.config.solvers.lbm { crate::lbm::params::validate(&l.config) } else { crate::dem::params::validate(&l.config) };
    checked.map_err(|m| crate::error::Error::Config(format!("{}: {m}", l.path.display())))?;
    Ok(l)
}

/// What a scene builder hands the solver.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Initial grains (velocities unscaled: `dt = 0` until a solver takes them).
    pub grains: Grains,
    /// Walls, gate and obstacles.
    pub geom: Geometry,
    /// The grains must settle behind the gate before the run (no stored settled state).
    pub needs_settling: bool,
    /// Where the settled state is stored (column scenes).
    pub prepared_path: Option<std::path::PathBuf>,
}

/// Build the scene of a config (grains from the generator or a particle file).
pub fn build(l: &LoadedConfig) -> Result<Scene> {
    let c = &l.config;
    let mut geom = Geometry::domain_box(c.domain.size, c.domain.walls, c.dem.friction_wall);
    obstacle::add_obstacles(l, &mut geom)?;
    match c.scene.kind {
        SceneKind::Column => column::build(l, geom),
        SceneKind::ParticleFile => {
            let path = l.resolve(c.scene.particle_file.as_ref().expect("validated"));
            let grains = particle_file::read(&path, c.scene.particle_format, c.dem.density, c.scene.translate, c.scene.scale)?;
            particle_file::check_inside(&grains, c.domain.size, &path)?;
            Ok(Scene { grains, geom, needs_settling: false, prepared_path: None })
        }
        SceneKind::FluidBlock => Err(crate::error::Error::Config(
            "scene.kind = fluid_block is an LBM scene: set solvers.lbm = true and solvers.dem = false".into(),
        )),
    }
}
