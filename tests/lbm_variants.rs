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

#[test]
fn each_variant_gives_the_pass_with_every_part_compiled_in() {
    let cases = variant_cases();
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
            let input = StreamInput { f: &lat.f, flags: &lat.flags, surface: &lat.surface, pressure: None, mark: p.free_surface.then_some(mark), exchange: p.free_surface, deep: None };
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
