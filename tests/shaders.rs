//! Every shader validates with naga (no adapter needed), and the Rust layouts match the
//! sizes naga computes for the WGSL structs.

use granflow::dem::gpu::layout::{GpuForce, GpuGrain, GpuSlot, GpuSphere, ParamsU};
use granflow::config::PopulationStorage;
use granflow::gpu::shaders::{dem_source, lbm_has_pass, lbm_source, validate, DEM_PASSES, LBM_PASSES, MOVES_GRAINS};

#[test]
fn every_dem_shader_validates_with_naga() {
    for (pass, entries) in DEM_PASSES {
        let src = dem_source(pass);
        let (module, _) = validate(&src).unwrap_or_else(|e| panic!("{pass}.wgsl: {e}"));
        for e in entries {
            assert!(module.entry_points.iter().any(|ep| ep.name == *e), "{pass}.wgsl lacks entry point {e}");
        }
    }
}

#[test]
fn every_lbm_shader_validates_with_naga() {
    // each pass with each population storage (shaders/lbm/populations_*.wgsl): two copies
    // of f32 or f16, one copy of f32 (which has no `macroscopic` pass)
    for (storage, one_copy) in [(PopulationStorage::F32, false), (PopulationStorage::F16, false), (PopulationStorage::F32, true)] {
        for (pass, entries) in LBM_PASSES {
            if !lbm_has_pass(pass, one_copy) {
                continue;
            }
            let src = lbm_source(pass, storage, one_copy);
            let (module, _) = validate(&src).unwrap_or_else(|e| panic!("{pass}.wgsl with {storage:?} populations (one copy: {one_copy}): {e}"));
            for e in entries {
                assert!(module.entry_points.iter().any(|ep| ep.name == *e), "{pass}.wgsl lacks entry point {e}");
            }
        }
    }
}

#[test]
fn every_generated_plain_kernel_validates_with_naga() {
    use granflow::config::BoundaryKind::{Periodic, Wall};
    use granflow::lbm::cpu::stream_collide_plain::PlainParams;
    use granflow::lbm::gpu::plain::{plain_source, PlainLayout};
    use granflow::lbm::state::Topology;
    let faces = [[Periodic; 6], [Wall; 6], [Periodic, Periodic, Wall, Wall, Periodic, Periodic]];
    for boundaries in faces {
        for gravity in [[0.0; 3], [1e-5, 0.0, -2e-5]] {
            for dirs_per_buffer in [19, 5, 1] {
                let topo = Topology { dims: [7, 5, 3], boundaries };
                let p = PlainParams { tau: 0.6, gravity };
                let layout = PlainLayout { nodes: topo.len(), dirs_per_buffer };
                let src = plain_source(&topo, &p, &layout);
                let (module, _) = validate(&src).unwrap_or_else(|e| panic!("plain kernel {boundaries:?} {gravity:?} {dirs_per_buffer}: {e}"));
                for e in ["stream_collide_plain_even", "stream_collide_plain_odd"] {
                    assert!(module.entry_points.iter().any(|ep| ep.name == e));
                }
                assert_eq!(module.global_variables.len(), layout.buffers());
            }
        }
    }
}

fn entry_path(name: &str) -> String {
    format!("{}/shaders/lbm/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_lbm_shader_file_is_a_known_pass() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/lbm")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        let stem = name.trim_end_matches(".wgsl");
        let storage = ["populations_f32", "populations_f16", "populations_one", "populations_two"].contains(&stem);
        // the lists of tiles are part of the surface passes' source
        let library = stem == "tiles" && lbm_source("surface", PopulationStorage::F32, true).contains(&std::fs::read_to_string(entry_path(&name)).unwrap());
        assert!(stem == "common" || storage || library || LBM_PASSES.iter().any(|(p, _)| *p == stem), "{name} is not validated by this test");
    }
}

#[test]
fn lbm_params_layout_matches_wgsl() {
    let (module, _) = validate(&lbm_source("stream_collide", PopulationStorage::F32, false)).unwrap();
    assert_eq!(wgsl_size(&module, "Params") as usize, std::mem::size_of::<granflow::lbm::gpu::LbmParamsU>());
}

#[test]
fn every_shader_file_is_a_known_pass() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/dem")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        let stem = name.trim_end_matches(".wgsl");
        assert!(stem == "common" || stem == "skin" || DEM_PASSES.iter().any(|(p, _)| *p == stem), "{name} is not validated by this test");
    }
    // skin.wgsl is validated as part of each pass that moves grains, and of no other
    for (pass, _) in DEM_PASSES {
        assert_eq!(dem_source(pass).contains("fn check_skin"), MOVES_GRAINS.contains(&pass), "{pass}: skin check");
    }
}

fn wgsl_size(module: &naga::Module, name: &str) -> u32 {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (h, _) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("no struct {name}"));
    layouter[h].size
}

#[test]
fn rust_layouts_match_wgsl_structs() {
    let (module, _) = validate(&dem_source("contacts")).unwrap();
    assert_eq!(wgsl_size(&module, "Grain") as usize, std::mem::size_of::<GpuGrain>());
    assert_eq!(wgsl_size(&module, "GrainForce") as usize, std::mem::size_of::<GpuForce>());
    assert_eq!(wgsl_size(&module, "ContactSlot") as usize, std::mem::size_of::<GpuSlot>());
    assert_eq!(wgsl_size(&module, "ObstacleSphere") as usize, std::mem::size_of::<GpuSphere>());
    use encase::ShaderType;
    assert_eq!(wgsl_size(&module, "Params") as u64, ParamsU::min_size().get());
    assert_eq!(ParamsU::default().bytes().len() as u64, ParamsU::min_size().get());
}
