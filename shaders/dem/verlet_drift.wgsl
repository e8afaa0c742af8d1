// Velocity Verlet, first half kick and drift (physics.md 1.6, src/dem/verlet.rs):
// x1 += x2 (u += dt/2 a), position += x1 (fixed point), w0 += w1 / 2.
// Gear's storage: x[0] = x1 = dt u, x[1] = x2 = dt^2/2 a, w[1] = dt w'.
// Then the skin check of the neighbour lists (skin.wgsl).
// CPU twin: src/dem/cpu/verlet_drift.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> grains: array<Grain>;

@compute @workgroup_size(64)
fn verlet_drift(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let x1 = grains[i].x[0].xyz + grains[i].x[1].xyz;
    grains[i].x[0] = vec4<f32>(x1, 0.0);
    let p = fix_moved(grains[i].pos_lo.xyz, grains[i].pos_hi.xyz, x1);
    grains[i].pos_lo = p.lo;
    grains[i].pos_hi = p.hi;
    grains[i].w[0] = grains[i].w[0] + 0.5 * grains[i].w[1];
    check_skin(i, p.lo.xyz, p.hi.xyz);
}
