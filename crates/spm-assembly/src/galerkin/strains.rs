//! The stiffness of `galerkin`: strains smoothed over every sub-cell by the divergence
//! theorem (one point per sub-cell face), K = Σ_s V_s B_sᵀ C B_s, and L = −V⁻¹K.

use super::cells::Cells;
use super::mass::Reciprocal;
use super::shape::Rk;
use super::shape::{shape_error, MomentError, ShapeFunctions};
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use rayon::prelude::*;
use spm_core::{BlockCsr, Csr, CsrValue, Mat3, Material, Par, Vec3};
use spm_scene::spec::MaterialField;
use spm_scene::Particles;

/// A shape-function value as the strains use it: one for the three displacement components
/// (`f64`, no mirror face), or one per component (`[f64; 3]`, folded across mirror faces,
/// crate::galerkin::mirror); and its smoothed gradient: g (`[f64; 3]`), or one g^c per
/// component (`[f64; 9]`, row c the gradient of component c's function).
trait Value: Copy + Send + Sync {
    type Grad: CsrValue;
    fn eval(sf: &ShapeFunctions, x: &Vec3, out: &mut Vec<(u32, Self)>) -> Result<(), MomentError>;
    /// The gradient of a face term: w ψ along `axis`.
    fn face(self, axis: usize, w: f64) -> Self::Grad;
    fn add(g: &mut Self::Grad, o: &Self::Grad);
    fn scale(g: &mut Self::Grad, s: f64);
    /// The block V_s [λ tr ε(test) tr ε(trial) + 2μ ε(test):ε(trial)] of test gradient `a`
    /// and trial gradient `b`, the block of (b, a) its transpose bit for bit.
    fn block(a: &Self::Grad, b: &Self::Grad, lambda: f64, mu: f64, v: f64) -> Mat3;
    fn csr(ncols: usize, rows: Vec<Vec<(u32, Self::Grad)>>) -> Csr<Self::Grad>;
}

impl Value for f64 {
    type Grad = [f64; 3];
    fn eval(sf: &ShapeFunctions, x: &Vec3, out: &mut Vec<(u32, f64)>) -> Result<(), MomentError> {
        sf.eval(x, out)
    }
    #[inline]
    fn face(self, axis: usize, w: f64) -> [f64; 3] {
        let mut g = [0.0; 3];
        g[axis] = w * self;
        g
    }
    #[inline]
    fn add(g: &mut [f64; 3], o: &[f64; 3]) {
        for k in 0..3 {
            g[k] += o[k];
        }
    }
    #[inline]
    fn scale(g: &mut [f64; 3], s: f64) {
        for x in g.iter_mut() {
            *x *= s;
        }
    }
    #[inline]
    fn block(a: &[f64; 3], b: &[f64; 3], lambda: f64, mu: f64, v: f64) -> Mat3 {
        stiffness_block(a, b, lambda, mu, v)
    }
    fn csr(ncols: usize, rows: Vec<Vec<(u32, [f64; 3])>>) -> Csr<[f64; 3]> {
        Csr::from_rows(ncols, rows)
    }
}

impl Value for [f64; 3] {
    type Grad = [f64; 9];
    fn eval(
        sf: &ShapeFunctions,
        x: &Vec3,
        out: &mut Vec<(u32, [f64; 3])>,
    ) -> Result<(), MomentError> {
        sf.eval3(x, out)
    }
    #[inline]
    fn face(self, axis: usize, w: f64) -> [f64; 9] {
        let mut g = [0.0; 9];
        for c in 0..3 {
            g[3 * c + axis] = w * self[c];
        }
        g
    }
    #[inline]
    fn add(g: &mut [f64; 9], o: &[f64; 9]) {
        for k in 0..9 {
            g[k] += o[k];
        }
    }
    #[inline]
    fn scale(g: &mut [f64; 9], s: f64) {
        for x in g.iter_mut() {
            *x *= s;
        }
    }
    /// With a^c the gradient of the test function's component c and b^d the trial's of d:
    /// V [λ a^c_c b^d_d + μ a^c_d b^d_c + δ_cd μ a^c·b^d] (the plain block when every a^c = a).
    #[inline]
    fn block(a: &[f64; 9], b: &[f64; 9], lambda: f64, mu: f64, v: f64) -> Mat3 {
        Mat3::from_fn(|c, d| {
            let (ac, bd) = (&a[3 * c..3 * c + 3], &b[3 * d..3 * d + 3]);
            let diag = if c == d {
                mu * (ac[0] * bd[0] + ac[1] * bd[1] + ac[2] * bd[2])
            } else {
                0.0
            };
            v * (lambda * (ac[c] * bd[d]) + mu * (ac[d] * bd[c]) + diag)
        })
    }
    fn csr(ncols: usize, rows: Vec<Vec<(u32, [f64; 9])>>) -> Csr<[f64; 9]> {
        Csr::from_rows(
            ncols,
            rows.into_iter()
                .map(|r| r.into_iter().map(|(i, g)| (i, g.to_entry())).collect())
                .collect(),
        )
    }
}

/// The smoothed gradients (particle, g_sI) of one sub-cell and its volume.
type SubcellRow<G> = (Vec<(u32, G)>, f64);

/// The smoothed gradients g_sI of every sub-cell: row s of `grad` (sub-cells in lattice order
/// of the sub-cell grid, x fastest) holds g_sI for the particles I whose support reaches a
/// face point of s, with the sub-cell volumes.
struct SubcellGradients<G: CsrValue> {
    grad: Csr<G>,
    volume: Vec<f64>,
}

fn subcell_gradients<V: Value>(
    cells: &Cells,
    sf: &ShapeFunctions,
    h_over_dx: f64,
    par: Par,
) -> Result<SubcellGradients<V::Grad>, AssemblyError> {
    let [mx, my, mz] = cells.subcell_dims();
    let e = &cells.sub_edges;
    let one = |s: usize| -> Result<SubcellRow<V::Grad>, MomentError> {
        let idx = [s % mx, (s / mx) % my, s / (mx * my)];
        let lo = Vec3::from_fn(|k, _| e[k][idx[k]]);
        let hi = Vec3::from_fn(|k, _| e[k][idx[k] + 1]);
        let size = hi - lo;
        let vol = size[0] * size[1] * size[2];
        let centre = (lo + hi) * 0.5;
        let mut acc: Vec<(u32, V::Grad)> = Vec::new();
        let mut buf = Vec::new();
        for axis in 0..3 {
            let area = vol / size[axis];
            for (side, x_face) in [(-1.0, lo[axis]), (1.0, hi[axis])] {
                let mut x = centre;
                x[axis] = x_face;
                V::eval(sf, &x, &mut buf)?;
                for &(i, psi) in &buf {
                    acc.push((i, psi.face(axis, side * area)));
                }
            }
        }
        // Stable sort keeps the face order within a particle: a fixed summation order.
        acc.sort_by_key(|e| e.0);
        let mut out: Vec<(u32, V::Grad)> = Vec::with_capacity(acc.len() / 2);
        for (i, g) in acc {
            match out.last_mut() {
                Some(last) if last.0 == i => V::add(&mut last.1, &g),
                _ => out.push((i, g)),
            }
        }
        let inv = 1.0 / vol;
        for o in out.iter_mut() {
            V::scale(&mut o.1, inv);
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
        grad: V::csr(particles, lists),
        volume,
    })
}

/// The widest lattice offset, per axis, between two particles of one sub-cell.
fn subcell_reach<G: CsrValue>(p: &Particles, g: &Csr<G>) -> [usize; 3] {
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
    let cells = Cells::mirrored(p, rk.split, &rk.mirrors);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk)?;
    let n = p.len();
    let lame = subcell_lame(&cells, field, par);
    let rows = if sf.folds() {
        let g = subcell_gradients::<[f64; 3]>(&cells, &sf, h / p.dx(), par)?;
        stiffness_rows::<[f64; 3]>(p, &g, &lame, par)
    } else {
        let g = subcell_gradients::<f64>(&cells, &sf, h / p.dx(), par)?;
        stiffness_rows::<f64>(p, &g, &lame, par)
    };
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
    let mut system_rows = match &sqrt_rho {
        None => system_rows,
        Some(q) => system_rows
            .into_iter()
            .enumerate()
            .map(|(a, r)| r.into_iter().map(|(j, m)| (j, m / q[a])).collect())
            .collect(),
    };
    if sf.folds() {
        // The components a particle on a mirror plane does not have: K's rows and columns
        // vanish there, and R must not fill the rows back in.
        for (a, row) in system_rows.iter_mut().enumerate() {
            let keep = rk.mirrors.mask(p, p.lattice_index(a));
            for (_, m) in row.iter_mut() {
                for c in 0..3 {
                    for d in 0..3 {
                        m[(c, d)] *= keep[c];
                    }
                }
            }
        }
    }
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
    let count: usize = cells.subcell_dims().iter().product();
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
fn stiffness_rows<V: Value>(
    p: &Particles,
    g: &SubcellGradients<V::Grad>,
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
                acc[k] += V::block(ga, &grad[f], lambda, mu, v);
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
