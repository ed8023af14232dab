//! The smoothing filter of eq. (35) as a sparse matrix.

use crate::discretization::Discretization;
use crate::rows::scalar_rows;
use crate::weights::Weights;
use spm_core::{Par, ScalarCsr};

/// Φ = (1 − α_f) I + α_f N with N_ab = W_ab V_b / Σ_{c≠a} W_ac V_c for b ≠ a (eq. 35; its
/// denominator "Σ U W_ab V_b" is read as Σ W_ab V_b, FORMULATION.md). A particle with no
/// neighbour but itself keeps its value (row of the identity).
pub fn filter(d: &Discretization, w: &Weights, alpha_f: f64, par: Par) -> ScalarCsr {
    let p = d.particles;
    scalar_rows(p.len(), p.len(), par, |a| {
        let wv = |b: usize| d.kernel.value(&(p.positions[a] - p.positions[b]), d.h) * w.volume[b];
        let nb = d.neighbors.of(a);
        let denom: f64 = nb
            .iter()
            .filter(|&&b| b as usize != a)
            .map(|&b| wv(b as usize))
            .sum();
        if denom <= 0.0 {
            return vec![(a as u32, 1.0)];
        }
        nb.iter()
            .map(|&b| {
                let bu = b as usize;
                (
                    b,
                    if bu == a {
                        1.0 - alpha_f
                    } else {
                        alpha_f * wv(bu) / denom
                    },
                )
            })
            .collect()
    })
}
