// Population storage f32 (src/lbm/storage.rs): direction-major, f[i * N + node], in two
// halves so that no binding holds all 19: directions 0..9 in f_src / f_dst, 10..18 in
// f_src_hi / f_dst_hi.
@group(0) @binding(1) var<storage, read> f_src: array<f32>;
@group(0) @binding(2) var<storage, read_write> f_dst: array<f32>;
@group(0) @binding(10) var<storage, read> f_src_hi: array<f32>;
@group(0) @binding(11) var<storage, read_write> f_dst_hi: array<f32>;

// Directions in the first half (src/lbm/storage.rs F32_LOW_DIRECTIONS).
const F_LO: u32 = 10u;

// The population of direction i at node n before the step.
fn f_load(i: u32, n: u32) -> f32 {
    let N = P.dims.w;
    if (i < F_LO) {
        return f_src[i * N + n];
    }
    return f_src_hi[(i - F_LO) * N + n];
}

fn f_store(i: u32, n: u32, v: f32) {
    let N = P.dims.w;
    if (i < F_LO) {
        f_dst[i * N + n] = v;
    } else {
        f_dst_hi[(i - F_LO) * N + n] = v;
    }
}

// Write the rest population (direction 0) of node n after the step.
fn f_store_rest(n: u32, v: f32) {
    f_dst[n] = v;
}

// Write the populations of the opposite pair (i, i + 1), i odd, of node n after the step.
fn f_store_pair(i: u32, n: u32, a: f32, b: f32) {
    f_store(i, n, a);
    f_store(i + 1u, n, b);
}

// The eight output fields of node n (macroscopic.wgsl) in the copy the next step writes:
// f_dst[8 n ..] (the first half holds 10 values per node).
fn fields_store(n: u32, a: vec4<f32>, b: vec4<f32>) {
    let k = 8u * n;
    f_dst[k] = a.x;
    f_dst[k + 1u] = a.y;
    f_dst[k + 2u] = a.z;
    f_dst[k + 3u] = a.w;
    f_dst[k + 4u] = b.x;
    f_dst[k + 5u] = b.y;
    f_dst[k + 6u] = b.z;
    f_dst[k + 7u] = b.w;
}
