//! The largest eigenvalue of a symmetric formulation's A = −L (L = M⁻¹(−K), K symmetric
//! negative semi-definite, M the mass) by Lanczos in the mass inner product ⟨x, y⟩_M = xᵀMy,
//! in which A is self-adjoint and positive semi-definite (MA = K).
//!
//! After j steps, A Q_j = Q_j T_j + β_{j+1} q_{j+1} e_jᵀ with Q_j M-orthonormal. The largest
//! Ritz value θ of the tridiagonal T_j, with eigenvector s, has the Ritz vector y = Q_j s,
//! ‖y‖_M = 1, and its residual ‖A y − θ y‖_M = β_{j+1} |s_j|; since A is self-adjoint in the
//! M inner product, an eigenvalue of A lies within that distance of θ (Kahan's residual
//! bound; Parlett, *The Symmetric Eigenvalue Problem*, Thm. 4.5.1). The Ritz values increase
//! with j towards max λ from below, and the largest one approximates the largest eigenvalue
//! first, so θ + β_{j+1}|s_j| is the upper bound used for the critical step. It is an upper
//! bound unless the start vector has no component along the top eigenvectors (rounding
//! reintroduces them), which is why the start is pseudo-random and the result is also
//! capped by Gershgorin's bound, which holds for any matrix.
//!
//! Without re-orthogonalization (three vectors and their M-images are kept, whatever j): a
//! converged Ritz value then reappears as a copy, which moves neither the largest Ritz value
//! nor its residual bound (Paige's analysis of the Lanczos process in floating point).

use spm_core::{BlockCsr, Par, SplitMix64, StepMatrix};

/// What Lanczos multiplies by: L's blocks, or L in a stepping storage (assembled straight
/// into the stencil storage).
pub trait Product: Sync {
    /// Block rows of L.
    fn block_rows(&self) -> usize;
    /// y = L x.
    fn product(&self, x: &[f64], y: &mut [f64], par: Par);
}

impl Product for BlockCsr {
    fn block_rows(&self) -> usize {
        self.nrows()
    }
    fn product(&self, x: &[f64], y: &mut [f64], par: Par) {
        self.mul_vec(x, y, par)
    }
}

impl Product for StepMatrix {
    fn block_rows(&self) -> usize {
        self.nrows()
    }
    fn product(&self, x: &[f64], y: &mut [f64], par: Par) {
        self.mul_multi_scaled(x, y, 1, 1.0, par)
    }
}

/// What Lanczos found: the largest Ritz value of A = −L and its residual bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanczosMax {
    /// The largest Ritz value θ (≤ max λ(A) up to rounding).
    pub ritz: f64,
    /// β_{j+1}|s_j|: ‖A y − θ y‖_M of the Ritz vector.
    pub residual: f64,
    /// Products with L (one for the start vector, one per step).
    pub matvecs: usize,
}

impl LanczosMax {
    /// θ + its residual bound.
    pub fn bound(&self) -> f64 {
        self.ritz + self.residual
    }
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// Lanczos on A = −L in the inner product of `mass` (x ↦ M x), from A r with r
/// pseudo-random (fixed seed: deterministic; A r lies in A's range, so the rigid modes and
/// the components a mirror plane removes are not in the Krylov space), until the residual
/// bound is at most `tol` θ or after `max_steps` steps (or when the Krylov space is
/// invariant: then θ is an eigenvalue, residual 0).
pub fn lanczos_max(
    l: &(impl Product + ?Sized),
    mass: &dyn Fn(&[f64]) -> Vec<f64>,
    tol: f64,
    max_steps: usize,
    par: Par,
) -> LanczosMax {
    let n = 3 * l.block_rows();
    let apply = |x: &[f64], y: &mut Vec<f64>| {
        l.product(x, y, par);
        y.iter_mut().for_each(|v| *v = -*v);
    };
    let mut rng = SplitMix64::new(0x01a9_c205);
    let r: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
    let mut q = vec![0.0; n];
    apply(&r, &mut q);
    let mut p = mass(&q);
    let norm = dot(&q, &p).sqrt();
    let mut out = LanczosMax {
        ritz: 0.0,
        residual: 0.0,
        matvecs: 1,
    };
    if norm == 0.0 || !norm.is_finite() {
        return out;
    }
    q.iter_mut().for_each(|v| *v /= norm);
    p.iter_mut().for_each(|v| *v /= norm);
    let mut q_prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let (mut alpha, mut beta): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for _ in 0..max_steps {
        apply(&q, &mut w);
        out.matvecs += 1;
        let a = dot(&w, &p);
        let b_prev = beta.last().copied().unwrap_or(0.0);
        for i in 0..n {
            w[i] -= a * q[i] + b_prev * q_prev[i];
        }
        // One local re-orthogonalization against q_j (rounding in α).
        let c = dot(&w, &p);
        w.iter_mut().zip(&q).for_each(|(x, y)| *x -= c * y);
        alpha.push(a + c);
        let z = mass(&w);
        let b = dot(&w, &z).max(0.0).sqrt();
        let (theta, last) = largest_ritz(&alpha, &beta);
        out.ritz = theta;
        out.residual = b * last.abs();
        if b <= f64::EPSILON * theta.abs() || out.residual <= tol * theta {
            break;
        }
        beta.push(b);
        std::mem::swap(&mut q_prev, &mut q);
        for i in 0..n {
            q[i] = w[i] / b;
            p[i] = z[i] / b;
        }
    }
    out
}

/// The largest eigenvalue of the symmetric tridiagonal matrix with diagonal `alpha` and
/// off-diagonal `beta` (one shorter), and the last component of its unit eigenvector.
fn largest_ritz(alpha: &[f64], beta: &[f64]) -> (f64, f64) {
    let j = alpha.len();
    let t = nalgebra::DMatrix::from_fn(j, j, |r, c| {
        if r == c {
            alpha[r]
        } else if r.abs_diff(c) == 1 {
            beta[r.min(c)]
        } else {
            0.0
        }
    });
    let e = nalgebra::SymmetricEigen::new(t);
    let k = (0..j)
        .max_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]))
        .expect("at least one step");
    (e.eigenvalues[k], e.eigenvectors[(j - 1, k)])
}

/// The mass M of a symmetric formulation, up to the homogeneous density (the stored L is
/// L = ρ A there, so M = V): x ↦ M x.
///
/// - lumped: M = ρ V (ρ per particle in a heterogeneous scene, 1 otherwise);
/// - `galerkin`'s reciprocal mass: M = V P⁻¹ V, or ρ^{1/2} V P⁻¹ V ρ^{1/2} with a varying
///   density (P = V − γ dx² D, solved by conjugate gradients; restricted to the components
///   the particles have on mirror planes), the same matrices as the energy of `spm run`.
pub struct Mass {
    /// ρ V per component.
    lumped: Vec<f64>,
    /// A reciprocal mass: P, the components the particles have, and the factor D of
    /// M = D P⁻¹ D per component (V, or V ρ^{1/2} with a varying density).
    reciprocal: Option<Reciprocal>,
    par: Par,
}

struct Reciprocal {
    p: spm_core::ScalarCsr,
    mask: Option<Vec<f64>>,
    scale: Vec<f64>,
}

/// The relative residual at which the conjugate gradients of P⁻¹ stop (P's condition number
/// is below 3, so this takes about 16 iterations; the inner product is then exact to
/// about 1e-10, far below what moves the Ritz value's bound).
const CG_TOLERANCE: f64 = 1e-10;

impl Reciprocal {
    /// P⁻¹ b (restricted to the free components) by conjugate gradients from zero:
    /// products in parallel, one writer per row, sums in a fixed order (deterministic).
    fn solve(&self, b: &[f64], par: Par) -> Vec<f64> {
        let masked = |y: &mut [f64]| {
            if let Some(m) = &self.mask {
                y.iter_mut().zip(m).for_each(|(v, m)| *v *= m);
            }
        };
        let mut r = b.to_vec();
        masked(&mut r);
        spm_core::cg::conjugate_gradients(r, CG_TOLERANCE * CG_TOLERANCE, 500, par, |d, out| {
            self.p.mul_vec3(d, out, par);
            masked(out);
        })
    }
}

impl Mass {
    /// The mass of `spec`'s formulation with the stored weights of `ops`.
    pub fn of(
        spec: &spm_assembly::SceneSpec,
        p: &spm_assembly::Particles,
        ops: &spm_assembly::RunOperators,
        par: Par,
    ) -> Result<Self, spm_scene::SceneError> {
        let vol = &ops.weights.volume;
        let rho = spm_assembly::galerkin::cell_densities(p, &spec.material_field()?);
        let lumped = match &rho {
            Some(r) => vol.iter().zip(r).flat_map(|(v, r)| [v * r; 3]).collect(),
            None => vol.iter().flat_map(|&v| [v; 3]).collect(),
        };
        let form = spm_assembly::formulation::formulation(spec.formulation.variant);
        let reciprocal = form.reciprocal_mass(spec, p).map(|r| {
            let (pm, mask) = r.p_matrix(vol);
            let scale = (0..3 * vol.len())
                .map(|i| vol[i / 3] * rho.as_ref().map_or(1.0, |r| r[i / 3].sqrt()))
                .collect();
            Reciprocal {
                p: pm,
                mask: mask.map(|m| m.iter().flatten().copied().collect()),
                scale,
            }
        });
        Ok(Self {
            lumped,
            reciprocal,
            par,
        })
    }

    /// M x.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        match &self.reciprocal {
            None => x.iter().zip(&self.lumped).map(|(a, m)| a * m).collect(),
            Some(r) => {
                let b: Vec<f64> = x.iter().zip(&r.scale).map(|(a, s)| a * s).collect();
                let y = r.solve(&b, self.par);
                y.iter().zip(&r.scale).map(|(a, s)| a * s).collect()
            }
        }
    }
}
