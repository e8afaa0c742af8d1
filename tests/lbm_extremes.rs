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
