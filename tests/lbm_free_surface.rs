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
