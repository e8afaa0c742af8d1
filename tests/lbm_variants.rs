//! The general stream-collide pass is compiled once per combination of switched-on parts
//! (`granflow::lbm::features::Switches`): a scene runs the variant built with its parts
//! only. Each variant gives the populations, node state, link forces and marks of the pass
//! with every part compiled in (`AllParts`, taken or not at run time), bit for bit.

mod lbm_common;
use granflow::lbm::cpu::stream_collide::{stream_collide, stream_collide_node, stream_collide_with, StreamInput};
use granflow::lbm::features::{AllParts, Features};
use granflow::lbm::state::CellState;
use granflow::lbm::step::LbmBackend;
use granflow::lbm::tiles::Tiles;
use lbm_common::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// A 3D box 10 x 6 x 12 mm (dx = 1 mm) full of fluid: periodic in x and y, `faces_z` at
/// z = 0 and the top, driven by `gravity` and an initial velocity along x.
fn box_flow(rheology: &str, gravity: [f64; 3], faces_z: [&str; 2], lbm: &str, more: &str) -> String {
    format!(
        r#"
[solvers]
dem = false
lbm = true
free_surface = false
[run]
max_time = 1.0
gravity = [{}, {}, {}]
[domain]
size = [0.010, 0.006, 0.012]
[lbm]
unit_length = 1.0e-3
unit_time = 2.0e-4
unit_density = 1000.0
tau_min = 0.5001
tau_max = 2.0
initial_velocity = [0.02, 0.0, 0.005]
boundaries = ["periodic", "periodic", "periodic", "periodic", "{}", "{}"]
{lbm}
[rheology]
{rheology}
[scene]
kind = "fluid_block"
{more}
"#,
        gravity[0], gravity[1], gravity[2], faces_z[0], faces_z[1]
    )
}

const OBSTACLE: &str = "[[obstacles]]\nkind = \"box\"\nname = \"block\"\nmin = [0.003, 0.0, 0.002]\nmax = [0.006, 0.006, 0.005]\n";

#[test]
fn each_variant_gives_the_pass_with_every_part_compiled_in() {
    let fric = "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35";
    // a yield stress below the box's shear stress, so that tau varies from node to node
    let fric_box = "model = \"frictional\"\nviscosity = 0.05\nfriction_coefficient = 1e-3";
    let newt = "model = \"newtonian\"\nviscosity = 0.05";
    let bingham = "model = \"bingham\"\nplastic_viscosity = 0.05\nyield_stress = 0.01";
    // (scene, [free surface, rheology, body force, obstacles, regularised])
    let cases = [
        (box_flow(fric_box, [5.0, 0.0, -9.81], ["wall", "wall"], "", ""), [false, true, true, false, false]),
        (box_flow(fric_box, [0.0; 3], ["wall", "wall"], "", ""), [false, true, false, false, false]),
        (box_flow(newt, [5.0, 0.0, 0.0], ["wall", "wall"], "", OBSTACLE), [false, false, true, true, false]),
        (box_flow(bingham, [5.0, 0.0, 0.0], ["slip", "wall"], "slip_coefficient = 0.7\ncollision = \"regularized\"\nbulk_relaxation_time = 1.0", ""), [false, true, true, false, true]),
        (box_flow(newt, [0.0; 3], ["wall", "wall"], "collision = \"regularized\"", ""), [false, false, false, false, true]),
        (box_flow(fric_box, [0.0; 3], ["wall", "wall"], "", OBSTACLE), [false, true, false, true, false]),
        // a free-surface block thrown sideways without gravity, and a collapse with an obstacle
        (
            collapse(40, 30, 16, 20, newt).replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, 0.0]").replace("[lbm]\n", "[lbm]\ninitial_velocity = [0.05, 0.0, 0.02]\n"),
            [true, false, false, false, false],
        ),
        (collapse(40, 30, 10, 20, fric) + "\n" + &OBSTACLE.replace("0.003, 0.0, 0.002", "0.015, 0.0, 0.0").replace("0.006, 0.006, 0.005", "0.018, 0.001, 0.004"), [true, true, true, true, false]),
    ];
    for (text, parts) in cases {
        let mut s = cpu(&config(&text));
        let f = Features::of(&s.params);
        assert_eq!([f.free_surface, f.rheology, f.body_force, f.obstacles, f.regularized], parts, "the scene switches on other parts than the case says");
        s.advance(200).unwrap();
        let (p, lat) = (&s.params, &s.state);
        let nodes = Tiles::new(lat.topo, &lat.flags, !p.free_surface).nodes().to_vec();
        let marks = || (0..lat.flags.len()).map(|_| AtomicU32::new(0)).collect::<Vec<_>>();
        let (mark_v, mark_a, mark_n) = (marks(), marks(), marks());
        let run = |pass: &dyn Fn(&StreamInput, &mut [[f64; 19]], &mut [CellState], &mut [[f64; 6]]), mark: &[AtomicU32]| {
            let (mut f, mut c, mut l) = (lat.f.clone(), lat.cell.clone(), lat.force.clone());
            let input = StreamInput { f: &lat.f, flags: &lat.flags, surface: &lat.surface, pressure: None, mark: p.free_surface.then_some(mark) };
            pass(&input, &mut f, &mut c, &mut l);
            (f, c, l)
        };
        let variant = run(&|i, f, c, l| stream_collide(p, &lat.topo, i, &nodes, f, c, l), &mark_v);
        let all = run(&|i, f, c, l| stream_collide_with::<AllParts>(p, &lat.topo, i, &nodes, f, c, l), &mark_a);
        let alone = run(
            &|i, f, c, l| {
                for &n in &nodes {
                    let n = n as usize;
                    stream_collide_node(p, &lat.topo, i, n, &mut f[n], &mut c[n], &mut l[n]);
                }
            },
            &mark_n,
        );
        let mut moved = 0;
        for n in 0..lat.flags.len() {
            for (name, other, mark) in [("every part compiled in", &all, &mark_a), ("node by node", &alone, &mark_n)] {
                assert_eq!(variant.0[n].map(f64::to_bits), other.0[n].map(f64::to_bits), "{parts:?}, node {n}: populations against {name}");
                assert_eq!(variant.1[n], other.1[n], "{parts:?}, node {n}: state against {name}");
                assert_eq!(variant.2[n], other.2[n], "{parts:?}, node {n}: link forces against {name}");
                assert_eq!(mark_v[n].load(Ordering::Relaxed), mark[n].load(Ordering::Relaxed), "{parts:?}, node {n}: mark against {name}");
            }
            moved += usize::from(variant.0[n] != lat.f[n]);
        }
        assert!(moved > 200, "{parts:?}: only {moved} nodes changed: a weak case");
        if parts[3] {
            assert!(variant.2.iter().any(|l| l[0] != 0.0 || l[2] != 0.0), "{parts:?}: no link force on the obstacle");
        }
        if parts[1] {
            let taus: std::collections::BTreeSet<u64> = variant.1.iter().map(|c| c.tau.to_bits()).collect();
            let (lo, hi) = variant.1.iter().fold((f64::MAX, 0.0f64), |(a, b), c| (a.min(c.tau), b.max(c.tau)));
            assert!(taus.len() > 10, "{parts:?}: tau hardly varies ({} values, {lo} to {hi})", taus.len());
        }
    }
}
