//! `[reference]` against the scene: the comparison settings, and the load case each analytic
//! solution assumes.

use crate::error::SceneError;
use crate::geometry::{Face, FaceType};
use crate::spec::{LambCase, LoadSpec, ReferenceKind, SceneSpec, TimeFunctionSpec};
use spm_core::Num;

impl SceneSpec {
    /// The first problem of `[reference]`'s comparison settings.
    pub(super) fn reference_problem(&self) -> Result<(), SceneError> {
        let r = &self.reference;
        let given = [
            ("window_end", r.window_end),
            ("sample_interval", r.sample_interval),
            ("lowpass_ppw", r.lowpass_ppw),
            ("lowpass_hz", r.lowpass_hz),
        ];
        for (key, v) in given {
            match v {
                Some(v) if !(v.is_finite() && v > 0.0) => {
                    return Err(SceneError::invalid(
                        format!("reference.{key}"),
                        v,
                        "a finite number > 0",
                    ))
                }
                Some(v) if r.kind == ReferenceKind::None && key != "window_end" => {
                    return Err(SceneError::invalid(
                        format!("reference.{key}"),
                        v,
                        "no value with reference.kind = \"none\" (nothing is compared)",
                    ))
                }
                _ => {}
            }
        }
        if let (Some(_), Some(hz)) = (r.lowpass_ppw, r.lowpass_hz) {
            return Err(SceneError::invalid(
                "reference.lowpass_hz",
                hz,
                "no value when reference.lowpass_ppw is given (one sets the other)",
            ));
        }
        // A heterogeneous scene with a reference is refused by the material's checks, which
        // name the cause; its comparison settings follow from a homogeneous c_s.
        if r.kind == ReferenceKind::None || self.is_heterogeneous() {
            return Ok(());
        }
        let c = self.comparison()?;
        if c.sample_interval > self.time.duration / 10.0 {
            return Err(SceneError::invalid(
                "reference.sample_interval",
                c.sample_interval,
                format!(
                    "at most time.duration / 10 = {} (at least ten samples)",
                    Num(self.time.duration / 10.0)
                ),
            ));
        }
        let nyquist = 0.5 / c.sample_interval;
        if c.lowpass_hz >= nyquist {
            let grid = format!(
                "the comparison grid's Nyquist frequency {} = 1/(2 reference.sample_interval)",
                Num(nyquist)
            );
            return Err(match (r.lowpass_hz, c.lowpass_ppw) {
                (None, Some(ppw)) => SceneError::invalid(
                    "reference.lowpass_ppw",
                    ppw,
                    format!(
                        "a number of points per S wavelength whose low-pass frequency \
                         c_s/(lowpass_ppw dx) (here {}) is below {grid}",
                        Num(c.lowpass_hz)
                    ),
                ),
                _ => SceneError::invalid(
                    "reference.lowpass_hz",
                    c.lowpass_hz,
                    format!("a low-pass frequency below {grid}"),
                ),
            });
        }
        Ok(())
    }

    /// The single traction load of a `lamb` reference, checked: normal to its free face,
    /// triangle in time, Poisson solid (λ = μ), every receiver on that face.
    pub fn lamb_reference(&self) -> Result<LambCase, SceneError> {
        const WHAT: &str =
            "(reference.kind = \"lamb\" compares with Pekeris' solution, which assumes it)";
        let [LoadSpec::Traction {
            face,
            min,
            max,
            traction,
            time,
        }] = &self.loads[..]
        else {
            return Err(SceneError::invalid(
                "loads",
                format!("{} loads", self.loads.len()),
                format!("exactly one traction load {WHAT}"),
            ));
        };
        let k = face.axis();
        if (0..3).any(|a| a != k && traction[a] != 0.0) {
            return Err(SceneError::invalid(
                "loads[0].traction",
                format!("{traction:?}"),
                format!("a traction normal to the face {WHAT}"),
            ));
        }
        let TimeFunctionSpec::Triangle { peak_time } = time else {
            return Err(SceneError::invalid(
                "loads[0].time.type",
                time.type_name(),
                format!("a triangle time function {WHAT}"),
            ));
        };
        // A model is refused with the reference by the material's checks.
        if self.material.model.is_none() {
            let m = self.material()?;
            if (m.lambda - m.mu).abs() > 1e-12 * m.mu {
                return Err(SceneError::invalid(
                    "material",
                    format!("lambda = {}, mu = {}", Num(m.lambda), Num(m.mu)),
                    format!("a Poisson solid, lambda = mu (nu = 1/4) {WHAT}"),
                ));
            }
        }
        let domain = self.region()?;
        let c = domain.face_coordinate(*face);
        let tol = 1e-9 * domain.size().norm();
        for (i, r) in self.receivers.iter().enumerate() {
            if (r.position[k] - c).abs() > tol {
                return Err(SceneError::invalid(
                    format!("receivers[{i}].position[{k}]"),
                    r.position[k],
                    format!(
                        "a receiver on the loaded face, x{} = {} {WHAT}",
                        k + 1,
                        Num(c)
                    ),
                ));
            }
        }
        // Inward normal component: positive pushes into the medium.
        let inward = if face.is_max() { -1.0 } else { 1.0 };
        Ok(LambCase {
            face: *face,
            min: *min,
            max: *max,
            amplitude: inward * traction[k],
            peak_time: *peak_time,
        })
    }

    /// The single traction load of a `plane_wave` reference, on a column whose side faces are
    /// mirror faces.
    pub(super) fn plane_wave_problem(&self) -> Result<(), SceneError> {
        let Some(LoadSpec::Traction { face, .. }) = self.loads.first() else {
            return Err(SceneError::invalid(
                "loads",
                "none",
                "reference.kind = \"plane_wave\" needs one traction load",
            ));
        };
        for f in Face::ALL {
            if f.axis() != face.axis()
                && !matches!(
                    self.boundary.of(f),
                    FaceType::Symmetry | FaceType::Antisymmetry
                )
            {
                return Err(SceneError::invalid(
                    format!("boundary.{}", f.name()),
                    format!("{:?}", self.boundary.of(f)).to_lowercase(),
                    "symmetry or antisymmetry: a plane-wave reference needs a column \
                     whose side faces are mirror faces",
                ));
            }
        }
        Ok(())
    }
}
