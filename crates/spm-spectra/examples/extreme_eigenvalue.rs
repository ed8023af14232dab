//! The eigenvalue of largest modulus of L/ρ: spm's Arnoldi (`arnoldi_extreme`), its power
//! iteration (`critical_step`) and faer's restarted Krylov–Schur (`partial_eigen`, and
//! `partial_self_adjoint_eigen` on V^{1/2} (L/ρ) V^{-1/2} where that is symmetric), on the
//! embedded default scene: mat-vecs, wall time at 1 and 2 rayon threads, |λ|, its error
//! against the dense spectrum (n = 11) and whether |λ| is the same bit for bit at 1 and 2
//! threads.
//!
//! `cargo run --release -p spm-spectra --features solver-comparison --example extreme_eigenvalue [-- 11 15 21]`

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::matrix_free::eigen::{
    partial_eigen, partial_eigen_scratch, partial_self_adjoint_eigen,
    partial_self_adjoint_eigen_scratch, PartialEigenParams,
};
use faer::matrix_free::LinOp;
use faer::{c64, Col, Mat, MatMut, MatRef};
use spm_core::{BlockCsr, Par, SplitMix64};
use spm_scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm_spectra::critical_step;
use spm_spectra::spectrum::{arnoldi_extreme, dense_eigenvalues};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// y = D (L/ρ) D⁻¹ x, D = diag(d) (none: the identity), counting the mat-vecs.
#[derive(Debug)]
struct Op<'a> {
    l: &'a BlockCsr,
    rho: f64,
    d: Option<Vec<f64>>,
    matvecs: AtomicUsize,
}

impl LinOp<f64> for Op<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: faer::Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        3 * self.l.nrows()
    }
    fn ncols(&self) -> usize {
        3 * self.l.nrows()
    }
    fn apply(
        &self,
        mut out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        _: faer::Par,
        _: &mut MemStack,
    ) {
        let n = self.nrows();
        let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..rhs.ncols() {
            for i in 0..n {
                x[i] = self.d.as_ref().map_or(rhs[(i, j)], |d| rhs[(i, j)] / d[i]);
            }
            self.l.mul_vec(&x, &mut y, Par::Rayon);
            for i in 0..n {
                out[(i, j)] = self
                    .d
                    .as_ref()
                    .map_or(y[i] / self.rho, |d| d[i] * y[i] / self.rho);
            }
        }
        self.matvecs.fetch_add(rhs.ncols(), Ordering::Relaxed);
    }
    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        p: faer::Par,
        s: &mut MemStack,
    ) {
        self.apply(out, rhs, p, s);
    }
}

/// One method's answer: |λ|, mat-vecs, a note (Krylov dimension, iterations, converged).
struct Answer {
    modulus: f64,
    matvecs: usize,
    note: String,
}

/// faer's partial_eigen (or partial_self_adjoint_eigen) for n_eigval = 1, absolute residual
/// tolerance `tol`, at most 100 restarts (faer's default is 1000), faer's dense work sequential.
fn faer_top(op: &Op, sym: bool, dims: (usize, usize), tol: f64) -> Answer {
    let n = op.nrows();
    let mut rng = SplitMix64::new(0x0a4a_01d1);
    let v0 = Col::<f64>::from_fn(n, |_| rng.next_symmetric());
    let params = PartialEigenParams {
        min_dim: dims.0,
        max_dim: dims.1,
        max_restarts: 100,
        ..Default::default()
    };
    let par = faer::Par::Seq;
    op.matvecs.store(0, Ordering::Relaxed);
    let (converged, modulus) = if sym {
        let mut mem = MemBuffer::new(partial_self_adjoint_eigen_scratch(op, 1, par, params));
        let (mut vecs, mut vals) = (Mat::<f64>::zeros(n, 1), [0.0]);
        let info = partial_self_adjoint_eigen(
            vecs.as_mut(),
            &mut vals,
            op,
            v0.as_ref(),
            tol,
            par,
            MemStack::new(&mut mem),
            params,
        );
        (info.n_converged_eigen, vals[0].abs())
    } else {
        let mut mem = MemBuffer::new(partial_eigen_scratch(op, 1, par, params));
        let (mut vecs, mut vals) = (Mat::<c64>::zeros(n, 1), [c64::new(0.0, 0.0)]);
        let info = partial_eigen(
            vecs.as_mut(),
            &mut vals,
            op,
            v0.as_ref(),
            tol,
            par,
            MemStack::new(&mut mem),
            params,
        );
        (info.n_converged_eigen, vals[0].re.hypot(vals[0].im))
    };
    Answer {
        modulus: if converged > 0 { modulus } else { f64::NAN },
        matvecs: op.matvecs.load(Ordering::Relaxed),
        note: format!("converged {converged}"),
    }
}

/// Runs `f` in a pool of `threads` threads: (answer, seconds), the best of `reps` runs.
fn timed(threads: usize, reps: usize, f: &(dyn Fn() -> Answer + Sync)) -> (Answer, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut best: Option<(Answer, f64)> = None;
    for _ in 0..reps {
        let t = Instant::now();
        let a = pool.install(f);
        let s = t.elapsed().as_secs_f64();
        if best.as_ref().is_none_or(|b| s < b.1) {
            best = Some((a, s));
        }
    }
    best.unwrap()
}

/// max |S_ab − S_baᵀ| / max |S_ab| of S = V^{1/2} L V^{-1/2} (V per particle).
fn asymmetry(l: &BlockCsr, v: &[f64]) -> f64 {
    let (mut diff, mut big) = (0.0f64, 0.0f64);
    for a in 0..l.nrows() {
        for (b, m) in l.row(a) {
            let t = l.block(b, a).map(|t| t.transpose());
            let f = (v[a] / v[b]).sqrt();
            for i in 0..3 {
                for j in 0..3 {
                    let s = f * m[(i, j)];
                    let st = t.map_or(0.0, |t| t[(i, j)] / f);
                    diff = diff.max((s - st).abs());
                    big = big.max(s.abs());
                }
            }
        }
    }
    diff / big
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sizes: Vec<usize> = match std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<Vec<usize>, _>>()
    {
        Ok(v) if !v.is_empty() => v,
        _ => vec![11, 15, 21],
    };
    let scenes: [(&str, &[&str]); 3] = [
        ("paper", &["formulation.variant=\"paper\""]),
        ("galerkin", &[]),
        ("galerkin γ=0", &["formulation.reciprocal_mass=0.0"]),
    ];
    println!("| scene | n | 3N | method | mat-vecs | t 1 thr (s) | t 2 thr (s) | abs(λ) | rel. err | note | 1 thr = 2 thr |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for &n in &sizes {
        for (name, extra) in scenes {
            let mut o = vec![format!("lattice.n={n}")];
            o.extend(extra.iter().map(|s| s.to_string()));
            let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o)?;
            let rho = spec.operator_density()?;
            let ops = spm_assembly::assemble_run(&spec, Default::default())?.1;
            let l = &ops.system;
            let dim = 3 * l.nrows();
            let reps = if n <= 15 { 3 } else { 1 };
            let mut rows: Vec<(String, Answer, f64, Answer, f64)> = Vec::new();
            let mut run = |label: String, f: &(dyn Fn() -> Answer + Sync)| {
                let (a1, s1) = timed(1, 1, f);
                let (a2, s2) = timed(2, reps, f);
                rows.push((label, a1, s1, a2, s2));
            };
            let t = Instant::now();
            let truth = (n == 11).then(|| {
                dense_eigenvalues(l, rho)
                    .iter()
                    .map(|z| z.0.hypot(z.1))
                    .fold(0.0, f64::max)
            });
            let dense_s = t.elapsed().as_secs_f64();
            run("arnoldi_extreme 1e-6".into(), &|| {
                let e = arnoldi_extreme(l, rho, 1e-6, 512, Par::Rayon);
                let mut m = 32.min(dim);
                let mut mv = m;
                while m < e.dimension {
                    m = (2 * m).min(dim).min(512);
                    mv += m;
                }
                Answer {
                    modulus: e.eigenvalue.0.hypot(e.eigenvalue.1),
                    matvecs: mv,
                    note: format!("dim {}", e.dimension),
                }
            });
            let crit = critical_step(l, rho, 1e-4, 400, Par::Rayon);
            run("critical_step 1e-4".into(), &|| {
                let c = critical_step(l, rho, 1e-4, 400, Par::Rayon);
                Answer {
                    modulus: c.lambda_max_abs,
                    matvecs: c.iterations,
                    note: format!("change {:.1e}", c.relative_change),
                }
            });
            let tol = 1e-8 * crit.gershgorin;
            let plain = Op {
                l,
                rho,
                d: None,
                matvecs: AtomicUsize::new(0),
            };
            for dims in [(32, 64), (32, 96), (64, 128)] {
                run(format!("partial_eigen {}/{}", dims.0, dims.1), &|| {
                    faer_top(&plain, false, dims, tol)
                });
            }
            let asym = if *name == *"paper" {
                f64::NAN
            } else {
                asymmetry(l, &ops.weights.volume)
            };
            if asym < 1e-12 {
                let d: Vec<f64> = ops
                    .weights
                    .volume
                    .iter()
                    .flat_map(|v| [v.sqrt(); 3])
                    .collect();
                let sym = Op {
                    l,
                    rho,
                    d: Some(d),
                    matvecs: AtomicUsize::new(0),
                };
                for dims in [(32, 64), (32, 96)] {
                    run(format!("self_adjoint {}/{}", dims.0, dims.1), &|| {
                        faer_top(&sym, true, dims, tol)
                    });
                }
            }
            // Without the dense truth, the error is against faer's first converged answer.
            let first = rows[2..]
                .iter()
                .map(|r| r.3.modulus)
                .find(|m| m.is_finite());
            let reference = truth.or(first).unwrap_or(rows[0].3.modulus);
            if let Some(t) = truth {
                println!("| {name} | {n} | {dim} | dense (faer evd, seq) | – | – | {dense_s:.2} | {t:.12} | 0 | truth | – |");
            }
            for (label, a1, s1, a2, s2) in &rows {
                let err = (a2.modulus - reference) / reference;
                let same = a1.modulus.to_bits() == a2.modulus.to_bits();
                println!(
                    "| {name} | {n} | {dim} | {label} | {} | {s1:.3} | {s2:.3} | {:.12} | {err:+.1e} | {} | {} |",
                    a2.matvecs,
                    a2.modulus,
                    a2.note,
                    if same { "yes" } else { "NO" }
                );
            }
            eprintln!(
                "{name} n={n}: Gershgorin {:.6}, asymmetry of V^1/2 L V^-1/2 {asym:.1e}",
                crit.gershgorin
            );
        }
    }
    Ok(())
}
