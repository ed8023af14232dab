//! The paper's formulation (Ding et al. 2005), the very weak kernel estimate, in the order
//! its quantities are computed: the geometric factors F^V, F^A of the support ball against
//! the box ([`geometry_factor`]); the weights V, A, α ([`weights`], on
//! [`crate::Weights`]); the stiffness term K·V, the boundary term Γ·A, the system operator L
//! and the traction trace B ([`stiffness`]); the filter Φ ([`filter`]) and the
//! de-convolution D ([`deconvolution`]) of the outputs; the forcing of point sources
//! ([`source`]); and a scene's whole operator set or
//! run operators, folded over symmetry planes (`set`). `difference` is this formulation
//! with the diagonal of L replaced ([`stiffness::Diagonal`]).

pub mod deconvolution;
pub mod filter;
pub mod geometry_factor;
pub(crate) mod set;
pub mod source;
pub mod stiffness;
pub mod weights;
