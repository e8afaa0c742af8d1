// Free surface (mass tracking, physics.md 2.4): surface_exchange (before stream_collide),
// surface_mark, surface_convert, surface_finalize. CPU twins:
// src/lbm/cpu/surface_{exchange,mark,convert,finalize}.rs.
// Neighbour loops run over the 18 moving directions; only cells at the surface do work.

// Fill below which an interface cell without a liquid neighbour empties
// (src/lbm/cpu/surface_mark.rs STRAY_FILL).
const STRAY_FILL: f32 = 0.1;

// The neighbour of node n (at p) in direction i: an index offset where no face is crossed
// (inner in common.wgsl), else step_to.
fn neighbour(n: u32, p: vec3<i32>, i: u32) -> i32 {
    if (inner(p)) {
        return i32(n) + dot(dir(i), strides());
    }
    return step_to(p, dir(i));
}

// The node that invocation gid visits when it is an interface cell, else NO_NODE (the
// passes that only interface cells work in).
fn visited_interface(gid: vec3<u32>) -> u32 {
    let n = visited_node_in(gid, LIST_SURFACE);
    if (n >= P.dims.w || node_type(n) != INTERFACE) {
        return NO_NODE;
    }
    return n;
}

// The mass an interface cell exchanges with its liquid and interface neighbours in this
// step, sum_i s_i (f_i(x - c_i) - f_opp(i)(x)) over the last step's post-collision
// populations, added to its mass (s_i: 1 towards liquid, the mean fill towards interface;
// at a slip face the mirrored cell's population times the slip coefficient). It only reads
// populations, both those a node receives and those it sent, which stream_collide
// rewrites in place with one population copy.
@compute @workgroup_size(64)
fn surface_exchange(@builtin(global_invocation_id) gid: vec3<u32>) {
    // the first pass of a step empties the lists the step's surface_finalize fills
    if (P.tiles.w != 0u && node_index(gid) == 0u) {
        next_lists_reset();
    }
    let n = visited_interface(gid);
    if (n == NO_NODE) {
        return;
    }
    let pos = coords(n);
    let fill = cell[n].y;
    var dm = 0.0;
    for (var i = 1u; i < 19u; i++) {
        let o = opposite(i);
        // the source n - c_i = n + c_o, where this node sent f_o
        let s = neighbour(n, pos, o);
        let own_o = f_post(o, n, s);
        if (s >= 0) {
            let su = u32(s);
            let st = node_type(su);
            if (st == LIQUID || st == INTERFACE) {
                let share = select(0.5 * (fill + cell[su].y), 1.0, st == LIQUID);
                dm += share * (f_post(i, su, i32(n)) - own_o);
            }
        } else {
            let code = u32(-1 - s);
            if (SLIP_FACES && (code & 8u) != 0u && P.gravity.w > 0.0) {
                let src = slip_source(pos, dir(i), code);
                if (src.x >= 0) {
                    let su = u32(src.x);
                    let st = node_type(su);
                    if (st == LIQUID || st == INTERFACE) {
                        let share = select(0.5 * (fill + cell[su].y), 1.0, st == LIQUID);
                        dm += share * P.gravity.w * (f_post(u32(src.y), su, -1) - own_o);
                    }
                }
            }
        }
    }
    cell[n].x = cell[n].x + dm;
}

// Mark interface cells that fill or empty; tell the 18 neighbours (atomic OR).
@compute @workgroup_size(64)
fn surface_mark(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = visited_interface(gid);
    if (n == NO_NODE) {
        return;
    }
    let pos = coords(n);
    var has_gas = false;
    var has_fluid = false;
    var has_liquid = false;
    var has_body_liquid = false;
    for (var i = 1u; i < 19u; i++) {
        let s = neighbour(n, pos, i);
        if (s >= 0) {
            let st = node_type(u32(s));
            if (st == GAS) {
                has_gas = true;
            } else if (st == LIQUID) {
                has_fluid = true;
                has_liquid = true;
                if ((marks_of(u32(s)) & FRAGMENT_CORE) == 0u) {
                    has_body_liquid = true;
                }
            } else if (st == INTERFACE && u32(s) != n) {
                has_fluid = true;
            }
        }
    }
    let mass = cell[n].x;
    let rho = 1.0 + rho_u[n].w;
    let k = P.misc.x;
    var m = 0u;
    // full, enclosed, or a full cell of a fragment (src/lbm/cpu/surface_mark.rs)
    let full_fragment = !has_liquid && mass >= (1.0 - k) * rho;
    if (has_fluid && (mass > (1.0 + k) * rho || !has_gas || full_fragment)) {
        m = MARK_FILL;
    } else if (!has_fluid || mass < -k * rho || (!has_liquid && mass < STRAY_FILL * rho) || (has_liquid && !has_body_liquid)) {
        m = MARK_EMPTY;
    } else {
        return;
    }
    mark_add(n, m);
    let near = select(NEAR_EMPTY, NEAR_FILL, m == MARK_FILL);
    for (var i = 1u; i < 19u; i++) {
        let s = neighbour(n, pos, i);
        if (s >= 0) {
            mark_add(u32(s), near);
        }
    }
}

fn empties(word: u32) -> bool {
    return (word & MARK_MASK) == MARK_EMPTY && (word & NEAR_FILL) == 0u;
}

// New cell types into the node bits (NEW_TYPE_SHIFT); gas cells that become interface get
// the equilibrium of their liquid and interface neighbours' mean density and velocity,
// mass 0.
@compute @workgroup_size(64)
fn surface_convert(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = visited_node(gid);
    let N = P.dims.w;
    if (n >= N) {
        return;
    }
    // this node's bits, read once (in this pass only its own invocation changes them)
    let h = node_half(n);
    let ty = h & TYPE_MASK;
    let w = (h >> MARK_SHIFT) & MARK_BITS;
    var next = ty;
    if (ty == INTERFACE) {
        if ((w & MARK_MASK) == MARK_FILL) {
            next = LIQUID;
        } else if (empties(w)) {
            next = GAS;
        }
    } else if (ty == LIQUID && (w & NEAR_EMPTY) != 0u) {
        let pos = coords(n);
        for (var i = 1u; i < 19u; i++) {
            let s = neighbour(n, pos, i);
            if (s >= 0 && empties(marks_of(u32(s)))) {
                next = INTERFACE;
            }
        }
    } else if (ty == GAS && (w & NEAR_FILL) != 0u) {
        next = INTERFACE;
        let pos = coords(n);
        var drho = 0.0;
        var u = vec3<f32>(0.0);
        var tau = 0.0;
        var k = 0.0;
        for (var i = 1u; i < 19u; i++) {
            let s = neighbour(n, pos, i);
            if (s >= 0) {
                let su = u32(s);
                let st = node_type(su);
                if (st == LIQUID || st == INTERFACE) {
                    let ru = rho_u[su];
                    drho += ru.w;
                    u += ru.xyz;
                    tau += cell[su].w;
                    k += 1.0;
                }
            }
        }
        drho /= k;
        u /= k;
        tau /= k;
        // as this step's post-collision populations (in the layout stream_collide wrote)
        f_put_rest(n, feq_dev(W0, vec3<f32>(0.0), drho, u));
        for (var i = 1u; i < 19u; i += 2u) {
            let wi = select(WE, WF, i < 7u);
            f_put_pair(i, n, neighbour(n, pos, i), neighbour(n, pos, i + 1u), feq_dev(wi, vec3<f32>(dir(i)), drho, u), feq_dev(wi, vec3<f32>(dir(i + 1u)), drho, u));
        }
        rho_u[n] = vec4<f32>(u, drho);
        // cell[n].x keeps the mass a lone droplet may have left in this gas cell
        cell[n].w = tau;
    }
    // the others read only the marks and types of this step
    node_flip(n, (((h >> NEW_TYPE_SHIFT) & TYPE_MASK) ^ next) << NEW_TYPE_SHIFT);
}

fn receivers(n: u32, pos: vec3<i32>) -> u32 {
    var k = 0u;
    for (var i = 1u; i < 19u; i++) {
        let s = neighbour(n, pos, i);
        if (s >= 0) {
            let t = new_type(u32(s));
            if (t == LIQUID || t == INTERFACE) {
                k += 1u;
            }
        }
    }
    return k;
}

// Masses of converted cells, excess mass split over the receiving neighbours, new fill;
// clears the marks for the next step, makes the new types current and builds the next
// step's lists of tiles (tiles.wgsl).
@compute @workgroup_size(64)
fn surface_finalize(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let n = visited_node(gid);
    let here = n < P.dims.w;
    var h = 0u;
    if (here) {
        h = node_half(n);
    }
    let old = h & TYPE_MASK;
    let next = (h >> NEW_TYPE_SHIFT) & TYPE_MASK;
    // the next step's lists of tiles (tiles.wgsl; no node: gas)
    if (P.tiles.w != 0u) {
        next_lists_build(gid, lid, next);
    }
    if (!here) {
        return;
    }
    // the new type becomes the type of the next step, the marks are cleared and the excess
    // bit follows the excess (no other invocation of this pass reads this node's type, marks
    // or excess; the neighbours read its new type, which stays)
    let flip = (h & (MARK_BITS << MARK_SHIFT)) | (old ^ next);
    var c = cell[n];
    if (old == GAS && next == GAS) {
        if (c.z != 0.0 || c.y != 0.0) {
            cell[n] = vec4<f32>(c.x, 0.0, 0.0, c.w);
        }
        node_flip(n, flip | (h & EXCESS_BIT));
        return;
    }
    let rho = 1.0 + rho_u[n].w;
    var excess = 0.0;
    // a liquid cell held only the excess it took up (CPU twin): its mass is rho plus that,
    // and a cell that stays liquid hands that on as it is
    let taken = select(0.0, c.x, old == LIQUID);
    if (old == LIQUID) {
        c.x = rho + taken;
    }
    if (old == LIQUID && next == LIQUID) {
        excess = taken;
        c.x = rho;
    } else if (old == INTERFACE && next == LIQUID) {
        // an interface cell that fills hands on what it holds above rho (CPU twin: the reason)
        excess = c.x - rho;
        c.x = rho;
    } else if (old == INTERFACE && next == GAS) {
        excess = c.x;
        c.x = 0.0;
    } else if (next == INTERFACE && old != INTERFACE) {
        // only a cell that just became interface is clamped; one that stays interface keeps
        // its mass until it passes the margin of surface_mark (CPU twin: the reason)
        if (c.x > rho) {
            excess = c.x - rho;
            c.x = rho;
        } else if (c.x < 0.0) {
            excess = c.x;
            c.x = 0.0;
        }
    }
    c.z = 0.0;
    if (excess != 0.0) {
        let k = receivers(n, coords(n));
        if (k > 0u) {
            c.z = excess / f32(k);
        } else {
            c.x += excess;
        }
    }
    if (next == LIQUID) {
        c.y = 1.0;
    } else if (next == INTERFACE) {
        c.y = c.x / rho;
    } else {
        c.y = 0.0;
    }
    cell[n] = c;
    node_flip(n, flip | ((h & EXCESS_BIT) ^ select(0u, EXCESS_BIT, c.z != 0.0)));
}
