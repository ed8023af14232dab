//! Smoothing kernels W(x, h) = σ w(v) / h³, v = |x|/h, with analytic derivatives.

use spm_core::{Mat3, Vec3};

/// The radial profile of a kernel and its derivatives at one `v = r/h`, each finite at v = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// w(v).
    pub w: f64,
    /// w'(v).
    pub dw: f64,
    /// w'(v)/v, with its limit at v = 0.
    pub dw_over_v: f64,
    /// w''(v).
    pub d2w: f64,
}

/// A radial smoothing kernel `W(x, h) = σ w(|x|/h) / h³` in 3-D, normalised so ∫W = 1.
///
/// Implementors give the dimensionless profile; value, gradient, Hessian and Laplacian in
/// physical units are provided. Gradient and Hessian are taken with respect to the
/// kernel's argument `x` (eq. 12: `W_,j(x − y) = ∂W/∂(x_j − y_j)`).
pub trait Kernel: Send + Sync {
    /// Support radius over h (W = 0 for |x| ≥ support·h).
    fn support(&self) -> f64;
    /// The normalisation σ.
    fn sigma(&self) -> f64;
    /// The profile at `v ≥ 0` (all zero for v ≥ support).
    fn profile(&self, v: f64) -> Profile;

    /// W(x, h).
    fn value(&self, x: &Vec3, h: f64) -> f64 {
        self.sigma() * self.profile(x.norm() / h).w / (h * h * h)
    }

    /// ∇W(x, h) = σ w'(v) x / (h⁴ r), zero at x = 0.
    fn gradient(&self, x: &Vec3, h: f64) -> Vec3 {
        let p = self.profile(x.norm() / h);
        // w'(v) x/(h r) = (w'(v)/v) x / h²
        x * (self.sigma() * p.dw_over_v / (h * h * h * h * h))
    }

    /// W_,ij(x, h) = σ [ (w'' − w'/v) x_i x_j / r² + (w'/v) δ_ij ] / h⁵, with the r = 0 limit
    /// σ w''(0) δ_ij / h⁵.
    fn hessian(&self, x: &Vec3, h: f64) -> Mat3 {
        let r = x.norm();
        let p = self.profile(r / h);
        let scale = self.sigma() / (h * h * h * h * h);
        let mut m = Mat3::identity() * (p.dw_over_v * scale);
        if r > 0.0 {
            let e = x / r;
            m += e * e.transpose() * ((p.d2w - p.dw_over_v) * scale);
        }
        m
    }

    /// The Laplacian W_,jj = σ (w'' + 2 w'/v) / h⁵.
    fn laplacian(&self, x: &Vec3, h: f64) -> f64 {
        let p = self.profile(x.norm() / h);
        self.sigma() * (p.d2w + 2.0 * p.dw_over_v) / (h * h * h * h * h)
    }

    /// ∫ W over a plane through the kernel's centre, times h: 2πσ ∫₀^s w(v) v dv.
    /// For the cubic spline 0.7, hence S = h/0.7 = 10h/7 (eq. 41).
    fn plane_integral_times_h(&self) -> f64;
}

/// The cubic spline of eq. (39) (Monaghan & Lattanzio 1985; Randles & Libersky 1996):
/// w(v) = 1 − 3v²/2 + 3v³/4 on [0, 1), (2 − v)³/4 on [1, 2), 0 beyond; σ = 1/π.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    fn support(&self) -> f64 {
        2.0
    }
    fn sigma(&self) -> f64 {
        std::f64::consts::FRAC_1_PI
    }
    #[inline]
    fn profile(&self, v: f64) -> Profile {
        if v < 1.0 {
            Profile {
                w: 1.0 - 1.5 * v * v + 0.75 * v * v * v,
                dw: -3.0 * v + 2.25 * v * v,
                dw_over_v: -3.0 + 2.25 * v,
                d2w: -3.0 + 4.5 * v,
            }
        } else if v < 2.0 {
            let q = 2.0 - v;
            Profile {
                w: 0.25 * q * q * q,
                dw: -0.75 * q * q,
                dw_over_v: -0.75 * q * q / v,
                d2w: 1.5 * q,
            }
        } else {
            Profile {
                w: 0.0,
                dw: 0.0,
                dw_over_v: 0.0,
                d2w: 0.0,
            }
        }
    }
    fn plane_integral_times_h(&self) -> f64 {
        // 2π (1/π) (∫₀¹ (v − 1.5v³ + 0.75v⁴) dv + ∫₁² (2−v)³ v/4 dv) = 2 (0.275 + 0.075)
        0.7
    }
}

/// The kernel of a scene.
pub fn kernel_of(kind: spm_scene::spec::KernelType) -> Box<dyn Kernel> {
    match kind {
        spm_scene::spec::KernelType::CubicSpline => Box::new(CubicSpline),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint sums over a cube grid of side 2·support·h with m cells per side.
    fn moments(k: &dyn Kernel, h: f64, m: usize) -> (f64, Vec3) {
        let l = 2.0 * k.support() * h;
        let d = l / m as f64;
        let (mut s0, mut s1) = (0.0, Vec3::zeros());
        for i in 0..m {
            for j in 0..m {
                for q in 0..m {
                    let x = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, q as f64 + 0.5) * d
                        - Vec3::repeat(l / 2.0);
                    let w = k.value(&x, h) * d * d * d;
                    s0 += w;
                    s1 += x * w;
                }
            }
        }
        (s0, s1)
    }

    #[test]
    fn unit_integral_and_zero_first_moments() {
        // The midpoint rule on a C² kernel with a piecewise-cubic profile: the error of ∫W is
        // O(d²) (measured: 1.3e-4 at m = 80 cells per 4h, falling 4x per halving). Zero first
        // moments hold to rounding by the grid's symmetry.
        let (s0, s1) = moments(&CubicSpline, 0.7, 80);
        assert!((s0 - 1.0).abs() < 3e-4, "∫W = {s0}");
        let (s0_fine, _) = moments(&CubicSpline, 0.7, 160);
        assert!(
            (s0_fine - 1.0).abs() < 0.3 * (s0 - 1.0).abs(),
            "second order: {s0} -> {s0_fine}"
        );
        assert!(s1.norm() < 1e3 * f64::EPSILON, "first moments {s1}");
    }

    #[test]
    fn plane_integral_is_0_7_over_h() {
        // Radial integral ∫₀^2h W(r) 2πr dr by Gauss–Legendre on each polynomial piece (exact).
        let h = 1.3;
        let k = CubicSpline;
        let gl = spm_core::quadrature::GaussLegendre::new(8);
        let f = |r: f64| k.value(&Vec3::new(r, 0.0, 0.0), h) * 2.0 * std::f64::consts::PI * r;
        let s = gl.integrate(0.0, h, f) + gl.integrate(h, 2.0 * h, f);
        assert!(
            (s * h - 0.7).abs() < 8.0 * f64::EPSILON,
            "plane integral · h = {}",
            s * h
        );
        assert_eq!(k.plane_integral_times_h(), 0.7);
    }

    #[test]
    fn derivatives_match_central_differences() {
        // Central differences of step δ have truncation error ≤ δ² max|W'''|/6 and rounding
        // error ≈ ε max|W|/δ; with δ = 1e-5 h both are below 1e-7 of the derivative scale.
        let k = CubicSpline;
        let h = 0.8;
        let d = 1e-5 * h;
        let pts = [
            Vec3::new(0.3, -0.2, 0.5),
            Vec3::new(1.1, 0.4, -0.3),
            Vec3::new(0.05, 0.02, -0.01),
            Vec3::new(-0.9, 0.9, 0.6),
        ];
        let gscale = k.gradient(&Vec3::new(0.5 * h, 0.0, 0.0), h).norm();
        let hscale = 3.0 / (std::f64::consts::PI * h.powi(5));
        for x in pts {
            let g = k.gradient(&x, h);
            let hs = k.hessian(&x, h);
            for j in 0..3 {
                let mut e = Vec3::zeros();
                e[j] = d;
                let fd = (k.value(&(x + e), h) - k.value(&(x - e), h)) / (2.0 * d);
                assert!(
                    (fd - g[j]).abs() < 1e-7 * gscale,
                    "∂W/∂x{j} at {x}: fd {fd} vs {}",
                    g[j]
                );
                let fdg = (k.gradient(&(x + e), h) - k.gradient(&(x - e), h)) / (2.0 * d);
                for i in 0..3 {
                    assert!(
                        (fdg[i] - hs[(i, j)]).abs() < 1e-7 * hscale,
                        "W_,{i}{j} at {x}"
                    );
                }
            }
            assert!((hs.trace() - k.laplacian(&x, h)).abs() < 1e-13 * hscale);
        }
        // r = 0 limit: W_,ij(0) = −3 δ_ij / (π h⁵), ∇W(0) = 0.
        let h0 = k.hessian(&Vec3::zeros(), h);
        assert!(
            (h0 - Mat3::identity() * (-3.0 / (std::f64::consts::PI * h.powi(5)))).norm()
                < 1e-15 * hscale
        );
        assert_eq!(k.gradient(&Vec3::zeros(), h), Vec3::zeros());
    }

    #[test]
    fn vanishes_beyond_the_support() {
        let k = CubicSpline;
        for r in [2.0, 2.0 + 1e-12, 2.5, 100.0] {
            let x = Vec3::new(r, 0.0, 0.0) * 0.9;
            assert_eq!(k.value(&x, 0.9), 0.0);
            assert_eq!(k.gradient(&x, 0.9), Vec3::zeros());
            assert_eq!(k.hessian(&x, 0.9), Mat3::zeros());
        }
        // C² at v = 1 and continuity at v = 2.
        let (a, b) = (k.profile(1.0 - 1e-14), k.profile(1.0));
        assert!(
            (a.w - b.w).abs() < 1e-13
                && (a.dw - b.dw).abs() < 1e-13
                && (a.d2w - b.d2w).abs() < 1e-12
        );
        assert!(k.profile(2.0 - 1e-12).w < 1e-30);
    }
}
