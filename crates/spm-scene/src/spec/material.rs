//! `[material]`: the density and one pair of elastic constants, and the material they give
//! (each constant and each modulus in range, [`MATERIAL_RANGE`]), or a gridded model
//! ([`super::model`]).

use super::model::GriddedModel;
use crate::error::SceneError;
use serde::{Deserialize, Serialize};
use spm_core::{Material, Num};
use std::sync::Arc;

/// `[material]`: density and exactly one pair of elastic constants — Lamé (`lambda`, `mu`),
/// engineering (`young`, `poisson`) or wave speeds (`c_p`, `c_s`) — or, for the background
/// only, a gridded `model` file instead of all of them.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    /// A gridded model ([`super::model`]: `.npz` or SW4 rfile), its path relative to the
    /// scene file's directory; instead of `rho` and the constants.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// The model as read ([`super::SceneSpec::with_model`]); not part of the file.
    #[serde(skip)]
    pub grid: Option<Arc<GriddedModel>>,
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
}

impl MaterialSection {
    /// Lamé constants and density given directly.
    pub fn lame(lambda: f64, mu: f64, rho: f64) -> Self {
        Self {
            lambda: Some(lambda),
            mu: Some(mu),
            rho: Some(rho),
            ..Self::default()
        }
    }

    /// The material, from whichever pair of constants is given (exactly one pair).
    pub fn material(&self) -> Result<Material, SceneError> {
        self.material_at("material")
    }

    /// The material of a section at key `prefix` (`material`, `materials[2].material`),
    /// its errors at keys under that prefix.
    /// With a model: its first node's material once read ([`GriddedModel::first_material`]).
    pub fn material_at(&self, prefix: &str) -> Result<Material, SceneError> {
        if let Some(model) = &self.model {
            self.model_alone(prefix)?;
            return match &self.grid {
                Some(g) => Ok(g.first_material()),
                None => Err(SceneError::invalid(
                    format!("{prefix}.model"),
                    format!("\"{model}\" (not read)"),
                    "a model read before use (SceneSpec::with_model, relative to the scene \
                     file's directory)",
                )),
            };
        }
        let Some(rho) = self.rho else {
            return Err(SceneError::invalid(
                format!("{prefix}.rho"),
                "missing",
                "the density, a number > 0 (or, in [material], a model file)",
            ));
        };
        let (which, x, y) = self.given_pair(prefix)?;
        let (lambda, mu) = match which {
            0 => (x, y),
            1 => lame_of_engineering(prefix, x, y)?,
            _ => lame_of_wave_speeds(prefix, x, y, rho)?,
        };
        let m = Material::new(lambda, mu, rho)?;
        moduli_in_range(prefix, &m, which, [x, y, rho])?;
        Ok(m)
    }

    /// A model given at `prefix` with no density or constant beside it, and only as the
    /// background (`material`).
    pub(crate) fn model_alone(&self, prefix: &str) -> Result<(), SceneError> {
        let Some(model) = &self.model else {
            return Ok(());
        };
        if prefix != "material" {
            return Err(SceneError::invalid(
                format!("{prefix}.model"),
                format!("\"{model}\""),
                "a model in [material] only (the background); a region takes constants",
            ));
        }
        let named = [
            ("lambda", self.lambda),
            ("mu", self.mu),
            ("young", self.young),
            ("poisson", self.poisson),
            ("c_p", self.c_p),
            ("c_s", self.c_s),
            ("rho", self.rho),
        ];
        if let Some((name, v)) = named.iter().find_map(|(n, v)| v.map(|v| (n, v))) {
            return Err(SceneError::invalid(
                format!("{prefix}.{name}"),
                v,
                "no constant beside material.model (the model gives ρ, c_p and c_s everywhere)",
            ));
        }
        Ok(())
    }

    /// The one pair of constants given, with both its members: its index in the order
    /// (lambda, mu), (young, poisson), (c_p, c_s) and its two values.
    fn given_pair(&self, prefix: &str) -> Result<(usize, f64, f64), SceneError> {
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
            return Err(SceneError::invalid(prefix, format!("{list} given"), PAIRS));
        };
        let (Some(x), Some(y)) = pairs[which] else {
            return Err(SceneError::invalid(
                prefix,
                format!("half a pair ({list} given)"),
                PAIRS,
            ));
        };
        Ok((which, x, y))
    }
}

/// `material.KEY` = `v` when it is finite.
fn finite(prefix: &str, key: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SceneError::invalid(
            format!("{prefix}.{key}"),
            v,
            "a finite number",
        ))
    }
}

/// λ and μ of Young's modulus `x` and Poisson's ratio `y`.
fn lame_of_engineering(prefix: &str, x: f64, y: f64) -> Result<(f64, f64), SceneError> {
    finite(prefix, "young", x)?;
    finite(prefix, "poisson", y)?;
    if x <= 0.0 {
        return Err(SceneError::invalid(
            format!("{prefix}.young"),
            x,
            "a number > 0",
        ));
    }
    if !(y > -1.0 && y < 0.5) {
        return Err(SceneError::invalid(
            format!("{prefix}.poisson"),
            y,
            "a number in (-1, 0.5) (positive shear and bulk moduli)",
        ));
    }
    Ok((x * y / ((1.0 + y) * (1.0 - 2.0 * y)), x / (2.0 * (1.0 + y))))
}

/// λ and μ of the wave speeds `x` = c_p and `y` = c_s at density `rho`.
fn lame_of_wave_speeds(prefix: &str, x: f64, y: f64, rho: f64) -> Result<(f64, f64), SceneError> {
    finite(prefix, "c_p", x)?;
    finite(prefix, "c_s", y)?;
    if y <= 0.0 {
        return Err(SceneError::invalid(
            format!("{prefix}.c_s"),
            y,
            "a number > 0",
        ));
    }
    let bound = 2.0 / 3.0f64.sqrt() * y;
    if x <= bound {
        return Err(SceneError::invalid(
            format!("{prefix}.c_p"),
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
fn moduli_in_range(
    prefix: &str,
    m: &Material,
    which: usize,
    [x, y, rho]: [f64; 3],
) -> Result<(), SceneError> {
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
                format!("{prefix}.{key}"),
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

/// `[[materials]]`: a region of the domain with its own material, over the background
/// `[material]`; a later entry over earlier ones where they overlap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialRegionSpec {
    pub region: RegionSpec,
    /// The region's material, in any parametrisation `[material]` accepts.
    pub material: MaterialSection,
}

/// Where a `[[materials]]` entry applies: half-open, so regions that share a face tile
/// without overlap (a point on the shared face belongs to the upper or outer-max side).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum RegionSpec {
    /// z_min ≤ z < z_max (a layer of the whole box).
    Layer { z_min: f64, z_max: f64 },
    /// min ≤ x < max on every axis.
    Box { min: [f64; 3], max: [f64; 3] },
    /// |x − centre| < radius.
    Sphere { centre: [f64; 3], radius: f64 },
}

impl RegionSpec {
    /// Whether the region holds `x`.
    pub fn contains(&self, x: [f64; 3]) -> bool {
        match *self {
            RegionSpec::Layer { z_min, z_max } => x[2] >= z_min && x[2] < z_max,
            RegionSpec::Box { min, max } => (0..3).all(|a| x[a] >= min[a] && x[a] < max[a]),
            RegionSpec::Sphere { centre, radius } => {
                (0..3).map(|a| (x[a] - centre[a]).powi(2)).sum::<f64>() < radius * radius
            }
        }
    }
}

/// The material at every point of a scene: the background (a material, or a gridded
/// model) and the `[[materials]]` regions over it, later ones first.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialField {
    /// The background material; with a `model`, its first node's (a stand-in where one
    /// material is asked for: the model is the background everywhere).
    pub background: Material,
    /// The gridded background (`material.model`), when given.
    pub model: Option<Arc<GriddedModel>>,
    pub regions: Vec<(RegionSpec, Material)>,
    /// The scene's box when absorbing layers lie outside it: a point outside takes the
    /// material of its nearest point in the box (the layers extrude the box's material).
    pub extrude: Option<([f64; 3], [f64; 3])>,
}

/// Samples per axis of a cell's material average (a cell cut by an interface: its volume
/// fractions to 1/(2·SAMPLES) of the cell's width; exact for interfaces on sample planes).
pub const CELL_SAMPLES: usize = 8;

impl MaterialField {
    /// A homogeneous field.
    pub fn uniform(m: Material) -> Self {
        Self {
            background: m,
            model: None,
            regions: Vec::new(),
            extrude: None,
        }
    }

    /// `x`, moved to its nearest point of the box [`Self::extrude`] when there is one; a
    /// point beyond a max face to 1e-9 of the box's width inside it, so that a half-open
    /// region which ends on that face (`[min, max)`) extrudes its own material.
    fn clamped(&self, x: [f64; 3]) -> [f64; 3] {
        match &self.extrude {
            None => x,
            Some((lo, hi)) => std::array::from_fn(|k| {
                if x[k] > hi[k] {
                    hi[k] - 1e-9 * (hi[k] - lo[k])
                } else {
                    x[k].max(lo[k])
                }
            }),
        }
    }

    /// No region and no model: one material everywhere (the operators of a homogeneous
    /// scene).
    pub fn is_homogeneous(&self) -> bool {
        self.regions.is_empty() && self.model.is_none()
    }

    /// Index of the material at `x`: 0 the background, i + 1 region i.
    fn index_at(&self, x: [f64; 3]) -> usize {
        let x = self.clamped(x);
        self.regions
            .iter()
            .rposition(|(r, _)| r.contains(x))
            .map_or(0, |i| i + 1)
    }

    fn material(&self, index: usize) -> &Material {
        match index {
            0 => &self.background,
            i => &self.regions[i - 1].1,
        }
    }

    /// The material at `x`.
    pub fn at(&self, x: [f64; 3]) -> Material {
        match (self.index_at(x), &self.model) {
            (0, Some(model)) => model.at(self.clamped(x)),
            (i, _) => *self.material(i),
        }
    }

    /// Every material of the regions, with the background's when there is no model.
    pub fn materials(&self) -> impl Iterator<Item = &Material> {
        let background = self.model.is_none().then_some(&self.background);
        background
            .into_iter()
            .chain(self.regions.iter().map(|(_, m)| m))
    }

    /// The range [min, max] of `f` over the regions and the background (a model's node
    /// range, which bounds its interpolated values).
    fn range(&self, f: fn(&Material) -> f64, model: Option<[f64; 2]>) -> [f64; 2] {
        let init = model.unwrap_or([f64::INFINITY, f64::NEG_INFINITY]);
        self.materials()
            .map(f)
            .fold(init, |[lo, hi], v| [lo.min(v), hi.max(v)])
    }

    /// The slowest shear speed of the field (what sets the points per wavelength).
    pub fn slowest_c_s(&self) -> f64 {
        self.range(Material::c_s, self.model.as_ref().map(|m| m.ranges().c_s))[0]
    }

    /// The fastest shear speed of the field.
    pub fn fastest_c_s(&self) -> f64 {
        self.range(Material::c_s, self.model.as_ref().map(|m| m.ranges().c_s))[1]
    }

    /// The fastest P speed of the field.
    pub fn fastest_c_p(&self) -> f64 {
        self.range(Material::c_p, self.model.as_ref().map(|m| m.ranges().c_p))[1]
    }

    /// The effective material of the box [lo, hi] (an integration cell), from its
    /// [`CELL_SAMPLES`]³ midpoint samples: the material itself when every sample has it
    /// (bit for bit); else the volume-weighted harmonic means of μ and λ and the arithmetic
    /// mean of ρ (Moczo, Kristek, Vavryčuk, Archuleta & Halada 2002) — of λ when every
    /// sample's λ is positive; otherwise of the bulk modulus κ = λ + 2μ/3 (always positive),
    /// λ = κ̄ − 2μ̄/3 (a harmonic mean of values of both signs is undefined).
    ///
    /// With a model, each sample's material is the model's there (or its region's); the
    /// same means, the material itself when every sample's is the same bit for bit.
    pub fn cell_average(&self, lo: [f64; 3], hi: [f64; 3]) -> Material {
        if let Some(model) = &self.model {
            return self.sampled_average(model, lo, hi);
        }
        let q = CELL_SAMPLES;
        let mut counts = vec![0usize; self.regions.len() + 1];
        for k in 0..q {
            for j in 0..q {
                for i in 0..q {
                    let at =
                        |a: usize, s: usize| lo[a] + (hi[a] - lo[a]) * (s as f64 + 0.5) / q as f64;
                    counts[self.index_at([at(0, i), at(1, j), at(2, k)])] += 1;
                }
            }
        }
        let total = (q * q * q) as f64;
        if let Some(only) = counts.iter().position(|&c| c == q * q * q) {
            return *self.material(only);
        }
        let mean = |f: &dyn Fn(&Material) -> f64| -> f64 {
            counts
                .iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .map(|(i, &c)| c as f64 / total * f(self.material(i)))
                .sum()
        };
        let rho = mean(&|m| m.rho);
        let mu = 1.0 / mean(&|m| 1.0 / m.mu);
        let all_positive = counts
            .iter()
            .enumerate()
            .all(|(i, &c)| c == 0 || self.material(i).lambda > 0.0);
        let lambda = if all_positive {
            1.0 / mean(&|m| 1.0 / m.lambda)
        } else {
            1.0 / mean(&|m| 1.0 / (m.lambda + 2.0 * m.mu / 3.0)) - 2.0 * mu / 3.0
        };
        Material::new(lambda, mu, rho).expect("means of valid materials are valid")
    }

    /// [`Self::cell_average`] over a model: the means of every sample's own material.
    fn sampled_average(&self, model: &GriddedModel, lo: [f64; 3], hi: [f64; 3]) -> Material {
        let q = CELL_SAMPLES;
        let at = |a: usize, s: usize| lo[a] + (hi[a] - lo[a]) * (s as f64 + 0.5) / q as f64;
        let mut first: Option<Material> = None;
        let mut uniform = true;
        let (mut rho, mut inv_mu, mut inv_lambda, mut inv_kappa) = (0.0, 0.0, 0.0, 0.0);
        let mut all_positive = true;
        for k in 0..q {
            for j in 0..q {
                for i in 0..q {
                    let x = [at(0, i), at(1, j), at(2, k)];
                    let m = match self.index_at(x) {
                        0 => model.at(self.clamped(x)),
                        r => *self.material(r),
                    };
                    match first {
                        None => first = Some(m),
                        Some(f) => uniform &= f == m,
                    }
                    rho += m.rho;
                    inv_mu += 1.0 / m.mu;
                    all_positive &= m.lambda > 0.0;
                    inv_lambda += 1.0 / m.lambda;
                    inv_kappa += 1.0 / (m.lambda + 2.0 * m.mu / 3.0);
                }
            }
        }
        if uniform {
            return first.expect("samples");
        }
        let total = (q * q * q) as f64;
        let mu = total / inv_mu;
        let lambda = if all_positive {
            total / inv_lambda
        } else {
            total / inv_kappa - 2.0 * mu / 3.0
        };
        Material::new(lambda, mu, rho / total).expect("means of valid materials are valid")
    }
}
