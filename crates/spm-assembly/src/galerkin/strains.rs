//! The stiffness of `galerkin`: strains smoothed over every sub-cell by the divergence
//! theorem (one point per sub-cell face), K = Σ_s V_s B_sᵀ C B_s, and L = −V⁻¹K.

use super::cells::Cells;
use super::gradients::{first_moment_error, LayerStream};
use super::mass::Reciprocal;
use super::shape::Rk;
use super::shape::{MomentError, ShapeFunctions};
pub use super::system::SystemTarget;
use super::system::{stiffness_and_system, Gradients, SystemOut, SystemRows};
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use rayon::prelude::*;
use spm_core::{BlockCsr, CsrValue, Mat3, Material, Par, StepMatrix, Vec3};
use spm_scene::spec::MaterialField;
use spm_scene::Particles;

/// A shape-function value as the strains use it: one for the three displacement components
/// (`f64`, no mirror face), or one per component (`[f64; 3]`, folded across mirror faces,
/// crate::galerkin::mirror); and its smoothed gradient: g (`[f64; 3]`), or one g^c per
/// component (`[f64; 9]`, row c the gradient of component c's function).
pub(super) trait Value: Copy + Send + Sync {
    type Grad: CsrValue;
    fn eval(sf: &ShapeFunctions, x: &Vec3, out: &mut Vec<(u32, Self)>) -> Result<(), MomentError>;
    /// The gradient of a face term: w ψ along `axis`.
    fn face(self, axis: usize, w: f64) -> Self::Grad;
    fn add(g: &mut Self::Grad, o: &Self::Grad);
    fn scale(g: &mut Self::Grad, s: f64);
    /// The block V_s [λ tr ε(test) tr ε(trial) + 2μ ε(test):ε(trial)] of test gradient `a`
    /// and trial gradient `b`, the block of (b, a) its transpose bit for bit.
    fn block(a: &Self::Grad, b: &Self::Grad, lambda: f64, mu: f64, v: f64) -> Mat3;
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
    /// L = −V⁻¹ K, times the reciprocal-mass factor when γ > 0 (the empty matrix when L was
    /// written straight into `stepping`).
    pub system: BlockCsr,
    /// L in the stencil storage, when it was assembled into it ([`SystemTarget::Stencil`]).
    pub stepping: Option<StepMatrix>,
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
    assemble_parts(
        p,
        kernel,
        h,
        field,
        rk,
        fixed_mass,
        (true, SystemTarget::Blocks),
        par,
    )
}

/// [`assemble_in`] without K (`stiffness` is the empty matrix): what a run steps with, L
/// written into its final arrays, or straight into the stencil storage (`target`), with K
/// held on three lattice planes only (crate::galerkin::system).
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble_system_in(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    field: &MaterialField,
    rk: Rk,
    fixed_mass: &[bool],
    target: SystemTarget,
    par: Par,
) -> Result<Assembled, AssemblyError> {
    assemble_parts(p, kernel, h, field, rk, fixed_mass, (false, target), par)
}

/// [`assemble_in`], K kept or not, L into its target.
#[allow(clippy::too_many_arguments)]
fn assemble_parts(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    field: &MaterialField,
    rk: Rk,
    fixed_mass: &[bool],
    (keep_stiffness, target): (bool, SystemTarget),
    par: Par,
) -> Result<Assembled, AssemblyError> {
    let cells = Cells::mirrored(p, rk.split, &rk.mirrors);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk)?;
    let lame = subcell_lame(&cells, field, par);
    let density = cell_densities(p, field);
    // A varying density enters symmetrically, L = −ρ^{-1/2} R ρ^{-1/2} V⁻¹ K (the mass
    // ρ^{1/2} V P⁻¹ V ρ^{1/2}), so that L stays similar to a symmetric matrix.
    let sqrt_rho: Option<Vec<f64>> = density.map(|r| r.iter().map(|x| x.sqrt()).collect());
    let scale = (0..p.len())
        .map(|a| match &sqrt_rho {
            None => -1.0 / volume[a],
            Some(q) => -1.0 / (q[a] * volume[a]),
        })
        .collect();
    let rows = SystemRows {
        scale,
        reciprocal: (rk.gamma > 0.0).then(|| Reciprocal::new(p, rk.gamma, fixed_mass)),
        sqrt_rho,
        // The components a particle on a mirror plane does not have: K's rows and columns
        // vanish there, and R must not fill the rows back in.
        keep: sf.folds().then(|| {
            (0..p.len())
                .map(|a| rk.mirrors.mask(p, p.lattice_index(a)))
                .collect()
        }),
        particles: p,
    };
    let what = (keep_stiffness, target);
    let (stiffness, system) = if sf.folds() {
        streamed::<[f64; 3]>(&cells, &sf, &lame, &rows, what, par)?
    } else {
        streamed::<f64>(&cells, &sf, &lame, &rows, what, par)?
    };
    let (system, stepping) = match system {
        SystemOut::Blocks(l) => (l, None),
        SystemOut::Stepping(m) => (BlockCsr::empty(p.len()), Some(m)),
    };
    Ok(Assembled {
        stiffness,
        system,
        stepping,
        volume,
    })
}

/// K (or the empty matrix) and L with the sub-cell gradients of value type `V`, streamed
/// (crate::galerkin::system); a moment matrix that fails is reported as the first failing
/// sub-cell's.
fn streamed<V: Value>(
    cells: &Cells,
    sf: &ShapeFunctions,
    lame: &SubcellLame,
    rows: &SystemRows,
    (keep_stiffness, target): (bool, SystemTarget),
    par: Par,
) -> Result<(BlockCsr, SystemOut), AssemblyError> {
    // Two particles of one sub-cell are each within `window` lattice steps of a face point
    // of it, and its face points are within one step of each other.
    let reach = sf.lattice_window().map(|w| (2.0 * w + 1.0).ceil() as usize);
    let stream = || LayerStream::<V>::new(cells, sf, par);
    let g = Gradients {
        stream: &stream,
        r: sf.support_radius(),
        reach,
    };
    stiffness_and_system::<V>(&g, lame, rows, keep_stiffness, target, par)
        .map_err(|e| first_moment_error::<V>(cells, sf, sf.h_over_dx(), e))
}

/// λ and μ of every sub-cell: one pair for a homogeneous field, else each sub-cell's
/// [`MaterialField::cell_average`].
pub(super) enum SubcellLame {
    Uniform(f64, f64),
    PerSubcell(Vec<(f64, f64)>),
}

impl SubcellLame {
    pub(super) fn of(&self, s: usize) -> (f64, f64) {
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
