// Cell binning: counting sort of grains by cell. Entry points, in order:
// clear_cells, count_cells, scan_blocks, scan_block_sums, add_block_offsets, scatter_cells.
// CPU twin: src/dem/cpu/bin.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> grains: array<Grain>;
@group(0) @binding(2) var<storage, read_write> cell_count: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read_write> cell_start: array<u32>;
@group(0) @binding(4) var<storage, read_write> sorted: array<vec2<u32>>;   // (grain, linear cell)
@group(0) @binding(5) var<storage, read_write> block_sums: array<u32>;

@compute @workgroup_size(64)
fn clear_cells(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x + gid.y * 65535u * 64u;
    if (c < params.n_cells) {
        atomicStore(&cell_count[c], 0u);
    }
}

@compute @workgroup_size(64)
fn count_cells(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let c = cell_index(cell_coords(grain_pos(load_body(i))));
    atomicAdd(&cell_count[c], 1u);
}

// Prefix sum of the counts in three passes:
// scan_blocks (one thread per block of 16 bins, serial: no barriers, which software
// adapters execute slowly), scan_block_sums (one workgroup: exclusive scan of the block
// totals), add_block_offsets (add each block's offset; counts reset to 0 for scatter).
const BLOCK: u32 = 16u;
const WG: u32 = 256u;
var<workgroup> partial: array<u32, 256>;

// inclusive Hillis-Steele scan of partial[] over the workgroup
fn workgroup_scan(t: u32) {
    for (var off = 1u; off < WG; off = off * 2u) {
        var v = 0u;
        if (t >= off) {
            v = partial[t - off];
        }
        workgroupBarrier();
        partial[t] = partial[t] + v;
        workgroupBarrier();
    }
}

@compute @workgroup_size(64)
fn scan_blocks(@builtin(global_invocation_id) gid: vec3<u32>) {
    let block = gid.x;
    let b = block * BLOCK;
    if (b >= params.n_cells) {
        return;
    }
    let e = min(b + BLOCK, params.n_cells);
    var run = 0u;
    for (var c = b; c < e; c = c + 1u) {
        cell_start[c] = run;
        run = run + atomicLoad(&cell_count[c]);
    }
    block_sums[block] = run;
}

@compute @workgroup_size(256)
fn scan_block_sums(@builtin(local_invocation_index) t: u32) {
    let n = (params.n_cells + BLOCK - 1u) / BLOCK;
    let chunk = (n + WG - 1u) / WG;
    let b = min(t * chunk, n);
    let e = min(b + chunk, n);
    var s = 0u;
    for (var i = b; i < e; i = i + 1u) {
        s = s + block_sums[i];
    }
    partial[t] = s;
    workgroupBarrier();
    workgroup_scan(t);
    var run = partial[t] - s;
    for (var i = b; i < e; i = i + 1u) {
        let v = block_sums[i];
        block_sums[i] = run;
        run = run + v;
    }
    if (t == WG - 1u) {
        cell_start[params.n_cells] = partial[t];
    }
}

@compute @workgroup_size(64)
fn add_block_offsets(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x + gid.y * 65535u * 64u;
    if (c < params.n_cells) {
        cell_start[c] = cell_start[c] + block_sums[c / BLOCK];
        atomicStore(&cell_count[c], 0u);
    }
}

@compute @workgroup_size(64)
fn scatter_cells(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let cc = cell_coords(grain_pos(load_body(i)));
    let c = cell_index(cc);
    let slot = cell_start[c] + atomicAdd(&cell_count[c], 1u);
    sorted[slot] = vec2<u32>(i, cell_linear(cc));
}
