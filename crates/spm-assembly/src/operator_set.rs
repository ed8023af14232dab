//! The assembled operators of one geometry ([`OperatorSet`]: what `spm export` writes and the
//! patch tests read).

use crate::weights::Weights;
use spm_core::{BlockCsr, ComponentOperator};

/// The displacement boundary (eq. 30): the prescribed points and, for each entry of the
/// scene's `[[displacements]]`, the eq. (30) factor of every prescribed point.
#[derive(Clone, Debug, PartialEq)]
pub struct Dirichlet {
    /// Particles on a `fixed` face, increasing.
    pub points: Vec<usize>,
    /// `factors[k][i]`: u at `points[i]` += `factors[k][i]` · g_k(t) for displacement entry k.
    pub factors: Vec<Vec<f64>>,
}

/// The assembled operators of one geometry (see the crate docs for shapes and equations).
#[derive(Clone, Debug)]
pub struct OperatorSet {
    /// Smoothing length h.
    pub h: f64,
    pub weights: Weights,
    /// K·V (eq. 21), 3N × 3N.
    pub stiffness: BlockCsr,
    /// Γ·A (eq. 22), 3N × 3N.
    pub boundary: BlockCsr,
    /// L = α(K·V + Γ·A), 3N × 3N.
    pub system: BlockCsr,
    /// Traction trace B (eq. 19), N × N_boundary.
    pub traction: ComponentOperator,
    /// Filter Φ (eq. 35), when the scene filters (α_f > 0).
    pub filter: Option<ComponentOperator>,
    /// De-convolution D (eq. 38), when the scene de-convolves.
    pub deconvolution: Option<ComponentOperator>,
    /// Dashpot coefficients per unit mass, 3N (eqs. 31–34), when a face is transmitting.
    pub dashpot: Option<Vec<f64>>,
    /// Prescribed displacements (eq. 30), when a face is fixed.
    pub dirichlet: Option<Dirichlet>,
    /// Seconds spent: neighbours, weights, operators.
    pub seconds: [f64; 3],
}
