//! GPU (f32) against the f64 CPU reference, pass by pass and over a few hundred steps of a
//! small free-surface collapse (lavapipe in CI).

mod common;
mod lbm_common;
use granflow::lbm::gpu::GpuLbm;
use granflow::lbm::step::{CpuLbm, LbmBackend};
use lbm_common::*;

const PASSES: [&str; 4] = ["stream_collide", "surface_mark", "surface_convert", "surface_finalize"];

/// A collapse that has run until its next step converts cells (fills and empties).
fn evolved(rheology: &str) -> (CpuLbm, granflow::config::LoadedConfig) {
    // "regularized:" before the rheology selects the regularised collision
    // ("regularized_bulk:" adds a bulk relaxation time of 1)
    let (text, rheology) = if let Some(r) = rheology.strip_prefix("regularized_bulk:") {
        (collapse(40, 30, 10, 20, r).replace("[lbm]\n", "[lbm]\ncollision = \"regularized\"\nbulk_relaxation_time = 1.0\n"), r)
    } else if let Some(r) = rheology.strip_prefix("regularized:") {
        (collapse(40, 30, 10, 20, r).replace("[lbm]\n", "[lbm]\ncollision = \"regularized\"\n"), r)
    } else {
        (collapse(40, 30, 10, 20, rheology), rheology)
    };
    let _ = rheology;
    let l = config(&text);
    let mut s = cpu(&l);
    s.advance(100).unwrap();
    for _ in 0..2000 {
        let mut probe = CpuLbm::new(s.params.clone(), s.state.clone());
        let m = probe.partial_step(2).mark;
        if m.iter().any(|w| w & 3 == 1) && m.iter().any(|w| w & 3 == 2) {
            return (s, l);
        }
        s.advance(1).unwrap();
    }
    panic!("no step with both filling and emptying cells");
}

#[test]
fn each_pass_matches_its_cpu_twin() {
    let Some(ctx) = common::gpu() else { return };
    for rheology in [
        "model = \"newtonian\"\nviscosity = 0.05",
        "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35",
        "regularized:model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35",
        "regularized_bulk:model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35",
        "model = \"bingham\"\nplastic_viscosity = 0.05\nyield_stress = 2.0\ntau_scheme = \"previous\"",
        "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35\npressure = \"overburden\"",
    ] {
        let (base, _) = evolved(rheology);
        for k in 1..=4 {
            let mut c = CpuLbm::new(base.params.clone(), base.state.clone());
            let mut g = GpuLbm::new(ctx.clone(), base.params.clone(), base.state.clone(), 1).unwrap();
            let pc = c.partial_step(k);
            let pg = g.partial_step(k).unwrap();
            let pass = PASSES[k - 1];
            if k == 1 && !c.overburden_pressure().is_empty() {
                // the `overburden` pass (run with stream_collide): pressures ~ |g| depth
                let (pcpu, pgpu) = (c.overburden_pressure().to_vec(), g.overburden_pressure().unwrap());
                let top = pcpu.iter().cloned().fold(0.0, f64::max);
                assert!(top > 0.0, "overburden: no pressure at all");
                let dmax = pcpu.iter().zip(&pgpu).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(dmax < 1e-5 * top, "overburden: pressures differ by {dmax} of {top}");
            }
            let n = pc.cell.len();
            let fluid: Vec<usize> = (0..n).filter(|&i| matches!(base.state.flags[i] & 3, 1 | 2)).collect();
            // populations (deviations ~1e-2): f32 round-off
            let fmax = fluid.iter().flat_map(|&i| (0..19).map(move |q| (i, q))).map(|(i, q)| (pc.f_next[i][q] - pg.f_next[i][q]).abs()).fold(0.0, f64::max);
            assert!(fmax < 2e-6, "{pass}: populations differ by {fmax}");
            let mmax = fluid.iter().map(|&i| (pc.cell[i].mass - pg.cell[i].mass).abs()).fold(0.0, f64::max);
            assert!(mmax < 2e-6, "{pass}: masses differ by {mmax}");
            let tmax = fluid.iter().map(|&i| (pc.cell[i].tau - pg.cell[i].tau).abs() / pc.cell[i].tau).fold(0.0, f64::max);
            assert!(tmax < 1e-3, "{pass}: tau differs by {tmax} (relative)");
            if k == 2 || k == 3 {
                // (surface_finalize clears the mark words for the next step)
                assert_eq!(pc.mark, pg.mark, "{pass}: marks differ");
                assert!(pc.mark.iter().any(|m| *m & 3 != 0), "{pass}: no cell converts in this state: a weak test");
            }
            if k >= 3 {
                assert_eq!(pc.flags_next, pg.flags_next, "{pass}: new cell types differ");
            }
            if k >= 4 {
                let emax = (0..n).map(|i| (pc.surface[i].massex - pg.surface[i].massex).abs() + (pc.surface[i].fill - pg.surface[i].fill).abs()).fold(0.0, f64::max);
                assert!(emax < 2e-6, "{pass}: fill / excess mass differ by {emax}");
            }
        }
    }
}

#[test]
fn three_hundred_steps_of_a_collapse_agree() {
    let Some(ctx) = common::gpu() else { return };
    let l = config(&collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35"));
    let (p, lat) = scene(&l);
    let mut c = CpuLbm::new(p.clone(), lat.clone());
    let mut g = GpuLbm::new(ctx, p, lat, 100).unwrap();
    let m0 = c.state.total_mass();
    c.advance(300).unwrap();
    g.advance(300).unwrap();
    let fc = c.fields().unwrap();
    let fg = g.fields().unwrap();
    let gl = g.lattice().unwrap();
    let differ = (0..fc.len()).filter(|&i| fc[i].cell_type != fg[i].cell_type).count();
    let ntypes = fc.iter().filter(|f| f.cell_type == 1 || f.cell_type == 2).count();
    // f32 round-off may flip a conversion at the margin: a few cells at most
    assert!(differ * 100 <= ntypes, "{differ} of {ntypes} cells have another type");
    let umax = fc.iter().map(|f| f.velocity[0].abs().max(f.velocity[2].abs())).fold(0.0, f64::max);
    let du = (0..fc.len())
        .filter(|&i| fc[i].cell_type == 2 && fg[i].cell_type == 2)
        .map(|i| (fc[i].velocity[0] - fg[i].velocity[0]).abs().max((fc[i].velocity[2] - fg[i].velocity[2]).abs()))
        .fold(0.0, f64::max);
    eprintln!("300 steps: {differ} of {ntypes} cell types differ; max velocity difference in liquid {du:.3e} of max speed {umax:.3e}");
    assert!(du < 0.01 * umax, "velocities differ by {du} (max speed {umax})");
    let mg = gl.total_mass();
    assert!(((mg - m0) / m0).abs() < 1e-5, "GPU mass changed by {}", (mg - m0) / m0);
}

/// The GPU's lists of tiles (built by `surface_finalize` for the next step with
/// `shaders/lbm/tiles.wgsl`, with their indirect dispatch arguments: the active tiles,
/// those holding liquid or interface cells, those holding interface cells) against their CPU twins `Tiles::rebuild` and `Tiles::material_and_surface` on the
/// same types, and the GPU step over the lists against the GPU step over every node, bit
/// for bit: a collapse with walls, and one with a periodic pair along x, where the material
/// crosses the seam.
#[test]
fn gpu_active_tiles_are_the_cpu_tiles_and_give_the_dense_gpu_result() {
    use granflow::lbm::state::{GAS, TYPE_MASK};
    use granflow::lbm::tiles::Tiles;
    let Some(ctx) = common::gpu() else { return };
    let cases = [
        collapse(40, 30, 10, 20, "model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35"),
        // an odd node count (41 x 31): the output fields read back from the population copy
        collapse(41, 31, 10, 20, "model = \"newtonian\"\nviscosity = 0.05").replace("[lbm]\n", "[lbm]\nboundaries = [\"periodic\", \"periodic\", \"periodic\", \"periodic\", \"wall\", \"wall\"]\n"),
        // three dimensions (tiles of 4^3, cut at the lattice's edge along y and z): a block
        // 3 cells deep in a box 7 cells deep
        collapse(22, 18, 8, 12, "model = \"newtonian\"\nviscosity = 0.05").replace("size = [0.022, 0.001,", "size = [0.022, 0.007,").replace("block_max = [0.008, 0.001,", "block_max = [0.008, 0.003,"),
        // tiles of 4 x 3 x 4 (48 nodes: a tile may span two workgroups of 64 invocations)
        collapse(22, 18, 8, 12, "model = \"newtonian\"\nviscosity = 0.05").replace("size = [0.022, 0.001,", "size = [0.022, 0.003,").replace("block_max = [0.008, 0.001,", "block_max = [0.008, 0.003,"),
    ];
    for text in cases {
        let (p, lat) = scene(&config(&text));
        eprintln!("lattice {:?}", lat.topo.dims);
        let lists = |flags: &[u32]| {
            let t = Tiles::new(lat.topo, flags, false);
            let (material, surface) = t.material_and_surface(flags);
            vec![t.active().to_vec(), material, surface]
        };
        let start = lists(&lat.flags);
        let mut tiled = GpuLbm::new(ctx.clone(), p.clone(), lat.clone(), 100).unwrap();
        let mut dense = GpuLbm::dense(ctx.clone(), p, lat.clone(), 100).unwrap();
        assert_eq!(tiled.tile_lists().unwrap(), start, "the uploaded lists");
        assert!(start[2].len() <= start[1].len() && start[1].len() < start[0].len(), "each list no longer than the one before: {:?}", start.iter().map(Vec::len).collect::<Vec<_>>());
        let mut changed = false;
        for round in 1..=6 {
            tiled.advance(250).unwrap();
            dense.advance(250).unwrap();
            let (a, b) = (tiled.lattice().unwrap(), dense.lattice().unwrap());
            let step = 250 * round;
            if let Some(n) = (0..a.flags.len()).find(|&n| a.flags[n] != b.flags[n]) {
                panic!("step {step}, node {n}: type {} over the active tiles, {} over every node", a.flags[n], b.flags[n]);
            }
            for n in 0..a.flags.len() {
                assert_eq!(a.cell[n], b.cell[n], "step {step}, node {n}: state");
                assert_eq!(a.surface[n], b.surface[n], "step {step}, node {n}: fill and excess");
                if a.flags[n] & TYPE_MASK != GAS {
                    assert_eq!(a.f[n], b.f[n], "step {step}, node {n}: populations");
                }
            }
            let (fa, fb) = (tiled.fields().unwrap(), dense.fields().unwrap());
            for n in 0..fa.len() {
                assert_eq!(fa[n], fb[n], "step {step}, node {n}: output fields");
            }
            let cpu = lists(&a.flags);
            let gpu = tiled.tile_lists().unwrap();
            for (k, what) in ["active tiles", "tiles with liquid or interface cells", "tiles with interface cells"].iter().enumerate() {
                assert_eq!(gpu[k], cpu[k], "step {step}: {what}");
            }
            assert_eq!(tiled.active_tiles().unwrap(), cpu[0], "step {step}: active tiles");
            changed |= cpu[0] != start[0] && cpu[2] != start[2];
        }
        assert!(changed, "the active tiles never followed the material");
    }
}

/// Each variant of the general pass on the GPU (the pipeline compiled with the scene's
/// parts through `override` constants) against the CPU's variant: one pass from an evolved
/// state, then 200 steps from it.
#[test]
fn each_gpu_variant_matches_the_cpu_pass() {
    let Some(ctx) = common::gpu() else { return };
    for (text, parts) in variant_cases() {
        let mut base = cpu(&config(&text));
        base.advance(100).unwrap();
        let mut c = CpuLbm::new(base.params.clone(), base.state.clone());
        let mut g = GpuLbm::new(ctx.clone(), base.params.clone(), base.state.clone(), 50).unwrap();
        let (pc, pg) = (c.partial_step(1), g.partial_step(1).unwrap());
        let fluid: Vec<usize> = (0..pc.cell.len()).filter(|&i| matches!(base.state.flags[i] & 3, 1 | 2)).collect();
        let fmax = fluid.iter().flat_map(|&i| (0..19).map(move |q| (i, q))).map(|(i, q)| (pc.f_next[i][q] - pg.f_next[i][q]).abs()).fold(0.0, f64::max);
        assert!(fmax < 2e-6, "{parts:?}: populations differ by {fmax}");
        let tmax = fluid.iter().map(|&i| (pc.cell[i].tau - pg.cell[i].tau).abs() / pc.cell[i].tau).fold(0.0, f64::max);
        assert!(tmax < 1e-3, "{parts:?}: tau differs by {tmax} (relative)");
        let mmax = fluid.iter().map(|&i| (pc.cell[i].mass - pg.cell[i].mass).abs()).fold(0.0, f64::max);
        assert!(mmax < 2e-6, "{parts:?}: masses differ by {mmax}");
        let (mut c, mut g) = (CpuLbm::new(base.params.clone(), base.state.clone()), GpuLbm::new(ctx.clone(), base.params.clone(), base.state.clone(), 50).unwrap());
        c.advance(200).unwrap();
        g.advance(200).unwrap();
        let (fc, fg) = (c.fields().unwrap(), g.fields().unwrap());
        let both: Vec<usize> = (0..fc.len()).filter(|&i| fc[i].cell_type == 2 && fg[i].cell_type == 2).collect();
        assert!(both.len() > 150, "{parts:?}: {} liquid nodes", both.len());
        let umax = both.iter().map(|&i| fc[i].velocity.iter().fold(0.0f64, |m, v| m.max(v.abs()))).fold(0.0, f64::max);
        let du = both.iter().map(|&i| (0..3).map(|a| (fc[i].velocity[a] - fg[i].velocity[a]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        eprintln!("{parts:?}: 200 steps, velocity difference {du:.2e} of max speed {umax:.2e}");
        assert!(umax > 0.0 && du < 0.01 * umax, "{parts:?}: velocities differ by {du} (max speed {umax})");
        if parts[3] {
            let (lc, lg) = (c.link_forces().unwrap(), g.link_forces().unwrap());
            let top = lc.iter().map(|l| l[0].abs().max(l[2].abs())).fold(0.0, f64::max);
            let dl = lc.iter().zip(&lg).map(|(a, b)| (a[0] - b[0]).abs().max((a[2] - b[2]).abs())).fold(0.0, f64::max);
            assert!(top > 0.0 && dl < 1e-3 * top, "{parts:?}: link forces differ by {dl} of {top}");
        }
    }
}

/// The general pass with f16 population storage (`lbm.population_storage = "f16"`,
/// binary16 pairs, `src/lbm/storage.rs`) against the CPU passes fed the same populations
/// (the f64 state rounded as the storage keeps it): each pass within one binary16 rounding
/// of every population, with the same marks and types; then 300 steps of the collapse
/// against the f64 CPU path and the f32 GPU, with the mass kept.
#[test]
fn f16_populations_are_the_cpu_passes_within_one_rounding() {
    use granflow::config::PopulationStorage;
    use granflow::lbm::storage::f16_rounded;
    let Some(ctx) = common::gpu() else { return };
    for rheology in ["model = \"frictional\"\nviscosity = 0.01\nfriction_coefficient = 0.35", "regularized:model = \"newtonian\"\nviscosity = 0.05"] {
        let (base, _) = evolved(rheology);
        let mut p16 = base.params.clone();
        p16.population_storage = PopulationStorage::F16;
        let mut st = base.state.clone();
        st.f.iter_mut().flatten().for_each(|v| *v = f16_rounded(*v));
        for k in 1..=4 {
            let mut c = CpuLbm::new(base.params.clone(), st.clone());
            let mut g = GpuLbm::new(ctx.clone(), p16.clone(), st.clone(), 1).unwrap();
            let (pc, pg) = (c.partial_step(k), g.partial_step(k).unwrap());
            let pass = PASSES[k - 1];
            let fluid: Vec<usize> = (0..pc.cell.len()).filter(|&i| matches!(st.flags[i] & 3, 1 | 2)).collect();
            // f32 round-off, then one rounding to binary16 (2^-11 of the value)
            let worst = fluid
                .iter()
                .flat_map(|&i| (0..19).map(move |q| (i, q)))
                .map(|(i, q)| (pc.f_next[i][q] - pg.f_next[i][q]).abs() / (2e-6 + pc.f_next[i][q].abs() * 2f64.powi(-10)))
                .fold(0.0, f64::max);
            assert!(worst <= 1.0, "{pass}: populations differ by {worst} of the bound");
            let mmax = fluid.iter().map(|&i| (pc.cell[i].mass - pg.cell[i].mass).abs()).fold(0.0, f64::max);
            assert!(mmax < 2e-6, "{pass}: masses differ by {mmax}");
            if k == 2 || k == 3 {
                assert_eq!(pc.mark, pg.mark, "{pass}: marks differ");
            }
            if k >= 3 {
                assert_eq!(pc.flags_next, pg.flags_next, "{pass}: new cell types differ");
            }
        }
        let m0 = st.total_mass();
        let mut c = CpuLbm::new(base.params.clone(), st.clone());
        let mut g32 = GpuLbm::new(ctx.clone(), base.params.clone(), st.clone(), 100).unwrap();
        let mut g16 = GpuLbm::new(ctx.clone(), p16.clone(), st.clone(), 100).unwrap();
        for b in [&mut c as &mut dyn LbmBackend, &mut g32, &mut g16] {
            b.advance(300).unwrap();
        }
        let (fc, f32s, f16s) = (c.fields().unwrap(), g32.fields().unwrap(), g16.fields().unwrap());
        let liquid: Vec<usize> = (0..fc.len()).filter(|&i| fc[i].cell_type == 2 && f32s[i].cell_type == 2 && f16s[i].cell_type == 2).collect();
        assert!(liquid.len() > 150, "{} liquid nodes", liquid.len());
        let umax = liquid.iter().map(|&i| fc[i].velocity.iter().fold(0.0f64, |m, v| m.max(v.abs()))).fold(0.0, f64::max);
        let differ = |f: &[granflow::lbm::cpu::macroscopic::NodeFields]| liquid.iter().map(|&i| (0..3).map(|a| (fc[i].velocity[a] - f[i].velocity[a]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        let (d32, d16) = (differ(&f32s), differ(&f16s));
        let types = (0..fc.len()).filter(|&i| fc[i].cell_type != f16s[i].cell_type).count();
        let dm = (g16.lattice().unwrap().total_mass() - m0) / m0;
        eprintln!("{rheology:?}: 300 steps, velocity against the CPU: f32 GPU {d32:.2e}, f16 GPU {d16:.2e} of max speed {umax:.2e}; {types} types differ; f16 mass change {dm:.2e}");
        assert!(umax > 0.0 && d16 < 0.02 * umax, "f16: velocities differ by {d16} (max speed {umax})");
        assert!(dm.abs() < 1e-5, "f16: mass changed by {dm}");
    }
}

/// The GPU free surface keeps the mass of a pile at rest: the column on the 4.8 mm lattice
/// for 1 s (55,556 steps; the pile comes to rest at about 0.5 s). When a liquid cell
/// handed on its excess as (rho + excess) - rho in f32, each hop rounded it to the ulp of
/// 1 and this run gained 3.4e-4 of its mass (2.1e-3 over 2 s on the 3.2 mm lattice).
#[test]
fn a_pile_at_rest_keeps_its_mass_on_the_gpu() {
    let Some(ctx) = common::gpu() else { return };
    let sets: Vec<String> = ["lbm.unit_length=4.8e-3", "lbm.unit_time=1.8e-5"].iter().map(|s| s.to_string()).collect();
    let l = granflow::scene::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/column_lbm.toml")), &sets).unwrap();
    let (p, lat) = scene(&l);
    let m0 = lat.total_mass();
    let mut g = GpuLbm::new(ctx, p, lat, 2000).unwrap();
    g.advance(55_556).unwrap();
    let dm = (g.lattice().unwrap().total_mass() - m0) / m0;
    eprintln!("1 s of the 4.8 mm column on the GPU: mass changed by {dm:.2e}");
    assert!(dm.abs() < 2e-5, "the GPU changed the mass by {dm}");
}

/// One population copy in the AA pattern (the GPU's default for f32 storage without slip
/// faces, `shaders/lbm/populations_one.wgsl`) reads and writes every population where it
/// belongs: on each variant of the general pass without slip faces (walls, periodic faces,
/// obstacles, the free surface with its tiles), with every population of every node offset
/// by its own pseudo-random amount of up to 5e-4 (a population taken from the wrong node or
/// direction would be off by about that), three steps (both layouts) of one copy and of two
/// copies each stay within f32 round-off of the f64 CPU path; the fields the host computes
/// from the node state with one copy are the GPU `macroscopic` pass's with two. One copy
/// is refused with slip faces. (One copy and two do not agree to the bit: the shader
/// compiler may fuse different multiply-adds in the two.)
#[test]
fn one_population_copy_puts_every_population_where_it_belongs() {
    use granflow::lbm::features::{Features, Kernel};
    let Some(ctx) = common::gpu() else { return };
    let mut compared = 0;
    for (text, parts) in variant_cases() {
        let mut base = cpu(&config(&text));
        base.advance(50).unwrap();
        let (p, mut st) = (base.params.clone(), base.state.clone());
        let Kernel::General { one_copy, .. } = Features::of(&p).kernel() else { panic!("{parts:?}: not the general pass") };
        if Features::of(&p).slip_faces {
            assert!(!one_copy, "{parts:?}: one copy chosen with slip faces");
            assert!(GpuLbm::with_layout(ctx.clone(), p, st, 10, false, true).is_err(), "{parts:?}: one copy accepted with slip faces");
            continue;
        }
        assert!(one_copy, "{parts:?}: two copies chosen without slip faces");
        let mut h: u64 = 12345;
        for v in st.f.iter_mut().flatten() {
            h = h.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            *v += ((h >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 1e-3;
        }
        let tiles = p.free_surface;
        let mut c = CpuLbm::new(p.clone(), st.clone());
        let mut one = GpuLbm::with_layout(ctx.clone(), p.clone(), st.clone(), 10, tiles, true).unwrap();
        let mut two = GpuLbm::with_layout(ctx.clone(), p.clone(), st.clone(), 10, tiles, false).unwrap();
        for step in 1..=3 {
            c.advance(1).unwrap();
            one.advance(1).unwrap();
            two.advance(1).unwrap();
            let (lc, la, lb) = (c.lattice().unwrap(), one.lattice().unwrap(), two.lattice().unwrap());
            let fluid: Vec<usize> = (0..lc.f.len()).filter(|&i| matches!(lc.flags[i] & 3, 1 | 2)).collect();
            for (name, l) in [("one copy", &la), ("two copies", &lb)] {
                let df = fluid.iter().flat_map(|&i| (0..19).map(move |q| (i, q))).map(|(i, q)| (lc.f[i][q] - l.f[i][q]).abs()).fold(0.0, f64::max);
                assert!(df < 1e-7, "{parts:?}, {name}, step {step}: populations differ from the CPU's by {df}");
                let dm = fluid.iter().map(|&i| (lc.cell[i].mass - l.cell[i].mass).abs()).fold(0.0, f64::max);
                assert!(dm < 1e-6, "{parts:?}, {name}, step {step}: masses differ from the CPU's by {dm}");
                assert_eq!(lc.flags, l.flags, "{parts:?}, {name}, step {step}: types differ");
            }
        }
        let (fa, fb) = (one.fields().unwrap(), two.fields().unwrap());
        // each field within 1e-5 of its largest magnitude (the two runs differ at f32 round-off)
        let fields: [fn(&granflow::lbm::cpu::macroscopic::NodeFields) -> f64; 7] =
            [|x| x.velocity[0], |x| x.velocity[1], |x| x.velocity[2], |x| x.pressure, |x| x.viscosity, |x| x.fill, |x| x.mass];
        for (k, get) in fields.iter().enumerate() {
            let top = fb.iter().map(|y| get(y).abs()).fold(0.0, f64::max);
            let d = fa.iter().zip(&fb).map(|(x, y)| (get(x) - get(y)).abs()).fold(0.0, f64::max);
            assert!(d <= 1e-5 * top, "{parts:?}: field {k} differs by {d} of {top}");
        }
        assert!(fa.iter().zip(&fb).all(|(x, y)| x.cell_type == y.cell_type), "{parts:?}: field types differ");
        compared += 1;
    }
    assert!(compared >= 6, "only {compared} scenes compared");
}
