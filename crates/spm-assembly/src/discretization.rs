//! What every operator is evaluated from ([`Discretization`]), how to assemble
//! ([`AssemblyParams`]) and why an assembly fails ([`AssemblyError`]).

use crate::kernel::Kernel;
use spm_core::{Material, Par};
use spm_scene::spec::Formulation;
use spm_scene::{Neighbors, Particles, SceneError};

/// Everything an operator is evaluated from.
#[derive(Clone, Copy)]
pub struct Discretization<'a> {
    pub particles: &'a Particles,
    pub neighbors: &'a Neighbors,
    pub kernel: &'a dyn Kernel,
    /// Smoothing length h.
    pub h: f64,
    pub material: Material,
    pub formulation: Formulation,
}

impl Discretization<'_> {
    /// Support radius R = support·h (2h for the cubic spline).
    pub fn support_radius(&self) -> f64 {
        self.kernel.support() * self.h
    }
}

/// How to assemble.
#[derive(Clone, Copy, Debug)]
pub struct AssemblyParams {
    pub par: Par,
    /// Refuse to assemble when the estimated bytes exceed this; `None`: the machine's
    /// available memory (`MemAvailable` of /proc/meminfo), no limit where that is unknown.
    pub memory_limit: Option<u64>,
}

impl Default for AssemblyParams {
    fn default() -> Self {
        Self {
            par: Par::Rayon,
            memory_limit: None,
        }
    }
}

/// A failed assembly.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AssemblyError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The operators would not fit: the estimate and the limit, in bytes.
    #[error(
        "the operators of this scene need about {:.2} GB (estimate: {particles} particles, \
         about {pairs_per_particle:.0} neighbours each), above the limit of {:.2} GB; \
         reduce lattice.n or kernel.h_over_dx",
        *estimate as f64 / 1e9, *limit as f64 / 1e9
    )]
    TooLarge {
        estimate: u64,
        limit: u64,
        particles: u64,
        pairs_per_particle: f64,
    },
}
