//! `spm export`: every operator of a geometry in Matrix Market and scipy `.npz`, and the
//! particle table as CSV.

use crate::matrix_market::write_matrix_market;
use crate::npz::{block_csr_arrays, component_csr_arrays, write_csr_npz, write_npy_f64};
use spm_assembly::{OperatorSet, RunOperators, Weights};
use spm_core::ComponentOperator;
use spm_scene::Particles;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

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
    // scipy .npz twins of every matrix.
    for (name, m) in [
        ("K", &ops.stiffness),
        ("Gamma", &ops.boundary),
        ("L", &ops.system),
    ] {
        let (indptr, indices, data) = block_csr_arrays(m);
        let path = dir.join(format!("{name}.npz"));
        write_csr_npz(&path, (3 * n, 3 * n), &indptr, &indices, &data)?;
        files.push(path);
    }
    let mut comps = vec![("B", &ops.traction)];
    if let Some(f) = &ops.filter {
        comps.push(("filter", f));
    }
    if let Some(d) = &ops.deconvolution {
        comps.push(("deconvolution", d));
    }
    for (name, m) in comps {
        let (shape, indptr, indices, data) = component_csr_arrays(m);
        let path = dir.join(format!("{name}.npz"));
        write_csr_npz(&path, shape, &indptr, &indices, &data)?;
        files.push(path);
    }
    let path = dir.join("points.csv");
    write_points(&path, p, &ops.weights)?;
    files.push(path);
    Ok(files)
}

/// Writes a geometry's run operators (as held by the operator store) into `dir`: `L` and
/// `filter` as `.mtx` and `.npz`, `dashpot.npy` (3N, per unit mass), `points.csv`.
pub fn export_run_operators(
    dir: &Path,
    p: &Particles,
    ops: &RunOperators,
    scene_toml: &str,
) -> io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let comment = |what: &str| {
        format!(
            "spm {} — {what}\nscene:\n{scene_toml}",
            env!("CARGO_PKG_VERSION")
        )
    };
    let n = p.len();
    let path = dir.join("L.mtx");
    write_matrix_market(
        &path,
        3 * n,
        3 * n,
        ops.system.nnz(),
        &comment("system operator L = α(K·V + Γ·A) (eqs. 23, 28-29): ρ ü = L u + B T + f"),
        ops.system.triplets(),
    )?;
    files.push(path);
    let (indptr, indices, data) = block_csr_arrays(&ops.system);
    let path = dir.join("L.npz");
    write_csr_npz(&path, (3 * n, 3 * n), &indptr, &indices, &data)?;
    files.push(path);
    if let Some(f) = &ops.filter {
        let (shape, indptr, indices, data) = component_csr_arrays(f);
        let path = dir.join("filter.npz");
        write_csr_npz(&path, shape, &indptr, &indices, &data)?;
        files.push(path);
        let path = dir.join("filter.mtx");
        let triplets: Vec<(usize, usize, f64)> = (0..shape.0)
            .flat_map(|r| {
                let (s, e) = (indptr[r] as usize, indptr[r + 1] as usize);
                (s..e).map(move |q| (r, q))
            })
            .map(|(r, q)| (r, indices[q] as usize, data[q]))
            .collect();
        write_matrix_market(
            &path,
            shape.0,
            shape.1,
            triplets.len(),
            &comment("filter Φ = (1 - α_f) I + α_f N (eq. 35)"),
            triplets.into_iter(),
        )?;
        files.push(path);
    }
    if let Some(c) = &ops.dashpot {
        let path = dir.join("dashpot.npy");
        write_npy_f64(&path, &[c.len()], c)?;
        files.push(path);
    }
    let path = dir.join("points.csv");
    write_points(&path, p, &ops.weights)?;
    files.push(path);
    Ok(files)
}

/// `points.csv`: one row per particle with its weights and facets.
pub fn write_points(path: &Path, p: &Particles, w_: &Weights) -> io::Result<()> {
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
