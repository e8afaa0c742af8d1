//! Small LBM scenes built from TOML text, shared by the LBM tests.
#![allow(dead_code)]

use granflow::config::{load_str, LoadedConfig};
use granflow::lbm::params::LbmParams;
use granflow::lbm::state::Lattice;
use granflow::lbm::step::CpuLbm;

/// A config from TOML text (validated).
pub fn config(text: &str) -> LoadedConfig {
    load_str(text, std::path::Path::new("test.toml"), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The parameters and initial lattice of a config.
pub fn scene(l: &LoadedConfig) -> (LbmParams, Lattice) {
    let p = LbmParams::new(&l.config);
    let (lat, _) = granflow::scene::fluid::build(l, &p).unwrap();
    (p, lat)
}

/// A CPU solver of a config.
pub fn cpu(l: &LoadedConfig) -> CpuLbm {
    let (p, lat) = scene(l);
    CpuLbm::new(p, lat)
}

/// A small 2D free-surface collapse: a block of `w` x `h` cells in a box of `nx` x `nz`
/// cells (dx = 1 mm, dt = 1e-4 s... chosen so that g is large in lattice units).
pub fn collapse(nx: usize, nz: usize, w: usize, h: usize, rheology: &str) -> String {
    let dx = 1.0e-3;
    format!(
        r#"
[solvers]
dem = false
lbm = true
[run]
max_time = 1.0
gravity = [0.0, 0.0, -9.81]
[domain]
size = [{sx}, {dx}, {sz}]
[lbm]
unit_length = {dx}
unit_time = 2.0e-4
unit_density = 1000.0
tau_min = 0.51
tau_max = 2.0
[rheology]
{rheology}
[scene]
kind = "fluid_block"
block_min = [0.0, 0.0, 0.0]
block_max = [{bx}, {dx}, {bz}]
"#,
        sx = nx as f64 * dx,
        sz = nz as f64 * dx,
        bx = w as f64 * dx,
        bz = h as f64 * dx,
    )
}
