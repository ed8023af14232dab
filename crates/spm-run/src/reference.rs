//! Analytic references of receivers: Lamb's problem (Pekeris 1955, via spm-analytic) and
//! plane waves in a column (d'Alembert).

use crate::recorder::Recorder;
use crate::RunError;
use spm_analytic::{LambHalfSpace, RectPatch, Triangle};
use spm_scene::spec::{LoadSpec, SceneSpec, TimeFunctionSpec};
use spm_scene::surface::tangential_axes;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// Reference samples at the recorded times of every receiver.
#[derive(Clone, Debug)]
pub struct Reference {
    /// `lamb` or `plane_wave`.
    pub kind: &'static str,
    /// The global displacement component compared (0, 1, 2).
    pub component: usize,
    /// Per receiver: (t, u, v) of that component at the recorded times.
    pub series: BTreeMap<String, Vec<[f64; 3]>>,
    /// The same on a fine uniform grid of [`FINE_SAMPLES`] times, for figures.
    pub fine: BTreeMap<String, Vec<[f64; 3]>>,
    /// Per receiver, for plane waves: the time after which the incident pulse has passed.
    pub incident_end: BTreeMap<String, f64>,
    /// Per receiver, for plane waves: arrival time of a reflection from the far face and
    /// the pulse duration.
    pub reflected: BTreeMap<String, (f64, f64)>,
}

impl Reference {
    pub fn get(&self, name: &str) -> Option<&Vec<[f64; 3]>> {
        self.series.get(name)
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Samples of the fine reference curves drawn in figures.
pub const FINE_SAMPLES: usize = 1001;

fn fine_times(t: &[f64]) -> Vec<f64> {
    let end = t.last().copied().unwrap_or(0.0);
    (0..FINE_SAMPLES)
        .map(|i| end * i as f64 / (FINE_SAMPLES - 1) as f64)
        .collect()
}

fn write_series(dir: &Path, name: &str, component: usize, s: &[[f64; 3]]) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    let path = dir.join(format!("{name}.csv"));
    let mut text = format!("t,u{c},v{c}\n", c = AXES[component]);
    for r in s {
        text.push_str(&format!("{:e},{:e},{:e}\n", r[0], r[1], r[2]));
    }
    let mut f = std::fs::File::create(&path).map_err(|e| RunError::io(&path, e))?;
    f.write_all(text.as_bytes())
        .map_err(|e| RunError::io(&path, e))
}

fn times(rec: &Recorder) -> Vec<f64> {
    rec.series
        .first()
        .map(|s| s.main.iter().map(|r| r[0]).collect())
        .unwrap_or_default()
}

/// Lamb's problem at the receivers (written to `dir/NAME.csv`): the scene's rectangle load
/// on a free face of the half-space that face bounds, Poisson solid, triangle in time.
pub fn lamb(spec: &SceneSpec, rec: &Recorder, dir: &Path) -> Result<Reference, RunError> {
    let case = spec.lamb_reference()?;
    let m = spec.material()?;
    let half_space = LambHalfSpace::new(m.lambda, m.mu, m.rho).map_err(|e| RunError::Input {
        key: "reference.kind".into(),
        message: e.to_string(),
    })?;
    let k = case.face.axis();
    let (u, v) = tangential_axes(case.face);
    let patch = RectPatch::new(
        [
            0.5 * (case.min[u] + case.max[u]),
            0.5 * (case.min[v] + case.max[v]),
        ],
        [
            0.5 * (case.max[u] - case.min[u]),
            0.5 * (case.max[v] - case.min[v]),
        ],
    );
    let tri = Triangle {
        peak_time: case.peak_time,
        amplitude: case.amplitude,
    };
    // The analytic u_z points into the medium: +x_k on a min face, −x_k on a max face.
    let inward = if case.face.is_max() { -1.0 } else { 1.0 };
    let t = times(rec);
    let tf = fine_times(&t);
    let mut series = BTreeMap::new();
    let mut fine = BTreeMap::new();
    for r in &rec.receivers {
        let at = [r.position[u], r.position[v]];
        let eval = |t: &[f64]| -> Vec<[f64; 3]> {
            half_space
                .series(&patch, at, &tri, t)
                .into_iter()
                .zip(t)
                .map(|((uz, vz), &t)| [t, inward * uz, inward * vz])
                .collect()
        };
        let s = eval(&t);
        write_series(dir, &r.name, k, &s)?;
        series.insert(r.name.clone(), s);
        fine.insert(r.name.clone(), eval(&tf));
    }
    Ok(Reference {
        kind: "lamb",
        component: k,
        series,
        fine,
        incident_end: BTreeMap::new(),
        reflected: BTreeMap::new(),
    })
}

/// ∫₀ᵗ f for the time functions a plane-wave reference supports.
fn integral(tf: &TimeFunctionSpec, t: f64) -> Option<f64> {
    match *tf {
        TimeFunctionSpec::Triangle { peak_time: t1 } => Some(if t <= 0.0 {
            0.0
        } else if t < t1 {
            0.5 * t * t / t1
        } else if t < 2.0 * t1 {
            t1 - 0.5 * (2.0 * t1 - t).powi(2) / t1
        } else {
            t1
        }),
        TimeFunctionSpec::Step { start } => Some((t - start).max(0.0)),
        _ => None,
    }
}

/// A plane wave along a column: the scene's single traction load covers a whole free face
/// whose four neighbouring faces are mirror faces; the wave travels along the inward normal,
/// P for a normal traction, S for a tangential one, v(d, t) = T f(t − d/c)/(ρ c) at depth d
/// (d'Alembert; the far face is expected not to reflect).
pub fn plane_wave(spec: &SceneSpec, rec: &Recorder, dir: &Path) -> Result<Reference, RunError> {
    let bad = |key: &str, message: String| RunError::Input {
        key: key.into(),
        message,
    };
    let [LoadSpec::Traction {
        face,
        min,
        max,
        traction,
        time,
    }] = &spec.loads[..]
    else {
        return Err(bad(
            "loads",
            "reference.kind = \"plane_wave\" needs exactly one traction load".into(),
        ));
    };
    let domain = spec.domain()?;
    let k = face.axis();
    for a in (0..3).filter(|&a| a != k) {
        if min[a] > domain.min[a] || max[a] < domain.max[a] {
            return Err(bad(
                "loads[0]",
                format!(
                    "a plane-wave reference needs the load on the whole face (x{} range)",
                    a + 1
                ),
            ));
        }
    }
    let nonzero: Vec<usize> = (0..3).filter(|&i| traction[i] != 0.0).collect();
    let [component] = nonzero[..] else {
        return Err(bad(
            "loads[0].traction",
            "a plane-wave reference needs one non-zero traction component".into(),
        ));
    };
    if integral(time, 1.0).is_none() {
        return Err(bad(
            "loads[0].time",
            "a plane-wave reference supports triangle and step time functions".into(),
        ));
    }
    let m = spec.material()?;
    let c = if component == k { m.c_p() } else { m.c_s() };
    let amp = traction[component] / (m.rho * c);
    let end = match *time {
        TimeFunctionSpec::Triangle { peak_time } => 2.0 * peak_time,
        _ => f64::INFINITY,
    };
    let face_x = domain.face_coordinate(*face);
    let length = domain.max[k] - domain.min[k];
    let f = crate::time_function::TimeFunction::from_spec(time, Path::new("."), "loads[0].time")?;
    let t = times(rec);
    let tf = fine_times(&t);
    let mut series = BTreeMap::new();
    let mut fine = BTreeMap::new();
    let mut incident_end = BTreeMap::new();
    let mut reflected = BTreeMap::new();
    for r in &rec.receivers {
        let d = (r.position[k] - face_x).abs();
        let eval = |t: &[f64]| -> Vec<[f64; 3]> {
            t.iter()
                .map(|&t| {
                    let tau = t - d / c;
                    let f = if tau <= 0.0 { 0.0 } else { f.value(tau) };
                    [t, amp * integral(time, tau).unwrap_or(0.0), amp * f]
                })
                .collect()
        };
        let s = eval(&t);
        write_series(dir, &r.name, component, &s)?;
        series.insert(r.name.clone(), s);
        fine.insert(r.name.clone(), eval(&tf));
        incident_end.insert(r.name.clone(), d / c + end);
        reflected.insert(r.name.clone(), ((2.0 * length - d) / c, end));
    }
    Ok(Reference {
        kind: "plane_wave",
        component,
        series,
        fine,
        incident_end,
        reflected,
    })
}
