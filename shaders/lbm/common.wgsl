// LBM common: parameters, bindings, D3Q19 constants, topology (physics.md 2.1, 2.5).
// Prepended to every LBM pass, then the population storage (populations_f32.wgsl or
// populations_f16.wgsl, src/lbm/storage.rs). Populations are deviations f_i - w_i;
// node = x + nx (y + ny z). Mirrors src/lbm/{lattice,state}.rs.

struct Params {
    dims: vec4<u32>,      // nx, ny, nz, number of nodes
    bnd_lo: vec4<u32>,    // faces -x, -y, -z: 0 wall, 1 slip, 2 periodic; w: 1 = the laws read the overburden pass's pressure
    bnd_hi: vec4<u32>,    // faces +x, +y, +z
    gravity: vec4<f32>,   // g [lattice], slip_coefficient
    rheo0: vec4<f32>,     // eta, yield_stress, tan_phi, g_over_xi
    rheo1: vec4<f32>,     // mu_s, mu_2, i_0, grain_diameter
    rheo2: vec4<f32>,     // grain_density, smagorinsky, tau_min, tau_max
    misc: vec4<f32>,      // mass_margin, constant tau, velocity_to_si, stress_to_si
    misc2: vec4<f32>,     // viscosity_to_si, mass_to_si, previous-tau scheme (1), bulk tau (0: tau)
    model: vec4<u32>,     // rheology (0 newtonian 1 bingham 2 frictional 3 voellmy 4 mu_i), constant tau, free surface, regularised collision
    // the 19 velocities c_i (xyz) as a uniform table: loops over directions index it
    // without copying a constant array into private memory
    dirs: array<vec4<i32>, 19>,
    // direction index of velocity c at (cx + 1) + 3 (cy + 1) + 9 (cz + 1), packed by 4
    // (99: not a D3Q19 velocity)
    dir_of: array<vec4<u32>, 7>,
    // active tiles (src/lbm/tiles.rs): nodes per tile along x, y, z; 1 when the node passes
    // visit the active tiles only (free surface), 0 when they visit every node
    tiles: vec4<u32>,
    // tiles along x, y, z; nodes per tile
    tile_grid: vec4<u32>,
}

@group(0) @binding(0) var<uniform> P: Params;
// populations (bindings 1, 2, 10, 11): populations_one.wgsl, or populations_f32.wgsl or
// populations_f16.wgsl and then populations_two.wgsl, which follow this file and define
// f_post, f_put_rest, f_put_pair (and with two copies fields_store)
// node_bits: 16 bits per node, two nodes to a word (node n in the high half of word n / 2
// when n is odd; src/lbm/gpu/node_bits.rs): bits 0-1 the node's type in this step, 2-3 its
// type after this step (surface_convert writes it, surface_finalize makes it the type;
// where no pass visits a node the two are the same), 4-8 its marks (surface_mark,
// stream_collide; cleared by surface_finalize). The CPU path keeps the three in arrays of
// their own. Bindings 4 and 7 are not used.
@group(0) @binding(3) var<storage, read_write> node_bits: array<atomic<u32>>;
// cell: (mass, fill, massex, tau)
@group(0) @binding(5) var<storage, read_write> cell: array<vec4<f32>>;
// rho_u: (u, rho - 1)
@group(0) @binding(6) var<storage, read_write> rho_u: array<vec4<f32>>;
// force[n]: last step's link force, force[N + n]: sum since the last reset [lattice]
// (one element when the lattice has no obstacle node: no link writes it)
@group(0) @binding(8) var<storage, read_write> force: array<vec4<f32>>;
// pressure[n]: overburden pressure [lattice] (overburden pass; one element when unused)
@group(0) @binding(9) var<storage, read_write> pressure: array<f32>;
// Active tiles (group 1, src/lbm/tiles.rs; built by surface_finalize with the functions
// of tiles.wgsl). Three lists of T tiles each (T: the lattice's tiles), in no order, in two
// sets: this step's (tile_set.x) and the next step's (tile_set.y), which surface_finalize
// fills while the passes visit this step's. active_tiles[(3 S + L) T ..] for set S and
// L = LIST_ACTIVE (the tiles that hold liquid or interface cells and the tiles beside
// them), LIST_MATERIAL (the tiles that hold liquid or interface cells) and LIST_SURFACE
// (those that hold interface cells). A pass visits the shortest list that holds every node
// it works on: on an adapter that runs every lane of a SIMD group through all of a pass's
// code, as lavapipe does, a node a pass has nothing to do at costs as much as one it works
// on.
@group(1) @binding(0) var<storage, read_write> active_tiles: array<u32>;
// tile_counts[4 S + L]: the length of list L of set S.
@group(1) @binding(1) var<storage, read_write> tile_counts: array<atomic<u32>>;
// x: the set of this step's lists, y: the set of the next step's (0 or 1; the host binds one
// of two buffers, src/lbm/gpu/mod.rs).
@group(1) @binding(4) var<uniform> tile_set: vec4<u32>;
const LIST_ACTIVE: u32 = 0u;
const LIST_MATERIAL: u32 = 1u;
const LIST_SURFACE: u32 = 2u;
// The tiles of the lattice (T).
fn tile_total() -> u32 {
    return TILES_X * TILES_Y * P.tile_grid.z;
}

const GAS: u32 = 0u;
const INTERFACE: u32 = 1u;
const LIQUID: u32 = 2u;
const SOLID: u32 = 3u;
const TYPE_MASK: u32 = 3u;
// The node bits (src/lbm/gpu/node_bits.rs).
const NEW_TYPE_SHIFT: u32 = 2u;
const MARK_SHIFT: u32 = 4u;
const MARK_BITS: u32 = 0x1fu;
// the node holds excess mass (cell.z != 0; set by surface_finalize, src/lbm/gpu/node_bits.rs)
const EXCESS_BIT: u32 = 0x200u;

const MARK_FILL: u32 = 1u;
const MARK_EMPTY: u32 = 2u;
const MARK_MASK: u32 = 3u;
const NEAR_FILL: u32 = 4u;
const NEAR_EMPTY: u32 = 8u;
// set by stream_collide on a liquid cell that is a fragment core (src/lbm/state.rs)
const FRAGMENT_CORE: u32 = 16u;
const FRAGMENT_FILL: f32 = 0.25;

// The shift of node n's half of its word.
fn half_shift(n: u32) -> u32 {
    return (n & 1u) << 4u;
}

// The 16 bits of node n.
fn node_half(n: u32) -> u32 {
    return (atomicLoad(&node_bits[n >> 1u]) >> half_shift(n)) & 0xffffu;
}

// The type of node n in this step.
fn node_type(n: u32) -> u32 {
    return node_half(n) & TYPE_MASK;
}

// The type of node n after this step (surface_convert wrote it).
fn new_type(n: u32) -> u32 {
    return (node_half(n) >> NEW_TYPE_SHIFT) & TYPE_MASK;
}

// The marks of node n (MARK_FILL ... FRAGMENT_CORE).
fn marks_of(n: u32) -> u32 {
    return (node_half(n) >> MARK_SHIFT) & MARK_BITS;
}

// Add marks m to node n (any invocation may add marks to any node).
fn mark_add(n: u32, m: u32) {
    atomicOr(&node_bits[n >> 1u], (m << MARK_SHIFT) << half_shift(n));
}

// Flip the bits `flip` of node n's half (only the invocation that visits n changes its
// types, and it clears its marks when no other invocation adds any).
fn node_flip(n: u32, flip: u32) {
    if (flip != 0u) {
        atomicXor(&node_bits[n >> 1u], flip << half_shift(n));
    }
}

const B_WALL: u32 = 0u;
const B_SLIP: u32 = 1u;
const B_PERIODIC: u32 = 2u;


const W0: f32 = 0.33333334;
const WF: f32 = 0.055555556;
const WE: f32 = 0.027777778;

fn node_index(gid: vec3<u32>) -> u32 {
    return gid.x + gid.y * 65535u * 64u;
}

// The lattice and its tiles as pipeline constants (src/lbm/gpu/mod.rs geometry_constants):
// the divisions that find a node's coordinates and tile compile to multiplications.
override NX: u32;
override NY: u32;
override NZ: u32;
// nodes per tile along x, y, z, and tiles along x, y (src/lbm/tiles.rs)
override TILE_X: u32;
override TILE_Y: u32;
override TILE_Z: u32;
override TILES_X: u32;
override TILES_Y: u32;
// Slip faces with a non-zero slip coefficient (src/lbm/features.rs Features::slip_faces):
// without them the partial-slip links are compiled out (an adapter that runs both arms of a
// branch, as lavapipe does, would otherwise pay for them on every link that leaves the
// lattice and on every other link too).
override SLIP_FACES: bool;

fn lattice_dims() -> vec3<u32> {
    return vec3<u32>(NX, NY, NZ);
}

// No node: an invocation past the active tiles or past the lattice's edge.
const NO_NODE: u32 = 0xffffffffu;

// The node a node pass visits in invocation gid: with active tiles, invocation k takes the
// node k % nodes-per-tile of the tile k / nodes-per-tile of the active tiles (x fastest
// within the tile, as src/lbm/tiles.rs lists them); else node k itself. NO_NODE when there
// is none.
fn visited_node(gid: vec3<u32>) -> u32 {
    return visited_node_in(gid, LIST_ACTIVE);
}

// The same over the tiles of list L (LIST_ACTIVE, LIST_MATERIAL, LIST_SURFACE).
fn visited_node_in(gid: vec3<u32>, list: u32) -> u32 {
    let k = node_index(gid);
    if (P.tiles.w == 0u) {
        return select(NO_NODE, k, k < P.dims.w);
    }
    let per_tile = TILE_X * TILE_Y * TILE_Z;
    let slot = k / per_tile;
    if (slot >= atomicLoad(&tile_counts[4u * tile_set.x + list])) {
        return NO_NODE;
    }
    let t = active_tiles[(3u * tile_set.x + list) * tile_total() + slot];
    let l = k % per_tile;
    let tc = vec3<u32>(t % TILES_X, (t / TILES_X) % TILES_Y, t / (TILES_X * TILES_Y));
    let q = tc * vec3<u32>(TILE_X, TILE_Y, TILE_Z) + vec3<u32>(l % TILE_X, (l / TILE_X) % TILE_Y, l / (TILE_X * TILE_Y));
    if (any(q >= lattice_dims())) {
        return NO_NODE;
    }
    return q.x + NX * (q.y + NY * q.z);
}

fn coords(n: u32) -> vec3<i32> {
    return vec3<i32>(i32(n % NX), i32((n / NX) % NY), i32(n / (NX * NY)));
}

// The node at p + d across periodic faces (>= 0), or -1 - code when the step leaves the
// domain: code bits 0..2 = axes left through, bit 3 = every face crossed is a slip face.
// d: a lattice velocity, or one with some of its components set to 0 (each -1, 0 or 1).
fn step_to(p: vec3<i32>, d: vec3<i32>) -> i32 {
    // without branches (an adapter that runs both arms of each, as lavapipe does, pays less)
    let dims = vec3<i32>(lattice_dims());
    let q = p + d;
    let below = q < vec3<i32>(0);
    let above = q >= dims;
    let face = select(P.bnd_lo.xyz, P.bnd_hi.xyz, above);
    let wrap = (below | above) & (face == vec3<u32>(B_PERIODIC));
    let left = (below | above) & !wrap;
    let r = select(q, select(q + dims, q - dims, above), wrap);
    let out = select(0u, 1u, left.x) | select(0u, 2u, left.y) | select(0u, 4u, left.z);
    let slip = all(!left | (face == vec3<u32>(B_SLIP)));
    return select(r.x + dims.x * (r.y + dims.y * r.z), -1 - i32(out | select(0u, 8u, slip)), out != 0u);
}
// The axes one node wide with periodic faces: the neighbour across them is the node itself.
fn one_wide_periodic() -> vec3<bool> {
    return (lattice_dims() == vec3<u32>(1u)) & (P.bnd_lo.xyz == vec3<u32>(B_PERIODIC));
}

// Index strides along x, y, z; 0 along a periodic axis one node wide.
fn strides() -> vec3<i32> {
    let dims = vec3<i32>(lattice_dims());
    return select(vec3<i32>(1, dims.x, dims.x * dims.y), vec3<i32>(0), one_wide_periodic());
}

// Every neighbour of the node at p lies inside the lattice, or across a periodic axis one
// node wide: the node at p + d is n + dot(d, strides()), no face crossed (the offsets of
// src/lbm/state.rs Around).
fn inner(p: vec3<i32>) -> bool {
    let dims = vec3<i32>(lattice_dims());
    return all(((p >= vec3<i32>(1)) & (p <= dims - vec3<i32>(2))) | one_wide_periodic());
}

// The direction opposite to k (D3Q19 pairs (2j - 1, 2j), src/lbm/lattice.rs opp).
fn opposite(k: u32) -> u32 {
    if (k == 0u) {
        return 0u;
    }
    return select(k + 1u, k - 1u, (k & 1u) == 0u);
}

// The cell beside a slip face whose population streams into node p with velocity c after
// the specular reflection, and that population's direction: the step -c with the crossed
// axes (bits 0..2 of the step's code, step_to) left out, and c with those axes negated.
// x: the node (negative when there is none), y: the direction.
fn slip_source(p: vec3<i32>, c: vec3<i32>, code: u32) -> vec2<i32> {
    let flip = vec3<bool>((code & 1u) != 0u, (code & 2u) != 0u, (code & 4u) != 0u);
    let d = select(-c, vec3<i32>(0), flip);
    let cr = select(c, -c, flip);
    let code27 = u32((cr.x + 1) + 3 * (cr.y + 1) + 9 * (cr.z + 1));
    return vec2<i32>(step_to(p, d), i32(P.dir_of[code27 / 4u][code27 % 4u]));
}

fn dir(i: u32) -> vec3<i32> {
    return P.dirs[i].xyz;
}

// f_i^eq - w_i at density rho = 1 + drho and velocity u.
fn feq_dev(w: f32, c: vec3<f32>, drho: f32, u: vec3<f32>) -> f32 {
    let cu = dot(c, u);
    return w * (drho + (1.0 + drho) * (3.0 * cu + 4.5 * cu * cu - 1.5 * dot(u, u)));
}
