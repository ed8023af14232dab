//! The critical step Δt_c = Ω_crit/sqrt(max |λ(A)|), A = L/ρ (Ω_crit = 2 for central
//! differences, [`spm_time::Scheme::critical_omega`] for generalized-α), from power
//! iteration (the spectra tools go further), with Gershgorin's bound as a check.

use spm_core::{BlockCsr, Par, SplitMix64};

/// The estimate of max |λ(L/ρ)|.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Critical {
    /// Power-iteration estimate of max |λ| (from below, up to the stopping tolerance).
    pub lambda_max_abs: f64,
    /// Gershgorin's upper bound max_r Σ_c |A_rc|.
    pub gershgorin: f64,
    /// 2/sqrt(lambda_max_abs): central differences' (see [`Critical::for_scheme`]).
    pub dt_critical: f64,
    pub iterations: usize,
    /// Relative change of the estimate over the last window.
    pub relative_change: f64,
}

impl Critical {
    /// The same estimate with `dt_critical` = Ω_crit(scheme)/sqrt(lambda_max_abs).
    pub fn for_scheme(mut self, scheme: spm_time::Scheme) -> Self {
        self.dt_critical *= scheme.critical_omega() / 2.0;
        self
    }
}

/// Power iteration on A = L/ρ from a fixed pseudo-random start (deterministic). The growth
/// factor ‖A x‖/‖x‖ is averaged geometrically over windows of 16 iterations, which converges
/// to |λ_max| also when the dominant eigenvalues are a complex pair; iteration stops when two
/// successive windows agree to `tol` or after `max_iter`.
pub fn critical_step(l: &BlockCsr, rho: f64, tol: f64, max_iter: usize, par: Par) -> Critical {
    let n = 3 * l.nrows();
    let mut rng = SplitMix64::new(0x5eed);
    let mut x: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let nx = norm(&x);
    x.iter_mut().for_each(|a| *a /= nx);
    let mut y = vec![0.0; n];
    const WINDOW: usize = 16;
    let (mut log_sum, mut count) = (0.0, 0);
    let mut prev: Option<f64> = None;
    let (mut est, mut change, mut it) = (0.0, f64::INFINITY, 0);
    while it < max_iter {
        l.mul_vec(&x, &mut y, par);
        let g = norm(&y);
        it += 1;
        if g == 0.0 {
            est = 0.0;
            change = 0.0;
            break;
        }
        log_sum += g.ln();
        count += 1;
        for (a, b) in x.iter_mut().zip(&y) {
            *a = b / g;
        }
        if count == WINDOW {
            let w = (log_sum / WINDOW as f64).exp();
            if let Some(p) = prev {
                change = ((w - p) / w).abs();
                est = w;
                if change < tol {
                    break;
                }
            } else {
                est = w;
            }
            prev = Some(w);
            log_sum = 0.0;
            count = 0;
        }
    }
    let gershgorin = (0..l.nrows())
        .flat_map(|a| {
            (0..3).map(move |i| {
                l.row(a)
                    .map(|(_, m)| (0..3).map(|j| m[(i, j)].abs()).sum::<f64>())
                    .sum::<f64>()
            })
        })
        .fold(0.0, f64::max);
    let lambda = est / rho;
    Critical {
        lambda_max_abs: lambda,
        gershgorin: gershgorin / rho,
        dt_critical: if lambda > 0.0 {
            2.0 / lambda.sqrt()
        } else {
            f64::INFINITY
        },
        iterations: it,
        relative_change: change,
    }
}
