//! The reproducing-kernel shape functions ψ_I(x) (Liu, Jun & Zhang 1995; Chen et al. 1999):
//! the paper's kernel corrected to reproduce polynomials of degree 1 or 2, their evaluation
//! at any point, and the interpolation rows of receivers.

use super::cells::Cells;
use super::mirror::Mirrors;
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use nalgebra::{SMatrix, SVector};
use spm_core::{ComponentOperator, DiagCsr, ScalarCsr, Vec3};
use spm_scene::Particles;

/// The discretisation choices of `galerkin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk {
    /// Degree of the polynomials the shape functions reproduce (1 or 2).
    pub degree: usize,
    /// Sub-cells per cell and axis of the strain smoothing.
    pub split: usize,
    /// γ of the reciprocal mass (0: lumped).
    pub gamma: f64,
    /// The mirror faces the shape functions fold across (crate::galerkin::mirror).
    pub mirrors: Mirrors,
}

impl Rk {
    /// The choices of a scene's `[formulation]` and its mirror faces.
    pub fn of(spec: &spm_scene::SceneSpec) -> Self {
        let f = &spec.formulation;
        Self {
            degree: f.basis.degree(),
            split: f.subcells as usize,
            gamma: f.reciprocal_mass,
            mirrors: Mirrors::of(&spec.boundary),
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
    /// Per axis, the lattice steps beyond which no particle can be within a support radius:
    /// r / spacing plus the largest offset of a particle from its lattice plane (measured,
    /// with a margin for rounding), at most `reach`.
    window: [f64; 3],
    /// Degree of the reproduced polynomials (1 or 2).
    degree: usize,
    mirrors: Mirrors,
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

/// Per axis, the largest offset (in lattice steps) of a particle from its lattice plane
/// min + i·spacing: the jitter, and rounding at the last plane (which sits on max).
fn lattice_offsets(p: &Particles) -> [f64; 3] {
    let mut off = [0.0f64; 3];
    for (a, x) in p.positions.iter().enumerate() {
        let idx = p.lattice_index(a);
        for k in 0..3 {
            let plane = p.domain.min[k] + idx[k] as f64 * p.spacing[k];
            off[k] = off[k].max((x[k] - plane).abs() / p.spacing[k]);
        }
    }
    off
}

/// Lattice coordinate bound of the particles' offsets from their lattice planes.
const JITTER_BOUND: f64 = spm_scene::MAX_JITTER;

impl<'a> ShapeFunctions<'a> {
    /// The shape functions of `p` with RK weights `weight` (the real cell volumes; a
    /// particle on mirror planes weighs its unfolded cell), the degree and mirror faces of
    /// `rk`; `Err` when a support would reach past one reflection.
    pub fn new(
        p: &'a Particles,
        kernel: &'a dyn Kernel,
        h: f64,
        weight: &'a [f64],
        rk: Rk,
    ) -> Result<Self, AssemblyError> {
        let r = kernel.support() * h;
        let reach = [0, 1, 2].map(|k| (r / p.spacing[k] + JITTER_BOUND).ceil() as usize + 1);
        rk.mirrors.check_reach(p, reach)?;
        let offset = lattice_offsets(p);
        let window = [0, 1, 2].map(|k| r / p.spacing[k] + offset[k] + 1e-6);
        Ok(Self {
            p,
            kernel,
            h,
            weight,
            reach,
            window,
            degree: rk.degree,
            mirrors: rk.mirrors,
        })
    }

    /// Per axis, the lattice steps from a point beyond which no particle is in its support
    /// (whatever the mirror faces: a real particle is never farther than its image).
    pub(crate) fn lattice_window(&self) -> [f64; 3] {
        self.window
    }

    /// The support radius r.
    pub(crate) fn support_radius(&self) -> f64 {
        self.kernel.support() * self.h
    }

    /// h / dx (for the messages of a failing moment matrix).
    pub(crate) fn h_over_dx(&self) -> f64 {
        self.h / self.p.dx()
    }

    /// Whether the scene has mirror faces (the values then differ per component).
    pub fn folds(&self) -> bool {
        !self.mirrors.is_empty()
    }

    /// The folded shape functions ψ̃_I^c(x), per component (crate::galerkin::mirror), for
    /// every real particle I whose support or an image's covers x, increasing I; [ψ_I; 3]
    /// without mirror faces.
    pub fn eval3(&self, x: &Vec3, out: &mut Vec<(u32, [f64; 3])>) -> Result<(), MomentError> {
        out.clear();
        if self.mirrors.is_empty() || !self.near_a_mirror(x) {
            // No image and no particle on a mirror plane in the support: the plain values
            // (the same sites in the same order as the folded loop, so the same bits).
            let mut buf = Vec::new();
            self.eval(x, &mut buf)?;
            out.extend(buf.into_iter().map(|(i, w)| (i, [w; 3])));
            return Ok(());
        }
        match self.degree {
            1 => self.eval_folded::<4>(x, out),
            _ => self.eval_folded::<10>(x, out),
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
            // The lattice planes within `window` of x: a subset of those within `reach` of
            // its nearest plane that holds every particle of the support, visited in the
            // same order (so the same sites and the same bits).
            let t = (x[k] - p.domain.min[k]) / p.spacing[k];
            let c = t.round().clamp(0.0, (p.dims[k] - 1) as f64) as usize;
            let near_lo = (t - self.window[k]).ceil().max(0.0) as usize;
            let near_hi = (t + self.window[k]).floor().max(0.0) as usize;
            lo[k] = c.saturating_sub(self.reach[k]).max(near_lo);
            hi[k] = (c + self.reach[k]).min(p.dims[k] - 1).min(near_hi);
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
        let c = self.correction(m, x, out.len())?;
        for e in out.iter_mut() {
            let d = p.positions[e.0 as usize] - x;
            e.1 *= c.dot(&basis::<D>(&d, self.h));
        }
        Ok(())
    }

    /// The correction M(x)⁻¹ p(0) of moment matrix `m` (of `count` particles at x), or the
    /// moment matrix's trouble.
    fn correction<const D: usize>(
        &self,
        m: SMatrix<f64, D, D>,
        x: &Vec3,
        count: usize,
    ) -> Result<SVector<f64, D>, MomentError> {
        let trouble = |trouble: MomentTrouble| MomentError {
            point: [x[0], x[1], x[2]],
            trouble,
            particles: count,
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
        Ok(chol.solve(&e0))
    }

    /// Whether a support radius around x reaches a mirror plane (then images or particles on
    /// the plane may be in the support).
    fn near_a_mirror(&self, x: &Vec3) -> bool {
        let r = self.kernel.support() * self.h + JITTER_BOUND * self.p.dx();
        (0..3).any(|k| {
            let (lo, hi) = (self.p.domain.min[k], self.p.domain.max[k]);
            (self.mirrors.sign(k, false).is_some() && x[k] - lo <= r)
                || (self.mirrors.sign(k, true).is_some() && hi - x[k] <= r)
        })
    }

    /// [`Self::eval3`] with mirror faces: the unfolded lattice's ψ_J over the extended
    /// lattice indices near x, each folded onto the real particle it images.
    fn eval_folded<const D: usize>(
        &self,
        x: &Vec3,
        out: &mut Vec<(u32, [f64; 3])>,
    ) -> Result<(), MomentError> {
        let (p, mirrors) = (self.p, &self.mirrors);
        let [nx, ny, _] = p.dims;
        // Per axis, the (real index, reflection) of each extended index near x.
        let axis = |k: usize| -> Vec<(usize, u8)> {
            let (lo, hi) = mirrors.extended_range(k, p.dims[k]);
            let t = ((x[k] - p.domain.min[k]) / p.spacing[k]).round();
            let c = (t.clamp(lo as f64, hi as f64)) as i64;
            let r = self.reach[k] as i64;
            ((c - r).max(lo)..=(c + r).min(hi))
                .filter_map(|e| mirrors.fold_index(k, p.dims[k], e))
                .collect()
        };
        let (ax, ay, az) = (axis(0), axis(1), axis(2));
        let r = self.kernel.support() * self.h;
        let mut m = SMatrix::<f64, D, D>::zeros();
        // (real particle, reflections, offset from x, weighted kernel value)
        let mut sites: Vec<(u32, [u8; 3], Vec3, f64)> = Vec::new();
        for &(iz, cz) in &az {
            for &(iy, cy) in &ay {
                for &(ix, cx) in &ax {
                    let idx = [ix, iy, iz];
                    let code = [cx, cy, cz];
                    let a = idx[0] + nx * (idx[1] + ny * idx[2]);
                    let (at, _) = mirrors.image(p, &p.positions[a], code);
                    let d = at - x;
                    if d.norm() >= r {
                        continue;
                    }
                    let w = self.kernel.value(&d, self.h)
                        * (self.weight[a] * mirrors.weight_factor(p, idx));
                    if w == 0.0 {
                        continue;
                    }
                    let q = basis::<D>(&d, self.h);
                    m += q * q.transpose() * w;
                    sites.push((a as u32, code, d, w));
                }
            }
        }
        let c = self.correction(m, x, sites.len())?;
        // Stable: the images of one particle in the loop's order, a fixed summation order.
        sites.sort_by_key(|s| s.0);
        for (a, code, d, w) in sites {
            let psi = w * c.dot(&basis::<D>(&d, self.h));
            let (_, sign) = mirrors.image(p, &p.positions[a as usize], code);
            let keep = mirrors.mask(p, p.lattice_index(a as usize));
            let v = [0, 1, 2].map(|k| psi * sign[k] * keep[k]);
            match out.last_mut() {
                Some(last) if last.0 == a => {
                    for k in 0..3 {
                        last.1[k] += v[k];
                    }
                }
                _ => out.push((a, v)),
            }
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

pub(crate) fn shape_error(h_over_dx: f64, e: MomentError) -> AssemblyError {
    AssemblyError::Scene(spm_scene::SceneError::Invalid {
        key: "kernel.h_over_dx".into(),
        value: format!("{h_over_dx}"),
        expected: format!(
            "a support that covers every point by at least four non-coplanar particles \
             (formulation.variant = galerkin): {e}"
        ),
    })
}

/// One point's interpolation row: (particle, ψ̃_I^c per component), columns ascending.
pub type InterpolationRow = Vec<(u32, [f64; 3])>;

/// The interpolation rows of the particles `rows`: row a holds ψ_I(x_a) (the Galerkin field
/// at the particle's position), other rows are empty. N × N; per component with mirror
/// faces (the folded ψ̃_I^c), else one value for the three.
pub fn interpolation_rows(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rows: &[usize],
    rk: Rk,
) -> Result<ComponentOperator, AssemblyError> {
    let at: Vec<Vec3> = rows.iter().map(|&a| p.positions[a]).collect();
    let mut out: Vec<Vec<(u32, [f64; 3])>> = vec![Vec::new(); p.len()];
    for (&a, row) in rows.iter().zip(interpolation_at(p, kernel, h, &at, rk)?) {
        out[a] = row;
    }
    Ok(if rk.mirrors.is_empty() {
        ComponentOperator::Scalar(ScalarCsr::from_rows(
            p.len(),
            out.into_iter()
                .map(|r| r.into_iter().map(|(j, w)| (j, w[0])).collect())
                .collect(),
        ))
    } else {
        ComponentOperator::Diagonal(DiagCsr::from_rows(p.len(), out))
    })
}

/// The interpolation rows at given points, one per point in their order: ψ̃_I^c(x) for every
/// particle I whose support (or an image's) holds x (the Galerkin field Σ_I ψ̃_I^c(x) u_Ic at
/// x), columns ascending.
pub fn interpolation_at(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    points: &[Vec3],
    rk: Rk,
) -> Result<Vec<InterpolationRow>, AssemblyError> {
    let volume = Cells::of(p, rk.split).volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk)?;
    let mut buf = Vec::new();
    points
        .iter()
        .map(|x| {
            sf.eval3(x, &mut buf)
                .map_err(|m| shape_error(h / p.dx(), m))?;
            Ok(buf.clone())
        })
        .collect()
}
