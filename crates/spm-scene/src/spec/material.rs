//! `[material]`: the density and one pair of elastic constants, and the material they give
//! (each constant and each modulus in range, [`MATERIAL_RANGE`]).

use crate::error::SceneError;
use serde::{Deserialize, Serialize};
use spm_core::{Material, Num};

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
