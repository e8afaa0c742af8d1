// Velocity Verlet, second half kick (physics.md 1.6, src/dem/verlet.rs): a = F/m + g -
// 3 pi eta d u / m, x2 = dt^2/2 a, x1 += x2, w1 = dt M/J, w0 += w1 / 2; with
// implicit_damping both kicks scaled by 1 / (1 + dt/2 Lambda). CPU twin: src/dem/cpu/verlet_kick.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> grains: array<Grain>;
@group(0) @binding(2) var<storage, read> forces: array<GrainForce>;

@compute @workgroup_size(64)
fn verlet_kick(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let f = forces[i];
    let dt = params.dt;
    let shape = grains[i].shape;
    let x1 = grains[i].x[0].xyz;
    let a = grain_acceleration(x1, shape, f.force.xyz);
    let fac = damping_factors(vec2<f32>(0.5), f.damping.xy);
    let fv = fac.x;
    let fw = fac.y;
    let x2 = a * (0.5 * dt * dt * fv);
    grains[i].x[1] = vec4<f32>(x2, 0.0);
    grains[i].x[0] = vec4<f32>(x1 + x2, 0.0);
    let w1 = vec4<f32>(f.torque.xyz / shape.z * (dt * fw), 0.0);
    grains[i].w[1] = w1;
    grains[i].w[0] = grains[i].w[0] + 0.5 * w1;
}
