//! The forcing of a point source in `galerkin`: the body force F δ(x − x_s) of a point
//! force and −M·∇δ(x − x_s) of a moment tensor (Aki & Richards 2002, eq. 3.18) tested with
//! the shape functions, so that the nodal forces are exactly the weak form's,
//!
//! f_I = ∫ ψ_I F δ(x − x_s) dx = ψ_I(x_s) F,   f_I = −∫ ψ_I M·∇δ(x − x_s) dx = M ∇ψ_I(x_s).
//!
//! (The second by parts: with b_i = −M_ij ∂_j δ(x − x_s), ∫ ψ_I ∂_j δ dx = −∂_jψ_I(x_s), so
//! f_Ii = M_ij ∂_jψ_I(x_s); for an explosion M = M₀ I the forces point away from x_s, as
//! ∇ψ_I(x_s) points towards x_I.)
//! Σ_I ψ_I = 1 gives Σ_I f_I = F for a force and Σ_I f_I = 0 for a moment tensor; the linear
//! reproduction Σ_I ψ_I x_I = x gives Σ_I x_I ⊗ f_I = M (the first moment of the forces is
//! the moment tensor): both tested. ∇ψ_I(x_s) is the centred difference of ψ_I at
//! x_s ± ε e_j, ε = 1e-4 dx (ψ is as smooth as the kernel there: truncation ~1e-8 of the
//! gradient, rounding ~1e-12).

use super::cells::Cells;
use super::shape::{shape_error, Rk, ShapeFunctions};
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use spm_core::Vec3;
use spm_scene::Particles;
use std::collections::BTreeMap;

/// A point source: its position and either a force F or a moment tensor M (rows x, y, z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointSource {
    pub position: Vec3,
    pub force: Option<Vec3>,
    pub moment: Option<[[f64; 3]; 3]>,
}

/// The relative step of the centred difference of ∇ψ_I (times dx).
const GRADIENT_STEP: f64 = 1e-4;

/// The nodal forces f_I of `source` (3N values, N, not per unit volume).
pub fn point_source_forces(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rk: Rk,
    source: &PointSource,
) -> Result<Vec<f64>, AssemblyError> {
    let volume = Cells::of(p, rk.split).volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk)?;
    let eval = |x: &Vec3| -> Result<Vec<(u32, [f64; 3])>, AssemblyError> {
        let mut buf = Vec::new();
        sf.eval3(x, &mut buf)
            .map_err(|m| shape_error(h / p.dx(), m))?;
        Ok(buf)
    };
    let mut f = vec![0.0; 3 * p.len()];
    let x = source.position;
    if let Some(force) = source.force {
        for (i, psi) in eval(&x)? {
            for k in 0..3 {
                f[3 * i as usize + k] += psi[k] * force[k];
            }
        }
    }
    if let Some(m) = source.moment {
        let eps = GRADIENT_STEP * p.dx();
        // ∂_j ψ̃_I^k(x_s) for every I of the supports at x_s ± ε e_j, I increasing.
        let mut grad: BTreeMap<u32, [[f64; 3]; 3]> = BTreeMap::new();
        for j in 0..3 {
            let mut e = Vec3::zeros();
            e[j] = eps;
            for (sign, at) in [(1.0, x + e), (-1.0, x - e)] {
                for (i, psi) in eval(&at)? {
                    let g = grad.entry(i).or_default();
                    for k in 0..3 {
                        g[k][j] += sign * psi[k] / (2.0 * eps);
                    }
                }
            }
        }
        for (i, g) in grad {
            for k in 0..3 {
                f[3 * i as usize + k] += (0..3).map(|j| m[k][j] * g[k][j]).sum::<f64>();
            }
        }
    }
    let share = rk.mirrors.share_at(p, &x);
    if share != 1.0 {
        for v in f.iter_mut() {
            *v *= share;
        }
    }
    Ok(f)
}

/// The forcing per unit volume y_I = f_I / V_I of `source` (3N values), as the traction
/// forcing of a load ([`super::traction_forcing`]).
pub fn point_source_forcing(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rk: Rk,
    source: &PointSource,
) -> Result<Vec<f64>, AssemblyError> {
    let volume = Cells::of(p, rk.split).volumes();
    let mut y = point_source_forces(p, kernel, h, rk, source)?;
    for (i, chunk) in y.chunks_mut(3).enumerate() {
        for c in chunk {
            *c /= volume[i];
        }
    }
    Ok(y)
}
