//! Symmetry planes by mirror particles (a face type `symmetry` or `antisymmetry`).
//!
//! A scene that is symmetric about a plane is modelled on one side only. The operators of the
//! real particles are those of the *unfolded* scene — the box reflected across each symmetry
//! face, its particles mirrored — with every mirror particle's column folded onto the
//! particle it images: a mirror particle's displacement is `sign ⊙ u_source`, where `sign`
//! flips the normal component across a `symmetry` plane (zero normal displacement, zero shear
//! traction) and the tangential components across an `antisymmetry` plane (zero tangential
//! displacement, zero normal traction). Particles on a symmetry plane are interior points of
//! the unfolded scene: no facet, no statistical area on that plane.
//!
//! Only mirror particles within the support radius R of the plane are made (the others never
//! meet a real particle), and a single reflection per plane suffices when R does not exceed
//! the box width W across the plane (checked): with mirror faces on both sides of an axis
//! (a column of a plane wave), the images of images are translates by 2W, at least W ≥ R
//! from every real particle.

use super::axis_box::{AxisBox, Face};
use super::boundary::{BoundarySection, FaceType};
use super::lattice::{Facet, Particles};
use crate::error::SceneError;
use spm_core::Vec3;

/// A mirror plane of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// The symmetry face of the real box.
    pub face: Face,
    /// x_axis = coordinate.
    pub coordinate: f64,
    /// Component factors of a mirror particle's displacement across this plane.
    pub sign: [f64; 3],
}

/// The unfolded particles: the real ones first (same indices), then their mirror images.
#[derive(Clone, Debug)]
pub struct Unfolded {
    /// Real and mirror particles, in the unfolded box with its own boundary facets (not a
    /// lattice: `lattice_index` and surface cells are those of the real particles only).
    pub particles: Particles,
    /// The real particle each unfolded particle images (itself for real ones).
    pub source: Vec<u32>,
    /// u_unfolded = sign ⊙ u_source, per component.
    pub sign: Vec<[f64; 3]>,
    /// Face types of the unfolded box.
    pub faces: BoundarySection,
    /// Number of real particles.
    pub n_real: usize,
    pub planes: Vec<Plane>,
}

/// The component factors of a mirror image across `face` of type `t`: the normal component
/// flips across a `symmetry` plane, the tangential ones across an `antisymmetry` plane;
/// `None` for other face types.
pub fn image_sign(face: Face, t: FaceType) -> Option<[f64; 3]> {
    let mut sign = match t {
        FaceType::Symmetry => [1.0; 3],
        FaceType::Antisymmetry => [-1.0; 3],
        _ => return None,
    };
    sign[face.axis()] = -sign[face.axis()];
    Some(sign)
}

/// The mirror planes of a scene (up to two per axis).
pub fn planes(domain: &AxisBox, faces: &BoundarySection) -> Result<Vec<Plane>, SceneError> {
    let mut out = Vec::new();
    for face in Face::ALL {
        let Some(sign) = image_sign(face, faces.of(face)) else {
            continue;
        };
        out.push(Plane {
            face,
            coordinate: domain.face_coordinate(face),
            sign,
        });
    }
    Ok(out)
}

/// Unfolds `p` across the scene's symmetry planes for a kernel of support radius `radius`.
pub fn unfold(p: &Particles, faces: &BoundarySection, radius: f64) -> Result<Unfolded, SceneError> {
    let planes = planes(&p.domain, faces)?;
    let (domain, unfolded_faces) = unfolded_box(p, faces, &planes, radius)?;
    let mut images = Images::real(p, &planes);
    for subset in 1u32..(1 << planes.len()) {
        let chosen: Vec<&Plane> = (0..planes.len())
            .filter(|i| subset & (1 << i) != 0)
            .map(|i| &planes[i])
            .collect();
        // Both planes of one axis: a translate by twice the width, out of reach.
        if (0..3).any(|k| chosen.iter().filter(|pl| pl.face.axis() == k).count() > 1) {
            continue;
        }
        images.mirror(p, &chosen, radius);
    }
    let (boundary_index, boundary, facets) = boundary_lists(images.facets);
    let n_real = p.len();
    Ok(Unfolded {
        particles: Particles {
            domain,
            dims: p.dims,
            spacing: p.spacing,
            positions: images.positions,
            boundary_index,
            boundary,
            facets,
        },
        source: images.source,
        sign: images.sign,
        faces: unfolded_faces,
        n_real,
        planes,
    })
}

/// The unfolded box and its face types: the box of `p` reflected across each mirror plane,
/// refused where the kernel support `radius` is wider than the box across the plane.
fn unfolded_box(
    p: &Particles,
    faces: &BoundarySection,
    planes: &[Plane],
    radius: f64,
) -> Result<(AxisBox, BoundarySection), SceneError> {
    let mut domain = p.domain;
    let mut unfolded_faces = *faces;
    for pl in planes {
        let k = pl.face.axis();
        let width = p.domain.max[k] - p.domain.min[k];
        if radius > width {
            return Err(SceneError::invalid(
                format!("boundary.{}", pl.face.name()),
                format!("{:?}", faces.of(pl.face)).to_lowercase(),
                format!(
                    "a box at least as wide as the kernel support 2h = {} across the plane \
                     (width {}); reduce kernel.h_over_dx or model more of the scene",
                    spm_core::Num(radius),
                    spm_core::Num(width)
                ),
            ));
        }
        let opposite = Face::of(k, !pl.face.is_max());
        // The unfolded box's face on this side images the opposite face (out of reach of
        // every real particle when that face is a mirror too).
        let t = match faces.of(opposite) {
            FaceType::Symmetry | FaceType::Antisymmetry => FaceType::Free,
            t => t,
        };
        if pl.face.is_max() {
            domain.max[k] = pl.coordinate + width;
        } else {
            domain.min[k] = pl.coordinate - width;
        }
        set_face(&mut unfolded_faces, pl.face, t);
    }
    Ok((domain, unfolded_faces))
}

/// The unfolded particles while they are made: the real ones first, then the images.
struct Images {
    positions: Vec<Vec3>,
    source: Vec<u32>,
    sign: Vec<[f64; 3]>,
    /// Facets of each unfolded particle (empty: interior).
    facets: Vec<Vec<Facet>>,
}

impl Images {
    /// The real particles, without their facets on mirror planes (interior points of the
    /// unfolded scene).
    fn real(p: &Particles, planes: &[Plane]) -> Self {
        let is_mirror = |f: Face| planes.iter().any(|pl| pl.face == f);
        Images {
            positions: p.positions.clone(),
            source: (0..p.len() as u32).collect(),
            sign: vec![[1.0; 3]; p.len()],
            facets: (0..p.len())
                .map(|a| {
                    p.facets_of(a)
                        .iter()
                        .filter(|f| !is_mirror(f.face))
                        .copied()
                        .collect()
                })
                .collect(),
        }
    }

    /// Adds the image across all the planes `chosen` (at most one per axis) of each real
    /// particle that lies within `radius` of every one of them and on none.
    fn mirror(&mut self, p: &Particles, chosen: &[&Plane], radius: f64) {
        for a in 0..p.len() {
            let x = p.positions[a];
            let near = chosen.iter().all(|pl| {
                let d = (x[pl.face.axis()] - pl.coordinate).abs();
                !on_plane(p, a, pl) && d < radius
            });
            if !near {
                continue;
            }
            let mut y = x;
            let mut s = [1.0; 3];
            for pl in chosen {
                let k = pl.face.axis();
                y[k] = 2.0 * pl.coordinate - x[k];
                for i in 0..3 {
                    s[i] *= pl.sign[i];
                }
            }
            let mirrored = mirrored_facets(&self.facets[a], chosen);
            self.positions.push(y);
            self.source.push(a as u32);
            self.sign.push(s);
            self.facets.push(mirrored);
        }
    }
}

/// Whether lattice particle `a` lies on the plane `pl`.
fn on_plane(p: &Particles, a: usize, pl: &Plane) -> bool {
    let k = pl.face.axis();
    let i = p.lattice_index(a)[k];
    if pl.face.is_max() {
        i == p.dims[k] - 1
    } else {
        i == 0
    }
}

/// The facets of an image across the planes `chosen`: those on a face normal to a reflected
/// axis move to the opposite face.
fn mirrored_facets(facets: &[Facet], chosen: &[&Plane]) -> Vec<Facet> {
    facets
        .iter()
        .map(|f| {
            let k = f.face.axis();
            let face = if chosen.iter().any(|pl| pl.face.axis() == k) {
                Face::of(k, !f.face.is_max())
            } else {
                f.face
            };
            Facet {
                face,
                normal: face.normal(),
                share: f.share,
            }
        })
        .collect()
}

/// The boundary lists of the unfolded particles (`boundary_index`, `boundary`, `facets` of
/// [`Particles`]), equal shares over each particle's remaining facets.
fn boundary_lists(facets: Vec<Vec<Facet>>) -> (Vec<Option<u32>>, Vec<usize>, Vec<Vec<Facet>>) {
    let mut boundary_index = Vec::with_capacity(facets.len());
    let mut boundary = Vec::new();
    let mut boundary_facets = Vec::new();
    for (a, mut f) in facets.into_iter().enumerate() {
        if f.is_empty() {
            boundary_index.push(None);
            continue;
        }
        let share = 1.0 / f.len() as f64;
        f.iter_mut().for_each(|x| x.share = share);
        boundary_index.push(Some(boundary.len() as u32));
        boundary.push(a);
        boundary_facets.push(f);
    }
    (boundary_index, boundary, boundary_facets)
}

fn set_face(b: &mut BoundarySection, f: Face, t: FaceType) {
    match f {
        Face::XMin => b.x_min = t,
        Face::XMax => b.x_max = t,
        Face::YMin => b.y_min = t,
        Face::YMax => b.y_max = t,
        Face::ZMin => b.z_min = t,
        Face::ZMax => b.z_max = t,
    }
}
