// Active tiles of the free surface (src/lbm/tiles.rs, CPU twins `Tiles::rebuild` and
// `Tiles::material_and_surface`): after each step the list of tiles the node passes visit
// becomes the tiles that hold liquid or interface cells (stamped by surface_finalize) and
// their 26 neighbours, wrapped across periodic faces, and the lists of the tiles that hold
// liquid or interface cells and that hold interface cells are made anew; then the indirect
// dispatch arguments of the next step's node passes over each list.

// (x, y, z) workgroups of the node passes' indirect dispatch (wgpu DispatchIndirectArgs)
// over list L at args[3 L ..]
@group(1) @binding(3) var<storage, read_write> args: array<u32>;

// One invocation per tile of the lattice: appended to the list when a tile within one tile
// of it held material after this step.
@compute @workgroup_size(64)
fn tiles_rebuild(@builtin(global_invocation_id) gid: vec3<u32>) {
    let t = node_index(gid);
    let g = vec3<i32>(P.tile_grid.xyz);
    let total = tile_total();
    if (t >= total) {
        return;
    }
    let stamp = atomicLoad(&tile_state[2]);
    // (the tiles along x and y as pipeline constants: the divisions become multiplications)
    let c = vec3<i32>(i32(t % TILES_X), i32((t / TILES_X) % TILES_Y), i32(t / (TILES_X * TILES_Y)));
    let periodic = P.bnd_lo.xyz == vec3<u32>(B_PERIODIC);
    var near = false;
    // the distinct offsets along each axis: along a periodic axis of one tile only 0, of
    // two tiles -1 and 0 (+1 is the tile -1 is)
    let lo = select(vec3<i32>(-1), vec3<i32>(0), periodic & (g == vec3<i32>(1)));
    let hi = select(vec3<i32>(1), vec3<i32>(0), periodic & (g <= vec3<i32>(2)));
    for (var dz = lo.z; dz <= hi.z; dz++) {
        for (var dy = lo.y; dy <= hi.y; dy++) {
            for (var dx = lo.x; dx <= hi.x; dx++) {
                var q = c + vec3<i32>(dx, dy, dz);
                let outside = (q < vec3<i32>(0)) | (q >= g);
                if (any(outside & !periodic)) {
                    continue;
                }
                q = select(q, q + g, q < vec3<i32>(0));
                q = select(q, q - g, q >= g);
                if (atomicLoad(&holds[u32(q.x + g.x * (q.y + g.y * q.z))]) == stamp) {
                    near = true;
                }
            }
        }
    }
    if (near) {
        active_tiles[atomicAdd(&tile_state[1], 1u)] = t;
    }
    if (atomicLoad(&holds[t]) == stamp) {
        active_tiles[total + atomicAdd(&tile_state[count_slot(LIST_MATERIAL) + 1u], 1u)] = t;
    }
    if (atomicLoad(&holds[total + t]) == stamp) {
        active_tiles[2u * total + atomicAdd(&tile_state[count_slot(LIST_SURFACE) + 1u], 1u)] = t;
    }
}

// The tiles appended to list L become its length for the next step, and the workgroups of
// the node passes over it (64 invocations per workgroup, at most 65535 along x, as
// src/gpu/pipeline.rs `groups`) go to args[3 L ..].
fn take_list(list: u32) {
    let c = count_slot(list);
    let count = atomicLoad(&tile_state[c + 1u]);
    atomicStore(&tile_state[c], count);
    atomicStore(&tile_state[c + 1u], 0u);
    let groups = max(1u, (count * P.tile_grid.w + 63u) / 64u);
    let a = 3u * list;
    if (groups <= 65535u) {
        args[a] = groups;
        args[a + 1u] = 1u;
    } else {
        args[a] = 65535u;
        args[a + 1u] = (groups + 65534u) / 65535u;
    }
    args[a + 2u] = 1u;
}

// One invocation: the new lists become the lists of the next step, with their dispatch
// arguments, and the stamp moves on.
@compute @workgroup_size(1)
fn tiles_args() {
    take_list(LIST_ACTIVE);
    take_list(LIST_MATERIAL);
    take_list(LIST_SURFACE);
    atomicStore(&tile_state[2], atomicLoad(&tile_state[2]) + 1u);
}
