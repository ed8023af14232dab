//! The cells and sub-cells of a box lattice: the lumped mass of a particle is its cell's
//! volume, the strains are smoothed over the sub-cells.

use spm_scene::{Face, Particles};

/// The cells and sub-cells of a box lattice: per axis, the cell edges (n + 1; the midpoints
/// between the unperturbed lattice planes, the box faces at the ends) and the sub-cell edges
/// (2n + 1; each cell split at its midpoint).
#[derive(Clone, Debug)]
pub struct Cells {
    pub dims: [usize; 3],
    /// Sub-cells per cell and axis.
    pub split: usize,
    pub cell_edges: [Vec<f64>; 3],
    pub sub_edges: [Vec<f64>; 3],
}

impl Cells {
    /// The cells of a lattice (independent of jitter: the cells of the unperturbed lattice
    /// partition the box whatever the particles' offsets).
    pub fn of(p: &Particles, split: usize) -> Self {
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
            for i in 0..n {
                for t in 0..split {
                    sub.push(cells[i] + (cells[i + 1] - cells[i]) * (t as f64 / split as f64));
                }
            }
            sub.push(hi);
            (cells, sub)
        };
        let (c0, s0) = mk(0);
        let (c1, s1) = mk(1);
        let (c2, s2) = mk(2);
        Self {
            dims: p.dims,
            split,
            cell_edges: [c0, c1, c2],
            sub_edges: [s0, s1, s2],
        }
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
        let [mx, my, _] = self.dims.map(|n| self.split * n);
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
