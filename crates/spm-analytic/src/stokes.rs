//! Stokes' solution: a point force and a point moment tensor in an infinite homogeneous
//! isotropic elastic medium (Aki & Richards 2002, *Quantitative Seismology*, 2nd ed.,
//! eqs. 4.23 and 4.29).
//!
//! # Conventions
//!
//! Medium: Lamé constants λ, μ, density ρ; α = √((λ+2μ)/ρ) (P), β = √(μ/ρ) (S). The source
//! sits at ξ; every function takes the receiver position **relative to the source**,
//! x = x_receiver − ξ, with r = |x| > 0 and direction cosines γᵢ = xᵢ/r. Indices run over
//! 1..3 and repeated indices are summed.
//!
//! **Point force** F·X₀(t) at ξ (F in N, X₀ dimensionless, [`SourceTime`]): uᵢ = Fⱼ Gᵢⱼ ∗ X₀,
//! A&R eq. 4.23,
//!
//! <div>$$ u_i = \frac{F_j}{4\pi\rho}\,\frac{3\gamma_i\gamma_j-\delta_{ij}}{r^3}\int_{r/\alpha}^{r/\beta}\tau\,X_0(t-\tau)\,d\tau
//! + \frac{F_j\,\gamma_i\gamma_j}{4\pi\rho\alpha^2 r}\,X_0\!\left(t-\frac{r}{\alpha}\right)
//! - \frac{F_j\,(\gamma_i\gamma_j-\delta_{ij})}{4\pi\rho\beta^2 r}\,X_0\!\left(t-\frac{r}{\beta}\right), $$</div>
//!
//! the near-field, far-field P and far-field S terms ([`ForceTerms`]).
//!
//! **Point moment tensor** M·X₀(t) at ξ (M in N·m; symmetric for a source without net
//! torque, but the formula holds for any M, e.g. a single couple): A&R eq. 3.23,
//! uₙ = M_pq ∂G_np/∂ξ_q ∗ X₀, **the derivative taken with respect to the source coordinate
//! ξ_q**. Since G depends on x_receiver − ξ only, ∂/∂ξ_q = −∂/∂x_q with x the relative
//! position used here. That gives A&R eq. 4.29,
//!
//! <div>$$ \begin{aligned}
//! u_n ={}& \frac{15\gamma_n\gamma_p\gamma_q - 3\gamma_n\delta_{pq} - 3\gamma_p\delta_{nq} - 3\gamma_q\delta_{np}}{4\pi\rho\,r^4}\,M_{pq}\int_{r/\alpha}^{r/\beta}\tau\,X_0(t-\tau)\,d\tau \\
//! &+ \frac{6\gamma_n\gamma_p\gamma_q - \gamma_n\delta_{pq} - \gamma_p\delta_{nq} - \gamma_q\delta_{np}}{4\pi\rho\alpha^2 r^2}\,M_{pq}X_0\!\left(t-\frac{r}{\alpha}\right)
//! - \frac{6\gamma_n\gamma_p\gamma_q - \gamma_n\delta_{pq} - \gamma_p\delta_{nq} - 2\gamma_q\delta_{np}}{4\pi\rho\beta^2 r^2}\,M_{pq}X_0\!\left(t-\frac{r}{\beta}\right) \\
//! &+ \frac{\gamma_n\gamma_p\gamma_q}{4\pi\rho\alpha^3 r}\,M_{pq}\dot X_0\!\left(t-\frac{r}{\alpha}\right)
//! - \frac{(\gamma_n\gamma_p-\delta_{np})\,\gamma_q}{4\pi\rho\beta^3 r}\,M_{pq}\dot X_0\!\left(t-\frac{r}{\beta}\right):
//! \end{aligned} $$</div>
//!
//! the near-field, intermediate P, intermediate S, far P and far S terms ([`MomentTerms`]).
//! The formula was re-derived here from 4.23 with the rules ∂r/∂x_q = γ_q,
//! ∂γᵢ/∂x_q = (δᵢ_q − γᵢγ_q)/r, ∂/∂r ∫_{r/α}^{r/β} τX₀(t−τ)dτ = r[X₀(t−r/β)/β² − X₀(t−r/α)/α²]
//! and agrees with the printed 4.29 term by term; the crate's tests check it against a centred
//! difference of the force solution in ξ. With this sign an explosion M = M₀I (M₀ > 0)
//! pushes outward: uₙ = γₙ M₀/(4πρα²) [X₀(t−r/α)/r² + Ẋ₀(t−r/α)/(αr)], with no S and no
//! near-field term (their coefficients vanish for M ∝ I).
//!
//! The particle velocity is the same expression with X₀ replaced by Ẋ₀ (and Ẋ₀ by Ẍ₀): the
//! solution is a time convolution with X₀.
//!
//! # The near-field integral
//!
//! I(t) = ∫_{r/α}^{r/β} τ X₀^{(k)}(t−τ) dτ (k = 0 displacement, k = 1 velocity; the same I
//! serves the force and the moment) is computed by composite Gauss–Legendre quadrature
//! ([`crate::quad::gauss_legendre`], [`NEAR_ORDER`] = 16 points per panel). The interval is
//! first cut to where X₀^{(k)}(t−τ) can be non-zero and non-constant:
//! τ ≤ t − [`SourceTime::support_start`] (X₀ = 0 beyond) and τ ≥ t − [`SourceTime::settle_time`]
//! (below, X₀^{(k)} is constant and the integral of τ·const is taken exactly). The remaining
//! part is split into equal panels no longer than [`SourceTime::time_scale`] (at most
//! [`MAX_PANELS`]). For the analytic functions of [`crate::source_time`] the error is
//! ≤ 1.5e-13 of the peak over t of ∫|τ X₀^{(k)}(t−τ)| dτ, and ≤ 1.5e-13 of that integral
//! itself wherever it is ≥ 1e-3 of its peak (measured in this module's tests for k = 0, 1, 2, σ = 0.05
//! and 0.3, r/β up to 41, t up to 47: the Gaussian against its closed form and all three
//! functions against a quadrature with 4× the panels and 32 points), i.e. far inside the
//! 1e-10 relative asked of it. That floor is not the rule's: it is the conditioning
//! ε·t/σ of evaluating X₀ at t − τ (rounding of the time argument against the pulse
//! width), which the closed-form terms X₀(t − r/α) share. In the far tails of a pulse
//! (values below ~1e-12 of the peak) the relative error of the quadrature grows (the
//! integrand varies there on σ/(2|x|), shorter than a panel), its absolute error staying
//! below the figures above. For a function of the caller's the same holds when X₀ is
//! analytic on [support_start, settle_time] with no feature shorter than `time_scale`.
//! Everything else is closed form, so the displacement and velocity are accurate to
//! rounding plus that error.
//!
//! # Example
//!
//! ```
//! use spm_analytic::{ErfStep, Stokes};
//! let m = Stokes::new(2.0, 1.0, 1.0).unwrap(); // λ = 2, μ = 1, ρ = 1: α = 2, β = 1
//! let step = ErfStep::new(3.0, 0.1); // X₀ = 0 before 3 − 27.5·0.1 = 0.25
//! let x = [3.0, 0.0, 4.0]; // r = 5
//! // before the P arrival r/α = 2.5 plus the start of X₀ nothing has moved
//! assert_eq!(m.force_displacement([0.0, 0.0, 1.0], &step, x, 2.7), [0.0; 3]);
//! assert!(m.force_displacement([0.0, 0.0, 1.0], &step, x, 5.5)[2] > 0.0);
//! // long after the S arrival the force solution is Kelvin's static one
//! let u = m.force_displacement([0.0, 0.0, 1.0], &step, x, 100.0);
//! let k = m.kelvin_static([0.0, 0.0, 1.0], x);
//! assert!((0..3).all(|i| (u[i] - k[i]).abs() < 1e-14));
//! ```

use crate::quad::gauss_legendre;
use crate::source_time::SourceTime;
use crate::AnalyticError;
use std::f64::consts::PI;

/// Gauss–Legendre points per panel of the near-field integral.
pub const NEAR_ORDER: usize = 16;

/// Cap on the number of panels of the near-field integral (reached only when the interval
/// where X₀ varies is longer than 65 536 time scales).
pub const MAX_PANELS: usize = 1 << 16;

/// What the response is: the displacement u, or the particle velocity ∂u/∂t.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// u(x, t).
    Displacement,
    /// ∂u/∂t (X₀ replaced by Ẋ₀ everywhere).
    Velocity,
}

impl Field {
    fn order(self) -> usize {
        match self {
            Field::Displacement => 0,
            Field::Velocity => 1,
        }
    }
}

/// The three terms of eq. 4.23 (each a 3-vector); their sum is the response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceTerms {
    /// (3γᵢγⱼ − δᵢⱼ)Fⱼ I/(4πρr³).
    pub near: [f64; 3],
    /// γᵢγⱼFⱼ X₀(t − r/α)/(4πρα²r): longitudinal.
    pub p: [f64; 3],
    /// −(γᵢγⱼ − δᵢⱼ)Fⱼ X₀(t − r/β)/(4πρβ²r): transverse.
    pub s: [f64; 3],
}

impl ForceTerms {
    /// near + p + s.
    pub fn total(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.near[i] + self.p[i] + self.s[i])
    }
}

/// The five terms of eq. 4.29 (each a 3-vector); their sum is the response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MomentTerms {
    /// Near field, ∝ I/r⁴.
    pub near: [f64; 3],
    /// Intermediate-field P, ∝ X₀(t − r/α)/r².
    pub p_intermediate: [f64; 3],
    /// Intermediate-field S, ∝ X₀(t − r/β)/r².
    pub s_intermediate: [f64; 3],
    /// Far-field P, ∝ Ẋ₀(t − r/α)/r (radial).
    pub p_far: [f64; 3],
    /// Far-field S, ∝ Ẋ₀(t − r/β)/r (transverse).
    pub s_far: [f64; 3],
}

impl MomentTerms {
    /// Sum of the five terms.
    pub fn total(&self) -> [f64; 3] {
        std::array::from_fn(|i| {
            self.near[i]
                + self.p_intermediate[i]
                + self.s_intermediate[i]
                + self.p_far[i]
                + self.s_far[i]
        })
    }
}

/// Infinite homogeneous isotropic elastic medium with Stokes' point-source solutions.
#[derive(Clone, Debug)]
pub struct Stokes {
    lambda: f64,
    mu: f64,
    rho: f64,
    alpha: f64,
    beta: f64,
    /// Gauss–Legendre rule mapped to [0, 1]: (node, weight).
    rule: Vec<(f64, f64)>,
}

fn check_finite(params: [(&'static str, f64); 3]) -> Result<(), AnalyticError> {
    for (name, value) in params {
        if !value.is_finite() {
            return Err(AnalyticError::NonFinite { name, value });
        }
    }
    Ok(())
}

impl Stokes {
    /// Medium of Lamé constants λ, μ and density ρ: finite, μ > 0, ρ > 0 and bulk modulus
    /// λ + 2μ/3 > 0 (Poisson's ratio in (−1, 1/2)); otherwise an [`AnalyticError`].
    pub fn new(lambda: f64, mu: f64, rho: f64) -> Result<Self, AnalyticError> {
        check_finite([("lambda", lambda), ("mu", mu), ("rho", rho)])?;
        for (name, value) in [("mu", mu), ("rho", rho)] {
            if value <= 0.0 {
                return Err(AnalyticError::NonPositive { name, value });
            }
        }
        if lambda + 2.0 * mu / 3.0 <= 0.0 {
            return Err(AnalyticError::NonPositiveBulkModulus { lambda, mu });
        }
        let alpha = ((lambda + 2.0 * mu) / rho).sqrt();
        let beta = (mu / rho).sqrt();
        Ok(Self::build(lambda, mu, rho, alpha, beta))
    }

    /// Medium of wave speeds c_p = α, c_s = β and density ρ: μ = ρβ², λ = ρ(α² − 2β²).
    /// Requires finite values, ρ > 0, β > 0, α > 0 and α² > 4β²/3 (bulk modulus > 0).
    pub fn from_speeds(c_p: f64, c_s: f64, rho: f64) -> Result<Self, AnalyticError> {
        check_finite([("c_p", c_p), ("c_s", c_s), ("rho", rho)])?;
        for (name, value) in [("c_p", c_p), ("c_s", c_s), ("rho", rho)] {
            if value <= 0.0 {
                return Err(AnalyticError::NonPositive { name, value });
            }
        }
        let mu = rho * c_s * c_s;
        let lambda = rho * (c_p * c_p - 2.0 * c_s * c_s);
        if 3.0 * c_p * c_p <= 4.0 * c_s * c_s {
            return Err(AnalyticError::NonPositiveBulkModulus { lambda, mu });
        }
        Ok(Self::build(lambda, mu, rho, c_p, c_s))
    }

    fn build(lambda: f64, mu: f64, rho: f64, alpha: f64, beta: f64) -> Self {
        let (x, w) = gauss_legendre(NEAR_ORDER);
        let rule = x
            .iter()
            .zip(&w)
            .map(|(&x, &w)| (0.5 * (x + 1.0), 0.5 * w))
            .collect();
        Self {
            lambda,
            mu,
            rho,
            alpha,
            beta,
            rule,
        }
    }

    /// λ.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
    /// μ.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// ρ.
    pub fn rho(&self) -> f64 {
        self.rho
    }
    /// P speed α = √((λ+2μ)/ρ).
    pub fn c_p(&self) -> f64 {
        self.alpha
    }
    /// S speed β = √(μ/ρ).
    pub fn c_s(&self) -> f64 {
        self.beta
    }

    /// I = ∫_{r/α}^{r/β} τ X₀^{(order)}(t − τ) dτ by the quadrature described in the module
    /// doc (`order` 0, 1 or 2). Exactly 0 when t − r/α < support_start.
    pub fn near_integral<S: SourceTime + ?Sized>(
        &self,
        src: &S,
        order: usize,
        r: f64,
        t: f64,
    ) -> f64 {
        self.near_integral_with(src, order, r / self.alpha, r / self.beta, t, &self.rule, 1)
    }

    /// ∫_a^b τ X₀^{(order)}(t − τ) dτ with `rule` on [0, 1] and `refine` panels per time scale.
    #[allow(clippy::too_many_arguments)]
    fn near_integral_with<S: SourceTime + ?Sized>(
        &self,
        src: &S,
        order: usize,
        a: f64,
        b: f64,
        t: f64,
        rule: &[(f64, f64)],
        refine: usize,
    ) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        // X(t − τ) = 0 for τ > t − support_start.
        let b = b.min(t - src.support_start());
        if !(b > a) {
            return 0.0;
        }
        // X(t − τ) is constant for τ < t − settle_time.
        let c = (t - src.settle_time()).clamp(a, b);
        let mut sum = 0.0;
        if c > a {
            sum += src.nth(order, t - 0.5 * (a + c)) * 0.5 * (c - a) * (c + a);
        }
        if b > c {
            let scale = src.time_scale();
            let panels = if scale > 0.0 {
                ((b - c) / scale * refine as f64)
                    .ceil()
                    .min(MAX_PANELS as f64) as usize
            } else {
                MAX_PANELS
            }
            .max(1);
            let h = (b - c) / panels as f64;
            for p in 0..panels {
                let lo = c + h * p as f64;
                let mut s = 0.0;
                for &(x, w) in rule {
                    let tau = lo + h * x;
                    s += w * tau * src.nth(order, t - tau);
                }
                sum += h * s;
            }
        }
        sum
    }

    /// The three terms of eq. 4.23 for the force `force`·X₀(t) at the origin, receiver at
    /// `x` (relative to the source, r > 0; NaN for r = 0 or NaN input).
    pub fn force_terms<S: SourceTime + ?Sized>(
        &self,
        force: [f64; 3],
        src: &S,
        x: [f64; 3],
        t: f64,
        field: Field,
    ) -> ForceTerms {
        let r = norm(x);
        if !(r > 0.0) || t.is_nan() {
            let nan = [f64::NAN; 3];
            return ForceTerms {
                near: nan,
                p: nan,
                s: nan,
            };
        }
        let k = field.order();
        let g = x.map(|xi| xi / r);
        let fg = dot(force, g);
        let c = 1.0 / (4.0 * PI * self.rho);
        let near = c * self.near_integral(src, k, r, t) / (r * r * r);
        let p = c * src.nth(k, t - r / self.alpha) / (self.alpha * self.alpha * r);
        let s = c * src.nth(k, t - r / self.beta) / (self.beta * self.beta * r);
        ForceTerms {
            near: std::array::from_fn(|i| (3.0 * g[i] * fg - force[i]) * near),
            p: std::array::from_fn(|i| g[i] * fg * p),
            s: std::array::from_fn(|i| -(g[i] * fg - force[i]) * s),
        }
    }

    /// Displacement u(x, t) of the point force `force`·X₀(t) at the origin (eq. 4.23).
    pub fn force_displacement<S: SourceTime + ?Sized>(
        &self,
        force: [f64; 3],
        src: &S,
        x: [f64; 3],
        t: f64,
    ) -> [f64; 3] {
        self.force_terms(force, src, x, t, Field::Displacement)
            .total()
    }

    /// Particle velocity ∂u/∂t of the point force (eq. 4.23 with Ẋ₀).
    pub fn force_velocity<S: SourceTime + ?Sized>(
        &self,
        force: [f64; 3],
        src: &S,
        x: [f64; 3],
        t: f64,
    ) -> [f64; 3] {
        self.force_terms(force, src, x, t, Field::Velocity).total()
    }

    /// Kelvin's static solution for a constant force F at the origin:
    /// uᵢ = Fⱼ/(8πμr) [(λ+3μ)/(λ+2μ) δᵢⱼ + (λ+μ)/(λ+2μ) γᵢγⱼ], the t → ∞ limit of
    /// [`Self::force_displacement`] for an X₀ that settles to 1.
    pub fn kelvin_static(&self, force: [f64; 3], x: [f64; 3]) -> [f64; 3] {
        let r = norm(x);
        let (l, m) = (self.lambda, self.mu);
        let a = (l + 3.0 * m) / (l + 2.0 * m);
        let b = (l + m) / (l + 2.0 * m);
        let fg = dot(force, x) / r;
        std::array::from_fn(|i| (a * force[i] + b * fg * x[i] / r) / (8.0 * PI * m * r))
    }

    /// The five terms of eq. 4.29 for the moment tensor `m`·X₀(t) at the origin
    /// (`m[p][q]` = M_pq, derivative with respect to the source coordinate ξ_q), receiver
    /// at `x` relative to the source (r > 0; NaN for r = 0 or NaN input).
    pub fn moment_terms<S: SourceTime + ?Sized>(
        &self,
        m: [[f64; 3]; 3],
        src: &S,
        x: [f64; 3],
        t: f64,
        field: Field,
    ) -> MomentTerms {
        let r = norm(x);
        if !(r > 0.0) || t.is_nan() {
            let nan = [f64::NAN; 3];
            return MomentTerms {
                near: nan,
                p_intermediate: nan,
                s_intermediate: nan,
                p_far: nan,
                s_far: nan,
            };
        }
        let k = field.order();
        let g = x.map(|xi| xi / r);
        // a_n = M_nq γ_q, b_n = M_pn γ_p, gmg = γ_p M_pq γ_q, tr = M_pp.
        let a: [f64; 3] = std::array::from_fn(|n| dot(m[n], g));
        let b: [f64; 3] = std::array::from_fn(|n| (0..3).map(|p| m[p][n] * g[p]).sum());
        let gmg = dot(g, a);
        let tr = m[0][0] + m[1][1] + m[2][2];
        let c = 1.0 / (4.0 * PI * self.rho);
        let (al, be) = (self.alpha, self.beta);
        let (tp, ts) = (t - r / al, t - r / be);
        let r2 = r * r;
        let near = c * self.near_integral(src, k, r, t) / (r2 * r2);
        let pi = c * src.nth(k, tp) / (al * al * r2);
        let si = c * src.nth(k, ts) / (be * be * r2);
        let pf = c * src.nth(k + 1, tp) / (al * al * al * r);
        let sf = c * src.nth(k + 1, ts) / (be * be * be * r);
        MomentTerms {
            near: std::array::from_fn(|n| {
                (15.0 * g[n] * gmg - 3.0 * g[n] * tr - 3.0 * b[n] - 3.0 * a[n]) * near
            }),
            p_intermediate: std::array::from_fn(|n| {
                (6.0 * g[n] * gmg - g[n] * tr - b[n] - a[n]) * pi
            }),
            s_intermediate: std::array::from_fn(|n| {
                -(6.0 * g[n] * gmg - g[n] * tr - b[n] - 2.0 * a[n]) * si
            }),
            p_far: std::array::from_fn(|n| g[n] * gmg * pf),
            s_far: std::array::from_fn(|n| -(g[n] * gmg - a[n]) * sf),
        }
    }

    /// Displacement uₙ = M_pq ∂G_np/∂ξ_q ∗ X₀ of the moment tensor `m`·X₀(t) (eq. 4.29).
    pub fn moment_displacement<S: SourceTime + ?Sized>(
        &self,
        m: [[f64; 3]; 3],
        src: &S,
        x: [f64; 3],
        t: f64,
    ) -> [f64; 3] {
        self.moment_terms(m, src, x, t, Field::Displacement).total()
    }

    /// Particle velocity of the moment tensor (eq. 4.29 with Ẋ₀ and Ẍ₀).
    pub fn moment_velocity<S: SourceTime + ?Sized>(
        &self,
        m: [[f64; 3]; 3],
        src: &S,
        x: [f64; 3],
        t: f64,
    ) -> [f64; 3] {
        self.moment_terms(m, src, x, t, Field::Velocity).total()
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source_time::{erfc, ErfStep, Gaussian, Ricker};

    #[test]
    fn validation() {
        let m = Stokes::new(2.0, 1.0, 0.5).unwrap();
        assert!((m.c_p() - 8f64.sqrt()).abs() < 1e-15 && (m.c_s() - 2f64.sqrt()).abs() < 1e-15);
        let n = Stokes::from_speeds(m.c_p(), m.c_s(), 0.5).unwrap();
        assert!((n.lambda() - 2.0).abs() < 1e-14 && (n.mu() - 1.0).abs() < 1e-15);
        // λ < 0 is allowed while the bulk modulus λ + 2μ/3 is positive (ν < 0).
        assert!(Stokes::new(-0.5, 1.0, 1.0).is_ok());
        let e = Stokes::new(-0.7, 1.0, 1.0).unwrap_err();
        assert!(
            matches!(e, AnalyticError::NonPositiveBulkModulus { .. }),
            "{e}"
        );
        assert!(e.to_string().contains("bulk modulus"), "{e}");
        assert!(matches!(
            Stokes::from_speeds(1.1, 1.0, 1.0),
            Err(AnalyticError::NonPositiveBulkModulus { .. })
        ));
        assert!(matches!(
            Stokes::new(1.0, 0.0, 1.0),
            Err(AnalyticError::NonPositive { name: "mu", .. })
        ));
        assert!(matches!(
            Stokes::new(1.0, 1.0, -1.0),
            Err(AnalyticError::NonPositive { name: "rho", .. })
        ));
        assert!(matches!(
            Stokes::new(f64::INFINITY, 1.0, 1.0),
            Err(AnalyticError::NonFinite { name: "lambda", .. })
        ));
        assert!(matches!(
            Stokes::from_speeds(-2.0, 1.0, 1.0),
            Err(AnalyticError::NonPositive { name: "c_p", .. })
        ));
        let u = m.force_displacement([1.0, 0.0, 0.0], &Gaussian::new(0.0, 1.0), [0.0; 3], 1.0);
        assert!(u.iter().all(|v| v.is_nan()));
    }

    /// erf(u₁) − erf(u₂) without cancellation in the tails.
    fn erf_diff(u1: f64, u2: f64) -> f64 {
        if u1 >= 0.0 && u2 >= 0.0 {
            erfc(u2) - erfc(u1)
        } else if u1 <= 0.0 && u2 <= 0.0 {
            erfc(-u1) - erfc(-u2)
        } else {
            erfc(u2) - erfc(u1)
        }
    }

    /// ∫_a^b τ exp(−((t − τ − t₀)/σ)²) dτ in closed form (u = (t − t₀ − τ)/σ).
    fn gaussian_near(t0: f64, sigma: f64, a: f64, b: f64, t: f64) -> f64 {
        let (ua, ub) = ((t - t0 - a) / sigma, (t - t0 - b) / sigma);
        sigma * (t - t0) * 0.5 * PI.sqrt() * erf_diff(ua, ub)
            + 0.5 * sigma * sigma * ((-ua * ua).exp() - (-ub * ub).exp())
    }

    /// Largest error of the default quadrature over a grid of (r, t), relative to the peak
    /// over t of ∫|τ X₀⁽ᵏ⁾(t − τ)| dτ (first), and relative to that integral itself where it
    /// is ≥ 1e-3 of its peak (second), against `exact` (None: 4× panels and 32 points).
    fn max_near_error(
        m: &Stokes,
        src: &dyn SourceTime,
        order: usize,
        exact: Option<&dyn Fn(f64, f64, f64) -> f64>,
    ) -> (f64, f64) {
        let (x, w) = gauss_legendre(32);
        let fine: Vec<(f64, f64)> = x
            .iter()
            .zip(&w)
            .map(|(&x, &w)| (0.5 * (x + 1.0), 0.5 * w))
            .collect();
        struct Abs<'a>(&'a dyn SourceTime);
        impl SourceTime for Abs<'_> {
            fn value(&self, t: f64) -> f64 {
                self.0.value(t).abs()
            }
            fn derivative(&self, t: f64) -> f64 {
                self.0.derivative(t).abs()
            }
            fn second_derivative(&self, t: f64) -> f64 {
                self.0.second_derivative(t).abs()
            }
            fn support_start(&self) -> f64 {
                self.0.support_start()
            }
            fn settle_time(&self) -> f64 {
                self.0.settle_time()
            }
            fn time_scale(&self) -> f64 {
                self.0.time_scale()
            }
        }
        let (mut worst_peak, mut worst_local): (f64, f64) = (0.0, 0.0);
        for r in [0.3, 1.0, 2.7, 10.0, 41.0] {
            let (a, b) = (r / m.c_p(), r / m.c_s());
            let rows: Vec<(f64, f64)> = (0..=200)
                .map(|i| {
                    let t = a - 1.0 + (b - a + 6.0) * i as f64 / 200.0;
                    let q = m.near_integral(src, order, r, t);
                    let reference = match exact {
                        Some(f) => f(a, b, t),
                        None => m.near_integral_with(src, order, a, b, t, &fine, 4),
                    };
                    let scale = m.near_integral_with(&Abs(src), order, a, b, t, &fine, 4);
                    ((q - reference).abs(), scale)
                })
                .collect();
            let peak = rows.iter().fold(0.0f64, |p, r| p.max(r.1));
            assert!(peak > 0.0);
            for (e, scale) in rows {
                worst_peak = worst_peak.max(e / peak);
                if scale >= 1e-3 * peak {
                    worst_local = worst_local.max(e / scale);
                }
            }
        }
        (worst_peak, worst_local)
    }

    #[test]
    fn near_integral_accuracy() {
        let m = Stokes::new(2.0, 1.0, 1.0).unwrap(); // α = 2, β = 1
        let mut report = Vec::new();
        for sigma in [0.05, 0.3] {
            let g = Gaussian::new(2.0, sigma);
            let exact = |a: f64, b: f64, t: f64| gaussian_near(2.0, sigma, a, b, t);
            report.push((
                "Gaussian vs closed form",
                sigma,
                0,
                max_near_error(&m, &g, 0, Some(&exact)),
            ));
            let ricker = Ricker::new(2.0, 1.0 / (PI * sigma));
            let step = ErfStep::new(2.0, sigma);
            for order in 0..3 {
                report.push((
                    "Gaussian, refined",
                    sigma,
                    order,
                    max_near_error(&m, &g, order, None),
                ));
                report.push((
                    "Ricker, refined",
                    sigma,
                    order,
                    max_near_error(&m, &ricker, order, None),
                ));
                report.push((
                    "erf step, refined",
                    sigma,
                    order,
                    max_near_error(&m, &step, order, None),
                ));
            }
        }
        for (what, sigma, order, (peak, local)) in report {
            println!(
                "near integral, {what}, σ = {sigma}, X₀^({order}): max error {peak:.1e} of the \
                 peak, {local:.1e} of the local ∫|τX|"
            );
            // The closed form itself loses ~1e-12 locally (its two terms cancel where the
            // interval is short against t − t₀); the quadrature is at ~1e-13 (ε t/σ).
            assert!(
                peak < 1e-12 && local < 2e-12,
                "{what} σ = {sigma} order {order}"
            );
        }
    }
}
