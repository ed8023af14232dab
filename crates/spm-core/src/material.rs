use serde::{Deserialize, Serialize};

/// An isotropic linear elastic material: Lamé constants λ, μ (Pa) and density ρ (kg/m³),
/// eq. (6) of Ding et al. (2005).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// First Lamé constant λ.
    pub lambda: f64,
    /// Shear modulus μ.
    pub mu: f64,
    /// Density ρ.
    pub rho: f64,
}

/// A material parameter out of its admissible range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MaterialError {
    /// A parameter is NaN or infinite.
    #[error("material.{name} = {}: expected a finite number", crate::Num(*value))]
    NonFinite { name: &'static str, value: f64 },
    /// μ ≤ 0: no shear stiffness.
    #[error("material.mu = {}: expected a number > 0 (the shear modulus)", crate::Num(*mu))]
    ShearModulus { mu: f64 },
    /// λ ≤ −2μ/3: the bulk modulus λ + 2μ/3 is not positive.
    #[error(
        "material.lambda = {}: expected a number > -2*mu/3 = {} (a positive bulk modulus)",
        crate::Num(*lambda),
        crate::Num(*bound)
    )]
    BulkModulus { lambda: f64, bound: f64 },
    /// ρ ≤ 0.
    #[error("material.rho = {}: expected a number > 0 (the density)", crate::Num(*rho))]
    Density { rho: f64 },
}

impl Material {
    /// A validated material.
    pub fn new(lambda: f64, mu: f64, rho: f64) -> Result<Self, MaterialError> {
        let m = Self { lambda, mu, rho };
        m.validate()?;
        Ok(m)
    }

    /// Checks finiteness, μ > 0, λ > −2μ/3 (positive bulk modulus) and ρ > 0.
    pub fn validate(&self) -> Result<(), MaterialError> {
        for (name, value) in [("lambda", self.lambda), ("mu", self.mu), ("rho", self.rho)] {
            if !value.is_finite() {
                return Err(MaterialError::NonFinite { name, value });
            }
        }
        if self.mu <= 0.0 {
            return Err(MaterialError::ShearModulus { mu: self.mu });
        }
        let bound = -2.0 * self.mu / 3.0;
        if self.lambda <= bound {
            return Err(MaterialError::BulkModulus {
                lambda: self.lambda,
                bound,
            });
        }
        if self.rho <= 0.0 {
            return Err(MaterialError::Density { rho: self.rho });
        }
        Ok(())
    }

    /// Dilatational wave speed c_p = sqrt((λ + 2μ)/ρ).
    pub fn c_p(&self) -> f64 {
        ((self.lambda + 2.0 * self.mu) / self.rho).sqrt()
    }

    /// Shear wave speed c_s = sqrt(μ/ρ).
    pub fn c_s(&self) -> f64 {
        (self.mu / self.rho).sqrt()
    }

    /// Poisson's ratio ν = λ / (2(λ + μ)).
    pub fn poisson(&self) -> f64 {
        self.lambda / (2.0 * (self.lambda + self.mu))
    }

    /// Stress σ = 2μ ε + λ tr(ε) I of a symmetric strain, eq. (6).
    pub fn stress(&self, strain: &crate::Mat3) -> crate::Mat3 {
        strain * (2.0 * self.mu) + crate::Mat3::identity() * (self.lambda * strain.trace())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_each_bad_parameter_by_name() {
        assert!(matches!(
            Material::new(1.0, 0.0, 1.0),
            Err(MaterialError::ShearModulus { .. })
        ));
        assert!(matches!(
            Material::new(-1.0, 1.0, 1.0),
            Err(MaterialError::BulkModulus { .. })
        ));
        assert!(matches!(
            Material::new(1.0, 1.0, 0.0),
            Err(MaterialError::Density { .. })
        ));
        let e = Material::new(f64::NAN, 1.0, 1.0).unwrap_err();
        assert!(e.to_string().contains("material.lambda"), "{e}");
        // λ slightly above −2μ/3 is legal (auxetic but stable).
        assert!(Material::new(-0.6, 1.0, 1.0).is_ok());
    }

    #[test]
    fn wave_speeds_of_the_paper_material() {
        let m = Material::new(1.0, 1.0, 1.0).unwrap();
        assert_eq!(m.c_p(), 3f64.sqrt());
        assert_eq!(m.c_s(), 1.0);
        assert_eq!(m.poisson(), 0.25);
    }
}
