//! The settled column is an input: settling with the cheap setting of the column configs
//! (velocity Verlet with implicit damping at critical_ratio 0.05, the fall on contacts 0.2
//! times as stiff) gives the packing of the reference setting (Gear at 0.01 with two
//! corrector iterations, the full stiffness throughout) within the scatter over seeds:
//! height and contacts per grain (scenes.md section 1, preparation).

use std::path::Path;

use granflow::config::{load_str, ParticleFormat};
use granflow::dem::run::run;
use granflow::run::{Backend, RunOptions};
use granflow::scene::particle_file;

/// The keys that make `configs/column.toml` a 6 x 14 column behind its gate.
const SMALL_COLUMN: [&str; 4] = ["scene.columns=6", "scene.rows=14", "scene.gate_x=0.0135", "scene.settle_max_time=0.3"];

/// Settle a 6 x 14 column behind its gate with `sets`; returns (H_i [m], contacts per grain).
fn settle(dir: &Path, seed: u64, sets: &[&str]) -> (f64, f64) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/column.toml")).unwrap();
    let mut o: Vec<String> = SMALL_COLUMN
        .iter()
        .chain(&["run.max_time=1e-5"])
        .map(|s| s.to_string())
        .chain(sets.iter().map(|s| s.to_string()))
        .collect();
    o.push(format!("scene.seed={seed}"));
    let tag = format!("{seed}_{}", sets.join("_").replace(['"', '=', '.'], ""));
    o.push(format!("scene.prepared_dir=\"{}\"", dir.join(format!("prepared_{tag}")).display()));
    let l = load_str(&text, &dir.join("column.toml"), &o).unwrap();
    let out = dir.join(format!("run_{tag}"));
    let s = run(&l, &RunOptions::new(Backend::Cpu, out.clone())).unwrap();
    let g = particle_file::read(&out.join("final.particles"), ParticleFormat::Granflow, 3750.0, [0.0; 3], 1.0).unwrap();
    let mut contacts = 0usize;
    for i in 0..g.len() {
        for j in i + 1..g.len() {
            contacts += ((g.pos(j) - g.pos(i)).length() < g.radius[i] + g.radius[j]) as usize;
        }
    }
    (s.h_i, 2.0 * contacts as f64 / g.len() as f64)
}

#[test]
fn cheap_settling_gives_the_reference_packing() {
    let dir = tempfile::tempdir().unwrap();
    let reference = ["dem.integrator=\"gear\"", "dem.critical_ratio=0.01", "scene.settle_critical_ratio=0.01", "dem.corrector_iterations=2", "scene.settle_stiffness_scale=1.0"];
    let cheap = ["dem.integrator=\"verlet\"", "dem.critical_ratio=0.05", "scene.settle_critical_ratio=0.05", "scene.settle_stiffness_scale=0.2"];
    let (mut h_ref, mut c_ref, mut h_cheap, mut c_cheap) = (vec![], vec![], vec![], vec![]);
    for seed in [1, 2, 3] {
        let (h, c) = settle(dir.path(), seed, &reference);
        h_ref.push(h);
        c_ref.push(c);
        let (h, c) = settle(dir.path(), seed, &cheap);
        h_cheap.push(h);
        c_cheap.push(c);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let spread = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!("H_i [m]: reference {h_ref:?}, cheap {h_cheap:?}");
    eprintln!("contacts per grain: reference {c_ref:?}, cheap {c_cheap:?}");
    let h_scatter = spread(&h_ref).max(spread(&h_cheap)).max(0.1e-3);
    let c_scatter = spread(&c_ref).max(spread(&c_cheap)).max(0.1);
    assert!((mean(&h_ref) - mean(&h_cheap)).abs() <= h_scatter, "height: {} against {} (scatter {h_scatter})", mean(&h_cheap), mean(&h_ref));
    assert!((mean(&c_ref) - mean(&c_cheap)).abs() <= c_scatter, "contacts: {} against {} (scatter {c_scatter})", mean(&c_cheap), mean(&c_ref));
}

#[test]
fn the_stiffness_ramp_ends_at_the_full_stiffness_in_bounded_steps() {
    use granflow::dem::run::{stiffness_ramp, STIFFNESS_STEP};
    assert_eq!(stiffness_ramp(1.0), vec![1.0]);
    for scale in [0.9, 0.4, 0.2, 0.1, 0.01, 1e-4] {
        let r = stiffness_ramp(scale);
        assert_eq!(r[0], scale, "{r:?}");
        assert_eq!(*r.last().unwrap(), 1.0, "{r:?}");
        for w in r.windows(2) {
            assert!(w[1] > w[0] && w[1] / w[0] <= STIFFNESS_STEP * (1.0 + 1e-12), "scale {scale}: {r:?}");
        }
        // no more stages than the step requires
        let fewest = ((1.0 / scale).ln() / STIFFNESS_STEP.ln()).ceil() as usize + 1;
        assert_eq!(r.len(), fewest.max(2), "scale {scale}: {r:?}");
    }
    assert_eq!(stiffness_ramp(0.2).len(), 3);
}

/// `bench` times the settled column as it stands: behind the closed gate the packing keeps
/// its contacts through the timed steps; with the gate open the column loosens as it
/// starts to collapse, and the contact stages have fewer contacts to evaluate
/// (docs/validation.md, "What the bench times").
#[test]
fn bench_times_the_settled_column_at_rest_or_as_it_starts_to_collapse() {
    use granflow::dem::run::bench;
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/column.toml")).unwrap();
    let sets: Vec<String> = SMALL_COLUMN
        .iter()
        .map(|s| s.to_string())
        .chain([format!("scene.prepared_dir=\"{}\"", dir.path().join("prepared").display())])
        .collect();
    let l = load_str(&text, &dir.path().join("column.toml"), &sets).unwrap();
    let closed = bench(&l, Backend::Cpu, 2000, false).unwrap();
    let open = bench(&l, Backend::Cpu, 5000, true).unwrap();
    assert!(closed.settled && !closed.gate_open && open.gate_open);
    let ([c0, c1], [o0, o1]) = (closed.contacts_per_grain, open.contacts_per_grain);
    eprintln!("contacts per grain: gate closed {c0:.3} -> {c1:.3}, open {o0:.3} -> {o1:.3}");
    assert!(c0 > 2.5, "a settled packing holds its grains on contacts ({c0} per grain)");
    assert!((c1 - c0).abs() < 0.05 * c0, "at rest behind the gate the packing keeps them: {c0} -> {c1}");
    assert!((o0 - c0).abs() < 0.1 * c0, "both start from the settled column: {o0} against {c0}");
    assert!(o1 < 0.8 * o0, "the open gate loosens the column: {o0} -> {o1}");
}
