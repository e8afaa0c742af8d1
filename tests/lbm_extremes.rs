//! The LBM at the extremes of scenes.md section 7, at small size: each case keeps its
//! invariants (mass to 1e-6, no mechanical energy gained beyond 0.5% of the initial
//! potential energy, finite state) or stops within a bounded number of steps with its
//! cause and the exit code DIVERGED. Cases kept elsewhere: a block pinned at tau_max
//! staying rigid and a frictional collapse at tau_min (tests/lbm_physics.rs), a one-cell
//! film and a detaching droplet (tests/lbm_free_surface.rs), the column at tau_min =
//! 0.500001 on a coarse lattice (tests/lbm_free_surface.rs). The stability map (the largest
//! stable unit_time against viscosity) is docs/stability.md.

mod lbm_common;
use granflow::lbm::step::{CpuLbm, LbmBackend};
use lbm_common::*;

/// Mechanical energy (kinetic + potential) and potential energy of the material [J]
/// (the scenes of `collapse` have |g| = 9.81 m/s^2).
fn energy(s: &mut CpuLbm) -> (f64, f64) {
    let (topo, dx) = (s.state.topo, s.params.units.dx);
    let m = granflow::lbm::measure::measure(&topo, &s.fields().unwrap(), dx, 9.81);
    (m.kinetic + m.potential, m.potential)
}

/// What a checked run saw.
struct Seen {
    /// Largest rise of the mechanical energy above its lowest value so far, as a share of
    /// the initial potential energy.
    rise: f64,
    /// Relative mass change at the end.
    mass_change: f64,
    /// Largest share of the liquid and interface nodes at tau_min, and at tau_max.
    at_min: f64,
    at_max: f64,
    /// Largest ratio (tau_max - 1/2) / (tau_min - 1/2) over the liquid and interface
    /// nodes of one step: the kinematic viscosity contrast.
    contrast: f64,
}

/// Advance `chunks` x `steps`, checking the state after each chunk.
fn run_checked(s: &mut CpuLbm, chunks: usize, steps: u64) -> Seen {
    let m0 = s.state.total_mass();
    let (e0, pe0) = energy(s);
    let (tau_min, tau_max) = (s.params.rheology.tau_min, s.params.rheology.tau_max);
    let mut seen = Seen { rise: 0.0, mass_change: 0.0, at_min: 0.0, at_max: 0.0, contrast: 1.0 };
    let mut lowest = e0;
    for _ in 0..chunks {
        s.advance(steps).unwrap();
        assert!(s.state.cell.iter().all(|c| c.rho.is_finite() && c.u.iter().all(|v| v.is_finite())), "non-finite state");
        let (e, _) = energy(s);
        lowest = lowest.min(e);
        seen.rise = seen.rise.max((e - lowest) / pe0);
        let (lo, hi) = granflow::lbm::measure::pinned_shares(&s.fields().unwrap(), &s.params.units, tau_min, tau_max);
        seen.at_min = seen.at_min.max(lo);
        seen.at_max = seen.at_max.max(hi);
        let taus = s.state.cell.iter().zip(&s.state.flags).filter(|(_, f)| matches!(**f & 3, 1 | 2)).map(|(c, _)| c.tau);
        let (lo, hi) = taus.fold((f64::MAX, f64::MIN), |(a, b), t| (a.min(t), b.max(t)));
        seen.contrast = seen.contrast.max((hi - 0.5) / (lo - 0.5));
    }
    seen.mass_change = (s.state.total_mass() - m0) / m0;
    seen
}

/// tau_min = 0.500001 (the reference clamp): a frictional collapse without base
/// viscosity, whose shearing nodes sit at the clamp, with both collision operators.
#[test]
fn a_collapse_at_tau_min_0_500001_keeps_mass_and_gains_no_energy() {
    for collision in ["bgk", "regularized"] {
        let text = collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.0\nfriction_coefficient = 0.35")
            .replace("tau_min = 0.51", "tau_min = 0.500001")
            .replace("[lbm]\n", &format!("[lbm]\ncollision = \"{collision}\"\n"));
        let mut s = cpu(&config(&text));
        let v = run_checked(&mut s, 30, 50);
        eprintln!("{collision} at tau_min 0.500001: energy rise {:.2e} of E_pot, mass change {:.1e}, largest share at tau_min {:.3}", v.rise, v.mass_change, v.at_min);
        assert!(v.at_min > 0.0, "{collision}: no node reached tau_min");
        assert!(v.mass_change.abs() < 1e-6, "{collision}: mass change {}", v.mass_change);
        assert!(v.rise < 5e-3, "{collision}: energy rose by {} of E_pot", v.rise);
    }
}

/// A viscosity contrast of 1e4 in one material: a frictional (Coulomb) collapse with
/// eta_0 at tau - 1/2 = 1e-4 and tau_max = 1.5 (tau - 1/2 = 1): near the free surface the
/// pressure vanishes and the nodes sit at eta_0, in the slowly sheared core at tau_max, so
/// the kinematic viscosity spans up to (tau_max - 1/2) / (tau_min - 1/2) = 1e4 across the
/// pile, with both collision operators. (A Bingham material reaches such a contrast only at
/// shear rates of sigma_y / eta_B, 1e5 /s for a yield stress of 20 Pa.)
#[test]
fn a_collapse_with_a_viscosity_contrast_of_1e4_keeps_mass_and_gains_no_energy() {
    for collision in ["bgk", "regularized"] {
        // dx = 1 mm, dt = 2e-4 s, rho = 1000: nu_lattice = 200 nu, so eta_0 = 1.67e-4 Pa s
        // gives tau = 1/2 + 3 * 200 * 1.67e-7 = 0.5001002
        let text = collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 1.67e-4\nfriction_coefficient = 0.35")
            .replace("tau_min = 0.51", "tau_min = 0.5001")
            .replace("tau_max = 2.0", "tau_max = 1.5")
            .replace("[lbm]\n", &format!("[lbm]\ncollision = \"{collision}\"\n"));
        let mut s = cpu(&config(&text));
        let v = run_checked(&mut s, 30, 50);
        eprintln!(
            "{collision}: largest contrast {:.3e}, energy rise {:.2e} of E_pot, mass change {:.1e}, largest shares at tau_min {:.3} / tau_max {:.3}",
            v.contrast, v.rise, v.mass_change, v.at_min, v.at_max
        );
        assert!(v.contrast > 0.9e4, "{collision}: viscosity contrast only {}", v.contrast);
        assert!(v.mass_change.abs() < 1e-6, "{collision}: mass change {}", v.mass_change);
        assert!(v.rise < 5e-3, "{collision}: energy rose by {} of E_pot", v.rise);
    }
}

/// `granflow-gpu run` on the two-dimensional dam break of
/// configs/sweeps/stability_lbm_viscosity.toml with `extra` overrides; its exit status,
/// stderr and summary.json.
fn dam_break(dir: &std::path::Path, name: &str, extra: &[&str]) -> (Option<i32>, String, serde_json::Value) {
    let out = dir.join(name);
    let mut args: Vec<String> = ["run", "liquid_column.toml", "--backend", "cpu", "--quiet", "--out"].iter().map(|s| s.to_string()).collect();
    args.push(out.display().to_string());
    for s in [
        "domain.size=[0.2, 0.002, 0.12]",
        "lbm.unit_length=0.002",
        "lbm.unit_density=1000.0",
        "lbm.boundaries=[\"wall\", \"wall\", \"periodic\", \"periodic\", \"wall\", \"wall\"]",
        "scene.block_max=[0.05, 0.002, 0.05]",
        "run.max_time=0.3",
        "run.fluid_output_interval=0.05",
    ]
    .iter()
    .chain(extra)
    {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_granflow-gpu")).args(&args).env("RAYON_NUM_THREADS", "1").output().unwrap();
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap_or_default()).unwrap_or(serde_json::Value::Null);
    (o.status.code(), String::from_utf8_lossy(&o.stderr).to_string(), summary)
}

/// Mach near the limit: a dam break whose front reaches Mach 0.28 (limit 0.3) finishes
/// with its mass to 1e-6 and no energy growth; an under-resolved water dam break (BGK,
/// tau - 1/2 = 7.5e-5) runs away and stops at the first sample above the limit with the
/// cause and the exit code DIVERGED, keeping its last good frame.
#[test]
fn mach_near_the_limit_runs_and_past_it_stops_with_its_cause() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err, s) = dam_break(dir.path(), "near", &["lbm.unit_time=3.0e-4", "rheology.viscosity=0.1"]);
    assert_eq!(code, Some(0), "{err}");
    let mach = s["max_mach"].as_f64().unwrap();
    eprintln!("near the limit: largest Mach {mach:.3}, mass change {:.1e}", s["mass_relative_change"].as_f64().unwrap());
    assert!(mach > 0.25 && mach < 0.3, "largest Mach {mach}");
    assert!(s["mass_relative_change"].as_f64().unwrap().abs() < 1e-6);
    assert!(s["energy_growth"].is_null(), "{}", s["energy_growth"]);

    let (code, err, s) = dam_break(dir.path(), "past", &["lbm.unit_time=1.0e-4", "rheology.viscosity=0.001"]);
    assert_eq!(code, Some(granflow::error::exit_code::DIVERGED as i32), "{err}");
    let stopped = s["stopped"].as_str().unwrap_or_else(|| panic!("{s}"));
    assert!(stopped.contains("Mach number") && stopped.contains("above lbm.mach_limit = 0.3"), "{stopped}");
    // stopped at a sample (every 0.005 s = 50 steps) within 0.15 s: bounded, not at the end
    let steps = s["steps"].as_u64().unwrap();
    eprintln!("past the limit: {stopped}; last good step {steps}");
    assert!(steps < 1500, "ran {steps} steps");
    let pvd = std::fs::read_to_string(dir.path().join("past").join("fluid.pvd")).unwrap();
    let last = pvd.lines().filter(|l| l.contains("<DataSet")).last().unwrap_or_else(|| panic!("{pvd}"));
    assert!(dir.path().join("past").join(last.split("file=\"").nth(1).unwrap().split('"').next().unwrap()).exists(), "{last}");
}
