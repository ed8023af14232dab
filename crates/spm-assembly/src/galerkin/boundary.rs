//! The boundary of `galerkin`: the nodal dashpots of transmitting faces, the forcing of a
//! traction over a rectangle of a face, and the traction trace `spm export` writes.

use super::cells::Cells;
use super::shape::Rk;
use super::shape::{shape_error, ShapeFunctions};
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use spm_core::{ComponentOperator, ScalarCsr, Vec3};
use spm_scene::spec::MaterialField;
use spm_scene::surface::FaceRect;
use spm_scene::{Face, Particles};

/// The dashpots of transmitting faces per unit mass, 3N values: for a particle on a
/// transmitting face f, c_{3I+i} += (A_If / V_I)(c_p n_i² + c_s (1 − n_i²)) with A_If its cell's
/// area on f: the lumped (nodal) boundary integral of the Lysmer–Kuhlemeyer dashpot traction
/// −ρ(c_p v_n n + c_s v_t) (eqs. 31–34). Non-negative: they only remove energy.
///
/// In a heterogeneous field each particle's wave speeds are those of its cell's mean
/// material ([`MaterialField::cell_average`]).
pub fn dashpots(
    p: &Particles,
    faces: &spm_scene::spec::BoundarySection,
    field: &MaterialField,
) -> Vec<f64> {
    let cells = Cells::of(p, 1);
    let vol = cells.volumes();
    let uniform = (field.background.c_p(), field.background.c_s());
    let mut c = vec![0.0; 3 * p.len()];
    for &a in &p.boundary {
        let idx = p.lattice_index(a);
        let (cp, cs) = if field.is_homogeneous() {
            uniform
        } else {
            let (lo, hi) = cells.cell_box(idx);
            let m = field.cell_average(lo, hi);
            (m.c_p(), m.c_s())
        };
        for f in p.facets_of(a) {
            if !faces.has_dashpots(f.face) {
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
    let cells = Cells::mirrored(p, rk.split, &rk.mirrors);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk)?;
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
            sf.eval3(&x, &mut buf)
                .map_err(|m| shape_error(h / p.dx(), m))?;
            for &(i, psi) in &buf {
                for k in 0..3 {
                    y[3 * i as usize + k] += area * psi[k] * t[k];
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

/// The traction trace of tractions given per boundary point as cell averages (the sampling
/// of `spm_run::forcing`): column j (boundary point b) is (1/V_I) ∫ ψ_I dS over all of b's
/// cell faces on ∂Ω, with the one-point rule per boundary sub-cell face. N × N_boundary. A
/// run integrates each load over its own rectangle instead ([`traction_forcing`]); this is
/// the operator `spm export --full` writes. Per component with mirror faces (the folded
/// ψ̃_I^c; no column on a mirror face, whose traction does no work), else one value for the
/// three.
pub fn traction_trace(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rk: Rk,
    faces: &spm_scene::spec::BoundarySection,
) -> Result<ComponentOperator, AssemblyError> {
    let cells = Cells::mirrored(p, rk.split, &rk.mirrors);
    let volume = cells.volumes();
    let sf = ShapeFunctions::new(p, kernel, h, &volume, rk)?;
    let e = &cells.sub_edges;
    // Columns accumulated per row: rows[I] = [(j, value)].
    let mut rows: Vec<std::collections::BTreeMap<u32, [f64; 3]>> =
        vec![Default::default(); p.len()];
    let mut buf = Vec::new();
    for (j, &b) in p.boundary.iter().enumerate() {
        let idx = p.lattice_index(b);
        for f in p.facets_of(b) {
            if spm_scene::symmetry::image_sign(f.face, faces.of(f.face)).is_some() {
                continue;
            }
            let a = f.face.axis();
            let (u, v) = spm_scene::surface::tangential_axes(f.face);
            for su in cells.subcells_of(u, idx[u]) {
                for sv in cells.subcells_of(v, idx[v]) {
                    let area = (e[u][su + 1] - e[u][su]) * (e[v][sv + 1] - e[v][sv]);
                    let mut x = Vec3::zeros();
                    x[a] = p.domain.face_coordinate(f.face);
                    x[u] = 0.5 * (e[u][su] + e[u][su + 1]);
                    x[v] = 0.5 * (e[v][sv] + e[v][sv + 1]);
                    sf.eval3(&x, &mut buf)
                        .map_err(|m| shape_error(h / p.dx(), m))?;
                    for &(i, psi) in &buf {
                        let e = rows[i as usize].entry(j as u32).or_insert([0.0; 3]);
                        for k in 0..3 {
                            e[k] += area * psi[k] / volume[i as usize];
                        }
                    }
                }
            }
        }
    }
    let rows: Vec<Vec<(u32, [f64; 3])>> =
        rows.into_iter().map(|r| r.into_iter().collect()).collect();
    Ok(if rk.mirrors.is_empty() {
        ComponentOperator::Scalar(ScalarCsr::from_rows(
            p.boundary.len(),
            rows.into_iter()
                .map(|r| r.into_iter().map(|(j, w)| (j, w[0])).collect())
                .collect(),
        ))
    } else {
        ComponentOperator::Diagonal(spm_core::DiagCsr::from_rows(p.boundary.len(), rows))
    })
}
