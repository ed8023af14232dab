//! The scene file: TOML, every key documented, unknown keys rejected.
//!
//! Errors name the dotted key path (`lattice.n`, `kernel.h_over_dx`) and what was expected.
//! [`SceneSpec::parse_with_overrides`] applies `KEY=VALUE` overrides (the CLI's `--set`) to
//! any key by its dotted path before validation.

use crate::{AxisBox, LatticeSpec, Particles, SceneError};
use serde::{Deserialize, Serialize};
use spm_core::{Material, Vec3};

/// The embedded default scene: the paper's Section 7 test.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../scenes/paper_lamb.toml");

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub domain: DomainSpec,
    pub lattice: LatticeSection,
    pub kernel: KernelSection,
    pub material: MaterialSection,
    #[serde(default)]
    pub formulation: Formulation,
    #[serde(default)]
    pub filter: FilterSection,
    #[serde(default)]
    pub deconvolution: DeconvolutionSection,
}

/// `[domain]`: the box `[min, max]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// `n = 15` or `n = [40, 40, 3]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PointsPerSide {
    Same(usize),
    PerAxis([usize; 3]),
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

/// `[material]`: Lamé constants and density.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    pub lambda: f64,
    pub mu: f64,
    pub rho: f64,
}

/// Which formulation (one today: the paper's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Eqs. (15)–(29) of the paper, with the options below.
    #[default]
    Paper,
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

/// `[formulation]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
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
}

/// `[filter]`: the smoothing filter of eq. (35).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSection {
    /// α_f ∈ [0, 1]; 0 (the default) means no filter and no filter operator.
    #[serde(default)]
    pub alpha: f64,
}

/// De-convolution methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeconvolutionMethod {
    /// No de-convolution, no D operator.
    #[default]
    None,
    /// Eq. (38): one Jacobi step.
    Eq38,
}

/// `[deconvolution]`.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeconvolutionSection {
    #[serde(default)]
    pub method: DeconvolutionMethod,
}

impl SceneSpec {
    /// The embedded default scene (the paper's test).
    pub fn paper_default() -> Self {
        Self::parse(DEFAULT_SCENE_TOML).expect("the embedded default scene is valid")
    }

    /// Parses and validates a scene file.
    pub fn parse(text: &str) -> Result<Self, SceneError> {
        Self::parse_with_overrides(text, &[])
    }

    /// Parses a scene file, applies `KEY=VALUE` overrides by dotted path (values in TOML
    /// syntax; a bare word is taken as a string), then validates.
    pub fn parse_with_overrides(text: &str, overrides: &[String]) -> Result<Self, SceneError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| SceneError::Parse(e.to_string()))?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let spec: SceneSpec = serde_path_to_error::deserialize(table).map_err(|e| {
            let path = e.path().to_string();
            SceneError::Parse(format!(
                "{}: {}",
                if path == "." {
                    "(top level)".into()
                } else {
                    path
                },
                e.into_inner()
            ))
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// The scene as a TOML file (parses back to an equal scene).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a SceneSpec serialises")
    }

    /// Checks every value range that the types do not (the first problem found).
    pub fn validate(&self) -> Result<(), SceneError> {
        self.domain()?;
        Particles::lattice_dims(&self.domain()?, self.lattice_spec()?, self.lattice.jitter)?;
        let h = self.kernel.h_over_dx;
        if !(h.is_finite() && h > 0.0) {
            return Err(SceneError::invalid(
                "kernel.h_over_dx",
                h,
                "a finite number > 0",
            ));
        }
        self.material()?;
        let a = self.filter.alpha;
        if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
            return Err(SceneError::invalid("filter.alpha", a, "a number in [0, 1]"));
        }
        Ok(())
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
        Ok(Material::new(
            self.material.lambda,
            self.material.mu,
            self.material.rho,
        )?)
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

/// Sets `key.path = value` in a TOML table; the value is parsed as TOML, falling back to a
/// string for bare words (`--set formulation.variant=paper`).
fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), SceneError> {
    let Some((key, raw)) = assignment.split_once('=') else {
        return Err(SceneError::invalid(
            "--set",
            assignment,
            "KEY=VALUE with a dotted KEY",
        ));
    };
    let key = key.trim();
    let raw = raw.trim();
    let value: toml::Value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("the key just written"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(SceneError::invalid(
            "--set",
            assignment,
            "a dotted key such as lattice.n",
        ));
    }
    let mut cur = table;
    for (i, p) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            cur.insert((*p).to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry((*p).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(SceneError::invalid(
                    format!("--set {key}"),
                    raw,
                    format!("`{}` is not a table", parts[..=i].join(".")),
                ))
            }
        };
    }
    unreachable!("split always yields one part")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_is_the_paper_test_and_round_trips() {
        let s = SceneSpec::paper_default();
        let p = s.particles().unwrap();
        assert_eq!(p.len(), 15 * 15 * 15);
        assert_eq!(p.dx(), 0.5);
        assert_eq!(s.material().unwrap(), Material::new(1.0, 1.0, 1.0).unwrap());
        assert_eq!(SceneSpec::parse(&s.to_toml()).unwrap(), s);
    }

    #[test]
    fn overrides_and_errors_name_the_key() {
        let s = SceneSpec::parse_with_overrides(
            DEFAULT_SCENE_TOML,
            &[
                "lattice.n=9".into(),
                "kernel.h_over_dx=1.5".into(),
                "formulation.shepard=all".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.lattice.n, Some(PointsPerSide::Same(9)));
        assert_eq!(s.kernel.h_over_dx, 1.5);
        assert_eq!(s.formulation.shepard, Shepard::All);
        let cases = [
            ("kernel.h_over_dx=0", "kernel.h_over_dx"),
            ("kernel.h_over_dx=-1", "kernel.h_over_dx"),
            ("kernel.h_over_dx=nan", "kernel.h_over_dx"),
            ("lattice.n=1", "lattice.n[0]"),
            ("material.mu=0", "material.mu"),
            ("material.lambda=-0.7", "material.lambda"),
            ("material.rho=-1", "material.rho"),
            ("domain.max=[7,0,7]", "domain.max[1]"),
            ("filter.alpha=2", "filter.alpha"),
            ("kernel.h_oer_dx=1", "kernel"),
            ("formulation.shepard=sometimes", "formulation.shepard"),
            ("lattice.n=\"x\"", "lattice.n"),
        ];
        for (o, key) in cases {
            let e = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &[o.to_string()])
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(key),
                "override {o}: error `{e}` does not name {key}"
            );
        }
    }
}
