//! A full disk and a folder that turns read-only mid-run leave only complete files: every
//! frame listed in the collection is whole, the series ends with a whole row, no temporary
//! file is left, and the summary (where it can be written) names the file that failed and
//! why. The disk is a 200 KiB tmpfs where this process may mount one (root on Linux), and
//! a file-size limit (`ulimit -f`, as a full disk for the file that reaches it) always.

use std::path::{Path, PathBuf};
use std::process::Command;

use granflow::error::exit_code;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_granflow-gpu")
}

fn dem_args(prepared: &Path, out: &Path) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), format!("{}/configs/column.toml", env!("CARGO_MANIFEST_DIR")), "--backend".into(), "cpu".into(), "--out".into(), out.display().to_string(), "--quiet".into()];
    for s in ["scene.columns=6", "scene.rows=5", "scene.gate_x=0.018", "scene.settle_max_time=0.05", "run.max_time=1.0", "run.series_interval=0.0005", "run.particle_output_interval=0.05"] {
        a.extend(["--set".to_string(), s.to_string()]);
    }
    a.extend(["--set".to_string(), format!("scene.prepared_dir=\"{}\"", prepared.display())]);
    a
}

fn lbm_args(out: &Path) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), format!("{}/configs/obstacle_lbm.toml", env!("CARGO_MANIFEST_DIR")), "--backend".into(), "cpu".into(), "--out".into(), out.display().to_string(), "--quiet".into()];
    for s in ["lbm.unit_length=8e-3", "lbm.unit_time=1e-5", "run.max_time=0.4", "run.fluid_output_interval=0.02", "run.series_interval=0.001"] {
        a.extend(["--set".to_string(), s.to_string()]);
    }
    a
}

/// Every file of a run folder is complete: no temporary files, frames listed in the
/// collection whole, the series ending with a whole row of the header's width.
fn assert_complete(out: &Path, collection: &str) {
    assert_complete_but(out, collection, None)
}

/// [`assert_complete`], except that `failed` (the file whose write failed because its folder
/// turned read-only while it was being written) may have left its temporary file: a
/// read-only folder lets nothing be removed from it. It must then be that file's own
/// temporary name, hidden and listed nowhere.
fn assert_complete_but(out: &Path, collection: &str, failed: Option<&Path>) {
    // `.NAME.PID.tmp` (`output::atomic::temporary_name`, with the run's process id)
    let allowed = failed.map(|f| format!(".{}.", f.file_name().unwrap().to_string_lossy()));
    for e in std::fs::read_dir(out).unwrap().chain(std::fs::read_dir(out.join("vtk")).unwrap()).flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let of_failed = allowed.as_ref().is_some_and(|a| name.starts_with(a.as_str())) && e.path().parent() == failed.and_then(Path::parent);
        assert!(!name.ends_with(".tmp") || of_failed, "temporary file left: {name}");
    }
    if let Ok(pvd) = std::fs::read_to_string(out.join(collection)) {
        assert!(pvd.trim_end().ends_with("</VTKFile>"), "{collection} is cut: {pvd}");
        for f in pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|f| f.trim_end_matches("\"/>")) {
            let bytes = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f} listed but unreadable: {e}"));
            assert!(bytes.ends_with(b"</VTKFile>\n"), "{f} is cut");
            granflow::output::vtk_read::read(&out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        }
    }
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series.is_empty() || series.ends_with('\n'), "series.csv ends inside a row");
    let width = series.lines().next().map(|h| h.split(',').count()).unwrap_or(0);
    for (k, row) in series.lines().enumerate() {
        assert_eq!(row.split(',').count(), width, "series.csv row {k} is cut: {row}");
    }
    if out.join("final.particles").exists() {
        granflow::scene::particle_file::read(&out.join("final.particles"), granflow::config::ParticleFormat::Granflow, 2500.0, [0.0; 3], 1.0).unwrap();
    }
}

/// A run that ran out of space: exit status I/O, the failed file named on stderr and in
/// the summary (when the summary could be written), and only complete files.
fn assert_failed_cleanly(out: &Path, status: std::process::Output, collection: &str, cause: &str) {
    let err = String::from_utf8_lossy(&status.stderr);
    assert_eq!(status.status.code(), Some(exit_code::IO as i32), "{err}");
    assert!(err.contains("writing ") && err.contains(cause), "{err}");
    if let Ok(text) = std::fs::read_to_string(out.join("summary.json")) {
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        let stopped = s["stopped"].as_str().unwrap();
        assert!(stopped.contains("writing ") && stopped.contains(cause), "{stopped}");
    }
    assert_complete(out, collection);
}

struct Tmpfs(PathBuf);

impl Tmpfs {
    /// A tmpfs of `size` mounted at a new folder, or None where mounting is not allowed.
    fn mount(size: &str) -> Option<Self> {
        let dir = tempfile::tempdir().unwrap().keep();
        let ok = Command::new("mount").args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs", &dir.display().to_string()]).output().map(|o| o.status.success()).unwrap_or(false);
        ok.then_some(Self(dir))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn a_file_size_limit_mid_run_leaves_complete_files_and_a_summary_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    for (name, args, collection) in [
        ("dem", dem_args(&dir.path().join("prepared"), &dir.path().join("dem")), "grains.pvd"),
        ("lbm", lbm_args(&dir.path().join("lbm")), "fluid.pvd"),
    ] {
        // 80 KiB per file: series.csv (or an LBM frame) reaches it within the run
        let line = format!("ulimit -f 80; trap '' XFSZ; exec {} {}", exe(), args.iter().map(|a| format!("'{a}'")).collect::<Vec<_>>().join(" "));
        let out = Command::new("bash").args(["-c", &line]).output().unwrap();
        assert_failed_cleanly(&dir.path().join(name), out, collection, "File too large");
    }
}

#[test]
fn a_full_disk_leaves_complete_files_and_a_summary_naming_the_file() {
    let Some(fs) = Tmpfs::mount("200k") else {
        eprintln!("tmpfs cannot be mounted here: the full disk is covered by the file-size limit test only");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = fs.0.join("dem");
    let status = Command::new(exe()).args(dem_args(&dir.path().join("prepared"), &out)).output().unwrap();
    assert_failed_cleanly(&out, status, "grains.pvd", "No space left on device");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["steps"].as_u64().unwrap() > 0, "the summary holds the last good state: {s}");
    assert!(std::fs::read_to_string(out.join("run.json")).unwrap().contains("\"stopped\""));
    drop(fs);
    // the LBM column runs out of space within the run
    let fs = Tmpfs::mount("200k").unwrap();
    let out = fs.0.join("lbm");
    let status = Command::new(exe()).args(lbm_args(&out)).output().unwrap();
    assert_failed_cleanly(&out, status, "fluid.pvd", "No space left on device");
}

#[test]
fn a_folder_turned_read_only_mid_run_leaves_complete_files() {
    let Some(probe) = Tmpfs::mount("1m") else {
        eprintln!("tmpfs cannot be mounted here: read-only folders are covered by the /proc case of tests/bad_input.rs");
        return;
    };
    drop(probe);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dem");
    let mut args = dem_args(&dir.path().join("prepared"), &out);
    args.extend(["--set".to_string(), "run.particle_output_interval=0.01".to_string()]);
    let child = Command::new(exe()).args(&args).stderr(std::process::Stdio::piped()).spawn().unwrap();
    while std::fs::read_to_string(out.join("series.csv")).map(|t| t.lines().count()).unwrap_or(0) < 50 {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    // the frame folder turns read-only under the running program
    let vtk = out.join("vtk").display().to_string();
    assert!(Command::new("mount").args(["-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", &vtk]).status().unwrap().success());
    let status = child.wait_with_output().unwrap();
    let _ = Command::new("umount").arg(&vtk).status();
    let err = String::from_utf8_lossy(&status.stderr);
    assert_eq!(status.status.code(), Some(exit_code::IO as i32), "{err}");
    assert!(err.contains("vtk/grains_") && err.contains("Read-only file system"), "{err}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["stopped"].as_str().unwrap().contains("Read-only file system"), "{s}");
    // the frame the error names (`writing PATH: ...`)
    let failed = err.split("writing ").nth(1).and_then(|t| t.split(':').next()).map(PathBuf::from).expect("the error names the file");
    assert!(failed.starts_with(&out.join("vtk")), "the failed file is a frame: {}", failed.display());
    assert_complete_but(&out, "grains.pvd", Some(&failed));
}
