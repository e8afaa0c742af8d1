// Shared by every DEM pass (prepended to each shader): data layouts and the contact laws
// of physics.md 1.2-1.5 in f32. CPU twins: src/dem/contact_law.rs, src/dem/gpu/layout.rs.

struct Wall {
    nx: f32, ny: f32, nz: f32, offset: f32,
    friction: f32, active: u32, pad0: u32, pad1: u32,
}

struct BoxObstacle {
    min_x: f32, min_y: f32, min_z: f32, friction: f32,
    max_x: f32, max_y: f32, max_z: f32, obstacle: u32,
}

struct Params {
    n_grains: u32, n_walls: u32, n_boxes: u32, n_spheres: u32,
    grid_nx: u32, grid_ny: u32, grid_nz: u32, n_cells: u32,
    origin_x: f32, origin_y: f32, origin_z: f32, cell_size: f32,
    dt: f32, gx: f32, gy: f32, gz: f32,
    model: u32, static_friction: u32, max_contacts: u32, rolling_on: u32,
    k_n: f32, young: f32, poisson: f32, alpha_n: f32,
    alpha_t: f32, kt_ratio: f32, dynamic_ratio: f32, mu_p: f32,
    rolling_c: f32, drag: f32, gear_c0: f32, pad0: f32,
    walls: array<Wall, 8>,
    boxes: array<BoxObstacle, 4>,
}

// Grain state: position as an unevaluated sum hi + lo of two f32 (physics.md 1.9), so that
// increments far below the f32 resolution of the coordinate survive.
// pos_hi.w = radius, pos_lo.w = mass, x[0].w = moment of inertia.
struct Grain {
    pos_hi: vec4<f32>,
    pos_lo: vec4<f32>,
    x: array<vec4<f32>, 5>,   // scaled derivatives x1..x5 (x1 = dt u)
    w: array<vec4<f32>, 6>,   // angular velocity and its scaled derivatives
}

// force.w = contact count, torque.w = contacts that did not fit the table
struct GrainForce {
    force: vec4<f32>,
    torque: vec4<f32>,
}

struct ContactSlot {
    spring: vec3<f32>,
    partner: u32,
}

struct ObstacleSphere {
    centre: vec4<f32>,   // w = radius
    friction: f32,
    obstacle: u32,
    pad0: u32,
    pad1: u32,
}

const EMPTY: u32 = 0xFFFFFFFFu;
const WALL_ID: u32 = 0xFFFF0000u;
const BOX_ID: u32 = 0xFFFF0100u;
const SPHERE_ID: u32 = 0x80000000u;
const MAX_OBSTACLES: u32 = 4u;
const LAW_LINEAR: u32 = 0u;

// cell coordinates of a position, clamped to the grid
fn cell_coords(p: vec3<f32>) -> vec3<i32> {
    let q = (p - vec3<f32>(params.origin_x, params.origin_y, params.origin_z)) / params.cell_size;
    let hi = vec3<i32>(i32(params.grid_nx) - 1, i32(params.grid_ny) - 1, i32(params.grid_nz) - 1);
    return clamp(vec3<i32>(floor(q)), vec3<i32>(0), hi);
}

fn cell_index(c: vec3<i32>) -> u32 {
    return u32(c.x) + params.grid_nx * (u32(c.y) + params.grid_ny * u32(c.z));
}

// normal stiffness: constant k_n, or (2/3) E/(1-nu^2) sqrt(r~ xi)
fn normal_stiffness(xi: f32, r_eff: f32) -> f32 {
    if (params.model == LAW_LINEAR) {
        return params.k_n;
    }
    return (2.0 / 3.0) * params.young / (1.0 - params.poisson * params.poisson) * sqrt(r_eff * xi);
}

// F_n = max(0, k_n xi + 2 alpha_n sqrt(k_n m~) xi_dot)
fn normal_force(xi: f32, xi_dot: f32, m_eff: f32, r_eff: f32) -> f32 {
    let k = normal_stiffness(xi, r_eff);
    return max(0.0, k * xi + 2.0 * params.alpha_n * sqrt(k * m_eff) * xi_dot);
}

// k_t = ratio k_n (linear) or 2 sqrt(2) E / ((2 - nu)(1 + nu)) sqrt(r~ xi) (Hertz)
fn tangential_stiffness(xi: f32, r_eff: f32) -> f32 {
    if (params.model == LAW_LINEAR) {
        return params.kt_ratio * params.k_n;
    }
    return 2.0 * 1.41421356 * params.young / ((2.0 - params.poisson) * (1.0 + params.poisson)) * sqrt(r_eff * xi);
}

// F_t = min(2 alpha_t sqrt(k_t m~) |u_t|, mu F_n) u_t / |u_t|
fn viscous_friction(u_t: vec3<f32>, f_n: f32, mu: f32, k_t: f32, m_eff: f32) -> vec3<f32> {
    let s = length(u_t);
    if (s <= 0.0) {
        return vec3<f32>(0.0);
    }
    let mag = min(2.0 * params.alpha_t * sqrt(k_t * m_eff) * s, mu * f_n);
    return u_t * (mag / s);
}

struct Friction {
    force: vec3<f32>,
    spring: vec3<f32>,
}

// Cundall-Strack: rotate the spring into the tangent plane (length kept), extend by u_t dt,
// stick if |F*| <= mu_s F_n, else slide with mu_d F_n and reset the spring.
fn cundall_strack(eps_old: vec3<f32>, n: vec3<f32>, u_t: vec3<f32>, f_n: f32, mu_s: f32, k_t: f32, m_eff: f32) -> Friction {
    let len = length(eps_old);
    var eps = eps_old - n * dot(eps_old, n);
    let l2 = length(eps);
    if (l2 > 0.0) {
        eps = eps * (len / l2);
    }
    eps = eps + u_t * params.dt;
    let damp = u_t * (2.0 * params.alpha_t * sqrt(k_t * m_eff));
    let trial = eps * k_t + damp;
    let tmag = length(trial);
    let limit = mu_s * f_n;
    if (tmag <= limit) {
        return Friction(trial, eps);
    }
    let f = trial * (params.dynamic_ratio * limit / tmag);
    return Friction(f, (f - damp) / k_t);
}

// M_r = -c F_n A_r w_rel/|w_rel|, capped at |w_rel| / (dt (1/J1 + 1/J2))
fn rolling_moment(w_rel: vec3<f32>, f_n: f32, a_r: f32, inv_j1: f32, inv_j2: f32) -> vec3<f32> {
    let s = length(w_rel);
    if (s <= 0.0 || f_n <= 0.0) {
        return vec3<f32>(0.0);
    }
    let cap = s / (params.dt * (inv_j1 + inv_j2));
    let mag = min(params.rolling_c * f_n * a_r, cap);
    return -w_rel * (mag / s);
}

// closest-point contact of a sphere with a box; xi <= 0 when apart. n from grain to box.
struct BoxHit {
    xi: f32,
    n: vec3<f32>,
}

fn box_contact(b: BoxObstacle, x: vec3<f32>, r: f32) -> BoxHit {
    let bmin = vec3<f32>(b.min_x, b.min_y, b.min_z);
    let bmax = vec3<f32>(b.max_x, b.max_y, b.max_z);
    let q = clamp(x, bmin, bmax);
    let d = q - x;
    let dist = length(d);
    if (dist > 0.0) {
        return BoxHit(r - dist, d / max(dist, 1e-30));
    }
    var best = 3.0e38;
    var n = vec3<f32>(0.0);
    let lo = x - bmin;
    let hi = bmax - x;
    if (lo.x < best) { best = lo.x; n = vec3<f32>(1.0, 0.0, 0.0); }
    if (hi.x < best) { best = hi.x; n = vec3<f32>(-1.0, 0.0, 0.0); }
    if (lo.y < best) { best = lo.y; n = vec3<f32>(0.0, 1.0, 0.0); }
    if (hi.y < best) { best = hi.y; n = vec3<f32>(0.0, -1.0, 0.0); }
    if (lo.z < best) { best = lo.z; n = vec3<f32>(0.0, 0.0, 1.0); }
    if (hi.z < best) { best = hi.z; n = vec3<f32>(0.0, 0.0, -1.0); }
    return BoxHit(r + best, n);
}

// position difference (b - a) of two hi + lo positions
fn pos_diff(a: Grain, b: Grain) -> vec3<f32> {
    return (b.pos_hi.xyz - a.pos_hi.xyz) + (b.pos_lo.xyz - a.pos_lo.xyz);
}

// hi + lo += d with an error-free two-sum, then renormalised (physics.md 1.9)
fn add_compensated(g: ptr<function, Grain>, d: vec3<f32>) {
    let hi = (*g).pos_hi.xyz;
    let s = hi + d;
    let bb = s - hi;
    let err = (hi - (s - bb)) + (d - bb);
    let t = (*g).pos_lo.xyz + err;
    let h2 = s + t;
    (*g).pos_hi = vec4<f32>(h2, (*g).pos_hi.w);
    (*g).pos_lo = vec4<f32>(t - (h2 - s), (*g).pos_lo.w);
}
