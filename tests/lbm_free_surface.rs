//! Free surface: mass conservation, thin films, droplets (physics.md 2.4, scenes.md 7).

mod lbm_common;
use granflow::lbm::step::LbmBackend;
use lbm_common::*;

#[test]
fn mass_is_conserved_step_by_step_in_a_collapse() {
    let l = config(&collapse(40, 30, 10, 20, "model = \"newtonian\"\nviscosity = 0.05"));
    let mut s = cpu(&l);
    let m0 = s.state.total_mass();
    for step in 0..400 {
        s.advance(1).unwrap();
        let m = s.state.total_mass();
        assert!(((m - m0) / m0).abs() < 1e-12, "step {step}: mass {m} vs {m0}");
    }
}

#[test]
fn mass_conserved_to_1e6_over_10000_steps_of_a_collapsing_column() {
    let l = config(&collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35"));
    let mut s = cpu(&l);
    let m0 = s.state.total_mass();
    let front0 = (0..40).filter(|&i| s.state.surface[i].fill >= 0.5).max().unwrap();
    s.advance(10_000).unwrap();
    let m = s.state.total_mass();
    let front = (0..40).filter(|&i| s.state.surface[i].fill >= 0.5).max().unwrap();
    eprintln!("10000 steps: relative mass change {:.2e}, front {front0} -> {front} cells", (m - m0) / m0);
    assert!(((m - m0) / m0).abs() < 1e-6);
    assert!(front > front0 + 5, "the column did not collapse");
}

#[test]
fn thin_film_and_detaching_droplet_run_without_nan() {
    // a film one cell thick sliding along the floor
    let film = collapse(60, 20, 60, 1, "model = \"newtonian\"\nviscosity = 0.05").replace(
        "[scene]",
        "[scene]\n",
    );
    let mut l = config(&film);
    l.config.lbm.initial_velocity = [0.05, 0.0, 0.0];
    let mut s = cpu(&l);
    let m0 = s.state.total_mass();
    s.advance(2000).unwrap();
    assert!(s.state.cell.iter().all(|c| c.rho.is_finite() && c.mass.is_finite() && c.u.iter().all(|v| v.is_finite())));
    assert!(((s.state.total_mass() - m0) / m0).abs() < 1e-9);
    // a block released in the air: it detaches from nothing, falls, splashes
    let drop = collapse(30, 40, 6, 6, "model = \"newtonian\"\nviscosity = 0.05").replace(
        "block_min = [0.0, 0.0, 0.0]",
        "block_min = [0.012, 0.0, 0.025]",
    ).replace("block_max = [0.006, 0.001, 0.006]", "block_max = [0.018, 0.001, 0.031]");
    let l = config(&drop);
    let mut s = cpu(&l);
    let m0 = s.state.total_mass();
    let mut fell = false;
    for _ in 0..30 {
        s.advance(100).unwrap();
        assert!(s.state.cell.iter().all(|c| c.rho.is_finite() && c.u.iter().all(|v| v.is_finite())), "NaN in the droplet");
        fell |= s.state.flags[s.state.topo.index([15, 0, 0])] & 3 != 0;
    }
    assert!(fell, "the droplet never reached the floor");
    assert!(((s.state.total_mass() - m0) / m0).abs() < 1e-9);
}
