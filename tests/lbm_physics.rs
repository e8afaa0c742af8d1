//! LBM physics against analytic solutions (physics.md 2.2-2.5): Poiseuille flow with its
//! order of convergence, the Bingham plug flow, a fluid at rest with the hydrostatic
//! pressure, and the regularised limits tau_min and tau_max.

mod lbm_common;
use granflow::lbm::step::LbmBackend;
use lbm_common::*;

/// A force-driven channel between no-slip walls at z = 0 and z = h (periodic x, y), full
/// of fluid (no free surface). Lattice: dx = 1 mm, dt = 1 ms, rho = 1000, so nu_lattice =
/// 1000 nu and g_lattice = 1e-3 g.
fn channel(h: usize, rheology: &str, g_x: f64, tau_max: f64, extra: &str) -> String {
    format!(
        r#"
[solvers]
dem = false
lbm = true
free_surface = false
[run]
max_time = 1.0
gravity = [{g_x}, 0.0, 0.0]
[domain]
size = [1.0e-3, 1.0e-3, {hz}]
[lbm]
unit_length = 1.0e-3
unit_time = 1.0e-3
unit_density = 1000.0
tau_min = 0.5001
tau_max = {tau_max}
boundaries = ["periodic", "periodic", "periodic", "periodic", "wall", "wall"]
{extra}
[rheology]
{rheology}
[scene]
kind = "fluid_block"
"#,
        hz = h as f64 * 1e-3
    )
}

/// Run to steady state and return u_x(z) in lattice units.
fn profile(text: &str, steps: u64) -> Vec<f64> {
    let l = config(text);
    let mut s = cpu(&l);
    s.advance(steps).unwrap();
    let nz = s.state.topo.dims[2];
    (0..nz).map(|k| s.state.cell[s.state.topo.index([0, 0, k])].u[0]).collect()
}

/// Poiseuille: u(z) = g z (h - z) / (2 nu) with the walls half-way between nodes.
fn poiseuille_error(h: usize) -> f64 {
    // tau = 0.8: nu = 0.1 lattice = 1e-4 m^2/s, eta = 0.1 Pa s; u_max = 0.01 lattice
    let nu = 0.1;
    let g = 0.01 * 8.0 * nu / (h * h) as f64;
    let u = profile(&channel(h, "model = \"newtonian\"\nviscosity = 0.1", g * 1e3, 2.0, ""), (12.0 * (h * h) as f64 / nu) as u64);
    let umax = g * (h * h) as f64 / (8.0 * nu);
    u.iter()
        .enumerate()
        .map(|(k, v)| {
            let z = k as f64 + 0.5;
            (v - g * z * (h as f64 - z) / (2.0 * nu)).abs() / umax
        })
        .fold(0.0, f64::max)
}

#[test]
fn poiseuille_profile_below_one_percent_and_second_order() {
    let e8 = poiseuille_error(8);
    let e16 = poiseuille_error(16);
    let e32 = poiseuille_error(32);
    eprintln!("Poiseuille max error / u_max: h = 8: {e8:.3e}, 16: {e16:.3e}, 32: {e32:.3e}");
    assert!(e16 < 0.01 && e32 < 0.01, "errors {e16} {e32}");
    let order = (e8 / e32).log2() / 2.0;
    eprintln!("observed order {order:.2}");
    assert!(order > 1.8, "convergence order {order} (errors {e8} {e16} {e32})");
}

#[test]
fn bingham_channel_has_the_analytic_plug() {
    // eta_B = 0.1 Pa s (nu_B = 0.1 lattice), yield stress so that the plug is the middle
    // half: sigma_y = rho g h / 4. tau_max = 6 caps the plug viscosity at nu_max = 11/6:
    // the regularised (bi-viscous) law has its own analytic profile, which the lattice must
    // reproduce; the ideal Bingham plug differs from it by the regularisation alone.
    let h = 32usize;
    let nu = 0.1;
    let tau_max = 6.0;
    let nu_max = (tau_max - 0.5) / 3.0;
    let g = 0.016 * 8.0 * nu / (h * h) as f64;
    let sigma_y_lat = g * h as f64 / 4.0;
    let sigma_y = sigma_y_lat * 1000.0; // stress unit rho dx^2 / dt^2 = 1000 Pa here
    let rheo = format!("model = \"bingham\"\nplastic_viscosity = 0.1\nyield_stress = {sigma_y}");
    let u = profile(&channel(h, &rheo, g * 1e3, tau_max, ""), 60000);
    let half = h as f64 / 2.0;
    let yp = sigma_y_lat / g;
    let sheared = |y: f64| (g / 2.0 * (half * half - y * y) - sigma_y_lat * (half - y)) / nu;
    let bingham = |z: f64| sheared((z - half).abs().max(yp));
    // bi-viscous: nu_max below the shear rate where nu_B + sigma_y / gamma_dot = nu_max
    let yc = sigma_y_lat * nu_max / ((nu_max - nu) * g);
    let biviscous = |z: f64| {
        let y = (z - half).abs();
        if y >= yc {
            sheared(y)
        } else {
            sheared(yc) + g / (2.0 * nu_max) * (yc * yc - y * y)
        }
    };
    let umax = bingham(half);
    let err = |f: &dyn Fn(f64) -> f64| u.iter().enumerate().map(|(k, v)| (v - f(k as f64 + 0.5)).abs() / umax).fold(0.0, f64::max);
    let (e_bi, e_bingham) = (err(&biviscous), err(&bingham));
    eprintln!("Bingham: plug half-width {yp} nodes, u_plug = {umax:.4e}; max error / u_plug against the regularised law {e_bi:.3e}, against the ideal plug {e_bingham:.3e}");
    assert!(e_bi < 0.04, "Bingham profile error {e_bi} against the bi-viscous solution");
    assert!(e_bingham < 0.1, "regularisation error {e_bingham}");
}

fn rest_box(free_surface: bool) -> String {
    format!(
        r#"
[solvers]
dem = false
lbm = true
free_surface = {free_surface}
[run]
max_time = 1.0
gravity = [0.0, 0.0, -9.81]
[domain]
size = [0.012, 0.001, 0.024]
[lbm]
unit_length = 1.0e-3
unit_time = 2.0e-4
unit_density = 1000.0
boundaries = ["wall", "wall", "periodic", "periodic", "wall", "wall"]
[rheology]
model = "newtonian"
viscosity = 0.05
[scene]
kind = "fluid_block"
block_min = [0.0, 0.0, 0.0]
block_max = [0.012, 0.001, 0.016]
"#
    )
}

#[test]
fn fluid_at_rest_stays_at_rest_with_hydrostatic_pressure() {
    for fs in [false, true] {
        let l = config(&rest_box(fs));
        let mut s = cpu(&l);
        let g = -s.params.gravity[2];
        s.advance(3000).unwrap();
        let st = &s.state;
        let umax = st.cell.iter().zip(&st.flags).filter(|(_, f)| matches!(**f & 3, 1 | 2)).map(|(c, _)| c.u.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max);
        // pressure gradient in the liquid column at x = 6: dp/dz = -rho g
        let col: Vec<f64> = (2..12).map(|k| st.cell[st.topo.index([6, 0, k])].rho / 3.0).collect();
        let slope = (col[col.len() - 1] - col[0]) / (col.len() - 1) as f64;
        // dp/dz = -rho g with the mean density of the column
        let rho_mean: f64 = (2..12).map(|k| st.cell[st.topo.index([6, 0, k])].rho).sum::<f64>() / 10.0;
        let expected = -rho_mean * g;
        // free-fall speed over the fluid height, for scale
        let u_scale = (2.0 * g * 16.0_f64).sqrt();
        eprintln!("free_surface = {fs}: max spurious speed {umax:.2e} ({:.1e} of sqrt(2 g h)), dp/dz = {slope:.5e} vs {expected:.5e}", umax / u_scale);
        assert!(umax < 1e-3 * u_scale, "spurious speed {umax}");
        assert!((slope / expected - 1.0).abs() < 0.005, "hydrostatic slope {slope} vs {expected}");
    }
}

#[test]
fn tau_pinned_at_tau_max_keeps_a_block_rigid_and_tau_min_runs_stably() {
    // a huge yield stress: tau sits at tau_max everywhere, and the block is a fluid of
    // viscosity eta_max = rho dx^2 (tau_max - 1/2) / (3 dt) = 43 Pa s here: it may only
    // creep, at most at the viscous speed rho g H^2 / eta_max, and must keep its shape
    // over 0.02 s (tau far above ~2 is not a remedy: BGK turns ballistic there)
    let text = collapse(40, 30, 10, 20, "model = \"bingham\"\nplastic_viscosity = 0.05\nyield_stress = 1.0e6")
        .replace("unit_time = 2.0e-4", "unit_time = 1.0e-5")
        .replace("tau_max = 2.0", "tau_max = 1.8");
    let l = config(&text);
    let mut s = cpu(&l);
    let front0 = front(&s);
    s.advance(2000).unwrap();
    let taus: Vec<f64> = s.state.cell.iter().zip(&s.state.flags).filter(|(_, f)| **f & 3 == 2).map(|(c, _)| c.tau).collect();
    assert!(taus.iter().all(|&t| t == 1.8), "tau not pinned at tau_max");
    let umax = s.state.cell.iter().zip(&s.state.flags).filter(|(_, f)| matches!(**f & 3, 1 | 2)).map(|(c, _)| c.u[0].abs().max(c.u[2].abs())).fold(0.0, f64::max);
    let eta_max = (1.8 - 0.5) / 3.0;
    let u_viscous = -s.params.gravity[2] * 400.0 / eta_max;
    eprintln!("rigid block: front {front0} -> {} cells, max speed {umax:.3e} = {:.2e} of rho g H^2 / eta_max", front(&s), umax / u_viscous);
    assert!(front(&s) <= front0 + 1, "the rigid block flowed");
    assert!(umax < u_viscous, "the rigid block moves at {umax}");
    // eta_0 = 0 frictional: tau reaches tau_min where the flow shears; no NaN
    let l = config(&collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.0\nfriction_coefficient = 0.35"));
    let mut s = cpu(&l);
    let m0 = s.state.total_mass();
    s.advance(1500).unwrap();
    let tmin = s.state.cell.iter().zip(&s.state.flags).filter(|(_, f)| matches!(**f & 3, 1 | 2)).map(|(c, _)| c.tau).fold(f64::MAX, f64::min);
    assert!(s.state.cell.iter().all(|c| c.rho.is_finite() && c.u.iter().all(|v| v.is_finite())));
    assert!(tmin < 0.52, "tau never approached tau_min: {tmin}");
    assert!(((s.state.total_mass() - m0) / m0).abs() < 1e-10);
    assert!(front(&s) > front0, "the frictional column did not collapse");
}

fn front(s: &granflow::lbm::step::CpuLbm) -> usize {
    let st = &s.state;
    (0..st.topo.dims[0]).filter(|&i| st.surface[st.topo.index([i, 0, 0])].fill >= 0.5).max().unwrap_or(0)
}

#[test]
fn regularized_collision_with_bulk_time_keeps_poiseuille_and_damps_sound() {
    // shear flow: unchanged by the bulk relaxation time
    let h = 16usize;
    let nu = 0.1;
    let g = 0.01 * 8.0 * nu / (h * h) as f64;
    let u = profile(
        &channel(h, "model = \"newtonian\"\nviscosity = 0.1", g * 1e3, 2.0, "collision = \"regularized\"\nbulk_relaxation_time = 1.0"),
        (12.0 * (h * h) as f64 / nu) as u64,
    );
    let umax = g * (h * h) as f64 / (8.0 * nu);
    let err = u.iter().enumerate().map(|(k, v)| (v - g * (k as f64 + 0.5) * (h as f64 - k as f64 - 0.5) / (2.0 * nu)).abs() / umax).fold(0.0, f64::max);
    eprintln!("regularised + tau_b = 1 Poiseuille h = 16: max error / u_max {err:.3e}");
    assert!(err < 0.01);
    // a standing sound wave in a periodic box at nearly zero viscosity: the bulk time damps it
    let amplitude = |bulk: &str| {
        let text = channel(64, "model = \"newtonian\"\nviscosity = 0.0001", 0.0, 2.0, &format!("collision = \"regularized\"\n{bulk}"))
            .replace("\"wall\", \"wall\"]", "\"periodic\", \"periodic\"]")
            .replace("tau_min = 0.5001", "tau_min = 0.50001");
        let l = config(&text);
        let (p, mut lat) = scene(&l);
        let nz = lat.topo.dims[2];
        for z in 0..nz {
            let rho = 1.0 + 1e-3 * (2.0 * std::f64::consts::PI * z as f64 / nz as f64).cos();
            for i in 0..19 {
                lat.f[z][i] = granflow::lbm::lattice::feq_dev(i, rho, [0.0; 3]);
            }
            lat.cell[z].rho = rho;
        }
        let mut s = granflow::lbm::step::CpuLbm::new(p, lat);
        s.advance(2000).unwrap();
        s.state.f.iter().map(|f| f.iter().sum::<f64>().abs()).fold(0.0, f64::max)
    };
    let (undamped, damped) = (amplitude(""), amplitude("bulk_relaxation_time = 1.0"));
    eprintln!("sound wave after 2000 steps: density amplitude {undamped:.3e} (tau_b = tau), {damped:.3e} (tau_b = 1)");
    // standing wave: amplitude 1e-3 cos(omega t) exp(-Gamma t), omega = c_s k,
    // Gamma = k^2 (4/3 nu + nu_b) / 2 with nu_b = 2/9 (tau_b - 1/2)
    let k = 2.0 * std::f64::consts::PI / 64.0;
    let phase = (k * (1.0f64 / 3.0).sqrt() * 2000.0).cos().abs();
    let gamma = k * k * (2.0 / 9.0 * 0.5) / 2.0;
    let expected = 1e-3 * phase * (-gamma * 2000.0).exp();
    eprintln!("expected with tau_b = 1: {expected:.3e}");
    assert!((damped / expected - 1.0).abs() < 0.1, "bulk damping {damped} vs {expected}");
    assert!(undamped > 0.9e-3 * phase, "the wave decays without bulk relaxation: {undamped}");
}

#[test]
fn momentum_exchange_on_a_submerged_obstacle_is_its_buoyancy() {
    // the full box at rest with a 4 x 1 x 4 mm block in the middle: F = rho g V upward
    let text = rest_box(false) + "\n[[obstacles]]\nkind = \"box\"\nname = \"block\"\nmin = [0.004, 0.0, 0.008]\nmax = [0.008, 0.001, 0.012]\n";
    let l = config(&text);
    let mut s = cpu(&l);
    s.advance(3000).unwrap();
    let st = &s.state;
    let solid = st.flags.iter().filter(|f| **f & 3 == 3).count();
    let f: [f64; 3] = std::array::from_fn(|a| st.force.iter().map(|x| x[a]).sum::<f64>());
    let u = s.params.units;
    let fz = u.force_to_si(f[2]);
    // rho g V with the density of the fluid beside the block (lattice rho is 1.007 there)
    let rho_side: f64 = (8..12).map(|k| st.cell[st.topo.index([1, 0, k])].rho).sum::<f64>() / 4.0;
    let buoyancy = 1000.0 * rho_side * 9.81 * solid as f64 * 1e-9;
    eprintln!("submerged block of {solid} nodes: F = ({:.3e}, {:.3e}, {fz:.4e}) N, rho g V = {buoyancy:.4e} N", u.force_to_si(f[0]), u.force_to_si(f[1]));
    assert_eq!(solid, 16);
    assert!((fz / buoyancy - 1.0).abs() < 0.015, "buoyancy {fz} vs {buoyancy}");
    assert!(u.force_to_si(f[0]).abs() < 1e-3 * buoyancy);
}
