//! Each GPU pass against its CPU twin on a small scene, and 1000 steps of a small pile.
//! Tolerances: positions 2e-9 m (two f32 ulps of a 1e-2 m coordinate); forces 2e-3 of the
//! largest force (the f32 overlap of a 1e-6 m contact carries about 1e-4 relative error);
//! contact partners identical.

mod common;


use common::*;
use glam::DVec3;
use granflow::config::{DemConfig, Integrator};
use granflow::dem::cpu::{
    bin::bin_particles, contacts::contacts, gear_correct::{gear_correct, gear_correct_predict}, gear_predict::gear_predict,
    list_neighbours::{list_neighbours, max_neighbours, NeighbourLists}, verlet_drift::verlet_drift, verlet_kick::{verlet_kick, verlet_kick_drift},
};
use granflow::dem::gpu::layout::{grains_from_gpu, grains_to_gpu};
use granflow::dem::gpu::{GpuDem, Pass};
use granflow::dem::geometry::Geometry;
use granflow::dem::grid::Grid;
use granflow::dem::state::{ContactTable, GrainForces, Grains, EMPTY};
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
    bin_particles(&mut s.cpu.bins, &s.gpu.grid, &s.cpu.grains);
    s.gpu.run_pass(Pass::Bin).unwrap();
    let b = s.gpu.read_bins().unwrap();
    assert_eq!(b.cell_start, s.cpu.bins.cell_start, "cell_start");
    assert_eq!(b.cell_count, s.cpu.bins.cell_count, "cell counts");
    for c in 0..s.gpu.grid.n_cells() {
        let r = b.cell_start[c] as usize..b.cell_start[c + 1] as usize;
        let mut gs = b.sorted[r.clone()].to_vec();
        let mut cs = s.cpu.bins.sorted[r].to_vec();
        gs.sort();
        cs.sort();
        assert_eq!(gs, cs, "grains of cell {c}");
    }
}

/// The CPU twins of bin and list_neighbours on the GPU's grid and skin.
fn cpu_lists(s: &mut Pair) -> NeighbourLists {
    bin_particles(&mut s.cpu.bins, &s.gpu.grid, &s.cpu.grains);
    let mut lists = NeighbourLists::new(s.cpu.grains.len(), max_neighbours(s.cpu.params.max_contacts), s.gpu.skin);
    list_neighbours(&s.gpu.grid, &s.cpu.bins, &s.cpu.grains, &mut lists);
    lists
}

fn cpu_forces(s: &mut Pair, table_in: &ContactTable) -> (GrainForces, ContactTable) {
    let lists = cpu_lists(s);
    let mut out = GrainForces::new(s.cpu.grains.len());
    let mut t_out = ContactTable::new(s.cpu.grains.len(), table_in.max_contacts);
    contacts(&s.cpu.params, &s.cpu.geom, &lists, &s.cpu.grains, table_in, &mut t_out, &mut out);
    (out, t_out)
}

/// The GPU's bin, list_neighbours and contacts passes, run whether or not a rebuild was
/// asked for.
fn gpu_forces(s: &mut Pair) {
    s.gpu.run_pass(Pass::Bin).unwrap();
    s.gpu.run_pass(Pass::ListNeighbours).unwrap();
    s.gpu.run_pass(Pass::Contacts).unwrap();
}

/// The neighbour lists of both paths: the same grains for each (in another order: the GPU
/// fills a cell's bin in the order its threads arrive), except a pair at the edge of
/// reach + skin where f32 and f64 round apart; the build positions as the grains'.
#[test]
fn list_neighbours_gpu_matches_cpu() {
    let Some(mut s) = pair(true, 0.02) else { return };
    let cpu = cpu_lists(&mut s);
    s.gpu.run_pass(Pass::Bin).unwrap();
    s.gpu.run_pass(Pass::ListNeighbours).unwrap();
    let gpu = s.gpu.read_lists().unwrap();
    let g = &s.cpu.grains;
    let mut listed = 0;
    let mut touching = 0;
    for i in 0..g.len() {
        assert_eq!(cpu.unlisted(i), 0, "grain {i}: the list must hold every neighbour here");
        let mut a = gpu.of(i).to_vec();
        let mut b = cpu.of(i).to_vec();
        a.sort();
        b.sort();
        for &j in a.iter().filter(|j| !b.contains(j)).chain(b.iter().filter(|j| !a.contains(j))) {
            let reach = g.radius[i] + g.radius[j as usize] + cpu.skin;
            let dist = (g.x[j as usize][0] - g.x[i][0]).length();
            assert!((dist - reach).abs() < 1e-6 * reach, "grain {i}: neighbour {j} listed by one path only (dist {dist:.9e}, reach + skin {reach:.9e})");
        }
        listed += b.len();
        touching += b.iter().filter(|&&j| (g.x[j as usize][0] - g.x[i][0]).length() < g.radius[i] + g.radius[j as usize]).count();
        assert!((gpu.built_at[i] - g.x[i][0]).length() <= 2e-9, "built_at of grain {i}");
    }
    assert!(touching > 100 && listed > touching, "the lists hold the contacts and more ({listed} listed, {touching} touching)");
}

/// A list too short for a grain's neighbours: a grain with its 12 neighbours of a
/// face-centred cubic packing (centres 1.98 r apart) and lists of 8 entries
/// (`max_contacts = 4`): the 4 left out count as overflow (the run stops on it), on both
/// paths.
#[test]
fn a_full_neighbour_list_counts_as_overflow() {
    let Some(ctx) = gpu() else { return };
    let r = 0.5e-3;
    let p = params([0.0; 3], r, |c| c.max_contacts = 4);
    let c = DVec3::splat(0.005);
    let h = 1.98 * r / 2f64.sqrt();
    let mut list = vec![(c, r, DVec3::ZERO, DVec3::ZERO)];
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        for (sa, sb) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let mut d = DVec3::ZERO;
            d[a] = sa * h;
            d[b] = sb * h;
            list.push((c + d, r, DVec3::ZERO, DVec3::ZERO));
        }
    }
    let g = as_gpu_sees(&grains(&list), p.dt);
    let size = [0.01; 3];
    let grid = Grid::new(size, r, g.len());
    let mut s = Pair { cpu: CpuDem::new(p.clone(), Geometry::default(), grid, g.clone()), gpu: GpuDem::new(ctx, p, Geometry::default(), grid, g, 1).unwrap() };
    let cpu = cpu_lists(&mut s);
    assert_eq!((cpu.count[0], cpu.unlisted(0)), (12, 4), "the centre grain lists 8 of its 12 neighbours");
    let empty = ContactTable::new(13, 4);
    let mut out = GrainForces::new(13);
    let mut t_out = ContactTable::new(13, 4);
    contacts(&s.cpu.params, &s.cpu.geom, &cpu, &s.cpu.grains, &empty, &mut t_out, &mut out);
    gpu_forces(&mut s);
    let gf = s.gpu.read_forces().unwrap();
    assert_eq!(out.overflow[0], 4 + 4, "4 unlisted neighbours and 4 listed contacts past the table");
    assert_eq!(gf.overflow, out.overflow, "overflow on both paths");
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
        gpu_forces(&mut s);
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

/// The contacts pass reads a row of the previous step's table only up to its first empty
/// slot, whatever the slots after it hold: the CPU leaves them as they were, and the GPU's
/// `find_spring` looks first at the slot where the contact is about to be stored. Rows of
/// the GPU's own table (its contacts in its order) with the first slot emptied and every
/// spring after it scaled by 1e3 give the forces of an empty table, as on the CPU.
#[test]
fn contacts_read_a_row_of_the_table_only_up_to_its_first_empty_slot() {
    let Some(mut s) = pair(true, 0.0) else { return };
    let n = s.cpu.grains.len();
    let mc = s.cpu.params.max_contacts;
    let (cf, _) = cpu_forces(&mut s, &ContactTable::new(n, mc));
    gpu_forces(&mut s);
    let mut stale = s.gpu.read_table().unwrap();
    let mut hidden = 0;
    for row in stale.slots.chunks_mut(mc) {
        if row[1].partner != EMPTY && row[1].spring.length() > 0.0 {
            hidden += 1;
        }
        row[0].partner = EMPTY;
        for slot in row.iter_mut() {
            slot.spring *= 1e3;
        }
    }
    assert!(hidden > 20, "rows with a spring past the emptied slot: {hidden}");
    s.gpu.upload_table(&stale);
    s.gpu.run_pass(Pass::Contacts).unwrap();
    compare_forces(&s.gpu.read_forces().unwrap(), &cf);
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
    let lists = cpu_lists(&mut s);
    contacts(&no_rolling, &s.cpu.geom, &lists, &s.cpu.grains, &empty, &mut t_out, &mut out);
    assert!(cf.torque.iter().zip(&out.torque).any(|(a, b)| (*a - *b).length() > 0.0), "rolling must change moments");
    gpu_forces(&mut s);
    let gf = s.gpu.read_forces().unwrap();
    assert_vecs("torque with rolling", &gf.torque, &cf.torque, 2e-3, 0.0);
    assert_damping(&gf, &cf);
}

/// A fused pass (`fused`: the last pass of one step and the first of the next) against its
/// CPU twin `cpu` from the same (GPU) forces; a submission of 3 steps begins with `first`,
/// ends with `last` and fuses them between steps only (2 fused passes).
fn fused_pass_matches(mut s: Pair, fused: Pass, cpu: fn(&granflow::dem::params::DemParams, &mut Grains, &GrainForces), first: Pass, last: Pass) {
    gpu_forces(&mut s);
    let f = s.gpu.read_forces().unwrap();
    cpu(&s.cpu.params, &mut s.cpu.grains, &f);
    s.gpu.run_pass(fused).unwrap();
    assert_gear_values(&s.gpu.read_grains().unwrap(), &s.cpu.grains, 1e-5);
    let passes = granflow::dem::gpu::submission_passes(&s.cpu.params, 3);
    assert_eq!((passes.first(), passes.last()), (Some(&first), Some(&last)));
    assert_eq!(passes.iter().filter(|p| **p == fused).count(), 2);
    assert_eq!(passes.iter().filter(|p| **p == Pass::Contacts).count(), 3);
}

/// Verlet's kick of one step and drift of the next in one pass.
#[test]
fn verlet_kick_drift_gpu_matches_cpu() {
    let Some(s) = pair_with(|c| c.integrator = Integrator::Verlet) else { return };
    fused_pass_matches(s, Pass::VerletKickDrift, verlet_kick_drift, Pass::VerletDrift, Pass::VerletKick);
}

/// Gear's last correction of one step and prediction of the next in one pass, with two
/// corrector iterations.
#[test]
fn gear_correct_predict_gpu_matches_cpu() {
    let Some(s) = pair_iterated(true, 0.02, 2, 0.01) else { return };
    fused_pass_matches(s, Pass::GearCorrectPredict, gear_correct_predict, Pass::GearPredict, Pass::GearCorrect);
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
            gpu_forces(&mut s);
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

/// 1000 steps on both paths; the GPU rebuilds its neighbour lists when the CPU twin of the
/// skin check (`NeighbourLists::stale`, followed step by step) does, within one rebuild.
fn compare_1000_steps(mut s: Pair) {
    let mut lists = NeighbourLists::new(s.cpu.grains.len(), 1, s.gpu.skin);
    let mut rebuilds = 0;
    for _ in 0..1000 {
        s.cpu.advance(1).unwrap();
        if lists.stale(&s.cpu.grains) {
            lists.built_at = s.cpu.grains.x.iter().map(|x| x[0]).collect();
            rebuilds += 1;
        }
    }
    s.gpu.advance(1000).unwrap();
    let gpu_rebuilds = s.gpu.rebuilds().unwrap();
    assert!(rebuilds > 1 && rebuilds < 500, "the pile must cross the skin now and then ({rebuilds} rebuilds)");
    assert!(gpu_rebuilds.abs_diff(rebuilds) <= 1, "rebuilds: gpu {gpu_rebuilds}, cpu twin {rebuilds}");
    let a = s.gpu.snapshot().unwrap();
    let b = s.cpu.snapshot().unwrap();
    let pos = |g: &Grains| (0..g.len()).map(|i| g.pos(i)).collect::<Vec<_>>();
    assert_vecs("position after 1000 steps", &pos(&a.grains), &pos(&b.grains), 0.0, 1e-6);
    let ke = |g: &Grains| (0..g.len()).map(|i| 0.5 * g.mass[i] * g.vel(i).length_squared() + 0.5 * g.inertia[i] * g.omega(i).length_squared()).sum::<f64>();
    let (ka, kb) = (ke(&a.grains), ke(&b.grains));
    assert!((ka - kb).abs() / kb < 0.01, "kinetic energy gpu {ka:.6e} cpu {kb:.6e}");
}
