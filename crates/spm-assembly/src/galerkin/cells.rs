//! The cells and sub-cells of a box lattice: the lumped mass of a particle is its cell's
//! volume, the strains are smoothed over the sub-cells.

use super::mirror::Mirrors;
use spm_scene::{Face, Particles};

/// The cells and sub-cells of a box lattice: per axis, the cell edges (n + 1; the midpoints
/// between the unperturbed lattice planes, the box faces at the ends) and the sub-cell edges
/// (`split` sub-cells per cell; the half cell on a mirror face has `split`/2, the real half
/// of its unfolded cell's sub-cells).
#[derive(Clone, Debug)]
pub struct Cells {
    pub dims: [usize; 3],
    /// Sub-cells per cell and axis.
    pub split: usize,
    pub cell_edges: [Vec<f64>; 3],
    pub sub_edges: [Vec<f64>; 3],
    /// Per axis, the first sub-cell of each cell (n + 1 offsets).
    first_sub: [Vec<usize>; 3],
}

impl Cells {
    /// The cells of a lattice (independent of jitter: the cells of the unperturbed lattice
    /// partition the box whatever the particles' offsets).
    pub fn of(p: &Particles, split: usize) -> Self {
        Self::mirrored(p, split, &Mirrors::default())
    }

    /// The cells of a lattice with mirror faces: the half cell on a mirror face holds the
    /// real half of its unfolded cell's sub-cells (`split` must be even there).
    pub fn mirrored(p: &Particles, split: usize, mirrors: &Mirrors) -> Self {
        let mk = |axis: usize| {
            let n = p.dims[axis];
            let (lo, hi) = (p.domain.min[axis], p.domain.max[axis]);
            let node = |i: usize| {
                if i == n - 1 {
                    hi
                } else {
                    lo + i as f64 * p.spacing[axis]
                }
            };
            let mut cells = Vec::with_capacity(n + 1);
            cells.push(lo);
            for i in 1..n {
                cells.push(0.5 * (node(i - 1) + node(i)));
            }
            cells.push(hi);
            let mut sub = Vec::with_capacity(split * n + 1);
            let mut first = Vec::with_capacity(n + 1);
            for i in 0..n {
                first.push(sub.len());
                let half = (i == 0 && mirrors.sign(axis, false).is_some())
                    || (i == n - 1 && mirrors.sign(axis, true).is_some());
                let k = if half { (split / 2).max(1) } else { split };
                for t in 0..k {
                    sub.push(cells[i] + (cells[i + 1] - cells[i]) * (t as f64 / k as f64));
                }
            }
            first.push(sub.len());
            sub.push(hi);
            (cells, sub, first)
        };
        let (c0, s0, f0) = mk(0);
        let (c1, s1, f1) = mk(1);
        let (c2, s2, f2) = mk(2);
        Self {
            dims: p.dims,
            split,
            cell_edges: [c0, c1, c2],
            sub_edges: [s0, s1, s2],
            first_sub: [f0, f1, f2],
        }
    }

    /// Sub-cells per axis.
    pub fn subcell_dims(&self) -> [usize; 3] {
        [0, 1, 2].map(|k| self.sub_edges[k].len() - 1)
    }

    /// The sub-cells along `axis` of the cell of lattice index `i` on that axis.
    pub fn subcells_of(&self, axis: usize, i: usize) -> std::ops::Range<usize> {
        self.first_sub[axis][i]..self.first_sub[axis][i + 1]
    }

    /// The corners (min, max) of the cell of lattice index `idx`.
    pub fn cell_box(&self, idx: [usize; 3]) -> ([f64; 3], [f64; 3]) {
        let e = &self.cell_edges;
        (
            [0, 1, 2].map(|k| e[k][idx[k]]),
            [0, 1, 2].map(|k| e[k][idx[k] + 1]),
        )
    }

    /// The corners (min, max) of sub-cell `s` (x fastest, as the strains number them).
    pub fn subcell_box(&self, s: usize) -> ([f64; 3], [f64; 3]) {
        let [mx, my, _] = self.subcell_dims();
        let idx = [s % mx, (s / mx) % my, s / (mx * my)];
        let e = &self.sub_edges;
        (
            [0, 1, 2].map(|k| e[k][idx[k]]),
            [0, 1, 2].map(|k| e[k][idx[k] + 1]),
        )
    }

    /// Volume of particle `a`'s cell (the lumped mass over ρ).
    pub fn volume(&self, idx: [usize; 3]) -> f64 {
        (0..3)
            .map(|k| self.cell_edges[k][idx[k] + 1] - self.cell_edges[k][idx[k]])
            .product()
    }

    /// The cell volumes of every particle, lattice order; Σ = the box's volume.
    pub fn volumes(&self) -> Vec<f64> {
        let [nx, ny, nz] = self.dims;
        let mut v = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    v.push(self.volume([i, j, k]));
                }
            }
        }
        v
    }

    /// Area of the face of particle `idx`'s cell that lies on `face` (the particle must be
    /// on that face).
    pub fn face_area(&self, idx: [usize; 3], face: Face) -> f64 {
        let a = face.axis();
        (0..3)
            .filter(|&k| k != a)
            .map(|k| self.cell_edges[k][idx[k] + 1] - self.cell_edges[k][idx[k]])
            .product()
    }
}
