//! Source time functions X₀(t) for the whole-space ([`crate::stokes`]) and layered-column
//! ([`crate::layered`]) references.
//!
//! A reference needs X₀ and its time derivatives (the far field of a moment tensor is Ṁ, its
//! particle velocity M̈), where X₀ vanishes (causality, and the lower limit of the near-field
//! integral of [`crate::stokes`]), when it has settled to a constant, and the shortest time
//! over which it varies (the panel length of that integral's Gauss–Legendre quadrature).
//! [`SourceTime`] asks for exactly these; [`Gaussian`], [`Ricker`] and [`ErfStep`] implement
//! it, and a caller can implement it for a function of their own.
//!
//! # Support of the three functions given here
//!
//! All three contain exp(−x²) with x = (t − t₀)/σ. For |x| ≥ [`UNDERFLOW_X`] = 27.5,
//! exp(−x²) < 1e-328 is below the smallest positive subnormal `f64` (4.9e-324): the value
//! rounds to exactly 0. [`SourceTime::support_start`] = t₀ − 27.5σ and
//! [`SourceTime::settle_time`] = t₀ + 27.5σ are therefore exact statements about the `f64`
//! functions (the implementations return exactly 0, resp. the final constant, beyond them),
//! and the mathematical functions differ from that by less than 1e-328 of their peak. A
//! simulation that starts at rest at t = 0 matches them when t₀ ≥ 27.5σ; for a smaller t₀ the
//! omitted part before 0 is exp(−(t₀/σ)²) of the peak (1e-7 for t₀ = 4σ).

use std::f64::consts::PI;

/// |x| beyond which exp(−x²) underflows to 0 in `f64` (exp(−756.25) ≈ 4e-329).
pub const UNDERFLOW_X: f64 = 27.5;

/// 2/√π.
const TWO_OVER_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

/// A source time function X₀(t) and what the references need to know of it.
///
/// Contract (the references rely on it; the accuracy stated in [`crate::stokes`] assumes it):
/// * `value`, `derivative`, `second_derivative` are X₀, Ẋ₀, Ẍ₀ (consistent with each other);
/// * all three are exactly 0 for t < `support_start()` (f64::NEG_INFINITY if X₀ never
///   vanishes);
/// * X₀ is constant (Ẋ₀ = Ẍ₀ = 0) for t > `settle_time()` (f64::INFINITY, the default, if it
///   never settles);
/// * on [support_start, settle_time] X₀ is smooth (analytic) and varies on no time scale
///   shorter than `time_scale()` (σ of a Gaussian, 1/(π f_peak) of a Ricker).
pub trait SourceTime {
    /// X₀(t).
    fn value(&self, t: f64) -> f64;
    /// dX₀/dt.
    fn derivative(&self, t: f64) -> f64;
    /// d²X₀/dt² (needed by the particle velocity of a moment tensor, whose far field is Ṁ).
    fn second_derivative(&self, t: f64) -> f64;
    /// X₀ = Ẋ₀ = Ẍ₀ = 0 for t < this.
    fn support_start(&self) -> f64;
    /// X₀ is constant for t > this (default: never, +∞).
    fn settle_time(&self) -> f64 {
        f64::INFINITY
    }
    /// Shortest time over which X₀ varies; the near-field quadrature uses panels no longer.
    fn time_scale(&self) -> f64;

    /// The `order`-th derivative (0, 1 or 2; panics otherwise).
    fn nth(&self, order: usize, t: f64) -> f64 {
        match order {
            0 => self.value(t),
            1 => self.derivative(t),
            2 => self.second_derivative(t),
            _ => panic!("SourceTime::nth: order {order} > 2"),
        }
    }
}

/// Gaussian pulse X₀(t) = exp(−((t − t₀)/σ)²), peak 1 at t₀ (σ > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gaussian {
    /// t₀: time of the peak.
    pub t0: f64,
    /// σ: the pulse falls to 1/e at t₀ ± σ. Must be > 0.
    pub sigma: f64,
}

impl Gaussian {
    /// The pulse exp(−((t − t₀)/σ)²).
    pub fn new(t0: f64, sigma: f64) -> Self {
        Self { t0, sigma }
    }
}

impl SourceTime for Gaussian {
    fn value(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.sigma;
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        (-x * x).exp()
    }
    fn derivative(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.sigma;
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        -2.0 * x * (-x * x).exp() / self.sigma
    }
    fn second_derivative(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.sigma;
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        (4.0 * x * x - 2.0) * (-x * x).exp() / (self.sigma * self.sigma)
    }
    fn support_start(&self) -> f64 {
        self.t0 - UNDERFLOW_X * self.sigma
    }
    fn settle_time(&self) -> f64 {
        self.t0 + UNDERFLOW_X * self.sigma
    }
    fn time_scale(&self) -> f64 {
        self.sigma
    }
}

/// Ricker wavelet X₀(t) = (1 − 2x²) exp(−x²), x = π f_p (t − t₀): peak 1 at t₀, peak
/// frequency f_p of its amplitude spectrum, zero mean (X₀ ends where it started, at 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ricker {
    /// t₀: time of the central peak.
    pub t0: f64,
    /// f_p > 0: peak frequency (Hz if t is in s).
    pub f_peak: f64,
}

impl Ricker {
    /// The Ricker wavelet of peak frequency `f_peak` centred at `t0`.
    pub fn new(t0: f64, f_peak: f64) -> Self {
        Self { t0, f_peak }
    }
    fn x(&self, t: f64) -> f64 {
        PI * self.f_peak * (t - self.t0)
    }
}

impl SourceTime for Ricker {
    fn value(&self, t: f64) -> f64 {
        let x = self.x(t);
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        (1.0 - 2.0 * x * x) * (-x * x).exp()
    }
    fn derivative(&self, t: f64) -> f64 {
        let x = self.x(t);
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        let w = PI * self.f_peak;
        w * 2.0 * x * (2.0 * x * x - 3.0) * (-x * x).exp()
    }
    fn second_derivative(&self, t: f64) -> f64 {
        let x = self.x(t);
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        let w = PI * self.f_peak;
        let x2 = x * x;
        w * w * (-8.0 * x2 * x2 + 24.0 * x2 - 6.0) * (-x2).exp()
    }
    fn support_start(&self) -> f64 {
        self.t0 - UNDERFLOW_X / (PI * self.f_peak)
    }
    fn settle_time(&self) -> f64 {
        self.t0 + UNDERFLOW_X / (PI * self.f_peak)
    }
    fn time_scale(&self) -> f64 {
        1.0 / (PI * self.f_peak)
    }
}

/// Smooth step X₀(t) = ½ [1 + erf((t − t₀)/σ)] = ∫_{−∞}^t exp(−((s − t₀)/σ)²) ds/(σ√π):
/// the integral of the unit-area [`Gaussian`]; rises from 0 to 1 around t₀ (σ > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErfStep {
    /// t₀: time of the half rise.
    pub t0: f64,
    /// σ: width of the rise (X₀ goes from 0.079 to 0.921 on [t₀ − σ, t₀ + σ]). Must be > 0.
    pub sigma: f64,
}

impl ErfStep {
    /// The step ½ [1 + erf((t − t₀)/σ)].
    pub fn new(t0: f64, sigma: f64) -> Self {
        Self { t0, sigma }
    }
}

impl SourceTime for ErfStep {
    fn value(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.sigma;
        if x <= -UNDERFLOW_X {
            return 0.0;
        }
        if x >= UNDERFLOW_X {
            return 1.0;
        }
        0.5 * erfc(-x)
    }
    fn derivative(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.sigma;
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        0.5 * TWO_OVER_SQRT_PI * (-x * x).exp() / self.sigma
    }
    fn second_derivative(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.sigma;
        if x.abs() >= UNDERFLOW_X {
            return 0.0;
        }
        -TWO_OVER_SQRT_PI * x * (-x * x).exp() / (self.sigma * self.sigma)
    }
    fn support_start(&self) -> f64 {
        self.t0 - UNDERFLOW_X * self.sigma
    }
    fn settle_time(&self) -> f64 {
        self.t0 + UNDERFLOW_X * self.sigma
    }
    fn time_scale(&self) -> f64 {
        self.sigma
    }
}

/// erf(x) = (2/√π) ∫₀ˣ exp(−s²) ds, to ≤ 4e-16 absolute (see [`erfc`]).
pub fn erf(x: f64) -> f64 {
    if x.abs() < 2.5 {
        erf_series(x)
    } else {
        x.signum() * (1.0 - erfc_cf(x.abs()))
    }
}

/// erfc(x) = 1 − erf(x), to ~1e-15 relative for x ≥ 2.5 and ≤ 4e-16 absolute elsewhere.
///
/// |x| < 2.5: erf(x) = (2/√π) x e^{−x²} Σₙ (2x²)ⁿ / (1·3·5⋯(2n+1)) (positive terms, no
/// cancellation; Abramowitz & Stegun 7.1.6); |x| ≥ 2.5: the continued fraction
/// erfc(x) = e^{−x²}/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + ⋯)))) (A&S 7.1.14), evaluated
/// by the modified Lentz method. erfc(−x) = 2 − erfc(x).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x.abs() < 2.5 {
        1.0 - erf_series(x)
    } else if x > 0.0 {
        erfc_cf(x)
    } else {
        2.0 - erfc_cf(-x)
    }
}

fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut n = 0.0;
    while term > 1e-17 * sum {
        n += 1.0;
        term *= 2.0 * x2 / (2.0 * n + 1.0);
        sum += term;
    }
    TWO_OVER_SQRT_PI * x * (-x2).exp() * sum
}

/// erfc(x) for x ≥ 2.5 by the continued fraction (modified Lentz).
fn erfc_cf(x: f64) -> f64 {
    if x >= UNDERFLOW_X {
        return 0.0;
    }
    // K = 1/(x + a₁/(x + a₂/(x + ⋯))), aₖ = k/2.
    let tiny = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    for k in 1..500 {
        let a = 0.5 * k as f64;
        d = x + a * d;
        d = if d.abs() < tiny { 1.0 / tiny } else { 1.0 / d };
        c = x + a / c;
        if c.abs() < tiny {
            c = tiny;
        }
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x * x).exp() / (PI.sqrt() * f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_reference_values() {
        // Reference values: Python's math.erf / math.erfc (C library, correctly rounded to
        // ~1 ulp).
        let cases = [
            (0.0, 0.0, 1.0),
            (0.1, 0.1124629160182849, 0.8875370839817152),
            (0.5, 0.5204998778130465, 0.4795001221869535),
            (1.0, 0.8427007929497149, 0.15729920705028513),
            (2.0, 0.9953222650189527, 0.004677734981047265),
            (2.4, 0.999311486103355, 0.0006885138966450789),
            (2.6, 0.9997639655834707, 0.00023603441652934908),
            (3.0, 0.9999779095030014, 2.2090496998585438e-05),
            (5.0, 0.9999999999984626, 1.5374597944280351e-12),
            (10.0, 1.0, 2.088487583762545e-45),
            (26.0, 1.0, 5.663192408856143e-296),
        ];
        for (x, e, ec) in cases {
            assert!((erf(x) - e).abs() < 4e-16, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + e).abs() < 4e-16);
            let rel = (erfc(x) - ec).abs() / ec;
            let tol = if x >= 2.5 { 1e-14 } else { 4e-16 / ec };
            assert!(rel < tol, "erfc({x}) = {} vs {ec}: {rel:e}", erfc(x));
            assert!((erfc(-x) - (2.0 - ec)).abs() < 9e-16); // 2 ulp of 2
        }
    }

    /// Central differences of value and derivative reproduce derivative and second derivative.
    fn check_derivatives(s: &dyn SourceTime, t: &[f64]) {
        let h = 1e-5 * s.time_scale();
        for &t in t {
            let d = (s.value(t + h) - s.value(t - h)) / (2.0 * h);
            let dd = (s.derivative(t + h) - s.derivative(t - h)) / (2.0 * h);
            let ts = s.time_scale();
            assert!((d - s.derivative(t)).abs() * ts < 1e-8, "{t}: {d}");
            let e2 = (dd - s.second_derivative(t)).abs() * ts * ts;
            assert!(e2 < 1e-8, "{t}: {dd} vs {}: {e2:e}", s.second_derivative(t));
        }
    }

    #[test]
    fn derivatives_are_consistent() {
        let ts = [0.3, 0.9, 1.0, 1.1, 1.7, 2.5];
        check_derivatives(&Gaussian::new(1.0, 0.3), &ts);
        check_derivatives(&Ricker::new(1.0, 1.5), &ts);
        check_derivatives(&ErfStep::new(1.0, 0.3), &ts);
        // The step is the integral of the unit-area Gaussian.
        let (g, s) = (Gaussian::new(1.0, 0.3), ErfStep::new(1.0, 0.3));
        for t in ts {
            let a = g.value(t) / (0.3 * PI.sqrt());
            assert!((s.derivative(t) - a).abs() < 1e-15);
        }
    }

    #[test]
    fn support_and_settling() {
        let srcs: [&dyn SourceTime; 3] = [
            &Gaussian::new(2.0, 0.1),
            &Ricker::new(2.0, 3.0),
            &ErfStep::new(2.0, 0.1),
        ];
        for s in srcs {
            let (a, b) = (s.support_start(), s.settle_time());
            for t in [a - 1.0, a - 1e-9, a] {
                assert_eq!(
                    (s.value(t), s.derivative(t), s.second_derivative(t)),
                    (0.0, 0.0, 0.0)
                );
            }
            let end = s.value(b);
            assert!(end == 0.0 || end == 1.0);
            for t in [b, b + 1e-9, b + 5.0] {
                assert_eq!(s.value(t), end);
                assert_eq!((s.derivative(t), s.second_derivative(t)), (0.0, 0.0));
            }
            // Just inside the support the functions are below every normal number.
            assert!(s.value(a + 1e-9 * s.time_scale()).abs() < 1e-300);
        }
        assert_eq!(Ricker::new(0.0, 2.0).value(0.0), 1.0);
        // zero crossings at x = ±1/√2, side lobes of −2/e^{3/2} at x = ±√(3/2)
        let r = Ricker::new(0.0, 2.0);
        assert!(r.value(0.5 / (2.0 * PI)) > 0.0 && r.value(1.0 / (2.0 * PI)) < 0.0);
        let lobe = 1.5f64.sqrt() / (2.0 * PI);
        assert!((r.value(lobe) + 2.0 * (-1.5f64).exp()).abs() < 1e-15);
        assert!(r.derivative(lobe).abs() < 1e-14);
    }
}
