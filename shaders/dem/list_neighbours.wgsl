// Neighbour lists with a skin (Verlet lists): for every grain i, the grains j != i of the
// 27 cells around it (cells at least 2 r_max + skin wide) with |x_j - x_i| < r_i + r_j +
// skin, in the order of the cell walk, and the position the list was built at. Run after
// bin, and only when the skin check asks for it (indirect dispatch). Row i of
// `neighbours`: the count found (which may exceed max_neighbours), then the entries.
// CPU twin: src/dem/cpu/list_neighbours.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> grains: array<Grain>;
@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read> sorted: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read_write> neighbours: array<u32>;
@group(0) @binding(5) var<storage, read_write> built_at: array<FixedPos>;

@compute @workgroup_size(64)
fn list_neighbours(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let lo = grains[i].pos_lo.xyz;
    let hi = grains[i].pos_hi.xyz;
    let ri = grains[i].shape.x;
    let row = i * (params.max_neighbours + 1u);
    var k = 0u;
    let c = cell_coords(fix_to_f32(lo, hi));
    for (var dz = -1; dz <= 1; dz = dz + 1) {
        let z = c.z + dz;
        if (z < 0 || z >= i32(params.grid_nz)) { continue; }
        for (var dy = -1; dy <= 1; dy = dy + 1) {
            let y = c.y + dy;
            if (y < 0 || y >= i32(params.grid_ny)) { continue; }
            for (var dx = -1; dx <= 1; dx = dx + 1) {
                let x = c.x + dx;
                if (x < 0 || x >= i32(params.grid_nx)) { continue; }
                let cell = cell_index(vec3<i32>(x, y, z));
                let linear = cell_linear(vec3<i32>(x, y, z));
                for (var s = cell_start[cell]; s < cell_start[cell + 1u]; s = s + 1u) {
                    let e = sorted[s];
                    let j = e.x;
                    if (j == i || e.y != linear) { continue; }
                    let d = fix_diff(grains[j].pos_lo.xyz, grains[j].pos_hi.xyz, lo, hi);
                    let reach = ri + grains[j].shape.x + params.skin;
                    if (dot(d, d) < reach * reach) {
                        if (k < params.max_neighbours) {
                            neighbours[row + 1u + k] = j;
                        }
                        k = k + 1u;
                    }
                }
            }
        }
    }
    neighbours[row] = k;
    built_at[i] = FixedPos(vec4<u32>(lo, 0u), vec4<i32>(hi, 0));
}
