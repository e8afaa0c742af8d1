//! CPU twin of `shaders/dem/contacts.wgsl`: contact forces by per-grain gather.
//!
//! Each pair is evaluated from both sides (equal and opposite by construction), so no
//! grain writes another's force: the shape the GPU needs without float atomics.

use glam::DVec3;
use rayon::prelude::*;

use crate::dem::contact_law::{cundall_strack, normal_damping, normal_force, tangential_stiffness, viscous_friction};
use crate::dem::geometry::{box_contact, Geometry, BOX_ID, MAX_OBSTACLES, SPHERE_ID, WALL_ID};
use crate::dem::grid::{CellBins, Grid};
use crate::dem::params::DemParams;
use super::PARALLEL_MIN;
use crate::dem::state::{ContactSlot, ContactTable, GrainForces, Grains, EMPTY};

/// One contact of grain i (grain 1) with a partner (grain 2), seen from grain i.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Partner id (grain index or a geometry id).
    pub partner: u32,
    /// Unit normal from grain i towards the partner.
    pub n: DVec3,
    /// Overlap xi [m].
    pub xi: f64,
    /// Effective mass m~ [kg].
    pub m_eff: f64,
    /// Effective radius r~ [m].
    pub r_eff: f64,
    /// Rolling lever A_r [m].
    pub a_r: f64,
    /// Velocity of the partner's surface at the contact point [m/s].
    pub u_partner: DVec3,
    /// Partner's angular velocity [rad/s] (zero for fixed geometry).
    pub w_partner: DVec3,
    /// 1 / J of the partner (zero for fixed geometry).
    pub inv_j_partner: f64,
    /// Static friction coefficient of the pair.
    pub mu: f64,
    /// Obstacle body index, if the partner belongs to one.
    pub obstacle: Option<usize>,
}

/// Enumerate the contacts of grain i: grains in the 27 cells around it, then walls, obstacle
/// spheres and boxes, in that order (the GPU kernels use the same order).
pub fn for_each_contact(
    p: &DemParams,
    geom: &Geometry,
    grid: &Grid,
    bins: &CellBins,
    g: &Grains,
    i: usize,
    mut f: impl FnMut(&Contact),
) {
    let xi_pos = g.x[i][0];
    let ri = g.radius[i];
    let mi = g.mass[i];
    bins.for_each_near(grid, xi_pos, |j| {
        if j == i {
            return;
        }
        let d = g.x[j][0] - xi_pos;
        let dist = d.length();
        let rj = g.radius[j];
        let xi = ri + rj - dist;
        if xi <= 0.0 || dist <= 0.0 {
            return;
        }
        let n = d / dist;
        let mj = g.mass[j];
        let w_j = g.w[j][0];
        f(&Contact {
            partner: j as u32,
            n,
            xi,
            m_eff: mi * mj / (mi + mj),
            r_eff: ri * rj / (ri + rj),
            a_r: ri * rj / (ri + rj),
            u_partner: g.x[j][1] / p.dt + w_j.cross(-rj * n),
            w_partner: w_j,
            inv_j_partner: 1.0 / g.inertia[j],
            mu: p.mu_p,
            obstacle: None,
        });
    });
    let fixed = |partner, n, xi, r_eff, mu, obstacle| Contact {
        partner,
        n,
        xi,
        m_eff: mi,
        r_eff,
        a_r: ri,
        u_partner: DVec3::ZERO,
        w_partner: DVec3::ZERO,
        inv_j_partner: 0.0,
        mu,
        obstacle,
    };
    for (k, w) in geom.walls.iter().enumerate() {
        if !w.active {
            continue;
        }
        let dist = w.normal.dot(xi_pos) - w.offset;
        let xi = ri - dist;
        if xi > 0.0 {
            f(&fixed(WALL_ID + k as u32, -w.normal, xi, ri, w.friction, None));
        }
    }
    for (k, s) in geom.spheres.iter().enumerate() {
        let d = s.centre - xi_pos;
        let dist = d.length();
        let xi = ri + s.radius - dist;
        if xi > 0.0 && dist > 0.0 {
            let r_eff = ri * s.radius / (ri + s.radius);
            f(&fixed(SPHERE_ID + k as u32, d / dist, xi, r_eff, s.friction, Some(s.obstacle)));
        }
    }
    for (k, b) in geom.boxes.iter().enumerate() {
        if let Some((xi, n)) = box_contact(b.min, b.max, xi_pos, ri) {
            f(&fixed(BOX_ID + k as u32, n, xi, ri, b.friction, Some(b.obstacle)));
        }
    }
}

/// What one contact does to grain i (grain 1), physics.md 1.1-1.4.
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    /// Force on grain 1 [N].
    pub force: DVec3,
    /// Moment on grain 1 [N m].
    pub moment: DVec3,
    /// Normal force magnitude F_n [N].
    pub f_n: f64,
    /// New tangential spring eps [m].
    pub spring: DVec3,
    /// Normal dashpot coefficient [kg/s] (zero while the clamp holds F_n at zero).
    pub c_n: f64,
    /// Tangential dashpot coefficient [kg/s] (secant while sliding).
    pub c_t: f64,
}

/// Force on grain i from one contact, with the spring read for it (`eps_old`).
pub fn contact_force(p: &DemParams, g: &Grains, i: usize, c: &Contact, eps_old: DVec3) -> ContactForce {
    let ri = g.radius[i];
    let u_i = g.x[i][1] / p.dt + g.w[i][0].cross(ri * c.n);
    let u_rel = c.u_partner - u_i;
    let un = u_rel.dot(c.n);
    let f_n = normal_force(p, c.xi, -un, c.m_eff, c.r_eff);
    let u_t = u_rel - c.n * un;
    let k_t = tangential_stiffness(p, c.xi, c.r_eff);
    let (f_t, spring, c_t) = if p.static_friction {
        cundall_strack(p, eps_old, c.n, u_t, f_n, c.mu, k_t, c.m_eff)
    } else {
        let (f, c_t) = viscous_friction(p, u_t, f_n, c.mu * p.dynamic_ratio, k_t, c.m_eff);
        (f, DVec3::ZERO, c_t)
    };
    ContactForce {
        force: -c.n * f_n + f_t,
        moment: (ri * c.n).cross(f_t),
        f_n,
        spring,
        c_n: normal_damping(p, c.xi, c.m_eff, c.r_eff, f_n),
        c_t,
    }
}

/// Result of the `contacts` pass for one grain.
#[derive(Debug, Clone, Copy, Default)]
struct GrainSum {
    force: DVec3,
    torque: DVec3,
    damping: [f64; 2],
    count: u32,
    overflow: u32,
    obstacle: [DVec3; MAX_OBSTACLES],
}

/// `contacts`: for every grain, gather the forces and moments of all its contacts; with
/// static friction on, read the springs from `table_in` and write `table_out`.
pub fn contacts(
    p: &DemParams,
    geom: &Geometry,
    grid: &Grid,
    bins: &CellBins,
    g: &Grains,
    table_in: &ContactTable,
    table_out: &mut ContactTable,
    out: &mut GrainForces,
) {
    let grain = |i: usize, slots: &mut [ContactSlot]| {
        let mut s = GrainSum::default();
        let inv_m = 1.0 / g.mass[i];
        let r2_over_j = g.radius[i] * g.radius[i] / g.inertia[i];
        let mut stored = 0usize;
        for_each_contact(p, geom, grid, bins, g, i, |c| {
            let eps_old = if p.static_friction { table_in.spring(i, c.partner) } else { DVec3::ZERO };
            let cf = contact_force(p, g, i, c, eps_old);
            let (f, eps) = (cf.force, cf.spring);
            s.force += f;
            s.torque += cf.moment;
            s.damping[0] += cf.c_n.max(cf.c_t) * inv_m;
            s.damping[1] += cf.c_t * r2_over_j;
            s.count += 1;
            if let Some(k) = c.obstacle {
                s.obstacle[k] -= f;
            }
            if p.static_friction {
                if stored < slots.len() {
                    slots[stored] = ContactSlot { partner: c.partner, spring: eps };
                    stored += 1;
                } else {
                    s.overflow += 1;
                }
            }
        });
        for slot in slots.iter_mut().skip(stored) {
            *slot = ContactSlot { partner: EMPTY, spring: DVec3::ZERO };
        }
        s
    };
    let mut sums: Vec<GrainSum> = Vec::with_capacity(g.len());
    let parallel = g.len() >= PARALLEL_MIN;
    match (p.static_friction, parallel) {
        (true, true) => table_out.slots.par_chunks_mut(p.max_contacts).enumerate().map(|(i, sl)| grain(i, sl)).collect_into_vec(&mut sums),
        (true, false) => sums.extend(table_out.slots.chunks_mut(p.max_contacts).enumerate().map(|(i, sl)| grain(i, sl))),
        (false, true) => (0..g.len()).into_par_iter().map(|i| grain(i, &mut [])).collect_into_vec(&mut sums),
        (false, false) => sums.extend((0..g.len()).map(|i| grain(i, &mut []))),
    }
    for (i, s) in sums.iter().enumerate() {
        out.force[i] = s.force;
        out.torque[i] = s.torque;
        out.damping[i] = s.damping;
        out.contacts[i] = s.count;
        out.overflow[i] = s.overflow;
        out.obstacle_force[i * MAX_OBSTACLES..(i + 1) * MAX_OBSTACLES].copy_from_slice(&s.obstacle);
    }
}
