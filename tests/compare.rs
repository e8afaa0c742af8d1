//! `compare`: run folders read back, deposits tabulated per run and per setting, histories
//! compared with the finest run of the same seed.

use std::path::Path;

use granflow::compare::{history_difference, plot, read_run, table};

fn write_run(dir: &Path, cr: f64, iters: u64, seed: u64, h_f: f64, l_scale: f64) {
    std::fs::create_dir_all(dir).unwrap();
    let summary = serde_json::json!({
        "solver": "dem", "seed": seed, "dt": cr * 5.8e-5, "critical_ratio": cr,
        "corrector_iterations": iters, "H_i": 0.14, "H_f": h_f, "L_f": 0.19 * l_scale,
        "t_end": 1.0, "t_stop": null, "wall_s": 100.0 / cr, "energy_grew": false
    });
    std::fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&summary).unwrap()).unwrap();
    let mut csv = String::from("t_s,H_m,L_m,H_over_Hi,L_over_Li\n");
    for k in 0..=10 {
        let t = 0.1 * k as f64;
        csv.push_str(&format!("{t},0,0,{},{}\n", 1.0 - 0.5 * t, (1.0 + 4.0 * t) * l_scale));
    }
    std::fs::write(dir.join("series.csv"), csv).unwrap();
}

#[test]
fn compare_tabulates_runs_and_settings_against_the_finest() {
    let tmp = tempfile::tempdir().unwrap();
    let fine = tmp.path().join("fine");
    let coarse = tmp.path().join("coarse");
    let coarse2 = tmp.path().join("coarse_seed2");
    write_run(&fine, 0.01, 2, 1, 0.065, 1.0);
    write_run(&coarse, 0.02, 2, 1, 0.060, 1.1);
    write_run(&coarse2, 0.02, 2, 2, 0.070, 1.0);
    let runs: Vec<_> = [&fine, &coarse, &coarse2].iter().map(|d| read_run(d).unwrap()).collect();
    // L/L_i of the coarse run is 10% larger: the largest difference is at t = 1 (5.0 * 0.1)
    let (dh, dl) = history_difference(&runs[1], &runs[0]);
    assert!(dh.abs() < 1e-12 && (dl - 0.5).abs() < 1e-9, "differences {dh} {dl}");
    let t = table(&runs);
    eprintln!("{t}");
    assert!(t.contains("| fine | gear cr 0.01 x2 | 1 | 14.00 | 6.50 | 19.00 |"), "{t}");
    assert!(t.contains("(reference)"));
    assert!(t.contains("| 0.000 | 0.500 |"), "coarse seed 1 against fine seed 1: {t}");
    // seed 2 has no finer run: it is its own reference
    assert_eq!(t.matches("(reference)").count(), 4, "{t}");
    // the setting gear cr 0.02 x2 (runs written without `integrator` are Gear) over seeds 1 and 2: H_f 6.0 and 7.0 cm -> 6.50 +- 0.50
    assert!(t.contains("| gear cr 0.02 x2 | 2 | 14.00 | 6.50 +- 0.50 |"), "{t}");
    let svg = tmp.path().join("plot.svg");
    plot(&runs, &svg).unwrap();
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn compare_names_the_folder_and_the_missing_part() {
    let tmp = tempfile::tempdir().unwrap();
    let e = read_run(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("summary.json") && e.contains(&tmp.path().display().to_string()), "{e}");
    write_run(tmp.path(), 0.01, 2, 1, 0.065, 1.0);
    std::fs::write(tmp.path().join("series.csv"), "t_s,H_over_Hi\n0,1\n").unwrap();
    let e = read_run(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("L_over_Li"), "{e}");
}
