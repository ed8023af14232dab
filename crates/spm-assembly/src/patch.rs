//! Patch tests of an assembled operator, per row class.
//!
//! For a field u of the patch and its exact traction T = σ(u)·n, the semi-discrete
//! residual r = L u + (B ⊗ I₃) T must vanish for a consistent method (a rigid motion or a
//! constant strain has zero acceleration and zero body force). Residuals are reported per
//! row class and normalised to be dimensionless:
//!
//! - translation u = e_k (k = 0, 1, 2; T = 0): max_a |r_a| / (μ / h²);
//! - infinitesimal rotation u = ω × (x − x_c), |ω| = 1 (T = 0): max_a |r_a| / (μ / h);
//! - constant strain u = ε (x − x_c), T = σ(ε) n per facet: max_a |r_a| / (|σ|_F / h).
//!
//! The paper's formulation fails all three (FORMULATION.md); the numbers are pinned by the
//! tests so that any change of the operators shows.

use crate::formulation::formulation;
use crate::operator_set::OperatorSet;
use serde::{Deserialize, Serialize};
use spm_core::{Mat3, Material, Par, Vec3};
use spm_scene::Particles;

/// Where a row sits relative to ∂Ω.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RowClass {
    /// Interior point whose support does not reach ∂Ω (distance ≥ 2h).
    InteriorFar,
    /// Interior point whose support crosses ∂Ω.
    InteriorNear,
    /// Boundary point on one face.
    Face,
    /// Boundary point on an edge (two faces).
    Edge,
    /// Boundary point at a corner (three faces).
    Corner,
}

impl RowClass {
    pub const ALL: [RowClass; 5] = [
        RowClass::InteriorFar,
        RowClass::InteriorNear,
        RowClass::Face,
        RowClass::Edge,
        RowClass::Corner,
    ];

    /// The class of particle `a` for support radius `radius`.
    pub fn of(p: &Particles, a: usize, radius: f64) -> RowClass {
        match p.facets_of(a).len() {
            0 if p.domain.distance_to_boundary(&p.positions[a]) >= radius => RowClass::InteriorFar,
            0 => RowClass::InteriorNear,
            1 => RowClass::Face,
            2 => RowClass::Edge,
            _ => RowClass::Corner,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            RowClass::InteriorFar => "interior_far",
            RowClass::InteriorNear => "interior_near",
            RowClass::Face => "face",
            RowClass::Edge => "edge",
            RowClass::Corner => "corner",
        }
    }
}

/// Residuals of one row class (each the max over the class's rows, dimensionless).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassResidual {
    pub class: RowClass,
    pub rows: usize,
    pub translation: f64,
    pub rotation: f64,
    pub constant_strain: f64,
}

/// The patch-test residuals of one operator set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PatchReport {
    pub classes: Vec<ClassResidual>,
}

/// The strain of the constant-strain patch: a general symmetric tensor (all six
/// components non-zero, non-zero trace).
pub fn patch_strain() -> Mat3 {
    Mat3::new(1.0, 0.5, 0.2, 0.5, -0.3, 0.4, 0.2, 0.4, 0.7)
}

/// Runs the three patch tests on `ops` of the paper's formulation (constant strain: the
/// tractions T_j = Σ_f s_f σ n_f per boundary point through the traction trace B); see the
/// module docs for the normalisation.
pub fn patch_tests(
    p: &Particles,
    ops: &OperatorSet,
    material: &Material,
    radius: f64,
) -> PatchReport {
    let sigma = material.stress(&patch_strain());
    let bt = crate::paper::stiffness::stress_forcing(p, &ops.traction, &sigma);
    patch_residuals(p, ops.h, &ops.system, &bt, material, radius)
}

/// The constant-strain patch's traction forcing of `galerkin`: Σ over the six faces of
/// (1/V_I) ∫_face ψ_I σ n dS, each face with its own normal (crate::galerkin).
pub fn galerkin_strain_forcing(
    p: &Particles,
    kernel: &dyn crate::kernel::Kernel,
    h: f64,
    rk: crate::galerkin::Rk,
    material: &Material,
    faces: &spm_scene::spec::BoundarySection,
) -> Result<Vec<f64>, crate::discretization::AssemblyError> {
    let sigma = material.stress(&patch_strain());
    crate::galerkin::set::stress_forcing(p, kernel, h, rk, &sigma, faces)
}

/// The patch tests of the scene's formulation on its assembled `ops`.
pub fn patch_tests_of_scene(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
    ops: &OperatorSet,
    radius: f64,
) -> Result<PatchReport, crate::discretization::AssemblyError> {
    let material = spec.material()?;
    let sigma = material.stress(&patch_strain());
    let f = formulation(spec.formulation.variant).stress_forcing(spec, p, ops, &sigma)?;
    Ok(patch_residuals(
        p,
        ops.h,
        &ops.system,
        &f,
        &material,
        radius,
    ))
}

/// The patch-test residuals of a system operator L given the constant-strain patch's
/// traction forcing (3N, per unit volume): r = L u (+ forcing for the strain patch).
pub fn patch_residuals(
    p: &Particles,
    h: f64,
    system: &spm_core::BlockCsr,
    strain_forcing: &[f64],
    material: &Material,
    radius: f64,
) -> PatchReport {
    let n = p.len();
    let centre = (p.domain.min + p.domain.max) * 0.5;
    let field = |f: &dyn Fn(&Vec3) -> Vec3| -> Vec<f64> {
        p.positions
            .iter()
            .flat_map(|x| f(x).iter().copied().collect::<Vec<_>>())
            .collect()
    };
    let apply = |u: &[f64], forcing: Option<&[f64]>| -> Vec<f64> {
        let mut r = vec![0.0; 3 * n];
        system.mul_vec(u, &mut r, Par::Seq);
        if let Some(f) = forcing {
            for (x, y) in r.iter_mut().zip(f) {
                *x += y;
            }
        }
        r
    };
    let norm_at = |r: &[f64], a: usize| Vec3::new(r[3 * a], r[3 * a + 1], r[3 * a + 2]).norm();

    let translations: Vec<Vec<f64>> = (0..3)
        .map(|k| apply(&field(&|_| Vec3::ith(k, 1.0)), None))
        .collect();
    let omega = Vec3::new(1.0, 2.0, 3.0).normalize();
    let rotation = apply(&field(&|x| omega.cross(&(x - centre))), None);
    let eps = patch_strain();
    let sigma = material.stress(&eps);
    let strain = apply(&field(&|x| eps * (x - centre)), Some(strain_forcing));

    let mut classes = Vec::new();
    for class in RowClass::ALL {
        let rows: Vec<usize> = (0..n)
            .filter(|&a| RowClass::of(p, a, radius) == class)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let max = |r: &[f64]| rows.iter().map(|&a| norm_at(r, a)).fold(0.0, f64::max);
        let tr = translations.iter().map(|r| max(r)).fold(0.0, f64::max);
        classes.push(ClassResidual {
            class,
            rows: rows.len(),
            translation: tr / (material.mu / (h * h)),
            rotation: max(&rotation) / (material.mu / h),
            constant_strain: max(&strain) / (sigma.norm() / h),
        });
    }
    PatchReport { classes }
}
