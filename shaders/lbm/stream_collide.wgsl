// stream_collide: pull streaming (bounce-back at walls and obstacles, specular reflection
// at slip faces, populations from gas rebuilt from the gas pressure), excess mass gathered
// from converted neighbours, tau from the rheology, BGK collision with Guo forcing. The
// interface mass exchange is the pass before (surface_exchange in surface.wgsl). The
// populations are read and written through f_post / f_put (shaders/lbm/populations_*.wgsl),
// with one copy or two. CPU twin: src/lbm/cpu/stream_collide.rs.
// The 19 directions are written out (no dynamic indexing of private arrays).

// The parts of the model this pipeline is built with (src/lbm/features.rs, Switches), set
// when the pipeline is made: a part that is off is compiled out. Without a free surface or
// obstacles every node is liquid and only the populations are read.
override FREE_SURFACE: bool = true;
override RHEOLOGY: bool = true;
override BODY_FORCE: bool = true;
override OBSTACLES: bool = true;
override REGULARIZED: bool = true;

var<private> acc_ex: f32;
var<private> acc_force: vec3<f32>;
var<private> acc_links: u32;
var<private> saw_liquid: bool;
var<private> neighbour_fill: f32;
var<private> interface_links: f32;
var<private> self_type: u32;
var<private> self_fill: f32;
var<private> self_u: vec3<f32>;
var<private> self_n: u32;
var<private> self_pos: vec3<i32>;
// the node's neighbours are index offsets (inner in common.wgsl), and the strides
var<private> self_inner: bool;
var<private> self_strides: vec3<i32>;

// The population of direction i (velocity c, weight w, opposite o) arriving at this node
// from s = toward(c_o) (its source n - c, or the code of the face crossed).
fn pull(i: u32, o: u32, w: f32, c: vec3<i32>, s: i32) -> f32 {
    // what this node sent towards its source in the last step (towards s = n + c_o)
    let own_o = f_post(o, self_n, s);
    if (s >= 0) {
        let su = u32(s);
        var st = LIQUID;
        var bits = 0u;
        if (FREE_SURFACE || OBSTACLES) {
            bits = node_half(su);
            st = bits & TYPE_MASK;
        }
        if (FREE_SURFACE) {
            // the words used, not the cell's four (each word read costs on lavapipe), and
            // the excess only where the neighbour holds one
            if ((bits & EXCESS_BIT) != 0u) {
                acc_ex += cell[su].z;
            }
            if (st == LIQUID && su != self_n) {
                saw_liquid = true;
            } else if (st == INTERFACE) {
                neighbour_fill += cell[su].y;
                interface_links += 1.0;
            }
        }
        if (OBSTACLES && st == SOLID) {
            acc_force += 2.0 * own_o * vec3<f32>(-c);
            acc_links += 1u;
            return own_o;
        }
        if (FREE_SURFACE && st == GAS) {
            let cu = dot(vec3<f32>(c), self_u);
            return 2.0 * w * (4.5 * cu * cu - 1.5 * dot(self_u, self_u)) - own_o;
        }
        return f_post(i, su, i32(self_n));
    }
    let code = u32(-1 - s);
    if (SLIP_FACES && (code & 8u) != 0u && P.gravity.w > 0.0) {
        return slip_pull(own_o, c, code);
    }
    return own_o;
}

// Partial slip at a slip face: (1 - s) bounce-back + s the mirrored population of the node
// beside (the reflected velocity has the components of the crossed axes negated).
// (Two population copies only: with one copy the cell beside rewrites that population in
// this pass, and a scene with slip faces keeps two, src/lbm/features.rs.)
fn slip_pull(own_o: f32, c: vec3<i32>, code: u32) -> f32 {
    let sc = P.gravity.w;
    let src = slip_source(self_pos, c, code);
    if (src.x >= 0) {
        let su = u32(src.x);
        var st = LIQUID;
        if (FREE_SURFACE || OBSTACLES) {
            st = node_type(su);
        }
        if (st == LIQUID || st == INTERFACE) {
            let fk = f_post(u32(src.y), su, -1);
            return (1.0 - sc) * own_o + sc * fk;
        }
    }
    return own_o;
}

// The node n + c of this node, or the negative code of the face the step leaves through.
fn toward(c: vec3<i32>) -> i32 {
    if (self_inner) {
        return i32(self_n) + dot(c, self_strides);
    }
    return step_to(self_pos, c);
}

var<private> pi_d: vec3<f32>;
var<private> pi_o: vec3<f32>;
var<private> regularized: bool;
var<private> inv_tau_b: f32;

// One collided population: feq + (1 - 1/tau) fneq + Guo's S_i, with fneq = fd - feq (BGK)
// or rebuilt from Pi (regularised: 9/2 w (c_a c_b - delta_ab / 3) Pi_ab).
fn collide(fd: f32, w: f32, c: vec3<f32>, drho: f32, u: vec3<f32>, inv_tau: f32, fr: vec3<f32>) -> f32 {
    let cu = dot(c, u);
    let eq = w * (drho + (1.0 + drho) * (3.0 * cu + 4.5 * cu * cu - 1.5 * dot(u, u)));
    var s = 0.0;
    if (BODY_FORCE) {
        s = w * (1.0 - 0.5 * inv_tau) * (3.0 * dot(c - u, fr) + 9.0 * cu * dot(c, fr));
    }
    var neq_post = (1.0 - inv_tau) * (fd - eq);
    if (regularized) {
        // deviatoric part relaxed with tau, trace with the bulk time (src/lbm/lattice.rs)
        let qpi = dot(c * c, pi_d) + 2.0 * (c.x * c.y * pi_o.x + c.y * c.z * pi_o.y + c.x * c.z * pi_o.z);
        let t = (pi_d.x + pi_d.y + pi_d.z) / 3.0;
        let c2 = dot(c, c);
        // plus the first moment of the non-equilibrium part, j_neq = -F/2
        neq_post = 4.5 * w * ((1.0 - inv_tau) * (qpi - c2 * t) + (1.0 - inv_tau_b) * (c2 - 1.0) * t) - (1.0 - inv_tau) * 1.5 * w * dot(c, fr);
    }
    return eq + neq_post + s;
}

fn neq(fd: f32, w: f32, c: vec3<f32>, drho: f32, u: vec3<f32>) -> f32 {
    return fd - feq_dev(w, c, drho, u);
}

// tau from the rheology (src/lbm/rheology.rs), with the shear rate gd [lattice].
// p: the pressure of the pressure-dependent laws (lattice density or overburden).
fn relaxation_time(rho: f32, p: f32, gd_in: f32, usq: f32) -> f32 {
    let gd = max(gd_in, 1e-20);
    var eta = P.rheo0.x;
    switch P.model.x {
        case 1u: { eta = P.rheo0.x + P.rheo0.y / gd; }
        case 2u: { eta = P.rheo0.x + p * P.rheo0.z / gd; }
        case 3u: { eta = (p * P.rheo0.z + rho * P.rheo0.w * usq) / gd; }
        case 4u: {
            var mu = P.rheo1.y;
            if (p > 0.0) {
                let inertial = P.rheo1.w * gd / sqrt(p / P.rheo2.x);
                mu = P.rheo1.x + (P.rheo1.y - P.rheo1.x) * inertial / (P.rheo1.z + inertial);
            }
            eta = P.rheo0.x + p * mu / gd;
        }
        default: {}
    }
    let tau = 0.5 + 3.0 * (eta / rho + P.rheo2.y * gd_in);
    return clamp(tau, P.rheo2.z, P.rheo2.w);
}

// tau from the flux norm q = sqrt(2 Pi:Pi): exact for sigma = sigma_0 + eta_0 gamma_dot,
// previous tau for mu(I) and Smagorinsky (src/lbm/rheology.rs relaxation_time_of_flux).
fn relaxation_time_of_flux(rho: f32, p: f32, q: f32, usq: f32, tau_prev: f32) -> f32 {
    if (P.model.x == 4u || P.rheo2.y > 0.0 || P.misc2.z > 0.0) {
        return relaxation_time(rho, p, 1.5 * q / (rho * tau_prev), usq);
    }
    var eta0 = P.rheo0.x;
    var s0 = 0.0;
    if (P.model.x == 1u) {
        s0 = P.rheo0.y;
    } else if (P.model.x == 2u) {
        s0 = p * P.rheo0.z;
    } else if (P.model.x == 3u) {
        eta0 = 0.0;
        s0 = p * P.rheo0.z + rho * P.rheo0.w * usq;
    }
    var tau = P.rheo2.w;
    if (s0 <= 0.0) {
        tau = 0.5 + 3.0 * eta0 / rho;
    } else if (q > 2.0 * s0) {
        tau = q * (0.5 + 3.0 * eta0 / rho) / (q - 2.0 * s0);
    }
    return clamp(tau, P.rheo2.z, P.rheo2.w);
}

@compute @workgroup_size(64)
fn stream_collide(@builtin(global_invocation_id) gid: vec3<u32>) {
    // only liquid and interface cells do work: the tiles that hold them
    let n = visited_node_in(gid, LIST_MATERIAL);
    let N = P.dims.w;
    if (n >= N) {
        return;
    }
    var ty = LIQUID;
    if (FREE_SURFACE || OBSTACLES) {
        ty = node_type(n);
    }
    if (ty == GAS || ty == SOLID) {
        return;
    }
    let cl = cell[n];
    self_n = n;
    self_pos = coords(n);
    self_inner = inner(self_pos);
    self_strides = strides();
    self_type = ty;
    self_fill = cl.y;
    if (FREE_SURFACE) {
        self_u = rho_u[n].xyz;
    }
    acc_ex = 0.0;
    acc_force = vec3<f32>(0.0);
    acc_links = 0u;
    saw_liquid = false;
    neighbour_fill = 0.0;
    interface_links = 0.0;

    let f0 = f_post(0u, n, i32(n));
    // the node n + c_k of each direction (or the code of the face crossed), once for the
    // pull (the source of direction i is n + c_opp(i)) and the put
    let t1 = toward(vec3<i32>(1, 0, 0));
    let t2 = toward(vec3<i32>(-1, 0, 0));
    let t3 = toward(vec3<i32>(0, 1, 0));
    let t4 = toward(vec3<i32>(0, -1, 0));
    let t5 = toward(vec3<i32>(0, 0, 1));
    let t6 = toward(vec3<i32>(0, 0, -1));
    let t7 = toward(vec3<i32>(1, 1, 0));
    let t8 = toward(vec3<i32>(-1, -1, 0));
    let t9 = toward(vec3<i32>(1, -1, 0));
    let t10 = toward(vec3<i32>(-1, 1, 0));
    let t11 = toward(vec3<i32>(0, 1, 1));
    let t12 = toward(vec3<i32>(0, -1, -1));
    let t13 = toward(vec3<i32>(0, 1, -1));
    let t14 = toward(vec3<i32>(0, -1, 1));
    let t15 = toward(vec3<i32>(1, 0, 1));
    let t16 = toward(vec3<i32>(-1, 0, -1));
    let t17 = toward(vec3<i32>(1, 0, -1));
    let t18 = toward(vec3<i32>(-1, 0, 1));
    let f1 = pull(1u, 2u, WF, vec3<i32>(1, 0, 0), t2);
    let f2 = pull(2u, 1u, WF, vec3<i32>(-1, 0, 0), t1);
    let f3 = pull(3u, 4u, WF, vec3<i32>(0, 1, 0), t4);
    let f4 = pull(4u, 3u, WF, vec3<i32>(0, -1, 0), t3);
    let f5 = pull(5u, 6u, WF, vec3<i32>(0, 0, 1), t6);
    let f6 = pull(6u, 5u, WF, vec3<i32>(0, 0, -1), t5);
    let f7 = pull(7u, 8u, WE, vec3<i32>(1, 1, 0), t8);
    let f8 = pull(8u, 7u, WE, vec3<i32>(-1, -1, 0), t7);
    let f9 = pull(9u, 10u, WE, vec3<i32>(1, -1, 0), t10);
    let f10 = pull(10u, 9u, WE, vec3<i32>(-1, 1, 0), t9);
    let f11 = pull(11u, 12u, WE, vec3<i32>(0, 1, 1), t12);
    let f12 = pull(12u, 11u, WE, vec3<i32>(0, -1, -1), t11);
    let f13 = pull(13u, 14u, WE, vec3<i32>(0, 1, -1), t14);
    let f14 = pull(14u, 13u, WE, vec3<i32>(0, -1, 1), t13);
    let f15 = pull(15u, 16u, WE, vec3<i32>(1, 0, 1), t16);
    let f16 = pull(16u, 15u, WE, vec3<i32>(-1, 0, -1), t15);
    let f17 = pull(17u, 18u, WE, vec3<i32>(1, 0, -1), t18);
    let f18 = pull(18u, 17u, WE, vec3<i32>(-1, 0, 1), t17);

    // excess mass of the neighbours goes into the mass, never the populations (CPU twin);
    // an interface cell's mass holds this step's exchange already (surface_exchange)
    let mass = cl.x + acc_ex;
    if (FREE_SURFACE && P.model.z != 0u && ty == LIQUID && !saw_liquid && neighbour_fill < FRAGMENT_FILL * interface_links) {
        // the core of a fragment (src/lbm/state.rs FRAGMENT_CORE)
        mark_add(n, FRAGMENT_CORE);
    }
    let drho = f0 + (f1 + f2) + (f3 + f4) + (f5 + f6) + (f7 + f8) + (f9 + f10) + (f11 + f12) + (f13 + f14) + (f15 + f16) + (f17 + f18);
    let rho = 1.0 + drho;
    var fr = vec3<f32>(0.0);
    if (BODY_FORCE) {
        let gscale = select(1.0, clamp(self_fill, 0.0, 1.0), ty == INTERFACE);
        fr = P.gravity.xyz * rho * gscale;
    }
    let jx = (f1 - f2) + (f7 - f8) + (f9 - f10) + (f15 - f16) + (f17 - f18);
    let jy = (f3 - f4) + (f7 - f8) - (f9 - f10) + (f11 - f12) + (f13 - f14);
    let jz = (f5 - f6) + (f11 - f12) - (f13 - f14) + (f15 - f16) - (f17 - f18);
    let u = (vec3<f32>(jx, jy, jz) + 0.5 * fr) / rho;
    let usq = dot(u, u);

    var tau = P.misc.y;
    regularized = REGULARIZED && P.model.w != 0u;
    let rheology = RHEOLOGY && P.model.y == 0u;
    if (rheology || regularized) {
        // shear rate from the non-equilibrium populations with the previous step's tau
        let n1 = neq(f1, WF, vec3<f32>(1.0, 0.0, 0.0), drho, u);
        let n2 = neq(f2, WF, vec3<f32>(-1.0, 0.0, 0.0), drho, u);
        let n3 = neq(f3, WF, vec3<f32>(0.0, 1.0, 0.0), drho, u);
        let n4 = neq(f4, WF, vec3<f32>(0.0, -1.0, 0.0), drho, u);
        let n5 = neq(f5, WF, vec3<f32>(0.0, 0.0, 1.0), drho, u);
        let n6 = neq(f6, WF, vec3<f32>(0.0, 0.0, -1.0), drho, u);
        let n7 = neq(f7, WE, vec3<f32>(1.0, 1.0, 0.0), drho, u);
        let n8 = neq(f8, WE, vec3<f32>(-1.0, -1.0, 0.0), drho, u);
        let n9 = neq(f9, WE, vec3<f32>(1.0, -1.0, 0.0), drho, u);
        let n10 = neq(f10, WE, vec3<f32>(-1.0, 1.0, 0.0), drho, u);
        let n11 = neq(f11, WE, vec3<f32>(0.0, 1.0, 1.0), drho, u);
        let n12 = neq(f12, WE, vec3<f32>(0.0, -1.0, -1.0), drho, u);
        let n13 = neq(f13, WE, vec3<f32>(0.0, 1.0, -1.0), drho, u);
        let n14 = neq(f14, WE, vec3<f32>(0.0, -1.0, 1.0), drho, u);
        let n15 = neq(f15, WE, vec3<f32>(1.0, 0.0, 1.0), drho, u);
        let n16 = neq(f16, WE, vec3<f32>(-1.0, 0.0, -1.0), drho, u);
        let n17 = neq(f17, WE, vec3<f32>(1.0, 0.0, -1.0), drho, u);
        let n18 = neq(f18, WE, vec3<f32>(-1.0, 0.0, 1.0), drho, u);
        let edges_xy = n7 + n8 + n9 + n10;
        let edges_yz = n11 + n12 + n13 + n14;
        let edges_xz = n15 + n16 + n17 + n18;
        let pxx = n1 + n2 + edges_xy + edges_xz;
        let pyy = n3 + n4 + edges_xy + edges_yz;
        let pzz = n5 + n6 + edges_yz + edges_xz;
        let pxy = (n7 + n8) - (n9 + n10);
        let pyz = (n11 + n12) - (n13 + n14);
        let pxz = (n15 + n16) - (n17 + n18);
        let ss = pxx * pxx + pyy * pyy + pzz * pzz + 2.0 * (pxy * pxy + pyz * pyz + pxz * pxz);
        pi_d = vec3<f32>(pxx, pyy, pzz);
        pi_o = vec3<f32>(pxy, pyz, pxz);
        if (rheology) {
            // the lattice pressure from rho - 1 itself (f32 keeps the 1e-6 signal), or the
            // overburden of the `overburden` pass
            var pr = max(0.0, drho / 3.0);
            if (P.bnd_lo.w != 0u) {
                pr = pressure[n];
            }
            tau = relaxation_time_of_flux(rho, pr, sqrt(2.0 * ss), usq, cl.w);
        }
    }
    let it = 1.0 / tau;
    inv_tau_b = select(it, 1.0 / P.misc2.w, P.misc2.w > 0.0);
    f_put_rest(n, collide(f0, W0, vec3<f32>(0.0, 0.0, 0.0), drho, u, it, fr));
    f_put_pair(1u, n, t1, t2,
        collide(f1, WF, vec3<f32>(1.0, 0.0, 0.0), drho, u, it, fr),
        collide(f2, WF, vec3<f32>(-1.0, 0.0, 0.0), drho, u, it, fr));
    f_put_pair(3u, n, t3, t4,
        collide(f3, WF, vec3<f32>(0.0, 1.0, 0.0), drho, u, it, fr),
        collide(f4, WF, vec3<f32>(0.0, -1.0, 0.0), drho, u, it, fr));
    f_put_pair(5u, n, t5, t6,
        collide(f5, WF, vec3<f32>(0.0, 0.0, 1.0), drho, u, it, fr),
        collide(f6, WF, vec3<f32>(0.0, 0.0, -1.0), drho, u, it, fr));
    f_put_pair(7u, n, t7, t8,
        collide(f7, WE, vec3<f32>(1.0, 1.0, 0.0), drho, u, it, fr),
        collide(f8, WE, vec3<f32>(-1.0, -1.0, 0.0), drho, u, it, fr));
    f_put_pair(9u, n, t9, t10,
        collide(f9, WE, vec3<f32>(1.0, -1.0, 0.0), drho, u, it, fr),
        collide(f10, WE, vec3<f32>(-1.0, 1.0, 0.0), drho, u, it, fr));
    f_put_pair(11u, n, t11, t12,
        collide(f11, WE, vec3<f32>(0.0, 1.0, 1.0), drho, u, it, fr),
        collide(f12, WE, vec3<f32>(0.0, -1.0, -1.0), drho, u, it, fr));
    f_put_pair(13u, n, t13, t14,
        collide(f13, WE, vec3<f32>(0.0, 1.0, -1.0), drho, u, it, fr),
        collide(f14, WE, vec3<f32>(0.0, -1.0, 1.0), drho, u, it, fr));
    f_put_pair(15u, n, t15, t16,
        collide(f15, WE, vec3<f32>(1.0, 0.0, 1.0), drho, u, it, fr),
        collide(f16, WE, vec3<f32>(-1.0, 0.0, -1.0), drho, u, it, fr));
    f_put_pair(17u, n, t17, t18,
        collide(f17, WE, vec3<f32>(1.0, 0.0, -1.0), drho, u, it, fr),
        collide(f18, WE, vec3<f32>(-1.0, 0.0, 1.0), drho, u, it, fr));

    // a liquid cell of a free surface keeps only the excess it took up (src/lbm/state.rs
    // CellState::mass): surface_finalize hands it on without rounding it to the ulp of rho
    cell[n].x = select(mass, select(rho + acc_ex, acc_ex, P.model.z != 0u), ty == LIQUID);
    cell[n].w = tau;
    rho_u[n] = vec4<f32>(u, drho);
    if (OBSTACLES && acc_links > 0u) {
        // links of an interface cell carry the fraction `fill` of the momentum exchange
        let fw = acc_force * select(1.0, clamp(self_fill, 0.0, 1.0), ty == INTERFACE);
        force[n] = vec4<f32>(fw, 0.0);
        force[N + n] = force[N + n] + vec4<f32>(fw, 0.0);
    }
}
