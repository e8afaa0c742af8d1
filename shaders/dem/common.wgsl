// Shared by every DEM pass (prepended to each shader): data layouts and the contact laws
// of physics.md 1.2-1.5 in f32. CPU twins: src/dem/contact_law.rs, src/dem/gpu/layout.rs.

// Positions are 64-bit fixed point, units of 2^-45 m (2.8e-14 m), as a low u32 word and
// a high i32 word per axis (physics.md 1.9): integer adds are exact on every GPU and no
// shader compiler can reassociate them away.

// a plane wall through the point p (fixed point) with inward normal n
struct Wall {
    nx: f32, ny: f32, nz: f32, friction: f32,
    enabled: u32, p_lo_x: u32, p_lo_y: u32, p_lo_z: u32,
    p_hi_x: i32, p_hi_y: i32, p_hi_z: i32, pad0: u32,
}

// an axis-aligned box from min (fixed point) spanning size [m]
struct BoxObstacle {
    min_lo_x: u32, min_lo_y: u32, min_lo_z: u32, obstacle: u32,
    min_hi_x: i32, min_hi_y: i32, min_hi_z: i32, friction: f32,
    size_x: f32, size_y: f32, size_z: f32, pad0: f32,
}

struct Params {
    n_grains: u32, n_walls: u32, n_boxes: u32, n_spheres: u32,
    grid_nx: u32, grid_ny: u32, grid_nz: u32, n_cells: u32,
    origin_x: f32, origin_y: f32, origin_z: f32, cell_size: f32,
    dt: f32, gx: f32, gy: f32, gz: f32,
    model: u32, static_friction: u32, max_contacts: u32, rolling_on: u32,
    k_n: f32, young: f32, poisson: f32, alpha_n: f32,
    alpha_t: f32, kt_ratio: f32, dynamic_ratio: f32, mu_p: f32,
    rolling_c: f32, drag: f32, gear_c0: f32, implicit_damping: u32,
    skin: f32, max_neighbours: u32, pad_a: u32, pad_b: u32,   // neighbour lists: skin [m], entries per grain
    walls: array<Wall, 8>,
    boxes: array<BoxObstacle, 4>,
}

// Grain state: fixed-point position, shape (radius [m], mass [kg], moment of inertia
// [kg m^2]), the scaled derivatives x1..x5 (x1 = dt u) and the angular values w0..w5.
struct Grain {
    pos_lo: vec4<u32>,
    pos_hi: vec4<i32>,
    shape: vec4<f32>,
    x: array<vec4<f32>, 5>,
    w: array<vec4<f32>, 6>,
}

// force.w = contact count, torque.w = contacts that did not fit the table,
// damping.xy = damping rates [1/s] of translation and rotation (implicit corrector)
struct GrainForce {
    force: vec4<f32>,
    torque: vec4<f32>,
    damping: vec4<f32>,
}

// a fixed-point position (the neighbour lists' build positions)
struct FixedPos {
    lo: vec4<u32>,
    hi: vec4<i32>,
}

struct ContactSlot {
    spring: vec3<f32>,
    partner: u32,
}

struct ObstacleSphere {
    c_lo: vec4<u32>,     // fixed-point centre; w unused
    c_hi: vec4<i32>,
    radius: f32,
    friction: f32,
    obstacle: u32,
    pad0: u32,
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

// linear index of a cell (unique per cell)
fn cell_linear(c: vec3<i32>) -> u32 {
    let u = vec3<u32>(c);
    return u.x + params.grid_nx * (u.y + params.grid_ny * u.z);
}

// bin of a cell (n_cells bins, a power of two): the linear index when every cell has a bin
// of its own, else a spatial hash; twin of Grid::index in src/dem/grid.rs
fn cell_index(c: vec3<i32>) -> u32 {
    let u = vec3<u32>(c);
    if (params.grid_nx * params.grid_ny * params.grid_nz <= params.n_cells) {
        return cell_linear(c);
    }
    let h = (u.x * 73856093u) ^ (u.y * 19349663u) ^ (u.z * 83492791u);
    return h & (params.n_cells - 1u);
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

// coefficient of the normal dashpot 2 alpha_n sqrt(k_n m~), zero where the clamp holds F_n at 0
fn normal_damping(xi: f32, m_eff: f32, r_eff: f32, f_n: f32) -> f32 {
    if (f_n <= 0.0) {
        return 0.0;
    }
    return 2.0 * params.alpha_n * sqrt(normal_stiffness(xi, r_eff) * m_eff);
}

// force on grain 1, new spring, dashpot coefficient (secant while sliding) [kg/s]
struct Friction {
    force: vec3<f32>,
    spring: vec3<f32>,
    c_t: f32,
}

// F_t = min(2 alpha_t sqrt(k_t m~) |u_t|, mu F_n) u_t / |u_t|
fn viscous_friction(u_t: vec3<f32>, f_n: f32, mu: f32, k_t: f32, m_eff: f32) -> Friction {
    let c_t = 2.0 * params.alpha_t * sqrt(k_t * m_eff);
    let s = length(u_t);
    if (s <= 0.0) {
        return Friction(vec3<f32>(0.0), vec3<f32>(0.0), c_t);
    }
    let mag = min(c_t * s, mu * f_n);
    return Friction(u_t * (mag / s), vec3<f32>(0.0), mag / s);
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
    let c_t = 2.0 * params.alpha_t * sqrt(k_t * m_eff);
    let damp = u_t * c_t;
    let trial = eps * k_t + damp;
    let tmag = length(trial);
    let limit = mu_s * f_n;
    if (tmag <= limit) {
        return Friction(trial, eps, c_t);
    }
    let scale = params.dynamic_ratio * limit / tmag;
    let f = trial * scale;
    return Friction(f, (f - damp) / k_t, c_t * scale);
}

// M_r = -c F_n A_r w_rel/|w_rel|, capped at ROLLING_CAP |w_rel| / (dt (1/J1 + 1/J2))
// (ROLLING_CAP: see src/dem/contact_law.rs)
// Returns the moment and its secant damping coefficient |M_r| / |w_rel| [N m s].
const ROLLING_CAP: f32 = 0.02;
struct Rolling {
    moment: vec3<f32>,
    c_r: f32,
}
fn rolling_moment(w_rel: vec3<f32>, f_n: f32, a_r: f32, inv_j1: f32, inv_j2: f32) -> Rolling {
    let s = length(w_rel);
    if (s <= 0.0 || f_n <= 0.0) {
        return Rolling(vec3<f32>(0.0), 0.0);
    }
    let cap = ROLLING_CAP * s / (params.dt * (inv_j1 + inv_j2));
    let mag = min(params.rolling_c * f_n * a_r, cap);
    return Rolling(-w_rel * (mag / s), mag / s);
}

// closest-point contact of a sphere with a box; xi <= 0 when apart. n from grain to box.
// `rel` is the grain centre relative to the box's min corner.
struct BoxHit {
    xi: f32,
    n: vec3<f32>,
}

fn box_contact(b: BoxObstacle, rel: vec3<f32>, r: f32) -> BoxHit {
    let size = vec3<f32>(b.size_x, b.size_y, b.size_z);
    let q = clamp(rel, vec3<f32>(0.0), size);
    let d = q - rel;
    let dist = length(d);
    if (dist > 0.0) {
        return BoxHit(r - dist, d / max(dist, 1e-30));
    }
    var best = 3.0e38;
    var n = vec3<f32>(0.0);
    let lo = rel;
    let hi = size - rel;
    if (lo.x < best) { best = lo.x; n = vec3<f32>(1.0, 0.0, 0.0); }
    if (hi.x < best) { best = hi.x; n = vec3<f32>(-1.0, 0.0, 0.0); }
    if (lo.y < best) { best = lo.y; n = vec3<f32>(0.0, 1.0, 0.0); }
    if (hi.y < best) { best = hi.y; n = vec3<f32>(0.0, -1.0, 0.0); }
    if (lo.z < best) { best = lo.z; n = vec3<f32>(0.0, 0.0, 1.0); }
    if (hi.z < best) { best = hi.z; n = vec3<f32>(0.0, 0.0, -1.0); }
    return BoxHit(r + best, n);
}

const FIX_UNIT: f32 = 2.842170943040401e-14;   // 2^-45 m
const FIX_SCALE: f32 = 35184372088832.0;       // 2^45
const TWO32: f32 = 4294967296.0;

// (a - b) [m] of two fixed-point positions: exact integer difference, then one rounding
fn fix_diff(a_lo: vec3<u32>, a_hi: vec3<i32>, b_lo: vec3<u32>, b_hi: vec3<i32>) -> vec3<f32> {
    let lo = a_lo - b_lo;
    let borrow = select(vec3<i32>(0), vec3<i32>(1), a_lo < b_lo);
    let hi = a_hi - b_hi - borrow;
    // small differences: hi is 0 or -1, and the low word read as signed is exact
    let small = (hi == vec3<i32>(0) & bitcast<vec3<i32>>(lo) >= vec3<i32>(0))
              | (hi == vec3<i32>(-1) & bitcast<vec3<i32>>(lo) < vec3<i32>(0));
    let wide = vec3<f32>(hi) * TWO32 + vec3<f32>(lo);
    return select(wide, vec3<f32>(bitcast<vec3<i32>>(lo)), small) * FIX_UNIT;
}

// position [m] of a fixed-point value (rounded to f32: for cells and output only)
fn fix_to_f32(lo: vec3<u32>, hi: vec3<i32>) -> vec3<f32> {
    return (vec3<f32>(hi) * TWO32 + vec3<f32>(lo)) * FIX_UNIT;
}

// What the force passes read of a grain, loaded field by field (copying the whole Grain
// with its arrays into private memory is slow on software adapters: every pass reads and
// writes the fields it needs, one by one).
struct Body {
    lo: vec3<u32>,
    hi: vec3<i32>,
    shape: vec4<f32>,   // radius, mass, inertia
    v: vec3<f32>,       // velocity [m/s] = x1 / dt
    w: vec3<f32>,       // angular velocity [rad/s]
}

// every pass binds its grains as `grains`
fn load_body(j: u32) -> Body {
    return Body(grains[j].pos_lo.xyz, grains[j].pos_hi.xyz, grains[j].shape, grains[j].x[0].xyz / params.dt, grains[j].w[0].xyz);
}

fn grain_pos(g: Body) -> vec3<f32> {
    return fix_to_f32(g.lo, g.hi);
}

// position difference (b - a) [m] of two grains
fn pos_diff(a: Body, b: Body) -> vec3<f32> {
    return fix_diff(b.lo, b.hi, a.lo, a.hi);
}

// grain centre relative to a wall's point [m]
fn rel_to_wall(g: Body, w: Wall) -> vec3<f32> {
    return fix_diff(g.lo, g.hi, vec3<u32>(w.p_lo_x, w.p_lo_y, w.p_lo_z), vec3<i32>(w.p_hi_x, w.p_hi_y, w.p_hi_z));
}

// grain centre relative to a box's min corner [m]
fn rel_to_box(g: Body, b: BoxObstacle) -> vec3<f32> {
    return fix_diff(g.lo, g.hi, vec3<u32>(b.min_lo_x, b.min_lo_y, b.min_lo_z), vec3<i32>(b.min_hi_x, b.min_hi_y, b.min_hi_z));
}

// position + d [m]: d is split exactly into high and low words of fixed point (d carries
// 24 significant bits; below 2^-13 m the low word is rounded to the nearest 2^-45 m)
fn fix_moved(lo: vec3<u32>, hi: vec3<i32>, d: vec3<f32>) -> FixedPos {
    let s = abs(d) * FIX_SCALE;
    let h = floor(s * (1.0 / TWO32));
    let l = round(s - h * TWO32);
    let hu = vec3<i32>(h);
    let lu = vec3<u32>(l);
    let neg = d < vec3<f32>(0.0);
    let up_lo = lo + lu;
    let up_hi = hi + hu + select(vec3<i32>(0), vec3<i32>(1), up_lo < lo);
    let dn_lo = lo - lu;
    let dn_hi = hi - hu - select(vec3<i32>(0), vec3<i32>(1), lo < lu);
    return FixedPos(vec4<u32>(select(up_lo, dn_lo, neg), 0u), vec4<i32>(select(up_hi, dn_hi, neg), 0));
}

// a = (F - 3 pi eta d u) / m + g, with x1 = dt u (the grain's x[0]); CPU twin:
// src/dem/cpu/mod.rs, acceleration. Shared by gear_correct and verlet_kick.
// (shape: radius, mass, inertia)
fn grain_acceleration(x1: vec3<f32>, shape: vec4<f32>, force: vec3<f32>) -> vec3<f32> {
    let vel = x1 / params.dt;
    return (force - vel * (params.drag * 2.0 * shape.x)) / shape.y + vec3<f32>(params.gx, params.gy, params.gz);
}

// 1 / (1 + c dt Lambda) of translation and rotation with the integrator's weights c, or 1
// with implicit damping off (src/dem/cpu/mod.rs, damping_factors)
fn damping_factors(weights: vec2<f32>, rates: vec2<f32>) -> vec2<f32> {
    if (params.implicit_damping == 0u) {
        return vec2<f32>(1.0);
    }
    return vec2<f32>(1.0) / (vec2<f32>(1.0) + weights * params.dt * rates);
}
