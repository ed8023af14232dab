//! What each face of the box is: free, transmitting, fixed or a mirror plane (the scene
//! file's `[boundary]` section, re-exported by [`crate::spec`]). It lives with the geometry
//! because the mirror images of [`super::symmetry`] are built from it.

use super::axis_box::Face;
use serde::{Deserialize, Serialize};

/// What a face of the box is (`[boundary]`, one key per face).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaceType {
    /// Traction-free unless a load acts on it (natural boundary condition, eq. 9).
    #[default]
    Free,
    /// Lysmer–Kuhlemeyer dashpots, eqs. (31)–(34).
    Transmitting,
    /// Prescribed displacement (eq. 30): zero, or a `[[displacements]]` entry.
    Fixed,
    /// Mirror plane: zero normal displacement and zero shear traction (mirror particles
    /// folded into the operators; `spm_scene::symmetry`).
    Symmetry,
    /// Anti-mirror plane: zero tangential displacement and zero normal traction.
    Antisymmetry,
    /// A damping layer outside the face (`[absorbing]`, `crate::spec::AbsorbingSection`),
    /// itself ended by the dashpots of a transmitting face.
    Absorbing,
}

/// `[boundary]`: the type of each face (default `free`). A point on an edge or corner
/// belongs to several faces; the precedence is fixed > (anti)symmetry > transmitting > free for
/// the point's constraints, while dashpots act per transmitting facet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySection {
    #[serde(default)]
    pub x_min: FaceType,
    #[serde(default)]
    pub x_max: FaceType,
    #[serde(default)]
    pub y_min: FaceType,
    #[serde(default)]
    pub y_max: FaceType,
    #[serde(default)]
    pub z_min: FaceType,
    #[serde(default)]
    pub z_max: FaceType,
}

impl BoundarySection {
    /// The type of a face.
    pub fn of(&self, face: Face) -> FaceType {
        match face {
            Face::XMin => self.x_min,
            Face::XMax => self.x_max,
            Face::YMin => self.y_min,
            Face::YMax => self.y_max,
            Face::ZMin => self.z_min,
            Face::ZMax => self.z_max,
        }
    }

    /// Whether any face has type `t`.
    pub fn any(&self, t: FaceType) -> bool {
        Face::ALL.iter().any(|&f| self.of(f) == t)
    }

    /// Whether the particles of `face` carry Lysmer–Kuhlemeyer dashpots: a transmitting
    /// face, or an absorbing one (whose layer's outer face is transmitting).
    pub fn has_dashpots(&self, face: Face) -> bool {
        matches!(self.of(face), FaceType::Transmitting | FaceType::Absorbing)
    }

    /// Whether any face carries dashpots ([`Self::has_dashpots`]).
    pub fn any_dashpots(&self) -> bool {
        Face::ALL.iter().any(|&f| self.has_dashpots(f))
    }

    /// Whether any face is a mirror plane (`symmetry` or `antisymmetry`).
    pub fn any_mirror(&self) -> bool {
        self.any(FaceType::Symmetry) || self.any(FaceType::Antisymmetry)
    }
}
