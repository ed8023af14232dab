//! What a run steps with, assembled once per geometry (and stored, spm-store), and what a
//! load case adds to it, computed from the stored weights on demand.
//!
//! [`RunOperators`] holds only what every load case of the geometry uses: the weights, the
//! system operator L, the filter Φ (when the scene filters), the dashpots (when a face is
//! transmitting) and the prescribed points (when a face is fixed). A load case needs the
//! columns of the traction trace B of its loaded points, the rows of the de-convolution D of
//! its receivers and the eq. (30) factors of its prescribed displacements: [`LocalContext`]
//! computes exactly those from the stored weights and a neighbour search of the rows
//! involved, with the same functions and the same summation order as a full assembly.

use crate::kernel::{kernel_of, Kernel};
use crate::operator_set::check_memory;
use crate::{
    boundary_conditions as bc, deconvolution, filter, operators, symmetry as sym, AssemblyError,
    AssemblyParams, Discretization, Weights,
};
use serde::{Deserialize, Serialize};
use spm_core::{BlockCsr, ComponentOperator, Par};
use spm_scene::spec::{FaceType, SceneSpec, Traction};
use spm_scene::symmetry::{unfold, Unfolded};
use spm_scene::{Face, Neighbors, Particles};
use std::time::Instant;

/// The operators of one geometry that every load case uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOperators {
    /// Smoothing length h.
    pub h: f64,
    /// Number of (real) particles N.
    pub particles: usize,
    /// V, A, α of the particles (eqs. 25, 27, 29).
    pub weights: Weights,
    /// L = α(K·V + Γ·A), 3N × 3N.
    pub system: BlockCsr,
    /// Φ (eq. 35), when `filter.alpha > 0`.
    pub filter: Option<ComponentOperator>,
    /// Dashpot coefficients per unit mass (eqs. 31–34), 3N, when a face is transmitting.
    #[serde(with = "spm_core::blob::opt_f64s")]
    pub dashpot: Option<Vec<f64>>,
    /// The particles on fixed faces (eq. 30), when a face is fixed.
    pub prescribed: Option<Vec<usize>>,
    /// Seconds spent: neighbours, weights, operators.
    pub seconds: [f64; 3],
}

impl RunOperators {
    /// Why each part is (or is not) there, for a store's `meta.toml`.
    pub fn built(&self, spec: &SceneSpec) -> Vec<(String, String)> {
        let mut v = vec![
            (
                "weights".into(),
                "V, A, alpha: every run (mass, loads, receivers)".into(),
            ),
            (
                "system".into(),
                format!("L, {} blocks: every run", self.system.nnz_blocks()),
            ),
        ];
        v.push(match &self.filter {
            Some(f) => (
                "filter".into(),
                format!(
                    "filter.alpha = {} > 0: {} pairs",
                    spec.filter.alpha,
                    f.nnz_pairs()
                ),
            ),
            None => ("filter".into(), "not built: filter.alpha = 0".into()),
        });
        v.push(match &self.dashpot {
            Some(_) => ("dashpot".into(), "a face is transmitting".into()),
            None => ("dashpot".into(), "not built: no transmitting face".into()),
        });
        v.push(match &self.prescribed {
            Some(p) => (
                "prescribed".into(),
                format!("{} points on fixed faces", p.len()),
            ),
            None => ("prescribed".into(), "not built: no fixed face".into()),
        });
        v.push((
            "traction, deconvolution, eq30".into(),
            "not stored: each load case computes the columns of B of its loads, the rows of D \
             of its receivers and the eq. (30) factors of its displacements from the weights"
                .into(),
        ));
        v
    }

    /// Checks the sizes of a loaded entry against the scene's particle count, so stale or
    /// corrupt data never reaches the stepping.
    pub fn verify(&self, n: usize) -> Result<(), MismatchError> {
        let bad = |part: &'static str| Err(MismatchError::Part { part, n });
        if self.particles != n || !self.weights.is_consistent(n) {
            return bad("weights");
        }
        if self.system.nrows() != n || self.system.ncols() != n {
            return bad("system operator L");
        }
        if let Some(f) = &self.filter {
            if f.nrows() != n || f.ncols() != n {
                return bad("filter");
            }
        }
        if let Some(c) = &self.dashpot {
            if c.len() != 3 * n || c.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return bad("dashpot");
            }
        }
        if let Some(p) = &self.prescribed {
            if p.iter().any(|&a| a >= n) {
                return bad("prescribed points");
            }
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(MismatchError::SmoothingLength { h: self.h });
        }
        Ok(())
    }

    /// [`RunOperators::verify`] with the reason as text.
    pub fn check(&self, n: usize) -> Result<(), String> {
        self.verify(n).map_err(|e| e.to_string())
    }

    /// Bytes of the stored arrays.
    pub fn bytes(&self) -> usize {
        self.system.bytes()
            + self.filter.as_ref().map_or(0, |f| f.bytes())
            + self.dashpot.as_ref().map_or(0, |c| 8 * c.len())
            + self.prescribed.as_ref().map_or(0, |p| 8 * p.len())
            + 6 * 8 * self.particles
    }
}

/// Why loaded [`RunOperators`] do not fit a scene ([`RunOperators::verify`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MismatchError {
    /// A part's size (or a value: negative dashpots, points out of range) does not fit.
    #[error("{part} does not fit {n} particles")]
    Part { part: &'static str, n: usize },
    /// h is not a positive number.
    #[error("h = {h} is not a positive number")]
    SmoothingLength { h: f64 },
}

/// The particle set operators are evaluated on: the scene's, or its unfolded set when the
/// scene has mirror faces.
fn evaluation_set(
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

/// Builds the scene's particles and its [`RunOperators`] (only the parts the scene uses).
pub fn assemble_run(
    spec: &SceneSpec,
    params: AssemblyParams,
) -> Result<(Particles, RunOperators), AssemblyError> {
    let (kernel, h) = check_memory(spec, &params)?;
    let particles = spec.particles()?;
    let ops = assemble_run_on(spec, &particles, kernel.as_ref(), h, params.par)?;
    Ok((particles, ops))
}

fn assemble_run_on(
    spec: &SceneSpec,
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    par: Par,
) -> Result<RunOperators, AssemblyError> {
    if spec.formulation.variant == spm_scene::spec::Variant::Galerkin {
        return assemble_run_galerkin(spec, particles, kernel, h, par);
    }
    let t0 = Instant::now();
    let u = evaluation_set(spec, particles, kernel.support() * h)?;
    let set = u.as_ref().map_or(particles, |u| &u.particles);
    let faces = u.as_ref().map_or(spec.boundary, |u| u.faces);
    let neighbors = Neighbors::build(&set.positions, kernel.support() * h, par);
    let t1 = Instant::now();
    let d = Discretization {
        particles: set,
        neighbors: &neighbors,
        kernel,
        h,
        material: spec.material()?,
        formulation: spec.formulation,
    };
    let mut weights = Weights::compute_with_images(&d, u.as_ref().map(|u| &u.source[..]), par);
    let t2 = Instant::now();
    let system = operators::system(&d, &weights, par);
    let filter =
        (spec.filter.alpha > 0.0).then(|| filter::filter(&d, &weights, spec.filter.alpha, par));
    let dashpot = faces.any(FaceType::Transmitting).then(|| {
        let lumped = bc::lumped_boundary_weight(&d, &weights, par);
        bc::dashpots(&d, &faces, &lumped)
    });
    let n = particles.len();
    let prescribed = faces.any(FaceType::Fixed).then(|| {
        bc::prescribed_points(&d, &faces)
            .into_iter()
            .filter(|&a| a < n)
            .collect()
    });
    let (system, filter, dashpot) = match &u {
        None => (system, filter.map(ComponentOperator::Scalar), dashpot),
        Some(u) => {
            weights.truncate(n);
            (
                sym::fold_block(&system, u),
                filter.map(|f| ComponentOperator::Diagonal(sym::fold_scalar(&f, u))),
                dashpot.map(|mut c| {
                    c.truncate(3 * n);
                    c
                }),
            )
        }
    };
    let t3 = Instant::now();
    Ok(RunOperators {
        h,
        particles: n,
        weights,
        system,
        filter,
        dashpot,
        prescribed,
        seconds: [
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64(),
        ],
    })
}

/// The `galerkin` run operators: L = −V⁻¹K, the cell-volume weights, Φ when asked, the
/// nodal dashpots (crate::galerkin).
fn assemble_run_galerkin(
    spec: &SceneSpec,
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    par: Par,
) -> Result<RunOperators, AssemblyError> {
    use crate::galerkin;
    let t0 = Instant::now();
    let weights = galerkin::weights(particles, kernel);
    let filter = galerkin::filter_for_scene(spec, particles, kernel, h, &weights, par)?
        .map(ComponentOperator::Scalar);
    let t1 = Instant::now();
    let (g, dashpot) = galerkin::assemble_for_scene(spec, particles, kernel, h, par)?;
    let t2 = Instant::now();
    Ok(RunOperators {
        h,
        particles: particles.len(),
        weights,
        system: g.system,
        filter,
        dashpot,
        prescribed: None,
        seconds: [0.0, (t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64()],
    })
}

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
        let u = evaluation_set(spec, particles, kernel.support() * ops.h)?;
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
        Ok(Self {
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

    /// The receiver rows of `galerkin` at given points, one per point: ψ_I(x) for the
    /// particles I whose support holds x.
    pub fn interpolation_at(
        &self,
        points: &[spm_core::Vec3],
    ) -> Result<Vec<Vec<(u32, f64)>>, AssemblyError> {
        crate::galerkin::interpolation_at(
            &self.set,
            self.kernel.as_ref(),
            self.h,
            points,
            crate::galerkin::Rk::of(&self.spec.formulation),
        )
    }

    /// `galerkin`: the reciprocal-mass factor R applied to a forcing (3N; the identity when
    /// `formulation.reciprocal_mass = 0`).
    pub fn galerkin_reciprocal(&self, y: Vec<f64>) -> Vec<f64> {
        let gamma = self.spec.formulation.reciprocal_mass;
        if gamma == 0.0 {
            return y;
        }
        let fixed = crate::galerkin::transmitting_points(&self.set, &self.spec.boundary);
        crate::galerkin::Reciprocal::new(&self.set, gamma, &fixed).apply(&y)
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
            crate::galerkin::Rk::of(&self.spec.formulation),
        )
        .map(|y| self.galerkin_reciprocal(y))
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
        method: spm_scene::spec::DeconvolutionMethod,
        iterations: usize,
    ) -> ComponentOperator {
        use spm_scene::spec::DeconvolutionMethod as M;
        use std::collections::{BTreeMap, BTreeSet};
        if method == M::Eq38 && iterations == 1 {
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
        let n = d.nrows();
        let d_rows: BTreeMap<usize, Vec<(usize, [f64; 3])>> =
            needed.iter().map(|&a| (a, d.row(a))).collect();
        let diag = |a: usize, c: usize| -> f64 {
            d_rows[&a]
                .iter()
                .find(|(b, _)| *b == a)
                .map(|(_, v)| v[c])
                .expect("every row of D holds its diagonal")
        };
        let row_of = |r: usize, c: usize| -> BTreeMap<usize, f64> {
            let mut acc: BTreeMap<usize, f64> = BTreeMap::new();
            let add = |acc: &mut BTreeMap<usize, f64>, b: usize, x: f64| {
                *acc.entry(b).or_insert(0.0) += x;
            };
            // q = e_rᵀ (times J^j or (I − S)^j as j goes).
            let mut q: BTreeMap<usize, f64> = BTreeMap::from([(r, 1.0)]);
            match method {
                M::Eq38 => {
                    for _ in 0..iterations {
                        let mut next = BTreeMap::new();
                        for (&a, &x) in &q {
                            add(&mut acc, a, x * diag(a, c));
                            for &(b, v) in &d_rows[&a] {
                                if b != a {
                                    add(&mut next, b, x * v[c]);
                                }
                            }
                        }
                        q = next;
                    }
                }
                _ => {
                    for _ in 0..iterations {
                        let mut next = BTreeMap::new();
                        for (&a, &x) in &q {
                            add(&mut acc, a, x);
                            let daa = diag(a, c);
                            // (q (I − S))_b = q_b − Σ_a q_a S_ab.
                            add(&mut next, a, x);
                            for &(b, v) in &d_rows[&a] {
                                let s_ab = if b == a { 1.0 / daa } else { -v[c] / daa };
                                add(&mut next, b, -x * s_ab);
                            }
                        }
                        q = next;
                    }
                }
            }
            for (b, x) in q {
                add(&mut acc, b, x);
            }
            acc
        };
        match &d {
            ComponentOperator::Scalar(_) => {
                let mut out = vec![Vec::new(); n];
                for &r in rows {
                    out[r] = row_of(r, 0)
                        .into_iter()
                        .map(|(b, x)| (b as u32, x))
                        .collect();
                }
                ComponentOperator::Scalar(spm_core::ScalarCsr::from_rows(d.ncols(), out))
            }
            ComponentOperator::Diagonal(_) => {
                let mut out = vec![Vec::new(); n];
                for &r in rows {
                    let per: Vec<BTreeMap<usize, f64>> = (0..3).map(|c| row_of(r, c)).collect();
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
