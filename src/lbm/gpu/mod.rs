//! GPU driver of the LBM: buffers, one explicit bind group layout for all passes, one
//! population copy in the AA pattern (two pipelines of each pass that touches the
//! populations, one per layout) or two copies in ping-pong (two bind groups), many steps per
//! submission, readback only for output and measurements.

pub mod node_bits;
pub mod plain;

use std::sync::Arc;
use std::time::Instant;

use crate::config::{BoundaryKind, PopulationStorage, RheologyModel};
use crate::error::{Error, Result};
use crate::gpu::context::Needs;
use crate::gpu::pipeline::{bind_group, bind_layout, groups, pipelines_overriding, storage, BindKind};
use crate::gpu::readback::read_buffer;
use crate::gpu::shaders::lbm_source;
use crate::gpu::GpuContext;

use super::cpu::macroscopic::NodeFields;
use super::lattice::Q;
use super::params::LbmParams;
use super::state::{CellState, Lattice, Surface, INTERFACE, LIQUID};
use super::step::LbmBackend;
use super::storage;
use super::tiles::Tiles;

/// The uniform parameters of every LBM pass (`struct Params` in `shaders/lbm/common.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LbmParamsU {
    /// nx, ny, nz, nodes.
    pub dims: [u32; 4],
    /// Faces -x, -y, -z (0 wall, 1 slip, 2 periodic); w: 1 when the laws read the
    /// overburden pressure.
    pub bnd_lo: [u32; 4],
    /// Faces +x, +y, +z.
    pub bnd_hi: [u32; 4],
    /// g [lattice], slip coefficient.
    pub gravity: [f32; 4],
    /// eta, yield stress, tan(phi), |g| / xi.
    pub rheo0: [f32; 4],
    /// mu_s, mu_2, I_0, grain diameter.
    pub rheo1: [f32; 4],
    /// grain density, Smagorinsky C, tau_min, tau_max.
    pub rheo2: [f32; 4],
    /// mass margin, constant tau, velocity to SI, stress to SI.
    pub misc: [f32; 4],
    /// viscosity to SI, mass to SI, previous-tau scheme flag, bulk tau (0: the node's tau).
    pub misc2: [f32; 4],
    /// rheology model, constant-tau flag, free surface flag, regularised collision flag.
    pub model: [u32; 4],
    /// The 19 velocities c_i (xyz, 0).
    pub dirs: [[i32; 4]; 19],
    /// Direction index of velocity c at (cx + 1) + 3 (cy + 1) + 9 (cz + 1) (99: none).
    pub dir_of: [[u32; 4]; 7],
    /// Nodes per tile along x, y, z ([`Tiles`]); 1 when the node passes visit the active
    /// tiles only (free surface), 0 when they visit every node.
    pub tiles: [u32; 4],
    /// Tiles along x, y, z; nodes per tile.
    pub tile_grid: [u32; 4],
}

fn face(b: BoundaryKind) -> u32 {
    match b {
        BoundaryKind::Wall => 0,
        BoundaryKind::Slip => 1,
        BoundaryKind::Periodic => 2,
    }
}

impl LbmParamsU {
    /// Pack the parameters; with a free surface the node passes visit the active tiles.
    pub fn new(p: &LbmParams) -> Self {
        let (size, grid) = Tiles::geometry(p.dims);
        let per_tile = size.iter().product::<usize>() as u32;
        let r = &p.rheology;
        let u = &p.units;
        let b = p.boundaries;
        Self {
            dims: [p.dims[0] as u32, p.dims[1] as u32, p.dims[2] as u32, p.nodes() as u32],
            bnd_lo: [face(b[0]), face(b[2]), face(b[4]), u32::from(super::cpu::overburden::runs(p))],
            bnd_hi: [face(b[1]), face(b[3]), face(b[5]), 0],
            gravity: [p.gravity[0] as f32, p.gravity[1] as f32, p.gravity[2] as f32, p.slip_coefficient as f32],
            rheo0: [r.eta as f32, r.yield_stress as f32, r.tan_phi as f32, r.g_over_xi as f32],
            rheo1: [r.mu_s as f32, r.mu_2 as f32, r.i_0 as f32, r.grain_diameter as f32],
            rheo2: [r.grain_density as f32, r.smagorinsky as f32, r.tau_min as f32, r.tau_max as f32],
            misc: [p.mass_margin as f32, r.newtonian_tau() as f32, u.velocity_to_si(1.0) as f32, u.stress_to_si(1.0) as f32],
            misc2: [u.viscosity_to_si(1.0) as f32, u.mass_to_si(1.0) as f32, if r.previous_tau { 1.0 } else { 0.0 }, p.bulk_tau.unwrap_or(0.0) as f32],
            model: [
                match r.model {
                    RheologyModel::Newtonian => 0,
                    RheologyModel::Bingham => 1,
                    RheologyModel::Frictional => 2,
                    RheologyModel::Voellmy => 3,
                    RheologyModel::MuI => 4,
                },
                u32::from(r.is_constant()),
                u32::from(p.free_surface),
                u32::from(p.regularized),
            ],
            dirs: std::array::from_fn(|i| [super::lattice::C[i][0], super::lattice::C[i][1], super::lattice::C[i][2], 0]),
            dir_of: {
                let mut t = [[99u32; 4]; 7];
                for (i, c) in super::lattice::C.iter().enumerate() {
                    let k = ((c[0] + 1) + 3 * (c[1] + 1) + 9 * (c[2] + 1)) as usize;
                    t[k / 4][k % 4] = i as u32;
                }
                t
            },
            tiles: [size[0] as u32, size[1] as u32, size[2] as u32, u32::from(p.free_surface)],
            tile_grid: [grid[0] as u32, grid[1] as u32, grid[2] as u32, per_tile],
        }
    }
}

/// Storage buffers an LBM pass binds: 11 in group 0, and in group 1 the lists of tiles,
/// their lengths, the tiles' bits and the next step's dispatch arguments.
pub const STORAGE_BUFFERS: u32 = 15;

/// Bytes per node of the general pass's largest binding: the first buffer of a population
/// copy (no binding holds all 19 directions, [`super::storage`]), the node state (a vec4),
/// or with obstacles the link forces (two vec4).
pub fn largest_binding_bytes_per_node(obstacles: bool, s: PopulationStorage) -> u64 {
    storage::low_buffer_bytes_per_node(s).max(16).max(if obstacles { 32 } else { 0 })
}

/// What the LBM needs of the device: its largest binding ([`largest_binding_bytes_per_node`]).
pub fn needs(p: &LbmParams) -> Needs {
    let n = p.nodes() as u64;
    Needs { max_binding_bytes: n * largest_binding_bytes_per_node(p.obstacles, p.population_storage), storage_buffers_per_stage: STORAGE_BUFFERS, what: "the LBM lattice" }
}

/// Bytes of GPU memory per node of the general pass ([`GpuLbm`]): one population copy (19 f32,
/// `one_copy`) or two (2 x 19 f32, or 2 x 10 words of f16 pairs), the node bits (type, new
/// type and marks in 16 bits, [`node_bits`]), cell and rho_u (vec4 each), and the link
/// forces (2 x vec4) where there are obstacles. With two copies the output fields use the
/// copy that the next step writes; with one the host computes them from the node state.
/// The lists of tiles add 32 B per tile (two sets of three lists, and a word of bits per set,
/// [`TILE_LISTS`]).
pub fn general_bytes_per_node(obstacles: bool, s: PopulationStorage, one_copy: bool) -> u64 {
    let copies = if one_copy { 1 } else { 2 };
    copies * storage::copy_bytes_per_node(s) + node_bits::BYTES_PER_NODE + 16 + 16 + if obstacles { 32 } else { 0 }
}

/// The lists of tiles the GPU keeps (`shaders/lbm/common.wgsl`): the active tiles, those
/// that hold liquid or interface cells, those that hold interface cells.
pub const TILE_LISTS: usize = 3;

/// The active tiles and the tiles beside them (`LIST_ACTIVE` of `shaders/lbm/common.wgsl`).
pub const LIST_ACTIVE: usize = 0;
/// The tiles that hold liquid or interface cells (`LIST_MATERIAL`).
pub const LIST_MATERIAL: usize = 1;
/// The tiles that hold interface cells (`LIST_SURFACE`).
pub const LIST_SURFACE: usize = 2;

/// The sets of lists (`tile_set` of `shaders/lbm/common.wgsl`): a step's passes visit one
/// while its `surface_finalize` builds the other for the next step.
const TILE_SETS: usize = 2;

/// A pass of one LBM step, for running passes one at a time in tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LbmPass {
    /// `overburden.wgsl` (only with `rheology.pressure = "overburden"`).
    Overburden,
    /// `surface_exchange` of `surface.wgsl` (free surface; before `stream_collide`).
    SurfaceExchange,
    /// `stream_collide.wgsl`.
    StreamCollide,
    /// `surface_mark` of `surface.wgsl`.
    SurfaceMark,
    /// `surface_convert` of `surface.wgsl`.
    SurfaceConvert,
    /// `surface_finalize` of `surface.wgsl` (with the active tiles, it builds the next
    /// step's lists of tiles, `tiles.wgsl`).
    SurfaceFinalize,
}

impl LbmPass {
    /// The list of tiles a node pass visits with active tiles (`LIST_ACTIVE`,
    /// `LIST_MATERIAL`, `LIST_SURFACE` of `shaders/lbm/common.wgsl`): the mass exchange and
    /// the marks work on interface cells only, stream-collide on liquid and interface cells.
    pub fn tile_list(self) -> usize {
        match self {
            LbmPass::SurfaceExchange | LbmPass::SurfaceMark => LIST_SURFACE,
            LbmPass::StreamCollide => LIST_MATERIAL,
            _ => LIST_ACTIVE,
        }
    }
}

/// The LBM on the GPU (f32 deviations from the weights).
pub struct GpuLbm {
    ctx: Arc<GpuContext>,
    params: LbmParams,
    like: Lattice,
    n: usize,
    /// Ping-pong copies, each as (directions 0..10, directions 10..19); with one copy
    /// (`one_copy`) the second pair is 16 bytes each, bound where a shader does not read it.
    f: [[wgpu::Buffer; 2]; 2],
    /// One population copy in the AA pattern (`shaders/lbm/populations_one.wgsl`).
    one_copy: bool,
    /// Types, new types and marks of the nodes, 16 bits each ([`node_bits`]).
    bits: wgpu::Buffer,
    /// The node passes visit the active tiles only (free surface, unless made dense).
    tiles_on: bool,
    /// The lists of tiles, [`TILE_SETS`] sets of [`TILE_LISTS`], each in no order.
    active: wgpu::Buffer,
    /// The length of each list of each set (`tile_counts` of `common.wgsl`).
    tile_counts: wgpu::Buffer,
    /// Indirect dispatch arguments of the node passes over each set's lists.
    args: [wgpu::Buffer; TILE_SETS],
    /// Group 1 of the passes of a step whose lists are set k: the lists, their lengths, the
    /// tiles' bits, the other set's dispatch arguments and which set is which.
    bind_tiles: [wgpu::BindGroup; TILE_SETS],
    /// The set of lists of this step.
    list_set: usize,
    cell: wgpu::Buffer,
    rho_u: wgpu::Buffer,
    /// Link forces (one element when the lattice has no obstacle node).
    force: wgpu::Buffer,
    /// The lattice has obstacle nodes.
    links: bool,
    pressure: wgpu::Buffer,
    bind: [wgpu::BindGroup; 2],
    /// `stream_collide`, `surface_exchange` and `surface_convert`, one pipeline per layout the
    /// step starts from with one copy (local, streamed), else one.
    p_stream: Vec<wgpu::ComputePipeline>,
    p_exchange: Vec<wgpu::ComputePipeline>,
    p_convert: Vec<wgpu::ComputePipeline>,
    /// `surface_mark`, `surface_finalize`.
    p_surface: Vec<wgpu::ComputePipeline>,
    /// None with one copy (no free copy to write the fields into).
    p_macro: Option<wgpu::ComputePipeline>,
    p_overburden: wgpu::ComputePipeline,
    /// Two copies: 0 when f[0] holds the current populations. One copy: 0 when they are in
    /// the local layout, 1 in the streamed one.
    parity: usize,
    steps_per_submit: u64,
    seconds: f64,
}

impl GpuLbm {
    /// Upload a lattice and build the pipelines; with a free surface a step visits the
    /// active tiles only ([`Tiles`]).
    pub fn new(ctx: Arc<GpuContext>, params: LbmParams, lattice: Lattice, steps_per_submit: u32) -> Result<Self> {
        let tiles_on = params.free_surface;
        Self::with_tiles(ctx, params, lattice, steps_per_submit, tiles_on)
    }

    /// A GPU solver that visits every node in every step (the reference of the active
    /// tiles, as [`super::step::CpuLbm::dense`]).
    pub fn dense(ctx: Arc<GpuContext>, params: LbmParams, lattice: Lattice, steps_per_submit: u32) -> Result<Self> {
        Self::with_tiles(ctx, params, lattice, steps_per_submit, false)
    }

    fn with_tiles(ctx: Arc<GpuContext>, params: LbmParams, lattice: Lattice, steps_per_submit: u32, tiles_on: bool) -> Result<Self> {
        let one_copy = matches!(crate::lbm::features::Features::of(&params).kernel(), crate::lbm::features::Kernel::General { one_copy: true, .. });
        Self::with_layout(ctx, params, lattice, steps_per_submit, tiles_on, one_copy)
    }

    /// A GPU solver with one population copy or two (`one_copy`: f32 storage and no slip
    /// faces, else an error): the two layouts give the same numbers, which the tests check.
    pub fn with_layout(ctx: Arc<GpuContext>, params: LbmParams, lattice: Lattice, steps_per_submit: u32, tiles_on: bool, one_copy: bool) -> Result<Self> {
        let d = &ctx.device;
        if one_copy && (params.population_storage != PopulationStorage::F32 || crate::lbm::features::Features::of(&params).slip_faces) {
            return Err(Error::Gpu("one population copy needs f32 storage and no slip faces".into()));
        }
        let n = lattice.topo.len();
        if params.population_storage == PopulationStorage::F16 && !ctx.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::SHADER_F16_IN_F32) {
            return Err(Error::Gpu(format!(
                "lbm.population_storage = \"f16\" needs pack2x16float in shaders (downlevel flag SHADER_F16_IN_F32), which adapter {} lacks: set \"f32\"",
                ctx.describe()
            )));
        }
        let mut pu = LbmParamsU::new(&params);
        pu.tiles[3] = u32::from(tiles_on);
        let buf_params = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lbm params"),
            size: std::mem::size_of::<LbmParamsU>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue.write_buffer(&buf_params, 0, bytemuck::bytes_of(&pu));
        let (lo, hi) = if one_copy { storage::encode_one_copy(&lattice.f) } else { storage::encode(params.population_storage, &lattice.f) };
        let halves = |k: usize| [storage(d, &format!("f{k} lo"), bytemuck::cast_slice(&lo)), storage(d, &format!("f{k} hi"), bytemuck::cast_slice(&hi))];
        let unused = || [storage(d, "f1 lo (unused)", &[0u8; 16]), storage(d, "f1 hi (unused)", &[0u8; 16])];
        let f = if one_copy { [halves(0), unused()] } else { [halves(0), halves(1)] };
        // types and marks, 16 bits per node (node_bits.rs); bindings 4 and 7 are not read
        let bits = storage(d, "node bits", bytemuck::cast_slice(&node_bits::pack(&lattice.flags, lattice.surface.iter().map(|s| s.massex))));
        let unread = storage(d, "bindings 4, 7 (unused)", &[0u8; 16]);
        let (cell_v, rho_u_v) = cells_to_gpu(&lattice);
        let cell = storage(d, "cell", bytemuck::cast_slice(&cell_v));
        let rho_u = storage(d, "rho_u", bytemuck::cast_slice(&rho_u_v));
        // link forces only where an obstacle node can have links
        let links = lattice.flags.iter().any(|f| f & super::state::TYPE_MASK == super::state::SOLID);
        let mut fv4 = vec![[0f32; 4]; if links { 2 * n } else { 1 }];
        if links {
            for (k, fl) in lattice.force.iter().enumerate() {
                fv4[k] = [fl[0] as f32, fl[1] as f32, fl[2] as f32, 0.0];
                fv4[n + k] = [fl[3] as f32, fl[4] as f32, fl[5] as f32, 0.0];
            }
        }
        let force = storage(d, "force", bytemuck::cast_slice(&fv4));
        let pressure_len = if super::cpu::overburden::runs(&params) { n } else { 1 };
        let pressure = storage(d, "pressure", bytemuck::cast_slice(&vec![0f32; pressure_len]));
        // the three lists of tiles (common.wgsl, LIST_ACTIVE ...) as the CPU path makes
        // them, in set 0; set 1 is emptied by the first step, and no tile's bits are set
        let (tile_count, lists) = if tiles_on {
            let start = Tiles::new(lattice.topo, &lattice.flags, false);
            let (material, surface) = start.material_and_surface(&lattice.flags);
            (start.counts().1, [start.active().to_vec(), material, surface])
        } else {
            (0, [Vec::new(), Vec::new(), Vec::new()])
        };
        let per_list = tile_count.max(1);
        let mut list = vec![0u32; TILE_SETS * TILE_LISTS * per_list];
        for (k, l) in lists.iter().enumerate() {
            list[k * per_list..k * per_list + l.len()].copy_from_slice(l);
        }
        let count = lists.each_ref().map(|l| l.len() as u32);
        let active = storage(d, "tile lists", bytemuck::cast_slice(&list));
        // each list's length: set 0 at words 0..3, set 1 at 4..7
        let mut counts = [0u32; 4 * TILE_SETS];
        counts[..TILE_LISTS].copy_from_slice(&count);
        let tile_counts = storage(d, "tile counts", bytemuck::cast_slice(&counts));
        let tile_bits = storage(d, "tile bits", bytemuck::cast_slice(&vec![0u32; TILE_SETS * per_list]));
        let args = [0, 1].map(|set| {
            use wgpu::util::DeviceExt;
            // set 0's lists as uploaded, set 1's as the first step's reset leaves them
            let dispatch: Vec<u32> = count
                .iter()
                .flat_map(|&c| {
                    let (gx, gy) = if set == 0 { groups(c as usize * pu.tile_grid[3] as usize) } else { (1, 1) };
                    [gx, gy, 1]
                })
                .collect();
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("tile dispatch"),
                contents: bytemuck::cast_slice(&dispatch),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            })
        });
        // which set is this step's (x) and the next step's (y), for each set
        let tile_set = [0u32, 1].map(|set| {
            use wgpu::util::DeviceExt;
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("tile set"),
                contents: bytemuck::cast_slice(&[set, 1 - set, 0, 0]),
                usage: wgpu::BufferUsages::UNIFORM,
            })
        });
        use BindKind::*;
        // one copy: bindings 1 and 10 are read and written in place
        let src_kind = if one_copy { ReadWrite } else { Read };
        let layout = bind_layout(d, "lbm", &[Uniform, src_kind, ReadWrite, ReadWrite, ReadWrite, ReadWrite, ReadWrite, ReadWrite, ReadWrite, ReadWrite, src_kind, ReadWrite]);
        let bind = [0, 1].map(|parity| {
            let k = if one_copy { 0 } else { parity };
            bind_group(
                d,
                &layout,
                &[&buf_params, &f[k][0], &f[1 - k][0], &bits, &unread, &cell, &rho_u, &unread, &force, &pressure, &f[k][1], &f[1 - k][1]],
            )
        });
        // group 1: the lists of tiles; in a step over set k the node passes dispatch from
        // args[k] and surface_finalize writes args[1 - k] (bound here, never both ways at once)
        let layout_nodes = bind_layout(d, "lbm tiles", &[ReadWrite, ReadWrite, ReadWrite, ReadWrite, Uniform]);
        let bind_tiles = [0, 1].map(|set| bind_group(d, &layout_nodes, &[&active, &tile_counts, &tile_bits, &args[1 - set], &tile_set[set]]));
        let stored = params.population_storage;
        let geometry = geometry_constants(&pu, crate::lbm::features::Features::of(&params).slip_faces);
        let make = |pass: &str, layouts: &[&wgpu::BindGroupLayout], entries: &[&str]| pipelines_overriding(d, pass, lbm_source(pass, stored, one_copy), layouts, entries, &geometry);
        let nodes = [&layout, &layout_nodes];
        // the variant with the scene's parts only (src/lbm/features.rs)
        let parts = [geometry.as_slice(), &crate::lbm::features::Features::of(&params).pipeline_constants()].concat();
        // with one copy, one pipeline per layout a step starts from (STREAMED 0, 1)
        let layouts_of = |constants: &[(&'static str, f64)]| -> Vec<Vec<(&'static str, f64)>> {
            if one_copy {
                (0..2).map(|v| [constants, &[("STREAMED", v as f64)]].concat()).collect()
            } else {
                vec![constants.to_vec()]
            }
        };
        let p_stream = layouts_of(&parts)
            .iter()
            .map(|c| pipelines_overriding(d, "stream_collide", lbm_source("stream_collide", stored, one_copy), &nodes, &["stream_collide"], c).remove(0))
            .collect();
        let (mut p_exchange, mut p_convert) = (Vec::new(), Vec::new());
        for c in layouts_of(&geometry) {
            let mut v = pipelines_overriding(d, "surface", lbm_source("surface", stored, one_copy), &nodes, &["surface_exchange", "surface_convert"], &c);
            p_convert.push(v.remove(1));
            p_exchange.push(v.remove(0));
        }
        let p_surface = make("surface", &nodes, &["surface_mark", "surface_finalize"]);
        let p_macro = crate::gpu::shaders::lbm_has_pass("macroscopic", one_copy).then(|| make("macroscopic", &nodes, &["macroscopic"]).remove(0));
        let p_overburden = make("overburden", &nodes, &["overburden"]).remove(0);
        Ok(Self {
            ctx,
            params,
            like: lattice,
            n,
            f,
            one_copy,
            bits,
            tiles_on,
            active,
            tile_counts,
            args,
            bind_tiles,
            list_set: 0,
            cell,
            rho_u,
            force,
            links,
            pressure,
            bind,
            p_stream,
            p_exchange,
            p_convert,
            p_surface,
            p_macro,
            p_overburden,
            parity: 0,
            steps_per_submit: steps_per_submit.max(1) as u64,
            seconds: 0.0,
        })
    }

    fn encode(&self, cp: &mut wgpu::ComputePass, pass: LbmPass, parity: usize) {
        cp.set_bind_group(0, &self.bind[parity], &[]);
        cp.set_bind_group(1, &self.bind_tiles[self.list_set], &[]);
        // with one copy, the pipeline of the layout the step starts from
        let v = if self.one_copy { parity } else { 0 };
        let pl = match pass {
            LbmPass::Overburden => &self.p_overburden,
            LbmPass::SurfaceExchange => &self.p_exchange[v],
            LbmPass::StreamCollide => &self.p_stream[v],
            LbmPass::SurfaceMark => &self.p_surface[0],
            LbmPass::SurfaceConvert => &self.p_convert[v],
            LbmPass::SurfaceFinalize => &self.p_surface[1],
        };
        cp.set_pipeline(pl);
        let items = match pass {
            LbmPass::Overburden => self.params.dims[0] * self.params.dims[1],
            // the node passes: over the tiles of their list, as many workgroups as the last
            // step's `surface_finalize` made its list need
            _ if self.tiles_on => return cp.dispatch_workgroups_indirect(&self.args[self.list_set], 12 * pass.tile_list() as u64),
            _ => self.n,
        };
        let (gx, gy) = groups(items);
        cp.dispatch_workgroups(gx, gy, 1);
    }

    /// The active tiles, ascending (as [`Tiles::active`] lists them).
    pub fn active_tiles(&self) -> Result<Vec<u32>> {
        Ok(self.tile_lists()?.swap_remove(0))
    }

    /// The three lists of tiles of this step, each ascending: the active tiles, those that
    /// hold liquid or interface cells, those that hold interface cells (as [`Tiles::active`]
    /// and [`Tiles::material_and_surface`] list them).
    pub fn tile_lists(&self) -> Result<Vec<Vec<u32>>> {
        let counts: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.tile_counts)?;
        let all: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.active)?;
        let per_list = all.len() / (TILE_SETS * TILE_LISTS);
        let set = self.list_set;
        Ok((0..TILE_LISTS)
            .map(|k| {
                let at = (TILE_LISTS * set + k) * per_list;
                let mut l = all[at..at + counts[4 * set + k] as usize].to_vec();
                l.sort_unstable();
                l
            })
            .collect())
    }

    /// The passes of one step.
    /// (the same list as [`super::step::passes`]).
    pub fn step_passes(&self) -> Vec<LbmPass> {
        let mut v = if super::cpu::overburden::runs(&self.params) { vec![LbmPass::Overburden] } else { vec![] };
        if self.params.free_surface {
            v.extend([LbmPass::SurfaceExchange, LbmPass::StreamCollide, LbmPass::SurfaceMark, LbmPass::SurfaceConvert, LbmPass::SurfaceFinalize]);
        } else {
            v.push(LbmPass::StreamCollide);
        }
        v
    }

    /// The overburden pressure of every node as the last `overburden` pass wrote it.
    pub fn overburden_pressure(&self) -> Result<Vec<f64>> {
        let v: Vec<f32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.pressure)?;
        Ok(v.into_iter().map(f64::from).collect())
    }

    fn submit_steps(&mut self, steps: u64) {
        let passes = self.step_passes();
        let mut enc = self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("lbm") });
        {
            let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("lbm steps"), timestamp_writes: None });
            for _ in 0..steps {
                for &p in &passes {
                    self.encode(&mut cp, p, self.parity);
                }
                // the lists surface_finalize built are the next step's
                if self.tiles_on {
                    self.list_set = 1 - self.list_set;
                }
                self.parity = 1 - self.parity;
            }
        }
        self.ctx.queue.submit([enc.finish()]);
    }

    /// Run the first `k` passes of one step without swapping the buffers, and return what
    /// they wrote (for the per-pass comparison with the CPU twins). With one population copy
    /// the step has rewritten the populations in place, and with active tiles
    /// `surface_finalize` has begun the next step's lists: the solver is for reading only
    /// afterwards.
    pub fn partial_step(&mut self, k: usize) -> Result<super::step::StepProbe> {
        let passes = self.step_passes();
        let mut enc = self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("lbm partial") });
        {
            let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("lbm partial"), timestamp_writes: None });
            // `overburden` and `surface_exchange` go with `stream_collide`, as in the CPU path
            let extra = if k >= 1 { passes.iter().take_while(|p| **p != LbmPass::StreamCollide).count() } else { 0 };
            for &p in passes.iter().take(k + extra) {
                self.encode(&mut cp, p, self.parity);
            }
        }
        self.ctx.queue.submit([enc.finish()]);
        self.wait()?;
        let f_next = self.read_populations(1 - self.parity)?;
        // the node bits hold the marks and the new types (the CPU path: two arrays)
        let words: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.bits)?;
        let mark = node_bits::marks(&words, self.n);
        let flags_next = node_bits::new_flags(&words, &self.like.flags);
        let (cell, surface) = self.read_cells()?;
        Ok(super::step::StepProbe { f_next, flags_next, mark, cell, surface })
    }

    /// The flag words of the step (types from the GPU, obstacle indices from the host).
    fn read_flags(&self) -> Result<Vec<u32>> {
        let words: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.bits)?;
        Ok(node_bits::flags(&words, &self.like.flags))
    }

    /// The words of copy `k` of the populations, both buffers.
    fn read_copy(&self, k: usize) -> Result<(Vec<u32>, Vec<u32>)> {
        let lo: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.f[k][0])?;
        let hi: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.f[k][1])?;
        Ok((lo, hi))
    }

    /// The post-collision populations of every node: copy `k`, decoded ([`storage::decode`]),
    /// or with one copy the copy in layout `k` (0 local, 1 streamed, [`storage::decode_one_copy`]).
    fn read_populations(&self, k: usize) -> Result<Vec<[f64; Q]>> {
        if self.one_copy {
            let (lo, hi) = self.read_copy(0)?;
            return Ok(storage::decode_one_copy(&lo, &hi, &self.like.topo, k == 1));
        }
        let (lo, hi) = self.read_copy(k)?;
        Ok(storage::decode(self.params.population_storage, &lo, &hi, self.n))
    }

    fn wait(&self) -> Result<()> {
        self.ctx.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| Error::Gpu(format!("device poll failed: {e}")))
    }

    fn read_cells(&self) -> Result<(Vec<CellState>, Vec<Surface>)> {
        let c: Vec<[f32; 4]> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.cell)?;
        let ru: Vec<[f32; 4]> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.rho_u)?;
        let cells = c
            .iter()
            .zip(&ru)
            .map(|(c, r)| CellState { mass: c[0] as f64, tau: c[3] as f64, rho: 1.0 + r[3] as f64, u: [r[0] as f64, r[1] as f64, r[2] as f64] })
            .collect();
        let surf = c.iter().map(|c| Surface { fill: c[1] as f64, massex: c[2] as f64 }).collect();
        Ok((cells, surf))
    }
}

/// The `override` constants of `shaders/lbm/common.wgsl`: the lattice's nodes along x, y, z,
/// the nodes per tile and the tiles along x and y ([`Tiles::geometry`]), and whether the
/// scene has slip faces ([`crate::lbm::features::Features::slip_faces`]).
pub fn geometry_constants(pu: &LbmParamsU, slip_faces: bool) -> Vec<(&'static str, f64)> {
    let (d, t, g) = (pu.dims, pu.tiles, pu.tile_grid);
    vec![
        ("NX", d[0] as f64),
        ("NY", d[1] as f64),
        ("NZ", d[2] as f64),
        ("TILE_X", t[0] as f64),
        ("TILE_Y", t[1] as f64),
        ("TILE_Z", t[2] as f64),
        ("TILES_X", g[0] as f64),
        ("TILES_Y", g[1] as f64),
        ("SLIP_FACES", if slip_faces { 1.0 } else { 0.0 }),
    ]
}

fn cells_to_gpu(l: &Lattice) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    let cell = l.cell.iter().zip(&l.surface).map(|(c, s)| [c.mass as f32, s.fill as f32, s.massex as f32, c.tau as f32]).collect();
    let ru = l.cell.iter().map(|c| [c.u[0] as f32, c.u[1] as f32, c.u[2] as f32, (c.rho - 1.0) as f32]).collect();
    (cell, ru)
}

impl LbmBackend for GpuLbm {
    fn advance(&mut self, steps: u64) -> Result<()> {
        let t = Instant::now();
        let mut left = steps;
        while left > 0 {
            let k = left.min(self.steps_per_submit);
            self.submit_steps(k);
            left -= k;
            self.wait()?;
        }
        self.seconds += t.elapsed().as_secs_f64();
        Ok(())
    }
    fn lattice(&mut self) -> Result<Lattice> {
        let f = self.read_populations(self.parity)?;
        let flags = self.read_flags()?;
        let (cell, surface) = self.read_cells()?;
        let force = self.link_forces()?;
        Ok(Lattice { topo: self.like.topo, f, flags, cell, surface, force })
    }
    fn fields(&mut self) -> Result<Vec<NodeFields>> {
        let Some(p_macro) = &self.p_macro else {
            // one copy: the CPU twin of `macroscopic` on the node state
            let flags = self.read_flags()?;
            let (cell, surface) = self.read_cells()?;
            return Ok(super::cpu::macroscopic::macroscopic(&self.params, &self.like.topo, &flags, &cell, &surface));
        };
        let mut enc = self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("macroscopic") });
        {
            let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("macroscopic"), timestamp_writes: None });
            let (gx, gy) = groups(self.n);
            cp.set_bind_group(0, &self.bind[self.parity], &[]);
            cp.set_bind_group(1, &self.bind_tiles[self.list_set], &[]);
            cp.set_pipeline(p_macro);
            cp.dispatch_workgroups(gx, gy, 1);
        }
        self.ctx.queue.submit([enc.finish()]);
        // the pass wrote them into the copy the next step writes
        let (lo, hi) = self.read_copy(1 - self.parity)?;
        let n = self.n;
        let units = self.params.units;
        let stored = self.params.population_storage;
        Ok((0..n)
            .map(|k| {
                let v = storage::fields_of(stored, &lo, &hi, k);
                let (a, b) = (&v[..4], &v[4..]);
                let ty = b[2] as u32;
                NodeFields {
                    velocity: [a[0] as f64, a[1] as f64, a[2] as f64],
                    pressure: a[3] as f64,
                    density: if ty == INTERFACE || ty == LIQUID { units.density_of_pressure(a[3] as f64) } else { 0.0 },
                    viscosity: b[0] as f64,
                    fill: b[1] as f64,
                    cell_type: ty,
                    mass: b[3] as f64,
                }
            })
            .collect())
    }
    fn link_forces(&mut self) -> Result<Vec<[f64; 6]>> {
        let n = self.n;
        if !self.links {
            return Ok(vec![[0.0; 6]; n]);
        }
        let fo: Vec<[f32; 4]> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.force)?;
        Ok((0..n).map(|k| [fo[k][0], fo[k][1], fo[k][2], fo[n + k][0], fo[n + k][1], fo[n + k][2]].map(|v| v as f64)).collect())
    }
    fn reset_force_sums(&mut self) -> Result<()> {
        if !self.links {
            return Ok(());
        }
        let mut enc = self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("force reset") });
        enc.clear_buffer(&self.force, (self.n * 16) as u64, Some((self.n * 16) as u64));
        self.ctx.queue.submit([enc.finish()]);
        Ok(())
    }
    fn backend(&self) -> &'static str {
        "gpu"
    }
    fn adapter(&self) -> String {
        self.ctx.describe()
    }
    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        vec![("gpu step (all passes)", self.seconds)]
    }
}
