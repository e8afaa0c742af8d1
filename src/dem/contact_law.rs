//! The contact laws of physics.md sections 1.2-1.5, in f64, shared by every CPU pass.
//! Their f32 twins are in `shaders/dem/common.wgsl` (same names).

use glam::DVec3;

use super::params::{DemParams, NormalLaw};

/// Damping ratio of the linear model from the restitution e (physics.md 1.2):
/// `alpha_n = -ln(e) / sqrt(ln(e)^2 + pi^2)`.
pub fn linear_damping_ratio(e: f64) -> f64 {
    let l = e.ln();
    -l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// Damping ratio of Tsuji's pseudo-Hertz model: `alpha_n = -sqrt(5) ln(e) / sqrt(ln(e)^2 + pi^2)`.
pub fn hertz_damping_ratio(e: f64) -> f64 {
    5f64.sqrt() * linear_damping_ratio(e)
}

/// Contact duration of the linear spring-dashpot: `t_coll = pi / sqrt(omega_0^2 - gamma^2)`
/// with `omega_0 = sqrt(k_n / m~)`, `gamma = alpha_n omega_0`.
pub fn linear_contact_time(k_n: f64, m_eff: f64, alpha_n: f64) -> f64 {
    let w0 = (k_n / m_eff).sqrt();
    let g = alpha_n * w0;
    std::f64::consts::PI / (w0 * w0 - g * g).sqrt()
}

/// Restitution implied by the linear model: `e = exp(-pi gamma / sqrt(omega_0^2 - gamma^2))`.
pub fn linear_restitution(k_n: f64, m_eff: f64, alpha_n: f64) -> f64 {
    let w0 = (k_n / m_eff).sqrt();
    let g = alpha_n * w0;
    (-std::f64::consts::PI * g / (w0 * w0 - g * g).sqrt()).exp()
}

/// Hertz contact time of identical grains at impact speed v:
/// `t_coll = 2.87 (m~^2 / (r~ E*^2 v))^(1/5)`, `E* = E / (2 (1 - nu^2))`.
pub fn hertz_contact_time(young: f64, poisson: f64, m_eff: f64, r_eff: f64, v: f64) -> f64 {
    let e_star = young / (2.0 * (1.0 - poisson * poisson));
    2.87 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2)
}

/// Normal stiffness at overlap xi: constant `k_n` (linear) or
/// `(2/3) E / (1 - nu^2) sqrt(r~ xi)` (Hertz), physics.md 1.2.
#[inline]
pub fn normal_stiffness(p: &DemParams, xi: f64, r_eff: f64) -> f64 {
    match p.normal_law {
        NormalLaw::Linear { k_n } => k_n,
        NormalLaw::Hertz { young, poisson } => (2.0 / 3.0) * young / (1.0 - poisson * poisson) * (r_eff * xi).sqrt(),
    }
}

/// The spring stiffnesses and dashpot coefficients of one contact at its overlap
/// (physics.md 1.2, 1.3): `k_n`, `c_n = 2 alpha_n sqrt(k_n m~)`, `k_t`,
/// `c_t = 2 alpha_t sqrt(k_t m~)`. With the linear law they depend on the pair only (its
/// effective mass), so the pair list computes them once per pair ([`Coefficients::constant`]).
///
/// `repr(C)`: the CPU's pair lanes read its fields three at a time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C)]
pub struct Coefficients {
    /// Normal stiffness k_n [N/m].
    pub k_n: f64,
    /// Normal dashpot coefficient `2 alpha_n sqrt(k_n m~)` [kg/s].
    pub c_n: f64,
    /// Tangential stiffness k_t [N/m].
    pub k_t: f64,
    /// Tangential dashpot coefficient `2 alpha_t sqrt(k_t m~)` [kg/s].
    pub c_t: f64,
}

impl Coefficients {
    /// The coefficients at overlap xi [m] of a pair of effective mass [kg] and radius [m].
    #[inline]
    pub fn at(p: &DemParams, xi: f64, m_eff: f64, r_eff: f64) -> Self {
        let k_n = normal_stiffness(p, xi, r_eff);
        let k_t = tangential_stiffness(p, xi, r_eff);
        Self { k_n, c_n: 2.0 * p.alpha_n * (k_n * m_eff).sqrt(), k_t, c_t: 2.0 * p.alpha_t * (k_t * m_eff).sqrt() }
    }

    /// Whether the coefficients do not depend on the overlap (the linear law): then
    /// `at(p, xi, ..)` is the same for every xi, to the bit.
    #[inline]
    pub fn constant(p: &DemParams) -> bool {
        matches!(p.normal_law, NormalLaw::Linear { .. })
    }
}

/// Normal force magnitude, clamped at zero (a contact never pulls),
/// `F_n = max(0, k_n xi + 2 alpha_n sqrt(k_n m~) xi_dot)`, and the coefficient of its
/// dashpot `2 alpha_n sqrt(k_n m~)` [kg/s], or zero where the clamp holds the force at zero
/// (then the force does not depend on the velocity). The coefficient is summed into the
/// grain's damping rate for the implicit update (`gear::implicit_factor`). WGSL twins:
/// `normal_force` and `normal_damping`.
#[inline]
pub fn normal_force_and_damping(xi: f64, xi_dot: f64, k: &Coefficients) -> (f64, f64) {
    let f_n = k.k_n * xi + k.c_n * xi_dot;
    if f_n > 0.0 {
        (f_n, k.c_n)
    } else {
        (0.0, 0.0)
    }
}

/// Tangential stiffness: `k_t = ratio k_n` (linear) or Mindlin-Tsuji
/// `k_t = 2 sqrt(2) E / ((2 - nu)(1 + nu)) sqrt(r~ xi)` (Hertz), physics.md 1.3.
#[inline]
pub fn tangential_stiffness(p: &DemParams, xi: f64, r_eff: f64) -> f64 {
    match p.normal_law {
        NormalLaw::Linear { k_n } => p.kt_ratio * k_n,
        NormalLaw::Hertz { young, poisson } => {
            2.0 * std::f64::consts::SQRT_2 * young / ((2.0 - poisson) * (1.0 + poisson)) * (r_eff * xi).sqrt()
        }
    }
}

/// Viscous (Haff & Werner) friction, static friction off, on grain 1:
/// `F_t = min(2 alpha_t sqrt(k_t m~) |u_t|, mu F_n) u_t / |u_t|`. Returns the force and its
/// secant dashpot coefficient `|F_t| / |u_t|` [kg/s] (`2 alpha_t sqrt(k_t m~)` below the cap).
#[inline]
pub fn viscous_friction(u_t: DVec3, f_n: f64, mu: f64, k: &Coefficients) -> (DVec3, f64) {
    let c_t = k.c_t;
    let s = u_t.length();
    if s <= 0.0 {
        return (DVec3::ZERO, c_t);
    }
    let mag = (c_t * s).min(mu * f_n);
    (u_t * (mag / s), mag / s)
}

/// Cundall-Strack friction on grain 1 with the contact's spring `eps` (physics.md 1.3).
///
/// `eps` is first rotated into the current tangent plane (normal part removed, length kept),
/// then extended by `u_t dt`. Trial `F* = k_t eps + 2 alpha_t sqrt(k_t m~) u_t`; it sticks if
/// `|F*| <= mu_s F_n`, otherwise it slides with `mu_d F_n F*/|F*|` and the spring is reset to
/// `k_t eps = F_t - damping`. Returns (force on grain 1, new spring, dashpot coefficient):
/// the last is the part of the force linear in the slip velocity, `2 alpha_t sqrt(k_t m~)`
/// while it sticks and that times `mu_d F_n / |F*|` while it slides [kg/s].
#[inline]
pub fn cundall_strack(
    p: &DemParams,
    eps_old: DVec3,
    n: DVec3,
    u_t: DVec3,
    f_n: f64,
    mu_s: f64,
    k: &Coefficients,
) -> (DVec3, DVec3, f64) {
    let (k_t, c_t) = (k.k_t, k.c_t);
    let len2 = eps_old.length_squared();
    let mut eps = eps_old - n * eps_old.dot(n);
    let l2 = eps.length_squared();
    if l2 > 0.0 {
        eps *= (len2 / l2).sqrt();
    }
    eps += u_t * p.dt;
    let damp = u_t * c_t;
    let trial = eps * k_t + damp;
    let tmag = trial.length();
    let limit = mu_s * f_n;
    if tmag <= limit {
        (trial, eps, c_t)
    } else {
        let scale = p.dynamic_ratio * limit / tmag;
        let f = trial * scale;
        (f, (f - damp) / k_t, c_t * scale)
    }
}

/// Fraction of `w_rel` the rolling moment may remove in one step. Near `w_rel = 0` the capped
/// moment is a damper of rate ROLLING_CAP / dt; Gear's 6-value first-order corrector is
/// stable only for rates below 0.075 / dt (`tests/gear.rs`, `gear_first_order_stability_limit`).
/// A cap of 1 (bring `w_rel` to zero in one step) makes the moment flip sign every step and a
/// resting sphere creep; 0.02 leaves room for the rotational damping of the tangential
/// dashpots (checked by `rolling_sphere_decelerates_at_c_g_over_1_4_and_stays_at_rest`).
pub const ROLLING_CAP: f64 = 0.02;

/// Rolling resistance on grain 1 (physics.md 1.5): `M_r = -c F_n A_r w_rel / |w_rel|`,
/// with `w_rel = w1 - w2`, capped so that it can never reverse `w_rel` within one step:
/// `|M_r| <= ROLLING_CAP |w_rel| / (dt (1/J1 + 1/J2))` (`inv_j2 = 0` for walls and obstacles).
/// Returns the moment and its secant damping coefficient `|M_r| / |w_rel|` [N m s] (the
/// grain's rotational damping rate gains that times 1/J1, `gear::implicit_factor`).
#[inline]
pub fn rolling_moment(p: &DemParams, w_rel: DVec3, f_n: f64, a_r: f64, inv_j1: f64, inv_j2: f64) -> (DVec3, f64) {
    let s = w_rel.length();
    if s <= 0.0 || f_n <= 0.0 {
        return (DVec3::ZERO, 0.0);
    }
    let cap = ROLLING_CAP * s / (p.dt * (inv_j1 + inv_j2));
    let mag = (p.rolling_coefficient * f_n * a_r).min(cap);
    (-w_rel * (mag / s), mag / s)
}
