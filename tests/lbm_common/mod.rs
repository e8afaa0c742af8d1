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

/// A 3D box 10 x 6 x 12 mm (dx = 1 mm) full of fluid: periodic in x and y, `faces_z` at
/// z = 0 and the top, driven by `gravity` and an initial velocity along x.
#[allow(dead_code)]
pub fn box_flow(rheology: &str, gravity: [f64; 3], faces_z: [&str; 2], lbm: &str, more: &str) -> String {
    format!(
        r#"
[solvers]
dem = false
lbm = true
free_surface = false
[run]
max_time = 1.0
gravity = [{}, {}, {}]
[domain]
size = [0.010, 0.006, 0.012]
[lbm]
unit_length = 1.0e-3
unit_time = 2.0e-4
unit_density = 1000.0
tau_min = 0.5001
tau_max = 2.0
initial_velocity = [0.02, 0.0, 0.005]
boundaries = ["periodic", "periodic", "periodic", "periodic", "{}", "{}"]
{lbm}
[rheology]
{rheology}
[scene]
kind = "fluid_block"
{more}
"#,
        gravity[0], gravity[1], gravity[2], faces_z[0], faces_z[1]
    )
}

#[allow(dead_code)]
pub const OBSTACLE: &str = "[[obstacles]]\nkind = \"box\"\nname = \"block\"\nmin = [0.003, 0.0, 0.002]\nmax = [0.006, 0.006, 0.005]\n";

/// Scenes for the variants of the general pass, with the parts each switches on:
/// [free surface, rheology, body force, obstacles, regularised].
#[allow(dead_code)]
pub fn variant_cases() -> Vec<(String, [bool; 5])> {
    let fric = "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35";
    // a yield stress below the box's shear stress, so that tau varies from node to node
    let fric_box = "model = \"frictional\"\nviscosity = 0.05\nfriction_coefficient = 1e-3";
    let newt = "model = \"newtonian\"\nviscosity = 0.05";
    let bingham = "model = \"bingham\"\nplastic_viscosity = 0.05\nyield_stress = 0.01";
    // (scene, [free surface, rheology, body force, obstacles, regularised])
    vec![
        (box_flow(fric_box, [5.0, 0.0, -9.81], ["wall", "wall"], "", ""), [false, true, true, false, false]),
        (box_flow(fric_box, [0.0; 3], ["wall", "wall"], "", ""), [false, true, false, false, false]),
        (box_flow(newt, [5.0, 0.0, 0.0], ["wall", "wall"], "", OBSTACLE), [false, false, true, true, false]),
        (box_flow(bingham, [5.0, 0.0, 0.0], ["slip", "wall"], "slip_coefficient = 0.7\ncollision = \"regularized\"\nbulk_relaxation_time = 1.0", ""), [false, true, true, false, true]),
        (box_flow(newt, [0.0; 3], ["wall", "wall"], "collision = \"regularized\"", ""), [false, false, false, false, true]),
        (box_flow(fric_box, [0.0; 3], ["wall", "wall"], "", OBSTACLE), [false, true, false, true, false]),
        // a free-surface block thrown sideways without gravity, and a collapse with an obstacle
        (
            collapse(40, 30, 16, 20, newt).replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, 0.0]").replace("[lbm]\n", "[lbm]\ninitial_velocity = [0.05, 0.0, 0.02]\n"),
            [true, false, false, false, false],
        ),
        (collapse(40, 30, 10, 20, fric) + "\n" + &OBSTACLE.replace("0.003, 0.0, 0.002", "0.015, 0.0, 0.0").replace("0.006, 0.006, 0.005", "0.018, 0.001, 0.004"), [true, true, true, true, false]),
    ]
}
