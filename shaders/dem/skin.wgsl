// The neighbour lists' skin check, in the passes that move grains (verlet_drift,
// gear_predict, gear_correct): a grain that has moved more than half the skin since the
// lists were built asks for a rebuild by writing the workgroup counts of the rebuild's
// indirect dispatches (the six of bin and list_neighbours), which are zero otherwise, so a
// step without a rebuild runs none of them. The contacts pass zeroes them again.
// CPU twin: NeighbourLists::stale (src/dem/cpu/list_neighbours.rs); the counts:
// src/dem/gpu/mod.rs, rebuild_counts.

@group(1) @binding(0) var<storage, read> built_at: array<FixedPos>;
@group(1) @binding(1) var<storage, read_write> rebuild: array<atomic<u32>>;

// workgroups of 64 for n items, split over y past 65535 (src/gpu/pipeline.rs, groups)
fn groups_of(n: u32) -> vec2<u32> {
    let g = max((n + 63u) / 64u, 1u);
    if (g <= 65535u) {
        return vec2<u32>(g, 1u);
    }
    return vec2<u32>(65535u, (g + 65534u) / 65535u);
}

fn request_rebuild() {
    let cells = groups_of(params.n_cells);
    let grains = groups_of(params.n_grains);
    let blocks = groups_of((params.n_cells + 15u) / 16u);
    // (x, y, z) per kind: cells, grains, blocks of 16 cells, one workgroup
    let counts = array<u32, 12>(cells.x, cells.y, 1u, grains.x, grains.y, 1u, blocks.x, 1u, 1u, 1u, 1u, 1u);
    for (var k = 0u; k < 12u; k = k + 1u) {
        atomicStore(&rebuild[k], counts[k]);
    }
}

// grain i now at (lo, hi): past half the skin from where its list was built?
fn check_skin(i: u32, lo: vec3<u32>, hi: vec3<i32>) {
    let d = fix_diff(lo, hi, built_at[i].lo.xyz, built_at[i].hi.xyz);
    if (dot(d, d) > 0.25 * params.skin * params.skin) {
        request_rebuild();
    }
}
