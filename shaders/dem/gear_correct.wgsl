// Gear corrector (physics.md 1.6): second-order set on positions with c_0 from the
// uniform (see src/dem/gear.rs for the test that chose it), first-order set on angular
// velocities. Acceleration a = F/m + g - 3 pi eta d u / m. With implicit_damping each Delta
// is scaled by 1 / (1 + c dt Lambda) with the grain's damping rates. Then the skin check of the neighbour lists (skin.wgsl).
// CPU twin: src/dem/cpu/gear_correct.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> grains: array<Grain>;
@group(0) @binding(2) var<storage, read> forces: array<GrainForce>;

@compute @workgroup_size(64)
fn gear_correct(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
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
