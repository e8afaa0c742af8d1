// Gear's 6-value predictor-corrector (physics.md 1.6). Entry points:
// - gear_predict: Pascal-triangle Taylor step of the 6 scaled position derivatives
//   (position in fixed point, physics.md 1.9) and of the 6 angular-velocity values;
// - gear_correct: second-order set on positions with c_0 from the uniform (see
//   src/dem/gear.rs for the test that chose it), first-order set on angular velocities;
//   acceleration a = F/m + g - 3 pi eta d u / m; with implicit_damping each Delta is scaled
//   by 1 / (1 + c dt Lambda) with the grain's damping rates;
// - gear_correct_predict: the last correction of one step and the prediction of the next
//   in one pass (each grain's own data only), one dispatch fewer per step within a
//   submission.
// Each ends with the skin check of the neighbour lists (skin.wgsl).
// CPU twins: src/dem/cpu/gear_predict.rs, src/dem/cpu/gear_correct.rs (gear_correct,
// gear_correct_predict).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> grains: array<Grain>;
@group(0) @binding(2) var<storage, read> forces: array<GrainForce>;

fn predict_grain(i: u32) {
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

fn correct_grain(i: u32) {
    let f = forces[i];
    let dt = params.dt;
    let shape = grains[i].shape;
    let a = grain_acceleration(grains[i].x[0].xyz, shape, f.force.xyz);
    // implicit damping (src/dem/gear.rs, implicit_factor): Delta / (1 + c dt Lambda)
    let fac = damping_factors(vec2<f32>(251.0 / 720.0, 95.0 / 288.0), f.damping.xy);
    let fv = fac.x;
    let fw = fac.y;
    let delta = (a * (0.5 * dt * dt) - grains[i].x[1].xyz) * fv;
    let p = fix_moved(grains[i].pos_lo.xyz, grains[i].pos_hi.xyz, delta * params.gear_c0);
    grains[i].pos_lo = p.lo;
    grains[i].pos_hi = p.hi;
    grains[i].x[0] = vec4<f32>(grains[i].x[0].xyz + delta * (251.0 / 360.0), 0.0);
    grains[i].x[1] = vec4<f32>(grains[i].x[1].xyz + delta, 0.0);
    grains[i].x[2] = vec4<f32>(grains[i].x[2].xyz + delta * (11.0 / 18.0), 0.0);
    grains[i].x[3] = vec4<f32>(grains[i].x[3].xyz + delta * (1.0 / 6.0), 0.0);
    grains[i].x[4] = vec4<f32>(grains[i].x[4].xyz + delta * (1.0 / 60.0), 0.0);
    let dw = (vec4<f32>(f.torque.xyz / shape.z * dt, 0.0) - grains[i].w[1]) * fw;
    grains[i].w[0] = grains[i].w[0] + dw * (95.0 / 288.0);
    grains[i].w[1] = grains[i].w[1] + dw;
    grains[i].w[2] = grains[i].w[2] + dw * (25.0 / 24.0);
    grains[i].w[3] = grains[i].w[3] + dw * (35.0 / 72.0);
    grains[i].w[4] = grains[i].w[4] + dw * (5.0 / 48.0);
    grains[i].w[5] = grains[i].w[5] + dw * (1.0 / 120.0);
    check_skin(i, p.lo.xyz, p.hi.xyz);
}

@compute @workgroup_size(64)
fn gear_predict(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < params.n_grains) {
        predict_grain(gid.x);
    }
}

@compute @workgroup_size(64)
fn gear_correct(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < params.n_grains) {
        correct_grain(gid.x);
    }
}

@compute @workgroup_size(64)
fn gear_correct_predict(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < params.n_grains) {
        correct_grain(gid.x);
        predict_grain(gid.x);
    }
}
