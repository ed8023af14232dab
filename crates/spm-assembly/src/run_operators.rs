//! What a run steps with, assembled once per geometry (and stored, spm-store):
//! [`RunOperators`] holds only what every load case of the geometry uses — the weights, the
//! system operator L, the filter Φ (when the scene filters), the dashpots (when a face is
//! transmitting) and the prescribed points (when a face is fixed). What a load case adds is
//! computed from the stored weights on demand ([`crate::LocalContext`]); the assembly is
//! [`crate::assemble_run`].

use crate::weights::Weights;
use serde::{Deserialize, Serialize};
use spm_core::{BlockCsr, ComponentOperator, StepMatrix};
use spm_scene::spec::SceneSpec;

/// The operators of one geometry that every load case uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOperators {
    /// Smoothing length h.
    pub h: f64,
    /// Number of (real) particles N.
    pub particles: usize,
    /// V, A, α of the particles (eqs. 25, 27, 29).
    pub weights: Weights,
    /// L = α(K·V + Γ·A), 3N × 3N (empty when L was assembled straight into `stepping`).
    pub system: BlockCsr,
    /// L as assembled straight into the scene's stencil storage
    /// ([`crate::SystemTarget::Stencil`]; `galerkin`), when it was: then `system` is empty.
    /// Not stored (the store holds L's blocks: an entry is never written without them).
    #[serde(skip)]
    pub stepping: Option<StepMatrix>,
    /// Φ (eq. 35), when `filter.alpha > 0`.
    pub filter: Option<ComponentOperator>,
    /// Dashpot coefficients per unit mass (eqs. 31–34), 3N, when a face is transmitting.
    #[serde(with = "spm_core::blob::opt_f64s")]
    pub dashpot: Option<Vec<f64>>,
    /// The particles on fixed faces (eq. 30), when a face is fixed.
    pub prescribed: Option<Vec<usize>>,
    /// Seconds spent: neighbours, weights, operators.
    pub seconds: [f64; 3],
    /// The extreme eigenvalue of L, a property of the geometry computed once and stored with
    /// the operators (spm-spectra's `critical::extreme`); `None` until it is computed.
    pub extreme: Option<Extreme>,
}

/// How [`Extreme`] was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtremeMethod {
    /// Lanczos in the mass inner product (L self-adjoint in it: `galerkin`), with the
    /// residual bound of the extreme Ritz pair.
    Lanczos,
    /// Power iteration (L not symmetric: the paper's), an estimate from below.
    Power,
}

/// max |λ(L)| of the stored L (not divided by ρ: A = L/ρ for a homogeneous density), the
/// number the critical step Δt_c = Ω_crit/sqrt(max|λ(L/ρ)|) is computed from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    pub method: ExtremeMethod,
    /// The estimate of max |λ| (the extreme Ritz value, or power iteration's).
    pub estimate: f64,
    /// The value Δt_c is computed from: for Lanczos the estimate plus its residual bound,
    /// capped by Gershgorin's; for power iteration the estimate.
    pub bound: f64,
    /// Gershgorin's bound max_r Σ_c |L_rc| (an upper bound on max |λ| for any matrix).
    pub gershgorin: f64,
    /// Products with L.
    pub matvecs: u32,
    /// Lanczos: the residual bound relative to the estimate; power: the relative change of
    /// the estimate over its last window.
    pub convergence: f64,
    /// Seconds spent.
    pub seconds: f64,
}

impl RunOperators {
    /// Why each part is (or is not) there, for a store's `meta.toml`.
    pub fn built(&self, spec: &SceneSpec) -> Vec<(String, String)> {
        let mut v = vec![
            (
                "weights".into(),
                "V, A, alpha: every run (mass, loads, receivers)".into(),
            ),
            (
                "system".into(),
                format!("L, {} blocks: every run", self.system_blocks()),
            ),
        ];
        v.push(match &self.filter {
            Some(f) => (
                "filter".into(),
                format!(
                    "filter.alpha = {} > 0: {} pairs",
                    spec.filter.alpha,
                    f.nnz_pairs()
                ),
            ),
            None => ("filter".into(), "not built: filter.alpha = 0".into()),
        });
        v.push(match &self.dashpot {
            Some(_) => ("dashpot".into(), "a face is transmitting".into()),
            None => ("dashpot".into(), "not built: no transmitting face".into()),
        });
        v.push(match &self.prescribed {
            Some(p) => (
                "prescribed".into(),
                format!("{} points on fixed faces", p.len()),
            ),
            None => ("prescribed".into(), "not built: no fixed face".into()),
        });
        v.push((
            "traction, deconvolution, eq30".into(),
            "not stored: each load case computes the columns of B of its loads, the rows of D \
             of its receivers and the eq. (30) factors of its displacements from the weights"
                .into(),
        ));
        v
    }

    /// Checks the sizes of a loaded entry against the scene's particle count, so stale or
    /// corrupt data never reaches the stepping.
    pub fn verify(&self, n: usize) -> Result<(), MismatchError> {
        let bad = |part: &'static str| Err(MismatchError::Part { part, n });
        if self.particles != n || !self.weights.is_consistent(n) {
            return bad("weights");
        }
        if self.system.nrows() != n || self.system.ncols() != n {
            return bad("system operator L");
        }
        if self.stepping.as_ref().is_some_and(|m| m.nrows() != n) {
            return bad("system operator L");
        }
        if let Some(f) = &self.filter {
            if f.nrows() != n || f.ncols() != n {
                return bad("filter");
            }
        }
        if let Some(c) = &self.dashpot {
            if c.len() != 3 * n || c.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return bad("dashpot");
            }
        }
        if let Some(p) = &self.prescribed {
            if p.iter().any(|&a| a >= n) {
                return bad("prescribed points");
            }
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(MismatchError::SmoothingLength { h: self.h });
        }
        if let Some(e) = &self.extreme {
            let ok = |x: f64| x.is_finite() && x >= 0.0;
            if !(ok(e.estimate) && ok(e.bound) && ok(e.gershgorin) && e.bound >= e.estimate) {
                return bad("extreme eigenvalue");
            }
        }
        Ok(())
    }

    /// Blocks of L (those the stencil storage represents, when L was assembled into it).
    pub fn system_blocks(&self) -> usize {
        self.stepping
            .as_ref()
            .map_or(self.system.nnz_blocks(), |m| m.nnz_blocks())
    }

    /// Bytes of the stored arrays.
    pub fn bytes(&self) -> usize {
        self.system.bytes()
            + self.stepping.as_ref().map_or(0, |m| m.bytes())
            + self.filter.as_ref().map_or(0, |f| f.bytes())
            + self.dashpot.as_ref().map_or(0, |c| 8 * c.len())
            + self.prescribed.as_ref().map_or(0, |p| 8 * p.len())
            + 6 * 8 * self.particles
    }
}

/// Why loaded [`RunOperators`] do not fit a scene ([`RunOperators::verify`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MismatchError {
    /// A part's size (or a value: negative dashpots, points out of range) does not fit.
    #[error("{part} does not fit {n} particles")]
    Part { part: &'static str, n: usize },
    /// h is not a positive number.
    #[error("h = {h} is not a positive number")]
    SmoothingLength { h: f64 },
}
