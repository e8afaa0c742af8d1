//! `granflow-gpu sweep`: a grid of two settings times two seeds of a small column runs in
//! parallel, writes one CSV row per run and a table per setting against the finest one;
//! a second call skips the finished runs; a bad sweep file is refused before any run.

use std::process::Command;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_granflow-gpu")
}

const SWEEP: &str = r#"
base = "column.toml"
backend = "cpu"
outputs = ["H_f", "L_f", "t_stop"]
seeds = [1, 2]
[set]
"scene.columns" = 6
"scene.rows" = 5
"scene.gate_x" = 0.018
"scene.settle_max_time" = 0.05
"run.max_time" = 0.2
"run.particle_output_interval" = 0.0
[grid]
"dem.critical_ratio" = [0.02, 0.05]
"#;

#[test]
fn a_sweep_runs_its_grid_times_its_seeds_and_skips_finished_runs_when_called_again() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("small.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let out = dir.path().join("sweep");
    let call = || Command::new(exe()).args(["sweep", &file.display().to_string(), "--jobs", "2", "--out", &out.display().to_string()]).current_dir(dir.path()).output().unwrap();
    let first = call();
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{err}");
    assert!(err.contains("4 runs, 4 to do, 2 at a time"), "{err}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "run,dem.critical_ratio,seed,status,wall_s,steps_per_simulated_s,H_f,L_f,t_stop");
    assert_eq!(lines.len(), 5, "{csv}");
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 9, "{l}");
        assert_eq!(f[3], "finished", "{l}");
        assert!(f[6].parse::<f64>().unwrap() > 0.0, "H_f of {l}");
    }
    // each run's summary is the run folder's own
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("runs/critical_ratio=0.05+seed=2/summary.json")).unwrap()).unwrap();
    assert_eq!(s["seed"], 2);
    assert_eq!(s["critical_ratio"], 0.05);
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(md.contains("Finest setting (most steps per simulated second): `dem.critical_ratio=0.02`"), "{md}");
    assert!(md.contains("| `dem.critical_ratio=0.05` | 2 |"), "{md}");
    assert!(std::fs::read_to_string(out.join("sweep.svg")).unwrap().contains("<svg"));
    assert!(std::fs::read_to_string(out.join("sweep_outputs.svg")).unwrap().contains("dem.critical_ratio"));
    let second = call();
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(second.status.success() && err.contains("4 runs, 0 to do"), "{err}");
}

#[test]
fn a_bad_sweep_file_is_refused_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    for (text, part) in [
        (SWEEP.replace("[0.02, 0.05]", "[0.02, 0.9]"), "dem.critical_ratio"),
        (SWEEP.replace("[0.02, 0.05]", "[]"), "non-empty array"),
        (SWEEP.replace("backend = \"cpu\"", "backend = \"tpu\""), "tpu"),
        (SWEEP.replace("column.toml", "nothing.toml"), "nothing.toml"),
    ] {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, &text).unwrap();
        let out = Command::new(exe()).args(["sweep", &file.display().to_string(), "--out", &dir.path().join("s").display().to_string()]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(granflow::error::exit_code::CONFIG as i32), "{err}");
        assert!(err.contains(part), "{err}");
        assert!(!dir.path().join("s").exists());
    }
}

#[test]
fn the_shipped_sweeps_name_valid_runs() {
    for (name, runs) in [("column_verlet", 12), ("column_verlet_3cr", 9), ("column_gear", 12), ("column_lbm", 3)] {
        let file = format!("{}/configs/sweeps/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let out = Command::new(exe()).args(["sweep", &file, "--list"]).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(text.lines().filter(|l| l.contains(": --set")).count(), runs, "{name}:\n{text}");
    }
}
