//! What a load case adds to the stored [`RunOperators`](crate::RunOperators), computed from
//! the stored weights on demand: the columns of the traction trace B of its loaded points,
//! the rows of the de-convolution D of its receivers and the eq. (30) factors of its
//! prescribed displacements. [`LocalContext`] computes exactly those from the weights and a
//! neighbour search of the rows involved, with the same functions and the same summation
//! order as a full assembly; and, for `galerkin`, the loads' integrals over their
//! rectangles, the receivers' interpolation rows and the reciprocal mass.

use crate::boundary::symmetry as sym;
use crate::boundary::symmetry::evaluation_set;
use crate::boundary::{self as bc};
use crate::discretization::{AssemblyError, Discretization};
use crate::kernel::{kernel_of, Kernel};
use crate::paper::deconvolution;
use crate::run_operators::RunOperators;
use crate::weights::Weights;
use spm_core::{ComponentOperator, Par};
use spm_scene::spec::{DeconvolutionMethod, SceneSpec, Traction};
use spm_scene::symmetry::Unfolded;
use spm_scene::{Face, Neighbors, Particles};
use std::collections::{BTreeMap, BTreeSet};

/// The scene's evaluation set with the stored weights, for the parts of a load case.
pub struct LocalContext {
    set: Particles,
    unfolded: Option<Unfolded>,
    /// Images of each real particle in the evaluation set (itself first), increasing.
    images: Vec<Vec<u32>>,
    weights: Weights,
    kernel: Box<dyn Kernel>,
    h: f64,
    spec: SceneSpec,
    n_real: usize,
    par: Par,
    /// √ρ_I of each particle of a heterogeneous scene (the symmetric reciprocal mass).
    sqrt_density: Option<Vec<f64>>,
}

impl LocalContext {
    /// From the scene, its particles and its run operators (stored or fresh).
    pub fn new(
        spec: &SceneSpec,
        particles: &Particles,
        ops: &RunOperators,
        par: Par,
    ) -> Result<Self, AssemblyError> {
        let kernel = kernel_of(spec.kernel.kind);
        // galerkin folds its shape functions across mirror faces on the real lattice.
        let u = if spec.formulation.variant.has_shape_functions() {
            None
        } else {
            evaluation_set(spec, particles, kernel.support() * ops.h)?
        };
        let n = particles.len();
        let (set, weights) = match &u {
            None => (particles.clone(), ops.weights.clone()),
            Some(u) => (u.particles.clone(), ops.weights.expanded(&u.source)),
        };
        let mut images: Vec<Vec<u32>> = (0..n as u32).map(|a| vec![a]).collect();
        if let Some(u) = &u {
            for g in n..u.source.len() {
                images[u.source[g] as usize].push(g as u32);
            }
        }
        let sqrt_density = crate::galerkin::cell_densities(&set, &spec.material_field()?)
            .map(|rho| rho.iter().map(|r| r.sqrt()).collect());
        Ok(Self {
            sqrt_density,
            set,
            unfolded: u,
            images,
            weights,
            kernel,
            h: ops.h,
            spec: spec.clone(),
            n_real: n,
            par,
        })
    }

    /// Number of (real) particles N.
    pub fn particles(&self) -> usize {
        self.n_real
    }

    fn neighbors(&self, rows: &[usize]) -> Neighbors {
        Neighbors::build_rows(
            &self.set.positions,
            self.kernel.support() * self.h,
            rows,
            self.par,
        )
    }

    fn disc<'a>(&'a self, nb: &'a Neighbors) -> Discretization<'a> {
        Discretization {
            particles: &self.set,
            neighbors: nb,
            kernel: self.kernel.as_ref(),
            h: self.h,
            material: self.spec.material().expect("a validated scene"),
            formulation: self.spec.formulation,
        }
    }

    /// (B ⊗ I₃) T for tractions `t` (3 per real boundary point, `Particles::boundary`
    /// order), 3N values: the columns of B of the loaded points only (eq. 19, with the
    /// scene's `traction` option; mirror images folded in).
    pub fn traction_forcing(&self, real: &Particles, t: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; 3 * self.n_real];
        let loaded: Vec<usize> = (0..real.boundary.len())
            .filter(|&j| t[3 * j..3 * j + 3].iter().any(|&x| x != 0.0))
            .collect();
        match self.spec.formulation.traction {
            Traction::Lumped => {
                // B_{a, j(a)} = α_a Σ_{b∈∂Ω} W_ab A_b: the lumped weight of the point itself.
                let rows: Vec<usize> = loaded.iter().map(|&j| real.boundary[j]).collect();
                let nb = self.neighbors(&rows);
                let d = self.disc(&nb);
                for (&j, &a) in loaded.iter().zip(&rows) {
                    let w = bc::lumped_weight_of(&d, &self.weights, a);
                    for i in 0..3 {
                        y[3 * a + i] = w * t[3 * j + i];
                    }
                }
            }
            Traction::Consistent => {
                // Column j(b): B_{a, j(b)} = α_a W_ab A_b over the rows a near b, summed over
                // b's mirror images g (component signs), then times T_b, columns in order.
                let mut targets = Vec::new();
                for &j in &loaded {
                    for &g in &self.images[real.boundary[j]] {
                        if self.set.boundary_index[g as usize].is_some() {
                            targets.push(g as usize);
                        }
                    }
                }
                let nb = self.neighbors(&targets);
                let p = &self.set;
                let w = &self.weights;
                for &j in &loaded {
                    let b = real.boundary[j];
                    let mut coef: std::collections::BTreeMap<usize, [f64; 3]> = Default::default();
                    for &g in &self.images[b] {
                        let g = g as usize;
                        if p.boundary_index[g].is_none() {
                            continue;
                        }
                        let sign = self.unfolded.as_ref().map_or([1.0; 3], |u| u.sign[g]);
                        for &a in nb.of(g) {
                            let a = a as usize;
                            if a >= self.n_real {
                                continue;
                            }
                            let v = w.alpha[a]
                                * (self
                                    .kernel
                                    .value(&(p.positions[a] - p.positions[g]), self.h)
                                    * w.area[g]);
                            let e = coef.entry(a).or_insert([0.0; 3]);
                            for i in 0..3 {
                                e[i] += sign[i] * v;
                            }
                        }
                    }
                    for (a, c) in coef {
                        for i in 0..3 {
                            y[3 * a + i] += c[i] * t[3 * j + i];
                        }
                    }
                }
            }
        }
        y
    }

    /// The receiver rows of `galerkin` at given points, one per point: ψ̃_I^c(x) for the
    /// particles I whose support (or an image's) holds x, per component.
    pub fn interpolation_at(
        &self,
        points: &[spm_core::Vec3],
    ) -> Result<Vec<crate::galerkin::InterpolationRow>, AssemblyError> {
        crate::galerkin::interpolation_at(
            &self.set,
            self.kernel.as_ref(),
            self.h,
            points,
            crate::galerkin::Rk::of(&self.spec),
        )
    }

    /// Whether `galerkin` must change a forcing given per particle: by the reciprocal-mass
    /// factor (`formulation.reciprocal_mass > 0`) or the mirror faces' removed components.
    pub(crate) fn galerkin_changes_forcing(&self) -> bool {
        self.spec.formulation.reciprocal_mass > 0.0 || self.spec.boundary.any_mirror()
    }

    /// `galerkin`: the reciprocal-mass factor R applied to a forcing (3N; the identity when
    /// `formulation.reciprocal_mass = 0`), then, with mirror faces, the components particles
    /// on a mirror plane do not have set to zero (crate::galerkin::mirror).
    ///
    /// With a varying density ρ_I the factor is ρ^{1/2} R ρ^{-1/2}, so that the run's
    /// division by ρ_I gives the symmetric ρ^{-1/2} R ρ^{-1/2} of L
    /// ([`crate::galerkin::assemble_in`]).
    pub fn galerkin_reciprocal(&self, y: Vec<f64>) -> Vec<f64> {
        let gamma = self.spec.formulation.reciprocal_mass;
        if gamma == 0.0 {
            return self.galerkin_mask(y);
        }
        let fixed = crate::galerkin::lumped_points(&self.spec, &self.set)
            .expect("the scene of a local context is validated");
        let r = crate::galerkin::Reciprocal::new(&self.set, gamma, &fixed);
        let y = match &self.sqrt_density {
            None => r.apply(&y),
            Some(q) => {
                let scaled: Vec<f64> = y.iter().enumerate().map(|(k, v)| v / q[k / 3]).collect();
                r.apply(&scaled)
                    .into_iter()
                    .enumerate()
                    .map(|(k, v)| v * q[k / 3])
                    .collect()
            }
        };
        self.galerkin_mask(y)
    }

    /// `galerkin` with mirror faces: the components of a forcing that particles on a mirror
    /// plane do not have set to zero (crate::galerkin::mirror: R fills them in, and a body
    /// force given per particle may hold them).
    fn galerkin_mask(&self, mut y: Vec<f64>) -> Vec<f64> {
        let m = crate::galerkin::Mirrors::of(&self.spec.boundary);
        if !m.is_empty() {
            for (a, chunk) in y.chunks_mut(3).enumerate() {
                let keep = m.mask(&self.set, self.set.lattice_index(a));
                for c in 0..3 {
                    chunk[c] *= keep[c];
                }
            }
        }
        y
    }

    /// `galerkin`: the forcing per unit volume (3N) of traction `t` on the part `rect` of
    /// `face`, (1/V_I) ∫ ψ_I T dS ([`crate::galerkin::traction_forcing`]), times the
    /// reciprocal-mass factor.
    pub fn galerkin_traction(
        &self,
        face: Face,
        rect: &spm_scene::surface::FaceRect,
        t: spm_core::Vec3,
    ) -> Result<Vec<f64>, AssemblyError> {
        crate::galerkin::traction_forcing(
            &self.set,
            self.kernel.as_ref(),
            self.h,
            face,
            rect,
            &|_| t,
            crate::galerkin::Rk::of(&self.spec),
        )
        .map(|y| self.galerkin_reciprocal(y))
    }

    /// `galerkin`: the forcing per unit volume (3N) of a point source,
    /// ([`crate::galerkin::point_source_forcing`]), times the reciprocal-mass factor.
    pub fn galerkin_point_source(
        &self,
        source: &crate::galerkin::PointSource,
    ) -> Result<Vec<f64>, AssemblyError> {
        crate::galerkin::point_source_forcing(
            &self.set,
            self.kernel.as_ref(),
            self.h,
            crate::galerkin::Rk::of(&self.spec),
            source,
        )
        .map(|y| self.galerkin_reciprocal(y))
    }

    /// The paper's forcing per unit volume (3N) of a point source: its body force smoothed
    /// by the kernel ([`crate::paper::source::point_source_forcing`]; no mirror faces).
    pub fn paper_point_source(
        &self,
        source: &crate::galerkin::PointSource,
    ) -> Result<Vec<f64>, AssemblyError> {
        crate::paper::source::point_source_forcing(
            &self.set,
            &self.weights,
            self.kernel.as_ref(),
            self.h,
            source,
        )
    }

    /// The rows of D (eq. 38) of the particles `rows` (other rows empty), N × N.
    pub fn deconvolution_rows(&self, rows: &[usize]) -> ComponentOperator {
        let nb = self.neighbors(rows);
        let d = self.disc(&nb);
        let m = deconvolution::deconvolution(&d, &self.weights, Some(rows), self.par);
        match &self.unfolded {
            None => ComponentOperator::Scalar(m),
            Some(u) => ComponentOperator::Diagonal(sym::fold_scalar(&m, u)),
        }
    }

    /// The receiver rows of `iterations` sweeps of eq. (38) (Jacobi for S u = ū) or of
    /// Van Cittert's iteration, N × N with rows `rows` only.
    ///
    /// With D the rows of eq. (38), S_aa = 1/D_aa and S_ab = −D_ab/D_aa (b ≠ a). Jacobi from
    /// u⁰ = ū, u^{j+1} = D_d ū + J u^j (D_d = diag D, J = D − D_d), gives
    /// u^k = (Σ_{j<k} J^j D_d + J^k) ū; Van Cittert gives u^k = Σ_{j≤k} (I − S)^j ū. A
    /// receiver's row is built as row vectors e_rᵀJ^j (or e_rᵀ(I − S)^j), which need the rows
    /// of D of the particles within k − 1 supports of the receiver only. Row vectors are
    /// ordered maps, so every sum runs in a fixed order (bit-identical for any thread count).
    /// One sweep of eq. (38) is exactly [`Self::deconvolution_rows`].
    pub fn iterated_deconvolution_rows(
        &self,
        rows: &[usize],
        method: DeconvolutionMethod,
        iterations: usize,
    ) -> ComponentOperator {
        if method == DeconvolutionMethod::Eq38 && iterations == 1 {
            return self.deconvolution_rows(rows);
        }
        // The rows of D needed: particles within iterations − 1 supports of the receivers.
        let mut needed: BTreeSet<usize> = rows.iter().copied().collect();
        let mut d = self.deconvolution_rows(&needed.iter().copied().collect::<Vec<_>>());
        for _ in 1..iterations {
            let grown: BTreeSet<usize> = needed
                .iter()
                .flat_map(|&a| d.row(a).into_iter().map(|(b, _)| b))
                .chain(needed.iter().copied())
                .collect();
            if grown.len() == needed.len() {
                break;
            }
            needed = grown;
            d = self.deconvolution_rows(&needed.iter().copied().collect::<Vec<_>>());
        }
        let sweeps = Sweeps {
            d_rows: needed.iter().map(|&a| (a, d.row(a))).collect(),
            method,
            iterations,
        };
        let n = d.nrows();
        match &d {
            ComponentOperator::Scalar(_) => {
                let mut out = vec![Vec::new(); n];
                for &r in rows {
                    out[r] = sweeps
                        .row(r, 0)
                        .into_iter()
                        .map(|(b, x)| (b as u32, x))
                        .collect();
                }
                ComponentOperator::Scalar(spm_core::ScalarCsr::from_rows(d.ncols(), out))
            }
            ComponentOperator::Diagonal(_) => {
                let mut out = vec![Vec::new(); n];
                for &r in rows {
                    let per: Vec<BTreeMap<usize, f64>> = (0..3).map(|c| sweeps.row(r, c)).collect();
                    let cols: BTreeSet<usize> =
                        per.iter().flat_map(|m| m.keys().copied()).collect();
                    out[r] = cols
                        .into_iter()
                        .map(|b| {
                            let v = [0, 1, 2].map(|c| per[c].get(&b).copied().unwrap_or(0.0));
                            (b as u32, v)
                        })
                        .collect();
                }
                ComponentOperator::Diagonal(spm_core::DiagCsr::from_rows(d.ncols(), out))
            }
        }
    }

    /// Eq. (30) factors of the prescribed `points` for a displacement of `face`.
    pub fn eq30_factors(&self, points: &[usize], face: Face) -> Vec<f64> {
        let nb = self.neighbors(points);
        let d = self.disc(&nb);
        let mut on_face = vec![false; self.set.len()];
        for &a in &self.set.boundary {
            on_face[a] = self.set.facets_of(a).iter().any(|f| f.face == face);
        }
        bc::eq30_factors(&d, &self.weights, points, &on_face)
    }
}

/// The rows of D a receiver's iterated row needs, and the iteration
/// ([`LocalContext::iterated_deconvolution_rows`]).
struct Sweeps {
    d_rows: BTreeMap<usize, Vec<(usize, [f64; 3])>>,
    method: DeconvolutionMethod,
    iterations: usize,
}

impl Sweeps {
    /// Component `c` of D_aa.
    fn diag(&self, a: usize, c: usize) -> f64 {
        self.d_rows[&a]
            .iter()
            .find(|(b, _)| *b == a)
            .map(|(_, v)| v[c])
            .expect("every row of D holds its diagonal")
    }

    /// Component `c` of receiver `r`'s row: Σ_{j<k} e_rᵀJ^j D_d + e_rᵀJ^k (eq. 38's
    /// sweeps) or Σ_{j≤k} e_rᵀ(I − S)^j (Van Cittert), every sum in the order of the maps.
    fn row(&self, r: usize, c: usize) -> BTreeMap<usize, f64> {
        let mut acc: BTreeMap<usize, f64> = BTreeMap::new();
        let add = |acc: &mut BTreeMap<usize, f64>, b: usize, x: f64| {
            *acc.entry(b).or_insert(0.0) += x;
        };
        // q = e_rᵀ (times J^j or (I − S)^j as j goes).
        let mut q: BTreeMap<usize, f64> = BTreeMap::from([(r, 1.0)]);
        for _ in 0..self.iterations {
            let mut next = BTreeMap::new();
            for (&a, &x) in &q {
                if self.method == DeconvolutionMethod::Eq38 {
                    add(&mut acc, a, x * self.diag(a, c));
                    for &(b, v) in &self.d_rows[&a] {
                        if b != a {
                            add(&mut next, b, x * v[c]);
                        }
                    }
                } else {
                    add(&mut acc, a, x);
                    let daa = self.diag(a, c);
                    // (q (I − S))_b = q_b − Σ_a q_a S_ab.
                    add(&mut next, a, x);
                    for &(b, v) in &self.d_rows[&a] {
                        let s_ab = if b == a { 1.0 / daa } else { -v[c] / daa };
                        add(&mut next, b, -x * s_ab);
                    }
                }
            }
            q = next;
        }
        for (b, x) in q {
            add(&mut acc, b, x);
        }
        acc
    }
}
