//! The particles of a box lattice: points per side or a spacing, the boundary points with
//! their facets, and an optional seeded jitter.

use super::axis_box::{AxisBox, Face};
use crate::error::SceneError;
use spm_core::{Num, SplitMix64, Vec3};

/// How the lattice is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LatticeSpec {
    /// `n[axis]` points per side, boundary points included (spacing `L/(n − 1)` per axis).
    PointsPerSide([usize; 3]),
    /// A spacing `dx`; every side length must be a whole multiple of it (to 1e-9 relative).
    Spacing(f64),
}

/// One face that a boundary point lies on: outward unit normal and the point's share of the
/// surface measure it carries for that face (equal shares: 1 on a face, 1/2 on an edge,
/// 1/3 at a corner; FORMULATION.md "Facets").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Facet {
    pub face: Face,
    pub normal: Vec3,
    pub share: f64,
}

/// The particles of a box lattice, in lattice order (x fastest, then y, then z).
#[derive(Clone, Debug)]
pub struct Particles {
    /// The box Ω.
    pub domain: AxisBox,
    /// Points per axis.
    pub dims: [usize; 3],
    /// Lattice spacing per axis.
    pub spacing: Vec3,
    /// Positions x_a.
    pub positions: Vec<Vec3>,
    /// For each particle, its position in [`Particles::boundary`] if it is a boundary point.
    pub boundary_index: Vec<Option<u32>>,
    /// The boundary points (particle indices, increasing).
    pub boundary: Vec<usize>,
    /// The facets of each boundary point, in the order of [`Particles::boundary`].
    pub facets: Vec<Vec<Facet>>,
}

/// The lattice spacings and smoothing lengths h a scene may have, in its own length unit.
///
/// The operators are computed in the scene's units, and the kernel's derivatives divide by
/// h⁵ (`spm_assembly::kernel`), a normal f64 only for about 3e-62 < h < 4e61: the Lamb
/// scene's 7³ lattice scaled had a zero or infinite paper operator at dx = 1.2e±62 (and a
/// finite one at 1.2e±60), galerkin's between about 1e±76 and 1e±84 ("the operator is zero"
/// after the assembly). [1e-30, 1e30] keeps h⁵ over a hundred decades inside f64, for the kernel's
/// constants, the sums over neighbours and the moduli of [`crate::spec::MATERIAL_RANGE`].
pub const LENGTH_RANGE: [f64; 2] = [1e-30, 1e30];

/// Largest jitter amplitude, as a fraction of the spacing: below 1/2 no two points can swap
/// or meet, and interior points stay strictly inside the box.
pub const MAX_JITTER: f64 = 0.5;

impl Particles {
    /// Validates a lattice description and returns its points per axis, without building it.
    pub fn lattice_dims(
        domain: &AxisBox,
        spec: LatticeSpec,
        jitter: f64,
    ) -> Result<[usize; 3], SceneError> {
        let size = domain.size();
        let dims = match spec {
            LatticeSpec::PointsPerSide(n) => {
                for (axis, &k) in n.iter().enumerate() {
                    if k < 2 {
                        return Err(SceneError::invalid(
                            format!("lattice.n[{axis}]"),
                            k,
                            "at least 2 points per side (the boundary points)",
                        ));
                    }
                }
                n
            }
            LatticeSpec::Spacing(dx) => {
                if !(dx.is_finite() && dx > 0.0) {
                    return Err(SceneError::invalid(
                        "lattice.spacing",
                        dx,
                        "a finite spacing > 0",
                    ));
                }
                let mut n = [0; 3];
                for axis in 0..3 {
                    let cells = (size[axis] / dx).round();
                    if cells < 1.0 || ((cells * dx - size[axis]).abs() > 1e-9 * size[axis]) {
                        return Err(SceneError::invalid(
                            "lattice.spacing",
                            dx,
                            format!(
                                "a divisor of the box side {} along axis {axis} (use lattice.n \
                                 otherwise)",
                                Num(size[axis])
                            ),
                        ));
                    }
                    if cells > 1e8 {
                        return Err(SceneError::invalid(
                            "lattice.spacing",
                            dx,
                            "at most 1e8 cells per side",
                        ));
                    }
                    n[axis] = cells as usize + 1;
                }
                n
            }
        };
        let [lo, hi] = LENGTH_RANGE;
        for (axis, &k) in dims.iter().enumerate() {
            let dx = size[axis] / (k - 1) as f64;
            if !(lo..=hi).contains(&dx) {
                let range = format!(
                    "[{}, {}] (the operators are computed in the scene's units, and beyond \
                     this range f64 cannot hold the kernel's derivatives, which divide by h^5; \
                     change the length unit)",
                    Num(lo),
                    Num(hi)
                );
                return Err(match spec {
                    LatticeSpec::Spacing(dx) => {
                        SceneError::invalid("lattice.spacing", dx, format!("a spacing in {range}"))
                    }
                    LatticeSpec::PointsPerSide(_) => SceneError::invalid(
                        format!("domain.max[{axis}]"),
                        domain.max[axis],
                        format!(
                            "a box whose side along x{} (here {}) over lattice.n[{axis}] - 1 = \
                             {} cells gives a lattice spacing (here {}) in {range}",
                            axis + 1,
                            Num(size[axis]),
                            k - 1,
                            Num(dx)
                        ),
                    ),
                });
            }
        }
        if !(jitter.is_finite() && (0.0..MAX_JITTER).contains(&jitter)) {
            return Err(SceneError::invalid(
                "lattice.jitter",
                jitter,
                format!("a fraction of the spacing in [0, {MAX_JITTER})"),
            ));
        }
        match dims.iter().try_fold(1usize, |acc, &k| acc.checked_mul(k)) {
            Some(c) if c <= u32::MAX as usize => Ok(dims),
            _ => Err(SceneError::invalid(
                "lattice.n",
                format!("{dims:?}"),
                "fewer than 2^32 particles",
            )),
        }
    }

    /// A lattice on `domain`, jittered by `jitter` (fraction of the spacing, uniform in
    /// `[-jitter, jitter)·dx` per coordinate) with the stream of `seed`.
    ///
    /// Interior points move in all three coordinates; boundary points move only within their
    /// faces (a face point in its two tangential coordinates, an edge point along the edge,
    /// corners not at all), so the boundary stays the box.
    pub fn lattice(
        domain: AxisBox,
        spec: LatticeSpec,
        jitter: f64,
        seed: u64,
    ) -> Result<Self, SceneError> {
        let dims = Self::lattice_dims(&domain, spec, jitter)?;
        let count = dims.iter().product::<usize>();
        let size = domain.size();
        let spacing = Vec3::from_fn(|axis, _| size[axis] / (dims[axis] - 1) as f64);

        let mut rng = SplitMix64::new(seed);
        let mut positions = Vec::with_capacity(count);
        let mut boundary_index = Vec::with_capacity(count);
        let mut boundary = Vec::new();
        let mut facets = Vec::new();
        for iz in 0..dims[2] {
            for iy in 0..dims[1] {
                for ix in 0..dims[0] {
                    let idx = [ix, iy, iz];
                    let mut x = Vec3::zeros();
                    let mut on = Vec::new();
                    for axis in 0..3 {
                        let (i, n) = (idx[axis], dims[axis]);
                        // The last point sits exactly on max, not at min + (n-1)·dx.
                        x[axis] = if i == n - 1 {
                            domain.max[axis]
                        } else {
                            domain.min[axis] + i as f64 * spacing[axis]
                        };
                        if i == 0 {
                            on.push(Face::of(axis, false));
                        } else if i == n - 1 {
                            on.push(Face::of(axis, true));
                        } else if jitter > 0.0 {
                            x[axis] += jitter * spacing[axis] * rng.next_symmetric();
                        }
                    }
                    let a = positions.len();
                    positions.push(x);
                    if on.is_empty() {
                        boundary_index.push(None);
                    } else {
                        boundary_index.push(Some(boundary.len() as u32));
                        boundary.push(a);
                        let share = 1.0 / on.len() as f64;
                        facets.push(
                            on.into_iter()
                                .map(|face| Facet {
                                    face,
                                    normal: face.normal(),
                                    share,
                                })
                                .collect(),
                        );
                    }
                }
            }
        }
        Ok(Self {
            domain,
            dims,
            spacing,
            positions,
            boundary_index,
            boundary,
            facets,
        })
    }

    /// Number of particles N.
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    /// Whether there are no particles (never, for a valid lattice).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// The reference spacing `dx` that `h = h_over_dx · dx` refers to: the largest axis spacing,
    /// so that a support of radius `2h` reaches the nearest neighbours along every axis.
    pub fn dx(&self) -> f64 {
        self.spacing.max()
    }
    /// Lattice index `(ix, iy, iz)` of particle `a`.
    pub fn lattice_index(&self, a: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [a % nx, (a / nx) % ny, a / (nx * ny)]
    }
    /// Facets of particle `a` (empty for interior points).
    pub fn facets_of(&self, a: usize) -> &[Facet] {
        match self.boundary_index[a] {
            Some(j) => &self.facets[j as usize],
            None => &[],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> AxisBox {
        AxisBox::new(Vec3::zeros(), Vec3::new(2.0, 1.0, 3.0)).unwrap()
    }

    #[test]
    fn counts_facets_and_order() {
        let p =
            Particles::lattice(unit_box(), LatticeSpec::PointsPerSide([5, 3, 4]), 0.0, 0).unwrap();
        assert_eq!(p.len(), 60);
        let interior = 3 * 2;
        assert_eq!(p.boundary.len(), 60 - interior);
        let corners = p.facets.iter().filter(|f| f.len() == 3).count();
        let edges = p.facets.iter().filter(|f| f.len() == 2).count();
        assert_eq!(corners, 8);
        assert_eq!(edges, 4 * (3 + 1 + 2));
        // x fastest
        assert_eq!(p.positions[1], Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(p.positions[5], Vec3::new(0.0, 0.5, 0.0));
        assert_eq!(p.lattice_index(59), [4, 2, 3]);
        assert_eq!(*p.positions.last().unwrap(), Vec3::new(2.0, 1.0, 3.0));
        for f in &p.facets {
            let s: f64 = f.iter().map(|x| x.share).sum();
            assert!((s - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn spacing_must_divide_the_box() {
        let p = Particles::lattice(unit_box(), LatticeSpec::Spacing(0.5), 0.0, 0).unwrap();
        assert_eq!(p.dims, [5, 3, 7]);
        let e = Particles::lattice(unit_box(), LatticeSpec::Spacing(0.4), 0.0, 0).unwrap_err();
        assert!(e.to_string().contains("lattice.spacing"), "{e}");
        let e = Particles::lattice(unit_box(), LatticeSpec::PointsPerSide([1, 3, 3]), 0.0, 0)
            .unwrap_err();
        assert!(e.to_string().contains("lattice.n[0]"), "{e}");
    }

    #[test]
    fn jitter_keeps_boundary_points_on_their_faces() {
        let b = unit_box();
        let p0 = Particles::lattice(b, LatticeSpec::PointsPerSide([6, 5, 7]), 0.0, 0).unwrap();
        let p = Particles::lattice(b, LatticeSpec::PointsPerSide([6, 5, 7]), 0.3, 42).unwrap();
        let q = Particles::lattice(b, LatticeSpec::PointsPerSide([6, 5, 7]), 0.3, 42).unwrap();
        assert_eq!(p.positions, q.positions, "seeded jitter is reproducible");
        let mut moved = 0;
        for a in 0..p.len() {
            for f in p.facets_of(a) {
                assert_eq!(p.positions[a][f.face.axis()], b.face_coordinate(f.face));
            }
            let d = p.positions[a] - p0.positions[a];
            for axis in 0..3 {
                assert!(d[axis].abs() <= 0.3 * p.spacing[axis]);
            }
            moved += (d.norm() > 0.0) as usize;
        }
        let corners_fixed = p.facets.iter().filter(|f| f.len() == 3).count();
        assert_eq!(moved, p.len() - corners_fixed);
    }
}
