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

/// A collapse in a box with walls, and one with a periodic pair (40 x 30 x 10 nodes).
fn two_collapses() -> [String; 2] {
    [
        collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35"),
        collapse(40, 30, 10, 20, "model = \"newtonian\"\nviscosity = 0.05").replace("[lbm]\n", "[lbm]\nboundaries = [\"periodic\", \"periodic\", \"periodic\", \"periodic\", \"wall\", \"wall\"]\n"),
    ]
}

/// Types, node state, fill and excess of every node, and the populations of every node that
/// is not gas, equal to the bit.
fn assert_same_state(a: &granflow::lbm::state::Lattice, b: &granflow::lbm::state::Lattice, step: usize) {
    use granflow::lbm::state::{GAS, TYPE_MASK};
    assert_eq!(a.flags, b.flags, "step {step}: types");
    for n in 0..a.flags.len() {
        assert_eq!(a.cell[n], b.cell[n], "step {step}, node {n}: state");
        assert_eq!(a.surface[n], b.surface[n], "step {step}, node {n}: fill and excess");
        if a.flags[n] & TYPE_MASK != GAS {
            assert_eq!(a.f[n], b.f[n], "step {step}, node {n}: populations");
        }
    }
}

/// The active tiles give the dense step's result bit for bit: a collapse in a box with a
/// wall, a periodic pair and a thin periodic axis, and a droplet that detaches (material
/// leaves tiles, which go inactive, and reaches new ones). After every step the receiver
/// counts that `surface_finalize` keeps between steps that change no type are those of the
/// types at every liquid node, on both.
#[test]
fn active_tiles_give_the_dense_result_bit_for_bit() {
    use granflow::lbm::state::{receivers, LIQUID, TYPE_MASK};
    let kept_counts_hold = |s: &granflow::lbm::step::CpuLbm, step: usize| {
        let counts = s.receiver_counts().expect("counted in the first step");
        for n in 0..s.state.flags.len() {
            if s.state.flags[n] & TYPE_MASK == LIQUID {
                assert_eq!(usize::from(counts[n]), receivers(&s.state.topo, &s.state.flags, n), "step {step}, node {n}: kept receiver count");
            }
        }
    };
    for text in two_collapses() {
        let l = config(&text);
        let (p, lat) = scene(&l);
        let mut tiled = granflow::lbm::step::CpuLbm::new(p.clone(), lat.clone());
        let mut dense = granflow::lbm::step::CpuLbm::dense(p, lat);
        let (active0, all) = tiled.tile_counts();
        assert!(active0 < all, "every tile active from the start ({active0} of {all})");
        let mut changed = false;
        let mut steps_without_change = 0;
        for step in 0..1500 {
            let before = tiled.state.flags.clone();
            tiled.step();
            dense.step();
            steps_without_change += usize::from(before == tiled.state.flags);
            kept_counts_hold(&tiled, step);
            kept_counts_hold(&dense, step);
            assert_same_state(&tiled.state, &dense.state, step);
            changed |= tiled.tile_counts().0 != active0;
        }
        assert!(changed, "the active tiles never followed the material");
        assert!(steps_without_change > 100, "{steps_without_change} steps kept the types: the kept counts were not read");
        eprintln!("active tiles {active0} -> {} of {all}; {steps_without_change} of 1500 steps kept the types", tiled.tile_counts().0);
    }
}

/// The CPU step's shortcuts (the exchange folded into `stream_collide`, `surface_convert`
/// left out in a step where `surface_mark` marked no cell) give the step with every pass
/// run, bit for bit: 1500 steps of two collapses, most of whose steps convert nothing.
#[test]
fn the_steps_shortcuts_are_the_step_with_every_pass() {
    for text in two_collapses() {
        let (p, lat) = scene(&config(&text));
        let mut short = granflow::lbm::step::CpuLbm::new(p.clone(), lat.clone());
        let mut every = granflow::lbm::step::CpuLbm::new(p, lat);
        for step in 0..1500 {
            short.step();
            every.step_every_pass();
            assert_same_state(&short.state, &every.state, step);
        }
        assert!(short.conversions_skipped() > 100, "only {} steps skipped the conversions", short.conversions_skipped());
        assert_eq!(every.conversions_skipped(), 0);
        eprintln!("{} of 1500 steps without a marked cell", short.conversions_skipped());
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

/// The CPU solver of `configs/column_lbm.toml` on a lattice of spacing `dx` [m] and time
/// step `dt` [s].
fn column_lbm(dx: f64, dt: f64) -> granflow::lbm::step::CpuLbm {
    let text = include_str!("../configs/column_lbm.toml");
    let sets = [format!("lbm.unit_length={dx}"), format!("lbm.unit_time={dt}")];
    cpu(&granflow::scene::load_str(text, std::path::Path::new("configs/column_lbm.toml"), &sets).unwrap())
}

/// The a = 4 column on a coarse lattice at the reference tau_min = 0.500001: stray, nearly
/// empty surface cells used to sit at tau_min with nothing acting on them and blow the run
/// up (Mach 9000 at t = 0.35 s at dx = 3.2 mm); now the speed stays bounded.
#[test]
fn the_column_at_tau_min_stays_below_the_free_fall_speed() {
    let mut s = column_lbm(6.4e-3, 1.6e-5);
    let m0 = s.state.total_mass();
    let u_fall = s.params.units.velocity_to_lattice((2.0 * 9.81 * 0.14_f64).sqrt());
    let mut umax_seen: f64 = 0.0;
    for _ in 0..50 {
        s.advance(750).unwrap(); // 0.6 s in all
        let st = &s.state;
        let umax = (0..st.flags.len())
            .filter(|&n| matches!(st.flags[n] & 3, 1 | 2))
            .map(|n| st.cell[n].u.iter().map(|v| v * v).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        umax_seen = umax_seen.max(umax);
        assert!(umax < 1.5 * u_fall, "speed {umax} above 1.5 x the free-fall speed {u_fall}");
    }
    eprintln!("coarse column, 0.6 s: largest speed {:.2} of the free-fall speed", umax_seen / u_fall);
    assert!(((s.state.total_mass() - m0) / m0).abs() < 1e-10);
}

/// The a = 4 column on the coarse lattice (dx = 3.2 mm, plain BGK), 1 s: the mechanical
/// energy of the material never rises above its lowest value by more than 0.5% of the
/// initial potential energy. Before `FRAGMENT_CORE` a speck hanging above the pile (one
/// liquid cell among interface cells of fill 0.01-0.03, which mass tracking cannot move)
/// gained speed under gravity for good: the energy rose by 1% by 0.72 s and 3% by 1 s.
#[test]
fn the_coarse_column_never_gains_mechanical_energy() {
    let mut s = column_lbm(3.2e-3, 8e-6);
    let (topo, dx, g) = (s.state.topo, s.params.units.dx, 9.81);
    let energy = |s: &mut granflow::lbm::step::CpuLbm| {
        let m = granflow::lbm::measure::measure(&topo, &s.fields().unwrap(), dx, g);
        (m.kinetic + m.potential, m.potential, m.kinetic)
    };
    let (e0, pe0, _) = energy(&mut s);
    let (mut lowest, mut worst, mut last_kinetic) = (e0, 0.0f64, 0.0);
    for _ in 0..50 {
        s.advance(2500).unwrap(); // 1 s in all
        let (e, _, k) = energy(&mut s);
        lowest = lowest.min(e);
        worst = worst.max((e - lowest) / pe0);
        last_kinetic = k;
    }
    eprintln!("coarse column, 1 s: largest rise of the mechanical energy {:.2e} of the initial potential energy; kinetic energy at 1 s {last_kinetic:.2e} J", worst);
    assert!(worst < 5e-3, "the mechanical energy rose by {worst} of the initial potential energy");
}

/// Collapses for the checks of `stream_collide`: walls, slip faces, an obstacle, the
/// surface and the bulk; BGK and the regularised collision, constant and per-node tau; two
/// dimensions and three.
fn stream_cases() -> Vec<String> {
    let obstacle = "\n[[obstacles]]\nkind = \"box\"\nname = \"block\"\nmin = [0.015, 0.0, 0.0]\nmax = [0.018, 0.001, 0.004]\n";
    vec![
        collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35"),
        collapse(40, 30, 10, 20, "model = \"newtonian\"\nviscosity = 0.05").replace("[lbm]\n", "[lbm]\nboundaries = [\"slip\", \"slip\", \"periodic\", \"periodic\", \"slip\", \"wall\"]\nslip_coefficient = 0.7\n") + obstacle,
        collapse(40, 30, 10, 20, "model = \"bingham\"\nplastic_viscosity = 0.05\nyield_stress = 2.0\ntau_scheme = \"previous\"").replace("[lbm]\n", "[lbm]\ncollision = \"regularized\"\nbulk_relaxation_time = 1.0\n") + obstacle,
        // three dimensions: a block 5 cells deep in a box 9 cells deep
        collapse(24, 20, 10, 14, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35").replace("size = [0.024, 0.001,", "size = [0.024, 0.009,").replace("block_max = [0.01, 0.001,", "block_max = [0.01, 0.005,"),
    ]
}

/// `stream_collide` collides groups of four nodes together (`LANES`): every node's
/// populations, state and link forces are those of `stream_collide_node` alone, bit for
/// bit, at walls, slip faces, an obstacle, the surface and in the bulk, for BGK and the
/// regularised collision, constant and per-node tau; the nodes deep in the material
/// (`mark_deep`) stream without reading their sources' types there.
#[test]
fn nodes_collided_in_groups_are_nodes_collided_alone() {
    use granflow::lbm::cpu::stream_collide::{mark_deep, stream_collide, stream_collide_node, StreamInput};
    use granflow::lbm::tiles::Tiles;
    use std::sync::atomic::AtomicU32;
    for text in stream_cases() {
        let mut s = cpu(&config(&text));
        s.advance(300).unwrap();
        let (p, lat) = (&s.params, &s.state);
        let nodes = Tiles::new(lat.topo, &lat.flags, false).nodes().to_vec();
        eprintln!("lattice {:?}: {} active nodes", lat.topo.dims, nodes.len());
        let marks = |n: usize| (0..n).map(|_| AtomicU32::new(0)).collect::<Vec<_>>();
        let (mark_a, mark_b) = (marks(lat.flags.len()), marks(lat.flags.len()));
        // the grouped pass takes the deep nodes' short streaming, the node-by-node one never
        let mut deep = vec![false; lat.flags.len()];
        mark_deep(&lat.topo, &lat.flags, &nodes, &mut deep);
        let deep_nodes = deep.iter().filter(|&&d| d).count();
        assert!(deep_nodes > 50, "only {deep_nodes} deep nodes: a weak test");
        let input = |mark, deep| StreamInput { f: &lat.f, flags: &lat.flags, surface: &lat.surface, pressure: None, mark: Some(mark), exchange: true, deep };
        let (mut fa, mut ca, mut la) = (lat.f.clone(), lat.cell.clone(), lat.force.clone());
        stream_collide(p, &lat.topo, &input(&mark_a[..], Some(&deep[..])), &nodes, &mut fa, &mut ca, &mut la);
        let (mut fb, mut cb, mut lb) = (lat.f.clone(), lat.cell.clone(), lat.force.clone());
        for &n in &nodes {
            let n = n as usize;
            stream_collide_node(p, &lat.topo, &input(&mark_b[..], None), n, &mut fb[n], &mut cb[n], &mut lb[n]);
        }
        let streamed = nodes.iter().filter(|&&n| matches!(lat.flags[n as usize] & 3, 1 | 2)).count();
        assert!(streamed > 100, "only {streamed} nodes stream: a weak test");
        for &n in &nodes {
            let n = n as usize;
            assert_eq!(fa[n].map(f64::to_bits), fb[n].map(f64::to_bits), "node {n}: populations");
            assert_eq!(ca[n], cb[n], "node {n}: state");
            assert_eq!(la[n], lb[n], "node {n}: link forces");
            assert_eq!(mark_a[n].load(std::sync::atomic::Ordering::Relaxed), mark_b[n].load(std::sync::atomic::Ordering::Relaxed), "node {n}: mark");
        }
        assert!(la.iter().any(|l| l[0] != 0.0 || l[2] != 0.0) || !text.contains("obstacles"), "no link force on the obstacle");
    }
}

/// The CPU step folds the interface mass exchange into `stream_collide`
/// (`StreamInput::exchange`); the per-pass comparison with the GPU runs `surface_exchange`
/// on its own first. Both give the same populations, masses and marks, bit for bit, in the
/// cases of [`stream_cases`] (at slip faces the exchange reads the mirrored populations
/// too).
#[test]
fn the_exchange_folded_into_stream_collide_is_the_exchange_pass_to_the_bit() {
    use granflow::lbm::cpu::stream_collide::{stream_collide, StreamInput};
    use granflow::lbm::cpu::surface_exchange::surface_exchange;
    use granflow::lbm::tiles::Tiles;
    use std::sync::atomic::{AtomicU32, Ordering};
    for text in stream_cases() {
        let mut s = cpu(&config(&text));
        s.advance(300).unwrap();
        let (p, lat) = (&s.params, &s.state);
        let nodes = Tiles::new(lat.topo, &lat.flags, false).nodes().to_vec();
        let marks = || (0..lat.flags.len()).map(|_| AtomicU32::new(0)).collect::<Vec<_>>();
        let (mark_a, mark_b) = (marks(), marks());
        // the exchange on its own, then stream_collide
        let (mut fa, mut ca, mut la) = (lat.f.clone(), lat.cell.clone(), lat.force.clone());
        surface_exchange(p, &lat.topo, &lat.f, &lat.flags, &lat.surface, &nodes, &mut ca);
        let exchanged = ca.iter().zip(&lat.cell).filter(|(a, b)| a.mass != b.mass).count();
        let input = StreamInput { f: &lat.f, flags: &lat.flags, surface: &lat.surface, pressure: None, mark: Some(&mark_a[..]), exchange: false, deep: None };
        stream_collide(p, &lat.topo, &input, &nodes, &mut fa, &mut ca, &mut la);
        // folded in
        let (mut fb, mut cb, mut lb) = (lat.f.clone(), lat.cell.clone(), lat.force.clone());
        let input = StreamInput { f: &lat.f, flags: &lat.flags, surface: &lat.surface, pressure: None, mark: Some(&mark_b[..]), exchange: true, deep: None };
        stream_collide(p, &lat.topo, &input, &nodes, &mut fb, &mut cb, &mut lb);
        let interface = nodes.iter().filter(|&&n| lat.flags[n as usize] & 3 == 1).count();
        eprintln!("lattice {:?}: {interface} interface cells, {exchanged} with a mass exchange", lat.topo.dims);
        assert!(exchanged > 20, "only {exchanged} cells exchange mass: a weak test");
        for n in 0..lat.flags.len() {
            assert_eq!(fa[n].map(f64::to_bits), fb[n].map(f64::to_bits), "node {n}: populations");
            assert_eq!(ca[n].mass.to_bits(), cb[n].mass.to_bits(), "node {n}: mass");
            assert_eq!(ca[n], cb[n], "node {n}: state");
            assert_eq!(la[n], lb[n], "node {n}: link forces");
            assert_eq!(mark_a[n].load(Ordering::Relaxed), mark_b[n].load(Ordering::Relaxed), "node {n}: mark");
        }
    }
}
