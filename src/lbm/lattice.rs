//! The D3Q19 lattice (physics.md 2.1): velocities, weights, equilibrium, Guo's forcing and
//! the strain rate from the non-equilibrium populations. Populations are stored as
//! deviations from the weights, `fd_i = f_i - w_i` (physics.md 2.2 on f32), so every
//! function here takes and returns deviations; `rho - 1` is their sum.

use super::lanes::Real;

/// Number of directions.
pub const Q: usize = 19;

/// Velocities c_i, zero-based: rest, the 6 faces, the 12 edges (pairs i, i+1 opposite).
pub const C: [[i32; 3]; Q] = [
    [0, 0, 0],
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
    [1, 1, 0],
    [-1, -1, 0],
    [1, -1, 0],
    [-1, 1, 0],
    [0, 1, 1],
    [0, -1, -1],
    [0, 1, -1],
    [0, -1, 1],
    [1, 0, 1],
    [-1, 0, -1],
    [1, 0, -1],
    [-1, 0, 1],
];

/// The velocities as f64 (the same numbers as [`C`], without a conversion in the loops).
pub const CF: [[f64; 3]; Q] = {
    let mut t = [[0.0; 3]; Q];
    let mut i = 0;
    while i < Q {
        t[i] = [C[i][0] as f64, C[i][1] as f64, C[i][2] as f64];
        i += 1;
    }
    t
};

/// Weights w_i: 1/3 rest, 1/18 faces, 1/36 edges.
pub const W: [f64; Q] = [
    1.0 / 3.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
];

/// Index of the opposite direction: c_opp(i) = -c_i.
pub const fn opp(i: usize) -> usize {
    if i == 0 {
        0
    } else if i % 2 == 1 {
        i + 1
    } else {
        i - 1
    }
}

/// c_i . u
#[inline]
pub fn cu(i: usize, u: [f64; 3]) -> f64 {
    CF[i][0] * u[0] + CF[i][1] * u[1] + CF[i][2] * u[2]
}

/// Equilibrium deviation f_i^eq - w_i = w_i [(rho - 1) + rho (3 c.u + 9/2 (c.u)^2 - 3/2 u.u)].
#[inline]
pub fn feq_dev(i: usize, rho: f64, u: [f64; 3]) -> f64 {
    let c = cu(i, u);
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    W[i] * ((rho - 1.0) + rho * (3.0 * c + 4.5 * c * c - 1.5 * usq))
}

/// Guo's forcing term S_i = w_i (1 - 1/(2 tau)) [3 (c_i - u) + 9 (c_i.u) c_i] . F
/// (physics.md 2.2, with the factor 9 of the corrected text).
#[inline]
pub fn guo_source(i: usize, tau: f64, u: [f64; 3], f: [f64; 3]) -> f64 {
    let c = cu(i, u);
    let mut s = 0.0;
    for a in 0..3 {
        let ca = CF[i][a];
        s += (3.0 * (ca - u[a]) + 9.0 * c * ca) * f[a];
    }
    W[i] * (1.0 - 0.5 / tau) * s
}

/// Density and velocity of deviations `fd` under a body force density `force`:
/// rho = 1 + sum fd_i, rho u = sum fd_i c_i + F / 2.
#[inline]
pub fn moments(fd: &[f64; Q], force: [f64; 3]) -> (f64, [f64; 3]) {
    let mut rho = 1.0;
    let mut j = [0.5 * force[0], 0.5 * force[1], 0.5 * force[2]];
    for i in 0..Q {
        rho += fd[i];
        for a in 0..3 {
            j[a] += fd[i] * CF[i][a];
        }
    }
    (rho, [j[0] / rho, j[1] / rho, j[2] / rho])
}

/// The non-equilibrium momentum flux Pi_ab = sum_i c_ia c_ib (f_i - f_i^eq), as
/// (xx, yy, zz, xy, yz, xz).
pub fn neq_flux(fd: &[f64; Q], rho: f64, u: [f64; 3]) -> [f64; 6] {
    let mut p = [0.0; 6];
    for i in 1..Q {
        let n = fd[i] - feq_dev(i, rho, u);
        let c = CF[i];
        p[0] += n * (c[0] * c[0]);
        p[1] += n * (c[1] * c[1]);
        p[2] += n * (c[2] * c[2]);
        p[3] += n * (c[0] * c[1]);
        p[4] += n * (c[1] * c[2]);
        p[5] += n * (c[0] * c[2]);
    }
    p
}

/// Density, velocity and equilibrium of a node, computed by pairs of opposite directions
/// (the shape of the kernels): rho - 1 = sum fd_i, rho u = sum_pairs c_i (fd_i - fd_opp) + F/2,
/// and for a pair feq = w (base + 9/2 rho (c.u)^2) +- 3 w rho c.u with
/// base = (rho - 1) - 3/2 rho u.u (the terms of [`feq_dev`] even and odd in c_i).
/// Generic over [`Real`]: one node (`f64`) or several ([`super::lanes::Lanes`]).
#[inline(always)]
pub fn equilibrium_by_pairs<T: Real>(fd: &[T; Q], force: [T; 3]) -> (T, [T; 3], [T; Q]) {
    let s = T::splat;
    let mut drho = fd[0];
    let mut j = [s(0.5) * force[0], s(0.5) * force[1], s(0.5) * force[2]];
    each_pair!(I, {
        drho += fd[I] + fd[I + 1];
        let d = fd[I] - fd[I + 1];
        for a in 0..3 {
            j[a] = add_times(j[a], CF[I][a], d);
        }
    });
    let rho = s(1.0) + drho;
    let u = [j[0] / rho, j[1] / rho, j[2] / rho];
    let base = drho - s(1.5) * rho * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    let mut eq = [s(0.0); Q];
    eq[0] = s(W[0]) * base;
    each_pair!(I, {
        let cu = cu_of(I, u);
        let even = s(W[I]) * (base + s(4.5) * rho * cu * cu);
        let odd = s(3.0) * s(W[I]) * rho * cu;
        eq[I] = even + odd;
        eq[I + 1] = even - odd;
    });
    (rho, u, eq)
}

/// `each_pair!(I, { ... })` runs the block once for each pair of opposite directions, with
/// `I` the first of the pair as a constant (`each_pair!(I, O, { ... })` also binds its
/// opposite `O = I + 1`): the velocity components in the block are constants, so
/// [`add_times`] and [`cu_of`] fold and every direction is written out.
macro_rules! each_pair {
    ($i:ident, $body:block) => {
        $crate::lbm::lattice::each_pair!($i, _OPPOSITE, $body)
    };
    ($i:ident, $o:ident, $body:block) => {
        $crate::lbm::lattice::each_pair!(@ $i, $o, $body, 1, 3, 5, 7, 9, 11, 13, 15, 17)
    };
    (@ $i:ident, $o:ident, $body:block, $($v:literal),*) => {
        $({
            const $i: usize = $v;
            #[allow(dead_code)]
            const $o: usize = $v + 1;
            $body
        })*
    };
}
pub(crate) use each_pair;

/// `acc + c v` for a lattice number c in {-1, 0, 1} (a constant where it is called):
/// `acc + v`, `acc - v` or `acc`, the same value as the product and sum for finite v
/// (up to the sign of an exact zero), without the multiplication.
#[inline(always)]
pub(crate) fn add_times<T: Real>(acc: T, c: f64, v: T) -> T {
    if c == 1.0 {
        acc + v
    } else if c == -1.0 {
        acc - v
    } else if c == 0.0 {
        acc
    } else {
        acc + T::splat(c) * v
    }
}

/// c_i . u of any [`Real`] ([`cu`]), the zero components left out.
#[inline(always)]
pub(crate) fn cu_of<T: Real>(i: usize, u: [T; 3]) -> T {
    let c = CF[i];
    let first = (0..3).find(|&a| c[a] != 0.0).expect("a moving direction");
    let mut s = if c[first] == 1.0 { u[first] } else if c[first] == -1.0 { -u[first] } else { T::splat(c[first]) * u[first] };
    for a in first + 1..3 {
        s = add_times(s, c[a], u[a]);
    }
    s
}

/// [`neq_flux`] by pairs, from the equilibrium at hand: c_a c_b is the same for both
/// directions of a pair.
#[inline(always)]
pub fn neq_flux_by_pairs<T: Real>(fd: &[T; Q], eq: &[T; Q]) -> [T; 6] {
    let k = T::splat;
    let mut p = [k(0.0); 6];
    each_pair!(I, {
        let s = (fd[I] - eq[I]) + (fd[I + 1] - eq[I + 1]);
        let c = CF[I];
        p[0] = add_times(p[0], c[0] * c[0], s);
        p[1] = add_times(p[1], c[1] * c[1], s);
        p[2] = add_times(p[2], c[2] * c[2], s);
        p[3] = add_times(p[3], c[0] * c[1], s);
        p[4] = add_times(p[4], c[1] * c[2], s);
        p[5] = add_times(p[5], c[0] * c[2], s);
    });
    p
}

/// Guo's forcing terms of all directions ([`guo_source`]) by pairs: for a pair,
/// w (1 - 1/(2 tau)) [(9 (c.u)(c.F) - 3 u.F) +- 3 c.F].
#[inline(always)]
pub fn guo_by_pairs<T: Real>(tau: T, u: [T; 3], f: [T; 3]) -> [T; Q] {
    let k = T::splat;
    let g = k(1.0) - k(0.5) / tau;
    let uf = u[0] * f[0] + u[1] * f[1] + u[2] * f[2];
    let mut s = [k(0.0); Q];
    s[0] = k(W[0]) * g * (k(-3.0) * uf);
    each_pair!(I, {
        let cf = cu_of(I, f);
        let cu = cu_of(I, u);
        let even = k(W[I]) * g * (k(9.0) * cu * cf - k(3.0) * uf);
        let odd = k(3.0) * k(W[I]) * g * cf;
        s[I] = even + odd;
        s[I + 1] = even - odd;
    });
    s
}

/// c_i c_i : Pi for a flux (xx, yy, zz, xy, yz, xz).
#[inline(always)]
fn cc_contract<T: Real>(i: usize, pi: &[T; 6]) -> T {
    let c = CF[i];
    let k = T::splat;
    k(c[0] * c[0]) * pi[0] + k(c[1] * c[1]) * pi[1] + k(c[2] * c[2]) * pi[2] + k(2.0) * (k(c[0] * c[1]) * pi[3] + k(c[1] * c[2]) * pi[4] + k(c[0] * c[2]) * pi[5])
}

/// The regularised non-equilibrium population of direction i rebuilt from Pi:
/// f_i^neq = 9/2 w_i (c_ia c_ib - delta_ab / 3) Pi_ab.
#[inline]
pub fn regularized_neq(i: usize, pi: &[f64; 6]) -> f64 {
    4.5 * W[i] * (cc_contract(i, pi) - (pi[0] + pi[1] + pi[2]) / 3.0)
}

/// The post-collision regularised non-equilibrium population: the deviatoric part of Pi
/// relaxed with tau, its trace with the bulk relaxation time tau_b:
/// 9/2 w_i [(1 - 1/tau) (c_i c_i : Pi - |c_i|^2 T) + (1 - 1/tau_b) (|c_i|^2 - 1) T],
/// T = tr(Pi) / 3, plus the first-moment part (1 - 1/tau) 3 w_i c_i . j_neq: under a body
/// force the non-equilibrium momentum is j_neq = sum (f - f_eq) c = -F/2, and dropping it
/// (as the second-order projection alone does) changes the force by (tau - 1) / (2 tau).
/// With tau_b = tau and j_neq = 0 this is (1 - 1/tau) [`regularized_neq`].
#[inline(always)]
pub fn regularized_neq_post<T: Real>(i: usize, pi: &[T; 6], j_neq: [T; 3], tau: T, tau_b: T) -> T {
    let c = CF[i];
    let k = T::splat;
    let qpi = cc_contract(i, pi);
    let t = (pi[0] + pi[1] + pi[2]) / k(3.0);
    let c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let cj = k(c[0]) * j_neq[0] + k(c[1]) * j_neq[1] + k(c[2]) * j_neq[2];
    k(4.5 * W[i]) * ((k(1.0) - k(1.0) / tau) * (qpi - k(c2) * t) + (k(1.0) - k(1.0) / tau_b) * k(c2 - 1.0) * t) + (k(1.0) - k(1.0) / tau) * k(3.0) * k(W[i]) * cj
}

/// q = sqrt(2 Pi:Pi) of a flux (xx, yy, zz, xy, yz, xz) ([`neq_flux`]); the shear rate
/// is gamma_dot = 3 q / (2 rho tau) (physics.md 2.3: S_ab = -(3 / (2 rho tau)) Pi_ab,
/// gamma_dot = sqrt(2 S:S)).
#[inline(always)]
pub fn norm_of_flux<T: Real>(p: &[T; 6]) -> T {
    let ss = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) + T::splat(2.0) * (p[3] * p[3] + p[4] * p[4] + p[5] * p[5]);
    (T::splat(2.0) * ss).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_tables() {
        let ws: f64 = W.iter().sum();
        assert!((ws - 1.0).abs() < 1e-15);
        for i in 0..Q {
            for a in 0..3 {
                assert_eq!(C[opp(i)][a], -C[i][a]);
            }
        }
        // second moment: sum w c_a c_b = delta_ab / 3
        for a in 0..3 {
            for b in 0..3 {
                let m: f64 = (0..Q).map(|i| W[i] * (C[i][a] * C[i][b]) as f64).sum();
                assert!((m - if a == b { 1.0 / 3.0 } else { 0.0 }).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn regularized_post_with_equal_times_is_the_plain_one() {
        let pi = [1e-4, -2e-4, 3e-5, 4e-5, -1e-5, 2e-5];
        for i in 0..Q {
            let a = regularized_neq_post(i, &pi, [0.0; 3], 0.7, 0.7);
            let b = (1.0 - 1.0 / 0.7) * regularized_neq(i, &pi);
            assert!((a - b).abs() < 1e-18, "{i}: {a} {b}");
        }
    }

    #[test]
    fn pairs_give_the_direct_formulas() {
        let u = [0.02, -0.01, 0.015];
        let f = [1e-5, -2e-5, 3e-5];
        let fd: [f64; Q] = std::array::from_fn(|i| feq_dev(i, 1.01, u) + 1e-4 * ((i * 7 % 5) as f64 - 2.0));
        let (rho, v) = moments(&fd, f);
        let (rho_p, v_p, eq) = equilibrium_by_pairs(&fd, f);
        assert!((rho - rho_p).abs() < 1e-15);
        for a in 0..3 {
            assert!((v[a] - v_p[a]).abs() < 1e-15);
        }
        let direct: [f64; Q] = std::array::from_fn(|i| feq_dev(i, rho, v));
        let guo = guo_by_pairs(0.7, v, f);
        for i in 0..Q {
            assert!((eq[i] - direct[i]).abs() < 1e-16, "{i}");
            assert!((guo[i] - guo_source(i, 0.7, v, f)).abs() < 1e-19, "{i}");
        }
        let (a, b) = (neq_flux(&fd, rho, v), neq_flux_by_pairs(&fd, &eq));
        for k in 0..6 {
            assert!((a[k] - b[k]).abs() < 1e-16, "{k}");
        }
    }

    #[test]
    fn equilibrium_moments_and_guo_momentum() {
        let u = [0.01, -0.02, 0.005];
        let rho = 1.02;
        let fd: [f64; Q] = std::array::from_fn(|i| feq_dev(i, rho, u));
        let (r, v) = moments(&fd, [0.0; 3]);
        assert!((r - rho).abs() < 1e-14);
        for a in 0..3 {
            assert!((v[a] - u[a]).abs() < 1e-14);
        }
        // Guo: sum S_i = 0, sum S_i c_i = (1 - 1/(2 tau)) F
        let f = [1e-5, 2e-5, -3e-5];
        let tau = 0.8;
        let s0: f64 = (0..Q).map(|i| guo_source(i, tau, u, f)).sum();
        assert!(s0.abs() < 1e-18);
        for a in 0..3 {
            let m: f64 = (0..Q).map(|i| guo_source(i, tau, u, f) * C[i][a] as f64).sum();
            assert!((m - (1.0 - 0.5 / tau) * f[a]).abs() < 1e-18);
        }
    }
}
