// overburden: the pressure p = |g_z| d of every node for rheology.pressure = "overburden"
// (physics.md 2.3), d the fill of the cells above the node in its column plus half its own;
// a solid node restarts the sum. One column (x, y) per invocation, top to bottom.
// CPU twin: src/lbm/cpu/overburden.rs.

@compute @workgroup_size(64)
fn overburden(@builtin(global_invocation_id) gid: vec3<u32>) {
    let col = node_index(gid);
    let nx = P.dims.x;
    let ny = P.dims.y;
    let nz = P.dims.z;
    if (col >= nx * ny) {
        return;
    }
    let g = max(-P.gravity.z, 0.0);
    let layer = nx * ny;
    var above = 0.0;
    for (var z = i32(nz) - 1; z >= 0; z--) {
        let n = col + u32(z) * layer;
        if (node_type(n) == SOLID) {
            above = 0.0;
            pressure[n] = 0.0;
            continue;
        }
        let fill = clamp(cell[n].y, 0.0, 1.0);
        pressure[n] = g * (above + 0.5 * fill);
        above += fill;
    }
}
