//! Shader sources: each DEM pass is `shaders/dem/common.wgsl` followed by the pass file,
//! each LBM pass `shaders/lbm/common.wgsl`, the population storage and the pass file.

use crate::config::PopulationStorage;

/// The DEM passes: (file stem, entry points).
pub const DEM_PASSES: [(&str, &[&str]); 5] = [
    ("bin", &["clear_cells", "count_cells", "scan_blocks", "scan_block_sums", "add_block_offsets", "scatter_cells"]),
    ("list_neighbours", &["list_neighbours"]),
    ("contacts", &["contacts"]),
    ("gear", &["gear_predict", "gear_correct", "gear_correct_predict"]),
    ("verlet", &["verlet_drift", "verlet_kick", "verlet_kick_drift"]),
];

const DEM_COMMON: &str = include_str!("../../shaders/dem/common.wgsl");

/// The DEM passes that move grains, and so check the neighbour lists' skin
/// (`shaders/dem/skin.wgsl`, bind group 1).
pub const MOVES_GRAINS: [&str; 2] = ["verlet", "gear"];

const DEM_SKIN: &str = include_str!("../../shaders/dem/skin.wgsl");

/// Full WGSL source of a DEM pass.
pub fn dem_source(pass: &str) -> String {
    let body = match pass {
        "bin" => include_str!("../../shaders/dem/bin.wgsl"),
        "list_neighbours" => include_str!("../../shaders/dem/list_neighbours.wgsl"),
        "contacts" => include_str!("../../shaders/dem/contacts.wgsl"),
        "gear" => include_str!("../../shaders/dem/gear.wgsl"),
        "verlet" => include_str!("../../shaders/dem/verlet.wgsl"),
        other => panic!("unknown DEM pass {other}"),
    };
    if MOVES_GRAINS.contains(&pass) {
        return format!("{DEM_COMMON}\n{DEM_SKIN}\n{body}");
    }
    format!("{DEM_COMMON}\n{body}")
}

/// The LBM passes: (file stem, entry points).
pub const LBM_PASSES: [(&str, &[&str]); 4] = [
    ("overburden", &["overburden"]),
    ("stream_collide", &["stream_collide"]),
    ("surface", &["surface_exchange", "surface_mark", "surface_convert", "surface_finalize"]),
    ("macroscopic", &["macroscopic"]),
];

const LBM_COMMON: &str = include_str!("../../shaders/lbm/common.wgsl");

/// The population storage of the LBM passes ([`crate::lbm::storage`]): two copies of
/// f32 or f16 values, or one copy of f32 values in the AA pattern (`one_copy`,
/// `shaders/lbm/populations_one.wgsl`; f32 only).
pub fn lbm_populations(s: PopulationStorage, one_copy: bool) -> &'static str {
    match (s, one_copy) {
        (PopulationStorage::F32, true) => include_str!("../../shaders/lbm/populations_one.wgsl"),
        (PopulationStorage::F32, false) => include_str!("../../shaders/lbm/populations_f32.wgsl"),
        (PopulationStorage::F16, _) => include_str!("../../shaders/lbm/populations_f16.wgsl"),
    }
}

/// The LBM passes that a population layout has: with one copy `macroscopic` has no free copy
/// to write its fields into, and the host computes them from the node state instead.
pub fn lbm_has_pass(pass: &str, one_copy: bool) -> bool {
    !(one_copy && pass == "macroscopic")
}

/// The passes' interface to two population copies (`f_post`, `f_put_*` over the storage's
/// loads and stores), after `populations_f32.wgsl` or `populations_f16.wgsl`.
const LBM_TWO_COPIES: &str = include_str!("../../shaders/lbm/populations_two.wgsl");

/// The lists of active tiles that `surface_finalize` builds for the next step
/// (`shaders/lbm/tiles.wgsl`), before the surface passes.
const LBM_TILES: &str = include_str!("../../shaders/lbm/tiles.wgsl");

/// Full WGSL source of an LBM pass: `shaders/lbm/common.wgsl`, the population storage
/// ([`lbm_populations`]; with two copies followed by `populations_two.wgsl`), then the pass
/// file (the surface passes after `tiles.wgsl`).
pub fn lbm_source(pass: &str, s: PopulationStorage, one_copy: bool) -> String {
    let body = match pass {
        "stream_collide" => include_str!("../../shaders/lbm/stream_collide.wgsl"),
        "surface" => include_str!("../../shaders/lbm/surface.wgsl"),
        "macroscopic" => include_str!("../../shaders/lbm/macroscopic.wgsl"),
        "overburden" => include_str!("../../shaders/lbm/overburden.wgsl"),
        other => panic!("unknown LBM pass {other}"),
    };
    let two = if one_copy { "" } else { LBM_TWO_COPIES };
    let tiles = if pass == "surface" { LBM_TILES } else { "" };
    format!("{LBM_COMMON}\n{}\n{two}\n{tiles}\n{body}", lbm_populations(s, one_copy))
}

/// Parse and validate WGSL with naga (no adapter needed); returns the module and its info.
/// Beyond naga's default capabilities it allows `pack2x16float` / `unpack2x16float` (the
/// f16 population storage): core WGSL, which wgpu grants where the adapter has the
/// downlevel flag `SHADER_F16_IN_F32` (every Vulkan, Metal and DX12 adapter).
pub fn validate(source: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let caps = naga::valid::Capabilities::default() | naga::valid::Capabilities::SHADER_FLOAT16_IN_FLOAT32;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
    Ok((module, info))
}
