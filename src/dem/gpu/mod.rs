//! GPU driver of the DEM: buffers, explicit bind group layouts, the passes of a step
//! encoded many steps per submission, readback only for output.

pub mod layout;

use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;
use wgpu::util::DeviceExt;

use self::layout::*;
use super::geometry::{Geometry, MAX_OBSTACLES};
use super::grid::{CellBins, Grid};
use super::params::DemParams;
use super::state::{ContactTable, GrainForces, Grains};
use super::step::{DemBackend, Snapshot};
use crate::error::{Error, Result};
use crate::gpu::context::Needs;
use crate::gpu::readback::read_buffer;
use crate::gpu::pipeline::{bind_group, bind_layout, groups, pipelines, pipelines_with, storage, BindKind as Kind};
use super::cpu::list_neighbours::{self, NeighbourLists};
use crate::gpu::shaders::dem_source;
use crate::gpu::GpuContext;

/// One DEM pass, for running passes one at a time (tests compare each with its CPU twin).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// `gear_predict` of `gear.wgsl`.
    GearPredict,
    /// `bin.wgsl` (clear, count, three-pass scan, scatter); in a step only when the skin
    /// check asks for a rebuild (indirect dispatches).
    Bin,
    /// `list_neighbours.wgsl`: the neighbour lists from the bins; in a step only with `Bin`.
    ListNeighbours,
    /// `contacts.wgsl`; its springs become the next step's (the contact tables swap).
    Contacts,
    /// `contacts.wgsl` in a corrector iteration before the last: it reads the step's
    /// springs and writes the other table, which is not kept (no swap).
    ContactsIterate,
    /// `gear_correct` of `gear.wgsl`.
    GearCorrect,
    /// `gear_correct_predict` of `gear.wgsl`: a step's last correction and the next step's
    /// prediction, in place of both between two steps of one submission.
    GearCorrectPredict,
    /// `verlet_drift` of `verlet.wgsl`.
    VerletDrift,
    /// `verlet_kick` of `verlet.wgsl`.
    VerletKick,
    /// `verlet_kick_drift` of `verlet.wgsl`: a step's kick and the next step's drift, in
    /// place of both between two steps of one submission.
    VerletKickDrift,
}

impl Pass {
    /// The shader entry point this pass runs (the name of its CPU twin, `STAGES`).
    pub fn name(self) -> &'static str {
        match self {
            Pass::GearPredict => "gear_predict",
            Pass::Bin => "bin",
            Pass::ListNeighbours => "list_neighbours",
            Pass::Contacts | Pass::ContactsIterate => "contacts",
            Pass::GearCorrect => "gear_correct",
            Pass::GearCorrectPredict => "gear_correct_predict",
            Pass::VerletDrift => "verlet_drift",
            Pass::VerletKick => "verlet_kick",
            Pass::VerletKickDrift => "verlet_kick_drift",
        }
    }

    /// Compute dispatches this pass encodes (`bin`: clear, count, three-pass scan, scatter).
    pub fn dispatches(self) -> usize {
        match self {
            Pass::Bin => 6,
            _ => 1,
        }
    }

    /// Whether a step runs this pass only when the neighbour lists are rebuilt (its
    /// dispatches are indirect, with zero workgroups otherwise).
    pub fn on_rebuild(self) -> bool {
        matches!(self, Pass::Bin | Pass::ListNeighbours)
    }
}

/// The passes of one step, in order: predict, then bin, list_neighbours, contacts, correct
/// `corrector_iterations` times, the order of `CpuDem::step`; with Verlet drift, bin,
/// list_neighbours, contacts, kick. Bin and list_neighbours run only when the skin check
/// asks for it ([`Pass::on_rebuild`]).
pub fn step_passes(p: &DemParams) -> Vec<Pass> {
    if p.integrator == crate::config::Integrator::Verlet {
        return vec![Pass::VerletDrift, Pass::Bin, Pass::ListNeighbours, Pass::Contacts, Pass::VerletKick];
    }
    let k = p.corrector_iterations.max(1);
    let mut v = vec![Pass::GearPredict];
    for it in 0..k {
        v.push(Pass::Bin);
        v.push(Pass::ListNeighbours);
        v.push(if it + 1 == k { Pass::Contacts } else { Pass::ContactsIterate });
        v.push(Pass::GearCorrect);
    }
    v
}

/// The DEM on the GPU (f32, positions as hi + lo).
pub struct GpuDem {
    ctx: Arc<GpuContext>,
    /// Model constants.
    pub params: DemParams,
    /// Walls and obstacles.
    pub geom: Geometry,
    /// Binning grid.
    pub grid: Grid,
    like: Grains,
    n: usize,
    buf_params: wgpu::Buffer,
    buf_grains: wgpu::Buffer,
    buf_forces: wgpu::Buffer,
    buf_cell_count: wgpu::Buffer,
    buf_cell_start: wgpu::Buffer,
    buf_sorted: wgpu::Buffer,
    buf_tables: [wgpu::Buffer; 2],
    buf_obstacle_force: wgpu::Buffer,
    buf_neighbours: wgpu::Buffer,
    buf_built_at: wgpu::Buffer,
    buf_rebuild: wgpu::Buffer,
    /// Skin of the neighbour lists [m].
    pub skin: f64,
    p_bin: Vec<wgpu::ComputePipeline>,
    p_list: wgpu::ComputePipeline,
    p_contacts: wgpu::ComputePipeline,
    p_predict: wgpu::ComputePipeline,
    p_correct: wgpu::ComputePipeline,
    p_correct_predict: wgpu::ComputePipeline,
    p_drift: wgpu::ComputePipeline,
    p_kick: wgpu::ComputePipeline,
    p_kick_drift: wgpu::ComputePipeline,
    bg_bin: wgpu::BindGroup,
    bg_list: wgpu::BindGroup,
    bg_skin: wgpu::BindGroup,
    bg_contacts: [wgpu::BindGroup; 2],
    bg_correct: wgpu::BindGroup,
    parity: usize,
    steps_per_submit: u64,
    seconds: f64,
}

/// The workgroup counts of the rebuild's dispatches, (x, y, z) per kind: the cells, the
/// grains, the blocks of 16 cells of the scan, one workgroup (`skin.wgsl`, request_rebuild).
pub fn rebuild_counts(n_grains: usize, n_cells: usize) -> [u32; 12] {
    let (cx, cy) = groups(n_cells);
    let (gx, gy) = groups(n_grains);
    // scan_blocks reads gid.x only: at most 65535 * 64 blocks (n_cells <= 2^23 here)
    let (bx, _) = groups(n_cells.div_ceil(crate::dem::cpu::bin::BLOCK));
    [cx, cy, 1, gx, gy, 1, bx, 1, 1, 1, 1, 1]
}

/// The passes of `steps` steps in one submission: [`step_passes`] repeated, except that
/// between two steps the last pass of one and the first of the next are one pass
/// ([`Pass::VerletKickDrift`], [`Pass::GearCorrectPredict`]), so the state between
/// submissions is as after whole steps.
pub fn submission_passes(p: &DemParams, steps: u64) -> Vec<Pass> {
    let one = step_passes(p);
    let mut v = Vec::with_capacity(one.len() * steps as usize);
    for _ in 0..steps {
        v.extend_from_slice(&one);
    }
    let mut fused = Vec::with_capacity(v.len());
    let mut k = 0;
    while k < v.len() {
        let pair = match (v[k], v.get(k + 1)) {
            (Pass::VerletKick, Some(Pass::VerletDrift)) => Some(Pass::VerletKickDrift),
            (Pass::GearCorrect, Some(Pass::GearPredict)) => Some(Pass::GearCorrectPredict),
            _ => None,
        };
        fused.push(pair.unwrap_or(v[k]));
        k += if pair.is_some() { 2 } else { 1 };
    }
    fused
}

/// Bytes of the neighbour lists: per grain a row of a count and
/// [`list_neighbours::max_neighbours`] entries, u32 each.
fn lists_bytes(n_grains: usize, max_contacts: usize) -> usize {
    n_grains * (list_neighbours::max_neighbours(max_contacts) + 1) * 4
}

/// Device needs of a DEM scene: its largest binding is the contact table, the grains or
/// the neighbour lists.
pub fn needs(n_grains: usize, p: &DemParams) -> Needs {
    let table = if p.static_friction { (n_grains * p.max_contacts * std::mem::size_of::<GpuSlot>()) as u64 } else { 0 };
    let grains = (n_grains * std::mem::size_of::<GpuGrain>()) as u64;
    let lists = lists_bytes(n_grains, p.max_contacts) as u64;
    Needs { max_binding_bytes: table.max(grains).max(lists), storage_buffers_per_stage: 8, what: "this grain count" }
}

impl GpuDem {
    /// Upload `grains` and build the pipelines. The cells of `grid` are widened by the
    /// neighbour lists' skin ([`list_neighbours::list_grid`]) over the same domain.
    pub fn new(ctx: Arc<GpuContext>, params: DemParams, geom: Geometry, grid: Grid, mut grains: Grains, steps_per_submit: u32) -> Result<Self> {
        grains.set_dt(params.dt);
        let n = grains.len();
        if n == 0 {
            return Err(Error::Input("no grains".into()));
        }
        let (_, r_max) = grains.radius_range();
        let skin = list_neighbours::skin(r_max);
        let size = [0, 1, 2].map(|a| grid.cell_size * grid.dims[a] as f64);
        let grid = list_neighbours::list_grid(size, r_max, skin, n);
        if n.div_ceil(64) > 65535 {
            return Err(Error::Gpu(format!("{n} grains: at most {} fit one dispatch", 65535 * 64)));
        }
        let d = &ctx.device;
        let buf_params = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: &ParamsU::new(&params, &geom, &grid, n, skin).bytes(),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let buf_grains = storage(d, "grains", bytemuck::cast_slice(&grains_to_gpu(&grains)));
        let buf_forces = storage(d, "forces", &vec![0u8; n * std::mem::size_of::<GpuForce>()]);
        let nc = grid.n_cells();
        let buf_cell_count = storage(d, "cell_count", &vec![0u8; nc * 4]);
        let buf_cell_start = storage(d, "cell_start", &vec![0u8; (nc + 1) * 4]);
        let buf_sorted = storage(d, "sorted", &vec![0u8; n * 8]);
        // no spring table with static friction off: 16-byte placeholders for the bindings
        let slots = if params.static_friction { n * params.max_contacts } else { 1 };
        let empty = vec![GpuSlot { spring: [0.0; 3], partner: super::state::EMPTY }; slots];
        let buf_tables = [storage(d, "table_a", bytemuck::cast_slice(&empty)), storage(d, "table_b", bytemuck::cast_slice(&empty))];
        let buf_spheres = storage(d, "spheres", bytemuck::cast_slice(&spheres_to_gpu(&geom)));
        let buf_obstacle_force = storage(d, "obstacle_force", &vec![0u8; n * MAX_OBSTACLES * 16]);
        let buf_neighbours = storage(d, "neighbours", &vec![0u8; lists_bytes(n, params.max_contacts)]);
        let buf_built_at = storage(d, "built_at", &vec![0u8; n * 32]);
        let mut counts = rebuild_counts(n, nc).to_vec();
        counts.extend([0u32; 4]);
        let buf_rebuild = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("rebuild"),
            contents: bytemuck::cast_slice(&counts),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        });

        use Kind::*;
        let l_bin = bind_layout(d, "bin", &[Uniform, Read, ReadWrite, ReadWrite, ReadWrite, ReadWrite]);
        let l_list = bind_layout(d, "list_neighbours", &[Uniform, Read, Read, Read, ReadWrite, ReadWrite]);
        let l_contacts = bind_layout(d, "contacts", &[Uniform, Read, ReadWrite, Read, Read, ReadWrite, Read, ReadWrite, ReadWrite]);
        let l_correct = bind_layout(d, "gear_correct", &[Uniform, ReadWrite, Read]);
        let l_skin = bind_layout(d, "skin", &[Read, ReadWrite]);
        let p_bin = pipelines(d, &dem_source, "bin", &l_bin, &["clear_cells", "count_cells", "scan_blocks", "scan_block_sums", "add_block_offsets", "scatter_cells"]);
        let p_list = pipelines(d, &dem_source, "list_neighbours", &l_list, &["list_neighbours"]).remove(0);
        let p_contacts = pipelines(d, &dem_source, "contacts", &l_contacts, &["contacts"]).remove(0);
        let mut p_gear = pipelines_with(d, "gear", dem_source("gear"), &[&l_correct, &l_skin], &["gear_predict", "gear_correct", "gear_correct_predict"]);
        let p_correct_predict = p_gear.pop().expect("gear_correct_predict");
        let p_correct = p_gear.pop().expect("gear_correct");
        let p_predict = p_gear.pop().expect("gear_predict");
        let mut p_verlet = pipelines_with(d, "verlet", dem_source("verlet"), &[&l_correct, &l_skin], &["verlet_drift", "verlet_kick", "verlet_kick_drift"]);
        let p_kick_drift = p_verlet.pop().expect("verlet_kick_drift");
        let p_kick = p_verlet.pop().expect("verlet_kick");
        let p_drift = p_verlet.pop().expect("verlet_drift");
        let buf_block_sums = storage(d, "block_sums", &vec![0u8; nc.div_ceil(crate::dem::cpu::bin::BLOCK) * 4]);
        let bg_bin = bind_group(d, &l_bin, &[&buf_params, &buf_grains, &buf_cell_count, &buf_cell_start, &buf_sorted, &buf_block_sums]);
        let bg_list = bind_group(d, &l_list, &[&buf_params, &buf_grains, &buf_cell_start, &buf_sorted, &buf_neighbours, &buf_built_at]);
        let bg_skin = bind_group(d, &l_skin, &[&buf_built_at, &buf_rebuild]);
        let contacts_bg = |a: usize| {
            bind_group(
                d,
                &l_contacts,
                &[&buf_params, &buf_grains, &buf_forces, &buf_neighbours, &buf_tables[a], &buf_tables[1 - a], &buf_spheres, &buf_obstacle_force, &buf_rebuild],
            )
        };
        let bg_contacts = [contacts_bg(0), contacts_bg(1)];
        let bg_correct = bind_group(d, &l_correct, &[&buf_params, &buf_grains, &buf_forces]);
        Ok(Self {
            like: grains,
            ctx: ctx.clone(),
            params,
            geom,
            grid,
            n,
            buf_params,
            buf_grains,
            buf_forces,
            buf_cell_count,
            buf_cell_start,
            buf_sorted,
            buf_tables,
            buf_obstacle_force,
            buf_neighbours,
            buf_built_at,
            buf_rebuild,
            skin,
            p_bin,
            p_list,
            p_contacts,
            p_predict,
            p_correct,
            p_correct_predict,
            p_drift,
            p_kick,
            p_kick_drift,
            bg_bin,
            bg_list,
            bg_skin,
            bg_contacts,
            bg_correct,
            parity: 0,
            steps_per_submit: steps_per_submit.max(1) as u64,
            seconds: 0.0,
        })
    }

    /// Encode `pass`; with `on_request` the rebuild passes dispatch the counts the skin
    /// check wrote (indirect: zero workgroups unless a grain crossed half the skin), else
    /// they always run.
    fn encode(&mut self, cp: &mut wgpu::ComputePass, pass: Pass, on_request: bool) {
        let (gx, gy) = groups(self.n);
        let counts = rebuild_counts(self.n, self.grid.n_cells());
        // kind k of rebuild_counts: 0 cells, 1 grains, 2 blocks of 16 cells, 3 one workgroup
        let rebuild = &self.buf_rebuild;
        let dispatch = |cp: &mut wgpu::ComputePass, k: usize| {
            if on_request {
                cp.dispatch_workgroups_indirect(rebuild, (12 * k) as u64);
            } else {
                cp.dispatch_workgroups(counts[3 * k], counts[3 * k + 1], counts[3 * k + 2]);
            }
        };
        match pass {
            Pass::Bin => {
                cp.set_bind_group(0, &self.bg_bin, &[]);
                for (p, kind) in self.p_bin.iter().zip([0, 1, 2, 3, 0, 1]) {
                    cp.set_pipeline(p);
                    dispatch(cp, kind);
                }
            }
            Pass::ListNeighbours => {
                cp.set_pipeline(&self.p_list);
                cp.set_bind_group(0, &self.bg_list, &[]);
                dispatch(cp, 1);
            }
            Pass::Contacts | Pass::ContactsIterate => {
                cp.set_pipeline(&self.p_contacts);
                cp.set_bind_group(0, &self.bg_contacts[self.parity], &[]);
                cp.dispatch_workgroups(gx, gy, 1);
                if self.params.static_friction && pass == Pass::Contacts {
                    self.parity = 1 - self.parity;
                }
            }
            Pass::GearPredict | Pass::GearCorrect | Pass::GearCorrectPredict | Pass::VerletDrift | Pass::VerletKick | Pass::VerletKickDrift => {
                cp.set_pipeline(match pass {
                    Pass::GearPredict => &self.p_predict,
                    Pass::GearCorrect => &self.p_correct,
                    Pass::GearCorrectPredict => &self.p_correct_predict,
                    Pass::VerletDrift => &self.p_drift,
                    Pass::VerletKick => &self.p_kick,
                    _ => &self.p_kick_drift,
                });
                cp.set_bind_group(0, &self.bg_correct, &[]);
                cp.set_bind_group(1, &self.bg_skin, &[]);
                cp.dispatch_workgroups(gx, gy, 1);
            }
        }
    }

    fn submit(&mut self, passes: &[Pass], repeat: u64, on_request: bool) {
        let mut enc = self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("dem") });
        {
            let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("dem step"), timestamp_writes: None });
            for _ in 0..repeat {
                for &p in passes {
                    self.encode(&mut cp, p, on_request);
                }
            }
        }
        self.ctx.queue.submit([enc.finish()]);
    }

    /// Run one pass alone (and wait for it); `Bin` and `ListNeighbours` run whether or not
    /// a rebuild was asked for.
    pub fn run_pass(&mut self, pass: Pass) -> Result<()> {
        self.submit(&[pass], 1, false);
        self.wait()
    }

    /// Run `passes` `repeat` times in one submission (and wait): what a step costs pass by
    /// pass (`examples/pass_timing.rs`). With `on_request` the rebuild passes run only when
    /// asked for, as in a step.
    pub fn run_passes(&mut self, passes: &[Pass], repeat: u64, on_request: bool) -> Result<()> {
        self.submit(passes, repeat, on_request);
        self.wait()
    }

    /// Ask for a rebuild of the neighbour lists at the next evaluation (as the skin check
    /// does).
    pub fn request_rebuild(&self) {
        self.ctx.queue.write_buffer(&self.buf_rebuild, 0, bytemuck::cast_slice(&rebuild_counts(self.n, self.grid.n_cells())));
    }

    /// Rebuilds of the neighbour lists in the steps run so far.
    pub fn rebuilds(&self) -> Result<u64> {
        let v: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_rebuild)?;
        Ok(v[12] as u64)
    }

    /// Read the neighbour lists.
    pub fn read_lists(&self) -> Result<NeighbourLists> {
        let max = list_neighbours::max_neighbours(self.params.max_contacts);
        let v: Vec<u32> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_neighbours)?;
        let at: Vec<[u32; 8]> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_built_at)?;
        let mut l = NeighbourLists::new(self.n, max, self.skin);
        for i in 0..self.n {
            let row = &v[i * (max + 1)..(i + 1) * (max + 1)];
            l.count[i] = row[0];
            l.entries[i * max..(i + 1) * max].copy_from_slice(&row[1..]);
            let p = |a: usize| layout::from_fixed(at[i][a], at[i][4 + a] as i32);
            l.built_at[i] = DVec3::new(p(0), p(1), p(2));
        }
        Ok(l)
    }

    fn wait(&self) -> Result<()> {
        self.ctx
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::Gpu(format!("device poll failed: {e}")))
    }

    /// The passes of one step (see [`step_passes`]).
    pub fn step_passes(&self) -> Vec<Pass> {
        step_passes(&self.params)
    }

    /// Replace the grains on the device (the contact table is kept).
    pub fn upload(&mut self, grains: &Grains) {
        let mut g = grains.clone();
        g.set_dt(self.params.dt);
        self.ctx.queue.write_buffer(&self.buf_grains, 0, bytemuck::cast_slice(&grains_to_gpu(&g)));
        self.like = g;
        self.request_rebuild();
    }

    /// Upload a contact table (as the one the next contacts pass reads).
    pub fn upload_table(&mut self, t: &ContactTable) {
        if !self.params.static_friction {
            return;
        }
        let v: Vec<GpuSlot> = t
            .slots
            .iter()
            .map(|s| GpuSlot { spring: [s.spring.x as f32, s.spring.y as f32, s.spring.z as f32], partner: s.partner })
            .collect();
        self.ctx.queue.write_buffer(&self.buf_tables[self.parity], 0, bytemuck::cast_slice(&v));
    }

    /// Read the contact table last written by the contacts pass.
    pub fn read_table(&self) -> Result<ContactTable> {
        let mc = if self.params.static_friction { self.params.max_contacts } else { 0 };
        if mc == 0 {
            return Ok(ContactTable::new(self.n, 0));
        }
        let v: Vec<GpuSlot> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_tables[self.parity])?;
        Ok(ContactTable { slots: v.iter().map(slot_from_gpu).collect(), max_contacts: mc })
    }

    /// Read the cell bins.
    pub fn read_bins(&self) -> Result<CellBins> {
        Ok(CellBins {
            cell_count: read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_cell_count)?,
            cell_start: read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_cell_start)?,
            sorted: read_buffer::<[u32; 2]>(&self.ctx.device, &self.ctx.queue, &self.buf_sorted)?,
            block_sums: Vec::new(),
        })
    }

    /// Read the forces of the last contacts pass.
    pub fn read_forces(&self) -> Result<GrainForces> {
        let f: Vec<GpuForce> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_forces)?;
        let ob: Vec<[f32; 4]> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_obstacle_force)?;
        let d3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        Ok(GrainForces {
            force: f.iter().map(|x| d3(x.force)).collect(),
            torque: f.iter().map(|x| d3(x.torque)).collect(),
            damping: f.iter().map(|x| [x.damping[0] as f64, x.damping[1] as f64]).collect(),
            contacts: f.iter().map(|x| x.force[3] as u32).collect(),
            overflow: f.iter().map(|x| x.torque[3] as u32).collect(),
            obstacle_force: ob.iter().map(|&a| d3(a)).collect(),
        })
    }

    /// Read the grains.
    pub fn read_grains(&self) -> Result<Grains> {
        let v: Vec<GpuGrain> = read_buffer(&self.ctx.device, &self.ctx.queue, &self.buf_grains)?;
        Ok(grains_from_gpu(&v, &self.like))
    }
}

impl DemBackend for GpuDem {
    fn backend(&self) -> &'static str {
        "gpu"
    }
    fn adapter(&self) -> String {
        self.ctx.describe()
    }
    fn advance(&mut self, steps: u64) -> Result<()> {
        let t = Instant::now();
        let mut left = steps;
        while left > 0 {
            let k = left.min(self.steps_per_submit);
            let passes = submission_passes(&self.params, k);
            self.submit(&passes, 1, true);
            left -= k;
            // keep the queue short so that progress and readback stay responsive
            self.wait()?;
        }
        self.seconds += t.elapsed().as_secs_f64();
        Ok(())
    }
    fn snapshot(&mut self) -> Result<Snapshot> {
        Ok(Snapshot { grains: self.read_grains()?, forces: self.read_forces()? })
    }
    fn set_geometry(&mut self, geom: &Geometry) -> Result<()> {
        if geom.spheres.len() != self.geom.spheres.len() {
            return Err(Error::Gpu("obstacle spheres cannot change during a run".into()));
        }
        self.geom = geom.clone();
        self.ctx.queue.write_buffer(&self.buf_params, 0, &ParamsU::new(&self.params, &self.geom, &self.grid, self.n, self.skin).bytes());
        Ok(())
    }
    fn list_rebuilds(&mut self) -> Result<u64> {
        self.rebuilds()
    }
    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        vec![("gpu step (all passes)", self.seconds)]
    }
    fn save(&mut self, s: &mut crate::run::checkpoint::Sections) -> Result<()> {
        crate::dem::checkpoint::save_grains(s, &self.read_grains()?);
        crate::dem::checkpoint::save_table(s, &self.read_table()?);
        s.put("dem.lists.rebuilds", &[self.rebuilds()?]);
        Ok(())
    }
    fn restore(&mut self, s: &crate::run::checkpoint::Sections) -> Result<()> {
        let mut g = self.read_grains()?;
        crate::dem::checkpoint::restore_grains(s, &mut g)?;
        let len = if self.params.static_friction { self.n * self.params.max_contacts } else { 0 };
        let table = crate::dem::checkpoint::restore_table(s, len)?;
        self.upload(&g);
        self.upload_table(&table);
        // the count goes on (the lists themselves are rebuilt at the first step: upload)
        let rebuilds = s.get_len::<u64>("dem.lists.rebuilds", 1)?[0];
        self.ctx.queue.write_buffer(&self.buf_rebuild, 48, bytemuck::cast_slice(&[rebuilds.min(u32::MAX as u64) as u32]));
        Ok(())
    }
}
