// Population storage f32, one copy in the AA pattern (src/lbm/storage.rs, "one copy"):
// slot (k, x) is f[k * N + x], directions 0..9 in f_lo and 10..18 in f_hi (no binding
// holds all 19). The populations of a step lie in one of two layouts and each step turns
// one into the other in place:
// - local: node m's post-collision population k is in slot (opp(k), m);
// - streamed: it is in slot (k, m + c_k), already where it streams to, or in slot
//   (opp(k), m) where m + c_k is outside the lattice (bounced back at the wall).
// A step that starts from the local layout reads its sources' slots and writes the streamed
// layout; one that starts from the streamed layout reads and writes its own slots only.
// Either way each slot is read and then written by one invocation only, as long as a pass
// reads the populations of its own node and of the nodes it streams from: the interface
// mass exchange, which also reads what a node sent out, is the separate pass
// surface_exchange, which writes no population.
@group(0) @binding(1) var<storage, read_write> f_lo: array<f32>;
@group(0) @binding(10) var<storage, read_write> f_hi: array<f32>;

// Directions in f_lo (src/lbm/storage.rs F32_LOW_DIRECTIONS).
const F_LO: u32 = 10u;

// The layout the step starts from: true for streamed (set when the pipeline is made; the
// driver alternates two pipelines of each pass that reads or writes populations).
override STREAMED: bool = false;

fn slot_load(k: u32, x: u32) -> f32 {
    let N = P.dims.w;
    if (k < F_LO) {
        return f_lo[k * N + x];
    }
    return f_hi[(k - F_LO) * N + x];
}

fn slot_store(k: u32, x: u32, v: f32) {
    let N = P.dims.w;
    if (k < F_LO) {
        f_lo[k * N + x] = v;
    } else {
        f_hi[(k - F_LO) * N + x] = v;
    }
}

// Node m's post-collision population of direction k of the last step; dest: the node
// m + c_k, or negative where that step leaves the lattice.
// (The slot is chosen and then read once: a branch between two reads would read both on
// an adapter that runs both arms of a branch, as lavapipe does.)
fn f_post(k: u32, m: u32, dest: i32) -> f32 {
    let far = STREAMED && dest >= 0;
    return slot_load(select(opposite(k), k, far), select(m, u32(dest), far));
}

// Write node n's new post-collision population of direction k (dest: n + c_k, as f_post).
fn f_put(k: u32, n: u32, dest: i32, v: f32) {
    let far = !STREAMED && dest >= 0;
    slot_store(select(opposite(k), k, far), select(n, u32(dest), far), v);
}

// Write the rest population (direction 0) of node n after the step.
fn f_put_rest(n: u32, v: f32) {
    slot_store(0u, n, v);
}

// Write the populations of the opposite pair (i, i + 1), i odd, of node n after the step;
// dest_i = n + c_i, dest_o = n + c_(i+1).
fn f_put_pair(i: u32, n: u32, dest_i: i32, dest_o: i32, a: f32, b: f32) {
    f_put(i, n, dest_i, a);
    f_put(i + 1u, n, dest_o, b);
}
