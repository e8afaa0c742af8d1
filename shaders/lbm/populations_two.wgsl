// The passes' interface to a storage of two population copies (populations_f32.wgsl,
// populations_f16.wgsl, which this file follows; src/gpu/shaders.rs lbm_source): with two
// copies node m's population k after the last step is f_src's, and the nodes m + c_k are
// not needed (shaders/lbm/populations_one.wgsl says what the arguments are).
fn f_post(k: u32, m: u32, dest: i32) -> f32 {
    return f_load(k, m);
}

fn f_put_rest(n: u32, v: f32) {
    f_store_rest(n, v);
}

fn f_put_pair(i: u32, n: u32, dest_i: i32, dest_o: i32, a: f32, b: f32) {
    f_store_pair(i, n, a, b);
}
