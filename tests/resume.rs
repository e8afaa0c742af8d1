//! Checkpoint and resume end to end: a run killed with SIGKILL (or stopped with SIGTERM)
//! and continued with `run --resume` ends bit for bit where the uninterrupted run ends on
//! the CPU path (DEM and LBM), within f32 round-off on the GPU path; a resume is refused
//! for a finished run, a changed config and a damaged checkpoint; a killed or failed run
//! leaves only complete files.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use granflow::error::exit_code;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_granflow-gpu")
}

fn config(name: &str) -> String {
    format!("{}/configs/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A 6 x 5 column (30 grains), settled briefly, 1 s of collapse sampled every 2 ms, a
/// checkpoint every 0.1 s of wall time.
fn dem_args(prepared: &Path, out: &Path, backend: &str) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), config("column.toml"), "--backend".into(), backend.into(), "--out".into(), out.display().to_string(), "--quiet".into()];
    for s in [
        "scene.columns=6",
        "scene.rows=5",
        "scene.gate_x=0.018",
        "scene.settle_max_time=0.05",
        "run.max_time=1.0",
        "run.series_interval=0.002",
        "run.particle_output_interval=0.1",
        "run.recycle_interval=0.25",
        "run.checkpoint_interval=0.1",
    ] {
        a.push("--set".into());
        a.push(s.into());
    }
    a.push("--set".into());
    a.push(format!("scene.prepared_dir=\"{}\"", prepared.display()));
    a
}

/// The obstacle scene on a coarse lattice (free surface, obstacle forces, maps).
fn lbm_args(out: &Path, backend: &str, max_time: &str) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), config("obstacle_lbm.toml"), "--backend".into(), backend.into(), "--out".into(), out.display().to_string(), "--quiet".into()];
    for s in [
        "lbm.unit_length=8e-3".to_string(),
        "lbm.unit_time=1e-5".into(),
        format!("run.max_time={max_time}"),
        "run.fluid_output_interval=0.05".into(),
        "run.fluid_2d_interval=0.1".into(),
        "run.series_interval=0.005".into(),
        "run.checkpoint_interval=0.1".into(),
    ] {
        a.push("--set".into());
        a.push(s);
    }
    a
}

fn run_to_end(args: &[String]) {
    let out = Command::new(exe()).args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Start a run, wait until it has written a checkpoint and `rows` more series rows, then
/// kill it (SIGKILL, or SIGTERM when `term`) while it is still running. Returns its exit
/// status.
fn interrupt(args: &[String], out: &Path, rows: usize, term: bool) -> std::process::ExitStatus {
    let mut child: Child = Command::new(exe()).args(args).stderr(std::process::Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    loop {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be interrupted: make it longer");
        let lines = std::fs::read_to_string(out.join("series.csv")).map(|t| t.lines().count()).unwrap_or(0);
        if out.join("checkpoint.bin").exists() && lines > rows {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(300), "no checkpoint after 300 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    if term {
        Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    } else {
        child.kill().unwrap();
    }
    child.wait().unwrap()
}

fn summary(d: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
}

fn rows(d: &Path) -> usize {
    std::fs::read_to_string(d.join("series.csv")).unwrap().lines().count()
}

fn resume(dir: &Path) -> std::process::Output {
    Command::new(exe()).args(["run", "--resume", &dir.display().to_string(), "--quiet"]).output().unwrap()
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = walk(dir).into_iter().map(|p| p.strip_prefix(dir).unwrap().to_path_buf()).collect();
    v.sort();
    v
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        if e.path().is_dir() {
            v.extend(walk(&e.path()));
        } else {
            v.push(e.path());
        }
    }
    v
}

/// Every output file of the two folders has the same bytes, but for the wall-clock
/// figures of the summary and the record of the resume.
fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(fa, fb, "file lists differ");
    for f in &fa {
        let name = f.display().to_string();
        if name == "run.json" || name == "summary.json" {
            continue;
        }
        assert!(std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(), "{name} differs");
    }
    let (mut sa, mut sb) = (summary(a), summary(b));
    for s in [&mut sa, &mut sb] {
        let o = s.as_object_mut().unwrap();
        for k in ["wall_s", "particle_steps_per_s", "mlups", "mlups_fluid", "stage_seconds", "settle_wall_s"] {
            o.remove(k);
        }
        // seconds of writing differ; the frames and bytes written do not
        let f = o.get_mut("frames").and_then(|f| f.as_object_mut()).expect("frames in the summary");
        f.remove("write_s");
        f.remove("slowest_s");
    }
    assert_eq!(sa, sb);
}

#[test]
fn dem_killed_and_resumed_ends_bit_for_bit_where_the_uninterrupted_run_ends() {
    let dir = tempfile::tempdir().unwrap();
    let prepared = dir.path().join("prepared");
    let full = dir.path().join("full");
    run_to_end(&dem_args(&prepared, &full, "cpu"));
    // SIGKILL: the run leaves no chance to clean up
    let part = dir.path().join("killed");
    let status = interrupt(&dem_args(&prepared, &part, "cpu"), &part, 100, false);
    assert!(!status.success());
    let record = std::fs::read_to_string(part.join("run.json")).unwrap();
    assert!(record.contains("\"running\""), "{record}");
    // only complete files under their final names (a write the kill cut short is a
    // temporary file); the resume removes those and the frames the checkpoint does not list
    for f in files(&part).iter().map(|f| f.display().to_string()).filter(|f| !f.ends_with(".tmp")) {
        if f.ends_with(".vtu") || f.ends_with(".pvd") {
            let bytes = std::fs::read(part.join(&f)).unwrap();
            assert!(bytes.ends_with(b"</VTKFile>\n"), "{f} is cut");
            granflow::output::vtk_read::read(&part.join(&f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        }
    }
    let out = resume(&part);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_outputs(&full, &part);
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(part.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["status"], "finished");
    assert_eq!(record["resumed"], 1);
    assert!(!part.join("checkpoint.bin").exists(), "a finished run's checkpoint is removed");
    // a finished run is not resumed again
    let again = resume(&part);
    assert_eq!(again.status.code(), Some(exit_code::CONFIG as i32));
    assert!(String::from_utf8_lossy(&again.stderr).contains("has finished"));
}

#[test]
fn dem_stopped_by_sigterm_writes_a_checkpoint_exits_interrupted_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let prepared = dir.path().join("prepared");
    let full = dir.path().join("full");
    run_to_end(&dem_args(&prepared, &full, "cpu"));
    let part = dir.path().join("term");
    let status = interrupt(&dem_args(&prepared, &part, "cpu"), &part, 150, true);
    assert_eq!(status.code(), Some(exit_code::INTERRUPTED as i32));
    let s = summary(&part);
    assert!(s["stopped"].as_str().unwrap().contains("--resume"), "{s}");
    assert!(std::fs::read_to_string(part.join("run.json")).unwrap().contains("\"interrupted\""));
    let out = resume(&part);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_outputs(&full, &part);
}

#[test]
fn lbm_killed_and_resumed_ends_bit_for_bit_where_the_uninterrupted_run_ends() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    run_to_end(&lbm_args(&full, "cpu", "0.4"));
    let part = dir.path().join("killed");
    interrupt(&lbm_args(&part, "cpu", "0.4"), &part, 20, false);
    let out = resume(&part);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_outputs(&full, &part);
}

#[test]
fn a_resume_is_refused_for_a_changed_config_a_damaged_checkpoint_and_a_folder_without_one() {
    let dir = tempfile::tempdir().unwrap();
    let part = dir.path().join("part");
    interrupt(&lbm_args(&part, "cpu", "2.0"), &part, 3, true);
    // the checkpoint names the config it belongs to
    let cfg = part.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, text.replace("max_time = 2.0", "max_time = 3.0")).unwrap();
    let before = (std::fs::read(part.join("summary.json")).unwrap(), std::fs::read(part.join("run.json")).unwrap(), std::fs::read(part.join("series.csv")).unwrap());
    let out = resume(&part);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(exit_code::CONFIG as i32), "{err}");
    assert!(err.contains("config.toml was changed"), "{err}");
    // a refused resume changes nothing in the folder
    let after = (std::fs::read(part.join("summary.json")).unwrap(), std::fs::read(part.join("run.json")).unwrap(), std::fs::read(part.join("series.csv")).unwrap());
    assert!(before == after, "a refused resume touched the run folder");
    std::fs::write(&cfg, &text).unwrap();
    // a truncated checkpoint
    let ck = part.join("checkpoint.bin");
    let bytes = std::fs::read(&ck).unwrap();
    std::fs::write(&ck, &bytes[..bytes.len() / 2]).unwrap();
    let out = resume(&part);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(exit_code::CONFIG as i32), "{err}");
    assert!(err.contains("truncated"), "{err}");
    assert_eq!(std::fs::read(part.join("summary.json")).unwrap(), before.0, "a refused resume keeps the summary");
    assert!(std::fs::read_to_string(part.join("run.json")).unwrap().contains("\"interrupted\""));
    // another format version
    let mut other = bytes.clone();
    let at = granflow::run::checkpoint::MAGIC.len();
    other[at..at + 4].copy_from_slice(&99u32.to_le_bytes());
    std::fs::write(&ck, &other).unwrap();
    let err = String::from_utf8_lossy(&resume(&part).stderr).to_string();
    assert!(err.contains("format version 99"), "{err}");
    // no checkpoint at all
    std::fs::remove_file(&ck).unwrap();
    let err = String::from_utf8_lossy(&resume(&part).stderr).to_string();
    assert!(err.contains("no checkpoint.bin"), "{err}");
    // not a run folder
    let err = String::from_utf8_lossy(&resume(dir.path()).stderr).to_string();
    assert!(err.contains("not a run folder"), "{err}");
    // a new run into the interrupted folder is refused and points to --resume
    std::fs::write(&ck, &bytes).unwrap();
    let out = Command::new(exe()).args(lbm_args(&part, "cpu", "2.0")).output().unwrap();
    assert_eq!(out.status.code(), Some(exit_code::IO as i32));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
}

/// The GPU path (lavapipe in CI): a killed and resumed run matches the uninterrupted one
/// to f32 round-off (the state is read back and uploaded again; the GPU's summation order
/// is not fixed, so the two runs are not bit-identical to each other anyway).
#[test]
fn gpu_killed_and_resumed_matches_the_uninterrupted_run() {
    if common::gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    run_to_end(&lbm_args(&full, "gpu", "0.1"));
    let part = dir.path().join("killed");
    interrupt(&lbm_args(&part, "gpu", "0.1"), &part, 6, false);
    let out = resume(&part);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (summary(&full), summary(&part));
    assert_eq!(a["steps"], b["steps"]);
    for k in ["H_f", "L_f", "mass_final_kg"] {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        assert!((x - y).abs() <= 1e-5 * x.abs().max(1e-12), "{k}: {x} against {y}");
    }
    assert_eq!(rows(&full), rows(&part), "no series row lost or written twice");
}

/// The DEM on the GPU path: grains (all six Gear values) and the contact table are read
/// back into the checkpoint and uploaded again on resume.
#[test]
fn gpu_dem_killed_and_resumed_matches_the_uninterrupted_run() {
    if common::gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let prepared = dir.path().join("prepared");
    let short = |out: &Path| {
        let mut a = dem_args(&prepared, out, "gpu");
        for s in ["run.max_time=0.02", "run.series_interval=0.001", "run.checkpoint_interval=0.01"] {
            a.push("--set".into());
            a.push(s.into());
        }
        a
    };
    // settle on the CPU path once (the settled state is shared through the cache folder)
    let mut settle = dem_args(&prepared, &dir.path().join("settle"), "cpu");
    settle.extend(["--set".into(), "run.max_time=0.001".into()]);
    run_to_end(&settle);
    let full = dir.path().join("full");
    run_to_end(&short(&full));
    let part = dir.path().join("killed");
    interrupt(&short(&part), &part, 8, false);
    let out = resume(&part);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (summary(&full), summary(&part));
    assert_eq!(a["steps"], b["steps"]);
    let d = a["dt"].as_f64().unwrap();
    for k in ["H_f", "L_f"] {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        // f32 positions (hi + lo) over 1e4 steps: far below a grain diameter (3 mm)
        assert!((x - y).abs() <= 1e-6, "{k}: {x} against {y} (dt {d})");
    }
    assert_eq!(rows(&full), rows(&part), "no series row lost or written twice");
}

/// A box full of fluid (the plain kernel: one population copy in the AA pattern, Guo
/// forcing), walls below and above, an initial shear flow.
const PLAIN_BOX: &str = r#"
[solvers]
dem = false
lbm = true
free_surface = false
body_forces = true
[run]
max_time = 0.3
gravity = [0.5, 0.0, -9.81]
series_interval = 0.002
fluid_output_interval = 0.05
screen_interval = 1.0
checkpoint_interval = 0.05
[domain]
size = [0.024, 0.016, 0.016]
[lbm]
unit_length = 1.0e-3
unit_time = 1.0e-4
unit_density = 1000.0
tau_min = 0.500001
tau_max = 1.8
boundaries = ["periodic", "periodic", "periodic", "periodic", "wall", "wall"]
initial_velocity = [0.02, 0.01, 0.0]
[rheology]
model = "newtonian"
viscosity = 0.001
[scene]
kind = "fluid_block"
block_min = [0.0, 0.0, 0.0]
block_max = [0.024, 0.016, 0.016]
"#;

#[test]
fn the_plain_lbm_kernel_killed_and_resumed_ends_bit_for_bit_where_the_uninterrupted_run_ends() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("box.toml");
    std::fs::write(&cfg, PLAIN_BOX).unwrap();
    let check = Command::new(exe()).args(["check", &cfg.display().to_string()]).output().unwrap();
    assert!(String::from_utf8_lossy(&check.stdout).contains("stream_collide_plain"), "{}", String::from_utf8_lossy(&check.stdout));
    let args = |out: &Path| -> Vec<String> { ["run", &cfg.display().to_string(), "--backend", "cpu", "--out", &out.display().to_string(), "--quiet"].iter().map(|s| s.to_string()).collect() };
    let full = dir.path().join("full");
    run_to_end(&args(&full));
    let part = dir.path().join("killed");
    interrupt(&args(&part), &part, 40, false);
    let out = resume(&part);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_outputs(&full, &part);
}
