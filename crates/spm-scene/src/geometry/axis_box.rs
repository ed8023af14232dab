//! The axis-aligned box Ω of every scene and its six faces.

use crate::error::SceneError;
use spm_core::{Num, Vec3};

/// An axis-aligned box `[min, max]`, the domain Ω of every scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisBox {
    pub min: Vec3,
    pub max: Vec3,
}

/// One of the six faces of an [`AxisBox`]; `index()` orders them x−, x+, y−, y+, z−, z+.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Face {
    XMin,
    XMax,
    YMin,
    YMax,
    ZMin,
    ZMax,
}

impl Face {
    /// All faces in index order.
    pub const ALL: [Face; 6] = [
        Face::XMin,
        Face::XMax,
        Face::YMin,
        Face::YMax,
        Face::ZMin,
        Face::ZMax,
    ];

    /// 0..6 in the order of [`Face::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
    /// The face of `axis` (0, 1, 2) on the `max` side or not.
    pub fn of(axis: usize, max_side: bool) -> Face {
        Face::ALL[2 * axis + max_side as usize]
    }
    /// The axis the face is normal to.
    pub fn axis(self) -> usize {
        self.index() / 2
    }
    /// Whether the face is the `max` side of its axis.
    pub fn is_max(self) -> bool {
        self.index() % 2 == 1
    }
    /// Outward unit normal.
    pub fn normal(self) -> Vec3 {
        let mut n = Vec3::zeros();
        n[self.axis()] = if self.is_max() { 1.0 } else { -1.0 };
        n
    }
    /// Scene-file name: `x_min`, `x_max`, …, `z_max`.
    pub fn name(self) -> &'static str {
        ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"][self.index()]
    }
}

impl AxisBox {
    /// A validated box: finite corners with `max > min` on every axis.
    pub fn new(min: Vec3, max: Vec3) -> Result<Self, SceneError> {
        for axis in 0..3 {
            if !min[axis].is_finite() || !max[axis].is_finite() {
                return Err(SceneError::invalid(
                    format!("domain.min/max[{axis}]"),
                    format!("{} / {}", Num(min[axis]), Num(max[axis])),
                    "finite coordinates",
                ));
            }
            if max[axis] <= min[axis] {
                return Err(SceneError::invalid(
                    format!("domain.max[{axis}]"),
                    max[axis],
                    format!(
                        "greater than domain.min[{axis}] = {} (the box is empty or inverted)",
                        Num(min[axis])
                    ),
                ));
            }
        }
        Ok(Self { min, max })
    }

    /// Side lengths.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
    /// |Ω|.
    pub fn volume(&self) -> f64 {
        let s = self.size();
        s.x * s.y * s.z
    }
    /// |∂Ω|.
    pub fn surface_area(&self) -> f64 {
        let s = self.size();
        2.0 * (s.x * s.y + s.y * s.z + s.z * s.x)
    }
    /// The coordinate of `face` along its axis.
    pub fn face_coordinate(&self, face: Face) -> f64 {
        if face.is_max() {
            self.max[face.axis()]
        } else {
            self.min[face.axis()]
        }
    }
    /// Distance from `x` (inside the box) to the nearest face.
    pub fn distance_to_boundary(&self, x: &Vec3) -> f64 {
        (0..3)
            .map(|i| (x[i] - self.min[i]).min(self.max[i] - x[i]))
            .fold(f64::INFINITY, f64::min)
    }
}
