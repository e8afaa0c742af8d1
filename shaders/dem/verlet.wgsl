// Velocity Verlet (physics.md 1.6, src/dem/verlet.rs), in Gear's storage: x[0] = x1 = dt u,
// x[1] = x2 = dt^2/2 a, w[1] = dt w'. Entry points:
// - verlet_drift: first half kick and drift, x1 += x2 (u += dt/2 a), position += x1 (fixed
//   point), w0 += w1 / 2, then the skin check of the neighbour lists (skin.wgsl);
// - verlet_kick: second half kick, a = F/m + g - 3 pi eta d u / m, x2 = dt^2/2 a, x1 += x2,
//   w1 = dt M/J, w0 += w1 / 2; with implicit_damping both kicks scaled by
//   1 / (1 + dt/2 Lambda);
// - verlet_kick_drift: verlet_kick of one step and verlet_drift of the next in one pass
//   (each grain's own data only), one dispatch fewer per step within a submission.
// CPU twins: src/dem/cpu/verlet_drift.rs, src/dem/cpu/verlet_kick.rs (verlet_kick,
// verlet_kick_drift).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> grains: array<Grain>;
@group(0) @binding(2) var<storage, read> forces: array<GrainForce>;

fn drift_grain(i: u32) {
    let x1 = grains[i].x[0].xyz + grains[i].x[1].xyz;
    grains[i].x[0] = vec4<f32>(x1, 0.0);
    let p = fix_moved(grains[i].pos_lo.xyz, grains[i].pos_hi.xyz, x1);
    grains[i].pos_lo = p.lo;
    grains[i].pos_hi = p.hi;
    grains[i].w[0] = grains[i].w[0] + 0.5 * grains[i].w[1];
    check_skin(i, p.lo.xyz, p.hi.xyz);
}

fn kick_grain(i: u32) {
    let f = forces[i];
    let dt = params.dt;
    let shape = grains[i].shape;
    let x1 = grains[i].x[0].xyz;
    let a = grain_acceleration(x1, shape, f.force.xyz);
    let fac = damping_factors(vec2<f32>(0.5), f.damping.xy);
    let x2 = a * (0.5 * dt * dt * fac.x);
    grains[i].x[1] = vec4<f32>(x2, 0.0);
    grains[i].x[0] = vec4<f32>(x1 + x2, 0.0);
    let w1 = vec4<f32>(f.torque.xyz / shape.z * (dt * fac.y), 0.0);
    grains[i].w[1] = w1;
    grains[i].w[0] = grains[i].w[0] + 0.5 * w1;
}

@compute @workgroup_size(64)
fn verlet_drift(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < params.n_grains) {
        drift_grain(gid.x);
    }
}

@compute @workgroup_size(64)
fn verlet_kick(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < params.n_grains) {
        kick_grain(gid.x);
    }
}

@compute @workgroup_size(64)
fn verlet_kick_drift(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < params.n_grains) {
        kick_grain(gid.x);
        drift_grain(gid.x);
    }
}
