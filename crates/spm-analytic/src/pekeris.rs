//! Dimensionless Pekeris functions for a Poisson solid (ν = 1/4, λ = μ).
//!
//! All functions take the dimensionless time τ = c_s t / r (r = horizontal source–receiver
//! distance on the free surface, c_s the shear speed). With c_p = √3 c_s the arrivals are
//!
//! * P:        τ_P = 1/√3 ≈ 0.57735,
//! * S:        τ_S = 1,
//! * Rayleigh: τ_R = γ = c_s/c_R = √((3+√3)/4) ≈ 1.08766  (c_R/c_s = √(2 − 2/√3) ≈ 0.91940).
//!
//! The roots of the rationalised Rayleigh function in τ² are ¼, c² = (3−√3)/4 and γ²
//! (Pekeris 1955, PNAS 41, 469–480; Mooney 1974, BSSA 64, 473–491).
//!
//! # The step response G (Pekeris 1955; in the form of Mooney 1974)
//!
//! The vertical surface displacement (positive into the medium) produced by a vertical point
//! force of unit magnitude pushing into the medium with Heaviside time dependence is
//! u_z(r, t) = G(τ) / (π μ r), with, writing A = √(3√3 + 5), B = √(3√3 − 5),
//!
//! ```text
//! G(τ) = 0                                                               τ < 1/√3
//! G(τ) = (1/32) [ 6 − √3/√(τ²−¼) − A/√(γ²−τ²) + B/√(τ²−c²) ]             1/√3 < τ < 1
//! G(τ) = (1/16) [ 6 − A/√(γ²−τ²) ]                                        1 < τ < γ
//! G(τ) = 3/8                                                              τ ≥ γ
//! ```
//!
//! G is continuous at τ_P (G = 0) and at τ_S, has an integrable one-sided singularity
//! −A/(16√(γ²−τ²)) → −∞ as τ → γ⁻ and jumps to the static value 3/8 at τ = γ; 3/8 gives the
//! Boussinesq limit u_z = 3/(8πμr) = (1−ν)/(2πμr). At τ = γ exactly the right limit 3/8 is
//! returned.
//!
//! # Integrals used for the ramp response and for surface patches
//!
//! * G₁(τ) = ∫₀^τ G(σ) dσ (closed form with acosh/asin): point ramp u = G₁(τ)/(π μ c_s).
//! * H(τ) = ∫_τ^∞ G(σ)/σ² dσ (elementary closed form):
//!   ∫₀^R G(c_s t/r) dr = c_s t H(c_s t/R).
//! * J(τ) = ∫_τ^∞ G₁(σ)/σ³ dσ = G₁(τ)/(2τ²) + H(τ)/2 (by parts):
//!   ∫₀^R (r/c_s) G₁(c_s t/r) dr = c_s t² J(c_s t/R).
//! * K(τ) = H(τ) − G(τ)/τ: ∂/∂t [c_s t H(c_s t/R)] = c_s K(c_s t/R).
//!
//! For τ ≤ τ_P: G = G₁ = 0, H = H(τ_P) = 1/(2√3), J = H(τ_P)/2, K = H(τ_P).
//! H(τ_P) = 1/(2√3) is the plane-wave identity ∫_plane u_z dA = c_p t/(λ+2μ).

use std::sync::LazyLock;

/// √3 to full double precision.
pub const SQRT3: f64 = 1.732_050_807_568_877_293_527_446_341_505_872_4;

pub(crate) struct Consts {
    pub tau_p: f64,
    pub gamma: f64,
    pub gamma2: f64,
    /// c = √((3−√3)/4)
    pub c: f64,
    pub c2: f64,
    pub a: f64,
    pub b: f64,
    /// acosh(2 τ_P), asin(τ_P/γ), acosh(τ_P/c)
    acosh_2tp: f64,
    asin_tp_g: f64,
    acosh_tp_c: f64,
    asin_1_g: f64,
    /// G₁(1), G₁(γ)
    pub g1_one: f64,
    pub g1_gamma: f64,
    /// H(τ_P), and the constant joining the closed forms of H across τ = 1 (≈ 0).
    pub h_tp: f64,
    pub h_join: f64,
}

pub(crate) static K: LazyLock<Consts> = LazyLock::new(|| {
    let tau_p = 1.0 / SQRT3;
    let gamma2 = (3.0 + SQRT3) / 4.0;
    let gamma = gamma2.sqrt();
    let c2 = (3.0 - SQRT3) / 4.0;
    let c = c2.sqrt();
    let a = (3.0 * SQRT3 + 5.0).sqrt();
    let b = (3.0 * SQRT3 - 5.0).sqrt();
    let mut k = Consts {
        tau_p,
        gamma,
        gamma2,
        c,
        c2,
        a,
        b,
        acosh_2tp: (2.0 * tau_p).acosh(),
        asin_tp_g: (tau_p / gamma).asin(),
        acosh_tp_c: (tau_p / c).acosh(),
        asin_1_g: (1.0 / gamma).asin(),
        g1_one: 0.0,
        g1_gamma: 0.0,
        h_tp: 0.0,
        h_join: 0.0,
    };
    k.g1_one = g1_region1(&k, 1.0);
    k.g1_gamma =
        k.g1_one + (6.0 * (gamma - 1.0) - a * (std::f64::consts::FRAC_PI_2 - k.asin_1_g)) / 16.0;
    k.h_join = h_region2(&k, 1.0) + phi_region1(&k, 1.0);
    k.h_tp = k.h_join - phi_region1(&k, tau_p);
    k
});

/// P arrival τ_P = 1/√3 (c_s/c_p).
pub fn tau_p() -> f64 {
    K.tau_p
}

/// Rayleigh arrival γ = c_s/c_R = √((3+√3)/4).
pub fn tau_r() -> f64 {
    K.gamma
}

#[inline]
fn sq_minus(t: f64, a: f64) -> f64 {
    // t² − a², accurate near t = a
    (t - a) * (t + a)
}

/// Pekeris step function G(τ) (see module docs). u_z = G(τ)/(π μ r).
#[inline]
pub fn g(tau: f64) -> f64 {
    let k = &*K;
    if tau.is_nan() {
        return f64::NAN;
    }
    if tau <= k.tau_p {
        0.0
    } else if tau < 1.0 {
        (6.0 - SQRT3 / sq_minus(tau, 0.5).sqrt() - k.a / sq_minus(k.gamma, tau).sqrt()
            + k.b / sq_minus(tau, k.c).sqrt())
            / 32.0
    } else if tau < k.gamma {
        (6.0 - k.a / sq_minus(k.gamma, tau).sqrt()) / 16.0
    } else {
        0.375
    }
}

/// dG/dτ (classical derivative; 0 for τ < τ_P and τ ≥ γ; → −∞ as τ → γ⁻).
#[inline]
pub fn g_prime(tau: f64) -> f64 {
    let k = &*K;
    if tau.is_nan() {
        return f64::NAN;
    }
    if tau <= k.tau_p {
        0.0
    } else if tau < 1.0 {
        let p1 = sq_minus(tau, 0.5);
        let p2 = sq_minus(k.gamma, tau);
        let p3 = sq_minus(tau, k.c);
        tau * (SQRT3 / (p1 * p1.sqrt()) - k.a / (p2 * p2.sqrt()) - k.b / (p3 * p3.sqrt())) / 32.0
    } else if tau < k.gamma {
        let p2 = sq_minus(k.gamma, tau);
        -k.a * tau / (p2 * p2.sqrt()) / 16.0
    } else {
        0.0
    }
}

fn g1_region1(k: &Consts, tau: f64) -> f64 {
    (6.0 * (tau - k.tau_p)
        - SQRT3 * ((2.0 * tau).acosh() - k.acosh_2tp)
        - k.a * ((tau / k.gamma).asin() - k.asin_tp_g)
        + k.b * ((tau / k.c).acosh() - k.acosh_tp_c))
        / 32.0
}

/// G₁(τ) = ∫₀^τ G(σ) dσ (closed form). Point ramp response u_z = G₁(τ)/(π μ c_s).
#[inline]
pub fn g1(tau: f64) -> f64 {
    let k = &*K;
    if tau.is_nan() {
        return f64::NAN;
    }
    if tau <= k.tau_p {
        0.0
    } else if tau < 1.0 {
        g1_region1(k, tau)
    } else if tau < k.gamma {
        k.g1_one + (6.0 * (tau - 1.0) - k.a * ((tau / k.gamma).asin() - k.asin_1_g)) / 16.0
    } else {
        k.g1_gamma + 0.375 * (tau - k.gamma)
    }
}

/// Antiderivative of G/σ² on (τ_P, 1):
/// Φ(σ) = −(1/(32σ)) [6 + 4√3 √(σ²−¼) − A √(γ²−σ²)/γ² − B √(σ²−c²)/c²].
fn phi_region1(k: &Consts, s: f64) -> f64 {
    -(6.0 + 4.0 * SQRT3 * sq_minus(s, 0.5).sqrt()
        - k.a * sq_minus(k.gamma, s).sqrt() / k.gamma2
        - k.b * sq_minus(s, k.c).sqrt() / k.c2)
        / (32.0 * s)
}

/// H on [1, γ]: (1/(16τ)) [6 − A √(γ²−τ²)/γ²].
fn h_region2(k: &Consts, tau: f64) -> f64 {
    (6.0 - k.a * sq_minus(k.gamma, tau).sqrt() / k.gamma2) / (16.0 * tau)
}

/// H(τ) = ∫_τ^∞ G(σ)/σ² dσ (closed form; constant H(τ_P) = 1/(2√3) for τ ≤ τ_P).
#[inline]
pub fn h(tau: f64) -> f64 {
    let k = &*K;
    if tau.is_nan() {
        return f64::NAN;
    }
    if tau <= k.tau_p {
        k.h_tp
    } else if tau < 1.0 {
        k.h_join - phi_region1(k, tau)
    } else if tau < k.gamma {
        h_region2(k, tau)
    } else {
        0.375 / tau
    }
}

/// J(τ) = ∫_τ^∞ G₁(σ)/σ³ dσ = G₁(τ)/(2τ²) + H(τ)/2.
#[inline]
pub fn j(tau: f64) -> f64 {
    let k = &*K;
    if tau.is_nan() {
        return f64::NAN;
    }
    if tau <= k.tau_p {
        0.5 * k.h_tp
    } else {
        0.5 * (g1(tau) / (tau * tau) + h(tau))
    }
}

/// G(τ) for τ_P < τ < γ with the gap γ − τ > 0 supplied separately. Near the Rayleigh
/// arrival G ~ 1/√(γ − τ), so forming γ − τ from a rounded τ costs accuracy; callers that know
/// the gap analytically (the patch quadrature does) pass it here.
#[inline]
pub fn g_gap(tau: f64, gap: f64) -> f64 {
    let k = &*K;
    let s = (gap * (k.gamma + tau)).sqrt(); // √(γ² − τ²)
    if tau <= k.tau_p {
        0.0
    } else if tau < 1.0 {
        (6.0 - SQRT3 / sq_minus(tau, 0.5).sqrt() - k.a / s + k.b / sq_minus(tau, k.c).sqrt()) / 32.0
    } else {
        (6.0 - k.a / s) / 16.0
    }
}

/// [`k_vel`] with the gap γ − τ supplied separately (see [`g_gap`]); for τ_P < τ < γ.
#[inline]
pub fn k_vel_gap(tau: f64, gap: f64) -> f64 {
    h(tau) - g_gap(tau, gap) / tau
}

/// K(τ) = H(τ) − G(τ)/τ (time derivative kernel of the patch step response).
#[inline]
pub fn k_vel(tau: f64) -> f64 {
    let k = &*K;
    if tau.is_nan() {
        return f64::NAN;
    }
    if tau <= k.tau_p {
        k.h_tp
    } else if tau < k.gamma {
        h(tau) - g(tau) / tau
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauss–Legendre on [a, b] with a √-clustering map at both ends (integrand may have
    /// 1/√ endpoint singularities).
    fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        let (x, w) = crate::quad::gauss_legendre(80);
        let mut s = 0.0;
        for (xi, wi) in x.iter().zip(&w) {
            let u = 0.5 * (xi + 1.0);
            let m = u * u * (3.0 - 2.0 * u);
            let dm = 6.0 * u * (1.0 - u);
            s += 0.5 * wi * f(a + (b - a) * m) * (b - a) * dm;
        }
        s
    }

    #[test]
    fn continuity_and_limits() {
        let k = &*K;
        // G(τ_P) = 0 from above (coefficient identity), continuity at τ = 1.
        assert!(g(k.tau_p * (1.0 + 1e-14)).abs() < 1e-12);
        let (l, r) = (g(1.0 - 1e-13), g(1.0));
        assert!((l - r).abs() < 1e-11, "{l} {r}");
        // H continuous at τ = 1 and γ; the joining constant is analytically 0.
        assert!(k.h_join.abs() < 1e-15, "{}", k.h_join);
        assert!((h(1.0 - 1e-14) - h(1.0)).abs() < 1e-12);
        assert!((h(k.gamma * (1.0 - 1e-15)) - h(k.gamma)).abs() < 1e-7);
        // H(τ_P) = 1/(2√3) (plane-wave identity) and continuity at τ_P.
        assert!((k.h_tp - 0.5 / SQRT3).abs() < 1e-15, "{}", k.h_tp);
        assert!((h(k.tau_p * (1.0 + 1e-15)) - k.h_tp).abs() < 1e-14);
    }

    #[test]
    fn closed_forms_match_quadrature() {
        // Tolerance 1e-12: 80-point Gauss–Legendre with the cubic end-point map integrates
        // the piecewise-analytic integrands (at most 1/√ end singularities) to ~1e-14.
        let k = &*K;
        let brk = [k.tau_p, 1.0, k.gamma];
        let int_g = |lo: f64, hi: f64, f: &dyn Fn(f64) -> f64| {
            let mut pts = vec![lo];
            pts.extend(brk.iter().copied().filter(|&b| b > lo && b < hi));
            pts.push(hi);
            pts.windows(2)
                .map(|w| integrate(f, w[0], w[1]))
                .sum::<f64>()
        };
        for &tau in &[0.6, 0.7, 0.9, 0.999, 1.0, 1.03, 1.08, 1.0876, 1.2, 3.0] {
            let q = int_g(k.tau_p, tau, &g);
            assert!((q - g1(tau)).abs() < 1e-12, "G1({tau}): {q} vs {}", g1(tau));
            // H(τ) = ∫_τ^T G/σ² + 3/(8T) for T ≥ γ
            let t_hi = 5.0;
            let lo = tau.max(k.tau_p);
            let qh = int_g(lo, t_hi, &|s| g(s) / (s * s)) + 0.375 / t_hi;
            assert!((qh - h(tau)).abs() < 1e-12, "H({tau}): {qh} vs {}", h(tau));
            // J(τ) = ∫_τ^T G1/σ³ + ∫_T^∞ (G1(γ) + 3/8 (σ−γ))/σ³
            let c0 = k.g1_gamma - 0.375 * k.gamma;
            let tail = c0 / (2.0 * t_hi * t_hi) + 0.375 / t_hi;
            let qj = int_g(lo, t_hi, &|s| g1(s) / (s * s * s)) + tail;
            assert!((qj - j(tau)).abs() < 1e-12, "J({tau}): {qj} vs {}", j(tau));
        }
        // G' against a centred difference of G (smooth points only).
        for &tau in &[0.6, 0.8, 0.95, 1.02, 1.07] {
            let e = 1e-6;
            let fd = (g(tau + e) - g(tau - e)) / (2.0 * e);
            assert!(
                (fd - g_prime(tau)).abs() < 1e-6 * (1.0 + g_prime(tau).abs()),
                "{tau}"
            );
        }
    }
}
