//! Gauss–Legendre quadrature: the rule is spm-core's ([`spm_core::quadrature`]), kept here
//! under its old path.

pub use spm_core::quadrature::GaussLegendre;
