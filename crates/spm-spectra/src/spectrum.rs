//! Spectra of the semi-discrete operator A = L/ρ (eq. 23) and of one full time step.
//!
//! - [`dense_eigenvalues`]: every eigenvalue (faer's dense non-symmetric eigensolver), for
//!   systems up to a few thousand unknowns;
//! - [`arnoldi_extreme`]: the eigenvalue of largest modulus by Arnoldi (modified
//!   Gram–Schmidt with one re-orthogonalisation, Ritz values from faer), for any size;
//! - [`stats`]: the numbers that decide stability: Δt_c = Ω_crit/sqrt(max|λ|) of a named
//!   integrator (Ω_crit = 2 for central differences, 1.549 for generalized-α at ρ_b = 0),
//!   complex and positive-real eigenvalues, near-zero modes, and the growth rate max Re
//!   sqrt(λ) of the undamped scheme's modes e^{st}, s² = λ;
//! - [`amplification_eigenvalues`]: the eigenvalues of the map (uⁿ, uⁿ⁻¹) → (uⁿ⁺¹, uⁿ) of
//!   one full step with the dashpots and the filter: the scheme is stable at Δt when their
//!   largest modulus is ≤ 1; [`alpha_amplification_eigenvalues`] the same for explicit
//!   generalized-α, state (uⁿ⁻¹, uⁿ, Δt vⁿ, Δt² aⁿ).

use faer::Mat;
use serde::Serialize;
use spm_core::{BlockCsr, ComponentOperator, Par, SplitMix64};

/// An eigenvalue (re, im).
pub type Eig = (f64, f64);

fn dense_of(l: &BlockCsr, scale: f64) -> Mat<f64> {
    let n = 3 * l.nrows();
    let mut m = Mat::<f64>::zeros(n, n);
    for (r, c, v) in l.triplets() {
        m[(r, c)] = v * scale;
    }
    m
}

/// The real eigen-decomposition of `m` by faer's dense solver, run sequentially: its
/// parallel split changes the rounding, so sequential, the spectra are the same bit for bit
/// at any thread count (tested, `unit::determinism`). The parallelism is passed here rather
/// than through faer's global setting, which a library must leave to its application.
/// Returns (re, im) of the eigenvalues and, with `vectors`, faer's real eigenvector matrix
/// (a complex pair j, j+1 stored as the real and imaginary parts in columns j and j+1).
fn real_evd(m: &Mat<f64>, vectors: bool) -> (Vec<f64>, Vec<f64>, Option<Mat<f64>>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors};
    let n = m.nrows();
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let mut u = vectors.then(|| Mat::<f64>::zeros(n, n));
    let want = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let par = faer::Par::Seq;
    let scratch =
        evd::evd_scratch::<f64>(n, ComputeEigenvectors::No, want, par, Default::default());
    evd::evd_real(
        m.as_ref(),
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        u.as_mut().map(|u| u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        Default::default(),
    )
    .expect("the dense eigensolver converges");
    let re = s_re.column_vector().iter().copied().collect();
    let im = s_im.column_vector().iter().copied().collect();
    (re, im, u)
}

fn eigvals(m: &Mat<f64>) -> Vec<Eig> {
    let (re, im, _) = real_evd(m, false);
    let mut v: Vec<Eig> = re.into_iter().zip(im).collect();
    sort(&mut v);
    v
}

/// Sorted by real part, then imaginary part (a deterministic order for files and tests).
fn sort(v: &mut [Eig]) {
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
}

/// Every eigenvalue of L/ρ (dense; 3N unknowns, O((3N)³) work).
pub fn dense_eigenvalues(l: &BlockCsr, rho: f64) -> Vec<Eig> {
    eigvals(&dense_of(l, 1.0 / rho))
}

/// The result of [`arnoldi_extreme`].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Extreme {
    /// The Ritz value of largest modulus.
    pub eigenvalue: Eig,
    /// The Krylov dimension it took.
    pub dimension: usize,
    /// The relative change of its modulus from the previous dimension (0 when exact).
    pub relative_change: f64,
}

/// The eigenvalue of largest modulus of L/ρ by Arnoldi, with the Krylov dimension doubled
/// from 32 until the largest Ritz modulus changes by less than `tol` (relative) or the
/// dimension reaches `max_dim` (or 3N, where it is exact).
pub fn arnoldi_extreme(l: &BlockCsr, rho: f64, tol: f64, max_dim: usize, par: Par) -> Extreme {
    let n = 3 * l.nrows();
    let mut rng = SplitMix64::new(0x0a4a_01d1);
    let start: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
    let mut prev: Option<f64> = None;
    let mut m = 32.min(n);
    loop {
        let ritz = arnoldi_ritz(l, rho, &start, m, par);
        let top = ritz.iter().copied().fold((0.0, 0.0), |b: Eig, z| {
            if z.0.hypot(z.1) > b.0.hypot(b.1) {
                z
            } else {
                b
            }
        });
        let modulus = top.0.hypot(top.1);
        let change = prev.map_or(f64::INFINITY, |p| ((modulus - p) / modulus).abs());
        if change < tol || m >= n.min(max_dim) {
            return Extreme {
                eigenvalue: top,
                dimension: m,
                relative_change: if m >= n { 0.0 } else { change },
            };
        }
        prev = Some(modulus);
        m = (2 * m).min(n).min(max_dim);
    }
}

/// Ritz values of an m-step Arnoldi factorisation of L/ρ from `start`.
fn arnoldi_ritz(l: &BlockCsr, rho: f64, start: &[f64], m: usize, par: Par) -> Vec<Eig> {
    let n = start.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let norm = |a: &[f64]| dot(a, a).sqrt();
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(m + 1);
    let s = norm(start);
    q.push(start.iter().map(|x| x / s).collect());
    let mut h = Mat::<f64>::zeros(m, m);
    let mut w = vec![0.0; n];
    let mut steps = m;
    for j in 0..m {
        l.mul_vec(&q[j], &mut w, par);
        w.iter_mut().for_each(|x| *x /= rho);
        for _pass in 0..2 {
            for (i, qi) in q.iter().enumerate() {
                let c = dot(qi, &w);
                if i < m {
                    h[(i, j)] += c;
                }
                for (x, y) in w.iter_mut().zip(qi) {
                    *x -= c * y;
                }
            }
        }
        let beta = norm(&w);
        if j + 1 < m {
            h[(j + 1, j)] = beta;
        }
        if beta <= 1e-14 * (1.0 + h[(j, j)].abs()) {
            // An invariant subspace: its Ritz values are exact eigenvalues.
            steps = j + 1;
            break;
        }
        q.push(w.iter().map(|x| x / beta).collect());
    }
    let hk = Mat::from_fn(steps, steps, |i, j| h[(i, j)]);
    eigvals(&hk)
}

/// The eigenvalues of one full step, (uⁿ, uⁿ⁻¹) → (uⁿ⁺¹, uⁿ), with Δt `dt`, dashpots `c`
/// (per unit mass, 3N) and filter Φ (after the step, new level only):
/// uⁿ⁺¹ = Φ D⁻¹ [(2I + Δt² A) uⁿ − (I − K) uⁿ⁻¹], K = Δt c/2, D = I + K. Dense, 6N unknowns.
pub fn amplification_eigenvalues(
    l: &BlockCsr,
    rho: f64,
    dt: f64,
    c: Option<&[f64]>,
    filter: Option<&ComponentOperator>,
) -> Vec<Eig> {
    let n = 3 * l.nrows();
    let a = dense_of(l, dt * dt / rho);
    let k: Vec<f64> = (0..n).map(|i| c.map_or(0.0, |c| 0.5 * dt * c[i])).collect();
    // Rows of D⁻¹[(2I + Δt²A), −(I − K)].
    let mut top = Mat::<f64>::zeros(n, 2 * n);
    for i in 0..n {
        let d = 1.0 / (1.0 + k[i]);
        for j in 0..n {
            top[(i, j)] = d * (a[(i, j)] + if i == j { 2.0 } else { 0.0 });
        }
        top[(i, n + i)] = -d * (1.0 - k[i]);
    }
    // Φ acting on each component (interleaved).
    let top = match filter {
        None => top,
        Some(f) => {
            let mut out = Mat::<f64>::zeros(n, 2 * n);
            for a_ in 0..l.nrows() {
                for (b, v) in f.row(a_) {
                    for i in 0..3 {
                        let (r, s) = (3 * a_ + i, 3 * b + i);
                        for j in 0..2 * n {
                            out[(r, j)] += v[i] * top[(s, j)];
                        }
                    }
                }
            }
            out
        }
    };
    let g = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            top[(i, j)]
        } else if j == i - n {
            1.0
        } else {
            0.0
        }
    });
    eigvals(&g)
}

/// The eigenvalues of one explicit generalized-α step (spm-time's scheme, the central
/// dashpot velocity) with Δt `dt`, dashpots `c` (per unit mass, 3N) and ρ_b `rho_b`, on the
/// state (uⁿ, Δt vⁿ, Δt² aⁿ, uⁿ⁻¹ of the damped unknowns): with Â = Δt² A, k = Δt c/2 and the
/// predictor p = uⁿ + Δt vⁿ + (½ − β) Δt² aⁿ,
/// Δt² aⁿ⁺¹ = (Â uⁿ − α_m Δt² aⁿ − k (p − uⁿ⁻¹)) / (1 − α_m + k β), uⁿ⁺¹ = p + β Δt² aⁿ⁺¹,
/// Δt vⁿ⁺¹ = Δt vⁿ + (1 − γ) Δt² aⁿ + γ Δt² aⁿ⁺¹. uⁿ⁻¹ enters only where c > 0; the
/// uⁿ⁻¹ of every other unknown is forgotten after one step and contributes an exact
/// eigenvalue 0, appended without the dense solve (keeping those coordinates made the
/// dense QR crawl on their repeated zero: over 10 min at 7³, h/dx 1.2). Dense, 9N + the
/// damped unknowns.
pub fn alpha_amplification_eigenvalues(
    l: &BlockCsr,
    rho: f64,
    dt: f64,
    c: Option<&[f64]>,
    rho_b: f64,
) -> Vec<Eig> {
    let (g, damped) = alpha_amplification_matrix(l, rho, dt, c, rho_b);
    let mut v = eigvals(&g);
    let n = 3 * l.nrows();
    if c.is_some() {
        v.extend(std::iter::repeat_n((0.0, 0.0), n - damped.len()));
        sort(&mut v);
    }
    v
}

/// The matrix of [`alpha_amplification_eigenvalues`], block columns (uⁿ, Δt vⁿ, Δt² aⁿ) and
/// the uⁿ⁻¹ of the damped unknowns, listed in the returned vector (in that order).
pub fn alpha_amplification_matrix(
    l: &BlockCsr,
    rho: f64,
    dt: f64,
    c: Option<&[f64]>,
    rho_b: f64,
) -> (Mat<f64>, Vec<usize>) {
    let (am, beta, gamma) = spm_time::Scheme::GeneralizedAlpha { rho_b }
        .alpha_parameters()
        .expect("generalized-α has parameters");
    let n = 3 * l.nrows();
    let a = dense_of(l, dt * dt / rho);
    let damped: Vec<usize> = c.map_or(vec![], |c| (0..n).filter(|&i| c[i] > 0.0).collect());
    // The column of uⁿ⁻¹_i (damped i only), after the three blocks of n.
    let mut prev = vec![usize::MAX; n];
    for (q, &i) in damped.iter().enumerate() {
        prev[i] = 3 * n + q;
    }
    let m = 3 * n + damped.len();
    let mut g = Mat::<f64>::zeros(m, m);
    let mut row = vec![0.0; m];
    for i in 0..n {
        let k = c.map_or(0.0, |c| 0.5 * dt * c[i]);
        let d = 1.0 / (1.0 - am + k * beta);
        // Row of Δt² aⁿ⁺¹: d (Â uⁿ − α_m Δt² aⁿ − k (uⁿ + Δt vⁿ + (½ − β) Δt² aⁿ − uⁿ⁻¹)).
        row.iter_mut().for_each(|x| *x = 0.0);
        for j in 0..n {
            row[j] = d * a[(i, j)];
        }
        row[i] -= d * k;
        row[n + i] -= d * k;
        row[2 * n + i] -= d * (am + k * (0.5 - beta));
        if prev[i] != usize::MAX {
            row[prev[i]] += d * k;
        }
        for (j, &an) in row.iter().enumerate() {
            // uⁿ⁺¹ = uⁿ + Δt vⁿ + (½ − β) Δt² aⁿ + β Δt² aⁿ⁺¹.
            g[(i, j)] = beta * an;
            // Δt vⁿ⁺¹ = Δt vⁿ + (1 − γ) Δt² aⁿ + γ Δt² aⁿ⁺¹.
            g[(n + i, j)] = gamma * an;
            g[(2 * n + i, j)] = an;
        }
        g[(i, i)] += 1.0;
        g[(i, n + i)] += 1.0;
        g[(i, 2 * n + i)] += 0.5 - beta;
        g[(n + i, n + i)] += 1.0;
        g[(n + i, 2 * n + i)] += 1.0 - gamma;
        if prev[i] != usize::MAX {
            // The new uⁿ⁻¹ is uⁿ.
            g[(prev[i], i)] = 1.0;
        }
    }
    (g, damped)
}

/// Tolerances of [`stats`], relative to max|λ|.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Tolerances {
    /// |Im λ| above this counts as complex.
    pub complex: f64,
    /// Re λ above this counts as positive.
    pub positive: f64,
    /// |λ| below this counts as near zero.
    pub near_zero: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            complex: 1e-8,
            positive: 1e-8,
            near_zero: 1e-8,
        }
    }
}

/// The stability numbers of a spectrum of L/ρ.
#[derive(Clone, Debug, Serialize)]
pub struct SpectrumStats {
    pub n: usize,
    pub lambda_max_abs: f64,
    /// Ω_crit / sqrt(max|λ|) of the integrator the stats were taken for
    /// ([`spm_time::Scheme::critical_omega`]: 2 for central differences, 1.549 for
    /// generalized-α at ρ_b = 0).
    pub dt_critical: f64,
    /// The Ω_crit of `dt_critical`.
    pub critical_omega: f64,
    pub n_complex: usize,
    pub n_positive_real: usize,
    pub n_near_zero: usize,
    /// max Re sqrt(λ): the fastest exponential growth of an undamped mode.
    pub max_growth_rate: f64,
    /// The eigenvalue of largest imaginary part.
    pub max_imag: f64,
    pub tolerances: Tolerances,
}

/// max Re sqrt(λ) over a spectrum (principal square root, Re ≥ 0).
pub fn growth_rate(v: &[Eig]) -> f64 {
    v.iter()
        .map(|&(re, im)| {
            let r = re.hypot(im);
            ((r + re) / 2.0).max(0.0).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Summary numbers of a full spectrum; `dt_critical` is `scheme`'s critical step.
pub fn stats(v: &[Eig], tol: Tolerances, scheme: spm_time::Scheme) -> SpectrumStats {
    let lmax = v.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max);
    let critical_omega = scheme.critical_omega();
    SpectrumStats {
        n: v.len(),
        lambda_max_abs: lmax,
        dt_critical: critical_omega / lmax.sqrt(),
        critical_omega,
        n_complex: v.iter().filter(|z| z.1.abs() > tol.complex * lmax).count(),
        n_positive_real: v.iter().filter(|z| z.0 > tol.positive * lmax).count(),
        n_near_zero: v
            .iter()
            .filter(|z| z.0.hypot(z.1) < tol.near_zero * lmax)
            .count(),
        max_growth_rate: growth_rate(v),
        max_imag: v.iter().map(|z| z.1.abs()).fold(0.0, f64::max),
        tolerances: tol,
    }
}

/// The eigenpairs of L/ρ (dense), sorted like [`dense_eigenvalues`]: (λ, real and imaginary
/// parts of the eigenvector, 3N each, normalised to unit Euclidean norm).
pub fn dense_eigenpairs(l: &BlockCsr, rho: f64) -> Vec<(Eig, Vec<f64>, Vec<f64>)> {
    let m = dense_of(l, 1.0 / rho);
    let (s_re, s_im, u) = real_evd(&m, true);
    let u = u.expect("eigenvectors were asked for");
    let n = m.nrows();
    // A complex pair (λ, λ̄) is stored as columns j (real part) and j + 1 (imaginary part)
    // of the real eigenvector matrix; λ's vector is u_j + i u_{j+1}, λ̄'s its conjugate.
    let mut column = Vec::with_capacity(n);
    let mut j = 0;
    while j < n {
        if s_im[j] == 0.0 {
            column.push((j, 0.0));
            j += 1;
        } else {
            column.extend([(j, 1.0), (j, -1.0)]);
            j += 2;
        }
    }
    let mut out: Vec<(Eig, Vec<f64>, Vec<f64>)> = (0..n)
        .map(|j| {
            let (first, sign) = column[j];
            let z = (s_re[first], if sign < 0.0 { -s_im[first] } else { s_im[j] });
            let re: Vec<f64> = (0..n).map(|i| u[(i, first)]).collect();
            let im: Vec<f64> = (0..n)
                .map(|i| {
                    if sign == 0.0 {
                        0.0
                    } else {
                        sign * u[(i, first + 1)]
                    }
                })
                .collect();
            let norm = re
                .iter()
                .chain(&im)
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
                .max(f64::MIN_POSITIVE);
            (
                z,
                re.iter().map(|x| x / norm).collect(),
                im.iter().map(|x| x / norm).collect(),
            )
        })
        .collect();
    out.sort_by(|a, b| a.0 .0.total_cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1)));
    out
}

/// The eigenvalues s of the damped semi-discrete system ü + C u̇ = A u (A = L/ρ, C the
/// diagonal dashpots) in first-order companion form [[0, I], [A, −C]]: modes e^{st}; the
/// system is stable when every Re s ≤ 0. Dense, 6N unknowns.
pub fn damped_eigenvalues(l: &BlockCsr, rho: f64, c: Option<&[f64]>) -> Vec<Eig> {
    let n = 3 * l.nrows();
    let a = dense_of(l, 1.0 / rho);
    let m = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == n + i {
                1.0
            } else {
                0.0
            }
        } else if j < n {
            a[(i - n, j)]
        } else if j - n == i - n {
            -c.map_or(0.0, |c| c[i - n])
        } else {
            0.0
        }
    });
    eigvals(&m)
}
