//! Bad configs are rejected with the file, the key, the value and the reason.

mod common;
use common::has;
use granflow::scene::load_str;
use std::path::Path;

const BASE: &str = include_str!("../configs/column.toml");

fn err(overrides: &[&str]) -> String {
    common::config_error(BASE, "configs/column.toml", overrides)
}

#[test]
fn the_bundled_config_is_valid() {
    load_str(BASE, Path::new("configs/column.toml"), &[]).unwrap();
}

#[test]
fn negative_stiffness_is_rejected() {
    has(&err(&["dem.linear_stiffness=-3e4"]), &["configs/column.toml", "dem.linear_stiffness", "-30000", "positive"]);
}

#[test]
fn restitution_outside_0_1_is_rejected() {
    has(&err(&["dem.restitution=1.5"]), &["dem.restitution", "1.5", "(0, 1]"]);
    has(&err(&["dem.restitution=0"]), &["dem.restitution", "(0, 1]"]);
}

#[test]
fn critical_ratio_must_be_positive() {
    has(&err(&["dem.critical_ratio=0"]), &["dem.critical_ratio", "= 0", "> 0"]);
    has(&err(&["dem.critical_ratio=-0.01"]), &["dem.critical_ratio", "-0.01"]);
}

#[test]
fn corrector_iterations_must_lie_in_1_to_8() {
    has(&err(&["dem.corrector_iterations=0"]), &["dem.corrector_iterations", "= 0", "1..=8"]);
    has(&err(&["dem.corrector_iterations=9"]), &["dem.corrector_iterations", "9", "force evaluations"]);
}

#[test]
fn grains_outside_the_domain_are_rejected() {
    has(&err(&["scene.rows=200"]), &["scene.rows", "200", "above the domain"]);
    has(&err(&["scene.columns=20"]), &["scene.columns", "20", "through the gate"]);
    has(&err(&["scene.gate_x=0.5"]), &["scene.gate_x", "0.5", "inside the domain"]);
}

#[test]
fn unknown_keys_are_rejected() {
    has(&err(&["dem.stiffnes=3e4"]), &["configs/column.toml", "unknown field `stiffnes`"]);
}

#[test]
fn wrong_types_are_rejected() {
    has(&err(&["dem.static_friction=\"yes\""]), &["configs/column.toml", "static_friction", "bool"]);
    has(&err(&["dem.contact_model=\"spring\""]), &["contact_model", "spring"]);
}

#[test]
fn friction_and_poisson_ranges() {
    has(&err(&["dem.friction_particle=-0.1"]), &["dem.friction_particle", "-0.1", ">= 0"]);
    has(&err(&["dem.contact_model=\"hertzian\"", "dem.poisson=0.7"]), &["dem.poisson", "0.7"]);
}

#[test]
fn overrides_reach_nested_keys_and_bad_overrides_fail() {
    let l = load_str(BASE, Path::new("c.toml"), &["dem.critical_ratio=0.01".into(), "scene.seed=7".into()]).unwrap();
    assert_eq!(l.config.dem.critical_ratio, 0.01);
    assert_eq!(l.config.scene.seed, 7);
    assert!(l.effective_toml.contains("seed = 7"));
    has(&err(&["nokey"]), &["--set nokey", "KEY=VALUE"]);
}

#[test]
fn coupling_and_rotating_frames_are_rejected() {
    has(&err(&["solvers.lbm=true"]), &["solvers.lbm", "coupling is not implemented"]);
    has(&err(&["solvers.coriolis=true"]), &["solvers.coriolis", "not implemented"]);
}
