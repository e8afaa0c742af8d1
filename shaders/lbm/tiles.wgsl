// Active tiles of the free surface, built while surface_finalize makes the new types
// current (CPU twins `Tiles::rebuild` and `Tiles::material_and_surface`,
// src/lbm/tiles.rs): the next step's lists are the tiles that hold liquid or interface
// cells after this step and their 26 neighbours (wrapped across periodic faces), the tiles
// that hold liquid or interface cells, and those that hold interface cells. The invocations
// of a tile gather in workgroup memory what it holds; a tile enters a list once, by the
// call that sets its bit for that list, and the indirect dispatch arguments of each list
// grow with it. So no pass of its own builds the lists or their arguments between steps
// (each dispatch on an adapter such as lavapipe costs a hand-over to its threads, whatever
// it holds). Included after common.wgsl in the surface passes.

// tile_bits[S T + t]: the lists of set S that tile t is in (TILE_IN_*), set while the lists
// of set S are built and cleared in the step that visits them.
@group(1) @binding(2) var<storage, read_write> tile_bits: array<atomic<u32>>;
// The next step's (x, y, z) workgroups of the node passes' indirect dispatch over list L
// at next_args[3 L ..] (wgpu DispatchIndirectArgs; this step's, bound as the indirect
// buffer, are in another buffer).
@group(1) @binding(3) var<storage, read_write> next_args: array<atomic<u32>>;

const TILE_IN_ACTIVE: u32 = 1u;
const TILE_IN_MATERIAL: u32 = 2u;
const TILE_IN_SURFACE: u32 = 4u;

// The next step's lists empty, their dispatches one workgroup each (a pass over an empty
// list still runs its first invocation, which the next step's reset needs). Invocation 0
// of surface_exchange, before surface_finalize appends to them.
fn next_lists_reset() {
    for (var l = 0u; l < 3u; l++) {
        atomicStore(&tile_counts[4u * tile_set.y + l], 0u);
        atomicStore(&next_args[3u * l], 1u);
        atomicStore(&next_args[3u * l + 1u], 1u);
        atomicStore(&next_args[3u * l + 2u], 1u);
    }
}

// Append tile t to the next step's list L once (bit: the list's TILE_IN_* bit), with the
// workgroups that cover its slot (64 invocations per workgroup, at most 65535 along x, as
// src/gpu/pipeline.rs `groups`). Whether this call appended it.
fn next_list_add(list: u32, bit: u32, t: u32) -> bool {
    let had = atomicOr(&tile_bits[tile_set.y * tile_total() + t], bit);
    if ((had & bit) != 0u) {
        return false;
    }
    let slot = atomicAdd(&tile_counts[4u * tile_set.y + list], 1u);
    active_tiles[(3u * tile_set.y + list) * tile_total() + slot] = t;
    // the last workgroup the slot's nodes fall in
    let per_tile = TILE_X * TILE_Y * TILE_Z;
    let last = ((slot + 1u) * per_tile + 63u) / 64u - 1u;
    atomicMax(&next_args[3u * list], min(last + 1u, 65535u));
    if (last >= 65535u) {
        atomicMax(&next_args[3u * list + 1u], last / 65535u + 1u);
    }
    return true;
}

// The lists a workgroup of surface_finalize finds each of its tiles in after this step
// (TILE_IN_MATERIAL, TILE_IN_SURFACE), by its place among the workgroup's tiles.
var<workgroup> wg_tile_bits: array<atomic<u32>, 64>;

// What surface_finalize does for the lists in invocation gid (lid in its workgroup), whose
// node's type after this step is `next` (GAS where it has no node): the invocations of a
// tile in the workgroup gather whether it holds liquid or interface cells; then the node
// at the tile's origin clears the tile's bits of this step's set (built in the step
// before, read by nobody since), the first of them puts the tile in the next step's lists,
// and together they put its neighbours in the next step's active list, one neighbour each.
// Called by every invocation of the workgroup (it waits at a barrier).
fn next_lists_build(gid: vec3<u32>, lid: u32, next: u32) {
    let per_tile = TILE_X * TILE_Y * TILE_Z;
    let k = node_index(gid);
    let slot = k / per_tile;
    // the workgroup's first invocation, and this tile's place among the workgroup's tiles
    let base = k - lid;
    let j = slot - base / per_tile;
    let bits = select(0u, TILE_IN_MATERIAL, next == LIQUID || next == INTERFACE) | select(0u, TILE_IN_SURFACE, next == INTERFACE);
    if (bits != 0u) {
        atomicOr(&wg_tile_bits[j], bits);
    }
    workgroupBarrier();
    if (slot >= atomicLoad(&tile_counts[4u * tile_set.x + LIST_ACTIVE])) {
        return;
    }
    let t = active_tiles[(3u * tile_set.x + LIST_ACTIVE) * tile_total() + slot];
    if (k % per_tile == 0u) {
        atomicStore(&tile_bits[tile_set.x * tile_total() + t], 0u);
    }
    let held = atomicLoad(&wg_tile_bits[j]);
    // this invocation's place among the tile's invocations in this workgroup (a tile may
    // span two workgroups; then each part does it all, and the lists take the tile once)
    let first = max(slot * per_tile, base);
    let m = min((slot + 1u) * per_tile, base + 64u) - first;
    let idx = k - first;
    if (idx == 0u && (held & TILE_IN_SURFACE) != 0u) {
        _ = next_list_add(LIST_SURFACE, TILE_IN_SURFACE, t);
    }
    if ((held & TILE_IN_MATERIAL) == 0u) {
        return;
    }
    if (idx == 0u) {
        _ = next_list_add(LIST_MATERIAL, TILE_IN_MATERIAL, t);
    }
    let g = vec3<i32>(i32(TILES_X), i32(TILES_Y), i32(P.tile_grid.z));
    let c = vec3<i32>(i32(t % TILES_X), i32((t / TILES_X) % TILES_Y), i32(t / (TILES_X * TILES_Y)));
    let periodic = P.bnd_lo.xyz == vec3<u32>(B_PERIODIC);
    // the distinct offsets along each axis: along a periodic axis of one tile only 0, of
    // two tiles -1 and 0 (+1 is the tile -1 is)
    let lo = select(vec3<i32>(-1), vec3<i32>(0), periodic & (g == vec3<i32>(1)));
    let hi = select(vec3<i32>(1), vec3<i32>(0), periodic & (g <= vec3<i32>(2)));
    // the 27 offsets (dx fastest) shared out over the tile's invocations
    for (var r = idx; r < 27u; r += m) {
        let d = vec3<i32>(i32(r % 3u), i32((r / 3u) % 3u), i32(r / 9u)) - vec3<i32>(1);
        var q = c + d;
        let outside = (q < vec3<i32>(0)) | (q >= g);
        if (any(d < lo) || any(d > hi) || any(outside & !periodic)) {
            continue;
        }
        q = select(q, q + g, q < vec3<i32>(0));
        q = select(q, q - g, q >= g);
        _ = next_list_add(LIST_ACTIVE, TILE_IN_ACTIVE, u32(q.x + g.x * (q.y + g.y * q.z)));
    }
}
