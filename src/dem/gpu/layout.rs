//! Data shared with the WGSL of `shaders/dem/common.wgsl`: storage structs as
//! `#[repr(C)]` + `bytemuck::Pod`, the uniform as an `encase::ShaderType`. A test checks each
//! size against the size naga reports for the WGSL struct.

use bytemuck::{Pod, Zeroable};
use encase::ShaderType;

use crate::dem::geometry::{Geometry, MAX_OBSTACLES, MAX_WALLS};
use crate::dem::grid::Grid;
use crate::dem::params::{DemParams, NormalLaw};
use crate::dem::state::{ContactSlot, Grains};

/// Most boxes in the uniform (`array<BoxObstacle, 4>`).
pub const MAX_BOXES: usize = 4;

/// Fixed-point unit of GPU positions: 2^-45 m (physics.md 1.9).
pub const FIX_UNIT: f64 = 1.0 / 35184372088832.0;

/// Fixed-point words (low u32, high i32) of a coordinate [m].
pub fn to_fixed(x: f64) -> (u32, i32) {
    let v = (x / FIX_UNIT).round() as i64;
    (v as u32, (v >> 32) as i32)
}

/// Coordinate [m] of fixed-point words.
pub fn from_fixed(lo: u32, hi: i32) -> f64 {
    (((hi as i64) << 32) | lo as i64) as f64 * FIX_UNIT
}

fn fixed3(p: glam::DVec3) -> ([u32; 4], [i32; 4]) {
    let (a, b, c) = (to_fixed(p.x), to_fixed(p.y), to_fixed(p.z));
    ([a.0, b.0, c.0, 0], [a.1, b.1, c.1, 0])
}

/// WGSL `Grain`: fixed-point position, shape (radius, mass, inertia), x1..x5, w0..w5.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuGrain {
    /// Low words of the fixed-point position.
    pub pos_lo: [u32; 4],
    /// High words of the fixed-point position.
    pub pos_hi: [i32; 4],
    /// Radius [m], mass [kg], moment of inertia [kg m^2], 0.
    pub shape: [f32; 4],
    /// Scaled derivatives x1..x5.
    pub x: [[f32; 4]; 5],
    /// Angular velocity and its scaled derivatives.
    pub w: [[f32; 4]; 6],
}

/// WGSL `GrainForce`: force (w = contact count), moment (w = table overflow) and the
/// damping rates of the implicit corrector.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuForce {
    /// Force [N]; w = contacts.
    pub force: [f32; 4],
    /// Moment [N m]; w = contacts that did not fit the table.
    pub torque: [f32; 4],
    /// Damping rates [1/s] of translation (x) and rotation (y); z, w unused.
    pub damping: [f32; 4],
}

/// WGSL `ContactSlot`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuSlot {
    /// Spring eps [m].
    pub spring: [f32; 3],
    /// Partner id.
    pub partner: u32,
}

/// WGSL `ObstacleSphere`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuSphere {
    /// Low words of the fixed-point centre.
    pub c_lo: [u32; 4],
    /// High words of the fixed-point centre.
    pub c_hi: [i32; 4],
    /// Radius [m].
    pub radius: f32,
    /// Friction.
    pub friction: f32,
    /// Obstacle body.
    pub obstacle: u32,
    /// Padding.
    pub pad: u32,
}

/// WGSL `Wall`: inward normal, friction, and a point of the plane in fixed point.
#[derive(Debug, Clone, Copy, Default, ShaderType)]
pub struct WallU {
    nx: f32,
    ny: f32,
    nz: f32,
    friction: f32,
    enabled: u32,
    p_lo_x: u32,
    p_lo_y: u32,
    p_lo_z: u32,
    p_hi_x: i32,
    p_hi_y: i32,
    p_hi_z: i32,
    pad0: u32,
}

/// WGSL `BoxObstacle`: min corner in fixed point, size [m].
#[derive(Debug, Clone, Copy, Default, ShaderType)]
pub struct BoxU {
    min_lo_x: u32,
    min_lo_y: u32,
    min_lo_z: u32,
    obstacle: u32,
    min_hi_x: i32,
    min_hi_y: i32,
    min_hi_z: i32,
    friction: f32,
    size_x: f32,
    size_y: f32,
    size_z: f32,
    pad0: f32,
}

/// WGSL `Params`: the uniform of every DEM pass.
#[derive(Debug, Clone, Copy, Default, ShaderType)]
pub struct ParamsU {
    n_grains: u32,
    n_walls: u32,
    n_boxes: u32,
    n_spheres: u32,
    grid_nx: u32,
    grid_ny: u32,
    grid_nz: u32,
    n_cells: u32,
    origin_x: f32,
    origin_y: f32,
    origin_z: f32,
    cell_size: f32,
    dt: f32,
    gx: f32,
    gy: f32,
    gz: f32,
    model: u32,
    static_friction: u32,
    max_contacts: u32,
    rolling_on: u32,
    k_n: f32,
    young: f32,
    poisson: f32,
    alpha_n: f32,
    alpha_t: f32,
    kt_ratio: f32,
    dynamic_ratio: f32,
    mu_p: f32,
    rolling_c: f32,
    drag: f32,
    gear_c0: f32,
    implicit_damping: u32,
    skin: f32,
    max_neighbours: u32,
    pad_a: u32,
    pad_b: u32,
    walls: [WallU; MAX_WALLS],
    boxes: [BoxU; MAX_BOXES],
}

impl ParamsU {
    /// Build the uniform from the resolved parameters, geometry and grid (the neighbour
    /// lists' grid, with their skin [m]).
    pub fn new(p: &DemParams, geom: &Geometry, grid: &Grid, n_grains: usize, skin: f64) -> Self {
        let (model, k_n, young, poisson) = match p.normal_law {
            NormalLaw::Linear { k_n } => (0, k_n, 0.0, 0.0),
            NormalLaw::Hertz { young, poisson } => (1, 0.0, young, poisson),
        };
        let mut walls = [WallU::default(); MAX_WALLS];
        for (w, g) in walls.iter_mut().zip(&geom.walls) {
            let (lo, hi) = fixed3(g.normal * g.offset);
            *w = WallU {
                nx: g.normal.x as f32,
                ny: g.normal.y as f32,
                nz: g.normal.z as f32,
                friction: g.friction as f32,
                enabled: g.active as u32,
                p_lo_x: lo[0],
                p_lo_y: lo[1],
                p_lo_z: lo[2],
                p_hi_x: hi[0],
                p_hi_y: hi[1],
                p_hi_z: hi[2],
                pad0: 0,
            };
        }
        let mut boxes = [BoxU::default(); MAX_BOXES];
        for (b, g) in boxes.iter_mut().zip(&geom.boxes) {
            let (lo, hi) = fixed3(g.min);
            let size = g.max - g.min;
            *b = BoxU {
                min_lo_x: lo[0],
                min_lo_y: lo[1],
                min_lo_z: lo[2],
                obstacle: g.obstacle as u32,
                min_hi_x: hi[0],
                min_hi_y: hi[1],
                min_hi_z: hi[2],
                friction: g.friction as f32,
                size_x: size.x as f32,
                size_y: size.y as f32,
                size_z: size.z as f32,
                pad0: 0.0,
            };
        }
        Self {
            n_grains: n_grains as u32,
            n_walls: geom.walls.len() as u32,
            n_boxes: geom.boxes.len() as u32,
            n_spheres: geom.spheres.len() as u32,
            grid_nx: grid.dims[0],
            grid_ny: grid.dims[1],
            grid_nz: grid.dims[2],
            n_cells: grid.n_cells() as u32,
            origin_x: grid.origin.x as f32,
            origin_y: grid.origin.y as f32,
            origin_z: grid.origin.z as f32,
            cell_size: grid.cell_size as f32,
            dt: p.dt as f32,
            gx: p.gravity.x as f32,
            gy: p.gravity.y as f32,
            gz: p.gravity.z as f32,
            model,
            static_friction: p.static_friction as u32,
            max_contacts: p.max_contacts as u32,
            rolling_on: p.rolling_on() as u32,
            k_n: k_n as f32,
            young: young as f32,
            poisson: poisson as f32,
            alpha_n: p.alpha_n as f32,
            alpha_t: p.alpha_t as f32,
            kt_ratio: p.kt_ratio as f32,
            dynamic_ratio: p.dynamic_ratio as f32,
            mu_p: p.mu_p as f32,
            rolling_c: p.rolling_coefficient as f32,
            drag: p.drag as f32,
            gear_c0: p.gear_c0 as f32,
            implicit_damping: p.implicit_damping as u32,
            skin: skin as f32,
            max_neighbours: crate::dem::cpu::list_neighbours::max_neighbours(p.max_contacts) as u32,
            pad_a: 0,
            pad_b: 0,
            walls,
            boxes,
        }
    }

    /// Bytes of the uniform as WGSL lays them out.
    pub fn bytes(&self) -> Vec<u8> {
        let mut b = encase::UniformBuffer::new(Vec::<u8>::new());
        b.write(self).expect("uniform layout");
        b.into_inner()
    }
}

fn v4(v: glam::DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

/// Grains (f64) to GPU layout: position in fixed point, the rest in f32.
pub fn grains_to_gpu(g: &Grains) -> Vec<GpuGrain> {
    (0..g.len())
        .map(|i| {
            let (pos_lo, pos_hi) = fixed3(g.x[i][0]);
            let mut x = [[0.0f32; 4]; 5];
            for k in 0..5 {
                x[k] = v4(g.x[i][k + 1], 0.0);
            }
            let mut w = [[0.0f32; 4]; 6];
            for k in 0..6 {
                w[k] = v4(g.w[i][k], 0.0);
            }
            GpuGrain { pos_lo, pos_hi, shape: [g.radius[i] as f32, g.mass[i] as f32, g.inertia[i] as f32, 0.0], x, w }
        })
        .collect()
}

/// GPU layout back to grains (fixed point to f64 exactly); masses and radii as `like`.
pub fn grains_from_gpu(v: &[GpuGrain], like: &Grains) -> Grains {
    let mut g = like.clone();
    for (i, s) in v.iter().enumerate() {
        let d = |a: [f32; 4]| glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        g.x[i][0] = glam::DVec3::new(from_fixed(s.pos_lo[0], s.pos_hi[0]), from_fixed(s.pos_lo[1], s.pos_hi[1]), from_fixed(s.pos_lo[2], s.pos_hi[2]));
        for k in 0..5 {
            g.x[i][k + 1] = d(s.x[k]);
        }
        for k in 0..6 {
            g.w[i][k] = d(s.w[k]);
        }
    }
    g
}

/// Contact table slot from the GPU layout.
pub fn slot_from_gpu(s: &GpuSlot) -> ContactSlot {
    ContactSlot {
        partner: s.partner,
        spring: glam::DVec3::new(s.spring[0] as f64, s.spring[1] as f64, s.spring[2] as f64),
    }
}

/// Obstacle spheres in GPU layout (one zeroed element when there are none: bindings need
/// a non-empty buffer).
pub fn spheres_to_gpu(geom: &Geometry) -> Vec<GpuSphere> {
    let mut v: Vec<GpuSphere> = geom
        .spheres
        .iter()
        .map(|s| {
            let (c_lo, c_hi) = fixed3(s.centre);
            GpuSphere { c_lo, c_hi, radius: s.radius as f32, friction: s.friction as f32, obstacle: s.obstacle as u32, pad: 0 }
        })
        .collect();
    if v.is_empty() {
        v.push(GpuSphere::zeroed());
    }
    v
}

/// Bytes per grain of the GPU state (grain, force, table, obstacle forces, sorted index,
/// neighbour list and its build position).
pub fn bytes_per_grain(max_contacts: usize, static_friction: bool) -> u64 {
    let table = if static_friction { 2 * max_contacts * std::mem::size_of::<GpuSlot>() } else { 0 };
    let list = 4 * (crate::dem::cpu::list_neighbours::max_neighbours(max_contacts) + 1) + 32;
    (std::mem::size_of::<GpuGrain>() + std::mem::size_of::<GpuForce>() + table + 16 * MAX_OBSTACLES + 8 + list) as u64
}
