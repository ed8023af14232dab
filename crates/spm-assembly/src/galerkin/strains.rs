//! The stiffness of `galerkin`: strains smoothed over every sub-cell by the divergence
//! theorem (one point per sub-cell face), K = Σ_s V_s B_sᵀ C B_s, and L = −V⁻¹K.

use super::cells::Cells;
use super::mass::Reciprocal;
use super::shape::Rk;
use super::shape::{shape_error, MomentError, ShapeFunctions};
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use rayon::prelude::*;
use spm_core::{BlockCsr, Csr, Mat3, Material, Par, Vec3};
use spm_scene::spec::MaterialField;
use spm_scene::Particles;

/// The smoothed gradients (particle, g_sI) of one sub-cell and its volume.
type SubcellRow = (Vec<(u32, [f64; 3])>, f64);

/// The smoothed gradients g_sI of every sub-cell: row s of `grad` (sub-cells in lattice order
/// of the sub-cell grid, x fastest) holds g_sI for the particles I whose support reaches a
/// face point of s, with the sub-cell volumes.
struct SubcellGradients {
    grad: Csr<[f64; 3]>,
    volume: Vec<f64>,
}

fn subcell_gradients(
    cells: &Cells,
    sf: &ShapeFunctions,
    h_over_dx: f64,
    par: Par,
) -> Result<SubcellGradients, AssemblyError> {
    let [mx, my, mz] = cells.dims.map(|n| cells.split * n);
    let e = &cells.sub_edges;
    let one = |s: usize| -> Result<SubcellRow, MomentError> {
        let idx = [s % mx, (s / mx) % my, s / (mx * my)];
        let lo = Vec3::from_fn(|k, _| e[k][idx[k]]);
        let hi = Vec3::from_fn(|k, _| e[k][idx[k] + 1]);
        let size = hi - lo;
        let vol = size[0] * size[1] * size[2];
        let centre = (lo + hi) * 0.5;
        let mut acc: Vec<(u32, [f64; 3])> = Vec::new();
        let mut buf = Vec::new();
        for axis in 0..3 {
            let area = vol / size[axis];
            for (side, x_face) in [(-1.0, lo[axis]), (1.0, hi[axis])] {
                let mut x = centre;
                x[axis] = x_face;
                sf.eval(&x, &mut buf)?;
                for &(i, psi) in &buf {
                    let mut g = [0.0; 3];
                    g[axis] = side * area * psi;
                    acc.push((i, g));
                }
            }
        }
        // Stable sort keeps the face order within a particle: a fixed summation order.
        acc.sort_by_key(|e| e.0);
        let mut out: Vec<(u32, [f64; 3])> = Vec::with_capacity(acc.len() / 2);
        for (i, g) in acc {
            match out.last_mut() {
                Some(last) if last.0 == i => {
                    for k in 0..3 {
                        last.1[k] += g[k];
                    }
                }
                _ => out.push((i, g)),
            }
        }
        let inv = 1.0 / vol;
        for o in out.iter_mut() {
            for k in 0..3 {
                o.1[k] *= inv;
            }
        }
        Ok((out, vol))
    };
    let n = mx * my * mz;
    let rows: Vec<_> = match par {
        Par::Seq => (0..n).map(one).collect(),
        Par::Rayon => (0..n).into_par_iter().map(one).collect(),
    };
    let mut lists = Vec::with_capacity(n);
    let mut volume = Vec::with_capacity(n);
    for r in rows {
        let (list, vol) = r.map_err(|e| shape_error(h_over_dx, e))?;
        lists.push(list);
        volume.push(vol);
    }
    let particles = cells.dims.iter().product();
    Ok(SubcellGradients {
        grad: Csr::from_rows(particles, lists),
        volume,
    })
}

/// The widest lattice offset, per axis, between two particles of one sub-cell.
fn subcell_reach(p: &Particles, g: &Csr<[f64; 3]>) -> [usize; 3] {
    let mut reach = [0usize; 3];
    for s in 0..g.nrows() {
        let list = &g.cols()[g.row_ptr()[s]..g.row_ptr()[s + 1]];
        let mut lo = [usize::MAX; 3];
        let mut hi = [0usize; 3];
        for &i in list {
            let idx = p.lattice_index(i as usize);
            for k in 0..3 {
                lo[k] = lo[k].min(idx[k]);
                hi[k] = hi[k].max(idx[k]);
            }
        }
        if !list.is_empty() {
            for k in 0..3 {
                reach[k] = reach[k].max(hi[k] - lo[k]);
            }
        }
    }
    reach
}

/// The block V_s [λ a bᵀ + μ b aᵀ + μ (a·b) I] of test gradient `a`, trial gradient `b`,
/// written so that the block of (b, a) is its transpose bit for bit.
#[inline]
fn stiffness_block(a: &[f64; 3], b: &[f64; 3], lambda: f64, mu: f64, v: f64) -> Mat3 {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    Mat3::from_fn(|c, d| {
        let diag = if c == d { mu * dot } else { 0.0 };
        v * (lambda * (a[c] * b[d]) + mu * (a[d] * b[c]) + diag)
    })
}

/// What [`assemble`] returns.
pub struct Assembled {
    /// K (symmetric positive semi-definite, 3N × 3N).
    pub stiffness: BlockCsr,
    /// L = −V⁻¹ K, times the reciprocal-mass factor when γ > 0.
    pub system: BlockCsr,
    /// The cell volumes V_I.
    pub volume: Vec<f64>,
}

/// Assembles K and L = −V⁻¹K of a lattice of one material, row by row (one writer per row,
/// bit-identical for any thread count; K bit-symmetric).
pub fn assemble(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    material: &Material,
    rk: Rk,
    fixed_mass: &[bool],
    par: Par,
) -> Result<Assembled, AssemblyError> {
    assemble_in(
        p,
        kernel,
        h,
        &MaterialField::uniform(*material),
        rk,
        fixed_mass,
        par,
    )
}

/// Assembles K and L of a lattice in a material field: λ and μ per sub-cell
/// ([`MaterialField::cell_average`] of the sub-cell), and, in a heterogeneous field,
/// L = −ρ^{-1/2} R ρ^{-1/2} V⁻¹ K with ρ_I its cell's mean density ([`cell_densities`]) and
/// R the reciprocal-mass factor (the identity at γ = 0: then L = −(ρV)⁻¹K); in a homogeneous
/// one L = −R V⁻¹K as [`assemble`] (ρ applied when stepping), the same bits.
pub fn assemble_in(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    field: &MaterialField,
    rk: Rk,
    fixed_mass: &[bool],
    par: Par,
) -> Result<Assembled, AssemblyError> {
    let cells = Cells::of(p, rk.split);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk.degree);
    let g = subcell_gradients(&cells, &sf, h / p.dx(), par)?;
    let n = p.len();
    let lame = subcell_lame(&cells, field, par);
    let rows = stiffness_rows(p, &g, &lame, par);
    let density = cell_densities(p, field);
    // A varying density enters symmetrically, L = −ρ^{-1/2} R ρ^{-1/2} V⁻¹ K (the mass
    // ρ^{1/2} V P⁻¹ V ρ^{1/2}), so that L stays similar to a symmetric matrix.
    let sqrt_rho: Option<Vec<f64>> = density.map(|r| r.iter().map(|x| x.sqrt()).collect());
    let system_rows: Vec<Vec<(u32, Mat3)>> = rows
        .iter()
        .enumerate()
        .map(|(a, r)| {
            let s = match &sqrt_rho {
                None => -1.0 / volume[a],
                Some(q) => -1.0 / (q[a] * volume[a]),
            };
            r.iter().map(|(j, m)| (*j, m * s)).collect()
        })
        .collect();
    let system_rows = if rk.gamma > 0.0 {
        let r = Reciprocal::new(p, rk.gamma, fixed_mass);
        r.rows(&system_rows, par)
    } else {
        system_rows
    };
    let system_rows = match &sqrt_rho {
        None => system_rows,
        Some(q) => system_rows
            .into_iter()
            .enumerate()
            .map(|(a, r)| r.into_iter().map(|(j, m)| (j, m / q[a])).collect())
            .collect(),
    };
    Ok(Assembled {
        stiffness: BlockCsr::from_rows(n, rows),
        system: BlockCsr::from_rows(n, system_rows),
        volume,
    })
}

/// λ and μ of every sub-cell: one pair for a homogeneous field, else each sub-cell's
/// [`MaterialField::cell_average`].
enum SubcellLame {
    Uniform(f64, f64),
    PerSubcell(Vec<(f64, f64)>),
}

impl SubcellLame {
    fn of(&self, s: usize) -> (f64, f64) {
        match self {
            SubcellLame::Uniform(l, m) => (*l, *m),
            SubcellLame::PerSubcell(v) => v[s],
        }
    }
}

fn subcell_lame(cells: &Cells, field: &MaterialField, par: Par) -> SubcellLame {
    if field.is_homogeneous() {
        return SubcellLame::Uniform(field.background.lambda, field.background.mu);
    }
    let count: usize = cells.dims.iter().map(|n| cells.split * n).product();
    let one = |s: usize| {
        let (lo, hi) = cells.subcell_box(s);
        let m = field.cell_average(lo, hi);
        (m.lambda, m.mu)
    };
    // Each sub-cell's average on its own: the same values for any thread count.
    SubcellLame::PerSubcell(match par {
        Par::Seq => (0..count).map(one).collect(),
        Par::Rayon => (0..count).into_par_iter().map(one).collect(),
    })
}

/// Each particle's density ρ_I, its cell's mean ([`MaterialField::cell_average`]), in a
/// heterogeneous field (the mass ρ_I V_I); `None` in a homogeneous one (ρ is one number).
pub fn cell_densities(p: &Particles, field: &MaterialField) -> Option<Vec<f64>> {
    if field.is_homogeneous() {
        return None;
    }
    let cells = Cells::of(p, 1);
    Some(
        (0..p.len())
            .map(|a| {
                let (lo, hi) = cells.cell_box(p.lattice_index(a));
                field.cell_average(lo, hi).rho
            })
            .collect(),
    )
}

/// The rows of K = Σ_s V_s B_sᵀ C B_s: row a sums, over the sub-cells s that hold particle a
/// (increasing s) and the particles j of each, the block of (g_sa, g_sj), into a dense
/// scratch cube of the lattice offsets a row can reach; columns increasing.
fn stiffness_rows(
    p: &Particles,
    g: &SubcellGradients,
    lame: &SubcellLame,
    par: Par,
) -> Vec<Vec<(u32, Mat3)>> {
    let n = p.len();
    // For each particle, the (sub-cell, entry) pairs that hold it, sub-cells increasing.
    let holders = g.grad.transpose_positions();
    let (ptr, particle, grad) = (g.grad.row_ptr(), g.grad.cols(), g.grad.values());
    let reach = subcell_reach(p, &g.grad);
    let side = reach.map(|r| 2 * r + 1);
    let cube = side[0] * side[1] * side[2];
    let row = |scratch: &mut (Vec<Mat3>, Vec<u32>, Vec<bool>), a: usize| -> Vec<(u32, Mat3)> {
        let (acc, touched, mark) = scratch;
        let ia = p.lattice_index(a);
        let slot = |j: usize| {
            let ij = p.lattice_index(j);
            let o = [0, 1, 2].map(|k| ij[k] + reach[k] - ia[k]);
            o[0] + side[0] * (o[1] + side[1] * o[2])
        };
        for (s, e) in holders.row(a) {
            let ga = &grad[e as usize];
            let v = g.volume[s];
            let (lambda, mu) = lame.of(s);
            for f in ptr[s]..ptr[s + 1] {
                let j = particle[f] as usize;
                let k = slot(j);
                if !mark[k] {
                    mark[k] = true;
                    touched.push(j as u32);
                    acc[k] = Mat3::zeros();
                }
                acc[k] += stiffness_block(ga, &grad[f], lambda, mu, v);
            }
        }
        touched.sort_unstable();
        let out = touched
            .iter()
            .map(|&j| {
                let k = slot(j as usize);
                mark[k] = false;
                (j, acc[k])
            })
            .collect();
        touched.clear();
        out
    };
    let init = || (vec![Mat3::zeros(); cube], Vec::new(), vec![false; cube]);
    match par {
        Par::Seq => {
            let mut s = init();
            (0..n).map(|a| row(&mut s, a)).collect()
        }
        Par::Rayon => (0..n).into_par_iter().map_init(init, row).collect(),
    }
}
