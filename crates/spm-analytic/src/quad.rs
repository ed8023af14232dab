//! Gauss–Legendre nodes and the end-point clustering map used by the patch quadrature.
//!
//! A rule of its own, not `spm_core::quadrature`: the analytic references are the
//! independent check of the operators and depend on no operator crate (spm-core holds the
//! operator types and their products). The two rules agree to rounding; some weights differ
//! in the last bits (here P_n' is taken at the last Newton iterate).

/// n-point Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n, ~1e-16 accurate).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n >= 1);
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for kk in 2..=n {
                let kf = kk as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_n(z), p0 = P_{n−1}(z)
            let pn = if n == 1 { z } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = nf * (z * pn - pm) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// Nodes u ∈ (0,1) of the Gauss–Legendre rule composed with the cubic end-point map
/// m(u) = 3u² − 2u³: returns pairs (m(u_k), w_k m'(u_k)) so that
/// ∫₀¹ f(s) ds ≈ Σ_k f(m_k) W_k. The map turns √(s) and 1/√(s) end-point behaviour
/// (at either end) into analytic integrands, so convergence stays exponential.
pub fn clustered_rule(n: usize) -> Vec<(f64, f64)> {
    let (x, w) = gauss_legendre(n);
    x.iter()
        .zip(&w)
        .map(|(&xi, &wi)| {
            let u = 0.5 * (xi + 1.0);
            (u * u * (3.0 - 2.0 * u), 0.5 * wi * 6.0 * u * (1.0 - u))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gl_exact_for_polynomials() {
        for n in [1usize, 2, 5, 16, 33] {
            let (x, w) = gauss_legendre(n);
            for deg in 0..(2 * n) {
                let q: f64 = x
                    .iter()
                    .zip(&w)
                    .map(|(xi, wi)| wi * xi.powi(deg as i32))
                    .sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!((q - exact).abs() < 1e-14, "n={n} deg={deg}: {q}");
            }
        }
    }

    #[test]
    fn clustered_handles_sqrt_ends() {
        // ∫₀¹ 1/√(s(1−s)) ds = π, ∫₀¹ √s ds = 2/3.
        let r = clustered_rule(24);
        let q: f64 = r.iter().map(|(s, w)| w / (s * (1.0 - s)).sqrt()).sum();
        assert!((q - std::f64::consts::PI).abs() < 1e-13, "{q}");
        let q: f64 = r.iter().map(|(s, w)| w * s.sqrt()).sum();
        assert!((q - 2.0 / 3.0).abs() < 1e-14, "{q}");
    }
}
