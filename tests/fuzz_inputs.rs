//! A bounded fuzz run of the config and particle-file readers (`common::fuzz`): 1500
//! mutations of each kind must neither panic nor hang. `cargo run --release --example
//! fuzz_inputs -- SECONDS` runs the same fuzzer for longer (README, "Bad input").

#[path = "common/fuzz.rs"]
mod fuzz;

#[test]
fn mutated_configs_and_particle_files_never_panic_or_hang() {
    let dir = tempfile::tempdir().unwrap();
    let (configs, particles) = fuzz::inputs();
    let n = fuzz::run(&configs, &particles, 7, 1500, None, dir.path());
    assert_eq!(n, 1500);
}
