//! Loads and body forces as sparse forcing vectors g(t) = Σ_l f_l(t) g_l (per unit mass).
//!
//! A traction patch is sampled by area overlap (FORMULATION.md, "Loads"): boundary point j
//! on the face gets the cell-average traction T_j = T · |cell_j ∩ patch| / |cell_j|, so that
//! Σ_j T_j |cell_j| = T · |patch ∩ face| exactly; the operator then applies (B ⊗ I₃) T
//! (eq. 19).

use crate::time_function::TimeFunction;
use crate::RunError;
use spm_assembly::formulation::TractionLoad;
use spm_assembly::{LocalContext, RunOperators};
use spm_core::Vec3;
use spm_scene::spec::{LoadSpec, SceneSpec, SourceSpec};
use spm_scene::surface::{face_cell, patch_overlaps, tangential_axes, FaceRect};
use spm_scene::{Face, Particles};
use std::path::Path;

/// One forcing term f(t) · g: a time function and a sparse vector over the unknowns.
#[derive(Clone, Debug)]
pub struct ForcingTerm {
    pub time: TimeFunction,
    /// (unknown, value per unit mass), increasing unknowns.
    pub entries: Vec<(u32, f64)>,
}

/// What the sampling of a traction load applied.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LoadReport {
    /// ∫ T dS over the patch ∩ face (the exact resultant of the load).
    pub resultant_exact: [f64; 3],
    /// Σ_j T_j |cell_j|: the resultant of the sampled tractions (equal to rounding).
    pub resultant_sampled: [f64; 3],
    /// Σ_a V_a (B T)_a: the force the discrete traction term applies, whose ratio to the
    /// exact resultant measures how well eq. (19) integrates a patch load.
    pub resultant_applied: [f64; 3],
    /// The part of `resultant_applied` on prescribed particles (on a `fixed` face), whose
    /// displacement the load cannot move: zero unless the patch reaches a fixed face.
    pub resultant_on_prescribed: [f64; 3],
    /// Boundary points loaded.
    pub points: usize,
}

/// The face, the rectangle in the face's tangential coordinates and the traction vector of
/// a traction load.
fn load_rect(load: &LoadSpec) -> (Face, FaceRect, [f64; 3]) {
    let LoadSpec::Traction {
        face,
        min,
        max,
        traction,
        ..
    } = load;
    let (u, v) = tangential_axes(*face);
    let rect = FaceRect {
        u: [min[u], max[u]],
        v: [min[v], max[v]],
    };
    (*face, rect, *traction)
}

/// The sampled tractions T_j (3 per boundary point, boundary order) of a traction load, and
/// its report pieces.
pub fn sample_traction(p: &Particles, load: &LoadSpec) -> (Vec<f64>, [f64; 3], [f64; 3], usize) {
    let (face, rect, traction) = load_rect(load);
    let (u, v) = tangential_axes(face);
    let whole = FaceRect {
        u: [p.domain.min[u], p.domain.max[u]],
        v: [p.domain.min[v], p.domain.max[v]],
    };
    let area = rect.intersect(&whole).area();
    let mut t = vec![0.0; 3 * p.boundary.len()];
    let mut sampled = [0.0; 3];
    let overlaps = patch_overlaps(p, face, &rect);
    for &(j, overlap) in &overlaps {
        let a = p.boundary[j as usize];
        let cell = face_cell(p, a, face)
            .expect("overlapping cells are on the face")
            .area();
        let frac = overlap / cell;
        for i in 0..3 {
            t[3 * j as usize + i] = traction[i] * frac;
            sampled[i] += t[3 * j as usize + i] * cell;
        }
    }
    let exact = [traction[0] * area, traction[1] * area, traction[2] * area];
    (t, exact, sampled, overlaps.len())
}

/// The forcing terms of a scene (loads, then body forces, then point sources) and a report
/// per traction load.
pub fn forcing(
    spec: &SceneSpec,
    p: &Particles,
    ops: &RunOperators,
    local: &LocalContext,
    base_dir: &Path,
) -> Result<(Vec<ForcingTerm>, Vec<LoadReport>), RunError> {
    let rho = densities(spec, p)?;
    let heterogeneous = spec.is_heterogeneous();
    // A body force's entries are divided by ρ before the reciprocal mass in a homogeneous
    // scene (as ever), after it in a heterogeneous one.
    let body_rho = |a: usize| if heterogeneous { 1.0 } else { rho[a] };
    // Each entry's particle's density (entries are dofs 3a + i).
    let per_mass = |k: usize, v: f64| v / rho[k / 3];
    let formulation = spm_assembly::formulation::formulation(spec.formulation.variant);
    let n = p.len();
    let mut terms = Vec::new();
    let mut reports = Vec::new();
    for (l, load) in spec.loads.iter().enumerate() {
        let LoadSpec::Traction { time, .. } = load;
        let time = TimeFunction::from_spec(time, base_dir, &format!("loads[{l}].time"))?;
        let (t, exact, sampled, points) = sample_traction(p, load);
        // The paper's columns of B of the sampled points, or galerkin's ∫ ψ_I T dS over the
        // rectangle itself (docs/galerkin.md).
        let (face, rect, traction) = load_rect(load);
        let y = formulation.traction_forcing(
            local,
            p,
            &TractionLoad {
                sampled: &t,
                face,
                rect: &rect,
                traction: Vec3::from(traction),
            },
        )?;
        // Σ_a V_a y_a over some particles.
        let resultant = |points: &mut dyn Iterator<Item = usize>| {
            let mut r = [0.0; 3];
            for a in points {
                for i in 0..3 {
                    r[i] += ops.weights.volume[a] * y[3 * a + i];
                }
            }
            r
        };
        let applied = resultant(&mut (0..n));
        let on_prescribed = resultant(&mut ops.prescribed.iter().flatten().copied());
        let entries = y
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(k, v)| (k as u32, per_mass(k, *v)))
            .collect();
        terms.push(ForcingTerm { time, entries });
        reports.push(LoadReport {
            resultant_exact: exact,
            resultant_sampled: sampled,
            resultant_applied: applied,
            resultant_on_prescribed: on_prescribed,
            points,
        });
    }
    for (k, b) in spec.body_forces.iter().enumerate() {
        let time = TimeFunction::from_spec(&b.time, base_dir, &format!("body_forces[{k}].time"))?;
        let lo = b.min.map(Vec3::from).unwrap_or(p.domain.min);
        let hi = b.max.map(Vec3::from).unwrap_or(p.domain.max);
        let tol = 1e-9 * p.domain.size().norm();
        let mut entries = Vec::new();
        for (a, x) in p.positions.iter().enumerate() {
            if (0..3).all(|i| x[i] >= lo[i] - tol && x[i] <= hi[i] + tol) {
                for i in 0..3 {
                    if b.force[i] != 0.0 {
                        entries.push(((3 * a + i) as u32, b.force[i] / body_rho(a)));
                    }
                }
            }
        }
        // galerkin's reciprocal mass multiplies every forcing (docs/galerkin.md); with a
        // varying density it is ρ^{1/2} R ρ^{-1/2} on the force per volume, then 1/ρ.
        let entries = formulation.body_force_entries(local, entries);
        let entries = if heterogeneous {
            entries
                .into_iter()
                .map(|(k, v)| (k, per_mass(k as usize, v)))
                .collect()
        } else {
            entries
        };
        terms.push(ForcingTerm { time, entries });
    }
    for (k, src) in spec.sources.iter().enumerate() {
        let time = TimeFunction::from_spec(src.time(), base_dir, &format!("sources[{k}].time"))?;
        let source = spm_assembly::galerkin::PointSource {
            position: Vec3::from(src.position()),
            force: match src {
                SourceSpec::Force { force, .. } => Some(Vec3::from(*force)),
                SourceSpec::MomentTensor { .. } => None,
            },
            moment: src.moment(),
        };
        let entries = formulation
            .point_source_forcing(local, &source)?
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(k, v)| (k as u32, per_mass(k, *v)))
            .collect();
        terms.push(ForcingTerm { time, entries });
    }
    Ok((terms, reports))
}

/// The density of every particle: its cell's mean in a heterogeneous scene
/// ([`spm_assembly::galerkin::cell_densities`], the ρ_I of its mass ρ_I V_I), else the
/// material's.
pub fn densities(spec: &SceneSpec, p: &Particles) -> Result<Vec<f64>, RunError> {
    let field = spec.material_field()?;
    Ok(spm_assembly::galerkin::cell_densities(p, &field)
        .unwrap_or_else(|| vec![field.background.rho; p.len()]))
}
