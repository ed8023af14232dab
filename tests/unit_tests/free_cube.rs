//! The lowest elastic mode of the free cube [0,7]³ (λ = μ = ρ = 1, every face free) under
//! refinement, with galerkin's lumped mass (γ = 0) and its default reciprocal mass
//! (γ = 0.13), against the continuum's ω² from an independent Rayleigh–Ritz computation
//! (tests/python/free_cube_ritz.py, run by the last test here).
//!
//! Measured (ω² of the lowest non-rigid mode, relative error against [`CONTINUUM_OMEGA2`]):
//!
//! | lattice | dx | γ = 0 | γ = 0.13 |
//! |---|---|---|---|
//! | 7³ | 7/6 | 0.156019 (−6.26 %) | 0.168427 (+1.19 %) |
//! | 9³ | 7/8 | 0.160272 (−3.71 %) | 0.167610 (+0.70 %) |
//! | 11³ | 7/10 | 0.162374 (−2.45 %) | 0.167193 (+0.45 %) |
//!
//! The lumped mass converges from below, the reciprocal mass (whose γ = 0.13 slightly
//! over-corrects the lumped mass's leading dispersion lag at h/dx 0.65) from above, both at an
//! observed order 1.8–2.0. The dense
//! spectrum at 11³ takes 46 s (faer's non-symmetric solver, sequential); the Lanczos
//! iteration below takes 0.5–1.6 s there, so the test uses it at every lattice and checks it
//! against the dense spectrum at 7³.

use faer::{Mat, Side};
use spm::assembly::galerkin::Reciprocal;
use spm::assembly::{assemble_run, AssemblyParams};
use spm::core::{BlockCsr, Par, SplitMix64};

/// ω² of the lowest non-rigid mode (a double one) of the continuum free cube [0,7]³ with
/// λ = μ = ρ = 1, from tests/python/free_cube_ritz.py: Rayleigh–Ritz with Legendre products
/// of total degree ≤ N, upper bounds decreasing with N, 0.1664458816 (N = 16), 0.1664456125
/// (24), 0.1664456034 (30), their changes halving per step of 2 in N (Aitken's limit from
/// N = 26, 28, 30: 0.16644560); 8 digits.
const CONTINUUM_OMEGA2: f64 = 0.166_445_60;

/// The free cube's run operator L at n³ and its mass: −L = M⁻¹K with M = ρV (γ = 0) or
/// ρ V P⁻¹ V (γ > 0; `Reciprocal`, docs/galerkin.md), here ρ = 1.
struct FreeCube {
    l: BlockCsr,
    volume: Vec<f64>,
    reciprocal: Option<Reciprocal>,
}

impl FreeCube {
    fn new(n: usize, gamma: f64) -> Self {
        let spec = super::common::scene(&[
            "formulation.variant=galerkin",
            &format!("lattice.n={n}"),
            "boundary={}",
            &format!("formulation.reciprocal_mass={gamma}"),
        ]);
        let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let free = vec![false; p.len()];
        Self {
            l: ops.system,
            volume: ops.weights.volume,
            reciprocal: (gamma > 0.0).then(|| Reciprocal::new(&p, gamma, &free)),
        }
    }

    /// −L x.
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        self.l.mul_vec(x, &mut y, Par::Rayon);
        y.iter_mut().for_each(|v| *v = -*v);
        y
    }

    /// M x (P⁻¹ by conjugate gradients to the relative residual 1e-14).
    fn mass(&self, x: &[f64]) -> Vec<f64> {
        let times_v = |x: &[f64]| -> Vec<f64> {
            let v = &self.volume;
            x.iter().enumerate().map(|(i, x)| x * v[i / 3]).collect()
        };
        match &self.reciprocal {
            None => times_v(x),
            Some(r) => times_v(&r.mass_solve(&self.volume, &times_v(x))),
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The lowest Ritz value above the rigid ones (~0, from rounding) of the Lanczos
/// tridiagonal with diagonal α and off-diagonal β, and its eigenvector.
fn lowest_ritz(alpha: &[f64], beta: &[f64]) -> (f64, Vec<f64>) {
    let k = alpha.len();
    let t = Mat::<f64>::from_fn(k, k, |i, j| match i.abs_diff(j) {
        0 => alpha[i],
        1 => beta[i.min(j)],
        _ => 0.0,
    });
    let e = t.self_adjoint_eigen(Side::Lower).unwrap();
    let (s, u) = (e.S().column_vector(), e.U());
    let i = (0..k).find(|&i| s[i] > 1e-6 * s[k - 1]).unwrap();
    (s[i], (0..k).map(|r| u[(r, i)]).collect())
}

/// The lowest non-rigid eigenvalue θ of −L = M⁻¹K and the residual bound ‖r‖_M / ‖y‖_M of
/// its Ritz pair (θ, y): −L is M-self-adjoint, so an eigenvalue lies within the bound of θ.
/// Lanczos in the M inner product with full re-orthogonalisation, started from −L x (x
/// random), which is M-orthogonal to the rigid motions (yᵀM M⁻¹K x = 0 for K y = 0): the
/// Krylov space holds no rigid mode, and its lowest Ritz value decreases to the lowest
/// elastic eigenvalue. Stops when the Lanczos estimate β_k |s_k| of the residual is below
/// 1e-11 θ (checked every 25 steps).
fn lowest_elastic(cube: &FreeCube) -> (f64, f64) {
    let n = 3 * cube.volume.len();
    let mut rng = SplitMix64::new(7);
    let x: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
    let (mut q, mut mq) = (vec![cube.apply(&x)], Vec::new());
    mq.push(cube.mass(&q[0]));
    let s = dot(&q[0], &mq[0]).sqrt();
    q[0].iter_mut()
        .chain(mq[0].iter_mut())
        .for_each(|v| *v /= s);
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    loop {
        let j = alpha.len();
        let mut w = cube.apply(&q[j]);
        alpha.push(dot(&mq[j], &w));
        for _pass in 0..2 {
            for (qi, mqi) in q.iter().zip(&mq) {
                let c = dot(mqi, &w);
                w.iter_mut().zip(qi).for_each(|(v, y)| *v -= c * y);
            }
        }
        let mw = cube.mass(&w);
        let b = dot(&w, &mw).sqrt();
        if (j + 1) % 25 == 0 || j + 1 == n {
            let (theta, s) = lowest_ritz(&alpha, &beta);
            if b * s[j].abs() <= 1e-11 * theta || j + 1 == n {
                let mut y = vec![0.0; n];
                for (qi, si) in q.iter().zip(&s) {
                    y.iter_mut().zip(qi).for_each(|(v, z)| *v += si * z);
                }
                let mut r = cube.apply(&y);
                r.iter_mut().zip(&y).for_each(|(v, z)| *v -= theta * z);
                let bound = (dot(&r, &cube.mass(&r)) / dot(&y, &cube.mass(&y))).sqrt();
                return (theta, bound);
            }
        }
        beta.push(b);
        q.push(w.iter().map(|v| v / b).collect());
        mq.push(mw.iter().map(|v| v / b).collect());
    }
}

/// [`lowest_elastic`] with its residual bound checked at 1e-10 of ω² (measured ≤ 9e-13: far
/// below the 0.2–4 % between lattices).
fn lowest(cube: &FreeCube) -> f64 {
    let (w, bound) = lowest_elastic(cube);
    let n = cube.volume.len();
    assert!(
        bound <= 1e-10 * w,
        "{n} points: ω² = {w}, residual {bound:e}"
    );
    w
}

/// The Lanczos value is the seventh smallest |λ| of the dense spectrum of L (after the six
/// rigid modes) at 7³, for both masses: to 1e-10 relative (its residual bound is 1e-10, the
/// dense solver's rounding ~1e-13; measured 8e-14), so it finds the lowest elastic mode and
/// not a higher one.
#[test]
fn the_free_cube_s_lowest_elastic_mode_by_lanczos_is_the_dense_spectrum_s() {
    for gamma in [0.0, 0.13] {
        let cube = FreeCube::new(7, gamma);
        let v = spm::spectra::spectrum::dense_eigenvalues(&cube.l, 1.0);
        let mut mag: Vec<f64> = v.iter().map(|z| z.0.hypot(z.1)).collect();
        mag.sort_by(f64::total_cmp);
        let w = lowest(&cube);
        assert!(
            (w / mag[6] - 1.0).abs() <= 1e-10,
            "γ = {gamma}: Lanczos {w}, dense {:?}",
            &mag[5..8]
        );
    }
}

/// On 7³, 9³ and 11³ the lowest elastic ω² converges to the continuum's: with the lumped mass
/// from below (increasing with n, below the continuum), with the reciprocal mass from above
/// (decreasing, above it), the relative error falling at an observed order ≥ 1.5 in dx
/// (measured 1.82, 1.87 lumped; 1.85, 1.99 reciprocal; 2 is the consistent order). The
/// errors at 7³ are pinned, −6.2645 % and +1.1906 %, to 1e-4 (ω² to 1e-4 relative: far above
/// the Lanczos residual, 1e-10, and the continuum's uncertainty, 1e-8; far below the 7 %
/// between the two masses).
#[test]
fn the_free_cube_s_lowest_elastic_mode_converges_from_below_lumped_from_above_reciprocal() {
    let ns = [7usize, 9, 11];
    let dx = |n: usize| 7.0 / (n - 1) as f64;
    for (gamma, pinned) in [(0.0, -6.2645e-2), (0.13, 1.1906e-2)] {
        let e: Vec<f64> = ns
            .iter()
            .map(|&n| lowest(&FreeCube::new(n, gamma)) / CONTINUUM_OMEGA2 - 1.0)
            .collect();
        let order = |i: usize| (e[i] / e[i + 1]).ln() / (dx(ns[i]) / dx(ns[i + 1])).ln();
        eprintln!(
            "γ = {gamma}: relative errors {e:.5?} on {ns:?}³, orders {:.2}, {:.2}",
            order(0),
            order(1)
        );
        // Same sign at every lattice and shrinking: monotone, from one side.
        let side = if gamma == 0.0 { -1.0 } else { 1.0 };
        assert!(e.iter().all(|&x| x * side > 0.0), "γ = {gamma}: {e:?}");
        assert!(order(0) >= 1.5 && order(1) >= 1.5, "γ = {gamma}: {e:?}");
        assert!(
            (e[0] - pinned).abs() <= 1e-4,
            "γ = {gamma}: 7³ error {}",
            e[0]
        );
    }
}

/// The continuum value [`CONTINUUM_OMEGA2`] is what tests/python/free_cube_ritz.py computes
/// (numpy and scipy only, nothing of spm), to 1e-5 relative: run to N = 16 (1.5 s) its
/// upper bound is 1.7e-6 above the constant (N = 12, 2.1e-5, would fail); its lowest mode is
/// double (the cube's symmetry) and its six rigid modes zero (checked by the script, as is
/// the bound decreasing with N).
#[test]
fn the_continuum_value_is_the_independent_rayleigh_ritz_one() {
    let n_max = std::path::Path::new("16");
    let text = super::python::python("tests/python/free_cube_ritz.py", &[n_max]);
    // "lowest_nonrigid_omega2 = 0.1664458816 multiplicity = 2 N = 16 last_change = ..."
    let line = text
        .lines()
        .find(|l| l.starts_with("lowest_nonrigid_omega2"))
        .unwrap_or_else(|| panic!("no result line:\n{text}"));
    let field = |key: &str| -> f64 {
        let words: Vec<&str> = line.split_whitespace().collect();
        let i = words.iter().position(|w| *w == key).unwrap();
        words[i + 2].parse().unwrap()
    };
    let w = field("lowest_nonrigid_omega2");
    eprintln!("{text}");
    assert!(
        (w / CONTINUUM_OMEGA2 - 1.0).abs() <= 1e-5,
        "Rayleigh–Ritz {w} vs {CONTINUUM_OMEGA2}"
    );
    assert_eq!(field("multiplicity"), 2.0, "{line}");
}
