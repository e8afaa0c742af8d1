//! CPU twin of `shaders/lbm/stream_collide.wgsl`: pull streaming with bounce-back, slip
//! and gas reconstruction, interface mass exchange, excess-mass gathering, the per-node
//! relaxation time, and the BGK collision with Guo forcing (physics.md 2.2-2.5).

use std::sync::atomic::{AtomicU32, Ordering};

use crate::lbm::lattice::{equilibrium_by_pairs, feq_dev, guo_by_pairs, neq_flux_by_pairs, norm_of_flux, opp, regularized_neq_post, C, Q};
use crate::lbm::params::LbmParams;
use crate::lbm::rheology::lattice_pressure;
use crate::lbm::tiles::{for_each_node, NodeSlice};
use crate::lbm::state::{reflected, CellState, Source, Surface, Topology, FRAGMENT_CORE, FRAGMENT_FILL, GAS, INTERFACE, LIQUID, SOLID, TYPE_MASK};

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
}

/// One step of streaming and collision for every liquid and interface node, writing the
/// new post-collision populations, the node state and the obstacle link forces.
///
/// tau: from the non-equilibrium momentum flux of the streamed populations, solved exactly
/// for the Bingham, frictional and Voellmy laws; mu(I) and Smagorinsky take the shear rate
/// with the node's tau of the previous step ([`crate::lbm::rheology::Rheology::relaxation_time_of_flux`]).
/// Visits the active nodes `nodes` only ([`crate::lbm::tiles`]).
pub fn stream_collide(p: &LbmParams, topo: &Topology, input: &StreamInput, nodes: &[u32], f_out: &mut [[f64; Q]], cell: &mut [CellState], force: &mut [[f64; 6]]) {
    let (fo, c, fl) = (NodeSlice::new(f_out), NodeSlice::new(cell), NodeSlice::new(force));
    // SAFETY: each node of the list is visited once (NodeSlice)
    for_each_node(nodes, |n| unsafe { stream_collide_node(p, topo, input, n, fo.at(n), c.at(n), fl.at(n)) });
}

/// Weight of the mass exchange of an interface cell with a neighbour of type `st`
/// (physics.md 2.4): 1 for liquid, the mean fill (eps_self + eps_neighbour) / 2 for
/// interface.
#[inline]
fn exchange_share(st: u32, fill_self: f64, fill_neighbour: f64) -> f64 {
    if st == LIQUID {
        1.0
    } else {
        0.5 * (fill_self + fill_neighbour)
    }
}

/// The work of one node (shared by the CPU pass and the tests).
pub fn stream_collide_node(p: &LbmParams, topo: &Topology, input: &StreamInput, n: usize, fo: &mut [f64; Q], c: &mut CellState, fl: &mut [f64; 6]) {
    let ty = input.flags[n] & TYPE_MASK;
    if ty == GAS || ty == SOLID {
        return;
    }
    let here = topo.around(n);
    let own = &input.f[n];
    let fill_self = input.surface[n].fill;
    let mut fd = [0.0; Q];
    let mut dm = 0.0;
    let mut excess = 0.0;
    let mut fx = [0.0; 3];
    let mut links = 0;
    let mut saw_liquid = false;
    let mut neighbour_fill = 0.0;
    let mut interface_links = 0.0;
    let u_old = c.u;
    fd[0] = own[0];
    for i in 1..Q {
        let o = opp(i);
        match here.upstream(topo, i) {
            Source::Node(s) => {
                let st = input.flags[s] & TYPE_MASK;
                excess += input.surface[s].massex;
                saw_liquid |= st == LIQUID && s != n;
                if st == INTERFACE {
                    neighbour_fill += input.surface[s].fill;
                    interface_links += 1.0;
                }
                match st {
                    SOLID => {
                        // half-way bounce-back on an obstacle node; momentum exchange
                        // 2 f_opp(i) c_opp(i) (deviation: the gas pressure is subtracted)
                        fd[i] = own[o];
                        for a in 0..3 {
                            fx[a] += 2.0 * own[o] * C[o][a] as f64;
                        }
                        links += 1;
                    }
                    GAS => {
                        // rebuilt from the gas pressure rho_gas = 1 (physics.md 2.4)
                        fd[i] = feq_dev(i, 1.0, u_old) + feq_dev(o, 1.0, u_old) - own[o];
                    }
                    _ => {
                        fd[i] = input.f[s][i];
                        if ty == INTERFACE {
                            dm += exchange_share(st, fill_self, input.surface[s].fill) * (input.f[s][i] - own[o]);
                        }
                    }
                }
            }
            Source::Face { out, slip } => {
                let bounce = own[o];
                fd[i] = bounce;
                if slip && p.slip_coefficient > 0.0 {
                    // specular reflection: the mirrored population of the node beside
                    let k = reflected(i, out);
                    let mut d = [-C[i][0], -C[i][1], -C[i][2]];
                    for a in 0..3 {
                        if out[a] {
                            d[a] = 0;
                        }
                    }
                    if let Source::Node(s) = here.step(topo, d) {
                        let st = input.flags[s] & TYPE_MASK;
                        if st == LIQUID || st == INTERFACE {
                            let sc = p.slip_coefficient;
                            fd[i] = (1.0 - sc) * bounce + sc * input.f[s][k];
                            if ty == INTERFACE {
                                dm += exchange_share(st, fill_self, input.surface[s].fill) * sc * (input.f[s][k] - own[o]);
                            }
                        }
                    }
                }
            }
        }
    }
    // excess mass handed on by the neighbours goes into the node's mass, never into its
    // populations: an interface cell keeps it, a liquid cell hands it on again in
    // `surface_finalize`, so that it travels through the liquid to the surface without
    // changing any density (the pressure the frictional laws read)
    let mass = c.mass + dm + excess;
    if let Some(mark) = input.mark {
        if ty == LIQUID && !saw_liquid && neighbour_fill < FRAGMENT_FILL * interface_links {
            mark[n].fetch_or(FRAGMENT_CORE, Ordering::Relaxed);
        }
    }
    let gscale = if ty == INTERFACE { fill_self.clamp(0.0, 1.0) } else { 1.0 };
    let rho_est: f64 = 1.0 + fd.iter().sum::<f64>();
    let force_density = [p.gravity[0] * rho_est * gscale, p.gravity[1] * rho_est * gscale, p.gravity[2] * rho_est * gscale];
    let (rho, u, eq) = equilibrium_by_pairs(&fd, force_density);
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    let r = &p.rheology;
    let pi = if r.is_constant() && !p.regularized { [0.0; 6] } else { neq_flux_by_pairs(&fd, &eq) };
    let tau = if r.is_constant() {
        r.newtonian_tau()
    } else {
        let pr = match input.pressure {
            Some(pb) => pb[n],
            None => lattice_pressure(rho),
        };
        r.relaxation_time_of_flux(rho, pr, norm_of_flux(&pi), usq, c.tau)
    };
    let tau_b = p.bulk_tau.unwrap_or(tau);
    let j_neq = force_density.map(|f| -0.5 * f);
    let source = guo_by_pairs(tau, u, force_density);
    let keep = 1.0 - 1.0 / tau;
    for i in 0..Q {
        let neq_post = if p.regularized { regularized_neq_post(i, &pi, j_neq, tau, tau_b) } else { keep * (fd[i] - eq[i]) };
        fo[i] = eq[i] + neq_post + source[i];
    }
    c.mass = if ty == LIQUID { rho + excess } else { mass };
    c.tau = tau;
    c.rho = rho;
    c.u = u;
    if links > 0 {
        // an interface cell holds the fraction `fill` of the material its populations stand
        // for: its links carry that fraction of the momentum exchange
        let w = if ty == INTERFACE { fill_self.clamp(0.0, 1.0) } else { 1.0 };
        for a in 0..3 {
            fl[a] = w * fx[a];
            fl[3 + a] += w * fx[a];
        }
    }
}
