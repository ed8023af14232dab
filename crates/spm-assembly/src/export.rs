//! Operators in Matrix Market (`scipy.io.mmread` reads them) and the particle table as CSV.

use crate::OperatorSet;
use spm_core::ComponentOperator;
use spm_scene::Particles;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `(row, col, value)` triplets (0-based) as a Matrix Market coordinate real general
/// file (1-based). Values are printed in Rust's shortest round-trip form, so reading them
/// back gives the same f64 bits.
pub fn write_matrix_market(
    path: &Path,
    nrows: usize,
    ncols: usize,
    nnz: usize,
    comment: &str,
    triplets: impl Iterator<Item = (usize, usize, f64)>,
) -> io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    writeln!(w, "%%MatrixMarket matrix coordinate real general")?;
    for line in comment.lines() {
        writeln!(w, "% {line}")?;
    }
    writeln!(w, "{nrows} {ncols} {nnz}")?;
    let mut count = 0;
    for (r, c, v) in triplets {
        writeln!(w, "{} {} {:e}", r + 1, c + 1, v)?;
        count += 1;
    }
    debug_assert_eq!(count, nnz);
    w.flush()
}

/// Writes every operator of `ops` and `points.csv` into `dir` (created if missing) and
/// returns the files written. Row/column order: unknown 3a + i, particles in lattice order
/// (x fastest); B's columns are the boundary points in the order of `points.csv`'s
/// `boundary_index` column.
pub fn export_operators(
    dir: &Path,
    p: &Particles,
    ops: &OperatorSet,
    scene_toml: &str,
) -> io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let scene_comment = |what: &str| {
        format!(
            "spm {} — {what}\nscene:\n{scene_toml}",
            env!("CARGO_PKG_VERSION")
        )
    };
    let n = p.len();
    let blocks = [
        (
            "K.mtx",
            &ops.stiffness,
            "stiffness term K·V (eq. 21); entry (3a+i, 3b+k) = K_ik(x_a - x_b) V_b",
        ),
        (
            "Gamma.mtx",
            &ops.boundary,
            "boundary term Γ·A (eq. 22); entry (3a+i, 3b+k) = Σ_f share_f Γ_ik(x_a - x_b; n_f) A_b",
        ),
        (
            "L.mtx",
            &ops.system,
            "system operator L = α(K·V + Γ·A) (eqs. 23, 28-29): ρ ü = L u + B T + f",
        ),
    ];
    for (name, m, what) in blocks {
        let path = dir.join(name);
        write_matrix_market(
            &path,
            3 * n,
            3 * n,
            m.nnz(),
            &scene_comment(what),
            m.triplets(),
        )?;
        files.push(path);
    }
    let mut scalars = vec![(
        "B.mtx",
        &ops.traction,
        "traction trace B (eq. 19), N x N_boundary, applied to each traction component",
    )];
    if let Some(f) = &ops.filter {
        scalars.push((
            "filter.mtx",
            f,
            "filter Φ = (1 - α_f) I + α_f N (eq. 35), N x N",
        ));
    }
    if let Some(d) = &ops.deconvolution {
        scalars.push(("deconvolution.mtx", d, "de-convolution D (eq. 38), N x N"));
    }
    for (name, m, what) in scalars {
        let path = dir.join(name);
        match m {
            ComponentOperator::Scalar(m) => write_matrix_market(
                &path,
                m.nrows(),
                m.ncols(),
                m.nnz(),
                &scene_comment(what),
                m.triplets(),
            )?,
            // Per component (symmetry planes folded in): the 3N x 3M matrix of its diagonal
            // blocks.
            ComponentOperator::Diagonal(m) => write_matrix_market(
                &path,
                3 * m.nrows(),
                3 * m.ncols(),
                m.triplets().count(),
                &scene_comment(&format!("{what}; per component, 3x3 diagonal blocks")),
                m.triplets(),
            )?,
        }
        files.push(path);
    }
    let path = dir.join("points.csv");
    write_points(&path, p, ops)?;
    files.push(path);
    Ok(files)
}

/// `points.csv`: one row per particle with its weights and facets.
pub fn write_points(path: &Path, p: &Particles, ops: &OperatorSet) -> io::Result<()> {
    let w_ = &ops.weights;
    let mut w = BufWriter::new(File::create(path)?);
    write!(
        w,
        "index,x,y,z,V,A,alpha,FV,FA,boundary,boundary_index,facets"
    )?;
    for f in 1..=3 {
        write!(w, ",n{f}x,n{f}y,n{f}z")?;
    }
    writeln!(w)?;
    for a in 0..p.len() {
        let x = p.positions[a];
        let bi = p.boundary_index[a].map(|j| j as i64).unwrap_or(-1);
        let facets = p.facets_of(a);
        write!(
            w,
            "{a},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{bi},{}",
            x.x,
            x.y,
            x.z,
            w_.volume[a],
            w_.area[a],
            w_.alpha[a],
            w_.fv[a],
            w_.fa[a],
            u8::from(bi >= 0),
            facets.len()
        )?;
        for k in 0..3 {
            let n = facets.get(k).map(|f| f.normal).unwrap_or_default();
            write!(w, ",{},{},{}", n.x, n.y, n.z)?;
        }
        writeln!(w)?;
    }
    w.flush()
}
