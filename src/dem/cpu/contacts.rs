//! CPU twin of `shaders/dem/contacts.wgsl`: contact forces by per-grain gather, with the
//! rolling moment of each contact (physics.md 1.5) when `rolling_coefficient > 0`.
//!
//! Each pair is evaluated from both sides (equal and opposite by construction), so no
//! grain writes another's force: the shape the GPU needs without float atomics.

use glam::DVec3;
use rayon::prelude::*;

use crate::dem::contact_law::{cundall_strack, normal_force_and_damping, rolling_moment, tangential_stiffness, viscous_friction};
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

/// The contact of grain i (grain 1) with grain j (grain 2), if they overlap.
#[inline]
pub fn grain_contact(p: &DemParams, g: &Grains, i: usize, j: usize) -> Option<Contact> {
    let xi_pos = g.x[i][0];
    let ri = g.radius[i];
    let d = g.x[j][0] - xi_pos;
    let dist2 = d.length_squared();
    let rj = g.radius[j];
    let reach = ri + rj;
    if dist2 >= reach * reach || dist2 <= 0.0 {
        return None;
    }
    let dist = dist2.sqrt();
    let xi = reach - dist;
    let n = d * (1.0 / dist);
    let (mi, mj) = (g.mass[i], g.mass[j]);
    let w_j = g.w[j][0];
    let r_eff = ri * rj / reach;
    Some(Contact {
        partner: j as u32,
        n,
        xi,
        m_eff: mi * mj / (mi + mj),
        r_eff,
        a_r: r_eff,
        u_partner: g.x[j][1] * p.inv_dt + w_j.cross(-rj * n),
        w_partner: w_j,
        inv_j_partner: 1.0 / g.inertia[j],
        mu: p.mu_p,
        obstacle: None,
    })
}

/// Enumerate the contacts of grain i: grains in the 27 cells around it, then walls, obstacle
/// spheres and boxes, in that order (the GPU kernels use the same order).
#[inline]
pub fn for_each_contact(p: &DemParams, geom: &Geometry, grid: &Grid, bins: &CellBins, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    for_each_grain_contact(p, grid, bins, g, i, &mut f);
    for_each_fixed_contact(geom, g, i, f);
}

/// The contacts of grain i with the grains in the 27 cells around it.
#[inline]
pub fn for_each_grain_contact(p: &DemParams, grid: &Grid, bins: &CellBins, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    bins.for_each_near(grid, g.x[i][0], |j| {
        if j != i {
            if let Some(c) = grain_contact(p, g, i, j) {
                f(&c);
            }
        }
    });
}

/// The contacts of grain i with walls, obstacle spheres and boxes, in that order.
#[inline]
pub fn for_each_fixed_contact(geom: &Geometry, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    let xi_pos = g.x[i][0];
    let ri = g.radius[i];
    let mi = g.mass[i];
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
    let u_i = g.x[i][1] * p.inv_dt + g.w[i][0].cross(ri * c.n);
    let u_rel = c.u_partner - u_i;
    let un = u_rel.dot(c.n);
    let (f_n, c_n) = normal_force_and_damping(p, c.xi, -un, c.m_eff, c.r_eff);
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
        c_n,
        c_t,
    }
}

/// Result of the `contacts` pass for one grain.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct GrainSum {
    pub(crate) force: DVec3,
    pub(crate) torque: DVec3,
    pub(crate) damping: [f64; 2],
    pub(crate) count: u32,
    pub(crate) overflow: u32,
    pub(crate) obstacle: [DVec3; MAX_OBSTACLES],
}

/// `contacts`: for every grain, gather the forces and moments of all its contacts (and their
/// rolling moments when c > 0) and the damping rates; with static friction on, read the
/// springs from `table_in` and write `table_out`.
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
    gather_with(p, geom, g, table_in, table_out, out, |_, _| {}, |i, each| for_each_grain_contact(p, grid, bins, g, i, each))
}

/// The sum of grain i's contacts: `pre(i, sum)` first (precomputed pair results), then the
/// grain contacts `partners` enumerates, then walls and obstacles; with static friction on
/// their springs are read from `table_in` and written to `slots` (grain i's slots of the
/// output table), which end with an empty slot where there is room.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gather_grain(
    p: &DemParams,
    geom: &Geometry,
    g: &Grains,
    table_in: &ContactTable,
    i: usize,
    slots: &mut [ContactSlot],
    pre: &impl Fn(usize, &mut GrainSum),
    partners: &impl Fn(usize, &mut dyn FnMut(&Contact)),
) -> GrainSum {
    let rolling_on = p.rolling_on();
    let mut s = GrainSum::default();
    pre(i, &mut s);
    let inv_m = 1.0 / g.mass[i];
    let inv_j = 1.0 / g.inertia[i];
    let r2_over_j = g.radius[i] * g.radius[i] * inv_j;
    let w_i = g.w[i][0];
    let mut stored = 0usize;
    let mut apply = |c: &Contact| {
        let eps_old = if p.static_friction { table_in.spring(i, c.partner) } else { DVec3::ZERO };
        let cf = contact_force(p, g, i, c, eps_old);
        let (f, eps) = (cf.force, cf.spring);
        s.force += f;
        s.torque += cf.moment;
        s.damping[0] += cf.c_n.max(cf.c_t) * inv_m;
        s.damping[1] += cf.c_t * r2_over_j;
        if rolling_on {
            let (m, c_r) = rolling_moment(p, w_i - c.w_partner, cf.f_n, c.a_r, inv_j, c.inv_j_partner);
            s.torque += m;
            s.damping[1] += c_r * inv_j;
        }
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
    };
    partners(i, &mut apply);
    for_each_fixed_contact(geom, g, i, &mut apply);
    // the list ends at the first empty slot (`ContactTable::active`)
    if let Some(slot) = slots.get_mut(stored) {
        *slot = ContactSlot { partner: EMPTY, spring: DVec3::ZERO };
    }
    s
}

/// The per-grain gather of `contacts` ([`gather_grain`] for every grain): `pre(i, sum)`
/// adds precomputed pair results, `partners(i, each)` calls `each` for the grain contacts
/// to evaluate here; walls and obstacles follow. Writes `out` and, with static friction
/// on, `table_out`, without allocating.
pub(crate) fn gather_with(
    p: &DemParams,
    geom: &Geometry,
    g: &Grains,
    table_in: &ContactTable,
    table_out: &mut ContactTable,
    out: &mut GrainForces,
    pre: impl Fn(usize, &mut GrainSum) + Sync,
    partners: impl Fn(usize, &mut dyn FnMut(&Contact)) + Sync,
) {
    // without obstacles their forces stay zero and are not written
    let obstacles = geom.n_obstacles() > 0;
    let write = |(i, ((((force, torque), damping), (count, overflow)), obstacle)): (usize, ((((&mut DVec3, &mut DVec3), &mut [f64; 2]), (&mut u32, &mut u32)), &mut [DVec3])), slots: &mut [ContactSlot]| {
        let s = gather_grain(p, geom, g, table_in, i, slots, &pre, &partners);
        *force = s.force;
        *torque = s.torque;
        *damping = s.damping;
        *count = s.count;
        *overflow = s.overflow;
        if obstacles {
            obstacle.copy_from_slice(&s.obstacle);
        }
    };
    let parallel = g.len() >= PARALLEL_MIN;
    let GrainForces { force, torque, damping, contacts: count, overflow, obstacle_force } = out;
    let mc = table_out.max_contacts;
    if parallel {
        let outs = force.par_iter_mut().zip(torque.par_iter_mut()).zip(damping.par_iter_mut()).zip(count.par_iter_mut().zip(overflow.par_iter_mut())).zip(obstacle_force.par_chunks_mut(MAX_OBSTACLES));
        if p.static_friction {
            outs.enumerate().zip(table_out.slots.par_chunks_mut(mc)).with_min_len(32).for_each(|(o, sl)| write(o, sl));
        } else {
            outs.enumerate().with_min_len(32).for_each(|o| write(o, &mut []));
        }
    } else {
        let outs = force.iter_mut().zip(torque.iter_mut()).zip(damping.iter_mut()).zip(count.iter_mut().zip(overflow.iter_mut())).zip(obstacle_force.chunks_mut(MAX_OBSTACLES));
        if p.static_friction {
            outs.enumerate().zip(table_out.slots.chunks_mut(mc)).for_each(|(o, sl)| write(o, sl));
        } else {
            outs.enumerate().for_each(|o| write(o, &mut []));
        }
    }
}
