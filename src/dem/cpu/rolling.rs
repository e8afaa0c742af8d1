//! CPU twin of `shaders/dem/rolling.wgsl`: rolling-resistance moments (physics.md 1.5).
//! Runs only when `rolling_coefficient > 0`.

use rayon::prelude::*;

use super::contacts::for_each_contact;
use crate::dem::contact_law::{normal_force, rolling_moment};
use crate::dem::geometry::Geometry;
use crate::dem::grid::{CellBins, Grid};
use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};

/// `rolling`: add to each grain's moment the capped constant directional moment of each of
/// its contacts, `M_r = -c F_n A_r w_rel/|w_rel|`, `w_rel = w_i - w_partner`.
pub fn rolling(p: &DemParams, geom: &Geometry, grid: &Grid, bins: &CellBins, g: &Grains, out: &mut GrainForces) {
    let body = |(i, (t, rate)): (usize, (&mut glam::DVec3, &mut [f64; 2]))| {
        let ri = g.radius[i];
        let wi = g.w[i][0];
        let inv_ji = 1.0 / g.inertia[i];
        let u_i_centre = g.x[i][1] / p.dt;
        for_each_contact(p, geom, grid, bins, g, i, |c| {
            let u_i = u_i_centre + wi.cross(ri * c.n);
            let xi_dot = -(c.u_partner - u_i).dot(c.n);
            let f_n = normal_force(p, c.xi, xi_dot, c.m_eff, c.r_eff);
            let (m, c_r) = rolling_moment(p, wi - c.w_partner, f_n, c.a_r, inv_ji, c.inv_j_partner);
            *t += m;
            rate[1] += c_r * inv_ji;
        });
    };
    if g.len() >= super::PARALLEL_MIN {
        out.torque.par_iter_mut().zip(out.damping.par_iter_mut()).enumerate().for_each(body);
    } else {
        out.torque.iter_mut().zip(out.damping.iter_mut()).enumerate().for_each(body);
    }
}
