//! The bad-input corpus: configs, particle files, obstacle files and command lines that
//! must be refused before any work starts, each with the message it must produce (the
//! key or file and line, the value where there is one, and the reason). No input may be
//! accepted, crash or hang.

mod common;

use std::path::Path;
use std::process::Command;

use granflow::error::exit_code;

const DEM: &str = include_str!("../configs/column.toml");
const LBM: &str = include_str!("../configs/column_lbm.toml");

/// The message of loading `base` with `overrides` and building its scene (`check` does the
/// same); panics when the input is accepted.
fn refused(base: &str, overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.toml");
    let loaded = granflow::scene::load_str(base, &path, &o);
    let result = loaded.and_then(|l| if l.config.solvers.lbm { Ok(()) } else { granflow::dem::run::derive(&l).map(|_| ()) });
    match result {
        Ok(()) => panic!("{overrides:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

/// (overrides on the DEM column, parts the message must contain)
const DEM_CASES: &[(&[&str], &[&str])] = &[
    (&["scene.translate=[nan, 0, 0]"], &["scene.translate[0]", "NaN", "finite"]),
    (&["dem.tangential_stiffness_ratio=inf"], &["dem.tangential_stiffness_ratio", "inf", "finite"]),
    (&["run.series_interval=inf"], &["run.series_interval", "inf", "finite"]),
    (&["run.max_time=-inf"], &["run.max_time", "-inf", "finite"]),
    (&["run.gravity=[0, 0, nan]"], &["run.gravity[2]", "NaN"]),
    (&["domain.size=[0.35, 0.0024, 0.335, 1.0]"], &["domain.size", "4 elements", "expected 3"]),
    (&["domain.size=[0.35, 0.0024]"], &["domain.size", "invalid length 2", "length 3"]),
    (&["domain.walls=[true, true]"], &["domain.walls"]),
    (&["domain.size=[0.35, 0.0024, -1]"], &["domain.size[2]", "-1", "positive"]),
    (&["domain.size=[0, 0.0024, 0.335]"], &["domain.size[0]", "positive"]),
    (&["dem.density=0"], &["dem.density", "positive"]),
    (&["dem.density=-3750"], &["dem.density", "-3750", "positive"]),
    (&["dem.linear_stiffness=0"], &["dem.linear_stiffness", "positive"]),
    (&["dem.contact_model=\"hertzian\"", "dem.young_modulus=-1"], &["dem.young_modulus", "positive"]),
    (&["dem.contact_model=\"hertzian\"", "dem.poisson=0.5"], &["dem.poisson", "(-1, 0.5)"]),
    (&["dem.restitution=1.01"], &["dem.restitution", "1.01", "(0, 1]"]),
    (&["dem.restitution=-0.1"], &["dem.restitution", "(0, 1]"]),
    (&["dem.tangential_damping=-1"], &["dem.tangential_damping", ">= 0"]),
    (&["dem.friction_particle=-0.35"], &["dem.friction_particle", ">= 0"]),
    (&["dem.friction_wall=-1"], &["dem.friction_wall", ">= 0"]),
    (&["dem.rolling_coefficient=-0.02"], &["dem.rolling_coefficient", ">= 0"]),
    (&["dem.tangential_stiffness_ratio=0"], &["dem.tangential_stiffness_ratio", "positive"]),
    (&["dem.dynamic_friction_ratio=1.5"], &["dem.dynamic_friction_ratio", "(0, 1]"]),
    (&["dem.critical_ratio=0.6"], &["dem.critical_ratio", "0.6", "<= 0.5"]),
    (&["dem.critical_ratio=-0.03"], &["dem.critical_ratio", "> 0"]),
    (&["dem.max_contacts=2"], &["dem.max_contacts", "4..=64"]),
    (&["dem.corrector_iterations=0"], &["dem.corrector_iterations", "1..=8"]),
    (&["dem.integrator=\"euler\""], &["integrator", "euler"]),
    (&["dem.contact_model=\"spring\""], &["contact_model", "spring"]),
    (&["dem.static_friction=1"], &["static_friction", "bool"]),
    (&["dem.numerical_viscosity=-1"], &["dem.numerical_viscosity", ">= 0"]),
    (&["run.max_time=0"], &["run.max_time", "never end"]),
    (&["run.series_interval=0"], &["run.series_interval", "positive"]),
    (&["run.screen_interval=-1"], &["run.screen_interval", ">= 0"]),
    (&["run.particle_output_interval=-0.1"], &["run.particle_output_interval", ">= 0"]),
    (&["run.rest_energy_ratio=0"], &["run.rest_energy_ratio", "positive"]),
    (&["run.energy_growth_tolerance=0"], &["run.energy_growth_tolerance", "positive"]),
    (&["run.steps_per_submit=0"], &["run.steps_per_submit", ">= 1"]),
    (&["run.checkpoint_interval=-1"], &["run.checkpoint_interval", ">= 0"]),
    (&["run.max_steps=-5"], &["max_steps"]),
    (&["scene.diameter=0"], &["scene.diameter", "positive"]),
    (&["scene.diameter_spread=1"], &["scene.diameter_spread", "[0, 1)"]),
    (&["scene.spacing_factor=0.9"], &["scene.spacing_factor", "overlapping"]),
    (&["scene.columns=0"], &["scene.columns", "at least one column"]),
    (&["scene.columns=100000", "scene.rows=100000", "scene.gate_x=1e8", "domain.size=[1e9, 0.0024, 1e9]"], &["scene.columns", "host memory", "at most about"]),
    (&["scene.rows=1000"], &["scene.rows", "above the domain"]),
    (&["scene.gate_x=-0.01"], &["scene.gate_x", "inside the domain"]),
    (&["scene.jitter_y=0.01"], &["scene.jitter_y", "do not fit"]),
    (&["scene.settle_max_time=0"], &["scene.settle_max_time", "positive"]),
    (&["scene.settle_max_time=-1"], &["scene.settle_max_time", "positive"]),
    (&["scene.settle_energy_ratio=0"], &["scene.settle_energy_ratio", "positive"]),
    (&["scene.settle_critical_ratio=0.7"], &["scene.settle_critical_ratio", "[0, 0.5]"]),
    (&["scene.settle_stiffness_scale=0"], &["scene.settle_stiffness_scale", "(0, 1]"]),
    (&["scene.settle_stiffness_scale=1.5"], &["scene.settle_stiffness_scale", "(0, 1]"]),
    (&["scene.kind=\"particle_file\""], &["scene.particle_file", "needs a file"]),
    (&["scene.kind=\"tower\""], &["kind", "tower"]),
    (&["scene.kind=\"fluid_block\""], &["fluid_block", "solvers.lbm"]),
    (&["scene.scale=0"], &["scene.scale", "positive"]),
    (&["solvers.dem=false"], &["solvers.dem", "nothing would run"]),
    (&["solvers.lbm=true"], &["solvers.lbm", "coupling is not implemented"]),
    (&["solvers.coriolis=true"], &["solvers.coriolis", "not implemented"]),
    (&["solvers.centrifugal=true"], &["solvers.centrifugal", "not implemented"]),
    (&["dem.stiffnes=3e4"], &["unknown field `stiffnes`"]),
    (&["nosection.key=1"], &["unknown field `nosection`"]),
    (&["dem"], &["--set dem", "KEY=VALUE"]),
    (&["dem..density=1"], &["bad key"]),
    (&["dem.density.x=1"], &["dem.density", "not a section"]),
    (&["obstacles=[{kind = \"box\", name = \"b\", min = [0.1, 0, 0], max = [0.05, 0.0024, 0.02]}]"], &["obstacles[0].max[0]", "larger than min"]),
    (&["obstacles=[{kind = \"box\", name = \"b\", min = [0.1, 0, 0], max = [0.2, 0.0024, 0.02], friction = -1.0}]"], &["obstacles[0].friction", ">= 0"]),
    (&["obstacles=[{kind = \"box\", name = \"b\", min = [nan, 0, 0], max = [0.2, 0.0024, 0.02]}]"], &["obstacles[0].min[0]", "NaN"]),
    (&["obstacles=[{kind = \"box\", name = \"b\", min = [0.1, 0, 0, 0], max = [0.2, 0.0024, 0.02]}]"], &["obstacles", "invalid length 4", "expected 3"]),
    (&["obstacles=[{kind = \"spheres\", name = \"s\", file = \"does-not-exist.txt\"}]"], &["obstacle file", "does-not-exist.txt"]),
];

/// (overrides on the LBM column, parts the message must contain)
const LBM_CASES: &[(&[&str], &[&str])] = &[
    (&["lbm.initial_velocity=[nan, 0, 0]"], &["lbm.initial_velocity[0]", "NaN", "finite"]),
    (&["lbm.unit_length=0"], &["lbm.unit_length"]),
    (&["lbm.unit_length=-1e-3"], &["lbm.unit_length"]),
    (&["lbm.unit_time=0"], &["lbm.unit_time"]),
    (&["lbm.unit_length=1e-5"], &["lbm.unit_length", "nodes"]),
    (&["lbm.unit_length=1e-4"], &["lbm.unit_length"]),
    (&["lbm.unit_time=2e-4"], &["lbm.unit_time", "Mach", "lbm.mach_limit"]),
    (&["lbm.tau_min=0.5"], &["lbm.tau_min", "above 0.5"]),
    (&["lbm.tau_max=0.4"], &["lbm.tau_max"]),
    (&["lbm.boundaries=[\"wall\", \"wall\", \"periodic\", \"wall\", \"wall\", \"wall\"]"], &["lbm.boundaries[3]", "periodic"]),
    (&["lbm.boundaries=[\"wall\", \"wall\"]"], &["lbm.boundaries"]),
    (&["lbm.boundaries=[\"wall\", \"wall\", \"periodic\", \"periodic\", \"wall\", \"lava\"]"], &["lava"]),
    (&["lbm.collision=\"mrt\""], &["collision", "mrt"]),
    (&["rheology.model=\"newtonian\"", "rheology.viscosity=0"], &["rheology.viscosity", "tau must be above 0.5"]),
    (&["rheology.model=\"newtonian\"", "rheology.viscosity=-1"], &["rheology.viscosity", ">= 0"]),
    (&["rheology.model=\"bingham\"", "rheology.yield_stress=-5"], &["rheology.yield_stress", ">= 0"]),
    (&["rheology.friction_coefficient=-0.35"], &["rheology.friction_coefficient", ">= 0"]),
    (&["rheology.model=\"voellmy\"", "rheology.voellmy_constant=0"], &["rheology.voellmy_constant", "positive"]),
    (&["rheology.model=\"mu_i\"", "rheology.mu_s=0.5", "rheology.mu_2=0.3"], &["rheology.mu_2", "mu_s"]),
    (&["rheology.model=\"mu_i\"", "rheology.i_0=0"], &["rheology.i_0", "positive"]),
    (&["rheology.model=\"plastic\""], &["model", "plastic"]),
    (&["scene.block_min=[-0.01, 0, 0]"], &["scene.block_min[0]", "-0.01", "inside the domain"]),
    (&["scene.block_max=[0.035, 0.0024, 1.0]"], &["scene.block_max[2]", "inside the domain"]),
    (&["scene.block_max=[0.0, 0.0024, 0.14]"], &["scene.block_max[0]", "above scene.block_min[0]"]),
    (&["scene.block_max=[0.035, 0.0024, inf]"], &["scene.block_max[2]", "inf", "finite"]),
    (&["run.fluid_output_interval=-1"], &["run.fluid_output_interval"]),
    (&["run.fluid_lagrangian_interval=0.1"], &["run.fluid_lagrangian_interval"]),
];

#[test]
fn every_bad_config_is_refused_with_its_message() {
    let mut failures = Vec::new();
    let mut n = 0;
    for (base, name, cases) in [(DEM, "column.toml", DEM_CASES), (LBM, "column_lbm.toml", LBM_CASES)] {
        for (overrides, parts) in cases {
            n += 1;
            let r = std::panic::catch_unwind(|| refused(base, overrides));
            match r {
                Err(_) => failures.push(format!("{name} {overrides:?}: accepted or panicked")),
                Ok(msg) => {
                    let missing: Vec<&&str> = parts.iter().filter(|p| !msg.contains(**p)).collect();
                    if !missing.is_empty() {
                        failures.push(format!("{name} {overrides:?}: message `{msg}` lacks {missing:?}"));
                    }
                }
            }
        }
    }
    assert!(n >= 90, "{n} config cases");
    assert!(failures.is_empty(), "{} of {n} cases:\n{}", failures.len(), failures.join("\n"));
}

/// (config text, parts the message must contain): syntax errors with line and column.
const TEXT_CASES: &[(&str, &[&str])] = &[
    ("[run]\nmax_time = 2\n[domain]\nsize = [0.1, 0.1\n", &["line 4", "column", "size = [0.1, 0.1", "[domain]"]),
    ("[run]\nmax_time = = 2\n", &["line 2", "column"]),
    ("[run\nmax_time = 2\n", &["line 1"]),
    ("[run]\nmax_time = 2\nmax_time = 3\n", &["line 3", "duplicate"]),
    ("[run]\nmax_time = \"two\"\n[domain]\nsize = [0.35, 0.0024, 0.335]\n[scene]\nkind = \"column\"\n", &["line 2", "max_time", "[run]"]),
    ("[run]\nfoo = 1\n[domain]\nsize = [0.35, 0.0024, 0.335]\n[scene]\nkind = \"column\"\n", &["unknown field `foo`", "line 2", "[run]"]),
    ("[domain]\nsize = [0.35, 0.0024, 0.335]\n", &["missing field `scene`"]),
    ("", &["missing field"]),
    ("\u{0}\u{1}garbage", &["line 1"]),
];

#[test]
fn toml_errors_name_the_line_and_column() {
    for (text, parts) in TEXT_CASES {
        let msg = match granflow::scene::load_str(text, Path::new("bad.toml"), &[]) {
            Ok(_) => panic!("{text:?} was accepted"),
            Err(e) => e.to_string(),
        };
        common::has(&msg, parts);
        assert!(msg.contains("bad.toml"), "{msg}");
    }
}

/// (particle file text, parts the message must contain)
const PARTICLE_CASES: &[(&str, &[&str])] = &[
    ("", &["empty file"]),
    ("# granflow particles v1\n0\n", &["0 grains"]),
    ("# granflow particles v1\nthree\n", &[":2:", "number of grains", "three"]),
    ("# granflow particles v1\n1\n0.001 nan 0.001 0.001 0 0 0 0 0 0\n", &[":3:", "grain 0", "x = NaN", "finite"]),
    ("# granflow particles v1\n1\n0.001 0.01 0.001 inf 0 0 0 0 0 0\n", &[":3:", "grain 0", "z = inf"]),
    ("# granflow particles v1\n1\n0.001 0.01 0.001 0.01 0 0 0 0 0 -inf\n", &["grain 0", "wz = -inf"]),
    ("# granflow particles v1\n1\n0.001 0.01 0.001 0.01 0 0 0 0 0\n", &[":3:", "at least 10 columns", "found 9"]),
    ("# granflow particles v1\n1\n0.001 0.01 abc 0.01 0 0 0 0 0 0\n", &[":3:", "y = `abc`", "not a number"]),
    ("# granflow particles v1\n1\n-0.001 0.01 0.001 0.01 0 0 0 0 0 0\n", &[":3:", "radius must be positive"]),
    ("# granflow particles v1\n1\n0 0.01 0.001 0.01 0 0 0 0 0 0\n", &["radius must be positive"]),
    ("# granflow particles v1\n2\n0.001 0.01 0.001 0.01 0 0 0 0 0 0\n", &["header says 2 grains, found 1"]),
    ("# granflow particles v1\n1\n0.001 0.01 0.001 0.01 0 0 0 0 0 0\n0.001 0.02 0.001 0.01 0 0 0 0 0 0\n", &[":4:", "more grains than the 1"]),
    ("# granflow particles v1\n2\n0.001 0.01 0.0012 0.01 0 0 0 0 0 0\n0.001 0.0105 0.0012 0.01 0 0 0 0 0 0\n", &["grains 0 (line 3) and 1 (line 4) overlap", "150%"]),
    ("# granflow particles v1\n1\n0.001 0.5 0.001 0.01 0 0 0 0 0 0\n", &["grain 0", "outside the domain"]),
    ("# granflow particles v1\n1\n0.001 0.01 0.001 -0.01 0 0 0 0 0 0\n", &["grain 0", "outside the domain"]),
    ("1\n0 1 0.001 0.01 0.001 0.01 0 0 0 0 0\n", &[":2:", "at least 12 columns"]),
    ("1\n0 1 0.001 0.01 0.001 nan 0 0 0 0 0 0 1 0 0 0\n", &[":2:", "grain 0", "z = NaN"]),
];

#[test]
fn every_bad_particle_file_is_refused_with_file_line_grain_and_column() {
    let dir = tempfile::tempdir().unwrap();
    for (k, (text, parts)) in PARTICLE_CASES.iter().enumerate() {
        let file = dir.path().join(format!("case{k}.particles"));
        std::fs::write(&file, text).unwrap();
        let set = format!("scene.particle_file=\"{}\"", file.display());
        let msg = refused(DEM, &["scene.kind=\"particle_file\"", &set]);
        common::has(&msg, parts);
        assert!(msg.contains(&format!("case{k}.particles")), "the file is named: {msg}");
    }
}

/// (obstacle sphere file text, parts the message must contain)
const OBSTACLE_CASES: &[(&str, &[&str])] = &[
    ("0.1 0.001 0.01\n", &[":1:", "x y z r"]),
    ("0.1 0.001 0.01 -0.002\n", &[":1:", "r > 0"]),
    ("0.1 0.001 0.01 nan\n", &[":1:", "r > 0"]),
    ("0.1 inf 0.01 0.002\n", &[":1:", "inf", "finite"]),
    ("# only a comment\n", &["no spheres"]),
    ("0.1 0.001 zero 0.002\n", &[":1:"]),
];

#[test]
fn every_bad_obstacle_file_is_refused_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    for (k, (text, parts)) in OBSTACLE_CASES.iter().enumerate() {
        let file = dir.path().join(format!("spheres{k}.txt"));
        std::fs::write(&file, text).unwrap();
        let set = format!("obstacles=[{{kind = \"spheres\", name = \"s\", file = \"{}\"}}]", file.display());
        let msg = refused(DEM, &[&set]);
        common::has(&msg, parts);
        assert!(msg.contains(&format!("spheres{k}.txt")), "{msg}");
    }
}

/// (command line, exit status, parts of stderr)
fn command_cases(dir: &Path) -> Vec<(Vec<String>, u8, Vec<&'static str>)> {
    let cfg = format!("{}/configs/column.toml", env!("CARGO_MANIFEST_DIR"));
    let full = dir.join("full");
    std::fs::create_dir_all(&full).unwrap();
    std::fs::write(full.join("keep.txt"), "keep").unwrap();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<String>>();
    vec![
        (s(&["run"]), exit_code::USAGE, vec!["CONFIG"]),
        (s(&["run", "no-such-config.toml"]), exit_code::CONFIG, vec!["no-such-config.toml", "no such config", "./configs/"]),
        (s(&["run", &cfg, "--backend", "fpga"]), exit_code::USAGE, vec!["fpga"]),
        (s(&["run", &cfg, "--resume", "x"]), exit_code::USAGE, vec!["--resume"]),
        (s(&["run", "--resume", &dir.display().to_string()]), exit_code::CONFIG, vec!["not a run folder"]),
        (s(&["run", &cfg, "--out", &full.display().to_string(), "--backend", "cpu"]), exit_code::IO, vec!["not empty", "nothing was overwritten"]),
        (s(&["run", &cfg, "--set", "dem.restitution=2", "--out", &dir.join("new").display().to_string()]), exit_code::CONFIG, vec!["dem.restitution"]),
        (s(&["run", &cfg, "--set", "=1"]), exit_code::CONFIG, vec!["bad key"]),
        (s(&["check", &cfg, "--set", "run.max_time=nan"]), exit_code::CONFIG, vec!["run.max_time", "NaN"]),
        (s(&["check", &cfg, "--set", "dem.critical_ratio"]), exit_code::CONFIG, vec!["KEY=VALUE"]),
        (s(&["bench", &cfg, "--steps", "-1"]), exit_code::USAGE, vec!["-1"]),
        (s(&["compare"]), exit_code::USAGE, vec!["RUNS"]),
        (s(&["compare", &dir.display().to_string()]), exit_code::CONFIG, vec!["summary.json"]),
        (s(&["frobnicate"]), exit_code::USAGE, vec!["frobnicate"]),
        (s(&["run", &cfg, "--out", "/proc/granflow-cannot-write-here", "--backend", "cpu", "--set", "scene.settle_max_time=0.01", "--set", "run.max_time=0.001"]), exit_code::IO, vec!["/proc/granflow-cannot-write-here"]),
    ]
}

#[test]
fn every_bad_command_line_exits_with_its_status_and_message() {
    let dir = tempfile::tempdir().unwrap();
    for (args, code, parts) in command_cases(dir.path()) {
        let out = Command::new(env!("CARGO_BIN_EXE_granflow-gpu")).args(&args).current_dir(dir.path()).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code as i32), "{args:?}: {err}");
        common::has(&err, &parts);
    }
    assert_eq!(std::fs::read_to_string(dir.path().join("full/keep.txt")).unwrap(), "keep");
    assert!(!dir.path().join("new").exists(), "a refused config writes nothing");
}
