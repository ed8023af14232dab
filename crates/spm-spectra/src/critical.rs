//! The critical step Δt_c = Ω_crit/sqrt(max |λ(A)|), A = L/ρ (Ω_crit = 2 for central
//! differences, [`spm_time::Scheme::critical_omega`] for generalized-α), from max |λ(L)| as
//! [`extreme`] computes it once per geometry (stored with the operators): for a symmetric
//! formulation (`galerkin`) Lanczos in the mass inner product with its residual bound
//! ([`crate::lanczos`]), so that Δt_c is computed from an upper bound on max |λ| and
//! Δt ≤ Δt_c holds for the true critical step; for the paper's non-symmetric L power
//! iteration ([`critical_step`], an estimate from below). Gershgorin's bound caps both.

use spm_assembly::{Extreme, ExtremeMethod, Particles, RunOperators, SceneSpec};
use spm_core::{BlockCsr, Par, SplitMix64};
use std::time::Instant;

/// Lanczos stops when its residual bound is within this fraction of the Ritz value: Δt_c is
/// then at most 0.25 % below the one of the exact max |λ|.
pub const LANCZOS_TOLERANCE: f64 = 0.005;

/// Lanczos steps at most (the 43³ Lamb box takes 40 products to LANCZOS_TOLERANCE).
pub const LANCZOS_MAX_STEPS: usize = 120;

/// The extreme eigenvalue of the scene's L ([`Extreme`]): Lanczos in the mass inner product
/// when the formulation is symmetric, else power iteration to a relative change of 1e-4
/// within 400 products; both capped by Gershgorin's bound.
pub fn extreme(
    spec: &SceneSpec,
    particles: &Particles,
    ops: &RunOperators,
    par: Par,
) -> Result<Extreme, spm_scene::SceneError> {
    let t = Instant::now();
    let l = &ops.system;
    let form = spm_assembly::formulation::formulation(spec.formulation.variant);
    let mut e = if form.symmetric() {
        let mass = crate::lanczos::Mass::of(spec, particles, ops, par)?;
        let lanczos = |l: &dyn crate::lanczos::Product| {
            crate::lanczos::lanczos_max(
                l,
                &|x| mass.apply(x),
                LANCZOS_TOLERANCE,
                LANCZOS_MAX_STEPS,
                par,
            )
        };
        // L as assembled: its blocks, or the stencil storage it was written into.
        let (gershgorin, m) = match &ops.stepping {
            Some(s) => (s.gershgorin(), lanczos(s)),
            None => (gershgorin(l), lanczos(l)),
        };
        Extreme {
            method: ExtremeMethod::Lanczos,
            estimate: m.ritz.min(gershgorin),
            bound: m.bound().min(gershgorin),
            gershgorin,
            matvecs: m.matvecs as u32,
            convergence: if m.ritz > 0.0 {
                m.residual / m.ritz
            } else {
                0.0
            },
            seconds: 0.0,
        }
    } else {
        // Power iteration's estimate comes from below; its Gershgorin bound (ρ = 1) is L's.
        // (The paper's formulation writes L's blocks: `stepping` is `None`.)
        let c = critical_step(l, 1.0, 1e-4, 400, par);
        Extreme {
            method: ExtremeMethod::Power,
            estimate: c.lambda_max_abs.min(c.gershgorin),
            bound: c.lambda_max_abs.min(c.gershgorin),
            gershgorin: c.gershgorin,
            matvecs: c.iterations as u32,
            convergence: c.relative_change,
            seconds: 0.0,
        }
    };
    e.seconds = t.elapsed().as_secs_f64();
    Ok(e)
}

/// The critical step of a run and what it was computed from (max |λ(L/ρ)|).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Critical {
    /// The max |λ| that Δt_c is computed from: Lanczos' upper bound (galerkin), power
    /// iteration's estimate (the paper's).
    pub lambda_max_abs: f64,
    /// The estimate of max |λ| itself (the largest Ritz value; power iteration's).
    pub lambda_estimate: f64,
    /// `lanczos` or `power`.
    pub method: ExtremeMethod,
    /// Gershgorin's upper bound max_r Σ_c |A_rc|.
    pub gershgorin: f64,
    /// 2/sqrt(lambda_max_abs): central differences' (see [`Critical::for_scheme`]).
    pub dt_critical: f64,
    /// Products with L.
    pub iterations: usize,
    /// Lanczos: the residual bound relative to the estimate; power iteration: the relative
    /// change of the estimate over the last window.
    pub relative_change: f64,
}

impl Critical {
    /// The critical step of central differences from the stored max |λ(L)| and ρ.
    pub fn from_extreme(e: &Extreme, rho: f64) -> Self {
        let lambda = e.bound / rho;
        Critical {
            lambda_max_abs: lambda,
            lambda_estimate: e.estimate / rho,
            method: e.method,
            gershgorin: e.gershgorin / rho,
            dt_critical: if lambda > 0.0 {
                2.0 / lambda.sqrt()
            } else {
                f64::INFINITY
            },
            iterations: e.matvecs as usize,
            relative_change: e.convergence,
        }
    }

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
    let gershgorin = gershgorin(l);
    let lambda = est / rho;
    Critical {
        lambda_max_abs: lambda,
        lambda_estimate: lambda,
        method: ExtremeMethod::Power,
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

/// Gershgorin's bound max_r Σ_c |L_rc|.
pub fn gershgorin(l: &BlockCsr) -> f64 {
    (0..l.nrows())
        .flat_map(|a| {
            (0..3).map(move |i| {
                l.row(a)
                    .map(|(_, m)| (0..3).map(|j| m[(i, j)].abs()).sum::<f64>())
                    .sum::<f64>()
            })
        })
        .fold(0.0, f64::max)
}
