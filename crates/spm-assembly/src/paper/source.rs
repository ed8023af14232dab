//! The forcing of a point source in the paper's formulation: the body force smoothed by the
//! kernel, as every field of the very weak form is (eq. 3, ⟨f⟩(x_a) = ∫ W(x_a − x) f(x) dx),
//! with the particles' volumes V_b (eq. 25) standing for the integral. For a force F δ(x − x_s),
//!
//! b_a = F W_a / Σ_b V_b W_b,   W_a = W(x_a − x_s),
//!
//! the Shepard normalisation (as eq. 28) making Σ_a V_a b_a = F exact. For a moment tensor,
//! −M·∇δ(x − x_s), the continuum ⟨−M∇δ⟩(x_a) = −M ∇W(x_a − x_s) with ∫ ∇W(y) ⊗ y dy = −I; the
//! discrete sums hold that only approximately, so the gradient is corrected to
//!
//! g_a = ∇W_a − W_a (Σ_b V_b ∇W_b)/(Σ_b V_b W_b),   G = Σ_b V_b g_b ⊗ (x_b − x_s),   b_a = M G⁻¹ g_a,
//!
//! which makes the net force Σ_a V_a b_a = 0 and the first moment Σ_a V_a b_a ⊗ (x_a − x_s) = M
//! exact (G ≈ −I in the interior, where b_a ≈ −M ∇W_a): the source's force and moment, at any
//! position and next to the boundary (tested).

use crate::discretization::AssemblyError;
use crate::galerkin::PointSource;
use crate::kernel::Kernel;
use crate::weights::Weights;
use spm_core::{Mat3, Vec3};
use spm_scene::Particles;

/// The forcing per unit volume b_a of `source` (3N values; the run divides by ρ).
pub fn point_source_forcing(
    p: &Particles,
    weights: &Weights,
    kernel: &dyn Kernel,
    h: f64,
    source: &PointSource,
) -> Result<Vec<f64>, AssemblyError> {
    let x = source.position;
    let r = kernel.support() * h;
    let near: Vec<usize> = (0..p.len())
        .filter(|&a| (p.positions[a] - x).norm() < r)
        .collect();
    let vol = &weights.volume;
    let mut b = vec![0.0; 3 * p.len()];
    let empty = || {
        AssemblyError::Scene(spm_scene::SceneError::Invalid {
            key: "sources".into(),
            value: format!("a source at ({}, {}, {})", x[0], x[1], x[2]),
            expected: "a position within the kernel support of enough particles to \
                       normalise its kernel"
                .into(),
        })
    };
    if let Some(f) = source.force {
        let sum: f64 = near
            .iter()
            .map(|&a| vol[a] * kernel.value(&(p.positions[a] - x), h))
            .sum();
        if !(sum > 0.0) {
            return Err(empty());
        }
        for &a in &near {
            let w = kernel.value(&(p.positions[a] - x), h) / sum;
            for k in 0..3 {
                b[3 * a + k] += w * f[k];
            }
        }
    }
    if let Some(m) = source.moment {
        let (mut sum_w, mut sum_g) = (0.0, Vec3::zeros());
        for &a in &near {
            let d = p.positions[a] - x;
            sum_w += vol[a] * kernel.value(&d, h);
            sum_g += kernel.gradient(&d, h) * vol[a];
        }
        if !(sum_w > 0.0) {
            return Err(empty());
        }
        let mean = sum_g / sum_w;
        let g = |a: usize| -> Vec3 {
            let d = p.positions[a] - x;
            kernel.gradient(&d, h) - mean * kernel.value(&d, h)
        };
        let mut big_g = Mat3::zeros();
        for &a in &near {
            big_g += g(a) * (p.positions[a] - x).transpose() * vol[a];
        }
        let gi = big_g.try_inverse().ok_or_else(empty)?;
        let mg = Mat3::from_fn(|i, j| m[i][j]) * gi;
        for &a in &near {
            let f: Vec3 = mg * g(a);
            for k in 0..3 {
                b[3 * a + k] += f[k];
            }
        }
    }
    Ok(b)
}
