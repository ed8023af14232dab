//! The displacement boundary (eq. 30): the points of `fixed` faces and the factors of a
//! prescribed displacement.

use crate::discretization::Discretization;
use crate::weights::Weights;
use spm_scene::spec::{BoundarySection, FaceType};

/// The points whose displacement is prescribed (any facet on a `fixed` face), increasing.
pub fn prescribed_points(d: &Discretization, faces: &BoundarySection) -> Vec<usize> {
    let p = d.particles;
    p.boundary
        .iter()
        .copied()
        .filter(|&a| {
            p.facets_of(a)
                .iter()
                .any(|f| faces.of(f.face) == FaceType::Fixed)
        })
        .collect()
}

/// Eq. (30) for a displacement g uniform over the prescribed points of one face: u_a =
/// g Σ_{b} W_ab S A_a over the prescribed boundary neighbours b on that face; returns the
/// factor S A_a Σ_b W_ab for each point in `points` (eq. 30 as printed: A_a, not A_b — so
/// the factor is F^A_a times the share of a's boundary kernel sum that lies on the face).
pub fn eq30_factors(
    d: &Discretization,
    w: &Weights,
    points: &[usize],
    on_face: &[bool],
) -> Vec<f64> {
    let p = d.particles;
    points
        .iter()
        .map(|&a| {
            let s: f64 = d
                .neighbors
                .of(a)
                .iter()
                .filter(|&&b| on_face[b as usize])
                .map(|&b| {
                    d.kernel
                        .value(&(p.positions[a] - p.positions[b as usize]), d.h)
                })
                .sum();
            w.s * w.area[a] * s
        })
        .collect()
}
