//! `[time]`: the duration, the step and the integrator.

use serde::{Deserialize, Serialize};

/// The time step: a number, or `"auto"` = `safety` · Δt_c.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DtSpec {
    Fixed(f64),
    Auto(AutoWord),
}

impl<'de> Deserialize<'de> for DtSpec {
    /// A number or the word `auto`; anything else is refused with what `time.dt` must be
    /// (not serde's "did not match any variant of untagged enum").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, Unexpected, Visitor};
        struct V;
        impl Visitor<'_> for V {
            type Value = DtSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a time step > 0 in the scene's time unit")
            }
            fn visit_f64<E: Error>(self, x: f64) -> Result<DtSpec, E> {
                Ok(DtSpec::Fixed(x))
            }
            fn visit_i64<E: Error>(self, n: i64) -> Result<DtSpec, E> {
                Ok(DtSpec::Fixed(n as f64))
            }
            fn visit_u64<E: Error>(self, n: u64) -> Result<DtSpec, E> {
                Ok(DtSpec::Fixed(n as f64))
            }
            fn visit_str<E: Error>(self, s: &str) -> Result<DtSpec, E> {
                match s {
                    "auto" => Ok(DtSpec::Auto(AutoWord::Auto)),
                    _ => Err(E::invalid_value(Unexpected::Str(s), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// The word `auto`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoWord {
    Auto,
}

impl Default for DtSpec {
    fn default() -> Self {
        DtSpec::Auto(AutoWord::Auto)
    }
}

/// `[time]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSection {
    /// Simulated time; records cover [0, duration]. Default 10: the paper's Figs. 2–5 and
    /// the Rayleigh pulse's passage at the farthest default receiver (r = 2.5) well after
    /// the load ends (t = 2).
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// `"auto"` (default) or a step in the scene's time unit.
    #[serde(default)]
    pub dt: DtSpec,
    /// Δt = safety · Δt_c when `dt = "auto"` (Δt_c of the scene's integrator). Default 0.5
    /// with central differences: the paper's formulation has complex eigenvalues, and with
    /// its filter (α = 0.1) a prototype stayed bounded to t = 200 at 0.5 Δt_c but not near
    /// Δt_c (FORMULATION.md). With generalized-α [`GENERALIZED_ALPHA_SAFETY`].
    #[serde(default = "default_safety")]
    pub safety: f64,
    /// Run even when Δt > Δt_c (to study instability); default false: refused.
    #[serde(default)]
    pub allow_unstable: bool,
    /// The time-stepping scheme; its default is the formulation's (`default_integrator` of
    /// [`super::Variant`]).
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// `generalized_alpha` only: the spectral radius ρ_b ∈ [0, 1) at the bifurcation
    /// frequency (0: the most dissipation of the top of the spectrum, filled in when left
    /// out; → 1: none). Refused with `central_difference`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_b: Option<f64>,
    /// The most steps a run may take (`spm check` and `spm run` refuse more). Default 10⁸,
    /// a guard against a duration in the wrong unit: 10⁸ steps of the default 15³ scene
    /// take about a day on two cores; raise it for longer runs.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
}

fn default_max_steps() -> u64 {
    100_000_000
}

/// `time.integrator`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Central differences, the paper's eq. (23): second order, non-dissipative,
    /// Δt_c = 2/ω_max.
    #[default]
    CentralDifference,
    /// Explicit generalized-α (Hulbert & Chung 1996): second order, one mat-vec per step,
    /// damps the top of the spectrum by `time.rho_b`; Δt_c = Ω_crit(ρ_b)/ω_max
    /// (1.549/ω_max at ρ_b = 0). Not with the paper's filter (`filter.alpha` must be 0).
    GeneralizedAlpha,
}

impl IntegratorKind {
    /// The scene-file word.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::CentralDifference => "central_difference",
            IntegratorKind::GeneralizedAlpha => "generalized_alpha",
        }
    }
}

fn default_duration() -> f64 {
    10.0
}
fn default_safety() -> f64 {
    0.5
}

/// The default `time.safety` of `generalized_alpha`: 0.65, which puts the top of the
/// spectrum at Ω = ω_max Δt ≈ 1 (0.65 · 1.549 at ρ_b = 0), where ρ_b = 0 damps it by 0.82 per
/// step. On the Lamb scene (galerkin, h/dx 0.65) 0.65 was better than 0.5 at 15³, 22³ and
/// 29³ and no worse than 0.8 / 0.9 but at 15³ (docs/galerkin.md).
pub const GENERALIZED_ALPHA_SAFETY: f64 = 0.65;

impl Default for TimeSection {
    fn default() -> Self {
        Self {
            duration: default_duration(),
            dt: DtSpec::default(),
            safety: default_safety(),
            allow_unstable: false,
            integrator: IntegratorKind::default(),
            rho_b: None,
            max_steps: default_max_steps(),
        }
    }
}
