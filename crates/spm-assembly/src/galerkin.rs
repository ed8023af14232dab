//! `formulation.variant = "galerkin"`: reproducing-kernel Galerkin with conforming strain
//! smoothing over sub-cells (docs/galerkin.md).
//!
//! The paper's kernel W (eq. 39) is corrected to reproduce linear fields (the reproducing
//! kernel of Liu, Jun & Zhang 1995; the corrective kernel of Chen et al. 1999):
//!
//! ψ_I(x) = V_I W(x − x_I, h) pᵀ(0) M(x)⁻¹ p(x_I − x),  M(x) = Σ_J V_J W(x − x_J, h) p(x_J − x) pᵀ(x_J − x),
//!
//! with p(y) = (1, y/h). The weak form's stiffness is integrated with strains smoothed over
//! cells, as in the stabilised conforming nodal integration of Chen, Wu, Yoon & You (2001),
//! here over every sub-cell of the particles' lattice cells (`subcells`³ per cell, default
//! 2³): on sub-cell s of volume V_s, by the divergence theorem with one point per face,
//!
//! g_sI = (1/V_s) Σ_{faces f of s} A_f n_f ψ_I(x_f),   K_IJ = Σ_s V_s [λ g_sI g_sJᵀ + μ g_sJ g_sIᵀ + μ (g_sI·g_sJ) I],
//!
//! i.e. K = Σ_s V_s B_sᵀ C B_s, plain sub-cell strain smoothing (Puso, Chen, Zywicz & Elmer's
//! 2008 stabilised form V_c B_cᵀCB_c + β Σ_s V_s (B_s − B_c)ᵀC(B_s − B_c) equals it at β = 1;
//! there is no β here).
//!
//! A linear field has the exact smoothed strain (ψ reproduces it, the face rule integrates it),
//! and Σ_s V_s g_sI = Σ_{boundary faces} A_f n_f ψ_I(x_f) (interior faces cancel) is exactly
//! what the traction term integrates with the same points, so the patch tests pass in every
//! row. K is symmetric positive semi-definite (a sum of V_s Bᵀ C B), with the rigid motions as
//! its null space on a free body. The mass is lumped to the cell volumes V_I, so the system
//! operator of a run is L = −V⁻¹ K (ρ ü = L u + f), similar to a symmetric matrix: real,
//! non-positive eigenvalues; with `reciprocal_mass = γ > 0` it is R L, R = I − γ dx² V⁻¹ D
//! ([`Reciprocal`]), still real and non-positive.

use crate::kernel::Kernel;
use crate::{AssemblyError, Weights};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;
use spm_core::{BlockCsr, Mat3, Material, Par, ScalarCsr, Vec3};
use spm_scene::surface::FaceRect;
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

/// The discretisation choices of `galerkin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk {
    /// Degree of the polynomials the shape functions reproduce (1 or 2).
    pub degree: usize,
    /// Sub-cells per cell and axis of the strain smoothing.
    pub split: usize,
    /// γ of the reciprocal mass (0: lumped).
    pub gamma: f64,
}

impl Rk {
    /// The choices of a scene's `[formulation]`.
    pub fn of(f: &spm_scene::spec::Formulation) -> Self {
        Self {
            degree: f.basis.degree(),
            split: f.subcells as usize,
            gamma: f.reciprocal_mass,
        }
    }
}

/// Evaluates the reproducing-kernel shape functions ψ_I(x) of a lattice.
pub struct ShapeFunctions<'a> {
    p: &'a Particles,
    kernel: &'a dyn Kernel,
    h: f64,
    /// V_I: the cell volumes (the RK weights).
    weight: &'a [f64],
    /// How many lattice steps a support radius (plus the largest jitter) spans, per axis.
    reach: [usize; 3],
    /// Degree of the reproduced polynomials (1 or 2).
    degree: usize,
}

/// Why the shape functions cannot be evaluated at a point: its moment matrix M(x) cannot be
/// inverted safely (too few particles, or too flat a set, in the support for the basis).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "the moment matrix at ({:.6}, {:.6}, {:.6}) {trouble} ({particles} particles in the \
     support, basis of degree {degree})",
    .point[0], .point[1], .point[2]
)]
pub struct MomentError {
    /// The point x.
    pub point: [f64; 3],
    pub trouble: MomentTrouble,
    /// Particles whose support holds x.
    pub particles: usize,
    /// Degree of the reproduced polynomials.
    pub degree: usize,
}

/// What is wrong with a moment matrix.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum MomentTrouble {
    /// No Cholesky factor.
    #[error("is singular")]
    Singular,
    /// The squared ratio of the factor's extreme pivots is 1e10 or more (or not finite).
    #[error("is nearly singular (pivot ratio² {cond:.3e})")]
    NearlySingular { cond: f64 },
}

/// Lattice coordinate bound of the particles' offsets from their lattice planes.
const JITTER_BOUND: f64 = spm_scene::MAX_JITTER;

impl<'a> ShapeFunctions<'a> {
    pub fn new(
        p: &'a Particles,
        kernel: &'a dyn Kernel,
        h: f64,
        weight: &'a [f64],
        degree: usize,
    ) -> Self {
        let r = kernel.support() * h;
        let reach = [0, 1, 2].map(|k| (r / p.spacing[k] + JITTER_BOUND).ceil() as usize + 1);
        Self {
            p,
            kernel,
            h,
            weight,
            reach,
            degree,
        }
    }

    /// ψ_I(x) for every particle I whose support covers x, increasing I, into `out`;
    /// `Err` with the moment matrix's trouble when too few particles (or too flat a set)
    /// cover x for the basis.
    pub fn eval(&self, x: &Vec3, out: &mut Vec<(u32, f64)>) -> Result<(), MomentError> {
        match self.degree {
            1 => self.eval_with::<4>(x, out),
            _ => self.eval_with::<10>(x, out),
        }
    }

    fn eval_with<const D: usize>(
        &self,
        x: &Vec3,
        out: &mut Vec<(u32, f64)>,
    ) -> Result<(), MomentError> {
        out.clear();
        let p = self.p;
        let [nx, ny, _] = p.dims;
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for k in 0..3 {
            let t = (x[k] - p.domain.min[k]) / p.spacing[k];
            let c = t.round().clamp(0.0, (p.dims[k] - 1) as f64) as usize;
            lo[k] = c.saturating_sub(self.reach[k]);
            hi[k] = (c + self.reach[k]).min(p.dims[k] - 1);
        }
        let r = self.kernel.support() * self.h;
        let mut m = SMatrix::<f64, D, D>::zeros();
        for iz in lo[2]..=hi[2] {
            for iy in lo[1]..=hi[1] {
                for ix in lo[0]..=hi[0] {
                    let a = ix + nx * (iy + ny * iz);
                    let d = p.positions[a] - x;
                    if d.norm() >= r {
                        continue;
                    }
                    let w = self.kernel.value(&d, self.h) * self.weight[a];
                    if w == 0.0 {
                        continue;
                    }
                    let q = basis::<D>(&d, self.h);
                    m += q * q.transpose() * w;
                    out.push((a as u32, w));
                }
            }
        }
        let trouble = |trouble: MomentTrouble| MomentError {
            point: [x[0], x[1], x[2]],
            trouble,
            particles: out.len(),
            degree: self.degree,
        };
        let Some(chol) = m.cholesky() else {
            return Err(trouble(MomentTrouble::Singular));
        };
        // Reject near-singular moments (the corrected kernel would amplify rounding): the
        // squared ratio of the Cholesky factor's extreme pivots bounds the condition number
        // from below.
        let l = chol.l_dirty();
        let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
        for i in 0..D {
            pmin = pmin.min(l[(i, i)].abs());
            pmax = pmax.max(l[(i, i)].abs());
        }
        let cond = (pmax / pmin).powi(2);
        if !(cond.is_finite() && cond < 1e10) {
            return Err(trouble(MomentTrouble::NearlySingular { cond }));
        }
        let mut e0 = SVector::<f64, D>::zeros();
        e0[0] = 1.0;
        let c = chol.solve(&e0);
        for e in out.iter_mut() {
            let d = p.positions[e.0 as usize] - x;
            e.1 *= c.dot(&basis::<D>(&d, self.h));
        }
        Ok(())
    }
}

/// The polynomial basis p(y/h): 1, y (D = 4) and the quadratic terms (D = 10).
#[inline]
fn basis<const D: usize>(d: &Vec3, h: f64) -> SVector<f64, D> {
    let y = d / h;
    let mut q = SVector::<f64, D>::zeros();
    q[0] = 1.0;
    q[1] = y[0];
    q[2] = y[1];
    q[3] = y[2];
    if D == 10 {
        q[4] = y[0] * y[0];
        q[5] = y[1] * y[1];
        q[6] = y[2] * y[2];
        q[7] = y[0] * y[1];
        q[8] = y[1] * y[2];
        q[9] = y[2] * y[0];
    }
    q
}

/// The smoothed gradients (particle, g_sI) of one sub-cell and its volume.
type SubcellRow = (Vec<(u32, [f64; 3])>, f64);

/// The smoothed gradients g_sI of every sub-cell (CSR over sub-cells in lattice order of the
/// sub-cell grid, x fastest), with the sub-cell volumes.
struct SubcellGradients {
    offsets: Vec<usize>,
    particle: Vec<u32>,
    grad: Vec<[f64; 3]>,
    volume: Vec<f64>,
}

fn shape_error(h_over_dx: f64, e: MomentError) -> AssemblyError {
    AssemblyError::Scene(spm_scene::SceneError::Invalid {
        key: "kernel.h_over_dx".into(),
        value: format!("{h_over_dx}"),
        expected: format!(
            "a support that covers every point by at least four non-coplanar particles \
             (formulation.variant = galerkin): {e}"
        ),
    })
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
    let mut g = SubcellGradients {
        offsets: Vec::with_capacity(n + 1),
        particle: Vec::new(),
        grad: Vec::new(),
        volume: Vec::with_capacity(n),
    };
    g.offsets.push(0);
    for r in rows {
        let (list, vol) = r.map_err(|e| shape_error(h_over_dx, e))?;
        for (i, v) in list {
            g.particle.push(i);
            g.grad.push(v);
        }
        g.offsets.push(g.particle.len());
        g.volume.push(vol);
    }
    Ok(g)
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

/// Assembles K and L = −V⁻¹K of a lattice, row by row (one writer per row, bit-identical
/// for any thread count; K bit-symmetric).
pub fn assemble(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    material: &Material,
    rk: Rk,
    fixed_mass: &[bool],
    par: Par,
) -> Result<Assembled, AssemblyError> {
    let cells = Cells::of(p, rk.split);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk.degree);
    let g = subcell_gradients(&cells, &sf, h / p.dx(), par)?;
    let n = p.len();
    // Transpose: for each particle, the (sub-cell, entry) pairs that hold it, sub-cells
    // increasing.
    let mut count = vec![0usize; n + 1];
    for &i in &g.particle {
        count[i as usize + 1] += 1;
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut holders = vec![(0u32, 0u32); g.particle.len()];
    for s in 0..g.volume.len() {
        for e in g.offsets[s]..g.offsets[s + 1] {
            let i = g.particle[e] as usize;
            holders[fill[i]] = (s as u32, e as u32);
            fill[i] += 1;
        }
    }
    let (lambda, mu) = (material.lambda, material.mu);
    // The widest lattice offset between two particles of one sub-cell.
    let mut reach = [0usize; 3];
    for s in 0..g.volume.len() {
        let list = &g.particle[g.offsets[s]..g.offsets[s + 1]];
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
        for &(s, e) in &holders[count[a]..count[a + 1]] {
            let s = s as usize;
            let ga = &g.grad[e as usize];
            let v = g.volume[s];
            for f in g.offsets[s]..g.offsets[s + 1] {
                let j = g.particle[f] as usize;
                let k = slot(j);
                if !mark[k] {
                    mark[k] = true;
                    touched.push(j as u32);
                    acc[k] = Mat3::zeros();
                }
                acc[k] += stiffness_block(ga, &g.grad[f], lambda, mu, v);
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
    let rows: Vec<Vec<(u32, Mat3)>> = match par {
        Par::Seq => {
            let mut s = init();
            (0..n).map(|a| row(&mut s, a)).collect()
        }
        Par::Rayon => (0..n).into_par_iter().map_init(init, row).collect(),
    };
    let system_rows: Vec<Vec<(u32, Mat3)>> = rows
        .iter()
        .enumerate()
        .map(|(a, r)| {
            let s = -1.0 / volume[a];
            r.iter().map(|(j, m)| (*j, m * s)).collect()
        })
        .collect();
    let system_rows = if rk.gamma > 0.0 {
        let r = Reciprocal::new(p, rk.gamma, fixed_mass);
        r.rows(&system_rows, par)
    } else {
        system_rows
    };
    Ok(Assembled {
        stiffness: BlockCsr::from_rows(n, rows),
        system: BlockCsr::from_rows(n, system_rows),
        volume,
    })
}

/// K and L of a scene's particles with its `[formulation]` options (the reciprocal mass off
/// its transmitting faces), and the dashpots when a face is transmitting: what a run and a
/// full operator set both build.
pub fn assemble_for_scene(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    par: Par,
) -> Result<(Assembled, Option<Vec<f64>>), AssemblyError> {
    let material = spec.material()?;
    let fixed = transmitting_points(p, &spec.boundary);
    let g = assemble(
        p,
        kernel,
        h,
        &material,
        Rk::of(&spec.formulation),
        &fixed,
        par,
    )?;
    let dashpot = spec
        .boundary
        .any(spm_scene::spec::FaceType::Transmitting)
        .then(|| dashpots(p, &spec.boundary, &material));
    Ok((g, dashpot))
}

/// The filter Φ of eq. (35) on a `galerkin` scene's particles and cell volumes, when
/// `filter.alpha > 0` (not needed for stability; available as for the paper).
pub fn filter_for_scene(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    weights: &Weights,
    par: Par,
) -> Result<Option<ScalarCsr>, AssemblyError> {
    if spec.filter.alpha <= 0.0 {
        return Ok(None);
    }
    let neighbors = spm_scene::Neighbors::build(&p.positions, kernel.support() * h, par);
    let d = crate::Discretization {
        particles: p,
        neighbors: &neighbors,
        kernel,
        h,
        material: spec.material()?,
        formulation: spec.formulation,
    };
    Ok(Some(crate::filter::filter(
        &d,
        weights,
        spec.filter.alpha,
        par,
    )))
}

/// The weights a `galerkin` run stores: V = the cell volumes, A = the cell-face areas of the
/// boundary points (summed over their faces), α = 1; the paper's other weights are not used
/// (kernel sums 0, F^V = 1, F^A = 0).
pub fn weights(p: &Particles, kernel: &dyn Kernel) -> Weights {
    let cells = Cells::of(p, 1);
    let n = p.len();
    let mut area = vec![0.0; n];
    for &a in &p.boundary {
        let idx = p.lattice_index(a);
        area[a] = p
            .facets_of(a)
            .iter()
            .map(|f| cells.face_area(idx, f.face))
            .sum();
    }
    Weights {
        kernel_sum: vec![0.0; n],
        fv: vec![1.0; n],
        volume: cells.volumes(),
        fa: vec![0.0; n],
        area,
        alpha: vec![1.0; n],
        s: 1.0 / kernel.plane_integral_times_h(),
    }
}

/// The dashpots of transmitting faces per unit mass, 3N values: for a particle on a
/// transmitting face f, c_{3I+i} += (A_If / V_I)(c_p n_i² + c_s (1 − n_i²)) with A_If its cell's
/// area on f: the lumped (nodal) boundary integral of the Lysmer–Kuhlemeyer dashpot traction
/// −ρ(c_p v_n n + c_s v_t) (eqs. 31–34). Non-negative: they only remove energy.
pub fn dashpots(
    p: &Particles,
    faces: &spm_scene::spec::BoundarySection,
    material: &Material,
) -> Vec<f64> {
    let cells = Cells::of(p, 1);
    let vol = cells.volumes();
    let (cp, cs) = (material.c_p(), material.c_s());
    let mut c = vec![0.0; 3 * p.len()];
    for &a in &p.boundary {
        let idx = p.lattice_index(a);
        for f in p.facets_of(a) {
            if faces.of(f.face) != spm_scene::spec::FaceType::Transmitting {
                continue;
            }
            let w = cells.face_area(idx, f.face) / vol[a];
            for i in 0..3 {
                let n2 = f.normal[i] * f.normal[i];
                c[3 * a + i] += w * (cp * n2 + cs * (1.0 - n2));
            }
        }
    }
    c
}

/// The forcing per unit volume of a traction field T(x) on the part `rect` of `face`:
/// y_I = (1/V_I) ∫ ψ_I T dS, integrated over each boundary sub-cell face ∩ rect with the
/// same one-point rule as the smoothed strains (so a uniform stress's traction balances K u
/// to rounding). 3N values.
pub fn traction_forcing(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    face: Face,
    rect: &FaceRect,
    traction: &dyn Fn(&Vec3) -> Vec3,
    rk: Rk,
) -> Result<Vec<f64>, AssemblyError> {
    let cells = Cells::of(p, rk.split);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk.degree);
    let (u, v) = spm_scene::surface::tangential_axes(face);
    let a = face.axis();
    let plane = p.domain.face_coordinate(face);
    let e = &cells.sub_edges;
    let mut y = vec![0.0; 3 * p.len()];
    let mut buf = Vec::new();
    for su in 0..e[u].len() - 1 {
        for sv in 0..e[v].len() - 1 {
            let ru = [e[u][su].max(rect.u[0]), e[u][su + 1].min(rect.u[1])];
            let rv = [e[v][sv].max(rect.v[0]), e[v][sv + 1].min(rect.v[1])];
            if ru[1] <= ru[0] || rv[1] <= rv[0] {
                continue;
            }
            let area = (ru[1] - ru[0]) * (rv[1] - rv[0]);
            let mut x = Vec3::zeros();
            x[a] = plane;
            x[u] = 0.5 * (ru[0] + ru[1]);
            x[v] = 0.5 * (rv[0] + rv[1]);
            let t = traction(&x);
            sf.eval(&x, &mut buf)
                .map_err(|m| shape_error(h / p.dx(), m))?;
            for &(i, psi) in &buf {
                for k in 0..3 {
                    y[3 * i as usize + k] += area * psi * t[k];
                }
            }
        }
    }
    for (i, chunk) in y.chunks_mut(3).enumerate() {
        for c in chunk {
            *c /= volume[i];
        }
    }
    Ok(y)
}

/// The interpolation rows of the particles `rows`: row a holds ψ_I(x_a) (the Galerkin field
/// at the particle's position), other rows are empty. N × N.
pub fn interpolation_rows(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rows: &[usize],
    rk: Rk,
) -> Result<ScalarCsr, AssemblyError> {
    let at: Vec<Vec3> = rows.iter().map(|&a| p.positions[a]).collect();
    let mut out: Vec<Vec<(u32, f64)>> = vec![Vec::new(); p.len()];
    for (&a, row) in rows.iter().zip(interpolation_at(p, kernel, h, &at, rk)?) {
        out[a] = row;
    }
    Ok(ScalarCsr::from_rows(p.len(), out))
}

/// The interpolation rows at given points, one per point in their order: ψ_I(x) for every
/// particle I whose support holds x (the Galerkin field Σ_I ψ_I(x) u_I at x), columns
/// ascending.
pub fn interpolation_at(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    points: &[Vec3],
    rk: Rk,
) -> Result<Vec<Vec<(u32, f64)>>, AssemblyError> {
    let volume = Cells::of(p, rk.split).volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk.degree);
    let mut buf = Vec::new();
    points
        .iter()
        .map(|x| {
            sf.eval(x, &mut buf)
                .map_err(|m| shape_error(h / p.dx(), m))?;
            Ok(buf.clone())
        })
        .collect()
}

/// The traction trace of tractions given per boundary point as cell averages (the sampling
/// of `spm_run::forcing`): column j (boundary point b) is (1/V_I) ∫ ψ_I dS over all of b's
/// cell faces on ∂Ω, with the one-point rule per boundary sub-cell face. N × N_boundary. A
/// run integrates each load over its own rectangle instead ([`traction_forcing`]); this is
/// the operator `spm export --full` writes.
pub fn traction_trace(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rk: Rk,
) -> Result<ScalarCsr, AssemblyError> {
    let cells = Cells::of(p, rk.split);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk.degree);
    let e = &cells.sub_edges;
    // Columns accumulated per row: rows[I] = [(j, value)].
    let mut rows: Vec<std::collections::BTreeMap<u32, f64>> = vec![Default::default(); p.len()];
    let mut buf = Vec::new();
    for (j, &b) in p.boundary.iter().enumerate() {
        let idx = p.lattice_index(b);
        for f in p.facets_of(b) {
            let a = f.face.axis();
            let (u, v) = spm_scene::surface::tangential_axes(f.face);
            let k = cells.split;
            for su in k * idx[u]..k * idx[u] + k {
                for sv in k * idx[v]..k * idx[v] + k {
                    let area = (e[u][su + 1] - e[u][su]) * (e[v][sv + 1] - e[v][sv]);
                    let mut x = Vec3::zeros();
                    x[a] = p.domain.face_coordinate(f.face);
                    x[u] = 0.5 * (e[u][su] + e[u][su + 1]);
                    x[v] = 0.5 * (e[v][sv] + e[v][sv + 1]);
                    sf.eval(&x, &mut buf)
                        .map_err(|m| shape_error(h / p.dx(), m))?;
                    for &(i, psi) in &buf {
                        *rows[i as usize].entry(j as u32).or_insert(0.0) +=
                            area * psi / volume[i as usize];
                    }
                }
            }
        }
    }
    Ok(ScalarCsr::from_rows(
        p.boundary.len(),
        rows.into_iter().map(|r| r.into_iter().collect()).collect(),
    ))
}

/// The reciprocal-mass factor R = I − γ dx² V⁻¹ D (docs/galerkin.md), i.e. the sparse inverse
/// mass M⁻¹ = V⁻¹(V − γ dx² D)V⁻¹/ρ written down directly (not the variational reciprocal
/// mass of Tkachuk & Bischoff 2014, only its idea of prescribing M⁻¹): D is the finite-volume
/// Laplacian of the cells, D_IJ = A_IJ / |x_J − x_I| between face neighbours (A_IJ their
/// shared face), D_II = −Σ_J D_IJ, with no coupling to the particles of `fixed` (those on
/// transmitting faces keep their lumped mass, so that the dashpots stay diagonal and the
/// energy of central differences with the mass V(V − γ dx² D)⁻¹V never grows). R multiplies L
/// and every forcing,
/// so a static patch stays static (R multiplies the residual); V⁻¹(V − γdx²D)V⁻¹ is
/// positive definite, so the spectrum of R L stays real and non-positive.
pub struct Reciprocal {
    /// Rows of −γ dx² V⁻¹ D (the off-identity part), increasing columns.
    rows: Vec<Vec<(u32, f64)>>,
}

impl Reciprocal {
    pub fn new(p: &Particles, gamma: f64, fixed: &[bool]) -> Self {
        let cells = Cells::of(p, 1);
        let vol = cells.volumes();
        let [nx, ny, _] = p.dims;
        let dx2 = p.dx() * p.dx();
        let rows = (0..p.len())
            .map(|a| {
                if fixed[a] {
                    return Vec::new();
                }
                let idx = p.lattice_index(a);
                let mut row = Vec::new();
                let mut diag = 0.0;
                for k in 0..3 {
                    for side in [-1i64, 1] {
                        let j = idx[k] as i64 + side;
                        if j < 0 || j >= p.dims[k] as i64 {
                            continue;
                        }
                        let mut jdx = idx;
                        jdx[k] = j as usize;
                        let b = jdx[0] + nx * (jdx[1] + ny * jdx[2]);
                        if fixed[b] {
                            continue;
                        }
                        let area: f64 = (0..3)
                            .filter(|&q| q != k)
                            .map(|q| cells.cell_edges[q][idx[q] + 1] - cells.cell_edges[q][idx[q]])
                            .product();
                        let w = area / (p.positions[b] - p.positions[a]).norm();
                        row.push((b as u32, -gamma * dx2 * w / vol[a]));
                        diag -= w;
                    }
                }
                row.push((a as u32, -gamma * dx2 * diag / vol[a]));
                row.sort_by_key(|e| e.0);
                row
            })
            .collect();
        Self { rows }
    }

    /// R y for a 3N vector.
    pub fn apply(&self, y: &[f64]) -> Vec<f64> {
        let mut out = y.to_vec();
        for (a, row) in self.rows.iter().enumerate() {
            for &(b, w) in row {
                for k in 0..3 {
                    out[3 * a + k] += w * y[3 * b as usize + k];
                }
            }
        }
        out
    }

    /// P y = V ⊙ (R y) = V y − γ dx² D y (3N, per component): the symmetric positive definite
    /// matrix of the mass M = ρ V P⁻¹ V (`vol` the cell volumes).
    pub fn mass_apply(&self, vol: &[f64], y: &[f64]) -> Vec<f64> {
        let mut r = self.apply(y);
        for (i, x) in r.iter_mut().enumerate() {
            *x *= vol[i / 3];
        }
        r
    }

    /// P⁻¹ b by conjugate gradients from zero (P is diagonally dominant, so a few tens of
    /// iterations reach the relative residual 1e-14; serial, deterministic).
    pub fn mass_solve(&self, vol: &[f64], b: &[f64]) -> Vec<f64> {
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let mut x = vec![0.0; b.len()];
        let mut r = b.to_vec();
        let mut p = r.clone();
        let mut rr = dot(&r, &r);
        let stop = 1e-28 * rr;
        for _ in 0..500 {
            if rr <= stop || rr == 0.0 {
                break;
            }
            let ap = self.mass_apply(vol, &p);
            let alpha = rr / dot(&p, &ap);
            for i in 0..x.len() {
                x[i] += alpha * p[i];
                r[i] -= alpha * ap[i];
            }
            let next = dot(&r, &r);
            let beta = next / rr;
            rr = next;
            for i in 0..p.len() {
                p[i] = r[i] + beta * p[i];
            }
        }
        x
    }

    /// The rows of R L from the rows of L (columns increasing, one writer per row).
    fn rows(&self, l: &[Vec<(u32, Mat3)>], par: Par) -> Vec<Vec<(u32, Mat3)>> {
        let one = |a: usize| -> Vec<(u32, Mat3)> {
            if self.rows[a].is_empty() {
                return l[a].clone();
            }
            let mut acc: std::collections::BTreeMap<u32, Mat3> = Default::default();
            for (j, m) in &l[a] {
                *acc.entry(*j).or_insert_with(Mat3::zeros) += m;
            }
            for &(b, w) in &self.rows[a] {
                for (j, m) in &l[b as usize] {
                    *acc.entry(*j).or_insert_with(Mat3::zeros) += m * w;
                }
            }
            acc.into_iter().collect()
        };
        match par {
            Par::Seq => (0..l.len()).map(one).collect(),
            Par::Rayon => (0..l.len()).into_par_iter().map(one).collect(),
        }
    }
}

/// The particles that keep their lumped mass under the reciprocal mass: those on a
/// transmitting face.
pub fn transmitting_points(p: &Particles, faces: &spm_scene::spec::BoundarySection) -> Vec<bool> {
    let mut fixed = vec![false; p.len()];
    for &a in &p.boundary {
        fixed[a] = p
            .facets_of(a)
            .iter()
            .any(|f| faces.of(f.face) == spm_scene::spec::FaceType::Transmitting);
    }
    fixed
}
