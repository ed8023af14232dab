//! The scene file: TOML, every key documented, unknown keys rejected.
//!
//! Errors name the dotted key path (`lattice.n`, `kernel.h_over_dx`) and what was expected.
//! [`SceneSpec::parse_with_overrides`] applies `KEY=VALUE` overrides (the CLI's `--set`) to
//! any key by its dotted path before validation.

mod case;

pub use crate::geometry::{BoundarySection, FaceType};
use crate::{AxisBox, LatticeSpec, Particles, SceneError};
pub use case::*;
use serde::{Deserialize, Serialize};
use spm_core::{Material, Num, Vec3};

/// The embedded default scene: the paper's Section 7 test.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../scenes/paper_lamb.toml");

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub domain: DomainSpec,
    pub lattice: LatticeSection,
    pub kernel: KernelSection,
    pub material: MaterialSection,
    #[serde(default)]
    pub boundary: BoundarySection,
    #[serde(default)]
    pub formulation: Formulation,
    #[serde(default)]
    pub filter: FilterSection,
    #[serde(default)]
    pub deconvolution: DeconvolutionSection,
    #[serde(default)]
    pub operators: OperatorsSection,
    /// Tractions on face rectangles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    /// Body forces per unit volume.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub body_forces: Vec<BodyForceSpec>,
    /// Prescribed displacements of `fixed` faces (zero where none is given).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub displacements: Vec<DisplacementSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<ReceiverSpec>,
    /// Several load cases on this geometry, stepped together (each with its own loads,
    /// body forces, displacements and receivers); when given, those top-level lists must be
    /// empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<CaseSpec>,
    #[serde(default)]
    pub time: TimeSection,
    #[serde(default)]
    pub output: OutputSection,
    #[serde(default)]
    pub reference: ReferenceSection,
}

/// `[domain]`: the box `[min, max]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// `n = 15` or `n = [40, 40, 3]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PointsPerSide {
    Same(usize),
    PerAxis([usize; 3]),
}

/// What `lattice.n` must be, for the messages.
const POINTS_PER_SIDE: &str =
    "an integer >= 2 (points per side, boundary included) or [nx, ny, nz]";

/// One count of points (`n = 15`, or an entry of `n = [40, 40, 3]`): an integer >= 0
/// (the range, >= 2, is checked with the lattice).
struct Count(usize);

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Count;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an integer >= 2 (points on that side, boundary included)")
            }
            fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<Count, E> {
                usize::try_from(n)
                    .map(Count)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(n), &self))
            }
            fn visit_i64<E: serde::de::Error>(self, n: i64) -> Result<Count, E> {
                match u64::try_from(n) {
                    Ok(n) => self.visit_u64(n),
                    Err(_) => Err(E::invalid_value(serde::de::Unexpected::Signed(n), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for PointsPerSide {
    /// An integer or an array of three; anything else is refused with what `lattice.n` takes
    /// (not serde's "did not match any variant of untagged enum").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, IgnoredAny, SeqAccess, Unexpected, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PointsPerSide;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(POINTS_PER_SIDE)
            }
            fn visit_u64<E: Error>(self, n: u64) -> Result<PointsPerSide, E> {
                usize::try_from(n)
                    .map(PointsPerSide::Same)
                    .map_err(|_| E::invalid_value(Unexpected::Unsigned(n), &self))
            }
            fn visit_i64<E: Error>(self, n: i64) -> Result<PointsPerSide, E> {
                match u64::try_from(n) {
                    Ok(n) => self.visit_u64(n),
                    Err(_) => Err(E::invalid_value(Unexpected::Signed(n), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PointsPerSide, A::Error> {
                let mut n = [0; 3];
                for (i, slot) in n.iter_mut().enumerate() {
                    match seq.next_element::<Count>()? {
                        Some(Count(k)) => *slot = k,
                        None => return Err(A::Error::invalid_length(i, &self)),
                    }
                }
                let mut len = 3;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len != 3 {
                    return Err(A::Error::invalid_length(len, &self));
                }
                Ok(PointsPerSide::PerAxis(n))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[lattice]`: exactly one of `n` (points per side, boundary included) or `spacing`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n: Option<PointsPerSide>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// Jitter amplitude as a fraction of the spacing (default 0: a regular lattice).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jitter: f64,
    /// Seed of the jitter stream (default 0).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub seed: u64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}
fn is_zero_u64(x: &u64) -> bool {
    *x == 0
}

/// Kernel families (one today; the trait in spm-assembly admits more).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelType {
    /// The cubic spline of eq. (39).
    CubicSpline,
}

/// `[kernel]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelSection {
    #[serde(rename = "type")]
    pub kind: KernelType,
    /// Smoothing length over the lattice spacing, h/dx; the support radius is 2h.
    pub h_over_dx: f64,
}

/// `[material]`: density and exactly one pair of elastic constants — Lamé (`lambda`, `mu`),
/// engineering (`young`, `poisson`) or wave speeds (`c_p`, `c_s`).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Young's modulus E.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young: Option<f64>,
    /// Poisson's ratio ν.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson: Option<f64>,
    /// Dilatational wave speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_p: Option<f64>,
    /// Shear wave speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_s: Option<f64>,
    pub rho: f64,
}

impl MaterialSection {
    /// Lamé constants and density given directly.
    pub fn lame(lambda: f64, mu: f64, rho: f64) -> Self {
        Self {
            lambda: Some(lambda),
            mu: Some(mu),
            rho,
            ..Self::default()
        }
    }

    /// The material, from whichever pair of constants is given (exactly one pair).
    pub fn material(&self) -> Result<Material, SceneError> {
        let rho = self.rho;
        let (which, x, y) = self.given_pair()?;
        let (lambda, mu) = match which {
            0 => (x, y),
            1 => lame_of_engineering(x, y)?,
            _ => lame_of_wave_speeds(x, y, rho)?,
        };
        let m = Material::new(lambda, mu, rho)?;
        moduli_in_range(&m, which, [x, y, rho])?;
        Ok(m)
    }

    /// The one pair of constants given, with both its members: its index in the order
    /// (lambda, mu), (young, poisson), (c_p, c_s) and its two values.
    fn given_pair(&self) -> Result<(usize, f64, f64), SceneError> {
        let pairs = [
            (self.lambda, self.mu),
            (self.young, self.poisson),
            (self.c_p, self.c_s),
        ];
        let given: Vec<usize> = (0..3)
            .filter(|&i| pairs[i].0.is_some() || pairs[i].1.is_some())
            .collect();
        const PAIRS: &str = "exactly one pair of (lambda, mu), (young, poisson) or (c_p, c_s), \
                             both members given";
        const NAMES: [(&str, &str); 3] = [("lambda", "mu"), ("young", "poisson"), ("c_p", "c_s")];
        // The constants given, by name ("lambda, mu and poisson").
        let named: Vec<&str> = (0..3)
            .flat_map(|i| {
                [
                    pairs[i].0.map(|_| NAMES[i].0),
                    pairs[i].1.map(|_| NAMES[i].1),
                ]
            })
            .flatten()
            .collect();
        let list = match &named[..] {
            [] => "no elastic constant".to_string(),
            [one] => one.to_string(),
            [init @ .., last] => format!("{} and {last}", init.join(", ")),
        };
        let [which] = given[..] else {
            return Err(SceneError::invalid(
                "material",
                format!("{list} given"),
                PAIRS,
            ));
        };
        let (Some(x), Some(y)) = pairs[which] else {
            return Err(SceneError::invalid(
                "material",
                format!("half a pair ({list} given)"),
                PAIRS,
            ));
        };
        Ok((which, x, y))
    }
}

/// `material.KEY` = `v` when it is finite.
fn finite(key: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SceneError::invalid(
            format!("material.{key}"),
            v,
            "a finite number",
        ))
    }
}

/// λ and μ of Young's modulus `x` and Poisson's ratio `y`.
fn lame_of_engineering(x: f64, y: f64) -> Result<(f64, f64), SceneError> {
    finite("young", x)?;
    finite("poisson", y)?;
    if x <= 0.0 {
        return Err(SceneError::invalid("material.young", x, "a number > 0"));
    }
    if !(y > -1.0 && y < 0.5) {
        return Err(SceneError::invalid(
            "material.poisson",
            y,
            "a number in (-1, 0.5) (positive shear and bulk moduli)",
        ));
    }
    Ok((x * y / ((1.0 + y) * (1.0 - 2.0 * y)), x / (2.0 * (1.0 + y))))
}

/// λ and μ of the wave speeds `x` = c_p and `y` = c_s at density `rho`.
fn lame_of_wave_speeds(x: f64, y: f64, rho: f64) -> Result<(f64, f64), SceneError> {
    finite("c_p", x)?;
    finite("c_s", y)?;
    if y <= 0.0 {
        return Err(SceneError::invalid("material.c_s", y, "a number > 0"));
    }
    let bound = 2.0 / 3.0f64.sqrt() * y;
    if x <= bound {
        return Err(SceneError::invalid(
            "material.c_p",
            x,
            format!(
                "a number > 2 c_s/sqrt(3) = {} (a positive bulk modulus)",
                Num(bound)
            ),
        ));
    }
    Ok((rho * (x * x - 2.0 * y * y), rho * y * y))
}

/// The shear modulus, the P-wave modulus and the density of `m` in [`MATERIAL_RANGE`], each
/// refused at the key a user changes to bring it into range: the given constant it grows
/// with (the first of the pair when both do). `which` is the pair given (as in
/// `given_pair`), `[x, y, rho]` its two values and the density.
fn moduli_in_range(m: &Material, which: usize, [x, y, rho]: [f64; 3]) -> Result<(), SceneError> {
    let keys = [
        ("lambda", "mu", "rho"),
        ("young", "young", "rho"),
        ("c_p", "c_s", "rho"),
    ][which];
    let given = |k: &str| match k {
        "lambda" => x,
        "young" | "c_p" if which > 0 => x,
        "rho" => rho,
        _ => y,
    };
    let [lo, hi] = MATERIAL_RANGE;
    for (key, what, v) in [
        (keys.1, "shear modulus mu", m.mu),
        (
            keys.0,
            "P-wave modulus lambda + 2 mu",
            m.lambda + 2.0 * m.mu,
        ),
        (keys.2, "density rho", m.rho),
    ] {
        if !(lo..=hi).contains(&v) {
            return Err(SceneError::invalid(
                format!("material.{key}"),
                given(key),
                format!(
                    "a value that makes the {what} (here {}) lie in [{}, {}] (the \
                     operators are computed in the scene's units, and beyond this range f64 \
                     cannot hold the squares of the moduli; change the units)",
                    Num(v),
                    Num(lo),
                    Num(hi)
                ),
            ));
        }
    }
    Ok(())
}

/// The shear modulus μ, the P-wave modulus λ + 2μ and the density ρ a scene may have, in its
/// own units.
///
/// The operators are computed in the scene's units: the Lamb scene's 7³ lattice with
/// λ = μ = ρ (wave speeds 1) had a finite critical step at 1e±150 and none (a zero or
/// infinite operator, "the operator is zero" after the assembly) at 1e±200, where products of
/// two moduli leave f64 (1e±154). [1e-60, 1e60] keeps such products nearly two hundred
/// decades inside; with [`crate::LENGTH_RANGE`], at the corners of the two ranges (the
/// smallest and largest spacing, each with the fastest and the slowest wave speed they allow)
/// the critical step of that lattice is the unit scene's scaled by dx/c, to 1e-6
/// (`unit::hostile::messages`). Steel in pascals and kilograms per cubic metre is 8e10 and
/// 7.85e3.
pub const MATERIAL_RANGE: [f64; 2] = [1e-60, 1e60];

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
    pub fn default_integrator(self) -> case::IntegratorKind {
        match self {
            Variant::Paper | Variant::Difference => case::IntegratorKind::CentralDifference,
            Variant::Galerkin => case::IntegratorKind::GeneralizedAlpha,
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

    /// Whether the formulation implements `fixed`, `symmetry` and `antisymmetry` faces
    /// (`galerkin` does not yet: free and transmitting faces only).
    pub fn supports_fixed_and_mirror_faces(self) -> bool {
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

/// The value type of the system operator L while stepping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// `f64` values (the assembled operator as it is).
    #[default]
    F64,
    /// L's block values rounded to `f32` at the start of the run, products accumulated in
    /// `f64` (state, forcing and every other operator stay `f64`): 40 bytes per block
    /// instead of 76, at a relative coefficient rounding of 6e-8. The store keeps `f64`.
    F32,
}

/// `[operators]`: how the stepping reads the operators.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorsSection {
    /// Default `f64`: the accuracy the assembly delivers; `f32` trades it for bytes moved
    /// per step (its cost in accuracy is measured by `spm study`).
    #[serde(default)]
    pub precision: Precision,
    /// Default `blocks` (9 values per 3×3 block, as assembled); `symmetric` stores exactly
    /// symmetric blocks as 6 values (the same products bit for bit); `stencil` stores the
    /// rows that repeat one interior stencil (to 1e-13 of max|L|) once. Bytes per step and
    /// speed: `spm bench`; accuracy: `spm study`.
    #[serde(default)]
    pub storage: spm_core::Storage,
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

impl SceneSpec {
    /// The lattice's points per axis, spacing per axis and largest spacing dx, from the box
    /// and `[lattice]` alone (nothing allocated).
    pub fn lattice_geometry(&self) -> Result<([usize; 3], [f64; 3], f64), SceneError> {
        let domain = self.domain()?;
        let dims = Particles::lattice_dims(&domain, self.lattice_spec()?, self.lattice.jitter)?;
        let size = domain.size();
        let spacing: [f64; 3] = std::array::from_fn(|i| size[i] / (dims[i] - 1) as f64);
        let dx = spacing.iter().cloned().fold(0.0, f64::max);
        Ok((dims, spacing, dx))
    }

    /// The box.
    pub fn domain(&self) -> Result<AxisBox, SceneError> {
        AxisBox::new(Vec3::from(self.domain.min), Vec3::from(self.domain.max))
    }

    /// The lattice description.
    pub fn lattice_spec(&self) -> Result<LatticeSpec, SceneError> {
        match (&self.lattice.n, self.lattice.spacing) {
            (Some(PointsPerSide::Same(n)), None) => Ok(LatticeSpec::PointsPerSide([*n; 3])),
            (Some(PointsPerSide::PerAxis(n)), None) => Ok(LatticeSpec::PointsPerSide(*n)),
            (None, Some(dx)) => Ok(LatticeSpec::Spacing(dx)),
            (Some(_), Some(_)) => Err(SceneError::invalid(
                "lattice",
                "n and spacing",
                "exactly one of lattice.n or lattice.spacing",
            )),
            (None, None) => Err(SceneError::invalid(
                "lattice",
                "neither n nor spacing",
                "exactly one of lattice.n or lattice.spacing",
            )),
        }
    }

    /// The material.
    pub fn material(&self) -> Result<Material, SceneError> {
        self.material.material()
    }

    /// The particles of the scene.
    pub fn particles(&self) -> Result<Particles, SceneError> {
        Particles::lattice(
            self.domain()?,
            self.lattice_spec()?,
            self.lattice.jitter,
            self.lattice.seed,
        )
    }

    /// Smoothing length h = h_over_dx · dx of the scene's lattice.
    pub fn smoothing_length(&self, particles: &Particles) -> f64 {
        self.kernel.h_over_dx * particles.dx()
    }
}

/// Fills `kernel.h_over_dx`, `filter.alpha`, `deconvolution.method`, `time.integrator` and
/// (for `galerkin`) `formulation.reciprocal_mass`, when the scene leaves them out, with the
/// defaults of its `formulation.variant` ([`Variant::default_h_over_dx`],
/// [`Variant::default_filter_alpha`], [`Variant::default_deconvolution`],
/// [`Variant::default_integrator`], [`Variant::default_reciprocal_mass`]), and `time.rho_b`
/// and `time.safety` of `generalized_alpha` (0 and [`case::GENERALIZED_ALPHA_SAFETY`]),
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
                .or_insert(toml::Value::Float(case::GENERALIZED_ALPHA_SAFETY));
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
