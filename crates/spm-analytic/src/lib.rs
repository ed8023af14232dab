//! Analytic reference solutions: Lamb's problem for a Poisson solid (ν = 1/4), Stokes'
//! point-force and moment-tensor solutions in a whole space, and plane pulses through a
//! layered column at normal incidence.
//!
//! The crate depends on no other crate of the workspace: it is the independent check of the
//! numerical operators.
//!
//! | module | reference | API |
//! | --- | --- | --- |
//! | crate root, [`pekeris`], [`patch`] | Lamb's problem: surface response of a half-space to a point force and to a uniformly loaded rectangle (Pekeris 1955) | [`LambHalfSpace`] |
//! | [`stokes`] | point force (Aki & Richards 2002, eq. 4.23) and point moment tensor (eq. 4.29) in an infinite homogeneous isotropic medium, displacement and particle velocity; Kelvin's static limit | [`Stokes`] |
//! | [`layered`] | 1-D column of welded layers, plane P or S pulse at normal incidence: reflection R = (Z₁−Z₂)/(Z₁+Z₂), transmission T = 2Z₁/(Z₁+Z₂) of displacement, multiple bounces by ray tracing | [`Column`], [`Layer`] |
//! | [`source_time`] | source time functions X₀(t) of the last two: Gaussian, Ricker, erf step, or the caller's own | [`SourceTime`] |
//! | [`quad`] | the Gauss–Legendre rule all of them use | |
//!
//! # Lamb's problem: problem and conventions
//!
//! Homogeneous isotropic half-space x₃ ≥ 0 (x₃ points **into** the medium), Lamé constants
//! λ = μ (Poisson's ratio ν = 1/4), density ρ; c_s = √(μ/ρ), c_p = √3 c_s,
//! c_R = c_s √(2 − 2/√3) ≈ 0.919 40 c_s. The load is a vertical surface traction pushing into
//! the medium (+x₃); the output u_z is the x₃ component of the surface displacement, positive
//! into the medium. The static limit of a unit point force is the Boussinesq value
//! u_z = (1 − ν)/(2πμr) = 3/(8πμr) > 0.
//!
//! # Point force with Heaviside time dependence (Pekeris 1955)
//!
//! u_z(r, t) = G(τ)/(π μ r), τ = c_s t / r, with G the closed form of
//! C. L. Pekeris, "The seismic surface pulse", PNAS 41 (1955) 469–480, written as in
//! R. Mooney, BSSA 64 (1974) 473–491 (see [`pekeris`] for the formulas and the integrals
//! G₁, H, J, K derived from it). G vanishes before the P arrival τ_P = 1/√3, is singular
//! (→ −∞, i.e. opposite to the load) as τ → γ⁻ = (c_s/c_R)⁻ and equals the static 3/8 for
//! τ ≥ γ. The value returned exactly at τ = γ is the right limit, i.e. the static value.
//! The same results, for arbitrary ν, are in E. Kausel, "Lamb's problem at its simplest",
//! Proc. R. Soc. A 469 (2013) 20120462, and in Kausel's *Fundamental Solutions in
//! Elastodynamics* (Cambridge 2006); the crate's tests check the ν = 1/4 closed form against
//! that general-root form and against the exact Laplace-domain (Hankel) transfer function.
//!
//! # Uniformly loaded rectangle
//!
//! [`LambHalfSpace::patch_step_uz`] = ∫_patch u_z^point(|x − y|, t) dA_y, integrated in polar
//! coordinates about the receiver (see [`patch`] for the method): radial integrals in closed
//! form, Gauss–Legendre in θ on panels split at corner/foot directions and at the
//! directions where the boundary distance equals c_R t, c_s t, c_p t. Receivers inside, on the
//! edge, at a corner or outside the patch are all handled.
//!
//! # Time functions
//!
//! For the triangle f(t) of Ding et al. (2005) eq. (43), generalised to [`Triangle`]
//! (rise to `amplitude` at t₁ = `peak_time`, back to 0 at 2t₁), f(0) = 0 and f′ = ±a,
//! a = amplitude/t₁, so by superposition of ramps
//!
//! ```text
//! u(t) = a [R(t) − 2R(t − t₁) + R(t − 2t₁)],   v(t) = a [S(t) − 2S(t − t₁) + S(t − 2t₁)],
//! ```
//!
//! S = step response, R = ramp response = ∫₀ᵗ S, both 0 for negative argument. The velocity is
//! therefore exact, not a finite difference. For a Heaviside load u = S and v = ∂S/∂t
//! ([`LambHalfSpace::patch_step_vz`], also a closed-form radial kernel; note that ∂S/∂t is
//! logarithmically infinite at the instants c_R t = distance from the receiver to an edge
//! *line* whose foot point lies on the edge, where the Rayleigh front is tangent to the edge).
//!
//! # Example: the test of Ding et al. (2005), Section 7
//!
//! ```
//! use spm_analytic::{LambHalfSpace, RectPatch, Triangle};
//! let m = LambHalfSpace::new(1.0, 1.0, 1.0).unwrap(); // λ = μ = ρ = 1
//! let patch = RectPatch::paper(); // |x₁ − 3.5| ≤ 0.5, |x₂ − 3.5| ≤ 0.5
//! let times: Vec<f64> = (0..2000).map(|i| i as f64 * 0.005).collect();
//! // (u_z, v_z) at the load centre for the load f(t) of eq. (43)
//! let uv = m.series(&patch, [3.5, 3.5], &Triangle::paper(), &times);
//! assert_eq!(uv[0], (0.0, 0.0));
//! // once the load is off and the Rayleigh wave has left the patch, u_z = v_z = 0
//! assert!(uv[1999].0.abs() < 1e-12 && uv[1999].1.abs() < 1e-12);
//! ```

pub mod layered;
pub mod patch;
pub mod pekeris;
pub mod quad;
pub mod source_time;
pub mod stokes;

pub use layered::{Column, Layer, Wave};
pub use patch::{inv_r_integral, RectPatch};
pub use source_time::{ErfStep, Gaussian, Ricker, SourceTime};
pub use stokes::{Field, ForceTerms, MomentTerms, Stokes};

use patch::{patch_sums, Want};
use std::f64::consts::PI;
use std::fmt;

/// Error of the constructors: [`LambHalfSpace::new`], [`Stokes::new`],
/// [`Stokes::from_speeds`], [`Layer::new`], [`Layer::from_lame`], [`Column::new`].
#[derive(Clone, Debug, PartialEq)]
pub enum AnalyticError {
    /// A parameter is NaN or infinite.
    NonFinite { name: &'static str, value: f64 },
    /// A parameter that must be strictly positive (μ, ρ, a wave speed) is not.
    NonPositive { name: &'static str, value: f64 },
    /// λ ≠ μ: the Pekeris closed form used here is for a Poisson solid only.
    NotPoissonSolid { lambda: f64, mu: f64 },
    /// Bulk modulus λ + 2μ/3 ≤ 0 (equivalently c_p² ≤ 4c_s²/3): not a stable solid.
    NonPositiveBulkModulus { lambda: f64, mu: f64 },
    /// A layered column needs one interface fewer than layers.
    InterfaceCount { layers: usize, interfaces: usize },
    /// The interface depths must be finite and strictly increasing; `index` is the first
    /// interface that is not deeper than the one before it.
    InterfacesNotIncreasing { index: usize },
    /// More interface interactions asked of the ray tracing than its limit (the number of
    /// rays grows like 2ⁿ).
    TooManyInteractions { max: usize, got: usize },
}

impl fmt::Display for AnalyticError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalyticError::NonFinite { name, value } => {
                write!(f, "analytic reference: {name} = {value} is not finite")
            }
            AnalyticError::NonPositive { name, value } => {
                write!(f, "analytic reference: {name} = {value} must be > 0")
            }
            AnalyticError::NotPoissonSolid { lambda, mu } => write!(
                f,
                "Lamb half-space: the Pekeris closed form is for a Poisson solid, ν = 1/4 \
                 (λ = μ, |λ − μ| ≤ 1e-12 μ); got λ = {lambda}, μ = {mu} (ν = {})",
                lambda / (2.0 * (lambda + mu))
            ),
            AnalyticError::NonPositiveBulkModulus { lambda, mu } => write!(
                f,
                "analytic reference: bulk modulus λ + 2μ/3 = {} must be > 0 (λ = {lambda}, \
                 μ = {mu})",
                lambda + 2.0 * mu / 3.0
            ),
            AnalyticError::InterfaceCount { layers, interfaces } => write!(
                f,
                "layered column: {layers} layers need {} interfaces, got {interfaces}",
                layers.saturating_sub(1)
            ),
            AnalyticError::InterfacesNotIncreasing { index } => write!(
                f,
                "layered column: interface {index} is not finite or not deeper than the one \
                 before it"
            ),
            AnalyticError::TooManyInteractions { max, got } => write!(
                f,
                "layered column: at most {max} interface interactions are traced, got {got}"
            ),
        }
    }
}

impl std::error::Error for AnalyticError {}

/// Triangular time function: f(t) = amplitude·t/t₁ on [0, t₁), amplitude·(2 − t/t₁) on
/// [t₁, 2t₁), 0 otherwise (t₁ = `peak_time` > 0). The paper's eq. (43) is
/// `Triangle { peak_time: 1.0, amplitude: 1.0 }` ([`Triangle::paper`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// t₁: time of the peak (the load ends at 2t₁). Must be > 0.
    pub peak_time: f64,
    /// Peak value of the load (traction per unit area, or force for a point load).
    pub amplitude: f64,
}

impl Triangle {
    /// f(t) = t on [0,1), 2 − t on [1,2), 0 after: Ding et al. (2005) eq. (43).
    pub fn paper() -> Self {
        Self {
            peak_time: 1.0,
            amplitude: 1.0,
        }
    }

    /// Value f(t) of the time function.
    pub fn value(&self, t: f64) -> f64 {
        let t1 = self.peak_time;
        if t <= 0.0 || t >= 2.0 * t1 {
            0.0
        } else if t < t1 {
            self.amplitude * t / t1
        } else {
            self.amplitude * (2.0 - t / t1)
        }
    }

    /// The three ramp weights and shifts: f = Σ c_k ramp(t − s_k).
    fn ramps(&self) -> [(f64, f64); 3] {
        let a = self.amplitude / self.peak_time;
        [
            (a, 0.0),
            (-2.0 * a, self.peak_time),
            (a, 2.0 * self.peak_time),
        ]
    }
}

/// Default number of Gauss–Legendre points per θ panel (see [`LambHalfSpace::with_theta_order`]).
pub const DEFAULT_THETA_ORDER: usize = 24;

/// Homogeneous Poisson-solid half-space with Pekeris' closed-form surface response.
#[derive(Clone, Debug)]
pub struct LambHalfSpace {
    lambda: f64,
    mu: f64,
    rho: f64,
    cs: f64,
    rule: Vec<(f64, f64)>,
}

impl LambHalfSpace {
    /// Validates λ, μ, ρ (finite; μ > 0, ρ > 0; |λ − μ| ≤ 1e-12 μ, i.e. ν = 1/4).
    /// The wave speeds are then c_s = √(μ/ρ), c_p = √3 c_s exactly.
    pub fn new(lambda: f64, mu: f64, rho: f64) -> Result<Self, AnalyticError> {
        for (name, value) in [("lambda", lambda), ("mu", mu), ("rho", rho)] {
            if !value.is_finite() {
                return Err(AnalyticError::NonFinite { name, value });
            }
        }
        for (name, value) in [("mu", mu), ("rho", rho)] {
            if value <= 0.0 {
                return Err(AnalyticError::NonPositive { name, value });
            }
        }
        if (lambda - mu).abs() > 1e-12 * mu {
            return Err(AnalyticError::NotPoissonSolid { lambda, mu });
        }
        Ok(Self {
            lambda,
            mu,
            rho,
            cs: (mu / rho).sqrt(),
            rule: quad::clustered_rule(DEFAULT_THETA_ORDER),
        })
    }

    /// Same medium with `n` Gauss–Legendre points per θ panel (default
    /// [`DEFAULT_THETA_ORDER`]; only affects the patch responses).
    pub fn with_theta_order(mut self, n: usize) -> Self {
        self.rule = quad::clustered_rule(n.max(1));
        self
    }

    /// λ as given.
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
    /// Poisson's ratio of the closed form, 1/4.
    pub fn poisson_ratio(&self) -> f64 {
        0.25
    }
    /// P speed c_p = √3 c_s.
    pub fn c_p(&self) -> f64 {
        self.cs / pekeris::tau_p()
    }
    /// S speed c_s = √(μ/ρ).
    pub fn c_s(&self) -> f64 {
        self.cs
    }
    /// Rayleigh speed c_R = c_s √(2 − 2/√3).
    pub fn c_r(&self) -> f64 {
        self.cs / pekeris::tau_r()
    }

    // ---------------------------------------------------------------- point force

    /// u_z at surface distance r > 0, time t, for a unit point force with Heaviside time
    /// dependence: G(c_s t/r)/(π μ r) (Pekeris 1955). Exactly 0 for t < r/c_p; singular
    /// (→ −∞) as t → (r/c_R)⁻; at t = r/c_R exactly and after, the static value 3/(8πμr).
    /// Returns +∞ for r = 0, t > 0, and 0 for t ≤ 0.
    pub fn point_step_uz(&self, r: f64, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t <= 0.0 {
            return 0.0;
        }
        if r == 0.0 {
            return f64::INFINITY;
        }
        let r = r.abs();
        pekeris::g(self.cs * t / r) / (PI * self.mu * r)
    }

    /// ∂/∂t of [`Self::point_step_uz`] (classical derivative, G′(τ) c_s/(π μ r²)); it excludes
    /// the non-integrable Rayleigh jump at t = r/c_R and is 0 for t ≥ r/c_R.
    pub fn point_step_vz(&self, r: f64, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t <= 0.0 {
            return 0.0;
        }
        if r == 0.0 {
            return 0.0;
        }
        let r = r.abs();
        pekeris::g_prime(self.cs * t / r) * self.cs / (PI * self.mu * r * r)
    }

    /// ∫₀ᵗ [`Self::point_step_uz`](r, s) ds = G₁(c_s t/r)/(π μ c_s) (closed form), the response
    /// to a unit-slope ramp force. Finite (continuous) through the Rayleigh arrival.
    pub fn point_ramp_uz(&self, r: f64, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t <= 0.0 {
            return 0.0;
        }
        if r == 0.0 {
            return f64::INFINITY;
        }
        pekeris::g1(self.cs * t / r.abs()) / (PI * self.mu * self.cs)
    }

    /// Static (Boussinesq) limit (1 − ν)/(2πμr) of a unit point force.
    pub fn point_static_uz(&self, r: f64) -> f64 {
        0.375 / (PI * self.mu * r.abs())
    }

    /// (u_z, v_z) for a point force with triangular time function `tri`.
    /// v_z is singular at the three Rayleigh arrivals r/c_R + {0, t₁, 2t₁}.
    pub fn point_triangle(&self, r: f64, tri: &Triangle, t: f64) -> (f64, f64) {
        let mut u = 0.0;
        let mut v = 0.0;
        for (c, s) in tri.ramps() {
            let ts = t - s;
            if ts > 0.0 {
                u += c * self.point_ramp_uz(r, ts);
                v += c * self.point_step_uz(r, ts);
            }
        }
        (u, v)
    }

    // ---------------------------------------------------------------- rectangular patch

    fn patch_eval(&self, patch: &RectPatch, rec: [f64; 2], t: f64, want: Want) -> patch::Sums {
        let mut s = patch_sums(self.cs, patch, rec, t, want, &self.rule);
        let f = 1.0 / (PI * self.mu);
        s.step *= f;
        s.ramp *= f;
        s.vel *= f;
        s
    }

    /// u_z at `receiver` for a unit traction on `patch` with Heaviside time dependence:
    /// ∫_patch point_step_uz(|x − y|, t) dA_y. Exactly 0 for t ≤ dist(receiver, patch)/c_p.
    pub fn patch_step_uz(&self, patch: &RectPatch, receiver: [f64; 2], t: f64) -> f64 {
        let w = Want {
            step: true,
            ..Default::default()
        };
        self.patch_eval(patch, receiver, t, w).step
    }

    /// ∂/∂t of [`Self::patch_step_uz`] (closed-form radial kernel K, see [`pekeris::k_vel`]).
    /// Log-singular at the instants when the Rayleigh circle c_R t is tangent to an edge.
    pub fn patch_step_vz(&self, patch: &RectPatch, receiver: [f64; 2], t: f64) -> f64 {
        let w = Want {
            vel: true,
            ..Default::default()
        };
        self.patch_eval(patch, receiver, t, w).vel
    }

    /// (u_z, v_z) = (S, ∂S/∂t) for a Heaviside unit traction on `patch`.
    pub fn patch_step(&self, patch: &RectPatch, receiver: [f64; 2], t: f64) -> (f64, f64) {
        let w = Want {
            step: true,
            vel: true,
            ..Default::default()
        };
        let s = self.patch_eval(patch, receiver, t, w);
        (s.step, s.vel)
    }

    /// ∫₀ᵗ [`Self::patch_step_uz`] ds: response to a unit-slope ramp traction on `patch`.
    pub fn patch_ramp_uz(&self, patch: &RectPatch, receiver: [f64; 2], t: f64) -> f64 {
        let w = Want {
            ramp: true,
            ..Default::default()
        };
        self.patch_eval(patch, receiver, t, w).ramp
    }

    /// Static (Boussinesq) limit (1 − ν)/(2πμ) ∫_patch dA/|x − y| (exact closed form).
    pub fn patch_static_uz(&self, patch: &RectPatch, receiver: [f64; 2]) -> f64 {
        0.375 / (PI * self.mu) * inv_r_integral(patch, receiver)
    }

    /// (u_z, v_z) at `receiver` for traction `tri`(t) on `patch`:
    /// u = a[R(t) − 2R(t−t₁) + R(t−2t₁)], v = a[S(t) − 2S(t−t₁) + S(t−2t₁)].
    pub fn patch_triangle(
        &self,
        patch: &RectPatch,
        receiver: [f64; 2],
        tri: &Triangle,
        t: f64,
    ) -> (f64, f64) {
        let want = Want {
            step: true,
            ramp: true,
            vel: false,
        };
        let mut u = 0.0;
        let mut v = 0.0;
        for (c, s) in tri.ramps() {
            let ts = t - s;
            if ts > 0.0 {
                let q = self.patch_eval(patch, receiver, ts, want);
                u += c * q.ramp;
                v += c * q.step;
            }
        }
        (u, v)
    }

    /// [`Self::patch_triangle`] at every time of `times`.
    pub fn series(
        &self,
        patch: &RectPatch,
        receiver: [f64; 2],
        tri: &Triangle,
        times: &[f64],
    ) -> Vec<(f64, f64)> {
        times
            .iter()
            .map(|&t| self.patch_triangle(patch, receiver, tri, t))
            .collect()
    }

    /// [`Self::patch_step`] (Heaviside unit traction: u = S, v = ∂S/∂t) at every time of `times`.
    pub fn step_series(
        &self,
        patch: &RectPatch,
        receiver: [f64; 2],
        times: &[f64],
    ) -> Vec<(f64, f64)> {
        times
            .iter()
            .map(|&t| self.patch_step(patch, receiver, t))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        assert!(LambHalfSpace::new(1.0, 1.0, 1.0).is_ok());
        assert!(LambHalfSpace::new(1.0 + 5e-13, 1.0, 1.0).is_ok());
        let e = LambHalfSpace::new(2.0, 1.0, 1.0).unwrap_err();
        assert!(matches!(e, AnalyticError::NotPoissonSolid { .. }));
        assert!(e.to_string().contains("ν = 1/4"), "{e}");
        assert!(matches!(
            LambHalfSpace::new(1.0, 1.0, 0.0),
            Err(AnalyticError::NonPositive { name: "rho", .. })
        ));
        assert!(matches!(
            LambHalfSpace::new(0.0, 0.0, 1.0),
            Err(AnalyticError::NonPositive { name: "mu", .. })
        ));
        assert!(matches!(
            LambHalfSpace::new(f64::NAN, 1.0, 1.0),
            Err(AnalyticError::NonFinite { name: "lambda", .. })
        ));
        let m = LambHalfSpace::new(4.0, 4.0, 2.0).unwrap();
        assert!((m.c_s() - 2f64.sqrt()).abs() < 1e-15);
        assert!((m.c_p() - 6f64.sqrt()).abs() < 1e-14); // √((λ+2μ)/ρ) = √6
        assert!((m.c_r() / m.c_s() - (2.0 - 2.0 / 3f64.sqrt()).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn triangle_value() {
        let t = Triangle {
            peak_time: 2.0,
            amplitude: 3.0,
        };
        assert_eq!(t.value(-1.0), 0.0);
        assert!((t.value(1.0) - 1.5).abs() < 1e-15);
        assert!((t.value(3.0) - 1.5).abs() < 1e-15);
        assert_eq!(t.value(4.0), 0.0);
        // ramp decomposition reproduces f
        for &x in &[0.3, 1.9, 2.0, 2.7, 3.99, 5.0] {
            let f: f64 = t.ramps().iter().map(|(c, s)| c * (x - s).max(0.0)).sum();
            assert!((f - t.value(x)).abs() < 1e-14, "{x}");
        }
    }
}
