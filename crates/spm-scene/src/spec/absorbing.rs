//! `[absorbing]`: the damping layers added outside the faces of type `absorbing`.
//!
//! A face of type `absorbing` gets a layer of `width` lattice spacings *outside* the scene's
//! box (`[domain]`, the region of interest: its particles, receivers, sources and loads are
//! those of the same scene without the layer). The lattice goes on into the layer with the
//! same spacing, the material is the one of the nearest point of the box (extruded), and the
//! layer's own outer face has the Lysmer–Kuhlemeyer dashpots of a `transmitting` face.
//!
//! In the layer the equations of motion gain a mass-proportional damping,
//!
//! <div>$$ M \ddot u + M D \dot u = K u + f, \qquad D = \operatorname{diag} d(x_I), $$</div>
//!
//! i.e. ü + D u̇ = M⁻¹K u + M⁻¹f: D joins the diagonal dashpot coefficients C of the
//! integrators (spm-time), so a step stays one mat-vec and central differences' and
//! generalized-α's treatment of C (stable for any C ≥ 0) applies unchanged. With
//! `galerkin`'s reciprocal mass the damped particles keep their lumped mass (as the
//! particles of a transmitting face do), so M is diagonal where D acts, M D is symmetric
//! positive semi-definite and the energy ½u̇ᵀMu̇ + ½uᵀ(−K)u can only decrease.
//!
//! The profile, per face with layer thickness L = width · spacing along its normal and
//! ξ ∈ [0, 1] a point's distance outside the box over L (Cerjan, Kosloff, Kosloff & Reshef
//! 1985, *Geophysics* 50, 705–708, give the sponge; this is its mass-proportional form):
//!
//! <div>$$ d(x) = \sum_{\text{faces}} d_{\max}\, \xi^{p}, \qquad
//! d_{\max} = \frac{(p + 1)\, c_p \ln(1/R)}{L}. $$</div>
//!
//! A plane wave ü + d u̇ = c² u'' with ω ≫ d decays as exp(−∫ d/(2c) dx), so the layer
//! alone, crossed twice at normal incidence, returns exp(−∫₀ᴸ d dx / c) = R of the
//! amplitude for c = c_p (S waves, slower, are damped more); `reflection` is that R. c_p is
//! the P speed of the material at the particle.

use crate::error::SceneError;
use serde::{Deserialize, Serialize};
use spm_core::Num;

/// `[absorbing]`: the layers of the faces of type `absorbing`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AbsorbingSection {
    /// Thickness of each layer in lattice spacings of its face's normal axis (default
    /// [`DEFAULT_WIDTH`]); instead of `thickness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<usize>,
    /// Thickness of each layer as a length, rounded up to whole spacings; instead of `width`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// Exponent p of the profile d = d_max ξ^p (default [`DEFAULT_POWER`]).
    #[serde(default = "default_power")]
    pub power: f64,
    /// The normal-incidence round-trip reflection R of the damping alone, which sets d_max
    /// (default [`DEFAULT_REFLECTION`]).
    #[serde(default = "default_reflection")]
    pub reflection: f64,
}

/// Default layer width in spacings (docs/absorbing.md: 10 spacings cost 3.8× the particles
/// of the 29³ Lamb scene with five absorbing faces and cut its late-time residual at x5 and
/// x6 3× and 4.6×).
pub const DEFAULT_WIDTH: usize = 10;
/// Default profile exponent: quadratic, the classic choice for damping and PML profiles
/// (continuous with its first derivative at the box's face, so the profile itself reflects
/// little).
pub const DEFAULT_POWER: f64 = 2.0;
/// Default reflection of the damping alone at normal incidence. The layer's outer face has
/// dashpots, which absorb normal incidence themselves, and a stronger damping reflects more
/// from its own gradient: on the Lamb scene at 29³ with 10 spacings the late-time residual
/// at x6 fell from 4.2 % (R = 10⁻³) through 3.0 % (10⁻²) to 1.9 % (0.1) and 1.4 % (0.3)
/// (docs/absorbing.md).
pub const DEFAULT_REFLECTION: f64 = 0.1;

fn default_power() -> f64 {
    DEFAULT_POWER
}
fn default_reflection() -> f64 {
    DEFAULT_REFLECTION
}

impl Default for AbsorbingSection {
    fn default() -> Self {
        Self {
            width: None,
            thickness: None,
            power: DEFAULT_POWER,
            reflection: DEFAULT_REFLECTION,
        }
    }
}

impl AbsorbingSection {
    /// Whether every key has its default (then the section is not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The layer's width in spacings on an axis of lattice spacing `spacing`.
    pub fn width_in(&self, spacing: f64) -> usize {
        match (self.width, self.thickness) {
            (Some(w), _) => w,
            (None, Some(t)) => (t / spacing * (1.0 - 1e-12)).ceil().max(1.0) as usize,
            (None, None) => DEFAULT_WIDTH,
        }
    }

    /// The ranges of the keys (`problem` reports the first).
    pub fn problem(&self) -> Result<(), SceneError> {
        if self.width.is_some() && self.thickness.is_some() {
            return Err(SceneError::invalid(
                "absorbing",
                "width and thickness",
                "at most one of absorbing.width (spacings) or absorbing.thickness (a length)",
            ));
        }
        if let Some(w) = self.width {
            if !(1..=1000).contains(&w) {
                return Err(SceneError::invalid(
                    "absorbing.width",
                    w,
                    "an integer in [1, 1000] (lattice spacings)",
                ));
            }
        }
        if let Some(t) = self.thickness {
            if !(t.is_finite() && t > 0.0) {
                return Err(SceneError::invalid(
                    "absorbing.thickness",
                    t,
                    "a finite length > 0",
                ));
            }
        }
        let p = self.power;
        if !(p.is_finite() && (0.0..=8.0).contains(&p) && p > 0.0) {
            return Err(SceneError::invalid(
                "absorbing.power",
                p,
                "a number in (0, 8] (the profile's exponent)",
            ));
        }
        let r = self.reflection;
        if !(r.is_finite() && r > 0.0 && r < 1.0) {
            return Err(SceneError::invalid(
                "absorbing.reflection",
                r,
                format!(
                    "a number in (0, 1) (the damping's normal-incidence reflection; {} by default)",
                    Num(DEFAULT_REFLECTION)
                ),
            ));
        }
        Ok(())
    }

    /// d_max of a layer of thickness `length` for the P speed `c_p`.
    pub fn d_max(&self, c_p: f64, length: f64) -> f64 {
        (self.power + 1.0) * c_p * (1.0 / self.reflection).ln() / length
    }
}
