//! Rheologies: the apparent viscosity of each model and the relaxation time it sets per
//! node (physics.md 2.3). All in lattice units; [`Rheology::from_config`] converts the SI
//! parameters once.
//!
//! The pressure of the pressure-dependent laws is, by default, the lattice one,
//! `p = max(0, (rho - rho_0) / 3)` with `rho_0 = 1` (the reference code's density form): the
//! initial state is hydrostatic, so `p` starts as the overburden of the material above a
//! node. With `rheology.pressure = "overburden"` it is the weight of the material above the
//! node instead ([`crate::lbm::cpu::overburden`]), the original text's `rho g h`: at
//! `dt = 2e-6 s` the hydrostatic density signal is 6e-6 and every sound wave of the
//! weakly compressible lattice moves the density form by as much (docs/lbm.md and docs/validation.md).

use crate::config::{RheologyConfig, RheologyModel};
use crate::units::Units;

/// Smallest shear rate used in `sigma / gamma_dot` (lattice units): below it the apparent
/// viscosity is only limited by `tau_max`.
pub const GAMMA_DOT_FLOOR: f64 = 1e-20;

/// The rheology in lattice units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rheology {
    /// Which law.
    pub model: RheologyModel,
    /// Newtonian eta, eta_0 (frictional, mu(I)) or eta_B (Bingham) [lattice].
    pub eta: f64,
    /// Bingham yield stress sigma_y [lattice].
    pub yield_stress: f64,
    /// tan(phi) (frictional, Voellmy).
    pub tan_phi: f64,
    /// Voellmy: |g| / xi (the turbulent stress is rho u^2 |g| / xi) [lattice 1/length].
    pub g_over_xi: f64,
    /// mu(I): mu_s.
    pub mu_s: f64,
    /// mu(I): mu_2.
    pub mu_2: f64,
    /// mu(I): I_0.
    pub i_0: f64,
    /// mu(I): grain diameter d [lattice].
    pub grain_diameter: f64,
    /// mu(I): grain density rho_p [lattice].
    pub grain_density: f64,
    /// Smagorinsky: nu_t = C gamma_dot with C = C_s^2 (0 = off).
    pub smagorinsky: f64,
    /// Shear rate always from the previous step's tau (`rheology.tau_scheme = "previous"`).
    pub previous_tau: bool,
    /// The pressure is the overburden (`rheology.pressure = "overburden"`), not the density.
    pub overburden: bool,
    /// Lower clamp of tau.
    pub tau_min: f64,
    /// Upper clamp of tau.
    pub tau_max: f64,
}

/// `p = max(0, (rho - 1) / 3)`: the lattice pressure above the rest state.
#[inline]
pub fn lattice_pressure(rho: f64) -> f64 {
    ((rho - 1.0) / 3.0).max(0.0)
}

/// mu(I) = mu_s + (mu_2 - mu_s) / (I_0 / I + 1).
#[inline]
pub fn mu_of_inertial_number(mu_s: f64, mu_2: f64, i_0: f64, i: f64) -> f64 {
    mu_s + (mu_2 - mu_s) * i / (i_0 + i)
}

impl Rheology {
    /// Convert the SI parameters of a config.
    pub fn from_config(r: &RheologyConfig, units: &Units, gravity_m_s2: f64, turbulence: bool, tau_min: f64, tau_max: f64) -> Self {
        let eta = match r.model {
            RheologyModel::Bingham => r.plastic_viscosity,
            RheologyModel::Voellmy => 0.0,
            _ => r.viscosity,
        };
        Self {
            model: r.model,
            eta: units.viscosity_to_lattice(eta),
            yield_stress: units.stress_to_lattice(r.yield_stress),
            tan_phi: r.friction_coefficient,
            g_over_xi: if r.voellmy_constant > 0.0 {
                units.acceleration_to_lattice(gravity_m_s2) / units.acceleration_to_lattice(r.voellmy_constant)
            } else {
                0.0
            },
            mu_s: r.mu_s,
            mu_2: r.mu_2,
            i_0: r.i_0,
            grain_diameter: units.length_to_lattice(r.grain_diameter),
            grain_density: units.density_to_lattice(r.grain_density),
            smagorinsky: if turbulence { r.turbulence_constant } else { 0.0 },
            previous_tau: r.tau_scheme == crate::config::TauScheme::Previous,
            overburden: r.pressure == crate::config::PressureModel::Overburden,
            tau_min,
            tau_max,
        }
    }

    /// True when tau is the same at every node and step (Newtonian without turbulence):
    /// no rheology work runs then.
    pub fn is_constant(&self) -> bool {
        self.model == RheologyModel::Newtonian && self.smagorinsky == 0.0
    }

    /// The Newtonian relaxation time tau = 1/2 + 3 eta (clamped).
    pub fn newtonian_tau(&self) -> f64 {
        (0.5 + 3.0 * self.eta).clamp(self.tau_min, self.tau_max)
    }

    /// Apparent dynamic viscosity eta = sigma / gamma_dot of the law (lattice units), at
    /// density `rho`, pressure `p`, shear rate `gamma_dot` and speed squared `u_sq`
    /// (physics.md 2.3 table).
    pub fn apparent_viscosity(&self, rho: f64, p: f64, gamma_dot: f64, u_sq: f64) -> f64 {
        let gd = gamma_dot.max(GAMMA_DOT_FLOOR);
        match self.model {
            RheologyModel::Newtonian => self.eta,
            RheologyModel::Bingham => self.eta + self.yield_stress / gd,
            RheologyModel::Frictional => self.eta + p * self.tan_phi / gd,
            RheologyModel::Voellmy => (p * self.tan_phi + rho * self.g_over_xi * u_sq) / gd,
            RheologyModel::MuI => {
                let i = if p > 0.0 { self.grain_diameter * gd / (p / self.grain_density).sqrt() } else { f64::INFINITY };
                let mu = if i.is_finite() { mu_of_inertial_number(self.mu_s, self.mu_2, self.i_0, i) } else { self.mu_2 };
                self.eta + p * mu / gd
            }
        }
    }

    /// The relaxation time of a node from the norm `q = sqrt(2 Pi:Pi)` of its
    /// non-equilibrium momentum flux `Pi_ab = sum_i c_ia c_ib (f_i - f_i^eq)`.
    ///
    /// In BGK the shear rate and the stress both follow from `q`: gamma_dot = 3 q / (2 rho
    /// tau) and sigma = (1 - 1/(2 tau)) q / 2, so tau enters the shear rate. For the laws of
    /// the form sigma = sigma_0 + eta_0 gamma_dot (Bingham, frictional, Voellmy; sigma_0 from
    /// p and u, not from gamma_dot) the implicit relation is solved exactly:
    ///
    /// ```text
    /// tau = q (1/2 + 3 eta_0 / rho) / (q - 2 sigma_0)   if q > 2 sigma_0, else tau_max
    /// ```
    ///
    /// (no lag, and no oscillation of tau at the yield surface). For mu(I), whose sigma_0
    /// depends on gamma_dot, and with Smagorinsky turbulence, gamma_dot is taken with the
    /// node's tau of the previous step (`tau_prev`). The result is clamped to
    /// [tau_min, tau_max].
    /// `p` is the pressure of the pressure-dependent laws ([`lattice_pressure`] of `rho`, or
    /// the overburden).
    #[inline(always)]
    pub fn relaxation_time_of_flux(&self, rho: f64, p: f64, q: f64, u_sq: f64, tau_prev: f64) -> f64 {
        self.relaxation_time_of_flux_lanes([rho], |_| p, [q], [u_sq], [tau_prev])[0]
    }

    /// [`Rheology::relaxation_time_of_flux`] of `L` nodes at once (that function is this one
    /// with one lane), with the pressure of node `l` given by `pressure(l)`: the exact laws
    /// (Bingham, frictional, Voellmy, Newtonian) lane by lane with selects instead of
    /// branches, so that the divisions of all lanes run together; the same operations in
    /// every lane, so each node gets the same bits in any group. mu(I), Smagorinsky and
    /// `tau_scheme = "previous"` go node by node.
    #[inline(always)]
    pub fn relaxation_time_of_flux_lanes<const L: usize>(&self, rho: [f64; L], pressure: impl Fn(usize) -> f64, q: [f64; L], u_sq: [f64; L], tau_prev: [f64; L]) -> [f64; L] {
        if self.model == RheologyModel::MuI || self.smagorinsky > 0.0 || self.previous_tau {
            // gamma_dot with the previous step's tau
            return std::array::from_fn(|l| self.relaxation_time(rho[l], pressure(l), 1.5 * q[l] / (rho[l] * tau_prev[l]), u_sq[l]));
        }
        let p: [f64; L] = std::array::from_fn(&pressure);
        let (eta0, s0): (f64, [f64; L]) = match self.model {
            RheologyModel::Bingham => (self.eta, [self.yield_stress; L]),
            RheologyModel::Frictional => (self.eta, std::array::from_fn(|l| p[l] * self.tan_phi)),
            RheologyModel::Voellmy => (0.0, std::array::from_fn(|l| p[l] * self.tan_phi + rho[l] * self.g_over_xi * u_sq[l])),
            _ => (self.eta, [0.0; L]),
        };
        let mut tau = [0.0; L];
        for l in 0..L {
            let fluid = 0.5 + 3.0 * eta0 / rho[l];
            let yielded = q[l] * fluid / (q[l] - 2.0 * s0[l]);
            let t = if s0[l] <= 0.0 {
                fluid
            } else if q[l] > 2.0 * s0[l] {
                yielded
            } else {
                self.tau_max
            };
            let t = if t.is_nan() { self.tau_max } else { t };
            tau[l] = t.clamp(self.tau_min, self.tau_max);
        }
        tau
    }

    /// tau = 1/2 + 3 (eta / rho + C gamma_dot), clamped to [tau_min, tau_max].
    pub fn relaxation_time(&self, rho: f64, p: f64, gamma_dot: f64, u_sq: f64) -> f64 {
        let nu = self.apparent_viscosity(rho, p, gamma_dot, u_sq) / rho + self.smagorinsky * gamma_dot;
        let tau = 0.5 + 3.0 * nu;
        if tau.is_nan() {
            return self.tau_max;
        }
        tau.clamp(self.tau_min, self.tau_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base(model: RheologyModel) -> Rheology {
        let c = RheologyConfig { model, ..Default::default() };
        let u = Units { dx: 1.6e-3, dt: 2.0e-6, rho: 1713.0 };
        Rheology::from_config(&c, &u, 9.81, false, 0.500001, 1.8)
    }

    #[test]
    fn clamps_regularise_the_singular_laws() {
        for m in [RheologyModel::Bingham, RheologyModel::Frictional, RheologyModel::Voellmy, RheologyModel::MuI] {
            let r = base(m);
            // at rest under pressure: the stress term diverges, tau sits at tau_max
            assert_eq!(r.relaxation_time(1.001, lattice_pressure(1.001), 0.0, 0.0), 1.8, "{m:?}");
            // huge shear: tau falls to tau_min (plus eta_0)
            let t = r.relaxation_time(1.001, lattice_pressure(1.001), 1e3, 0.0);
            assert!(t < 0.5001, "{m:?}: {t}");
        }
    }

    /// The exact tau reproduces the law: sigma = (1 - 1/(2 tau)) q / 2 equals
    /// sigma_y + eta_B gamma_dot with gamma_dot = 3 q / (2 rho tau).
    #[test]
    fn implicit_bingham_tau_satisfies_the_law() {
        let mut r = base(RheologyModel::Bingham);
        r.tau_max = 1e9;
        let (rho, q) = (1.0, 10.0 * r.yield_stress);
        let tau = r.relaxation_time_of_flux(rho, 0.0, q, 0.0, 0.6);
        let gd = 1.5 * q / (rho * tau);
        let sigma = (1.0 - 0.5 / tau) * q / 2.0;
        assert!((sigma - (r.yield_stress + r.eta * gd)).abs() < 1e-9 * sigma, "{sigma} vs {}", r.yield_stress + r.eta * gd);
        assert_eq!(r.relaxation_time_of_flux(rho, 0.0, 1.9 * r.yield_stress, 0.0, 0.6), 1e9);
    }

    /// Four lanes give each node the tau it gets alone, to the bit, on both sides of the
    /// yield surface, at zero pressure and at NaN.
    #[test]
    fn relaxation_time_in_lanes_is_the_node_function() {
        for m in [RheologyModel::Newtonian, RheologyModel::Bingham, RheologyModel::Frictional, RheologyModel::Voellmy, RheologyModel::MuI] {
            let r = base(m);
            let rho = [1.0, 1.0003, 0.9999, 1.002, 1.0, f64::NAN, 1.0001, 1.05];
            let q = [0.0, 1e-7, 3e-4, 2e-6, 0.2, 1e-5, f64::NAN, 4e-5];
            let u_sq = [0.0, 1e-6, 4e-6, 0.0, 1e-4, 0.0, 1e-8, 2e-3];
            let tau_prev = [0.6, 1.8, 0.5001, 1.0, 0.9, 0.7, 1.2, 0.51];
            for start in [0, 4] {
                let lane = |a: [f64; 8]| -> [f64; 4] { std::array::from_fn(|l| a[start + l]) };
                let pressure = |l: usize| lattice_pressure(rho[start + l]);
                let lanes = r.relaxation_time_of_flux_lanes(lane(rho), pressure, lane(q), lane(u_sq), lane(tau_prev));
                for l in 0..4 {
                    let i = start + l;
                    let one = r.relaxation_time_of_flux(rho[i], lattice_pressure(rho[i]), q[i], u_sq[i], tau_prev[i]);
                    assert_eq!(lanes[l].to_bits(), one.to_bits(), "{m:?}, node {i}: {} vs {one}", lanes[l]);
                }
            }
        }
    }

    #[test]
    fn mu_of_i_limits() {
        assert_eq!(mu_of_inertial_number(0.38, 0.64, 0.279, 0.0), 0.38);
        assert!((mu_of_inertial_number(0.38, 0.64, 0.279, 1e9) - 0.64).abs() < 1e-6);
        assert!((mu_of_inertial_number(0.38, 0.64, 0.279, 0.279) - 0.51).abs() < 1e-12);
    }
}
