//! Every pair of particles within the kernel support `2h`, by cell lists, in a deterministic
//! order, with a brute-force oracle.

use rayon::prelude::*;
use spm_core::{Par, Vec3};

/// Every particle's neighbours within the support radius `R = 2h`, self included, in
/// increasing index order: the row patterns of every operator.
///
/// The pair predicate is `|x_a − x_b|² < R²` (the kernel vanishes at `r = 2h`), evaluated
/// identically by the cell-list search and the brute-force oracle, so the two agree exactly,
/// also for pairs at `(1 ± 1e-9)·R`.
#[derive(Clone, Debug, PartialEq)]
pub struct Neighbors {
    radius: f64,
    offsets: Vec<usize>,
    indices: Vec<u32>,
}

#[inline]
fn within(xa: &Vec3, xb: &Vec3, r2: f64) -> bool {
    (xa - xb).norm_squared() < r2
}

impl Neighbors {
    /// Cell-list search: cells of side slightly above `radius`, so any pair closer than the
    /// radius lies in the same or adjacent cells; O(N) for a lattice.
    ///
    /// # Panics
    /// If `radius` is not finite and positive or a position is not finite (caller bugs; scenes
    /// are validated before).
    pub fn build(positions: &[Vec3], radius: f64, par: Par) -> Self {
        Self::build_impl(positions, radius, None, par)
    }

    /// The neighbours of the particles in `rows` only (the other rows are empty), found
    /// exactly as [`Neighbors::build`] finds them: what a load case needs for its loaded
    /// points and receivers, without the whole neighbour list.
    pub fn build_rows(positions: &[Vec3], radius: f64, rows: &[usize], par: Par) -> Self {
        let mut wanted = vec![false; positions.len()];
        for &a in rows {
            wanted[a] = true;
        }
        Self::build_impl(positions, radius, Some(&wanted), par)
    }

    fn build_impl(positions: &[Vec3], radius: f64, wanted: Option<&[bool]>, par: Par) -> Self {
        assert!(
            radius.is_finite() && radius > 0.0,
            "Neighbors::build: radius must be > 0"
        );
        let n = positions.len();
        if n == 0 {
            return Self {
                radius,
                offsets: vec![0],
                indices: vec![],
            };
        }
        let mut lo = positions[0];
        let mut hi = positions[0];
        for x in positions {
            assert!(
                x.iter().all(|c| c.is_finite()),
                "Neighbors::build: non-finite position"
            );
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        // A margin of 1e-9 relative makes the adjacency guarantee immune to rounding in the
        // cell coordinate (errors ~1e-16 relative).
        let mut cell = radius * (1.0 + 1e-9);
        // Cells wider than the radius keep the guarantee (a neighbour is in one of the 27
        // cells around); a radius far below the spacing would otherwise ask for more cells
        // than memory holds. At most 8 cells per particle.
        let cells_at = |c: f64| -> f64 {
            (0..3)
                .map(|i| ((hi[i] - lo[i]) / c).floor() + 1.0)
                .product()
        };
        while cells_at(cell) > 8.0 * n as f64 + 27.0 {
            cell *= 2.0;
        }
        let dims: [usize; 3] =
            std::array::from_fn(|i| ((hi[i] - lo[i]) / cell).floor() as usize + 1);
        let cell_of = |x: &Vec3| -> [usize; 3] {
            std::array::from_fn(|i| (((x[i] - lo[i]) / cell).floor() as usize).min(dims[i] - 1))
        };
        let flat = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
        let ncells = dims[0] * dims[1] * dims[2];
        // Counting sort of particles by cell; particles of a cell stay in increasing order.
        let mut start = vec![0usize; ncells + 1];
        let cells: Vec<usize> = positions.iter().map(|x| flat(cell_of(x))).collect();
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..ncells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut sorted = vec![0u32; n];
        for (a, &c) in cells.iter().enumerate() {
            sorted[fill[c]] = a as u32;
            fill[c] += 1;
        }
        let r2 = radius * radius;
        let row = |a: usize| -> Vec<u32> {
            if wanted.is_some_and(|w| !w[a]) {
                return Vec::new();
            }
            let xa = &positions[a];
            let c = cell_of(xa);
            let mut out = Vec::new();
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                        if (0..3).any(|i| q[i] < 0 || q[i] >= dims[i] as i64) {
                            continue;
                        }
                        let k = flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                        for &b in &sorted[start[k]..start[k + 1]] {
                            if within(xa, &positions[b as usize], r2) {
                                out.push(b);
                            }
                        }
                    }
                }
            }
            out.sort_unstable();
            out
        };
        let rows: Vec<Vec<u32>> = match par {
            Par::Seq => (0..n).map(row).collect(),
            Par::Rayon => (0..n).into_par_iter().map(row).collect(),
        };
        Self::from_rows(radius, rows)
    }

    /// The O(N²) oracle with the same predicate.
    pub fn brute_force(positions: &[Vec3], radius: f64) -> Self {
        let r2 = radius * radius;
        let rows = positions
            .iter()
            .map(|xa| {
                (0..positions.len() as u32)
                    .filter(|&b| within(xa, &positions[b as usize], r2))
                    .collect()
            })
            .collect();
        Self::from_rows(radius, rows)
    }

    fn from_rows(radius: f64, rows: Vec<Vec<u32>>) -> Self {
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        offsets.push(0);
        let mut indices = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        for r in rows {
            indices.extend_from_slice(&r);
            offsets.push(indices.len());
        }
        Self {
            radius,
            offsets,
            indices,
        }
    }

    /// The support radius the search used.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }
    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Total number of ordered pairs (self pairs included).
    pub fn pairs(&self) -> usize {
        self.indices.len()
    }
    /// The neighbours of `a`, increasing, `a` itself included.
    pub fn of(&self, a: usize) -> &[u32] {
        &self.indices[self.offsets[a]..self.offsets[a + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spm_core::SplitMix64;

    #[test]
    fn cell_list_equals_brute_force_on_random_points() {
        let mut rng = SplitMix64::new(3);
        let pts: Vec<Vec3> = (0..700)
            .map(|_| {
                Vec3::new(
                    rng.next_symmetric() * 3.0,
                    rng.next_symmetric(),
                    rng.next_symmetric() * 2.0,
                )
            })
            .collect();
        for r in [0.05, 0.37, 1.0, 10.0] {
            assert_eq!(
                Neighbors::build(&pts, r, Par::Rayon),
                Neighbors::brute_force(&pts, r)
            );
            assert_eq!(
                Neighbors::build(&pts, r, Par::Seq),
                Neighbors::brute_force(&pts, r)
            );
        }
    }

    #[test]
    fn pairs_at_the_support_radius() {
        // Pairs at (1 - 1e-9) R are neighbours, at (1 + 1e-9) R they are not, in every
        // direction and across cell boundaries.
        let r = 0.7;
        let mut pts = vec![Vec3::new(0.1, 0.2, 0.3)];
        let dirs = [
            Vec3::x(),
            Vec3::y(),
            Vec3::z(),
            Vec3::new(1.0, 1.0, 1.0).normalize(),
            Vec3::new(-1.0, 2.0, 0.5).normalize(),
        ];
        for d in dirs {
            pts.push(pts[0] + d * (r * (1.0 - 1e-9)));
            pts.push(pts[0] - d * (r * (1.0 + 1e-9)));
        }
        let nb = Neighbors::build(&pts, r, Par::Seq);
        assert_eq!(nb, Neighbors::brute_force(&pts, r));
        let expected: Vec<u32> = std::iter::once(0)
            .chain((0..dirs.len() as u32).map(|k| 1 + 2 * k))
            .collect();
        assert_eq!(nb.of(0), &expected[..]);
    }
}
