//! Folding the operators of an unfolded scene (real + mirror particles, see
//! `spm_scene::symmetry`) onto the real particles: the column of a mirror particle g adds
//! to its source s as `block · diag(sign_g)`, since u_g = sign_g ⊙ u_s.

use crate::discretization::AssemblyError;
use spm_core::{BlockCsr, DiagCsr, Mat3, ScalarCsr};
use spm_scene::symmetry::{unfold, Unfolded};
use spm_scene::{Particles, SceneSpec};

/// Sums the entries of one row that share a column, in their original order (so the
/// result is deterministic), returning strictly increasing columns.
fn merge(mut row: Vec<(u32, Mat3)>) -> Vec<(u32, Mat3)> {
    row.sort_by_key(|e| e.0);
    let mut out: Vec<(u32, Mat3)> = Vec::with_capacity(row.len());
    for (c, m) in row {
        match out.last_mut() {
            Some(last) if last.0 == c => last.1 += m,
            _ => out.push((c, m)),
        }
    }
    out
}

fn diag(s: &[f64; 3]) -> Mat3 {
    Mat3::from_diagonal(&spm_core::Vec3::new(s[0], s[1], s[2]))
}

/// Folds a 3N_u × 3N_u block operator to 3N × 3N (rows of the real particles).
pub fn fold_block(m: &BlockCsr, u: &Unfolded) -> BlockCsr {
    let rows = (0..u.n_real)
        .map(|a| {
            merge(
                m.row(a)
                    .map(|(b, blk)| (u.source[b], blk * diag(&u.sign[b])))
                    .collect(),
            )
        })
        .collect();
    BlockCsr::from_rows(u.n_real, rows)
}

fn merge3(mut row: Vec<(u32, [f64; 3])>) -> Vec<(u32, [f64; 3])> {
    row.sort_by_key(|e| e.0);
    let mut out: Vec<(u32, [f64; 3])> = Vec::with_capacity(row.len());
    for (c, v) in row {
        match out.last_mut() {
            Some(last) if last.0 == c => {
                for i in 0..3 {
                    last.1[i] += v[i];
                }
            }
            _ => out.push((c, v)),
        }
    }
    out
}

fn signed(s: &[f64; 3], v: f64) -> [f64; 3] {
    [s[0] * v, s[1] * v, s[2] * v]
}

/// Folds a scalar N_u × N_u operator (acting on each component) to per-component values,
/// N × N.
pub fn fold_scalar(m: &ScalarCsr, u: &Unfolded) -> DiagCsr {
    let rows = (0..u.n_real)
        .map(|a| {
            merge3(
                m.row(a)
                    .map(|(b, v)| (u.source[b], signed(&u.sign[b], v)))
                    .collect(),
            )
        })
        .collect();
    DiagCsr::from_rows(u.n_real, rows)
}

/// Folds the traction trace (N_u × N_u,boundary) to N × N_boundary of the real particles.
pub fn fold_traction(m: &ScalarCsr, u: &Unfolded, real: &Particles) -> DiagCsr {
    let rows = (0..u.n_real)
        .map(|a| {
            merge3(
                m.row(a)
                    .map(|(j, v)| {
                        let b = u.particles.boundary[j];
                        let s = u.source[b] as usize;
                        let col = real.boundary_index[s]
                            .expect("a mirror of a boundary point images a boundary point");
                        (col, signed(&u.sign[b], v))
                    })
                    .collect(),
            )
        })
        .collect();
    DiagCsr::from_rows(real.boundary.len(), rows)
}

/// The particle set operators are evaluated on: the scene's, or its unfolded set when the
/// scene has mirror faces.
pub(crate) fn evaluation_set(
    spec: &SceneSpec,
    particles: &Particles,
    radius: f64,
) -> Result<Option<Unfolded>, AssemblyError> {
    let planes = spm_scene::symmetry::planes(&particles.domain, &spec.boundary)?;
    Ok(if planes.is_empty() {
        None
    } else {
        Some(unfold(particles, &spec.boundary, radius)?)
    })
}
