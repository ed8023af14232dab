//! The one place where `formulation.variant` is dispatched: [`formulation`] gives the
//! [`Formulation`] of a variant, and everything that differs between the paper's very weak
//! kernel estimate (`paper`, and `difference`, which shares all of it but the diagonal of L)
//! and the reproducing-kernel Galerkin method (`galerkin`) is a method of it — the operators
//! a scene assembles, their coupling radius, the traction forcing of a load, what the
//! reciprocal mass does to a forcing and to the energy, and the properties of L that a run's
//! warnings and its dispersion report depend on.

use crate::discretization::AssemblyError;
use crate::galerkin::set as galerkin_set;
use crate::galerkin::{self, Reciprocal, Rk, SystemTarget};
use crate::kernel::Kernel;
use crate::local::LocalContext;
use crate::operator_set::OperatorSet;
use crate::paper::set as paper_set;
use crate::paper::stiffness::Diagonal;
use crate::run_operators::RunOperators;
use spm_core::{Mat3, Material, Par, Vec3};
use spm_scene::spec::{SceneSpec, Variant};
use spm_scene::surface::FaceRect;
use spm_scene::{Face, Particles};

/// One traction load of a scene, in the two forms the formulations integrate: sampled per
/// boundary point (the paper's traction trace B acts on these) and as the load's rectangle
/// of one face with its uniform traction (`galerkin` integrates ψ_I over the rectangle).
#[derive(Clone, Copy, Debug)]
pub struct TractionLoad<'a> {
    /// T_j, 3 per boundary point in `Particles::boundary` order.
    pub sampled: &'a [f64],
    pub face: Face,
    pub rect: &'a FaceRect,
    pub traction: Vec3,
}

/// What a formulation variant assembles and how a run treats it.
pub trait Formulation: Sync {
    /// The variant's word in scene files.
    fn name(&self) -> &'static str;

    /// Whether L is similar to a symmetric matrix, with real non-positive eigenvalues
    /// (`galerkin`: L = −V⁻¹K with K symmetric). The paper's L is not: it has complex
    /// eigenvalues, and without enough filtering its modes grow.
    fn symmetric(&self) -> bool;

    /// Whether L's interior rows are the kernel's stencil over the support 2h (`paper`,
    /// `difference`): the dispersion analysis of the paper's stencil (`spm dispersion`)
    /// applies, and h/dx < 1 leaves lattice neighbours out of the stencil. `galerkin`'s
    /// shape functions are corrected point by point; its dispersion is measured
    /// (docs/galerkin.md).
    fn kernel_stencil(&self) -> bool;

    /// How the paper's L = α(K·V + Γ·A) forms its diagonal blocks under this variant
    /// (`galerkin`, which does not assemble it: as assembled).
    fn diagonal(&self) -> Diagonal;

    /// The radius within which L couples two particles, for the memory estimate: the
    /// kernel's `support` radius for the paper; twice it for `galerkin` (two shape functions
    /// meet in a sub-cell), plus one spacing `dx` with the reciprocal mass (its Laplacian
    /// couples face neighbours).
    fn coupling_radius(&self, f: &spm_scene::spec::Formulation, support: f64, dx: f64) -> f64;

    /// Every operator of the scene on `particles` ([`crate::assemble`]).
    fn operator_set(
        &self,
        particles: &Particles,
        kernel: &dyn Kernel,
        h: f64,
        material: Material,
        spec: &SceneSpec,
        par: Par,
    ) -> Result<OperatorSet, AssemblyError>;

    /// The operators every load case of a run uses ([`crate::assemble_run`]), L into
    /// `target` (a formulation that cannot write L straight into the stencil storage writes
    /// its blocks: [`RunOperators::stepping`] is then `None`).
    fn run_operators(
        &self,
        spec: &SceneSpec,
        particles: &Particles,
        kernel: &dyn Kernel,
        h: f64,
        target: SystemTarget,
        par: Par,
    ) -> Result<RunOperators, AssemblyError>;

    /// The forcing per unit volume (3N) of the tractions σ n of a uniform stress σ on ∂Ω,
    /// the constant-strain patch test's: (B ⊗ I₃) T with the operator set's traction trace
    /// (paper), Σ_faces (1/V_I) ∫ ψ_I σ n dS times the reciprocal mass (`galerkin`).
    fn stress_forcing(
        &self,
        spec: &SceneSpec,
        p: &Particles,
        ops: &OperatorSet,
        sigma: &Mat3,
    ) -> Result<Vec<f64>, AssemblyError>;

    /// The forcing per unit volume (3N) of one traction load: the columns of B of its
    /// sampled points (paper, [`LocalContext::traction_forcing`]), or ψ_I integrated over
    /// its rectangle times the reciprocal mass (`galerkin`,
    /// [`LocalContext::galerkin_traction`]).
    fn traction_forcing(
        &self,
        local: &LocalContext,
        p: &Particles,
        load: &TractionLoad,
    ) -> Result<Vec<f64>, AssemblyError>;

    /// A body force's forcing entries `(dof, value)` as the run applies them: as given
    /// (paper), times the reciprocal-mass factor R when `formulation.reciprocal_mass > 0`
    /// and without the components particles on a mirror plane do not have (`galerkin`: R
    /// multiplies every forcing), zeros dropped.
    fn body_force_entries(&self, local: &LocalContext, entries: Vec<(u32, f64)>)
        -> Vec<(u32, f64)>;

    /// A point source's forcing per unit volume (3N values; the run divides by ρ): its
    /// nodal forces over V_I, times the reciprocal-mass factor (`galerkin`,
    /// [`crate::galerkin::point_source_forcing`]); the kernel-smoothed body force (paper,
    /// [`crate::paper::source::point_source_forcing`]).
    fn point_source_forcing(
        &self,
        local: &LocalContext,
        source: &galerkin::PointSource,
    ) -> Result<Vec<f64>, AssemblyError>;

    /// The reciprocal mass of the energy balance (the mass is ρ V P⁻¹ V), when the variant
    /// uses one (`galerkin` with `formulation.reciprocal_mass > 0`); `None`: the lumped mass
    /// ρ V.
    fn reciprocal_mass(&self, spec: &SceneSpec, p: &Particles) -> Option<Reciprocal>;
}

/// The [`Formulation`] of a variant.
pub fn formulation(variant: Variant) -> &'static dyn Formulation {
    match variant {
        Variant::Paper => &PAPER,
        Variant::Difference => &DIFFERENCE,
        Variant::Galerkin => &Galerkin,
    }
}

/// The paper's very weak kernel estimate; `difference` is the same with zero row sums of L.
struct Paper {
    name: &'static str,
    diagonal: Diagonal,
}

static PAPER: Paper = Paper {
    name: "paper",
    diagonal: Diagonal::Assembled,
};

static DIFFERENCE: Paper = Paper {
    name: "difference",
    diagonal: Diagonal::RowSumZero,
};

impl Formulation for Paper {
    fn name(&self) -> &'static str {
        self.name
    }
    fn symmetric(&self) -> bool {
        false
    }
    fn kernel_stencil(&self) -> bool {
        true
    }
    fn diagonal(&self) -> Diagonal {
        self.diagonal
    }
    fn coupling_radius(&self, _: &spm_scene::spec::Formulation, support: f64, _dx: f64) -> f64 {
        support
    }
    fn operator_set(
        &self,
        particles: &Particles,
        kernel: &dyn Kernel,
        h: f64,
        material: Material,
        spec: &SceneSpec,
        par: Par,
    ) -> Result<OperatorSet, AssemblyError> {
        paper_set::operator_set(particles, kernel, h, material, spec, self.diagonal, par)
    }
    fn run_operators(
        &self,
        spec: &SceneSpec,
        particles: &Particles,
        kernel: &dyn Kernel,
        h: f64,
        _: SystemTarget,
        par: Par,
    ) -> Result<RunOperators, AssemblyError> {
        paper_set::run_operators(spec, particles, kernel, h, self.diagonal, par)
    }
    fn stress_forcing(
        &self,
        _: &SceneSpec,
        p: &Particles,
        ops: &OperatorSet,
        sigma: &Mat3,
    ) -> Result<Vec<f64>, AssemblyError> {
        Ok(crate::paper::stiffness::stress_forcing(
            p,
            &ops.traction,
            sigma,
        ))
    }
    fn traction_forcing(
        &self,
        local: &LocalContext,
        p: &Particles,
        load: &TractionLoad,
    ) -> Result<Vec<f64>, AssemblyError> {
        Ok(local.traction_forcing(p, load.sampled))
    }
    fn body_force_entries(&self, _: &LocalContext, entries: Vec<(u32, f64)>) -> Vec<(u32, f64)> {
        entries
    }
    fn point_source_forcing(
        &self,
        local: &LocalContext,
        source: &galerkin::PointSource,
    ) -> Result<Vec<f64>, AssemblyError> {
        local.paper_point_source(source)
    }
    fn reciprocal_mass(&self, _: &SceneSpec, _: &Particles) -> Option<Reciprocal> {
        None
    }
}

/// Reproducing-kernel Galerkin with smoothed strains (crate::galerkin).
struct Galerkin;

impl Formulation for Galerkin {
    fn name(&self) -> &'static str {
        "galerkin"
    }
    fn symmetric(&self) -> bool {
        true
    }
    fn kernel_stencil(&self) -> bool {
        false
    }
    fn diagonal(&self) -> Diagonal {
        Diagonal::Assembled
    }
    fn coupling_radius(&self, f: &spm_scene::spec::Formulation, support: f64, dx: f64) -> f64 {
        2.0 * support + if f.reciprocal_mass > 0.0 { dx } else { 0.0 }
    }
    fn operator_set(
        &self,
        particles: &Particles,
        kernel: &dyn Kernel,
        h: f64,
        _: Material,
        spec: &SceneSpec,
        par: Par,
    ) -> Result<OperatorSet, AssemblyError> {
        galerkin_set::operator_set(particles, kernel, h, spec, par)
    }
    fn run_operators(
        &self,
        spec: &SceneSpec,
        particles: &Particles,
        kernel: &dyn Kernel,
        h: f64,
        target: SystemTarget,
        par: Par,
    ) -> Result<RunOperators, AssemblyError> {
        galerkin_set::run_operators(spec, particles, kernel, h, target, par)
    }
    fn stress_forcing(
        &self,
        spec: &SceneSpec,
        p: &Particles,
        ops: &OperatorSet,
        sigma: &Mat3,
    ) -> Result<Vec<f64>, AssemblyError> {
        let kernel = crate::kernel::kernel_of(spec.kernel.kind);
        let rk = Rk::of(spec);
        galerkin_set::stress_forcing(p, kernel.as_ref(), ops.h, rk, sigma, &spec.boundary)
    }
    fn traction_forcing(
        &self,
        local: &LocalContext,
        _: &Particles,
        load: &TractionLoad,
    ) -> Result<Vec<f64>, AssemblyError> {
        local.galerkin_traction(load.face, load.rect, load.traction)
    }
    fn body_force_entries(
        &self,
        local: &LocalContext,
        entries: Vec<(u32, f64)>,
    ) -> Vec<(u32, f64)> {
        if !local.galerkin_changes_forcing() {
            return entries;
        }
        let mut y = vec![0.0; 3 * local.particles()];
        for &(k, v) in &entries {
            y[k as usize] = v;
        }
        local
            .galerkin_reciprocal(y)
            .into_iter()
            .enumerate()
            .filter(|(_, v)| *v != 0.0)
            .map(|(k, v)| (k as u32, v))
            .collect()
    }
    fn point_source_forcing(
        &self,
        local: &LocalContext,
        source: &galerkin::PointSource,
    ) -> Result<Vec<f64>, AssemblyError> {
        local.galerkin_point_source(source)
    }
    fn reciprocal_mass(&self, spec: &SceneSpec, p: &Particles) -> Option<Reciprocal> {
        let gamma = spec.formulation.reciprocal_mass;
        (gamma > 0.0).then(|| {
            // (The scene is validated before any operator is built: its layers are known.)
            let fixed = galerkin::lumped_points(spec, p).expect("a validated scene");
            Reciprocal::new(p, gamma, &fixed)
                .with_mirrors(p, &galerkin::Mirrors::of(&spec.boundary))
        })
    }
}
