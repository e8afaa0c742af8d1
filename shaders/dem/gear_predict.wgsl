// Gear predictor (physics.md 1.6): Pascal-triangle Taylor step of the 6 scaled position
// derivatives (position in fixed point, physics.md 1.9) and of the 6 angular-velocity
// values. Then the skin check of the neighbour lists (skin.wgsl).
// CPU twin: src/dem/cpu/gear_predict.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> grains: array<Grain>;

@compute @workgroup_size(64)
fn gear_predict(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let x1 = grains[i].x[0].xyz;
    let x2 = grains[i].x[1].xyz;
    let x3 = grains[i].x[2].xyz;
    let x4 = grains[i].x[3].xyz;
    let x5 = grains[i].x[4].xyz;
    let p = fix_moved(grains[i].pos_lo.xyz, grains[i].pos_hi.xyz, x1 + x2 + x3 + x4 + x5);
    grains[i].pos_lo = p.lo;
    grains[i].pos_hi = p.hi;
    grains[i].x[0] = vec4<f32>(x1 + 2.0 * x2 + 3.0 * x3 + 4.0 * x4 + 5.0 * x5, 0.0);
    grains[i].x[1] = vec4<f32>(x2 + 3.0 * x3 + 6.0 * x4 + 10.0 * x5, 0.0);
    grains[i].x[2] = vec4<f32>(x3 + 4.0 * x4 + 10.0 * x5, 0.0);
    grains[i].x[3] = vec4<f32>(x4 + 5.0 * x5, 0.0);
    let w0 = grains[i].w[0];
    let w1 = grains[i].w[1];
    let w2 = grains[i].w[2];
    let w3 = grains[i].w[3];
    let w4 = grains[i].w[4];
    let w5 = grains[i].w[5];
    grains[i].w[0] = w0 + w1 + w2 + w3 + w4 + w5;
    grains[i].w[1] = w1 + 2.0 * w2 + 3.0 * w3 + 4.0 * w4 + 5.0 * w5;
    grains[i].w[2] = w2 + 3.0 * w3 + 6.0 * w4 + 10.0 * w5;
    grains[i].w[3] = w3 + 4.0 * w4 + 10.0 * w5;
    grains[i].w[4] = w4 + 5.0 * w5;
    check_skin(i, p.lo.xyz, p.hi.xyz);
}
