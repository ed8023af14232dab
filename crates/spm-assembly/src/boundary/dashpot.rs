//! The transmitting boundary (eqs. 31–34): the lumped boundary weights and the dashpot
//! coefficients of the points on transmitting faces.
//!
//! On a box every facet normal is a coordinate axis, so the local frame R_a of eq. (33) is a
//! permutation of the global one and the paper's local 3×3 solve is diagonal in global
//! components; the dashpot acts per facet with the facet's share.

use crate::discretization::Discretization;
use crate::rows::map_rows;
use crate::weights::Weights;
use spm_core::Par;
use spm_scene::spec::BoundarySection;

/// The lumped boundary weight w_a = α_a Σ_{b∈∂Ω} W_ab A_b of each particle (0 off ∂Ω's
/// support): the weight the paper's traction term (eq. 19, lumped) and the dashpot of
/// eq. (33) carry at the point itself.
pub fn lumped_boundary_weight(d: &Discretization, w: &Weights, par: Par) -> Vec<f64> {
    map_rows(d.particles.len(), par, |a| lumped_weight_of(d, w, a))
}

/// w_a of one row, summed over its boundary neighbours in neighbour order.
pub fn lumped_weight_of(d: &Discretization, w: &Weights, a: usize) -> f64 {
    let p = d.particles;
    let s: f64 = d
        .neighbors
        .of(a)
        .iter()
        .filter(|&&b| p.boundary_index[b as usize].is_some())
        .map(|&b| {
            let bu = b as usize;
            d.kernel.value(&(p.positions[a] - p.positions[bu]), d.h) * w.area[bu]
        })
        .sum();
    w.alpha[a] * s
}

/// The diagonal dashpot coefficients per unit mass, 3N values (eqs. 31–34): for a point on
/// transmitting facets f (normal n_f, share s_f),
/// c_{3a+i} = w_a Σ_f s_f [c_p n_{f,i}² + c_s (1 − n_{f,i}²)], so that the dashpot force per
/// unit mass is −c ⊙ v. Zero on points without a transmitting facet.
pub fn dashpots(d: &Discretization, faces: &BoundarySection, lumped: &[f64]) -> Vec<f64> {
    let p = d.particles;
    let (cp, cs) = (d.material.c_p(), d.material.c_s());
    let mut c = vec![0.0; 3 * p.len()];
    for &a in &p.boundary {
        for f in p.facets_of(a) {
            if !faces.has_dashpots(f.face) {
                continue;
            }
            for i in 0..3 {
                let n2 = f.normal[i] * f.normal[i];
                c[3 * a + i] += lumped[a] * f.share * (cp * n2 + cs * (1.0 - n2));
            }
        }
    }
    c
}

/// The damping coefficients of a run, 3N values per unit mass: the dashpots (when a face has
/// them) plus the damping rate d of the absorbing layers at each particle, on its three
/// components (spm_scene's `SceneSpec::layer_damping`: ü + D u̇ with D = diag d joins the
/// integrators' diagonal C). `None` when the scene has neither.
pub fn with_layer_damping(
    spec: &spm_scene::SceneSpec,
    particles: &spm_scene::Particles,
    dashpot: Option<Vec<f64>>,
) -> Result<Option<Vec<f64>>, spm_scene::SceneError> {
    let Some(d) = spec.layer_damping(particles)? else {
        return Ok(dashpot);
    };
    let mut c = dashpot.unwrap_or_else(|| vec![0.0; 3 * particles.len()]);
    for (a, &da) in d.iter().enumerate() {
        for i in 0..3 {
            c[3 * a + i] += da;
        }
    }
    Ok(Some(c))
}
