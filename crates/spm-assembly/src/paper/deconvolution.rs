//! The de-convolution of eq. (38) as a sparse matrix.

use crate::discretization::Discretization;
use crate::rows::scalar_rows;
use crate::weights::Weights;
use spm_core::{Par, ScalarCsr};
use spm_scene::spec::DeconvolutionKernel;

/// D with u_a = (⟨u⟩_a − Σ_{b≠a} ⟨u⟩_b Ŵ_ab V_b) / (Ŵ_aa V_a) (eq. 38), Ŵ_ab = α̃_a W_ab:
/// D_aa = 1/(α̃_a W(0) V_a), D_ab = −W_ab V_b / (W(0) V_a) (α̃ cancels off the diagonal).
///
/// α̃_a = α_a (eq. 29) with `deconvolution_kernel = "shepard"` (constants reproduced
/// exactly on every row), 1 with `"literal"`. Only `rows` are assembled when given (receivers
/// need only their rows); other rows are empty.
pub fn deconvolution(
    d: &Discretization,
    w: &Weights,
    rows: Option<&[usize]>,
    par: Par,
) -> ScalarCsr {
    let p = d.particles;
    let w0 = d.kernel.value(&spm_core::Vec3::zeros(), d.h);
    let mut wanted = vec![rows.is_none(); p.len()];
    if let Some(r) = rows {
        for &a in r {
            wanted[a] = true;
        }
    }
    scalar_rows(p.len(), p.len(), par, |a| {
        if !wanted[a] {
            return vec![];
        }
        let at = match d.formulation.deconvolution_kernel {
            DeconvolutionKernel::Shepard => w.alpha[a],
            DeconvolutionKernel::Literal => 1.0,
        };
        let diag = w0 * w.volume[a];
        d.neighbors
            .of(a)
            .iter()
            .map(|&b| {
                let bu = b as usize;
                if bu == a {
                    (b, 1.0 / (at * diag))
                } else {
                    let wab = d.kernel.value(&(p.positions[a] - p.positions[bu]), d.h);
                    (b, -wab * w.volume[bu] / diag)
                }
            })
            .collect()
    })
}
