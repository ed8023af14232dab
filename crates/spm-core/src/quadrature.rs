//! Gauss–Legendre quadrature (nodes by Newton's method on the Legendre recurrence): the rule
//! of the assembly's geometric factors (F^V's slice integral) and kernel integrals.
//!
//! spm-analytic keeps a rule of its own (`spm_analytic::quad`): the analytic references are
//! the independent check of the operators and depend on no operator crate, and their rule
//! differs from this one in the last bits of some weights (its P_m' is taken at the last
//! Newton iterate, this one's at the converged node); the operators' digests pin this one.

/// An m-point Gauss–Legendre rule on [−1, 1]; exact for polynomials of degree ≤ 2m − 1.
#[derive(Clone, Debug)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The m-point rule (m ≥ 1); nodes accurate to a few ulps.
    pub fn new(m: usize) -> Self {
        assert!(m >= 1);
        let mut nodes = vec![0.0; m];
        let mut weights = vec![0.0; m];
        for i in 0..m.div_ceil(2) {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre(m, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(m, x);
            dp = if d != 0.0 { d } else { dp };
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[m - 1 - i] = x;
            weights[i] = w;
            weights[m - 1 - i] = w;
        }
        Self { nodes, weights }
    }

    /// ∫_a^b f.
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let (c, r) = (0.5 * (a + b), 0.5 * (b - a));
        let mut s = 0.0;
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            s += w * f(c + r * x);
        }
        s * r
    }

    /// ∫_a^b f with the substitution t = a + (b − a)(3u² − 2u³), whose Jacobian vanishes at
    /// both ends: integrands with (t − a)^{1/2} or (t − a)^{3/2} behaviour at an end converge
    /// much faster.
    pub fn integrate_clustered(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let l = b - a;
        self.integrate(0.0, 1.0, |u| {
            f(a + l * u * u * (3.0 - 2.0 * u)) * 6.0 * l * u * (1.0 - u)
        })
    }
}

/// P_m(x) and P_m'(x).
fn legendre(m: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if m == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=m {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, m as f64 * (x * p1 - p0) / (x * x - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_polynomials_up_to_degree_2m_minus_1() {
        for m in [1, 2, 5, 16, 32] {
            let g = GaussLegendre::new(m);
            for p in 0..2 * m {
                let s = g.integrate(0.0, 1.0, |x| x.powi(p as i32));
                assert!(
                    (s - 1.0 / (p as f64 + 1.0)).abs() < 32.0 * f64::EPSILON,
                    "m={m} p={p}: {s}"
                );
            }
        }
    }
}
