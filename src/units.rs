//! SI <-> lattice units of the LBM, in one place (physics.md 2.2).
//!
//! Lattice units: dx = 1, dt = 1, the density of the fluid at rest is 1. With the spacing
//! `dx` [m], the step `dt` [s] and the density `rho` [kg/m^3] of `unitLength`, `unitTime`,
//! `unitDensity`, every quantity converts by the power of dx, dt and rho of its dimension.
//! Nothing outside the LBM core sees lattice units.

/// The three units of a lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    /// Lattice spacing dx [m].
    pub dx: f64,
    /// Time step dt [s].
    pub dt: f64,
    /// Density unit rho [kg/m^3].
    pub rho: f64,
}

/// c_s^2 of D3Q19 in lattice units.
pub const CS2: f64 = 1.0 / 3.0;

impl Units {
    /// Kinematic viscosity: nu_lattice = nu dt / dx^2.
    pub fn kinematic_viscosity_to_lattice(&self, nu_m2_s: f64) -> f64 {
        nu_m2_s * self.dt / (self.dx * self.dx)
    }
    /// Dynamic viscosity eta [Pa s] in lattice units (rho = 1): eta dt / (rho dx^2).
    pub fn viscosity_to_lattice(&self, eta_pa_s: f64) -> f64 {
        eta_pa_s * self.dt / (self.rho * self.dx * self.dx)
    }
    /// Lattice dynamic viscosity back to Pa s.
    pub fn viscosity_to_si(&self, eta: f64) -> f64 {
        eta * self.rho * self.dx * self.dx / self.dt
    }
    /// tau = 1/2 + eta dt / (c_s^2 rho dx^2) of a dynamic viscosity [Pa s].
    pub fn tau_of_viscosity(&self, eta_pa_s: f64) -> f64 {
        0.5 + self.viscosity_to_lattice(eta_pa_s) / CS2
    }
    /// The dynamic viscosity [Pa s] that a relaxation time stands for (at rho = unit).
    pub fn viscosity_of_tau(&self, tau: f64) -> f64 {
        self.viscosity_to_si((tau - 0.5) * CS2)
    }
    /// Acceleration: g_lattice = g dt^2 / dx.
    pub fn acceleration_to_lattice(&self, a_m_s2: f64) -> f64 {
        a_m_s2 * self.dt * self.dt / self.dx
    }
    /// Velocity: u_lattice = u dt / dx.
    pub fn velocity_to_lattice(&self, u_m_s: f64) -> f64 {
        u_m_s * self.dt / self.dx
    }
    /// Lattice velocity to m/s.
    pub fn velocity_to_si(&self, u: f64) -> f64 {
        u * self.dx / self.dt
    }
    /// Stress or pressure [Pa] in lattice units: sigma dt^2 / (rho dx^2).
    pub fn stress_to_lattice(&self, sigma_pa: f64) -> f64 {
        sigma_pa * self.dt * self.dt / (self.rho * self.dx * self.dx)
    }
    /// Lattice pressure or stress to Pa.
    pub fn stress_to_si(&self, p: f64) -> f64 {
        p * self.rho * self.dx * self.dx / (self.dt * self.dt)
    }
    /// Lattice force to N: F rho dx^4 / dt^2.
    pub fn force_to_si(&self, f: f64) -> f64 {
        f * self.rho * self.dx.powi(4) / (self.dt * self.dt)
    }
    /// Lattice density to kg/m^3: rho_lattice rho.
    pub fn density_to_si(&self, rho: f64) -> f64 {
        rho * self.rho
    }
    /// Density [kg/m^3] of a node from its pressure above the gas pressure p [Pa]
    /// (p = (rho - 1) c_s^2 in lattice units): rho (1 + 3 p dt^2 / (rho dx^2)).
    pub fn density_of_pressure(&self, p_pa: f64) -> f64 {
        self.rho + 3.0 * p_pa * (self.dt / self.dx).powi(2)
    }
    /// Lattice mass to kg: m rho dx^3.
    pub fn mass_to_si(&self, m: f64) -> f64 {
        m * self.rho * self.dx.powi(3)
    }
    /// Lattice energy to J: E rho dx^5 / dt^2.
    pub fn energy_to_si(&self, e: f64) -> f64 {
        e * self.rho * self.dx.powi(5) / (self.dt * self.dt)
    }
    /// A rate [1/s] in lattice units: gamma_dot dt.
    pub fn rate_to_lattice(&self, r_per_s: f64) -> f64 {
        r_per_s * self.dt
    }
    /// A length [m] in lattice units.
    pub fn length_to_lattice(&self, l_m: f64) -> f64 {
        l_m / self.dx
    }
    /// A density [kg/m^3] in lattice units.
    pub fn density_to_lattice(&self, rho: f64) -> f64 {
        rho / self.rho
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// physics.md 2.2: the reference run's tau_min, tau_max give eta_min = 0.00073 Pa s and
    /// eta_max = 950.2 Pa s.
    #[test]
    fn reference_viscosity_range() {
        let u = Units { dx: 1.6e-3, dt: 2.0e-6, rho: 1713.0 };
        assert!((u.viscosity_of_tau(0.500001) - 0.00073).abs() < 0.000005);
        assert!((u.viscosity_of_tau(1.8) - 950.2).abs() < 0.1);
        assert!((u.tau_of_viscosity(u.viscosity_of_tau(1.3)) - 1.3).abs() < 1e-12);
        assert!((u.acceleration_to_lattice(9.81) - 2.4525e-8).abs() < 1e-12);
    }
}
