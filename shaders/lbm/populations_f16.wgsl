// Population storage f16 (src/lbm/storage.rs, FluidX3D's FP16S): the deviation times
// F_SCALE as IEEE binary16, two per 32-bit word. Word 0 holds direction 0 (low half), word
// k = 1..9 the opposite pair (2k - 1, 2k) (low, high), which one node writes together.
// Words 0..4 in f_src / f_dst, 5..9 in f_src_hi / f_dst_hi, word-major (w * N + node).
@group(0) @binding(1) var<storage, read> f_src: array<u32>;
@group(0) @binding(2) var<storage, read_write> f_dst: array<u32>;
@group(0) @binding(10) var<storage, read> f_src_hi: array<u32>;
@group(0) @binding(11) var<storage, read_write> f_dst_hi: array<u32>;

// Words in the first half (src/lbm/storage.rs F16_LOW_WORDS).
const F_LO_WORDS: u32 = 5u;
// Scale of the deviations (src/lbm/storage.rs F16_SCALE) and the largest binary16.
const F_SCALE: f32 = 32768.0;
const F16_MAX: f32 = 65504.0;

// The population of direction i at node n before the step.
fn f_load(i: u32, n: u32) -> f32 {
    let N = P.dims.w;
    let w = (i + 1u) / 2u;
    var word: u32;
    if (w < F_LO_WORDS) {
        word = f_src[w * N + n];
    } else {
        word = f_src_hi[(w - F_LO_WORDS) * N + n];
    }
    let h = unpack2x16float(word);
    return select(h.x, h.y, i > 0u && (i & 1u) == 0u) * (1.0 / F_SCALE);
}

// x rounded to the nearest binary16 value, ties to even (the host's `half` crate): the
// quantum is 2^(e - 11) for x = m 2^e with m in [0.5, 1), and 2^-24 below the normal
// range. Every operation is exact in f32, so pack2x16float, whose rounding WGSL leaves to
// the adapter, receives a value it holds exactly.
fn f16_nearest(x: f32) -> f32 {
    let k = max(frexp(x).exp - 11, -24);
    return ldexp(round(ldexp(x, -k)), k);
}

fn f_pack(a: f32, b: f32) -> u32 {
    let s = clamp(vec2<f32>(a, b) * F_SCALE, vec2<f32>(-F16_MAX), vec2<f32>(F16_MAX));
    return pack2x16float(vec2<f32>(f16_nearest(s.x), f16_nearest(s.y)));
}

fn f_store_word(w: u32, n: u32, word: u32) {
    let N = P.dims.w;
    if (w < F_LO_WORDS) {
        f_dst[w * N + n] = word;
    } else {
        f_dst_hi[(w - F_LO_WORDS) * N + n] = word;
    }
}

// Write the rest population (direction 0) of node n after the step.
fn f_store_rest(n: u32, v: f32) {
    f_dst[n] = f_pack(v, 0.0);
}

// Write the populations of the opposite pair (i, i + 1), i odd, of node n after the step.
fn f_store_pair(i: u32, n: u32, a: f32, b: f32) {
    f_store_word((i + 1u) / 2u, n, f_pack(a, b));
}

// The eight output fields of node n (macroscopic.wgsl) in the copy the next step writes:
// the first four at f_dst[4 n ..], the other four at f_dst_hi[4 n ..] (5 words per node each).
fn fields_store(n: u32, a: vec4<f32>, b: vec4<f32>) {
    let k = 4u * n;
    f_dst[k] = bitcast<u32>(a.x);
    f_dst[k + 1u] = bitcast<u32>(a.y);
    f_dst[k + 2u] = bitcast<u32>(a.z);
    f_dst[k + 3u] = bitcast<u32>(a.w);
    f_dst_hi[k] = bitcast<u32>(b.x);
    f_dst_hi[k + 1u] = bitcast<u32>(b.y);
    f_dst_hi[k + 2u] = bitcast<u32>(b.z);
    f_dst_hi[k + 3u] = bitcast<u32>(b.w);
}
