// Contact forces by per-grain gather (no float atomics): each thread sums the forces and
// moments of all contacts of its grain; each pair is evaluated from both sides. With
// rolling_on the rolling moment of each contact (physics.md 1.5) is added in the same walk,
// and every force and moment linear in the grain's own velocity adds its coefficient to the
// damping rates of the implicit corrector.
// With static friction on, springs are read from table_in and written to table_out.
// The candidate grains are the grain's neighbour list (list_neighbours.wgsl); those that
// did not fit it count as overflow. Thread 0 zeroes the rebuild's dispatch counts
// (skin.wgsl) and counts the rebuilds in rebuild[12].
// CPU twin: src/dem/cpu/contacts.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> grains: array<Grain>;
@group(0) @binding(2) var<storage, read_write> forces: array<GrainForce>;
@group(0) @binding(3) var<storage, read> neighbours: array<u32>;
@group(0) @binding(4) var<storage, read> table_in: array<ContactSlot>;
@group(0) @binding(5) var<storage, read_write> table_out: array<ContactSlot>;
@group(0) @binding(6) var<storage, read> spheres: array<ObstacleSphere>;
@group(0) @binding(7) var<storage, read_write> obstacle_force: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> rebuild: array<u32>;

var<private> acc_force: vec3<f32>;
var<private> acc_torque: vec3<f32>;
var<private> acc_damping: vec2<f32>;
var<private> acc_count: u32;
var<private> acc_stored: u32;
var<private> acc_overflow: u32;
var<private> acc_known: u32;

// The spring of (i, partner) in grain i's row of the previous step's table, or zero for a new
// contact: the row's slots are scanned up to the first EMPTY one (rows are compact, and a
// partner is in a row once; what follows the first EMPTY slot is left over, see below).
// The slot `hint` (where this contact is about to be stored) holds the pair whenever the
// grain's contacts before it are those of the previous step, so it is read first, and taken
// only where the slots before it are known to be in use (`acc_known`: found at earlier
// lookups of this grain), so that the result is always the scan's. On lavapipe every
// word a shader reads or writes at a per-invocation address costs a loop over the lanes,
// so the words are what this pass keeps few.
fn find_spring(i: u32, partner: u32, hint: u32) -> vec3<f32> {
    let base = i * params.max_contacts;
    if (hint < params.max_contacts && hint <= acc_known) {
        let s = table_in[base + hint];
        if (s.partner == partner) {
            acc_known = max(acc_known, hint + 1u);
            return s.spring;
        }
    }
    for (var k = 0u; k < params.max_contacts; k = k + 1u) {
        let s = table_in[base + k];
        if (s.partner == EMPTY) {
            break;
        }
        acc_known = max(acc_known, k + 1u);
        if (s.partner == partner) {
            return s.spring;
        }
    }
    return vec3<f32>(0.0);
}

// one contact of grain i with a partner whose surface moves at u_partner at the contact
// (w_partner, inv_jp: the partner's angular velocity and 1/J, zero for fixed geometry;
// a_r: the rolling lever)
fn apply_contact(i: u32, ri: f32, inv_m: f32, r2_over_j: f32, vi: vec3<f32>, wi: vec3<f32>, partner: u32, n: vec3<f32>, xi: f32,
                 m_eff: f32, r_eff: f32, u_partner: vec3<f32>, mu: f32, obstacle: u32,
                 w_partner: vec3<f32>, inv_jp: f32, a_r: f32) {
    let u_i = vi + cross(wi, ri * n);
    let u_rel = u_partner - u_i;
    let un = dot(u_rel, n);
    let f_n = normal_force(xi, -un, m_eff, r_eff);
    let u_t = u_rel - n * un;
    let k_t = tangential_stiffness(xi, r_eff);
    var fr: Friction;
    if (params.static_friction != 0u) {
        fr = cundall_strack(find_spring(i, partner, acc_stored), n, u_t, f_n, mu, k_t, m_eff);
        if (acc_stored < params.max_contacts) {
            table_out[i * params.max_contacts + acc_stored] = ContactSlot(fr.spring, partner);
            acc_stored = acc_stored + 1u;
        } else {
            acc_overflow = acc_overflow + 1u;
        }
    } else {
        fr = viscous_friction(u_t, f_n, mu * params.dynamic_ratio, k_t, m_eff);
    }
    let f_t = fr.force;
    let f = -n * f_n + f_t;
    let c_n = normal_damping(xi, m_eff, r_eff, f_n);
    acc_damping = acc_damping + vec2<f32>(max(c_n, fr.c_t) * inv_m, fr.c_t * r2_over_j);
    if (params.rolling_on != 0u) {
        // rolling resistance of the same contact (physics.md 1.5); J_i = r_i^2 / r2_over_j
        let inv_ji = r2_over_j / (ri * ri);
        let rr = rolling_moment(wi - w_partner, f_n, a_r, inv_ji, inv_jp);
        acc_torque = acc_torque + rr.moment;
        acc_damping.y = acc_damping.y + rr.c_r * inv_ji;
    }
    acc_force = acc_force + f;
    acc_torque = acc_torque + cross(ri * n, f_t);
    acc_count = acc_count + 1u;
    if (obstacle < MAX_OBSTACLES) {
        // the grain's own row: no other thread writes it
        let k = i * MAX_OBSTACLES + obstacle;
        obstacle_force[k] = obstacle_force[k] - vec4<f32>(f, 0.0);
    }
}

@compute @workgroup_size(64)
fn contacts(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i == 0u) {
        if (rebuild[3] != 0u) {
            rebuild[12] = rebuild[12] + 1u;
        }
        for (var k = 0u; k < 12u; k = k + 1u) {
            rebuild[k] = 0u;
        }
    }
    if (i >= params.n_grains) {
        return;
    }
    let gi = load_body(i);
    let ri = gi.shape.x;
    let mi = gi.shape.y;
    let vi = gi.v;
    let wi = gi.w;
    acc_force = vec3<f32>(0.0);
    acc_torque = vec3<f32>(0.0);
    acc_damping = vec2<f32>(0.0);
    let inv_m = 1.0 / mi;
    let r2_over_j = ri * ri / gi.shape.z;
    acc_count = 0u;
    acc_stored = 0u;
    acc_overflow = 0u;
    acc_known = 0u;
    if (params.n_spheres + params.n_boxes != 0u) {
        for (var k = 0u; k < MAX_OBSTACLES; k = k + 1u) {
            obstacle_force[i * MAX_OBSTACLES + k] = vec4<f32>(0.0);
        }
    }
    let row = i * (params.max_neighbours + 1u);
    let listed = neighbours[row];
    // The candidates are walked in list order, but each round of the outer loop first skips
    // to the invocation's next touching candidate on positions and radii alone: the contact
    // law below then runs once per touching pair of the invocation (as often as the busiest
    // invocation of a SIMD group needs it), not once per candidate of the list.
    let listed_here = min(listed, params.max_neighbours);
    var k = 0u;
    loop {
        var j = 0u;
        var d = vec3<f32>(0.0);
        var dist = 0.0;
        var xi = 0.0;
        var touching = false;
        for (; k < listed_here; k = k + 1u) {
            j = neighbours[row + 1u + k];
            d = fix_diff(grains[j].pos_lo.xyz, grains[j].pos_hi.xyz, gi.lo, gi.hi);
            dist = length(d);
            xi = ri + grains[j].shape.x - dist;
            if (xi > 0.0 && dist > 0.0) {
                touching = true;
                break;
            }
        }
        if (!touching) { break; }
        k = k + 1u;
        let gj = load_body(j);
        let rj = gj.shape.x;
        let n = d / dist;
        let mj = gj.shape.y;
        let wj = gj.w;
        let u_j = gj.v + cross(wj, -rj * n);
        let r_eff = ri * rj / (ri + rj);
        apply_contact(i, ri, inv_m, r2_over_j, vi, wi, j, n, xi, mi * mj / (mi + mj), r_eff, u_j, params.mu_p, MAX_OBSTACLES,
                      wj, 1.0 / gj.shape.z, r_eff);
    }
    acc_overflow = acc_overflow + (listed - listed_here);
    // the walls: which of them the grain touches, from a loop over the walls that every
    // invocation takes alike (uniform reads of the walls), then their contacts one by one
    // (the overlap computed again there: an array of them would be indexed per invocation)
    var touched = 0u;
    for (var kw = 0u; kw < params.n_walls; kw = kw + 1u) {
        let w = params.walls[kw];
        let xi = ri - dot(vec3<f32>(w.nx, w.ny, w.nz), rel_to_wall(gi, w));
        if (w.enabled != 0u && xi > 0.0) {
            touched = touched | (1u << kw);
        }
    }
    loop {
        if (touched == 0u) { break; }
        let kw = firstTrailingBit(touched);
        touched = touched & (touched - 1u);
        let w = params.walls[kw];
        let nw = vec3<f32>(w.nx, w.ny, w.nz);
        let xi = ri - dot(nw, rel_to_wall(gi, w));
        apply_contact(i, ri, inv_m, r2_over_j, vi, wi, WALL_ID + kw, -nw, xi, mi, ri, vec3<f32>(0.0), w.friction, MAX_OBSTACLES,
                      vec3<f32>(0.0), 0.0, ri);
    }
    for (var k = 0u; k < params.n_spheres; k = k + 1u) {
        let s = spheres[k];
        let d = fix_diff(s.c_lo.xyz, s.c_hi.xyz, gi.lo, gi.hi);
        let dist = length(d);
        let xi = ri + s.radius - dist;
        if (xi > 0.0 && dist > 0.0) {
            apply_contact(i, ri, inv_m, r2_over_j, vi, wi, SPHERE_ID + k, d / dist, xi, mi, ri * s.radius / (ri + s.radius), vec3<f32>(0.0), s.friction, s.obstacle,
                          vec3<f32>(0.0), 0.0, ri);
        }
    }
    for (var k = 0u; k < params.n_boxes; k = k + 1u) {
        let b = params.boxes[k];
        let h = box_contact(b, rel_to_box(gi, b), ri);
        if (h.xi > 0.0) {
            apply_contact(i, ri, inv_m, r2_over_j, vi, wi, BOX_ID + k, h.n, h.xi, mi, ri, vec3<f32>(0.0), b.friction, b.obstacle,
                          vec3<f32>(0.0), 0.0, ri);
        }
    }
    // the row ends with one EMPTY slot where it has room, as on the CPU; the slots after it
    // keep what an earlier step left there and are never read
    if (params.static_friction != 0u && acc_stored < params.max_contacts) {
        table_out[i * params.max_contacts + acc_stored].partner = EMPTY;
    }
    forces[i] = GrainForce(vec4<f32>(acc_force, f32(acc_count)), vec4<f32>(acc_torque, f32(acc_overflow)),
                           vec4<f32>(acc_damping, 0.0, 0.0));
}
