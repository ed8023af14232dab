//! The mass of `galerkin`: the weights a run stores (cell volumes, the lumped mass over ρ),
//! and the reciprocal mass R = I − γ dx² V⁻¹ D that sharpens it.

use super::cells::Cells;
use crate::kernel::Kernel;
use crate::weights::Weights;
use spm_core::Par;
use spm_scene::Particles;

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
    /// The components each particle has (1) or not (0: on a mirror plane,
    /// crate::galerkin::mirror); `None`: all.
    mask: Option<Vec<[f64; 3]>>,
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
        Self { rows, mask: None }
    }

    /// The factor of a scene with mirror faces: the mass's solve restricted to the
    /// components the particles have ([`Mirrors::mask`](super::Mirrors::mask)), so that the
    /// mass is V P_ff⁻¹ V over the free components f, the one the run steps with.
    pub fn with_mirrors(mut self, p: &Particles, mirrors: &super::Mirrors) -> Self {
        if !mirrors.is_empty() {
            self.mask = Some(
                (0..p.len())
                    .map(|a| mirrors.mask(p, p.lattice_index(a)))
                    .collect(),
            );
        }
        self
    }

    fn masked(&self, mut y: Vec<f64>) -> Vec<f64> {
        if let Some(m) = &self.mask {
            for (k, v) in y.iter_mut().enumerate() {
                *v *= m[k / 3][k % 3];
            }
        }
        y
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
    /// iterations reach the relative residual 1e-14; serial, deterministic); with mirror
    /// faces P_ff⁻¹ b_f over the components the particles have, 0 on the others.
    pub fn mass_solve(&self, vol: &[f64], b: &[f64]) -> Vec<f64> {
        spm_core::cg::conjugate_gradients(
            self.masked(b.to_vec()),
            1e-28,
            500,
            Par::Seq,
            |d, out| out.copy_from_slice(&self.masked(self.mass_apply(vol, d))),
        )
    }

    /// P = V ⊙ R = V − γ dx² D (the same for the three components) in compressed rows, and
    /// the components each particle has on mirror planes (`None`: all), for solvers other
    /// than [`Reciprocal::mass_solve`] (the critical step's Lanczos).
    pub fn p_matrix(&self, vol: &[f64]) -> (spm_core::ScalarCsr, Option<&[[f64; 3]]>) {
        let rows = self
            .rows
            .iter()
            .enumerate()
            .map(|(a, row)| {
                let mut r: Vec<(u32, f64)> = row.iter().map(|&(b, w)| (b, vol[a] * w)).collect();
                match r.iter_mut().find(|e| e.0 as usize == a) {
                    Some(e) => e.1 += vol[a],
                    None => {
                        r.push((a as u32, vol[a]));
                        r.sort_by_key(|e| e.0);
                    }
                }
                r
            })
            .collect();
        (
            spm_core::ScalarCsr::from_rows(self.rows.len(), rows),
            self.mask.as_deref(),
        )
    }

    /// Row `a` of −γ dx² V⁻¹ D (the off-identity part of R), increasing columns; empty for
    /// a particle that keeps its lumped mass (then row a of R L is row a of L).
    pub(crate) fn row(&self, a: usize) -> &[(u32, f64)] {
        &self.rows[a]
    }
}

/// The particles on a face with dashpots (transmitting, or an absorbing layer's outer
/// face).
pub fn transmitting_points(p: &Particles, faces: &spm_scene::spec::BoundarySection) -> Vec<bool> {
    let mut fixed = vec![false; p.len()];
    for &a in &p.boundary {
        fixed[a] = p.facets_of(a).iter().any(|f| faces.has_dashpots(f.face));
    }
    fixed
}

/// The particles that keep their lumped mass under the reciprocal mass: those with
/// dashpots ([`transmitting_points`]) and those the absorbing layers damp, so that the mass
/// is diagonal wherever the diagonal damping acts.
pub fn lumped_points(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
) -> Result<Vec<bool>, spm_scene::SceneError> {
    let mut fixed = transmitting_points(p, &spec.boundary);
    if let Some(d) = spec.layer_damping(p)? {
        for (f, d) in fixed.iter_mut().zip(d) {
            *f |= d > 0.0;
        }
    }
    Ok(fixed)
}
