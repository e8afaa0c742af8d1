// Cell binning: counting sort of grains by cell. Entry points, in order:
// clear_cells, count_cells, scan_cells (one workgroup), scatter_cells.
// CPU twin: src/dem/cpu/bin.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> grains: array<Grain>;
@group(0) @binding(2) var<storage, read_write> cell_count: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read_write> cell_start: array<u32>;
@group(0) @binding(4) var<storage, read_write> sorted: array<u32>;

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
    let c = cell_index(cell_coords(grains[i].pos_hi.xyz));
    atomicAdd(&cell_count[c], 1u);
}

const SCAN_THREADS: u32 = 256u;
var<workgroup> partial: array<u32, 256>;

@compute @workgroup_size(256)
fn scan_cells(@builtin(local_invocation_index) t: u32) {
    let n = params.n_cells;
    let chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    let b = min(t * chunk, n);
    let e = min(b + chunk, n);
    var s = 0u;
    for (var c = b; c < e; c = c + 1u) {
        s = s + atomicLoad(&cell_count[c]);
    }
    partial[t] = s;
    workgroupBarrier();
    // Hillis-Steele inclusive scan of the 256 chunk sums
    for (var off = 1u; off < SCAN_THREADS; off = off * 2u) {
        var v = 0u;
        if (t >= off) {
            v = partial[t - off];
        }
        workgroupBarrier();
        partial[t] = partial[t] + v;
        workgroupBarrier();
    }
    var run = partial[t] - s;
    for (var c = b; c < e; c = c + 1u) {
        cell_start[c] = run;
        run = run + atomicLoad(&cell_count[c]);
        atomicStore(&cell_count[c], 0u);
    }
    if (t == SCAN_THREADS - 1u) {
        cell_start[n] = partial[t];
    }
}

@compute @workgroup_size(64)
fn scatter_cells(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let c = cell_index(cell_coords(grains[i].pos_hi.xyz));
    let slot = cell_start[c] + atomicAdd(&cell_count[c], 1u);
    sorted[slot] = i;
}
