//! Analytic references of receivers: Lamb's problem (Pekeris 1955, via spm-analytic),
//! plane waves in a column (d'Alembert) and Stokes' solution of a point source
//! (Aki & Richards 2002, eqs. 4.23, 4.29, via spm-analytic).

use crate::recorder::Recorder;
use crate::RunError;
use spm_analytic::{LambHalfSpace, RectPatch, Triangle};
use spm_scene::spec::{LoadSpec, SceneSpec, SourceSpec, TimeFunctionSpec};
use spm_scene::surface::tangential_axes;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// The reference of every receiver on the comparison grid t_k = k Δs, k Δs ≤ the end of
/// the run (`[reference]`, [`spm_scene::spec::Comparison`]), at the receiver's *requested*
/// position: a receiver's error is the error at the point it names, whatever particle it
/// snaps to.
#[derive(Clone, Debug)]
pub struct Reference {
    /// `lamb`, `plane_wave` or `point_source`.
    pub kind: &'static str,
    /// The global displacement component compared (0, 1, 2).
    pub component: usize,
    /// Per receiver: (t, u, v) of that component on the grid.
    pub series: BTreeMap<String, Vec<[f64; 3]>>,
    /// Per receiver, for plane waves: arrival time of a reflection from the far face and
    /// the pulse duration.
    pub reflected: BTreeMap<String, (f64, f64)>,
    /// Per receiver, for a point source: the compared component (the one of its largest
    /// reference velocity) where it differs from `component`, and the end of its window
    /// (the first reflection's arrival).
    pub receiver_component: BTreeMap<String, usize>,
    pub window: BTreeMap<String, f64>,
}

impl Reference {
    pub fn get(&self, name: &str) -> Option<&Vec<[f64; 3]>> {
        self.series.get(name)
    }

    /// The component compared at receiver `name`.
    pub fn component_of(&self, name: &str) -> usize {
        self.receiver_component
            .get(name)
            .copied()
            .unwrap_or(self.component)
    }
}

/// A run's time function as the source time of Stokes' solution.
struct StokesTime(crate::time_function::TimeFunction, f64, f64);

impl spm_analytic::SourceTime for StokesTime {
    fn value(&self, t: f64) -> f64 {
        self.0.value(t)
    }
    fn derivative(&self, t: f64) -> f64 {
        self.0.derivative(t)
    }
    fn second_derivative(&self, t: f64) -> f64 {
        self.0.second_derivative(t).unwrap_or(f64::NAN)
    }
    fn support_start(&self) -> f64 {
        self.1
    }
    fn time_scale(&self) -> f64 {
        self.2
    }
}

/// Stokes' solution of the case's point source at the receivers (written to
/// `dir/NAME.csv`), each on the grid up to the first reflection from any face of the box
/// (min over faces of the distance from the receiver to the source's mirror image, over
/// c_p), on the component of its largest velocity.
pub fn point_source(
    spec: &SceneSpec,
    rec: &Recorder,
    dir: &Path,
    sample_interval: f64,
) -> Result<Reference, RunError> {
    let m = spec.material()?;
    let input = |message: String| RunError::Input {
        key: "reference".into(),
        message,
    };
    let stokes = spm_analytic::Stokes::new(m.lambda, m.mu, m.rho)
        .map_err(|e| input(format!("point-source reference: {e}")))?;
    let src = &spec.sources[0];
    let f = crate::time_function::TimeFunction::from_spec(
        src.time(),
        Path::new("."),
        "sources[0].time",
    )?;
    let (start, scale) = f
        .support_and_scale()
        .ok_or_else(|| input("a point-source reference needs a smooth time function".into()))?;
    let time = StokesTime(f, start, scale);
    let xs = src.position();
    let domain = spec.region()?;
    let all = times(spec, rec, sample_interval);
    let mut out = Reference {
        kind: "point_source",
        component: 2,
        series: BTreeMap::new(),
        reflected: BTreeMap::new(),
        receiver_component: BTreeMap::new(),
        window: BTreeMap::new(),
    };
    for (k, r) in rec.receivers.iter().enumerate() {
        let x = r.requested;
        let first_reflection = spm_scene::Face::ALL
            .iter()
            .map(|&face| {
                let a = face.axis();
                let mut image = xs;
                image[a] = 2.0 * domain.face_coordinate(face) - xs[a];
                (0..3)
                    .map(|i| (x[i] - image[i]).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    / m.c_p()
            })
            .fold(f64::INFINITY, f64::min);
        let rel = [x[0] - xs[0], x[1] - xs[1], x[2] - xs[2]];
        let field = |t: f64| match (src, src.moment()) {
            (SourceSpec::Force { force, .. }, _) => (
                stokes.force_displacement(*force, &time, rel, t),
                stokes.force_velocity(*force, &time, rel, t),
            ),
            (_, Some(mt)) => (
                stokes.moment_displacement(mt, &time, rel, t),
                stokes.moment_velocity(mt, &time, rel, t),
            ),
            _ => unreachable!("a moment-tensor source has a moment tensor"),
        };
        let rows: Vec<(f64, [f64; 3], [f64; 3])> = all
            .iter()
            .take_while(|&&t| t < first_reflection)
            .map(|&t| {
                let (u, v) = field(t);
                (t, u, v)
            })
            .collect();
        let peak = |c: usize| rows.iter().map(|r| r.2[c].abs()).fold(0.0, f64::max);
        let c = (0..3).fold(0, |best, c| if peak(c) > peak(best) { c } else { best });
        let series: Vec<[f64; 3]> = rows.iter().map(|(t, u, v)| [*t, u[c], v[c]]).collect();
        write_series(dir, &r.name, c, &series)?;
        if k == 0 {
            out.component = c;
        }
        out.receiver_component.insert(r.name.clone(), c);
        out.window.insert(r.name.clone(), first_reflection);
        out.series.insert(r.name.clone(), series);
    }
    Ok(out)
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The comparison grid: t_k = k Δs up to `end` (with a 1e-9 Δs allowance for rounding).
pub fn grid(sample_interval: f64, end: f64) -> Vec<f64> {
    let n = (end / sample_interval + 1e-9).floor() as usize;
    (0..=n).map(|k| k as f64 * sample_interval).collect()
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

/// The grid of a run: Δs, up to its last recorded time.
fn times(spec: &SceneSpec, rec: &Recorder, sample_interval: f64) -> Vec<f64> {
    let end = rec
        .series
        .first()
        .and_then(|s| s.main.last())
        .map_or(0.0, |r| r[0])
        .min(spec.time.duration);
    grid(sample_interval, end)
}

/// Lamb's problem at the receivers (written to `dir/NAME.csv`): the scene's rectangle load
/// on a free face of the half-space that face bounds, Poisson solid, triangle in time.
/// `sample_interval` is the scene's Δs (every load case shares the scene's grid).
pub fn lamb(
    spec: &SceneSpec,
    rec: &Recorder,
    dir: &Path,
    sample_interval: f64,
) -> Result<Reference, RunError> {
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
    let t = times(spec, rec, sample_interval);
    let mut series = BTreeMap::new();
    for r in &rec.receivers {
        let at = [r.requested[u], r.requested[v]];
        let s: Vec<[f64; 3]> = half_space
            .series(&patch, at, &tri, &t)
            .into_iter()
            .zip(&t)
            .map(|((uz, vz), &t)| [t, inward * uz, inward * vz])
            .collect();
        write_series(dir, &r.name, k, &s)?;
        series.insert(r.name.clone(), s);
    }
    Ok(Reference {
        kind: "lamb",
        component: k,
        series,
        reflected: BTreeMap::new(),
        receiver_component: BTreeMap::new(),
        window: BTreeMap::new(),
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
pub fn plane_wave(
    spec: &SceneSpec,
    rec: &Recorder,
    dir: &Path,
    sample_interval: f64,
) -> Result<Reference, RunError> {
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
    let domain = spec.region()?;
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
    let t = times(spec, rec, sample_interval);
    let mut series = BTreeMap::new();
    let mut reflected = BTreeMap::new();
    for r in &rec.receivers {
        let d = (r.requested[k] - face_x).abs();
        let s: Vec<[f64; 3]> = t
            .iter()
            .map(|&t| {
                let tau = t - d / c;
                let f = if tau <= 0.0 { 0.0 } else { f.value(tau) };
                [t, amp * integral(time, tau).unwrap_or(0.0), amp * f]
            })
            .collect();
        write_series(dir, &r.name, component, &s)?;
        series.insert(r.name.clone(), s);
        reflected.insert(r.name.clone(), ((2.0 * length - d) / c, end));
    }
    Ok(Reference {
        kind: "plane_wave",
        component,
        series,
        reflected,
        receiver_component: BTreeMap::new(),
        window: BTreeMap::new(),
    })
}
