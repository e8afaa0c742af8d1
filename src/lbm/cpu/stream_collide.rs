//! CPU twin of `shaders/lbm/stream_collide.wgsl`: pull streaming with bounce-back, slip
//! and gas reconstruction, excess-mass gathering, the per-node relaxation time, and the
//! BGK collision with Guo forcing (physics.md 2.2-2.5). The interface mass exchange is the
//! pass before it ([`super::surface_exchange`]).

use std::sync::atomic::{AtomicU32, Ordering};

use super::surface_exchange::exchange_share;
use crate::lbm::lattice::{equilibrium_by_pairs, feq_dev, guo_by_pairs, neq_flux_by_pairs, norm_of_flux, opp, regularized_neq_post, C, Q};
use crate::lbm::features::{AllParts, Features, Switches};
use crate::lbm::params::LbmParams;
use crate::lbm::rheology::lattice_pressure;
use crate::lbm::lanes::{Lanes, Real};
use crate::lbm::tiles::{for_each_group, NodeSlice};
use crate::lbm::state::{CellState, Source, Surface, Topology, FRAGMENT_CORE, FRAGMENT_FILL, GAS, INTERFACE, LIQUID, SOLID, TYPE_MASK};

/// What one node needs to read from the previous step.
pub struct StreamInput<'a> {
    /// Post-collision deviations of the previous step.
    pub f: &'a [[f64; Q]],
    /// Cell types (final types of the previous step).
    pub flags: &'a [u32],
    /// Fill and excess mass of the previous step.
    pub surface: &'a [Surface],
    /// The overburden pressure of every node (`overburden` pass), when the rheology reads
    /// it instead of the lattice density.
    pub pressure: Option<&'a [f64]>,
    /// Mark words (free surface only): a liquid cell that is a fragment core sets
    /// [`FRAGMENT_CORE`] in its own word.
    pub mark: Option<&'a [AtomicU32]>,
    /// Fold the interface mass exchange into the streaming (free surface only): each
    /// interface cell adds [`super::surface_exchange::exchanged_mass`] to its mass, summed
    /// in the same order as it streams, instead of the pass `surface_exchange` running
    /// before (the CPU step does; the bits are those of the two passes, which the tests
    /// check). Off: the mass holds the exchange already.
    pub exchange: bool,
    /// Per node, whether it is liquid, away from the faces, with 18 liquid sources
    /// ([`mark_deep`] of `flags`): such nodes stream without looking at their sources'
    /// types (the same result). None: every node's sources are looked at.
    pub deep: Option<&'a [bool]>,
}

/// Mark in `deep` each node of `nodes` that is liquid, lies away from every face and
/// periodic seam, and whose 18 sources are all liquid (a node deep in the material: its
/// streaming reads no gas, no wall and no interface). Types change in few steps (about 2%
/// of the column's), so the CPU step marks them again only after a step that changed one.
pub fn mark_deep(topo: &Topology, flags: &[u32], nodes: &[u32], deep: &mut [bool]) {
    for &n in nodes {
        let n = n as usize;
        let liquid = |s: usize| flags[s] & TYPE_MASK == LIQUID;
        deep[n] = liquid(n) && topo.around(n).upstream_offsets().is_some_and(|off| off[1..].iter().all(|&o| liquid((n as isize + o) as usize)));
    }
}

/// One step of streaming and collision for every liquid and interface node, writing the
/// new post-collision populations, the node state and the obstacle link forces.
///
/// tau: from the non-equilibrium momentum flux of the streamed populations, solved exactly
/// for the Bingham, frictional and Voellmy laws; mu(I) and Smagorinsky take the shear rate
/// with the node's tau of the previous step ([`crate::lbm::rheology::Rheology::relaxation_time_of_flux`]).
/// Visits the active nodes `nodes` only ([`crate::lbm::tiles`]): each node streams on its
/// own ([`pull`]), and [`LANES`] consecutive nodes of the list that all stream collide
/// together ([`collide`], the same operations per node as one at a time).
/// Runs the variant compiled with the parts the scene switches on ([`Features`],
/// [`crate::with_switches`]); [`stream_collide_with`] runs a chosen one.
pub fn stream_collide(p: &LbmParams, topo: &Topology, input: &StreamInput, nodes: &[u32], f_out: &mut [[f64; Q]], cell: &mut [CellState], force: &mut [[f64; 6]]) {
    crate::with_switches!(Features::of(p), stream_collide_with, p, topo, input, nodes, f_out, cell, force)
}

/// [`stream_collide`] compiled with the parts `S`: a part that `S` leaves out must be off in
/// `p` (with [`AllParts`] every part is taken or not at run time, as `p` says).
pub fn stream_collide_with<S: Switches>(p: &LbmParams, topo: &Topology, input: &StreamInput, nodes: &[u32], f_out: &mut [[f64; Q]], cell: &mut [CellState], force: &mut [[f64; 6]]) {
    // the whole lattice in every array the bulk pull reads without a bounds check
    let len = topo.len();
    assert!(input.f.len() == len && input.flags.len() == len && input.surface.len() == len, "stream_collide: arrays of another lattice");
    let out = Out { fo: NodeSlice::new(f_out), c: NodeSlice::new(cell), fl: NodeSlice::new(force) };
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2
        return for_each_group(nodes, LANES, |group| unsafe { stream_group_avx2::<S>(p, topo, input, group, &out) });
    }
    for_each_group(nodes, LANES, |group| stream_group::<S>(p, topo, input, group, &out));
}

/// What [`stream_collide`] writes, at the nodes of its list.
struct Out<'a> {
    fo: NodeSlice<'a, [f64; Q]>,
    c: NodeSlice<'a, CellState>,
    fl: NodeSlice<'a, [f64; 6]>,
}

/// [`stream_group`] compiled for AVX2 (4 lanes in one instruction; the same IEEE
/// operations, so the same bits).
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn stream_group_avx2<S: Switches>(p: &LbmParams, topo: &Topology, input: &StreamInput, group: &[u32], out: &Out) {
    stream_group::<S>(p, topo, input, group, out)
}

/// One group of the list: [`LANES`] nodes that all stream together, else node by node.
#[inline(always)]
fn stream_group<S: Switches>(p: &LbmParams, topo: &Topology, input: &StreamInput, group: &[u32], out: &Out) {
    let Out { fo, c, fl } = out;
    // without a free surface or obstacles every node is liquid
    let streams = |n: u32| !(S::FREE_SURFACE || S::OBSTACLES) || matches!(input.flags[n as usize] & TYPE_MASK, LIQUID | INTERFACE);
    if group.len() == LANES && group.iter().all(|&n| streams(n)) {
        let n: [usize; LANES] = std::array::from_fn(|l| group[l] as usize);
        let mut fd = [Lanes::splat(0.0); Q];
        let mut pulled: [Pulled; LANES] = Default::default();
        let deep = S::FREE_SURFACE && input.deep.is_some_and(|d| n.iter().all(|&n| d[n]));
        if !pull_bulk::<S, LANES>(topo, input, n, deep, &mut fd, &mut pulled) {
            for l in 0..LANES {
                // SAFETY: each node of the list is visited once (NodeSlice)
                pulled[l] = pull::<S, LANES>(p, topo, input, n[l], unsafe { c.at(n[l]) }.u, &mut fd, l);
            }
        }
        // SAFETY: as above
        unsafe { collide::<S, LANES>(p, input, n, &fd, &pulled, n.map(|n| fo.at(n)), n.map(|n| c.at(n)), n.map(|n| fl.at(n))) };
    } else {
        for &n in group {
            // SAFETY: as above
            unsafe { stream_collide_node_with::<S>(p, topo, input, n as usize, fo.at(n as usize), c.at(n as usize), fl.at(n as usize)) };
        }
    }
}

/// Nodes that [`stream_collide`] collides together.
pub const LANES: usize = 4;

/// The work of one node with every part compiled in ([`AllParts`]): the reference of the
/// grouped pass and of its variants (tests).
pub fn stream_collide_node(p: &LbmParams, topo: &Topology, input: &StreamInput, n: usize, fo: &mut [f64; Q], c: &mut CellState, fl: &mut [f64; 6]) {
    stream_collide_node_with::<AllParts>(p, topo, input, n, fo, c, fl)
}

/// [`stream_collide_node`] compiled with the parts `S`.
#[inline(always)]
fn stream_collide_node_with<S: Switches>(p: &LbmParams, topo: &Topology, input: &StreamInput, n: usize, fo: &mut [f64; Q], c: &mut CellState, fl: &mut [f64; 6]) {
    let ty = input.flags[n] & TYPE_MASK;
    if ty == GAS || ty == SOLID {
        return;
    }
    let mut fd = [Lanes::splat(0.0); Q];
    let pulled = [pull::<S, 1>(p, topo, input, n, c.u, &mut fd, 0)];
    collide::<S, 1>(p, input, [n], &fd, &pulled, [fo], [c], [fl]);
}

/// What a liquid or interface node gathers from its neighbours besides the streamed
/// populations: what the free surface and the obstacles need (physics.md 2.4, 2.5).
#[derive(Debug, Clone, Copy, Default)]
pub struct Pulled {
    /// Excess mass handed on by the neighbours [lattice].
    pub excess: f64,
    /// Momentum exchange with obstacle nodes (sum of 2 f_opp c_opp) [lattice].
    pub fx: [f64; 3],
    /// Links to obstacle nodes.
    pub links: u32,
    /// A liquid neighbour other than the node itself.
    pub saw_liquid: bool,
    /// Summed fill of the interface neighbours.
    pub neighbour_fill: f64,
    /// Number of interface neighbours.
    pub interface_links: f64,
    /// Mass exchanged with the liquid and interface neighbours (an interface cell, with
    /// [`StreamInput::exchange`]) [lattice].
    pub dm: f64,
}

/// Pull streaming of node `n` (liquid or interface), with bounce-back at walls and
/// obstacles, specular reflection at slip faces, populations from gas rebuilt from the gas
/// pressure at the node's velocity `u_old` of the last step, and the excess mass of the
/// neighbours (the interface mass exchange is [`super::surface_exchange`]'s). The streamed
/// population deviations go to lane `l` of `fd`.
#[inline(always)]
pub fn pull<S: Switches, const L: usize>(p: &LbmParams, topo: &Topology, input: &StreamInput, n: usize, u_old: [f64; 3], fd_lanes: &mut [Lanes<L>; Q], l: usize) -> Pulled {
    // without a free surface or obstacles every node is liquid, and nothing but the
    // populations is read
    let typed = S::FREE_SURFACE || S::OBSTACLES;
    let here = topo.around(n);
    let own = &input.f[n];
    let mut fd = [0.0; Q];
    let fd = &mut fd;
    let mut excess = 0.0;
    let mut fx = [0.0; 3];
    let mut links = 0;
    let mut saw_liquid = false;
    let mut neighbour_fill = 0.0;
    let mut interface_links = 0.0;
    // the interface mass exchange (surface_exchange's sum, term by term in its order)
    let exchange = S::FREE_SURFACE && input.exchange && input.flags[n] & TYPE_MASK == INTERFACE;
    let fill_self = if exchange { input.surface[n].fill } else { 0.0 };
    let mut dm = 0.0;
    fd[0] = own[0];
    here.each_upstream(topo, #[inline(always)] |i, source| {
        let o = opp(i);
        match source {
            Source::Node(s) => {
                let st = if typed { input.flags[s] & TYPE_MASK } else { LIQUID };
                if exchange && (st == LIQUID || st == INTERFACE) {
                    dm += exchange_share(st, fill_self, input.surface[s].fill) * (input.f[s][i] - own[o]);
                }
                if S::FREE_SURFACE {
                    excess += input.surface[s].massex;
                    saw_liquid |= st == LIQUID && s != n;
                    if st == INTERFACE {
                        neighbour_fill += input.surface[s].fill;
                        interface_links += 1.0;
                    }
                }
                match st {
                    SOLID if S::OBSTACLES => {
                        // half-way bounce-back on an obstacle node; momentum exchange
                        // 2 f_opp(i) c_opp(i) (deviation: the gas pressure is subtracted)
                        fd[i] = own[o];
                        for a in 0..3 {
                            fx[a] += 2.0 * own[o] * C[o][a] as f64;
                        }
                        links += 1;
                    }
                    GAS if S::FREE_SURFACE => {
                        // rebuilt from the gas pressure rho_gas = 1 (physics.md 2.4)
                        fd[i] = feq_dev(i, 1.0, u_old) + feq_dev(o, 1.0, u_old) - own[o];
                    }
                    _ => fd[i] = input.f[s][i],
                }
            }
            Source::Face { out, slip } => {
                let bounce = own[o];
                fd[i] = bounce;
                if slip && p.slip_coefficient > 0.0 {
                    // specular reflection: the mirrored population of the node beside
                    if let Some((s, k)) = here.slip_source(topo, i, out) {
                        let st = if typed { input.flags[s] & TYPE_MASK } else { LIQUID };
                        if st == LIQUID || st == INTERFACE {
                            let sc = p.slip_coefficient;
                            fd[i] = (1.0 - sc) * bounce + sc * input.f[s][k];
                            if exchange {
                                dm += exchange_share(st, fill_self, input.surface[s].fill) * sc * (input.f[s][k] - own[o]);
                            }
                        }
                    }
                }
            }
        }
    });
    for i in 0..Q {
        fd_lanes[i].0[l] = fd[i];
    }
    Pulled { excess, fx, links, saw_liquid, neighbour_fill, interface_links, dm }
}

/// [`pull`] of `L` liquid nodes in the bulk, lane by lane in each direction: when every
/// node lies away from the faces and every source is a liquid or interface node (no
/// bounce-back, no gas), the populations are the sources' and the sums run over the
/// directions in the same order as [`pull`] (a neighbour that is not interface adds 0 to
/// the fill and link sums, which leaves them as they are: they start at +0 and never
/// become -0). Returns false when the nodes are not such, with `fd` and `out` partly
/// written (for [`pull`] to write again). With `deep` (every node deep, [`mark_deep`]) the
/// sources' types are not read: every source is liquid, so the sums of fill and interface
/// links stay 0 and only the excess mass is gathered.
#[inline(always)]
fn pull_bulk<S: Switches, const L: usize>(topo: &Topology, input: &StreamInput, n: [usize; L], deep: bool, fd: &mut [Lanes<L>; Q], out: &mut [Pulled; L]) -> bool {
    let typed = S::FREE_SURFACE || S::OBSTACLES;
    if typed && !deep && n.iter().any(|&n| input.flags[n] & TYPE_MASK != LIQUID) {
        return false;
    }
    let first = topo.around(n[0]);
    let Some(off) = first.upstream_offsets() else { return false };
    // nodes that follow the first along its row share its neighbourhood while they stay
    // one node short of the row's end (the lists hold tile rows of such nodes)
    let along_row = (1..L).all(|l| n[l] == n[0] + l) && first.pos[0] + L < topo.dims[0];
    if !along_row && n[1..].iter().any(|&n| topo.around(n).upstream_offsets().is_none()) {
        return false;
    }
    // every source lies inside the lattice (the nodes are away from the faces, and the
    // arrays hold the whole lattice: checked once per pass in `stream_collide_with`), so the
    // loads below need no check of their own
    let len = topo.len();
    debug_assert!(n.iter().all(|&n| off.iter().all(|&o| (0..len as isize).contains(&(n as isize + o)))));
    let (f, flags, surface) = (input.f.as_ptr(), input.flags.as_ptr(), input.surface.as_ptr());
    if S::FREE_SURFACE && deep {
        let mut excess = [0.0; L];
        fd[0] = Lanes::from_fn(|l| input.f[n[l]][0]);
        for i in 1..Q {
            let s: [usize; L] = std::array::from_fn(|l| (n[l] as isize + off[i]) as usize);
            // SAFETY: every source is inside the lattice (above)
            unsafe {
                for l in 0..L {
                    excess[l] += (*surface.add(s[l])).massex;
                }
                fd[i] = Lanes::from_fn(|l| (*f.add(s[l]))[i]);
            }
        }
        // every source is liquid: a liquid neighbour other than the node itself is any
        // source at a nonzero offset (the same for every node away from the faces)
        let saw_liquid = off[1..].iter().any(|&o| o != 0);
        for l in 0..L {
            out[l] = Pulled { excess: excess[l], saw_liquid, ..Pulled::default() };
        }
        return true;
    }
    let mut fluid = true;
    let mut excess = [0.0; L];
    let mut saw_liquid = [false; L];
    let mut neighbour_fill = [0.0; L];
    let mut interface_links = [0.0; L];
    fd[0] = Lanes::from_fn(|l| input.f[n[l]][0]);
    for i in 1..Q {
        let s: [usize; L] = std::array::from_fn(|l| (n[l] as isize + off[i]) as usize);
        // SAFETY: every source is inside the lattice (above)
        unsafe {
            for l in 0..L {
                let st = if typed { *flags.add(s[l]) & TYPE_MASK } else { LIQUID };
                fluid &= matches!(st, LIQUID | INTERFACE);
                if S::FREE_SURFACE {
                    let sf = &*surface.add(s[l]);
                    excess[l] += sf.massex;
                    saw_liquid[l] |= st == LIQUID && s[l] != n[l];
                    let iface = st == INTERFACE;
                    neighbour_fill[l] += if iface { sf.fill } else { 0.0 };
                    interface_links[l] += if iface { 1.0 } else { 0.0 };
                }
            }
            fd[i] = Lanes::from_fn(|l| (*f.add(s[l]))[i]);
        }
    }
    if !fluid {
        return false;
    }
    for l in 0..L {
        out[l] = Pulled { excess: excess[l], saw_liquid: saw_liquid[l], neighbour_fill: neighbour_fill[l], interface_links: interface_links[l], ..Pulled::default() };
    }
    true
}

/// Collision of `L` nodes that have streamed ([`pull`]): the density, velocity and
/// equilibrium, tau from the rheology (node by node), BGK or the regularised collision with
/// Guo forcing; writes the populations `fo`, the node state `c` and the link forces `fl`.
/// The lanes run the same operations as one node alone ([`crate::lbm::lanes`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn collide<S: Switches, const L: usize>(p: &LbmParams, input: &StreamInput, n: [usize; L], fd: &[Lanes<L>; Q], pulled: &[Pulled; L], fo: [&mut [f64; Q]; L], c: [&mut CellState; L], fl: [&mut [f64; 6]; L]) {
    let ty = n.map(|n| if S::FREE_SURFACE || S::OBSTACLES { input.flags[n] & TYPE_MASK } else { LIQUID });
    let fill_self = n.map(|n| if S::FREE_SURFACE { input.surface[n].fill } else { 1.0 });
    // excess mass handed on by the neighbours goes into the node's mass, never into its
    // populations: an interface cell keeps it, a liquid cell hands it on again in
    // `surface_finalize`, so that it travels through the liquid to the surface without
    // changing any density (the pressure the frictional laws read); an interface cell's
    // mass holds this step's exchange (`surface_exchange` before, or folded in here)
    let mass: [f64; L] = std::array::from_fn(|l| {
        let own = if S::FREE_SURFACE && input.exchange && ty[l] == INTERFACE { c[l].mass + pulled[l].dm } else { c[l].mass };
        own + pulled[l].excess
    });
    if let (true, Some(mark)) = (S::FREE_SURFACE, input.mark) {
        for l in 0..L {
            let q = &pulled[l];
            if ty[l] == LIQUID && !q.saw_liquid && q.neighbour_fill < FRAGMENT_FILL * q.interface_links {
                mark[n[l]].fetch_or(FRAGMENT_CORE, Ordering::Relaxed);
            }
        }
    }
    let k = Lanes::<L>::splat;
    let force_density = if S::BODY_FORCE {
        let mut sum = fd[0];
        for f in &fd[1..] {
            sum += *f;
        }
        let rho_est = k(1.0) + sum;
        // an interface cell feels the force on the fraction `fill` of it (a liquid cell: all)
        let gscale = Lanes::<L>::from_fn(|l| if ty[l] == INTERFACE { fill_self[l].clamp(0.0, 1.0) } else { 1.0 });
        std::array::from_fn(|a| if S::FREE_SURFACE { k(p.gravity[a]) * rho_est * gscale } else { k(p.gravity[a]) * rho_est })
    } else {
        [k(0.0); 3]
    };
    let (rho, u, eq) = equilibrium_by_pairs(fd, force_density);
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    let r = &p.rheology;
    let rheology = S::RHEOLOGY && !r.is_constant();
    let regularized = S::REGULARIZED && p.regularized;
    let pi = if rheology || regularized { neq_flux_by_pairs(fd, &eq) } else { [k(0.0); 6] };
    let tau = if !rheology {
        k(r.newtonian_tau())
    } else {
        let q = norm_of_flux(&pi);
        let pressure = |l: usize| match input.pressure {
            Some(pb) => pb[n[l]],
            None => lattice_pressure(rho.0[l]),
        };
        Lanes(r.relaxation_time_of_flux_lanes(rho.0, pressure, q.0, usq.0, std::array::from_fn(|l| c[l].tau)))
    };
    let tau_b = p.bulk_tau.map(k).unwrap_or(tau);
    let j_neq = force_density.map(|f| k(-0.5) * f);
    let source = S::BODY_FORCE.then(|| guo_by_pairs(tau, u, force_density));
    let keep = k(1.0) - k(1.0) / tau;
    for i in 0..Q {
        let neq_post = if regularized { regularized_neq_post(i, &pi, j_neq, tau, tau_b) } else { keep * (fd[i] - eq[i]) };
        let v = match &source {
            Some(s) => eq[i] + neq_post + s[i],
            None => eq[i] + neq_post,
        };
        for l in 0..L {
            fo[l][i] = v.0[l];
        }
    }
    for (l, (c, fl)) in c.into_iter().zip(fl).enumerate() {
        let q = &pulled[l];
        // a liquid cell of a free surface keeps only the excess it took up (CellState::mass)
        c.mass = match ty[l] {
            LIQUID if p.free_surface => q.excess,
            LIQUID => rho.0[l] + q.excess,
            _ => mass[l],
        };
        c.tau = tau.0[l];
        c.rho = rho.0[l];
        c.u = [u[0].0[l], u[1].0[l], u[2].0[l]];
        if S::OBSTACLES && q.links > 0 {
            // an interface cell holds the fraction `fill` of the material its populations
            // stand for: its links carry that fraction of the momentum exchange
            let w = if ty[l] == INTERFACE { fill_self[l].clamp(0.0, 1.0) } else { 1.0 };
            for a in 0..3 {
                fl[a] = w * q.fx[a];
                fl[3 + a] += w * q.fx[a];
            }
        }
    }
}
