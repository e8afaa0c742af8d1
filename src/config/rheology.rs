//! `[rheology]`: the apparent viscosity law of the LBM (physics.md 2.3).

#[allow(unused_imports)]
use super::*;

/// Rheology model (`rheologyModel`), physics.md 2.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RheologyModel {
    /// eta = `viscosity` (NEWTONIAN).
    Newtonian,
    /// eta = eta_B + sigma_y / gamma_dot (BINGHAM).
    Bingham,
    /// eta = eta_0 + p tan(phi) / gamma_dot (FRICTIONAL).
    Frictional,
    /// eta = (p tan(phi) + rho g u^2 / xi) / gamma_dot (VOELLMY).
    Voellmy,
    /// eta = eta_0 + p mu(I) / gamma_dot (mu(I), Jop et al.).
    MuI,
}

/// Parameters of the rheology, SI units (physics.md 2.3, original keys in the README).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RheologyConfig {
    /// `rheologyModel`.
    pub model: RheologyModel,
    /// `initVisc`: Newtonian viscosity, or eta_0 of the frictional and mu(I) laws [Pa s].
    pub viscosity: f64,
    /// `plasticVisc`: Bingham plastic viscosity eta_B [Pa s].
    pub plastic_viscosity: f64,
    /// `yieldStress`: Bingham yield stress sigma_y [Pa].
    pub yield_stress: f64,
    /// `frictionCoefFluid`: tan(phi) of the frictional and Voellmy laws.
    pub friction_coefficient: f64,
    /// `voellmyConstant`: Voellmy's turbulence coefficient xi [m/s^2].
    pub voellmy_constant: f64,
    /// mu(I): static friction coefficient mu_s.
    pub mu_s: f64,
    /// mu(I): limiting friction coefficient mu_2.
    pub mu_2: f64,
    /// mu(I): inertial number scale I_0.
    pub i_0: f64,
    /// mu(I): grain diameter d [m].
    pub grain_diameter: f64,
    /// mu(I): grain density rho_p [kg/m^3].
    pub grain_density: f64,
    /// `turbConst`: Smagorinsky constant C = C_s^2 (with `solvers.turbulence`).
    pub turbulence_constant: f64,
    /// How tau enters the shear rate (physics.md 2.3): `exact` solves the implicit relation
    /// for the Bingham, frictional and Voellmy laws; `previous` takes the shear rate with
    /// the node's tau of the previous step for every law.
    pub tau_scheme: TauScheme,
    /// Where the pressure of the pressure-dependent laws (frictional, Voellmy, mu(I)) comes
    /// from: `density`, the lattice density as in the reference code (physics.md 2.3), or
    /// `overburden`, the weight of the material above the node (rho g depth, the original
    /// text's form).
    pub pressure: PressureModel,
}

/// The pressure the frictional, Voellmy and mu(I) laws read (physics.md 2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureModel {
    /// p = max(0, (rho - rho_0) / 3) from the lattice density (the reference code).
    Density,
    /// p = rho_0 |g| d: d the fill summed over the cells above the node in its column along
    /// gravity (with half the node's own fill); immune to the sound waves that the lattice
    /// density carries.
    Overburden,
}

/// How the relaxation time of a node is found from its non-equilibrium flux.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TauScheme {
    /// Solve tau = q (1/2 + 3 eta_0 / rho) / (q - 2 sigma_0) where the law allows it.
    Exact,
    /// gamma_dot = 3 q / (2 rho tau_previous), then tau of the law.
    Previous,
}

impl Default for RheologyConfig {
    fn default() -> Self {
        Self {
            model: RheologyModel::Frictional,
            viscosity: 0.001,
            plastic_viscosity: 0.01,
            yield_stress: 225.0,
            friction_coefficient: 0.35,
            voellmy_constant: 50.0,
            mu_s: 0.38,
            mu_2: 0.64,
            i_0: 0.279,
            grain_diameter: 2.0e-3,
            grain_density: 3750.0,
            turbulence_constant: 0.0256,
            tau_scheme: TauScheme::Exact,
            pressure: PressureModel::Density,
        }
    }
}
