//! `[formulation]`, `[filter]` and `[deconvolution]`: which discretisation of the very weak
//! form, with its options. [`Variant`] holds everything that differs between the
//! formulations (each default a scene may leave out, each property the checks ask about), and
//! [`fill_variant_defaults`] writes those defaults into a scene's table before it is read.

use super::time::{IntegratorKind, GENERALIZED_ALPHA_SAFETY};
use serde::{Deserialize, Serialize};

/// Which formulation discretises the very weak form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Eqs. (15)–(29) of the paper, with the options below.
    Paper,
    /// The paper's L with each diagonal block replaced by minus the sum of its row's other
    /// blocks, so that L annihilates rigid translations in every row (the "difference form"
    /// of FORMULATION.md): a measured step, not a convergent formulation.
    Difference,
    /// Reproducing-kernel Galerkin with conforming strain smoothing over sub-cells
    /// (docs/galerkin.md): the paper's kernel corrected to reproduce linear fields, strains
    /// smoothed over the sub-cells of each particle's cell (8 by default), lumped or sparse
    /// reciprocal mass (`reciprocal_mass`). Its stiffness is
    /// symmetric positive semi-definite, it passes the patch tests in every row and it
    /// converges under refinement. The default: it beats `paper` at every receiver and
    /// lattice of the Lamb comparison (docs/galerkin/README.md) and needs no filter.
    #[default]
    Galerkin,
}

impl Variant {
    /// The scene-file word.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Difference => "difference",
            Variant::Galerkin => "galerkin",
        }
    }

    /// The variant of a scene-file word (`None` for a word that names none).
    pub(crate) fn from_name(word: &str) -> Option<Variant> {
        [Variant::Paper, Variant::Difference, Variant::Galerkin]
            .into_iter()
            .find(|v| v.name() == word)
    }

    /// The default of `filter.alpha`: the paper's 0.1 for the paper's operator (its
    /// growing modes need damping, docs/spectra), none for `galerkin` (stable without).
    pub fn default_filter_alpha(self) -> f64 {
        match self {
            Variant::Paper | Variant::Difference => 0.1,
            Variant::Galerkin => 0.0,
        }
    }

    /// The default of `time.integrator`: central differences (eq. 23) for the paper's
    /// operator; explicit generalized-α (ρ_b = 0) for `galerkin`, whose real spectrum needs no
    /// filter but whose top frequency, excited by the load's sharp edges, rings under the
    /// non-dissipative central differences: damping it in time lowered the Lamb error at
    /// every receiver and lattice of docs/galerkin/README.md but x5 at 22³ (equal to 0.001).
    pub fn default_integrator(self) -> IntegratorKind {
        match self {
            Variant::Paper | Variant::Difference => IntegratorKind::CentralDifference,
            Variant::Galerkin => IntegratorKind::GeneralizedAlpha,
        }
    }

    /// The default of `kernel.h_over_dx`: 1 for the paper's operator (the smallest h whose
    /// support reaches the second neighbours), 0.65 for `galerkin` with its default linear
    /// basis and generalized-α (docs/galerkin.md: lower Lamb errors than 0.7 at every
    /// receiver and lattice 15³–43³; 0.6 is the smallest that covers every point by four
    /// non-coplanar particles).
    pub fn default_h_over_dx(self) -> f64 {
        match self {
            Variant::Paper | Variant::Difference => 1.0,
            Variant::Galerkin => 0.65,
        }
    }

    /// The default of `formulation.reciprocal_mass`: γ = 0.13 for `galerkin` (it cancels the
    /// leading phase lag of the lumped mass at h/dx 0.7; at the default 0.65 it over-corrects
    /// by 0.2–0.5 % from 16 to 8 points per wavelength; it halves the Lamb error at 15³,
    /// docs/galerkin.md), 0 for the paper's operator (which has no such option).
    pub fn default_reciprocal_mass(self) -> f64 {
        match self {
            Variant::Paper | Variant::Difference => 0.0,
            Variant::Galerkin => 0.13,
        }
    }

    /// The default of `deconvolution.method`: eq. (38) for the paper's smoothed field,
    /// interpolation of the Galerkin field for `galerkin`.
    pub fn default_deconvolution(self) -> DeconvolutionMethod {
        match self {
            Variant::Paper | Variant::Difference => DeconvolutionMethod::Eq38,
            Variant::Galerkin => DeconvolutionMethod::Interpolate,
        }
    }

    /// Whether the operator needs a neighbour within the support 2h along the finest lattice
    /// axis (else L couples no particle and nothing propagates): the paper's and the
    /// difference operators. galerkin's moment matrices are checked at every quadrature point
    /// by its assembly instead (which `spm check` runs), a bound no lattice rule states.
    pub fn needs_neighbour_in_support(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => true,
            Variant::Galerkin => false,
        }
    }

    /// Whether `formulation.volume_factor`, `shepard`, `traction` and `deconvolution_kernel`
    /// mean anything: options of the paper's operator (`paper`, `difference`); `galerkin`
    /// integrates volumes, areas and tractions by its own cells.
    pub fn reads_paper_options(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => true,
            Variant::Galerkin => false,
        }
    }

    /// Whether `formulation.basis`, `subcells` and `reciprocal_mass` mean anything: options
    /// of `galerkin`.
    pub fn reads_galerkin_options(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => false,
            Variant::Galerkin => true,
        }
    }

    /// Whether the particle values are coefficients of shape functions ψ_I (`galerkin`), so
    /// that a receiver's field is Σ ψ_I u_I (`deconvolution.method = "interpolate"`), not a
    /// de-convolution of a smoothed field (eq. 38, Van Cittert: the paper's operator).
    pub fn has_shape_functions(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => false,
            Variant::Galerkin => true,
        }
    }

    /// Whether the formulation distributes point sources (`[[sources]]`) on a scene with
    /// symmetry or antisymmetry faces: `galerkin` by its folded shape functions; the paper's
    /// kernel-smoothed body force is not folded onto mirror particles, so the paper's
    /// formulation and `difference` take point sources on scenes without mirror faces only.
    pub fn supports_point_sources_with_mirror_faces(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => false,
            Variant::Galerkin => true,
        }
    }

    /// Whether the formulation assembles a heterogeneous medium (`[[materials]]`):
    /// `galerkin`, per integration sub-cell; the paper's K (eqs. 15–17) assumes constant λ,
    /// μ, so the paper's formulation and `difference` refuse it.
    pub fn supports_heterogeneous_media(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => false,
            Variant::Galerkin => true,
        }
    }

    /// Whether the formulation implements `fixed` faces (`galerkin` does not: its shape
    /// functions do not interpolate, so a prescribed displacement is not a nodal value;
    /// every formulation implements `symmetry` and `antisymmetry` faces).
    pub fn supports_fixed_faces(self) -> bool {
        match self {
            Variant::Paper | Variant::Difference => true,
            Variant::Galerkin => false,
        }
    }
}

/// Option `volume_factor`: where F^V (eq. 24) multiplies the Shepard volume (eq. 25).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumeFactor {
    /// On boundary points only (the paper, Section 4).
    #[default]
    Boundary,
    /// On every point whose support ball crosses ∂Ω.
    All,
    /// Nowhere: V_a = 1/Σ_b W_ab (eq. 4).
    None,
}

/// Option `shepard`: which rows the kernel modification α_a (eqs. 28–29) multiplies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shepard {
    /// Boundary points only (the paper, Section 4).
    #[default]
    Boundary,
    /// Every row.
    All,
    /// No row (α = 1).
    None,
}

/// Option `traction`: the discrete traction term, eq. (19).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Traction {
    /// The paper's `T_a Σ_b W_ab A_b` on boundary rows only.
    #[default]
    Lumped,
    /// `Σ_{b∈∂Ω} W_ab A_b T_b` for every row.
    Consistent,
}

/// Option `deconvolution_kernel`: the kernel used in eq. (38).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeconvolutionKernel {
    /// The modified kernel Ŵ_ab = α_a W_ab (eq. 28) on the rows that α multiplies, so a
    /// constant field is reproduced exactly.
    #[default]
    Shepard,
    /// W_ab as eq. (38) is printed (it scales a constant field by 3.3–14 at the surface).
    Literal,
}

/// Option `basis` of `galerkin`: the polynomials the corrected kernel reproduces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// 1, x, y, z (needs a support that covers four non-coplanar particles everywhere;
    /// h/dx ≥ 0.6 on a lattice).
    #[default]
    Linear,
    /// Adds the six quadratic monomials (ten non-degenerate particles everywhere, corners
    /// included; h/dx ≥ 1.2 on a lattice).
    Quadratic,
}

impl Basis {
    /// Highest degree of the basis.
    pub fn degree(self) -> usize {
        match self {
            Basis::Linear => 1,
            Basis::Quadratic => 2,
        }
    }
}

/// Default of `formulation.subcells`.
pub const DEFAULT_SUBCELLS: u32 = 2;

fn default_subcells() -> u32 {
    DEFAULT_SUBCELLS
}

/// `[formulation]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Formulation {
    #[serde(default)]
    pub variant: Variant,
    #[serde(default)]
    pub volume_factor: VolumeFactor,
    #[serde(default)]
    pub shepard: Shepard,
    #[serde(default)]
    pub traction: Traction,
    #[serde(default)]
    pub deconvolution_kernel: DeconvolutionKernel,
    /// `galerkin`: the reproduced polynomials.
    #[serde(default)]
    pub basis: Basis,
    /// `galerkin`: sub-cells per cell and axis over which strains are smoothed (≥ 2: one
    /// sub-cell per cell leaves the lattice's checkerboard mode without energy).
    #[serde(default = "default_subcells")]
    pub subcells: u32,
    /// `galerkin`: γ of the reciprocal mass, ü = (I − γ dx² V⁻¹D)(L u + f) with D the
    /// cells' finite-volume Laplacian off the transmitting faces (docs/galerkin.md); 0 is the
    /// lumped mass. A scene that leaves it out gets [`Variant::default_reciprocal_mass`].
    #[serde(default)]
    pub reciprocal_mass: f64,
}

impl Default for Formulation {
    fn default() -> Self {
        Self {
            variant: Variant::default(),
            volume_factor: VolumeFactor::default(),
            shepard: Shepard::default(),
            traction: Traction::default(),
            deconvolution_kernel: DeconvolutionKernel::default(),
            basis: Basis::default(),
            subcells: DEFAULT_SUBCELLS,
            reciprocal_mass: Variant::default().default_reciprocal_mass(),
        }
    }
}

/// Option `filter_levels`: which time levels the filter of eq. (35) smooths after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterLevels {
    /// uⁿ⁺¹ only (default: the stable choice measured in FORMULATION.md).
    #[default]
    New,
    /// uⁿ⁺¹ and uⁿ, so the central-difference velocity is filtered consistently.
    Both,
}

/// `[filter]`: the smoothing filter of eq. (35).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSection {
    /// α_f ∈ [0, 1]; 0 (the default) means no filter and no filter operator.
    #[serde(default)]
    pub alpha: f64,
    #[serde(default)]
    pub levels: FilterLevels,
}

/// De-convolution methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeconvolutionMethod {
    /// No de-convolution, no D operator.
    #[default]
    None,
    /// Eq. (38): one Jacobi step for S u = ū (S the Shepard-normalised smoothing,
    /// S_ab = α̃_a W_ab V_b), from u⁰ = ū; `iterations = k` takes k sweeps (k = 1: the paper).
    /// Off-diagonal weights dominate S's rows (the own weight W(0)V is 1/(2π(h/dx)³) of the
    /// row at h/dx = 1), so the sweeps amplify smooth errors; see `van_cittert`.
    Eq38,
    /// Van Cittert's iteration u^{j+1} = u^j + (ū − S u^j) from u⁰ = ū, `iterations = k`
    /// times: u = Σ_{j=0}^{k} (I − S)^j ū, which converges for the smooth part of the field
    /// (S's eigenvalues lie in (0, 1] there); k = 1 is 2ū − Sū.
    VanCittert,
    /// `galerkin` only: the field at the receiver, Σ_I ψ_I(x) u_I (the particle values of
    /// that formulation are coefficients of the reproducing-kernel shape functions ψ_I).
    Interpolate,
}

impl DeconvolutionMethod {
    /// The name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Eq38 => "eq38",
            Self::VanCittert => "van_cittert",
            Self::Interpolate => "interpolate",
        }
    }
}

/// `[deconvolution]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeconvolutionSection {
    #[serde(default)]
    pub method: DeconvolutionMethod,
    /// Sweeps of `eq38` or `van_cittert`, in [1, 16]. Default 1: the paper's single step
    /// (eq. 38). Receivers need the rows of S within k supports of them only.
    #[serde(default = "default_iterations")]
    pub iterations: usize,
}

fn default_iterations() -> usize {
    1
}

impl Default for DeconvolutionSection {
    fn default() -> Self {
        Self {
            method: DeconvolutionMethod::default(),
            iterations: default_iterations(),
        }
    }
}

/// Fills `kernel.h_over_dx`, `filter.alpha`, `deconvolution.method`, `time.integrator` and
/// (for `galerkin`) `formulation.reciprocal_mass`, when the scene leaves them out, with the
/// defaults of its `formulation.variant` ([`Variant::default_h_over_dx`],
/// [`Variant::default_filter_alpha`], [`Variant::default_deconvolution`],
/// [`Variant::default_integrator`], [`Variant::default_reciprocal_mass`]), and `time.rho_b`
/// and `time.safety` of `generalized_alpha` (0 and [`GENERALIZED_ALPHA_SAFETY`]),
/// so that
/// switching the variant alone switches to that formulation's documented setup. An unknown variant is left for deserialisation to report.
pub(crate) fn fill_variant_defaults(table: &mut toml::Table) {
    let variant = match table
        .get("formulation")
        .and_then(|f| f.get("variant"))
        .and_then(|v| v.as_str())
    {
        None => Variant::default(),
        Some(word) => match Variant::from_name(word) {
            Some(v) => v,
            None => return,
        },
    };
    let section = |table: &mut toml::Table, name: &str| -> Option<toml::Table> {
        match table.get(name) {
            None => Some(toml::Table::new()),
            Some(toml::Value::Table(t)) => Some(t.clone()),
            Some(_) => None,
        }
    };
    if let Some(mut k) = section(table, "kernel") {
        k.entry("h_over_dx")
            .or_insert(toml::Value::Float(variant.default_h_over_dx()));
        table.insert("kernel".into(), toml::Value::Table(k));
    }
    if let Some(mut f) = section(table, "filter") {
        f.entry("alpha")
            .or_insert(toml::Value::Float(variant.default_filter_alpha()));
        table.insert("filter".into(), toml::Value::Table(f));
    }
    if variant.reads_galerkin_options() {
        if let Some(mut f) = section(table, "formulation") {
            f.entry("reciprocal_mass")
                .or_insert(toml::Value::Float(variant.default_reciprocal_mass()));
            table.insert("formulation".into(), toml::Value::Table(f));
        }
    }
    if let Some(mut t) = section(table, "time") {
        let word = toml::Value::try_from(variant.default_integrator())
            .expect("a unit variant serialises to its word");
        let ga = t.entry("integrator").or_insert(word).as_str() == Some("generalized_alpha");
        if ga {
            t.entry("rho_b").or_insert(toml::Value::Float(0.0));
            t.entry("safety")
                .or_insert(toml::Value::Float(GENERALIZED_ALPHA_SAFETY));
        }
        table.insert("time".into(), toml::Value::Table(t));
    }
    if let Some(mut d) = section(table, "deconvolution") {
        let method = toml::Value::try_from(variant.default_deconvolution())
            .expect("a unit variant serialises to its word");
        d.entry("method").or_insert(method);
        table.insert("deconvolution".into(), toml::Value::Table(d));
    }
}
