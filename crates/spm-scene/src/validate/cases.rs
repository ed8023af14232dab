//! The load cases against the geometry: the layout and names of `[[cases]]`, then in each
//! case every load, body force, displacement and receiver on its own, the edges of fixed
//! faces (`edges.rs`) and the case's time, output and reference settings.

use crate::error::SceneError;
use crate::geometry::{symmetry, AxisBox, FaceType};
use crate::spec::{
    BodyForceSpec, DeconvolutionMethod, DisplacementSpec, LoadSpec, ReceiverSpec, ReferenceKind,
    SceneSpec, Snap, TimeFunctionSpec, MAX_NAME_LEN, RESERVED_CASE_NAMES,
};
use spm_core::Num;

impl SceneSpec {
    /// Every problem of the load-case sections against the geometry (called by
    /// `problems`): of the scene itself when it has no `[[cases]]`, else the layout of the
    /// cases (names, nothing at the top level) and every problem of each case, its keys
    /// prefixed with `cases[i].` (or suffixed with `(in case cases[i])` for settings of the
    /// scene that a case's entries make invalid).
    pub(super) fn case_problems(&self) -> Vec<SceneError> {
        if self.cases.is_empty() {
            return self.one_case_problems();
        }
        if !self.top_level_case().is_empty() {
            return vec![SceneError::invalid(
                "cases",
                format!("{} cases", self.cases.len()),
                "loads, body_forces, displacements and receivers (or receivers_file) either \
                 at the top level or in every [[cases]] entry, not both",
            )];
        }
        let mut problems: Vec<SceneError> = (0..self.cases.len())
            .filter_map(|i| self.case_name_problem(i))
            .collect();
        problems.extend(self.each_case_problems());
        problems
    }

    /// The name of `cases[i]`: file-name safe, none of the run's own outputs, unique.
    fn case_name_problem(&self, i: usize) -> Option<SceneError> {
        let c = &self.cases[i];
        if !file_name_safe(&c.name) {
            Some(SceneError::invalid(
                format!("cases[{i}].name"),
                format!("{:?}", c.name),
                NAME_RULE,
            ))
        } else if RESERVED_CASE_NAMES
            .iter()
            .any(|r| r.eq_ignore_ascii_case(&c.name))
        {
            Some(SceneError::invalid(
                format!("cases[{i}].name"),
                &c.name,
                format!(
                    "a name other than the run's own outputs ({}), in upper or lower case",
                    RESERVED_CASE_NAMES.join(", ")
                ),
            ))
        } else if self.cases[..i]
            .iter()
            .any(|o| o.name.eq_ignore_ascii_case(&c.name))
        {
            Some(SceneError::invalid(
                format!("cases[{i}].name"),
                &c.name,
                "a name no other case has, in upper or lower case",
            ))
        } else {
            None
        }
    }

    /// Every problem of each case, its keys prefixed with `cases[i].`; those of the scene's
    /// settings that cases share once, with the cases they occur in.
    fn each_case_problems(&self) -> Vec<SceneError> {
        let mut problems = Vec::new();
        // Problems of the scene's own settings (time, output, reference) that several cases
        // share are reported once, with the cases they occur in.
        let mut shared: Vec<(SceneError, Vec<usize>)> = Vec::new();
        for (i, (_, s)) in self.load_cases().into_iter().enumerate() {
            for e in s.one_case_problems() {
                match e {
                    SceneError::Invalid {
                        key,
                        value,
                        expected,
                    } if [
                        "loads",
                        "receivers",
                        "body_forces",
                        "sources",
                        "displacements",
                    ]
                    .iter()
                    .any(|k| key.starts_with(k)) =>
                    {
                        problems.push(SceneError::Invalid {
                            key: format!("cases[{i}].{key}"),
                            value,
                            expected,
                        })
                    }
                    e => match shared.iter_mut().find(|(o, _)| *o == e) {
                        Some((_, in_cases)) => in_cases.push(i),
                        None => shared.push((e, vec![i])),
                    },
                }
            }
        }
        let n_cases = self.cases.len();
        for (e, in_cases) in shared {
            problems.push(match e {
                SceneError::Invalid {
                    key,
                    value,
                    expected,
                } if in_cases.len() < n_cases => SceneError::Invalid {
                    key: format!(
                        "{key} (in case {})",
                        in_cases
                            .iter()
                            .map(|i| format!("cases[{i}]"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    value,
                    expected,
                },
                e => e,
            });
        }
        problems
    }

    /// Every problem of one load case: each load, body force, displacement and receiver on
    /// its own, then the time, output and reference settings (first problem of those).
    fn one_case_problems(&self) -> Vec<SceneError> {
        let (domain, tol) = match self.case_geometry() {
            Ok(v) => v,
            Err(e) => return vec![e],
        };
        let mut problems: Vec<SceneError> = Vec::new();
        for (i, l) in self.loads.iter().enumerate() {
            problems.extend(self.load_problem(i, l, &domain, tol).err());
        }
        for (i, b) in self.body_forces.iter().enumerate() {
            problems.extend(body_force_problem(i, b).err());
        }
        for (i, src) in self.sources.iter().enumerate() {
            problems.extend(self.source_problem(i, src, &domain, tol).err());
        }
        for (i, d) in self.displacements.iter().enumerate() {
            problems.extend(self.displacement_problem(i, d).err());
        }
        problems.extend(self.edge_problems());
        problems.extend(self.receivers_file_problem().err());
        for (i, r) in self.receivers.iter().enumerate() {
            problems.extend(self.receiver_problem(i, r, &domain, tol).err());
        }
        problems.extend(self.settings_problem().err());
        problems
    }

    /// The box of a case and the tolerance of positions on it; a prescribed displacement is
    /// refused in a scene with symmetry planes.
    fn case_geometry(&self) -> Result<(AxisBox, f64), SceneError> {
        let domain = self.region()?;
        let tol = 1e-9 * domain.size().norm();
        let planes = symmetry::planes(&domain, &self.boundary)?;
        if !planes.is_empty() && !self.displacements.is_empty() {
            return Err(SceneError::invalid(
                "displacements",
                format!("{} entries", self.displacements.len()),
                "no prescribed displacement in a scene with symmetry planes (not supported \
                 yet: fixed faces there are fixed at zero)",
            ));
        }
        Ok((domain, tol))
    }

    /// `loads[i]`: finite, its corners on its face, a rectangle overlapping the face, and the
    /// face free.
    fn load_problem(
        &self,
        i: usize,
        l: &LoadSpec,
        domain: &AxisBox,
        tol: f64,
    ) -> Result<(), SceneError> {
        let LoadSpec::Traction {
            face,
            min,
            max,
            traction,
            time,
        } = l;
        let key = format!("loads[{i}]");
        finite3(&format!("{key}.min"), min)?;
        finite3(&format!("{key}.max"), max)?;
        finite3(&format!("{key}.traction"), traction)?;
        time_function_problem(time, &format!("{key}.time"))?;
        let k = face.axis();
        let c = domain.face_coordinate(*face);
        for (name, p) in [("min", min), ("max", max)] {
            if (p[k] - c).abs() > tol {
                return Err(SceneError::invalid(
                    format!("{key}.{name}[{k}]"),
                    p[k],
                    format!(
                        "{}: the corners of a load lie on the face {}, the plane \
                         x{} = {}",
                        Num(c),
                        face.name(),
                        k + 1,
                        Num(c)
                    ),
                ));
            }
        }
        for a in (0..3).filter(|&a| a != k) {
            if !(max[a] > min[a]) {
                return Err(SceneError::invalid(
                    format!("{key}.max[{a}]"),
                    max[a],
                    format!("a number > {key}.min[{a}] = {}", Num(min[a])),
                ));
            }
            if max[a] <= domain.min[a] || min[a] >= domain.max[a] {
                return Err(SceneError::invalid(
                    key.to_string(),
                    format!("[{}, {}] along x{}", Num(min[a]), Num(max[a]), a + 1),
                    format!(
                        "a rectangle overlapping the face, whose x{} range is [{}, {}]",
                        a + 1,
                        Num(domain.min[a]),
                        Num(domain.max[a])
                    ),
                ));
            }
        }
        if self.boundary.of(*face) != FaceType::Free {
            return Err(SceneError::invalid(
                format!("{key}.face"),
                face.name(),
                format!(
                    "a free face (boundary.{} is {:?}); tractions act on free faces",
                    face.name(),
                    self.boundary.of(*face)
                ),
            ));
        }
        Ok(())
    }

    /// `displacements[i]`: finite, on a fixed face, one per face.
    fn displacement_problem(&self, i: usize, d: &DisplacementSpec) -> Result<(), SceneError> {
        let key = format!("displacements[{i}]");
        finite3(&format!("{key}.displacement"), &d.displacement)?;
        time_function_problem(&d.time, &format!("{key}.time"))?;
        if self.boundary.of(d.face) != FaceType::Fixed {
            return Err(SceneError::invalid(
                format!("{key}.face"),
                d.face.name(),
                format!("a fixed face (boundary.{} is not fixed)", d.face.name()),
            ));
        }
        if self.displacements[..i].iter().any(|e| e.face == d.face) {
            return Err(SceneError::invalid(
                format!("{key}.face"),
                d.face.name(),
                "one displacement per face",
            ));
        }
        Ok(())
    }

    /// `receivers_file`: a path, and no `[[receivers]]` beside it (the file lists the case's
    /// receivers; a run reads it, `spm-run`'s `stations`).
    fn receivers_file_problem(&self) -> Result<(), SceneError> {
        let Some(f) = &self.receivers_file else {
            return Ok(());
        };
        if f.trim().is_empty() {
            return Err(SceneError::invalid(
                "receivers_file",
                "\"\"",
                "a path to a STATIONS file (STATION NETWORK Y X ELEVATION BURIAL per line), \
                 relative to the scene file's directory",
            ));
        }
        if !self.receivers.is_empty() {
            return Err(SceneError::invalid(
                "receivers_file",
                f,
                format!(
                    "either receivers_file or [[receivers]] entries in one case, not both (the \
                     file lists the case's receivers; {} entries given)",
                    self.receivers.len()
                ),
            ));
        }
        Ok(())
    }

    /// `receivers[i]`: its name (and with `output.sac`, its first 8 characters), its network,
    /// a snap the de-convolution allows, a position in the box.
    fn receiver_problem(
        &self,
        i: usize,
        r: &ReceiverSpec,
        domain: &AxisBox,
        tol: f64,
    ) -> Result<(), SceneError> {
        let key = format!("receivers[{i}]");
        if !file_name_safe(&r.name) {
            return Err(SceneError::invalid(
                format!("{key}.name"),
                format!("{:?}", r.name),
                NAME_RULE,
            ));
        }
        if let Some(expected) = receiver_name_collision(i, &self.receivers) {
            return Err(SceneError::invalid(
                format!("{key}.name"),
                &r.name,
                expected,
            ));
        }
        if self.output.sac {
            if let Some(expected) = station_name_collision(i, &self.receivers) {
                return Err(SceneError::invalid(
                    format!("{key}.name"),
                    &r.name,
                    expected,
                ));
            }
        }
        if let Some(n) = &r.network {
            let safe = n
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            if n.is_empty() || n.len() > 8 || !safe {
                return Err(SceneError::invalid(
                    format!("{key}.network"),
                    format!("{n:?}"),
                    "a network code of 1 to 8 characters: letters, digits, _, -, . (the SAC \
                     header KNETWK holds 8)",
                ));
            }
        }
        finite3(&format!("{key}.position"), &r.position)?;
        let method = self.deconvolution.method;
        if r.snap == Some(Snap::Exact) && method != DeconvolutionMethod::Interpolate {
            return Err(SceneError::invalid(
                format!("{key}.snap"),
                "exact",
                format!(
                    "\"nearest\" or no value with deconvolution.method = \"{}\" (the \
                     field at any point is the interpolation of galerkin, \
                     deconvolution.method = \"interpolate\")",
                    method.name()
                ),
            ));
        }
        for a in 0..3 {
            let x = r.position[a];
            if x < domain.min[a] - tol || x > domain.max[a] + tol {
                return Err(SceneError::invalid(
                    format!("{key}.position[{a}]"),
                    x,
                    format!(
                        "a coordinate inside the box, [{}, {}]",
                        Num(domain.min[a]),
                        Num(domain.max[a])
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The first problem of the case's settings: time, output, then the reference.
    fn settings_problem(&self) -> Result<(), SceneError> {
        self.time_problem()?;
        self.output_problem()?;
        self.reference_problem()?;
        if self.reference.kind == ReferenceKind::Lamb {
            self.lamb_reference()?;
        }
        if self.reference.kind == ReferenceKind::PlaneWave {
            self.plane_wave_problem()?;
        }
        if self.reference.kind == ReferenceKind::PointSource {
            self.point_source_reference_problem()?;
        }
        Ok(())
    }
}

/// `body_forces[i]`: finite, with a valid time function.
fn body_force_problem(i: usize, b: &BodyForceSpec) -> Result<(), SceneError> {
    let key = format!("body_forces[{i}]");
    finite3(&format!("{key}.force"), &b.force)?;
    for (name, p) in [("min", &b.min), ("max", &b.max)] {
        if let Some(p) = p {
            finite3(&format!("{key}.{name}"), p)?;
        }
    }
    time_function_problem(&b.time, &format!("{key}.time"))?;
    Ok(())
}

/// The time function at `key`: its parameters in range.
pub(super) fn time_function_problem(f: &TimeFunctionSpec, key: &str) -> Result<(), SceneError> {
    let positive = |k: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(SceneError::invalid(
                format!("{key}.{k}"),
                v,
                "a finite number > 0",
            ))
        }
    };
    match f {
        TimeFunctionSpec::Triangle { peak_time } => positive("peak_time", *peak_time),
        TimeFunctionSpec::Ricker { frequency, delay } => {
            positive("frequency", *frequency)?;
            match delay {
                Some(d) if !d.is_finite() => Err(SceneError::invalid(
                    format!("{key}.delay"),
                    d,
                    "a finite number",
                )),
                _ => Ok(()),
            }
        }
        TimeFunctionSpec::Step { start } => {
            if start.is_finite() {
                Ok(())
            } else {
                Err(SceneError::invalid(
                    format!("{key}.start"),
                    start,
                    "a finite number",
                ))
            }
        }
        TimeFunctionSpec::Gaussian { frequency, delay } => {
            positive("frequency", *frequency)?;
            match delay {
                Some(d) if !d.is_finite() => Err(SceneError::invalid(
                    format!("{key}.delay"),
                    d,
                    "a finite number",
                )),
                _ => Ok(()),
            }
        }
        TimeFunctionSpec::Brune { frequency, delay } => {
            positive("frequency", *frequency)?;
            if delay.is_finite() {
                Ok(())
            } else {
                Err(SceneError::invalid(
                    format!("{key}.delay"),
                    delay,
                    "a finite number",
                ))
            }
        }
        TimeFunctionSpec::Derivative { of } => match **of {
            TimeFunctionSpec::Step { .. } | TimeFunctionSpec::Derivative { .. } => {
                Err(SceneError::invalid(
                    format!("{key}.of.type"),
                    of.type_name(),
                    "a time function other than `step` (its derivative is an impulse) and \
                     `derivative` (one derivative only): triangle, ricker, gaussian, brune or csv",
                ))
            }
            _ => time_function_problem(of, &format!("{key}.of")),
        },
        TimeFunctionSpec::Csv { file } => {
            if file.trim().is_empty() {
                Err(SceneError::invalid(
                    format!("{key}.file"),
                    "\"\"",
                    "a path to a CSV file with columns t,f",
                ))
            } else {
                Ok(())
            }
        }
    }
}

pub(super) fn finite3(key: &str, v: &[f64; 3]) -> Result<(), SceneError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(SceneError::invalid(
            format!("{key}[{i}]"),
            v[i],
            "a finite number",
        )),
        None => Ok(()),
    }
}

/// What an output name must be, for the messages.
const NAME_RULE: &str =
    "a file-name safe name of at most 100 characters: letters, digits, _, -, . \
                         (not leading)";

fn file_name_safe(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        && !name.starts_with('.')
}

/// Why receiver name `name` (the `i`-th of `all`) would collide with another output, if it
/// would: `NAME.csv`/`NAME.smoothed.csv` in `receivers/` and `NAME.npy`/`NAME.smoothed.npy`
/// and the time axis `t.npy` in `receivers.npz`, compared case-insensitively.
fn receiver_name_collision(i: usize, all: &[ReceiverSpec]) -> Option<&'static str> {
    let name = all[i].name.to_ascii_lowercase();
    if name == "t" {
        return Some("a name other than t (receivers.npz holds the time axis as t.npy)");
    }
    if name.ends_with(".smoothed") {
        return Some(
            "a name that does not end in .smoothed (NAME.smoothed.csv and NAME.smoothed.npy hold \
             the raw series of receiver NAME)",
        );
    }
    all[..i]
        .iter()
        .any(|o| o.name.eq_ignore_ascii_case(&name))
        .then_some("a name no other receiver has, in upper or lower case")
}

/// With `output.sac`: why receiver `i` of `all` would share its SAC station name KSTNM (a
/// name's first 8 characters) with an earlier receiver, compared case-insensitively as the
/// names are, if it would.
fn station_name_collision(i: usize, all: &[ReceiverSpec]) -> Option<String> {
    let short = |name: &str| {
        name.chars()
            .take(8)
            .collect::<String>()
            .to_ascii_lowercase()
    };
    let mine = short(&all[i].name);
    let (j, other) = all[..i]
        .iter()
        .enumerate()
        .find(|(_, o)| short(&o.name) == mine)?;
    Some(format!(
        "a name whose first 8 characters differ from those of receivers[{j}] = {}, in upper \
         or lower case (output.sac = true writes them as the SAC station name KSTNM, 8 \
         characters long)",
        other.name
    ))
}
