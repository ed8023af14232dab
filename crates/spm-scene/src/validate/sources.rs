//! `sources[i]`: a point force or moment tensor inside the box, off fixed faces, its own
//! mirror image on mirror faces (in a formulation that folds sources there), with one form of
//! its moment tensor.

use super::cases::{finite3, time_function_problem};
use crate::error::SceneError;
use crate::geometry::{AxisBox, Face, FaceType};
use crate::spec::{DoubleCoupleSpec, SceneSpec, SourceSpec, TimeFunctionSpec};
use spm_core::Num;

impl SceneSpec {
    /// `sources[i]`: every check of one source, the first problem.
    pub(super) fn source_problem(
        &self,
        i: usize,
        s: &SourceSpec,
        domain: &AxisBox,
        tol: f64,
    ) -> Result<(), SceneError> {
        let key = format!("sources[{i}]");
        let variant = self.formulation.variant;
        if self.boundary.any_mirror() && !variant.supports_point_sources_with_mirror_faces() {
            return Err(SceneError::invalid(
                key.clone(),
                format!(
                    "a point source with symmetry or antisymmetry faces and \
                     formulation.variant = \"{}\"",
                    variant.name()
                ),
                "formulation.variant = \"galerkin\" (which folds its sources across mirror \
                 planes), or no mirror faces",
            ));
        }
        let position = s.position();
        finite3(&format!("{key}.position"), &position)?;
        for a in 0..3 {
            let x = position[a];
            if x < domain.min[a] - tol || x > domain.max[a] + tol {
                return Err(SceneError::invalid(
                    format!("{key}.position[{a}]"),
                    x,
                    format!(
                        "a coordinate inside the box, [{}, {}] (outside by {})",
                        Num(domain.min[a]),
                        Num(domain.max[a]),
                        Num((domain.min[a] - x).max(x - domain.max[a]))
                    ),
                ));
            }
        }
        for f in Face::ALL {
            let on = (position[f.axis()] - domain.face_coordinate(f)).abs() <= tol;
            if on && self.boundary.of(f) == FaceType::Fixed {
                return Err(SceneError::invalid(
                    format!("{key}.position"),
                    format!("{position:?}"),
                    format!(
                        "a point off the fixed face {} (a source there moves nothing)",
                        f.name()
                    ),
                ));
            }
        }
        match s {
            SourceSpec::Force { force, .. } => finite3(&format!("{key}.force"), force)?,
            SourceSpec::MomentTensor {
                moment,
                double_couple,
                ..
            } => match (moment, double_couple) {
                (Some(m), None) => {
                    for (name, v) in [
                        ("xx", m.xx),
                        ("yy", m.yy),
                        ("zz", m.zz),
                        ("xy", m.xy),
                        ("xz", m.xz),
                        ("yz", m.yz),
                    ] {
                        if !v.is_finite() {
                            return Err(SceneError::invalid(
                                format!("{key}.moment.{name}"),
                                v,
                                "a finite number (N·m)",
                            ));
                        }
                    }
                }
                (None, Some(d)) => double_couple_problem(&format!("{key}.double_couple"), d)?,
                (m, _) => {
                    return Err(SceneError::invalid(
                        key.clone(),
                        if m.is_some() {
                            "both moment and double_couple"
                        } else {
                            "neither moment nor double_couple"
                        },
                        "exactly one of `moment = { xx, yy, zz, xy, xz, yz }` and \
                         `double_couple = { strike, dip, rake, m0 }`",
                    ));
                }
            },
        }
        self.mirror_source_problem(&key, s, domain, tol)?;
        time_function_problem(s.time(), &format!("{key}.time"))
    }

    /// A source on a `symmetry` or `antisymmetry` face whose mirror image is another source:
    /// the image of a force F is S F, of a moment tensor M_kj is s_k r_j M_kj (S = diag(s) the
    /// face's component factors, r the reflection), and the scene is symmetric only if the
    /// source is its own image.
    fn mirror_source_problem(
        &self,
        key: &str,
        s: &SourceSpec,
        domain: &AxisBox,
        tol: f64,
    ) -> Result<(), SceneError> {
        const NAMES: [&str; 3] = ["x", "y", "z"];
        let position = s.position();
        for f in Face::ALL {
            let t = self.boundary.of(f);
            let on = (position[f.axis()] - domain.face_coordinate(f)).abs() <= tol;
            let Some(sign) = crate::symmetry::image_sign(f, t).filter(|_| on) else {
                continue;
            };
            let mut r = [1.0; 3];
            r[f.axis()] = -1.0;
            let why = |what: String| {
                format!(
                    "0 for a source on the {} face {} ({what} changes sign in the mirror \
                     image, so the scene would not be symmetric)",
                    format!("{t:?}").to_lowercase(),
                    f.name()
                )
            };
            match s {
                SourceSpec::Force { force, .. } => {
                    for c in 0..3 {
                        if sign[c] < 0.0 && force[c] != 0.0 {
                            return Err(SceneError::invalid(
                                format!("{key}.force[{c}]"),
                                force[c],
                                why(format!("f{}", NAMES[c])),
                            ));
                        }
                    }
                }
                SourceSpec::MomentTensor { moment, .. } => {
                    let m = s.moment().expect("a validated moment tensor");
                    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
                    for k in 0..3 {
                        for j in k..3 {
                            if sign[k] * r[j] < 0.0 && m[k][j].abs() > 1e-9 * scale {
                                let name = format!("{}{}", NAMES[k], NAMES[j]);
                                let form = if moment.is_some() {
                                    format!("moment.{name}")
                                } else {
                                    "double_couple".to_string()
                                };
                                return Err(SceneError::invalid(
                                    format!("{key}.{form}"),
                                    format!("M_{name} = {}", Num(m[k][j])),
                                    why(format!("M_{name}")),
                                ));
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// The angles of a double couple in their ranges (degrees) and M₀ > 0.
fn double_couple_problem(key: &str, d: &DoubleCoupleSpec) -> Result<(), SceneError> {
    for (name, v, lo, hi) in [
        ("strike", d.strike, 0.0, 360.0),
        ("dip", d.dip, 0.0, 90.0),
        ("rake", d.rake, -180.0, 180.0),
    ] {
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            return Err(SceneError::invalid(
                format!("{key}.{name}"),
                v,
                format!("an angle in [{lo}, {hi}] degrees"),
            ));
        }
    }
    if !(d.m0.is_finite() && d.m0 > 0.0) {
        return Err(SceneError::invalid(
            format!("{key}.m0"),
            d.m0,
            "a scalar moment > 0 (N·m)",
        ));
    }
    Ok(())
}

impl SceneSpec {
    /// `reference.kind = "point_source"`: one point source with a smooth time function, no
    /// other load, every receiver away from the source (Stokes' field is singular there).
    pub(super) fn point_source_reference_problem(&self) -> Result<(), SceneError> {
        const WHAT: &str = "for reference.kind = \"point_source\" (Stokes' solution)";
        if self.sources.len() != 1 {
            return Err(SceneError::invalid(
                "sources",
                format!("{} sources", self.sources.len()),
                format!("exactly one point source {WHAT}"),
            ));
        }
        let others = [
            ("loads", self.loads.len()),
            ("body_forces", self.body_forces.len()),
            ("displacements", self.displacements.len()),
        ];
        for (key, n) in others {
            if n > 0 {
                return Err(SceneError::invalid(
                    key,
                    format!("{n} entries"),
                    format!("none {WHAT}: the point source is the only load"),
                ));
            }
        }
        let src = &self.sources[0];
        if !matches!(
            src.time(),
            TimeFunctionSpec::Gaussian { .. }
                | TimeFunctionSpec::Ricker { .. }
                | TimeFunctionSpec::Brune { .. }
        ) {
            return Err(SceneError::invalid(
                "sources[0].time.type",
                src.time().type_name(),
                format!("gaussian, ricker or brune {WHAT} (smooth, with closed-form derivatives)"),
            ));
        }
        let (_, _, dx) = self.lattice_geometry()?;
        let xs = src.position();
        for (i, r) in self.receivers.iter().enumerate() {
            let d = (0..3)
                .map(|a| (r.position[a] - xs[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            if d < dx {
                return Err(SceneError::invalid(
                    format!("receivers[{i}].position"),
                    format!("{:?}, {} from the source", r.position, Num(d)),
                    format!(
                        "a receiver at least one lattice spacing ({}) from the source {WHAT}",
                        Num(dx)
                    ),
                ));
            }
        }
        Ok(())
    }
}
