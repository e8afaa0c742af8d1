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
    var g = grains[i];
    let f = forces[i];
    let dt = params.dt;
    let inertia = g.shape.z;
    let a = grain_acceleration(g, f.force.xyz);
    let fac = damping_factors(vec2<f32>(0.5), f.damping.xy);
    let fv = fac.x;
    let fw = fac.y;
    let x2 = a * (0.5 * dt * dt * fv);
    g.x[1] = vec4<f32>(x2, 0.0);
    g.x[0] = vec4<f32>(g.x[0].xyz + x2, 0.0);
    g.w[1] = vec4<f32>(f.torque.xyz / inertia * (dt * fw), 0.0);
    g.w[0] = g.w[0] + 0.5 * g.w[1];
    grains[i] = g;
}
