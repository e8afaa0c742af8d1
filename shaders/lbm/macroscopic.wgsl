// macroscopic: output fields in SI units. CPU twin: src/lbm/cpu/macroscopic.rs.
// The fields go into the population copy that the next step writes (free between steps;
// `fields_store` of the population storage): eight values per node, (u [m/s], p [Pa]) and
// (eta [Pa s], fill, type, mass [kg]).

// The excess a node hands on and its receivers take up next step (src/lbm/state.rs node_mass).
fn pending_excess(n: u32, massex: f32) -> f32 {
    if (massex == 0.0) {
        return 0.0;
    }
    let pos = coords(n);
    var k = 0u;
    for (var i = 1u; i < 19u; i++) {
        let s = step_to(pos, dir(i));
        if (s >= 0) {
            let t = node_type(u32(s));
            if (t == LIQUID || t == INTERFACE) {
                k += 1u;
            }
        }
    }
    return massex * f32(k);
}

@compute @workgroup_size(64)
fn macroscopic(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = node_index(gid);
    let N = P.dims.w;
    if (n >= N) {
        return;
    }
    let ty = node_type(n);
    let c = cell[n];
    if (ty == GAS || ty == SOLID) {
        let mass = select(0.0, (c.x + pending_excess(n, c.z)) * P.misc2.y, ty == GAS);
        fields_store(n, vec4<f32>(0.0), vec4<f32>(0.0, 0.0, f32(ty), mass));
        return;
    }
    let ru = rho_u[n];
    let rho = 1.0 + ru.w;
    let own = select(c.x, rho, ty == LIQUID) + pending_excess(n, c.z);
    fields_store(n, vec4<f32>(ru.xyz * P.misc.z, ru.w / 3.0 * P.misc.w), vec4<f32>(rho * (c.w - 0.5) / 3.0 * P.misc2.x, c.y, f32(ty), own * P.misc2.y));
}
