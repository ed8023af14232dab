//! Symmetry planes of `galerkin`: shape functions folded across `symmetry` and
//! `antisymmetry` faces.
//!
//! A scene symmetric about a plane is the real box of the *unfolded* scene (the box reflected
//! across each mirror face, its particles mirrored). Its displacement is restricted to the
//! symmetric fields, u(x) = Σ_J ψ_J(x) S_J u_{src(J)} over the unfolded particles J, where
//! src(J) is the real particle J images and S_J the component factors of the reflections
//! that made it (`spm_scene::symmetry::image_sign`: the normal component flips across a
//! `symmetry` plane, the tangential ones across an `antisymmetry` plane). A real particle's
//! folded shape function is then, per component c,
//!
//! ψ̃_I^c(x) = Σ_{J images I} s_J^c ψ_J(x) · Π_{planes I lies on} (1 + s^c)/2,
//!
//! the last factor removing the components a particle on a plane cannot have in a symmetric
//! field (its normal displacement on a `symmetry` plane, its tangential ones on an
//! `antisymmetry` plane: those degrees of freedom are zero, their rows and columns of K
//! vanish). The unfolded shape functions ψ_J are those of the unfolded lattice, so the RK
//! weight of a particle on a plane is its unfolded cell, 2^k times its real one on k planes.
//!
//! With these test and trial functions the weak form over the real box is 1/2^m of the
//! unfolded one restricted to symmetric fields (m mirror planes): K, the lumped mass (the
//! real cells), the dashpots and the loads of the real faces are the real box's integrals.
//! The traction on a mirror plane does no work (v_n = 0 and σ_nt = 0 on a `symmetry` plane,
//! v_t = 0 and σ_nn = 0 on an `antisymmetry` one), so a mirror face needs no boundary term.
//! A point source on k mirror planes is the unfolded scene's one source: the real box takes
//! its share 1/2^k ([`Mirrors::share_at`]); a source off the planes stands for itself and its
//! images, share 1.
//!
//! One reflection per plane: a support must not reach across the real box to the opposite
//! face's images ([`Mirrors::check_reach`]).

use crate::discretization::AssemblyError;
use spm_core::Vec3;
use spm_scene::spec::BoundarySection;
use spm_scene::{Face, Particles};

/// The mirror faces of a scene: per axis and side (min, max), the component factors of an
/// image across it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Mirrors {
    sign: [[Option<[f64; 3]>; 2]; 3],
}

impl Mirrors {
    /// The `symmetry` and `antisymmetry` faces of `faces`.
    pub fn of(faces: &BoundarySection) -> Self {
        let mut sign = [[None; 2]; 3];
        for face in Face::ALL {
            sign[face.axis()][face.is_max() as usize] =
                spm_scene::symmetry::image_sign(face, faces.of(face));
        }
        Self { sign }
    }

    /// No mirror face.
    pub fn is_empty(&self) -> bool {
        self.sign.iter().flatten().all(Option::is_none)
    }

    /// The factors of an image across the face of `axis` on side `max`, if it mirrors.
    pub fn sign(&self, axis: usize, max: bool) -> Option<[f64; 3]> {
        self.sign[axis][max as usize]
    }

    /// The mirror faces lattice index `idx` lies on, as (axis, max side).
    fn planes_of(&self, p: &Particles, idx: [usize; 3]) -> impl Iterator<Item = [f64; 3]> + '_ {
        let dims = p.dims;
        (0..3).flat_map(move |k| {
            let lo = (idx[k] == 0).then(|| self.sign(k, false)).flatten();
            let hi = (idx[k] == dims[k] - 1)
                .then(|| self.sign(k, true))
                .flatten();
            lo.into_iter().chain(hi)
        })
    }

    /// The components particle `idx` keeps: Π over the mirror planes it lies on of
    /// (1 + s)/2 (1 or 0 per component).
    pub fn mask(&self, p: &Particles, idx: [usize; 3]) -> [f64; 3] {
        let mut m = [1.0; 3];
        for s in self.planes_of(p, idx) {
            for c in 0..3 {
                m[c] *= 0.5 * (1.0 + s[c]);
            }
        }
        m
    }

    /// 2^k for a particle on k mirror planes: its unfolded cell over its real one.
    pub fn weight_factor(&self, p: &Particles, idx: [usize; 3]) -> f64 {
        self.planes_of(p, idx).map(|_| 2.0).product()
    }

    /// The real box's share of a point source at `x`: 1/2^k on k mirror planes (within
    /// 1e-9 dx of them), else 1.
    pub fn share_at(&self, p: &Particles, x: &Vec3) -> f64 {
        let tol = 1e-9 * p.dx();
        let mut share = 1.0;
        for k in 0..3 {
            for (max, c) in [(false, p.domain.min[k]), (true, p.domain.max[k])] {
                if self.sign(k, max).is_some() && (x[k] - c).abs() <= tol {
                    share *= 0.5;
                }
            }
        }
        share
    }

    /// Refuses a support of `reach` lattice steps that would need images of images: more
    /// than the real box's n − 1 steps along an axis with a mirror face.
    pub fn check_reach(&self, p: &Particles, reach: [usize; 3]) -> Result<(), AssemblyError> {
        for k in 0..3 {
            let mirrored = self.sign(k, false).is_some() || self.sign(k, true).is_some();
            if mirrored && reach[k] > p.dims[k] - 1 {
                return Err(AssemblyError::Scene(spm_scene::SceneError::Invalid {
                    key: "lattice.n".into(),
                    value: format!("{} points along axis {k}", p.dims[k]),
                    expected: format!(
                        "at least {} points along an axis with a mirror face: a support \
                         spans {} lattice steps, and one reflection per plane must cover it",
                        reach[k] + 1,
                        reach[k]
                    ),
                }));
            }
        }
        Ok(())
    }

    /// The real particle and the reflections (per axis: 0 none, 1 across min, 2 across max)
    /// of extended lattice index `e` along an axis of `n` points, or `None` past one
    /// reflection.
    #[inline]
    pub(crate) fn fold_index(&self, k: usize, n: usize, e: i64) -> Option<(usize, u8)> {
        let last = n as i64 - 1;
        if e < 0 {
            (self.sign(k, false).is_some() && -e <= last).then_some(((-e) as usize, 1))
        } else if e > last {
            (self.sign(k, true).is_some() && 2 * last - e >= 0)
                .then_some(((2 * last - e) as usize, 2))
        } else {
            Some((e as usize, 0))
        }
    }

    /// The extended index range along axis `k` the unfolded lattice spans.
    pub(crate) fn extended_range(&self, k: usize, n: usize) -> (i64, i64) {
        let last = n as i64 - 1;
        let lo = if self.sign(k, false).is_some() {
            -last
        } else {
            0
        };
        let hi = if self.sign(k, true).is_some() {
            2 * last
        } else {
            last
        };
        (lo, hi)
    }

    /// The position of the image of `x` (a real particle) by reflections `code`, and the
    /// product of the reflections' component factors.
    pub(crate) fn image(&self, p: &Particles, x: &Vec3, code: [u8; 3]) -> (Vec3, [f64; 3]) {
        let mut y = *x;
        let mut s = [1.0; 3];
        for k in 0..3 {
            let (max, c) = match code[k] {
                0 => continue,
                1 => (false, p.domain.min[k]),
                _ => (true, p.domain.max[k]),
            };
            y[k] = 2.0 * c - y[k];
            let f = self
                .sign(k, max)
                .expect("a reflection across a mirror face");
            for i in 0..3 {
                s[i] *= f[i];
            }
        }
        (y, s)
    }
}
