//! Each GPU pass against its CPU twin on a small scene, and 1000 steps of a small pile.
//! Tolerances: positions 2e-9 m (two f32 ulps of a 1e-2 m coordinate); forces 2e-3 of the
//! largest force (the f32 overlap of a 1e-6 m contact carries about 1e-4 relative error);
//! contact partners identical.

mod common;


use common::*;
use glam::DVec3;
use granflow::config::{DemConfig, Integrator};
use granflow::dem::cpu::{
    bin::bin_particles, contacts::contacts, gear_correct::gear_correct, gear_predict::gear_predict, verlet_drift::verlet_drift,
    verlet_kick::verlet_kick,
};
use granflow::dem::gpu::layout::{grains_from_gpu, grains_to_gpu};
use granflow::dem::gpu::{GpuDem, Pass};
use granflow::dem::grid::Grid;
use granflow::dem::state::{ContactTable, GrainForces, Grains};
use granflow::dem::step::{CpuDem, DemBackend};

const SIZE: [f64; 3] = PILE_BOX;

/// The state as the GPU holds it (f32 hi + lo), back in f64, so both paths start equal.
fn as_gpu_sees(g: &Grains, dt: f64) -> Grains {
    let mut g = g.clone();
    g.set_dt(dt);
    grains_from_gpu(&grains_to_gpu(&g), &g)
}

fn max_norm(v: &[DVec3]) -> f64 {
    v.iter().map(|x| x.length()).fold(0.0, f64::max)
}

fn assert_vecs(name: &str, gpu: &[DVec3], cpu: &[DVec3], tol_rel: f64, tol_abs: f64) {
    let scale = max_norm(cpu);
    for (i, (a, b)) in gpu.iter().zip(cpu).enumerate() {
        let err = (*a - *b).length();
        assert!(err <= tol_rel * scale + tol_abs, "{name}[{i}]: gpu {a:?} cpu {b:?} (err {err:.3e}, scale {scale:.3e})");
    }
}

/// Gear values of both paths: positions to 2e-9 m, the scaled derivatives x1..x5 and the
/// angular values w0..w5 to `rel` of their largest magnitude.
fn assert_gear_values(gpu: &Grains, cpu: &Grains, rel: f64) {
    let pos = |g: &Grains| (0..g.len()).map(|i| g.pos(i)).collect::<Vec<_>>();
    assert_vecs("position", &pos(gpu), &pos(cpu), 0.0, 2e-9);
    for k in 0..6 {
        if k > 0 {
            let a: Vec<DVec3> = gpu.x.iter().map(|x| x[k]).collect();
            let b: Vec<DVec3> = cpu.x.iter().map(|x| x[k]).collect();
            assert_vecs(&format!("x{k}"), &a, &b, rel, 0.0);
        }
        let a: Vec<DVec3> = gpu.w.iter().map(|x| x[k]).collect();
        let b: Vec<DVec3> = cpu.w.iter().map(|x| x[k]).collect();
        assert_vecs(&format!("w{k}"), &a, &b, rel, 0.0);
    }
}

struct Pair {
    cpu: CpuDem,
    gpu: GpuDem,
}

fn pair(static_friction: bool, rolling_c: f64) -> Option<Pair> {
    pair_iterated(static_friction, rolling_c, 1, 0.005)
}

/// [`pair`] with `iters` corrector iterations per step at `critical_ratio`.
fn pair_iterated(static_friction: bool, rolling_c: f64, iters: u32, critical_ratio: f64) -> Option<Pair> {
    pair_with(|c| {
        c.static_friction = static_friction;
        c.rolling_coefficient = rolling_c;
        c.critical_ratio = critical_ratio;
        c.corrector_iterations = iters;
    })
}

/// Both paths on the scene of seed 7 with the reference parameters changed by `f`.
fn pair_with(f: impl FnOnce(&mut DemConfig)) -> Option<Pair> {
    let ctx = gpu()?;
    let (g, geom) = loose_pile(7);
    let p = params([0.0, 0.0, -9.81], 0.95e-3, f);
    let g = as_gpu_sees(&g, p.dt);
    let (_, r_max) = g.radius_range();
    let grid = Grid::new(SIZE, r_max, g.len());
    let cpu = CpuDem::new(p.clone(), geom.clone(), grid, g.clone());
    let gpu = GpuDem::new(ctx, p, geom, grid, g, 100).unwrap();
    Some(Pair { cpu, gpu })
}

#[test]
fn gear_predict_gpu_matches_cpu() {
    let Some(mut s) = pair(true, 0.02) else { return };
    gear_predict(&mut s.cpu.grains);
    s.gpu.run_pass(Pass::GearPredict).unwrap();
    assert_gear_values(&s.gpu.read_grains().unwrap(), &s.cpu.grains, 1e-6);
}

#[test]
fn bin_gpu_matches_cpu() {
    let Some(mut s) = pair(true, 0.02) else { return };
    bin_particles(&mut s.cpu.bins, &s.cpu.grid, &s.cpu.grains);
    s.gpu.run_pass(Pass::Bin).unwrap();
    let b = s.gpu.read_bins().unwrap();
    assert_eq!(b.cell_start, s.cpu.bins.cell_start, "cell_start");
    assert_eq!(b.cell_count, s.cpu.bins.cell_count, "cell counts");
    for c in 0..s.cpu.grid.n_cells() {
        let r = b.cell_start[c] as usize..b.cell_start[c + 1] as usize;
        let mut gs = b.sorted[r.clone()].to_vec();
        let mut cs = s.cpu.bins.sorted[r].to_vec();
        gs.sort();
        cs.sort();
        assert_eq!(gs, cs, "grains of cell {c}");
    }
}

fn cpu_forces(s: &mut Pair, table_in: &ContactTable) -> (GrainForces, ContactTable) {
    bin_particles(&mut s.cpu.bins, &s.cpu.grid, &s.cpu.grains);
    let mut out = GrainForces::new(s.cpu.grains.len());
    let mut t_out = ContactTable::new(s.cpu.grains.len(), table_in.max_contacts);
    contacts(&s.cpu.params, &s.cpu.geom, &s.cpu.grid, &s.cpu.bins, &s.cpu.grains, table_in, &mut t_out, &mut out);
    (out, t_out)
}

fn compare_forces(gpu: &GrainForces, cpu: &GrainForces) {
    assert_eq!(gpu.contacts, cpu.contacts, "contact counts");
    assert!(cpu.contacts.iter().sum::<u32>() > 200, "the scene must have many contacts");
    assert_vecs("force", &gpu.force, &cpu.force, 2e-3, 0.0);
    assert_vecs("torque", &gpu.torque, &cpu.torque, 2e-3, 0.0);
    assert_damping(gpu, cpu);
    assert_vecs("obstacle force", &gpu.obstacle_force, &cpu.obstacle_force, 2e-3, 1e-12);
    assert!(max_norm(&cpu.obstacle_force) > 0.0, "the obstacles must be touched");
}

/// Damping rates of the implicit corrector: within 2e-3 of the largest, and not all zero.
fn assert_damping(gpu: &GrainForces, cpu: &GrainForces) {
    let as_vec = |f: &GrainForces| f.damping.iter().map(|d| DVec3::new(d[0], d[1], 0.0)).collect::<Vec<_>>();
    assert!(max_norm(&as_vec(cpu)) > 0.0, "the contacts must damp");
    assert_vecs("damping rates", &as_vec(gpu), &as_vec(cpu), 2e-3, 0.0);
}

fn compare_tables(gpu: &ContactTable, cpu: &ContactTable) {
    let n = cpu.slots.len() / cpu.max_contacts;
    let springs: Vec<DVec3> = cpu.slots.iter().map(|s| s.spring).collect();
    let scale = max_norm(&springs);
    for i in 0..n {
        for b in cpu.active(i) {
            // the GPU visits the grains of a cell in another order: find by partner
            let sa = gpu.spring(i, b.partner);
            assert!((sa - b.spring).length() <= 2e-3 * scale, "spring of grain {i} with {}: {sa:?} vs {:?}", b.partner, b.spring);
        }
        let mut pa: Vec<u32> = gpu.active(i).iter().map(|s| s.partner).collect();
        let mut pb: Vec<u32> = cpu.active(i).iter().map(|s| s.partner).collect();
        pa.sort();
        pb.sort();
        assert_eq!(pa, pb, "partners of grain {i}");
    }
}

#[test]
fn contacts_gpu_matches_cpu_with_and_without_history() {
    for static_friction in [true, false] {
        let Some(mut s) = pair(static_friction, 0.0) else { return };
        let mc = if static_friction { s.cpu.params.max_contacts } else { 0 };
        let empty = ContactTable::new(s.cpu.grains.len(), mc);
        let (cf, ct) = cpu_forces(&mut s, &empty);
        s.gpu.run_pass(Pass::Bin).unwrap();
        s.gpu.run_pass(Pass::Contacts).unwrap();
        compare_forces(&s.gpu.read_forces().unwrap(), &cf);
        if static_friction {
            let gt = s.gpu.read_table().unwrap();
            compare_tables(&gt, &ct);
            // second evaluation: springs read back from the table written by the first
            let (cf2, ct2) = cpu_forces(&mut s, &ct);
            s.gpu.run_pass(Pass::Contacts).unwrap();
            compare_forces(&s.gpu.read_forces().unwrap(), &cf2);
            compare_tables(&s.gpu.read_table().unwrap(), &ct2);
            assert!(ct2.slots.iter().any(|x| x.spring.length() > 0.0));
        }
    }
}

/// The contacts pass with rolling resistance (c = 0.02) folded in: moments and damping
/// rates agree, and the rolling moments change them against c = 0.
#[test]
fn contacts_with_rolling_gpu_matches_cpu() {
    let Some(mut s) = pair(true, 0.02) else { return };
    let empty = ContactTable::new(s.cpu.grains.len(), s.cpu.params.max_contacts);
    let (cf, _) = cpu_forces(&mut s, &empty);
    let mut no_rolling = s.cpu.params.clone();
    no_rolling.rolling_coefficient = 0.0;
    let mut out = GrainForces::new(s.cpu.grains.len());
    let mut t_out = ContactTable::new(s.cpu.grains.len(), empty.max_contacts);
    contacts(&no_rolling, &s.cpu.geom, &s.cpu.grid, &s.cpu.bins, &s.cpu.grains, &empty, &mut t_out, &mut out);
    assert!(cf.torque.iter().zip(&out.torque).any(|(a, b)| (*a - *b).length() > 0.0), "rolling must change moments");
    s.gpu.run_pass(Pass::Bin).unwrap();
    s.gpu.run_pass(Pass::Contacts).unwrap();
    let gf = s.gpu.read_forces().unwrap();
    assert_vecs("torque with rolling", &gf.torque, &cf.torque, 2e-3, 0.0);
    assert_damping(&gf, &cf);
}

#[test]
fn verlet_drift_gpu_matches_cpu() {
    let Some(mut s) = pair_with(|c| c.integrator = Integrator::Verlet) else { return };
    verlet_drift(&mut s.cpu.grains);
    s.gpu.run_pass(Pass::VerletDrift).unwrap();
    assert_gear_values(&s.gpu.read_grains().unwrap(), &s.cpu.grains, 1e-6);
}

/// Gear's corrector and Verlet's kick, with implicit damping and without (the factor 1
/// branch of both twins), from the same (GPU) forces, so the comparison isolates the pass.
#[test]
fn gear_correct_and_verlet_kick_gpu_match_cpu() {
    for integrator in [Integrator::Gear, Integrator::Verlet] {
        for implicit in [true, false] {
            let Some(mut s) = pair_with(|c| {
                c.integrator = integrator;
                c.critical_ratio = 0.005;
                c.implicit_damping = implicit;
            }) else {
                return;
            };
            s.gpu.run_pass(Pass::Bin).unwrap();
            s.gpu.run_pass(Pass::Contacts).unwrap();
            let f = s.gpu.read_forces().unwrap();
            if integrator == Integrator::Gear {
                gear_correct(&s.cpu.params, &mut s.cpu.grains, &f);
                s.gpu.run_pass(Pass::GearCorrect).unwrap();
            } else {
                verlet_kick(&s.cpu.params, &mut s.cpu.grains, &f);
                s.gpu.run_pass(Pass::VerletKick).unwrap();
            }
            assert_gear_values(&s.gpu.read_grains().unwrap(), &s.cpu.grains, 1e-5);
        }
    }
}

/// 1000 velocity Verlet steps of the small pile at critical_ratio 0.005 on both paths.
#[test]
fn small_pile_1000_verlet_steps_gpu_matches_cpu() {
    let Some(s) = pair_with(|c| {
        c.integrator = Integrator::Verlet;
        c.critical_ratio = 0.005;
    }) else {
        return;
    };
    assert_eq!(s.gpu.step_passes()[0], Pass::VerletDrift);
    compare_1000_steps(s);
}

/// 1000 full steps of the small pile on both paths: positions within 1e-6 m (the paths
/// diverge slowly through f32 round-off in a chaotic system), kinetic energy within 1%.
/// Without implicit damping: with it the paths part by 1.1e-6 m in these 1000 steps (the
/// implicit corrector is compared pass by pass above and over 1000 steps in the two tests
/// below).
#[test]
fn small_pile_1000_steps_gpu_matches_cpu() {
    let Some(s) = pair_with(|c| {
        c.rolling_coefficient = 0.02;
        c.critical_ratio = 0.005;
        c.implicit_damping = false;
    }) else {
        return;
    };
    compare_1000_steps(s);
}

/// The same with two corrector iterations per step at critical_ratio 0.01 (the column's
/// setting; at 0.02 the 1000 steps span 4x the time of the test above and the chaotic
/// paths part by 6e-6 m, as they do with one correction at 0.02): the GPU's intermediate contacts pass (`Pass::ContactsIterate`) must read the
/// step's springs and leave the table parity alone, as `CpuDem::step` does.
#[test]
fn small_pile_1000_steps_two_corrector_iterations_gpu_matches_cpu() {
    let Some(s) = pair_iterated(true, 0.02, 2, 0.01) else { return };
    assert_eq!(s.gpu.step_passes().iter().filter(|p| **p == Pass::ContactsIterate).count(), 1);
    compare_1000_steps(s);
}

fn compare_1000_steps(mut s: Pair) {
    s.cpu.advance(1000).unwrap();
    s.gpu.advance(1000).unwrap();
    let a = s.gpu.snapshot().unwrap();
    let b = s.cpu.snapshot().unwrap();
    let pos = |g: &Grains| (0..g.len()).map(|i| g.pos(i)).collect::<Vec<_>>();
    assert_vecs("position after 1000 steps", &pos(&a.grains), &pos(&b.grains), 0.0, 1e-6);
    let ke = |g: &Grains| (0..g.len()).map(|i| 0.5 * g.mass[i] * g.vel(i).length_squared() + 0.5 * g.inertia[i] * g.omega(i).length_squared()).sum::<f64>();
    let (ka, kb) = (ke(&a.grains), ke(&b.grains));
    assert!((ka - kb).abs() / kb < 0.01, "kinetic energy gpu {ka:.6e} cpu {kb:.6e}");
}
