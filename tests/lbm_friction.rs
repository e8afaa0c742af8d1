//! The frictional (Coulomb) rheology on a layer (physics.md 2.3, scenes.md 2): a layer of
//! the column's material (tan(phi) = 0.35, eta_0 = 0.001 Pa s, regularised collision with
//! tau_b = 1, pressure from the lattice density) on a periodic no-slip floor holds below
//! the friction angle, accelerates at g (sin(theta) - mu cos(theta)) above it, and a layer
//! sliding on a level floor stops at the rate mu g. Coarse lattice (dx = 3.2 mm,
//! dt = 8 us: the same tau range as the reference 1.6 mm / 2 us).

mod lbm_common;
use granflow::lbm::state::{INTERFACE, LIQUID, TYPE_MASK};
use granflow::lbm::step::{CpuLbm, LbmBackend};
use lbm_common::*;

const MU: f64 = 0.35;
const G: f64 = 9.81;

/// A layer 25.6 mm (8 cells) deep filling a periodic box 99.2 mm long, gravity tilted by
/// `theta_deg` along x, initial velocity `u0` [m/s] along x.
fn layer(theta_deg: f64, u0: f64) -> CpuLbm {
    let t = theta_deg.to_radians();
    cpu(&config(&format!(
        r#"
[solvers]
dem = false
lbm = true
[run]
max_time = 1.0
gravity = [{gx}, 0.0, {gz}]
[domain]
size = [0.0992, 0.0032, 0.0512]
[lbm]
unit_length = 3.2e-3
unit_time = 8.0e-6
unit_density = 1713.0
tau_min = 0.500001
tau_max = 1.8
boundaries = ["periodic", "periodic", "periodic", "periodic", "wall", "wall"]
collision = "regularized"
bulk_relaxation_time = 1.0
initial_velocity = [{u0}, 0.0, 0.0]
[rheology]
model = "frictional"
friction_coefficient = {MU}
viscosity = 0.001
[scene]
kind = "fluid_block"
block_min = [0.0, 0.0, 0.0]
block_max = [0.0992, 0.0032, 0.0256]
"#,
        gx = G * t.sin(),
        gz = -G * t.cos(),
    )))
}

/// Mass-weighted mean velocity along x of the material [m/s].
fn mean_u(s: &CpuLbm) -> f64 {
    let st = &s.state;
    let (mut m, mut mu) = (0.0, 0.0);
    for (n, c) in st.cell.iter().enumerate() {
        if matches!(st.flags[n] & TYPE_MASK, LIQUID | INTERFACE) {
            m += c.mass;
            mu += c.mass * c.u[0];
        }
    }
    s.params.units.velocity_to_si(mu / m)
}

fn steps(s: &CpuLbm, seconds: f64) -> u64 {
    (seconds / s.params.units.dt).round() as u64
}

#[test]
fn a_frictional_layer_holds_below_the_friction_angle_and_slides_above_it() {
    // 15 deg < atan(0.35) = 19.3 deg: at most the creep of a fluid of eta_max
    // (rho g h^2 sin(theta) / (2 eta_max) = 1.5 mm/s at the surface), and not growing
    let mut s = layer(15.0, 0.0);
    let n = steps(&s, 0.05);
    s.advance(n).unwrap();
    let u1 = mean_u(&s);
    s.advance(n).unwrap();
    let u2 = mean_u(&s);
    eprintln!("15 deg: mean speed {u1:.2e} m/s at 0.05 s, {u2:.2e} m/s at 0.1 s");
    assert!(u2.abs() < 2e-3, "the layer flows at 15 deg: {u2} m/s");
    assert!(u2.abs() < 1.2 * u1.abs() + 1e-5, "the creep grows: {u1} -> {u2} m/s");
    // 25 deg: a rigid slide on its base, a = g (sin - mu cos)
    let mut s = layer(25.0, 0.0);
    s.advance(steps(&s, 0.1)).unwrap();
    let t = 25f64.to_radians();
    let want = G * (t.sin() - MU * t.cos()) * 0.1;
    let got = mean_u(&s);
    eprintln!("25 deg: mean speed {got:.4} m/s at 0.1 s, g (sin - mu cos) t = {want:.4}");
    assert!((got - want).abs() < 0.05 * want, "25 deg: {got} m/s against {want}");
}

#[test]
fn a_sliding_layer_stops_at_the_rate_mu_g() {
    let mut s = layer(0.0, 1.0);
    s.advance(steps(&s, 0.15)).unwrap();
    let want = 1.0 - MU * G * 0.15;
    let got = mean_u(&s);
    eprintln!("level slide from 1 m/s: {got:.4} m/s at 0.15 s, 1 - mu g t = {want:.4}");
    assert!((got - want).abs() < 0.03, "at 0.15 s: {got} m/s against {want}");
    // it stops at 1 / (mu g) = 0.29 s and stays at rest
    s.advance(steps(&s, 0.2)).unwrap();
    let rest = mean_u(&s);
    eprintln!("at 0.35 s: {rest:.2e} m/s");
    assert!(rest.abs() < 1e-3, "still moving at 0.35 s: {rest} m/s");
}
