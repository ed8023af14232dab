//! The paper's stiffness term K·V (eq. 21), boundary term Γ·A (eq. 22), system operator
//! L = α(K·V + Γ·A) (eqs. 23, 28–29) and traction trace B (eq. 19).
//!
//! Unknown `3a + i` is component i of particle a (lattice order, x fastest). Block (a, b)
//! is evaluated at x_ab = x_a − x_b; n is the outward unit normal of a facet of the
//! boundary point b.

use crate::discretization::Discretization;
use crate::rows::{block_rows, scalar_rows};
use crate::weights::Weights;
use spm_core::{CsrValue, Mat3, Par, Vec3};
use spm_scene::spec::Traction;

/// K_ik(x) = μ δ_ik W_,jj(x) + (λ + μ) W_,ik(x), eq. (15) ("W_,ji" there is a typo for the
/// Laplacian W_,jj; FORMULATION.md).
#[allow(non_snake_case)]
pub fn stiffness_block(d: &Discretization, x_ab: &Vec3) -> Mat3 {
    let m = &d.material;
    let H = d.kernel.hessian(x_ab, d.h);
    Mat3::identity() * (m.mu * H.trace()) + H * (m.lambda + m.mu)
}

/// Γ_ik(x) = μ δ_ik n_j W_,j(x) + μ n_i W_,k(x) + λ n_k W_,i(x), eq. (15), for one facet
/// normal n.
pub fn boundary_block(d: &Discretization, x_ab: &Vec3, n: &Vec3) -> Mat3 {
    let m = &d.material;
    let g = d.kernel.gradient(x_ab, d.h);
    Mat3::identity() * (m.mu * n.dot(&g)) + n * g.transpose() * m.mu + g * n.transpose() * m.lambda
}

/// Σ over the facets f of b of share_f Γ(x_ab; n_f) A_b: the Γ·A block (a, b).
fn boundary_term(d: &Discretization, w: &Weights, a: usize, b: usize) -> Mat3 {
    let p = d.particles;
    let x_ab = p.positions[a] - p.positions[b];
    let mut m = Mat3::zeros();
    for f in p.facets_of(b) {
        m += boundary_block(d, &x_ab, &f.normal) * f.share;
    }
    m * w.area[b]
}

/// K(x_ab) V_b: the K·V block (a, b).
fn stiffness_term(d: &Discretization, w: &Weights, a: usize, b: usize) -> Mat3 {
    let p = d.particles;
    stiffness_block(d, &(p.positions[a] - p.positions[b])) * w.volume[b]
}

/// K·V, eq. (21): block (a, b) = K(x_ab) V_b over the neighbours b of a, self included.
pub fn stiffness(d: &Discretization, w: &Weights, par: Par) -> spm_core::BlockCsr {
    let p = d.particles;
    block_rows(p.len(), p.len(), par, |a| {
        d.neighbors
            .of(a)
            .iter()
            .map(|&b| (b, stiffness_term(d, w, a, b as usize)))
            .collect()
    })
}

/// Γ·A, eq. (22): block (a, b) = Σ_f share_f Γ(x_ab; n_f) A_b over the boundary neighbours b.
pub fn boundary(d: &Discretization, w: &Weights, par: Par) -> spm_core::BlockCsr {
    let p = d.particles;
    block_rows(p.len(), p.len(), par, |a| {
        d.neighbors
            .of(a)
            .iter()
            .filter(|&&b| p.boundary_index[b as usize].is_some())
            .map(|&b| (b, boundary_term(d, w, a, b as usize)))
            .collect()
    })
}

/// How the diagonal block of each row of L is formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Diagonal {
    /// As assembled (`variant = "paper"`).
    Assembled,
    /// Minus the sum of the row's other blocks, summed in column order
    /// (`variant = "difference"`): Σ_b L_ab = 0, so rigid translations are in the kernel of L.
    RowSumZero,
}

/// L = α (K·V + Γ·A): row a of both terms, scaled by α_a (eqs. 23, 28–29), the diagonal
/// block as `diagonal` says. Row a has the neighbours of a as its columns, so the rows are
/// written in place into the final arrays (no per-row lists, no second copy of L).
pub fn system(d: &Discretization, w: &Weights, diagonal: Diagonal, par: Par) -> spm_core::BlockCsr {
    let p = d.particles;
    let difference = diagonal == Diagonal::RowSumZero;
    let write = |row: &mut Vec<Mat3>, a: usize, cols: &mut [u32], values: &mut [[f64; 9]]| {
        let neighbors = d.neighbors.of(a);
        row.clear();
        row.extend(neighbors.iter().map(|&b| {
            let bu = b as usize;
            let mut m = stiffness_term(d, w, a, bu);
            if p.boundary_index[bu].is_some() {
                m += boundary_term(d, w, a, bu);
            }
            m * w.alpha[a]
        }));
        if difference {
            let others: Mat3 = neighbors
                .iter()
                .zip(row.iter())
                .filter(|(b, _)| **b as usize != a)
                .map(|(_, m)| *m)
                .sum();
            for (b, m) in neighbors.iter().zip(row.iter_mut()) {
                if *b as usize == a {
                    *m = -others;
                }
            }
        }
        cols.copy_from_slice(neighbors);
        for (v, m) in values.iter_mut().zip(row.iter()) {
            *v = <[f64; 9] as CsrValue>::from_entry(*m);
        }
    };
    spm_core::BlockCsr::from_sized_rows(
        p.len(),
        p.len(),
        par,
        [0.0; 9],
        |a| d.neighbors.of(a).len(),
        Vec::new,
        write,
    )
}

/// The traction trace B (eq. 19), N × N_boundary, acting on each traction component alike;
/// column j is the j-th boundary point (`Particles::boundary`).
///
/// - `consistent`: B_{a, j(b)} = α_a W_ab A_b for every row a and boundary neighbour b;
/// - `lumped` (the paper): B_{a, j(a)} = α_a Σ_{b∈∂Ω} W_ab A_b on boundary rows only.
pub fn traction(d: &Discretization, w: &Weights, par: Par) -> spm_core::ScalarCsr {
    let p = d.particles;
    let nb = p.boundary.len();
    let weight =
        |a: usize, b: usize| d.kernel.value(&(p.positions[a] - p.positions[b]), d.h) * w.area[b];
    match d.formulation.traction {
        Traction::Consistent => scalar_rows(p.len(), nb, par, |a| {
            d.neighbors
                .of(a)
                .iter()
                .filter_map(|&b| {
                    p.boundary_index[b as usize].map(|j| (j, w.alpha[a] * weight(a, b as usize)))
                })
                .collect()
        }),
        Traction::Lumped => scalar_rows(p.len(), nb, par, |a| match p.boundary_index[a] {
            None => vec![],
            Some(j) => {
                let s: f64 = d
                    .neighbors
                    .of(a)
                    .iter()
                    .filter(|&&b| p.boundary_index[b as usize].is_some())
                    .map(|&b| weight(a, b as usize))
                    .sum();
                vec![(j, w.alpha[a] * s)]
            }
        }),
    }
}

/// (B ⊗ I₃) T for the tractions of a uniform stress σ, T_j = Σ_f s_f σ n_f over the facets
/// of boundary point j (3N values): the traction forcing of the constant-strain patch test.
pub fn stress_forcing(
    p: &spm_scene::Particles,
    traction: &spm_core::ComponentOperator,
    sigma: &Mat3,
) -> Vec<f64> {
    let t: Vec<f64> = p
        .facets
        .iter()
        .flat_map(|fs| {
            let t: Vec3 = fs.iter().map(|f| sigma * f.normal * f.share).sum();
            [t.x, t.y, t.z]
        })
        .collect();
    let mut bt = vec![0.0; 3 * p.len()];
    traction.mul_vec3(&t, &mut bt, Par::Seq);
    bt
}
