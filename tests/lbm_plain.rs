//! The plain kernel (constant tau, BGK, one population copy in the AA pattern): the scene
//! switches choose it, it is the general pass to round-off on the CPU, and its generated
//! WGSL is its CPU twin to f32 round-off, with the populations in one buffer or split.

mod common;
mod lbm_common;
use granflow::lbm::cpu::stream_collide_plain::{stream_collide_plain, stream_collide_plain_twice, PlainLattice, PlainParams, Sweep};
use granflow::lbm::features::{Features, Kernel};
use granflow::lbm::gpu::plain::{GpuPlainLbm, PlainLayout};
use granflow::lbm::lattice::Q;
use granflow::lbm::state::Lattice;
use granflow::lbm::step::{CpuLbm, LbmBackend, PlainCpuLbm};
use lbm_common::*;

/// A small box full of fluid with the faces `faces`, moving, with or without gravity.
fn plain_box(faces: &str, gravity: bool) -> granflow::config::LoadedConfig {
    config(&format!(
        r#"
[solvers]
dem = false
lbm = true
free_surface = false
body_forces = {gravity}
[run]
max_time = 1.0
gravity = [2.0, 0.5, -9.81]
[domain]
size = [0.014, 0.009, 0.008]
[lbm]
unit_length = 1.0e-3
unit_time = 1.0e-4
unit_density = 1000.0
tau_min = 0.51
tau_max = 2.0
boundaries = {faces}
initial_velocity = [0.3, -0.2, 0.1]
[rheology]
model = "newtonian"
viscosity = 0.2
[scene]
kind = "fluid_block"
block_min = [0.0, 0.0, 0.0]
block_max = [0.014, 0.009, 0.008]
"#
    ))
}

const FACES: [&str; 3] = [
    r#"["periodic", "periodic", "wall", "wall", "wall", "wall"]"#,
    r#"["wall", "wall", "periodic", "periodic", "periodic", "periodic"]"#,
    r#"["periodic", "periodic", "periodic", "periodic", "periodic", "periodic"]"#,
];

/// The initial lattice with a deterministic disturbance of every population (so that
/// every direction carries its own value through the streaming).
fn disturbed(l: &granflow::config::LoadedConfig) -> (granflow::lbm::params::LbmParams, Lattice) {
    let (p, mut lat) = scene(l);
    for (n, f) in lat.f.iter_mut().enumerate() {
        for (i, v) in f.iter_mut().enumerate() {
            let h = ((n * 31 + i * 17) % 97) as f64 / 97.0 - 0.5;
            *v += 2e-3 * h;
        }
    }
    (p, lat)
}

fn max_diff(a: &[[f64; Q]], b: &[[f64; Q]]) -> f64 {
    a.iter().zip(b).flat_map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).abs())).fold(0.0, f64::max)
}

#[test]
fn the_scene_switches_choose_the_kernel() {
    let plain = plain_box(FACES[0], false);
    let p = granflow::lbm::params::LbmParams::new(&plain.config);
    assert_eq!(Features::of(&p).kernel(), Kernel::Plain { forced: false });
    let forced = granflow::lbm::params::LbmParams::new(&plain_box(FACES[0], true).config);
    assert_eq!(Features::of(&forced).kernel(), Kernel::Plain { forced: true });
    let column = config(&collapse(20, 20, 5, 10, "model = \"newtonian\"\nviscosity = 0.05"));
    let pc = granflow::lbm::params::LbmParams::new(&column.config);
    let f = Features::of(&pc);
    assert!(f.free_surface && f.body_force && !f.rheology);
    assert!(matches!(f.kernel(), Kernel::General { .. }));
    let frictional = config(&collapse(20, 20, 5, 10, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35"));
    assert!(Features::of(&granflow::lbm::params::LbmParams::new(&frictional.config)).rheology);
    // f16 storage exists in the general pass only, and `check` says what f32 would save
    let mut half = plain_box(FACES[0], false);
    half.config.lbm.population_storage = granflow::config::PopulationStorage::F16;
    let ph = granflow::lbm::params::LbmParams::new(&half.config);
    assert_eq!(Features::of(&ph).kernel(), Kernel::General { storage: granflow::config::PopulationStorage::F16, one_copy: false });
    let report = granflow::lbm::run::check_report(&half).join("\n");
    assert!(report.contains("note: with lbm.population_storage = \"f32\" this scene would run the plain kernel in 76 B"), "{report}");
}

#[test]
fn aa_layout_round_trips_the_post_collision_populations() {
    let l = plain_box(FACES[0], true);
    let (_, lat) = disturbed(&l);
    let s = PlainLattice::from_post_collision(lat.topo, &lat.f);
    assert_eq!(max_diff(&s.post_collision(), &lat.f), 0.0);
    // every slot holds exactly one population
    let mut seen = vec![false; s.f.len()];
    for n in 0..lat.topo.len() {
        for i in 0..Q {
            let k = s.post_collision_slot(n, i);
            assert!(!seen[k], "slot {k} twice");
            seen[k] = true;
        }
    }
}

#[test]
fn plain_cpu_is_the_general_pass_to_round_off() {
    for faces in FACES {
        for gravity in [false, true] {
            let l = plain_box(faces, gravity);
            let (p, lat) = disturbed(&l);
            for steps in [1u64, 2, 7, 30] {
                let mut general = CpuLbm::new(p.clone(), lat.clone());
                let mut plain = PlainCpuLbm::new(p.clone(), lat.clone());
                general.advance(steps).unwrap();
                plain.advance(steps).unwrap();
                let (a, b) = (general.lattice().unwrap(), plain.lattice().unwrap());
                let d = max_diff(&a.f, &b.f);
                assert!(d < 1e-14, "{faces} gravity {gravity}, {steps} steps: populations differ by {d:e}");
                for (x, y) in a.cell.iter().zip(&b.cell) {
                    assert!((x.rho - y.rho).abs() < 1e-13, "{faces} gravity {gravity}: rho {} vs {}", x.rho, y.rho);
                    for k in 0..3 {
                        assert!((x.u[k] - y.u[k]).abs() < 1e-13, "{faces} gravity {gravity}: u {:?} vs {:?}", x.u, y.u);
                    }
                    assert_eq!(x.tau, y.tau);
                }
                // mass is conserved by both (walls bounce back, periodic faces wrap)
                let m0 = lat.f.iter().map(|f| f.iter().sum::<f64>()).sum::<f64>();
                let m1 = b.f.iter().map(|f| f.iter().sum::<f64>()).sum::<f64>();
                assert!((m1 - m0).abs() < 1e-12, "mass {m0} -> {m1}");
            }
        }
    }
}

#[test]
fn two_steps_in_one_sweep_are_two_single_steps_to_the_bit() {
    // slabs x strip rows over the 14 x 9 x 8 box: one slab of 8 planes or two of 4; strips
    // of one row, of two (the last one shorter), of four, one strip for the whole plane;
    // (3, 2) has slabs under 3 planes and falls back to single steps
    let sweeps = [(1, 1), (1, 100), (2, 1), (2, 2), (2, 4), (2, 9), (3, 2)];
    for faces in FACES {
        for gravity in [false, true] {
            let l = plain_box(faces, gravity);
            let (p, lat) = disturbed(&l);
            let pp = PlainParams { tau: p.rheology.newtonian_tau(), gravity: p.gravity };
            let start = PlainLattice::from_post_collision(lat.topo, &lat.f);
            let mut single = start.clone();
            for _ in 0..12 {
                stream_collide_plain(&pp, &mut single);
            }
            for (slabs, strip_rows) in sweeps {
                let sweep = Sweep { slabs, strip_rows };
                let mut fused = start.clone();
                for _ in 0..6 {
                    stream_collide_plain_twice(&pp, &mut fused, sweep);
                }
                assert_eq!(fused.steps, 12);
                let differ = fused.f.iter().zip(&single.f).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
                assert_eq!(differ, 0, "{faces} gravity {gravity}, {sweep:?}: {differ} of {} slots differ", single.f.len());
            }
            // after an odd step the fused call falls back to two single steps
            let mut odd = start.clone();
            stream_collide_plain(&pp, &mut odd);
            stream_collide_plain_twice(&pp, &mut odd, Sweep { slabs: 2, strip_rows: 2 });
            let mut three = start.clone();
            for _ in 0..3 {
                stream_collide_plain(&pp, &mut three);
            }
            assert_eq!(odd.steps, 3);
            assert!(odd.f.iter().zip(&three.f).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }
}

#[test]
fn plain_gpu_is_its_cpu_twin() {
    let Some(ctx) = common::gpu() else { return };
    for faces in FACES {
        for gravity in [false, true] {
            let l = plain_box(faces, gravity);
            let (p, lat) = disturbed(&l);
            let nodes = lat.topo.len();
            // all populations in one buffer, and split two directions per buffer
            for dirs in [Q, 2] {
                for steps in [1u64, 6, 25] {
                    let mut cpu = PlainCpuLbm::new(p.clone(), lat.clone());
                    let layout = PlainLayout { nodes, dirs_per_buffer: dirs };
                    let mut gpu = GpuPlainLbm::new(ctx.clone(), p.clone(), lat.clone(), layout, 4).unwrap();
                    assert_eq!(gpu.layout().buffers(), Q.div_ceil(dirs));
                    cpu.advance(steps).unwrap();
                    gpu.advance(steps).unwrap();
                    let (a, b) = (cpu.lattice().unwrap(), gpu.lattice().unwrap());
                    let d = max_diff(&a.f, &b.f);
                    // deviations of order 1e-3 in f32: a few ulp of 1/3 per step at most
                    assert!(d < 2e-7 * (steps as f64).sqrt().max(1.0), "{faces} gravity {gravity}, {dirs} dirs/buffer, {steps} steps: {d:e}");
                    for (x, y) in a.cell.iter().zip(&b.cell) {
                        for k in 0..3 {
                            assert!((x.u[k] - y.u[k]).abs() < 1e-6, "u {:?} vs {:?}", x.u, y.u);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn populations_split_to_fit_the_binding_limit() {
    // 128 MiB per binding (lavapipe): a 128^3 lattice takes two buffers, 256^3 five
    let mib = 1u64 << 20;
    let l128 = PlainLayout::fit(128 * 128 * 128, 128 * mib, 32).unwrap();
    assert_eq!((l128.dirs_per_buffer, l128.buffers()), (16, 2));
    let l256 = PlainLayout::fit(256 * 256 * 256, 128 * mib, 32).unwrap();
    assert_eq!((l256.dirs_per_buffer, l256.buffers()), (2, 10));
    let e = PlainLayout::fit(512 * 512 * 512, 128 * mib, 32).unwrap_err();
    assert!(e.contains("512 MiB per direction") && e.contains("allows 128 MiB") && e.contains("33554432 nodes"), "{e}");
    let e = PlainLayout::fit(256 * 256 * 256, 128 * mib, 8).unwrap_err();
    assert!(e.contains("10 storage buffers") && e.contains("allows 8"), "{e}");
    for (i, b) in [(0, 0), (15, 0), (16, 1), (18, 1)] {
        assert_eq!(l128.place(i).0, b);
    }
}
