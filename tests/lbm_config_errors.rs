//! Bad LBM configs are rejected with the key, the value and the reason (physics.md 2.2:
//! tau above 1/2, Mach number below the limit), before anything runs.

mod common;
use common::has;
use granflow::scene::load_str;
use std::path::Path;

const BASE: &str = include_str!("../configs/column_lbm.toml");

fn err(overrides: &[&str]) -> String {
    common::config_error(BASE, "configs/column_lbm.toml", overrides)
}

#[test]
fn the_bundled_lbm_configs_are_valid() {
    for name in ["column_lbm", "liquid_column", "liquid_column_a2", "obstacle_lbm", "obstacle_lbm_7cm"] {
        let path = format!("{}/configs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        granflow::scene::load(Path::new(&path), &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn tau_min_at_or_below_one_half_is_rejected() {
    has(&err(&["lbm.tau_min=0.5"]), &["lbm.tau_min", "0.5", "above 0.5"]);
    has(&err(&["lbm.tau_max=0.5000001"]), &["lbm.tau_max", "above lbm.tau_min"]);
}

#[test]
fn newtonian_viscosity_implying_tau_below_one_half_is_rejected() {
    has(&err(&["rheology.model=\"newtonian\"", "rheology.viscosity=0"]), &["rheology.viscosity", "= 0", "tau must be above 0.5"]);
    // tau inside (0.5, tau_min): the clamp would silently change the viscosity
    has(&err(&["rheology.model=\"newtonian\"", "rheology.viscosity=1e-4"]), &["rheology.viscosity", "outside [lbm.tau_min, lbm.tau_max]"]);
}

#[test]
fn a_mach_number_above_the_limit_is_rejected() {
    has(&err(&["lbm.unit_time=2e-4"]), &["lbm.unit_time", "0.0002", "Mach", "lbm.mach_limit"]);
}

#[test]
fn boundaries_are_checked() {
    has(&err(&["lbm.boundaries=[7, 7, 4, 7, 7, 7]"]), &["lbm.boundaries[3]", "periodic opposite face"]);
    has(&err(&["lbm.boundaries=[6, 7, 4, 4, 7, 7]"]), &["boundary code 6", "moving wall", "not implemented"]);
    has(&err(&["lbm.boundaries=[\"wal\", 7, 4, 4, 7, 7]"]), &["unknown boundary `wal`"]);
    // the original numeric codes are aliases
    load_str(BASE, Path::new("c.toml"), &["lbm.boundaries=[7, 7, 4, 4, 7, 7]".to_string()]).unwrap();
}

#[test]
fn the_fluid_block_must_lie_in_the_domain() {
    has(&err(&["scene.block_max=[0.5, 0.0024, 0.14]"]), &["scene.block_max[0]", "0.5", "inside the domain"]);
}

#[test]
fn dem_and_lbm_together_and_unimplemented_keys_are_rejected() {
    has(&err(&["solvers.dem=true"]), &["solvers.lbm", "coupling is not implemented"]);
    has(&err(&["lbm.restart_file=\"state.bin\""]), &["lbm.restart_file", "not implemented"]);
    has(&err(&["run.fluid_recycle_interval=0.1"]), &["run.fluid_recycle_interval", "run --resume"]);
    has(&err(&["rheology.modle=\"bingham\""]), &["unknown field `modle`"]);
}

#[test]
fn overburden_pressure_needs_a_pressure_law_and_gravity_along_minus_z() {
    has(&err(&["rheology.pressure=\"overburden\"", "rheology.model=\"bingham\""]), &["rheology.pressure", "overburden", "only the frictional, Voellmy and mu(I) laws"]);
    has(&err(&["rheology.pressure=\"overburden\"", "run.gravity=[-9.81, 0.0, 0.0]"]), &["rheology.pressure", "negative z component"]);
    has(&err(&["rheology.pressure=\"sideways\""]), &["sideways", "density", "overburden", "[rheology]"]);
}
