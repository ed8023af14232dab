//! Surface cells of boundary points, for sampling loads by area overlap (FORMULATION.md,
//! "Loads"): a traction patch applies to each boundary point the traction times the overlap of
//! its cell with the patch, so the applied resultant equals ∫ T dS exactly.
//!
//! The cell of a boundary point on a face is its lattice cell in the face's two tangential
//! axes, `[x − dx/2, x + dx/2]` clipped to the face (half cells on edges, quarter cells at
//! corners), built from the *unjittered* lattice coordinates, so the cells of a face tile it
//! exactly whatever the jitter.

use super::axis_box::Face;
use super::lattice::Particles;

/// A rectangle in the tangential coordinates of a face: `[u0, u1] × [v0, v1]`, with
/// u, v the axes `(k + 1) % 3` and `(k + 2) % 3` of the face normal axis k.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceRect {
    pub u: [f64; 2],
    pub v: [f64; 2],
}

impl FaceRect {
    /// Area (0 for an empty rectangle).
    pub fn area(&self) -> f64 {
        (self.u[1] - self.u[0]).max(0.0) * (self.v[1] - self.v[0]).max(0.0)
    }
    /// The intersection with another rectangle.
    pub fn intersect(&self, o: &FaceRect) -> FaceRect {
        FaceRect {
            u: [self.u[0].max(o.u[0]), self.u[1].min(o.u[1])],
            v: [self.v[0].max(o.v[0]), self.v[1].min(o.v[1])],
        }
    }
}

/// The tangential axes (u, v) of a face.
pub fn tangential_axes(face: Face) -> (usize, usize) {
    let k = face.axis();
    ((k + 1) % 3, (k + 2) % 3)
}

/// The surface cell of particle `a` on `face`, or `None` if `a` is not on that face.
pub fn face_cell(p: &Particles, a: usize, face: Face) -> Option<FaceRect> {
    if !p.facets_of(a).iter().any(|f| f.face == face) {
        return None;
    }
    let idx = p.lattice_index(a);
    let (u, v) = tangential_axes(face);
    let range = |axis: usize| {
        let (lo, hi, dx) = (p.domain.min[axis], p.domain.max[axis], p.spacing[axis]);
        let x = lo + idx[axis] as f64 * dx;
        [(x - 0.5 * dx).max(lo), (x + 0.5 * dx).min(hi)]
    };
    Some(FaceRect {
        u: range(u),
        v: range(v),
    })
}

/// The overlap areas of the boundary points' cells on `face` with `patch`: `(boundary index
/// j, area)` for every point whose cell overlaps it, in boundary order. The areas sum to the
/// area of `patch` ∩ face, to rounding.
pub fn patch_overlaps(p: &Particles, face: Face, patch: &FaceRect) -> Vec<(u32, f64)> {
    p.boundary
        .iter()
        .enumerate()
        .filter_map(|(j, &a)| {
            let cell = face_cell(p, a, face)?;
            let area = cell.intersect(patch).area();
            (area > 0.0).then_some((j as u32, area))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{AxisBox, LatticeSpec};
    use spm_core::Vec3;

    fn particles(jitter: f64) -> Particles {
        let b = AxisBox::new(Vec3::zeros(), Vec3::new(7.0, 6.0, 5.0)).unwrap();
        Particles::lattice(b, LatticeSpec::PointsPerSide([15, 13, 11]), jitter, 9).unwrap()
    }

    #[test]
    fn cells_tile_every_face() {
        for jitter in [0.0, 0.3] {
            let p = particles(jitter);
            for face in Face::ALL {
                let (u, v) = tangential_axes(face);
                let whole = FaceRect {
                    u: [p.domain.min[u], p.domain.max[u]],
                    v: [p.domain.min[v], p.domain.max[v]],
                };
                let s: f64 = patch_overlaps(&p, face, &whole).iter().map(|x| x.1).sum();
                // Sum of ≤ 225 areas of size ≤ 0.25: rounding ≤ 256 ε · area.
                assert!(
                    (s - whole.area()).abs() <= 256.0 * f64::EPSILON * whole.area(),
                    "{face:?}: {s}"
                );
            }
        }
    }

    #[test]
    fn patch_resultant_is_exact_aligned_or_not() {
        let p = particles(0.0);
        // The paper's 1 × 1 patch centred at (3.5, 3.5) on x3 = 0: aligned with cell edges
        // (dx = 0.5, cells [3.25, 3.75] ...) it covers 3×3 points with half/quarter weights;
        // misaligned patches cut cells arbitrarily.
        for (c, size) in [
            ((3.5, 3.0), 1.0),
            ((3.37, 2.91), 1.0),
            ((0.2, 5.9), 0.73),
            ((6.99, 0.01), 2.0),
        ] {
            let patch = FaceRect {
                u: [c.0 - size / 2.0, c.0 + size / 2.0],
                v: [c.1 - size / 2.0, c.1 + size / 2.0],
            };
            let clipped = patch.intersect(&FaceRect {
                u: [0.0, 7.0],
                v: [0.0, 6.0],
            });
            // z_min face: tangential axes (x, y).
            let s: f64 = patch_overlaps(&p, Face::ZMin, &patch)
                .iter()
                .map(|x| x.1)
                .sum();
            assert!(
                (s - clipped.area()).abs() <= 64.0 * f64::EPSILON * clipped.area().max(1.0),
                "{c:?}: {s} vs {}",
                clipped.area()
            );
        }
        // The aligned paper patch touches exactly the 3 × 3 points at 3.0, 3.5, 4.0 with
        // areas 1/16 (corners), 1/8 (sides), 1/4 (centre): 9 points, not 2.25× the area.
        let patch = FaceRect {
            u: [3.0, 4.0],
            v: [2.5, 3.5],
        };
        let o = patch_overlaps(&p, Face::ZMin, &patch);
        assert_eq!(o.len(), 9);
        let mut areas: Vec<f64> = o.iter().map(|x| x.1).collect();
        areas.sort_by(f64::total_cmp);
        assert_eq!(
            areas,
            vec![0.0625, 0.0625, 0.0625, 0.0625, 0.125, 0.125, 0.125, 0.125, 0.25]
        );
    }
}
