//! The per-particle weights every operator and a run read: V, A, α and the kernel sums of
//! the paper's formulation (computed in [`crate::paper`]), or the cell volumes and face
//! areas of `galerkin` ([`crate::galerkin::weights`]). Stored with the run operators.

use serde::{Deserialize, Serialize};

/// Per-particle weights of a discretisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// Σ_b W_ab over all neighbours, self included.
    #[serde(with = "spm_core::blob::f64s")]
    pub kernel_sum: Vec<f64>,
    /// F^V_a (eq. 24) as used by the `volume_factor` option (1 where it does not apply).
    #[serde(with = "spm_core::blob::f64s")]
    pub fv: Vec<f64>,
    /// V_a = F^V_a / Σ_b W_ab (eq. 25).
    #[serde(with = "spm_core::blob::f64s")]
    pub volume: Vec<f64>,
    /// F^A_a (eq. 26) of boundary points (0 for interior points).
    #[serde(with = "spm_core::blob::f64s")]
    pub fa: Vec<f64>,
    /// A_a = F^A_a / (S Σ_{b∈∂Ω} W_ab) (eq. 27) of boundary points (0 for interior points).
    #[serde(with = "spm_core::blob::f64s")]
    pub area: Vec<f64>,
    /// α_a = 1 / Σ_b W_ab V_b (eq. 29) on the rows the `shepard` option selects, else 1.
    #[serde(with = "spm_core::blob::f64s")]
    pub alpha: Vec<f64>,
    /// S = h / (h ∫_plane W) = 10h/7 for the cubic spline (eq. 41).
    pub s: f64,
}

impl Weights {
    /// Number of particles the weights are for (all vectors have this length).
    pub fn len(&self) -> usize {
        self.volume.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.volume.is_empty()
    }

    /// Whether every vector has `n` entries and every value is finite (a stored entry must
    /// pass this before use).
    pub fn is_consistent(&self, n: usize) -> bool {
        [
            &self.kernel_sum,
            &self.fv,
            &self.volume,
            &self.fa,
            &self.area,
            &self.alpha,
        ]
        .iter()
        .all(|v| v.len() == n && v.iter().all(|x| x.is_finite()))
            && self.s.is_finite()
    }

    /// Keeps the first `n` particles' weights (the real ones of an unfolded set).
    pub fn truncate(&mut self, n: usize) {
        for v in [
            &mut self.kernel_sum,
            &mut self.fv,
            &mut self.volume,
            &mut self.fa,
            &mut self.area,
            &mut self.alpha,
        ] {
            v.truncate(n);
        }
    }

    /// The weights of an unfolded particle set: entry g is entry `source[g]`.
    pub fn expanded(&self, source: &[u32]) -> Self {
        let map = |v: &Vec<f64>| source.iter().map(|&s| v[s as usize]).collect();
        Self {
            kernel_sum: map(&self.kernel_sum),
            fv: map(&self.fv),
            volume: map(&self.volume),
            fa: map(&self.fa),
            area: map(&self.area),
            alpha: map(&self.alpha),
            s: self.s,
        }
    }
}
