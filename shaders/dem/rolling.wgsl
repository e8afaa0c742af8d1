// Rolling resistance (constant directional moment, physics.md 1.5), capped so that it can
// at most bring the relative rotation to zero within one step. Adds to forces[i].torque,
// and its secant damping coefficient over J to forces[i].damping.y.
// Dispatched only when rolling_coefficient > 0. CPU twin: src/dem/cpu/rolling.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> grains: array<Grain>;
@group(0) @binding(2) var<storage, read_write> forces: array<GrainForce>;
@group(0) @binding(3) var<storage, read> cell_start: array<u32>;
@group(0) @binding(4) var<storage, read> sorted: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read> spheres: array<ObstacleSphere>;

fn moment_of(ri: f32, vi: vec3<f32>, wi: vec3<f32>, inv_ji: f32, n: vec3<f32>, xi: f32, m_eff: f32, r_eff: f32,
             a_r: f32, u_partner: vec3<f32>, w_partner: vec3<f32>, inv_jp: f32) -> Rolling {
    let u_i = vi + cross(wi, ri * n);
    let xi_dot = -dot(u_partner - u_i, n);
    let f_n = normal_force(xi, xi_dot, m_eff, r_eff);
    return rolling_moment(wi - w_partner, f_n, a_r, inv_ji, inv_jp);
}

@compute @workgroup_size(64)
fn rolling(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.n_grains) {
        return;
    }
    let gi = load_body(i);
    let ri = gi.shape.x;
    let mi = gi.shape.y;
    let inv_ji = 1.0 / gi.shape.z;
    let vi = gi.v;
    let wi = gi.w;
    var m = Rolling(vec3<f32>(0.0), 0.0);
    let c = cell_coords(grain_pos(gi));
    for (var dz = -1; dz <= 1; dz = dz + 1) {
        let z = c.z + dz;
        if (z < 0 || z >= i32(params.grid_nz)) { continue; }
        for (var dy = -1; dy <= 1; dy = dy + 1) {
            let y = c.y + dy;
            if (y < 0 || y >= i32(params.grid_ny)) { continue; }
            for (var dx = -1; dx <= 1; dx = dx + 1) {
                let x = c.x + dx;
                if (x < 0 || x >= i32(params.grid_nx)) { continue; }
                let cell = cell_index(vec3<i32>(x, y, z));
                let linear = cell_linear(vec3<i32>(x, y, z));
                for (var s = cell_start[cell]; s < cell_start[cell + 1u]; s = s + 1u) {
                    let e = sorted[s];
                    let j = e.x;
                    if (j == i || e.y != linear) { continue; }
                    let gj = load_body(j);
                    let d = pos_diff(gi, gj);
                    let dist = length(d);
                    let rj = gj.shape.x;
                    let xi = ri + rj - dist;
                    if (xi <= 0.0 || dist <= 0.0) { continue; }
                    let n = d / dist;
                    let mj = gj.shape.y;
                    let wj = gj.w;
                    let u_j = gj.v + cross(wj, -rj * n);
                    let r_eff = ri * rj / (ri + rj);
                    let r = moment_of(ri, vi, wi, inv_ji, n, xi, mi * mj / (mi + mj), r_eff, r_eff, u_j, wj, 1.0 / gj.shape.z);
                    m = Rolling(m.moment + r.moment, m.c_r + r.c_r);
                }
            }
        }
    }
    let zero = vec3<f32>(0.0);
    for (var k = 0u; k < params.n_walls; k = k + 1u) {
        let w = params.walls[k];
        if (w.enabled == 0u) { continue; }
        let nw = vec3<f32>(w.nx, w.ny, w.nz);
        let xi = ri - dot(nw, rel_to_wall(gi, w));
        if (xi > 0.0) {
            let r = moment_of(ri, vi, wi, inv_ji, -nw, xi, mi, ri, ri, zero, zero, 0.0);
                    m = Rolling(m.moment + r.moment, m.c_r + r.c_r);
        }
    }
    for (var k = 0u; k < params.n_spheres; k = k + 1u) {
        let s = spheres[k];
        let d = fix_diff(s.c_lo.xyz, s.c_hi.xyz, gi.lo, gi.hi);
        let dist = length(d);
        let xi = ri + s.radius - dist;
        if (xi > 0.0 && dist > 0.0) {
            let r = moment_of(ri, vi, wi, inv_ji, d / dist, xi, mi, ri * s.radius / (ri + s.radius), ri, zero, zero, 0.0);
                    m = Rolling(m.moment + r.moment, m.c_r + r.c_r);
        }
    }
    for (var k = 0u; k < params.n_boxes; k = k + 1u) {
        let b = params.boxes[k];
        let h = box_contact(b, rel_to_box(gi, b), ri);
        if (h.xi > 0.0) {
            let r = moment_of(ri, vi, wi, inv_ji, h.n, h.xi, mi, ri, ri, zero, zero, 0.0);
                    m = Rolling(m.moment + r.moment, m.c_r + r.c_r);
        }
    }
    let t = forces[i].torque;
    forces[i].torque = vec4<f32>(t.xyz + m.moment, t.w);
    forces[i].damping.y = forces[i].damping.y + m.c_r * inv_ji;
}
