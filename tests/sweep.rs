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
        // a stability sweep takes a refused value of a swept key as a result, not a bad key
        (SWEEP.replace("seeds = [1, 2]", "stability = \"dem.critical_ratio\"").replace("\"scene.rows\"", "\"scene.rowz\""), "scene.rowz"),
        (SWEEP.replace("seeds = [1, 2]", "stability = \"dem.restitution\""), "not a key of [grid]"),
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
    for (name, runs) in [("column_verlet", 12), ("column_verlet_3cr", 9), ("column_gear", 12), ("column_lbm", 4), ("column_lbm_acoustic", 4), ("column_lbm_knobs", 6), ("stability_dem_restitution", 180), ("stability_dem_stiffness", 165), ("stability_lbm_viscosity", 80), ("column_stiffness", 9), ("precision_dem", 10), ("precision_lbm", 3), ("column_gear_x1", 3), ("column_lbm_width", 4)] {
        let file = format!("{}/configs/sweeps/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let out = Command::new(exe()).args(["sweep", &file, "--list"]).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(text.lines().filter(|l| l.contains(": --set")).count(), runs, "{name}:\n{text}");
    }
}

#[test]
fn run_accuracy_chooses_the_cheapest_setting_of_a_sweep_and_the_chosen_run_meets_the_request() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("acc.toml");
    let text = SWEEP.replace("[0.02, 0.05]", "[0.01, 0.02, 0.05]").replace("\"run.max_time\" = 0.2", "\"run.max_time\" = 0.15");
    std::fs::write(&file, &text).unwrap();
    let out = dir.path().join("sweep");
    let s = Command::new(exe()).args(["sweep", &file.display().to_string(), "--jobs", "2", "--out", &out.display().to_string()]).current_dir(dir.path()).output().unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(record["base"], "column.toml");
    // the finest setting's mean (cr 0.01, seeds 1 and 2)
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let finest: Vec<(f64, f64)> = csv.lines().skip(1).filter(|l| l.split(',').nth(1) == Some("0.01")).map(|l| {
        let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
        (f[6], f[7])
    }).collect();
    let (h_f, l_f) = (finest.iter().map(|x| x.0).sum::<f64>() / 2.0, finest.iter().map(|x| x.1).sum::<f64>() / 2.0);
    // the scene of the sweep, a seed it did not run
    let sets = ["scene.columns=6", "scene.rows=5", "scene.gate_x=0.018", "scene.settle_max_time=0.05", "run.max_time=0.15", "run.particle_output_interval=0.0", "scene.seed=3"];
    let run = |request: &str, name: &str| {
        let mut c = Command::new(exe());
        c.args(["run", "column.toml", "--backend", "cpu", "--quiet", "--accuracy", request, "--accuracy-from"]).arg(&out).arg("--out").arg(dir.path().join(name));
        for s in sets {
            c.args(["--set", s]);
        }
        c.current_dir(dir.path()).output().unwrap()
    };
    let (lim_h, lim_l) = (0.004, 0.012);
    let o = run("H=4mm,L=1.2cm", "chosen");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout} {}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("accuracy H <= 4mm, L <= 1.2cm: chose dem.critical_ratio = "), "{stdout}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("chosen/summary.json")).unwrap()).unwrap();
    let chosen = s["accuracy"]["setting"][0][1].as_str().unwrap().to_string();
    assert_eq!(s["critical_ratio"].as_f64().unwrap(), chosen.parse::<f64>().unwrap(), "the run used the chosen setting");
    // the chosen run, with a seed the sweep did not run, is within the request of the finest setting
    let (h, l) = (s["H_f"].as_f64().unwrap(), s["L_f"].as_f64().unwrap());
    assert!((h - h_f).abs() <= lim_h && (l - l_f).abs() <= lim_l, "cr {chosen}: H_f {h} L_f {l} against the finest {h_f} {l_f}");
    // a request below the finest setting's seed scatter is refused before anything runs
    let o = run("H=0.001mm", "refused");
    assert_eq!(o.status.code(), Some(granflow::error::exit_code::CONFIG as i32));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no setting of"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.path().join("refused").exists());
    // another scene's sweep is refused
    let o = Command::new(exe()).args(["run", "column_lbm.toml", "--accuracy", "H=1cm", "--accuracy-from"]).arg(&out).current_dir(dir.path()).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("that sweep ran column.toml, not column_lbm.toml"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn run_accuracy_probes_two_coarser_lattices_of_an_lbm_scene_without_a_sweep() {
    let dir = tempfile::tempdir().unwrap();
    // the liquid dam break, one cell deep (periodic), 0.25 s
    let sets = ["domain.size=[0.42,0.004,0.44]", "scene.block_max=[0.114,0.004,0.114]", "lbm.boundaries=[\"wall\",\"wall\",\"periodic\",\"periodic\",\"wall\",\"wall\"]", "run.max_time=0.25"];
    let run = |extra: &[&str], name: &str| {
        let mut c = Command::new(exe());
        c.args(["run", "liquid_column.toml", "--backend", "cpu", "--quiet"]).args(extra).arg("--out").arg(dir.path().join(name));
        for s in sets {
            c.args(["--set", s]);
        }
        c.current_dir(dir.path()).output().unwrap()
    };
    let o = run(&["--accuracy", "H=2cm,L=3cm"], "chosen");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout} {}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("from a probe of two coarser lattices"), "{stdout}");
    let probe: Vec<_> = std::fs::read_dir(dir.path().join("chosen.probe")).unwrap().flatten().collect();
    assert_eq!(probe.len(), 2, "two probe runs");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("chosen/summary.json")).unwrap()).unwrap();
    assert_eq!(s["accuracy"]["method"], "probe");
    let dx: f64 = s["accuracy"]["setting"][0][1].as_str().unwrap().parse().unwrap();
    assert_eq!(s["unit_length"].as_f64().unwrap(), dx, "the run used the chosen lattice");
    // against the config's own lattice (4 mm), the chosen run is within the request
    let o = run(&[], "reference");
    assert!(o.status.success());
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("reference/summary.json")).unwrap()).unwrap();
    for (k, lim) in [("H_f_main", 0.02), ("L_f_main", 0.03)] {
        let (a, b) = (s[k].as_f64().unwrap(), r[k].as_f64().unwrap());
        assert!((a - b).abs() <= lim, "{k}: {a} at dx {dx} against {b} at 4 mm");
    }
    // a DEM scene without a sweep is not probed, with the reason
    let o = Command::new(exe()).args(["run", "column_hertz.toml", "--accuracy", "H=1cm"]).current_dir(dir.path()).output().unwrap();
    assert_eq!(o.status.code(), Some(granflow::error::exit_code::CONFIG as i32));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a DEM scene is not probed"), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A stability sweep: Gear at critical ratios 0.05 and 0.45 for two restitutions, one of
/// which the config checks refuse. The map names 0.05 as the largest stable ratio and
/// 0.45 as the first unstable one with its divergence; the refused setting is a result
/// (not started, named with the check's reason), not a refused sweep; the plots exist in
/// both formats.
#[test]
fn a_stability_sweep_finds_the_largest_stable_value_and_records_refused_settings() {
    let dir = tempfile::tempdir().unwrap();
    let text = SWEEP.replace("[0.02, 0.05]", "[0.05, 0.45]").replace("seeds = [1, 2]", "seeds = [1]\nstability = \"dem.critical_ratio\"")
        .replace("[set]\n", "[set]\n\"dem.integrator\" = \"gear\"\n")
        + "\"dem.restitution\" = [0.5, 1.5]\n";
    let file = dir.path().join("stability.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.path().join("sweep");
    let run = Command::new(exe()).args(["sweep", &file.display().to_string(), "--jobs", "2", "--out", &out.display().to_string()]).current_dir(dir.path()).output().unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(err.contains("4 runs, 2 to do"), "{err}");
    assert!(err.contains("refused critical_ratio=0.05+restitution=1.5+seed=1"), "{err}");
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    let row = md.lines().find(|l| l.starts_with("| `dem.restitution=0.5`")).unwrap_or_else(|| panic!("{md}"));
    assert!(row.contains("| 0.05+ 0.45x | 0.05 | 0.45 | run diverged"), "{row}");
    let refused = md.lines().find(|l| l.starts_with("| `dem.restitution=1.5`")).unwrap_or_else(|| panic!("{md}"));
    assert!(refused.contains("below the smallest tried") && refused.contains("refused by the config checks: key `dem.restitution`"), "{refused}");
    for f in ["stability.png", "sweep.png", "sweep_outputs.png"] {
        let bytes = std::fs::read(out.join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000, "{f}: {} bytes", bytes.len());
    }
    assert!(std::fs::read_to_string(out.join("stability.svg")).unwrap().contains("largest stable dem.critical_ratio"));
    assert!(!out.join("stability.tmp.png").exists());
}
