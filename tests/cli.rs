//! The command line end to end: `check`, a short `run` on both backends, a diverging run
//! that stops with its cause, a bad config that writes nothing.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_granflow-gpu")
}

/// A 4 x 3 column (12 grains) that settles for 0.02 s and runs 0.02 s.
fn small_config(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/column.toml")).unwrap();
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn small_sets(dir: &Path) -> Vec<String> {
    common::small_column_sets(dir)
}

fn run(args: &[String]) -> std::process::Output {
    Command::new(exe()).args(args).output().unwrap()
}

fn with_sets(mut a: Vec<String>, sets: &[String]) -> Vec<String> {
    for s in sets {
        a.push("--set".into());
        a.push(s.clone());
    }
    a
}

#[test]
fn check_prints_the_derived_quantities() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let out = run(&with_sets(vec!["check".into(), cfg.display().to_string()], &small_sets(dir.path())));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text} {}", String::from_utf8_lossy(&out.stderr));
    for k in ["grains: 12", "contact time t_coll", "dt = ", "steps:", "estimated GPU memory", "passes per step: verlet_drift, bin, list_neighbours, contacts, verlet_kick", "GPU dispatches per step: 2, and 7 more in a step that rebuilds", "integrator: Verlet, implicit damping on"] {
        assert!(text.contains(k), "check output lacks `{k}`:\n{text}");
    }
    let gear = ["dem.rolling_coefficient=0".into(), "dem.static_friction=false".into(), "dem.integrator=\"gear\"".into(), "dem.corrector_iterations=2".into()];
    let out = run(&with_sets(vec!["check".into(), cfg.display().to_string()], &[small_sets(dir.path()), gear.to_vec()].concat()));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("passes per step: gear_predict, bin, list_neighbours, contacts, gear_correct, bin, list_neighbours, contacts, gear_correct"), "{text}");
    assert!(text.contains("GPU dispatches per step: 4, and 14 more"), "{text}");
    assert!(text.contains("no contact table"), "{text}");
}

fn check_run_output(out_dir: &Path, backend: &str) {
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    for k in ["H_f", "L_f", "angle_deg", "t_stop", "steps", "wall_s", "backend", "adapter", "particle_steps_per_s", "isolated_grains", "H_i"] {
        assert!(s.get(k).is_some(), "summary lacks {k}: {s}");
    }
    assert_eq!(s["backend"], backend);
    assert_eq!(s["grains"], 12);
    let h_f = s["H_f"].as_f64().unwrap();
    assert!(h_f > 0.002 && h_f < 0.01, "H_f = {h_f}");
    assert!(std::fs::read_to_string(out_dir.join("config.toml")).unwrap().contains("columns = 4"));
    let csv = std::fs::read_to_string(out_dir.join("series.csv")).unwrap();
    assert!(csv.lines().count() >= 10, "series.csv: {csv}");
    let pvd = std::fs::read_to_string(out_dir.join("grains.pvd")).unwrap();
    let files: Vec<&str> = pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|r| r.trim_end_matches("\"/>")).collect();
    assert!(files.len() >= 3, "{pvd}");
    for f in files {
        let vtk = granflow::output::vtk_read::read(&out_dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(vtk.kind, "UnstructuredGrid", "{f}");
        assert_eq!(vtk.array("Points", "Points").unwrap().tuples(), 12, "{f}");
        let names = vtk.names("PointData");
        for n in ["id", "radius", "mass", "type", "velocity", "angular_velocity", "force", "contacts"] {
            assert!(names.contains(&n), "{f} lacks {n}: {names:?}");
            assert_eq!(vtk.array("PointData", n).unwrap().tuples(), 12, "{f}: {n}");
        }
    }
}

#[test]
fn short_run_writes_summary_series_and_readable_vtk_on_both_backends() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let mut backends = vec!["cpu"];
    if common::gpu().is_some() {
        backends.push("gpu");
    }
    for b in backends {
        let out_dir = dir.path().join(format!("out_{b}"));
        let args = with_sets(
            vec!["run".into(), cfg.display().to_string(), "--backend".into(), b.into(), "--out".into(), out_dir.display().to_string(), "--quiet".into()],
            &small_sets(dir.path()),
        );
        let out = run(&args);
        assert!(out.status.success(), "{b}: {}", String::from_utf8_lossy(&out.stderr));
        check_run_output(&out_dir, b);
    }
    // the settled state was stored once and reused
    assert_eq!(std::fs::read_dir(dir.path().join("prepared")).unwrap().count(), 1);
}

#[test]
fn a_diverging_run_stops_with_its_cause_and_keeps_its_output() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let out_dir = dir.path().join("out");
    let mut sets = small_sets(dir.path());
    sets.retain(|s| !s.starts_with("dem.critical_ratio") && !s.starts_with("run.max_time"));
    // Gear far beyond its limits (Verlet with implicit damping holds up to about the
    // normal spring's w dt = 3.9 cr < 2, near the config's upper bound of 0.5)
    sets.push("dem.integrator=\"gear\"".into());
    sets.push("dem.critical_ratio=0.45".into());
    sets.push("run.max_time=0.2".into());
    let args = with_sets(vec!["run".into(), cfg.display().to_string(), "--backend".into(), "cpu".into(), "--out".into(), out_dir.display().to_string(), "--quiet".into()], &sets);
    let out = run(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(granflow::error::exit_code::DIVERGED as i32), "{err}");
    assert!(err.contains("diverged"), "{err}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    assert!(s["stopped"].as_str().unwrap().contains("diverged"), "{s}");
    assert!(out_dir.join("final.particles").exists());
    // the last good state is named and timed with its own step, not the diverged one's
    let pvd = std::fs::read_to_string(out_dir.join("grains.pvd")).unwrap();
    let last = pvd.lines().filter(|l| l.contains("<DataSet")).last().unwrap().to_string();
    let dt = s["dt"].as_f64().unwrap();
    let steps = s["steps"].as_u64().unwrap();
    assert!(last.contains(&format!("grains_{steps:010}.vtu")), "{last} against {steps} steps");
    let t_last: f64 = last.split("timestep=\"").nth(1).and_then(|r| r.split('"').next()).unwrap().parse().unwrap();
    assert!((t_last - steps as f64 * dt).abs() < 1e-12, "{last}");
    assert!((s["t_end"].as_f64().unwrap() - steps as f64 * dt).abs() < 1e-12);
    let stopped = s["stopped"].as_str().unwrap();
    assert!(!stopped.contains(&format!("(step {steps})")), "the last good step is not the diverged one: {stopped}");
    // each frame is listed once
    let files: Vec<&str> = pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).collect();
    let mut unique = files.clone();
    unique.dedup();
    assert_eq!(files, unique, "{pvd}");
}

#[test]
fn a_bad_config_writes_nothing_and_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let out_dir = dir.path().join("out");
    let args = vec!["run".into(), cfg.display().to_string(), "--backend".into(), "cpu".into(), "--out".into(), out_dir.display().to_string(), "--set".into(), "dem.restitution=2".into()];
    let out = run(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(granflow::error::exit_code::CONFIG as i32));
    assert!(err.contains("dem.restitution") && err.contains("(0, 1]"), "{err}");
    assert!(!out_dir.exists(), "nothing may be written for a bad config");
    // an existing output folder with content is never overwritten
    std::fs::create_dir_all(&out_dir).unwrap();
    std::fs::write(out_dir.join("summary.json"), "keep").unwrap();
    let args = with_sets(vec!["run".into(), cfg.display().to_string(), "--backend".into(), "cpu".into(), "--out".into(), out_dir.display().to_string()], &small_sets(dir.path()));
    let out = run(&args);
    assert_eq!(out.status.code(), Some(granflow::error::exit_code::IO as i32));
    assert_eq!(std::fs::read_to_string(out_dir.join("summary.json")).unwrap(), "keep");
}

/// Without `--backend` a run takes a hardware GPU adapter when there is one and the CPU
/// path otherwise (a software adapter such as lavapipe only with `--backend gpu`), and says so.
#[test]
fn run_without_backend_takes_the_cpu_path_unless_a_hardware_gpu_is_there() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let out_dir = dir.path().join("auto");
    let out = run(&with_sets(vec!["run".into(), cfg.display().to_string(), "--out".into(), out_dir.display().to_string()], &small_sets(dir.path())));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let hardware = granflow::gpu::context::list_adapters().iter().any(|(i, _)| i.device_type != wgpu::DeviceType::Cpu);
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["backend"], if hardware { "gpu" } else { "cpu" }, "{err}");
    if !hardware {
        assert!(err.contains("backend: cpu (no hardware GPU adapter found"), "{err}");
    }
}

/// The LBM column on a coarse lattice (dx = 8 mm), 0.05 s, with the 2.5 cm obstacle.
fn small_lbm_sets() -> Vec<String> {
    ["lbm.unit_length=8e-3", "lbm.unit_time=1e-5", "run.max_time=0.05", "run.fluid_output_interval=0.02", "run.series_interval=0.005"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn lbm_run_writes_summary_series_obstacle_force_and_readable_vti_on_both_backends() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/obstacle_lbm.toml").to_string();
    let out = run(&with_sets(vec!["check".into(), cfg.clone()], &small_lbm_sets()));
    let text = String::from_utf8_lossy(&out.stdout);
    for part in ["eta_min", "eta_max", "g in lattice units", "Mach", "nodes", "steps: 5000", "memory per node: GPU 142 B", "passes per step: surface_exchange, stream_collide, surface_mark", "switched on: free surface, rheology per node, body force, obstacles", "stream-collide kernel: stream_collide (general"] {
        assert!(text.contains(part), "check output lacks {part}: {text}");
    }
    let mut backends = vec!["cpu"];
    if common::gpu().is_some() {
        backends.push("gpu");
    }
    for b in backends {
        let out_dir = dir.path().join(format!("lbm_{b}"));
        let args = with_sets(vec!["run".into(), cfg.clone(), "--backend".into(), b.into(), "--out".into(), out_dir.display().to_string(), "--quiet".into()], &small_lbm_sets());
        let out = run(&args);
        assert!(out.status.success(), "{b}: {}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
        for k in ["H_f", "L_f", "angle_deg", "t_stop", "steps", "wall_s", "backend", "adapter", "mlups", "mass_initial_kg", "mass_final_kg"] {
            assert!(s.get(k).is_some(), "summary lacks {k}: {s}");
        }
        assert_eq!(s["steps"], 5000);
        // the frictional column at rest is mostly at the tau_max clamp
        for k in ["pinned_tau_min_share", "pinned_tau_max_share", "max_pinned_tau_min_share", "max_pinned_tau_max_share"] {
            let v = s[k].as_f64().unwrap_or_else(|| panic!("summary lacks {k}: {s}"));
            assert!((0.0..=1.0).contains(&v), "{k} = {v}");
        }
        assert!(s["max_pinned_tau_max_share"].as_f64().unwrap() > 0.0, "{s}");
        assert!(s["mass_relative_change"].as_f64().unwrap().abs() < 1e-4, "{s}");
        // a collapse only loses mechanical energy
        assert!(s["energy_growth"].is_null(), "{b}: {}", s["energy_growth"]);
        let force = std::fs::read_to_string(out_dir.join("obstacle_force.csv")).unwrap();
        assert!(force.lines().next().unwrap().contains("obstacle_Fx_N,obstacle_Fy_N,obstacle_Fz_N,obstacle_Fx_raw_N,obstacle_Fx_window_N"));
        let pvd = std::fs::read_to_string(out_dir.join("fluid.pvd")).unwrap();
        let files: Vec<&str> = pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|r| r.trim_end_matches("\"/>")).collect();
        assert!(files.len() >= 3, "{pvd}");
        for f in files {
            let vtk = granflow::output::vtk_read::read(&out_dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(vtk.kind, "ImageData", "{f}");
            let names = vtk.names("CellData");
            for n in ["velocity", "pressure", "density", "viscosity", "fill", "cell_type", "mass"] {
                assert!(names.contains(&n), "{f} lacks {n}: {names:?}");
            }
        }
    }
    // f16 population storage: refused on the CPU path before anything is written; on the
    // GPU the same deposit as f32 within a cell
    let f16 = [small_lbm_sets(), vec!["lbm.population_storage=\"f16\"".to_string()]].concat();
    let out_dir = dir.path().join("lbm_cpu_f16");
    let out = run(&with_sets(vec!["run".into(), cfg.clone(), "--backend".into(), "cpu".into(), "--out".into(), out_dir.display().to_string(), "--quiet".into()], &f16));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(granflow::error::exit_code::CONFIG as i32), "{err}");
    assert!(err.contains("lbm.population_storage") && err.contains("f16") && err.contains("--backend gpu"), "{err}");
    assert!(!out_dir.exists(), "a refused run writes nothing");
    let text = String::from_utf8_lossy(&run(&with_sets(vec!["check".into(), cfg.clone()], &f16)).stdout).to_string();
    assert!(text.contains("memory per node: GPU 146 B (f16 populations)") && text.contains("f16 pairs"), "{text}");
    if common::gpu().is_some() {
        let out_dir = dir.path().join("lbm_gpu_f16");
        let out = run(&with_sets(vec!["run".into(), cfg.clone(), "--backend".into(), "gpu".into(), "--out".into(), out_dir.display().to_string(), "--quiet".into()], &f16));
        assert!(out.status.success(), "f16: {}", String::from_utf8_lossy(&out.stderr));
        let summary = |d: &str| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(dir.path().join(d).join("summary.json")).unwrap()).unwrap() };
        let (s16, s32) = (summary("lbm_gpu_f16"), summary("lbm_gpu"));
        for k in ["H_f", "L_f"] {
            let (a, b) = (s16[k].as_f64().unwrap(), s32[k].as_f64().unwrap());
            assert!((a - b).abs() <= 8e-3, "{k}: f16 {a} m, f32 {b} m");
        }
        assert!(s16["mass_relative_change"].as_f64().unwrap().abs() < 1e-4, "{s16}");
    }
}
