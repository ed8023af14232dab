//! Time functions f(t) of loads, body forces and prescribed displacements.

use crate::RunError;
use spm_scene::spec::TimeFunctionSpec;
use std::f64::consts::PI;
use std::path::Path;

/// An evaluable time function (CSV tables loaded).
#[derive(Clone, Debug, PartialEq)]
pub enum TimeFunction {
    /// Linear rise to 1 at `t1`, fall to 0 at 2 `t1` (eq. 43 with t1 = 1).
    Triangle { t1: f64 },
    /// (1 − 2π²f²τ²) e^{−π²f²τ²}, τ = t − t0.
    Ricker { f: f64, t0: f64 },
    /// 1 from `t0` on.
    Step { t0: f64 },
    /// Linear interpolation of (t, f) samples; 0 before the first, the last value held after.
    Table { t: Vec<f64>, f: Vec<f64> },
    /// SW4's Gaussian ω/√(2π) e^{−ω²(t−t0)²/2}.
    Gaussian { omega: f64, t0: f64 },
    /// SW4's Brune 1 − (1 + ωτ) e^{−ωτ}, τ = t − t0 ≥ 0.
    Brune { omega: f64, t0: f64 },
    /// The derivative of a function that has one everywhere (not a step, not a derivative).
    Derivative(Box<TimeFunction>),
}

impl TimeFunction {
    /// From a scene entry at `key`; CSV paths are relative to `base_dir`.
    pub fn from_spec(
        spec: &TimeFunctionSpec,
        base_dir: &Path,
        key: &str,
    ) -> Result<Self, RunError> {
        Ok(match *spec {
            TimeFunctionSpec::Triangle { peak_time } => TimeFunction::Triangle { t1: peak_time },
            TimeFunctionSpec::Ricker { frequency, delay } => TimeFunction::Ricker {
                f: frequency,
                t0: delay.unwrap_or(1.5 / frequency),
            },
            TimeFunctionSpec::Step { start } => TimeFunction::Step { t0: start },
            TimeFunctionSpec::Gaussian { frequency, delay } => TimeFunction::Gaussian {
                omega: frequency,
                t0: delay.unwrap_or(Self::GAUSSIAN_DELAY / frequency),
            },
            TimeFunctionSpec::Brune { frequency, delay } => TimeFunction::Brune {
                omega: frequency,
                t0: delay,
            },
            TimeFunctionSpec::Derivative { ref of } => {
                let inner = Self::from_spec(of, base_dir, &format!("{key}.of"))?;
                if matches!(
                    inner,
                    TimeFunction::Step { .. } | TimeFunction::Derivative(_)
                ) {
                    return Err(RunError::Input {
                        key: format!("{key}.of.type"),
                        message: format!(
                            "`{}` has no derivative here (a step's is an impulse; one \
                             derivative only)",
                            of.type_name()
                        ),
                    });
                }
                TimeFunction::Derivative(Box::new(inner))
            }
            TimeFunctionSpec::Csv { ref file } => {
                let path = base_dir.join(file);
                let text = read_table(&path).map_err(|e| RunError::Input {
                    key: format!("{key}.file"),
                    message: e.to_string(),
                })?;
                let (t, f) = parse_table(&text).map_err(|m| RunError::Input {
                    key: format!("{key}.file"),
                    message: format!("{}: {m}", path.display()),
                })?;
                TimeFunction::Table { t, f }
            }
        })
    }

    /// The default delay of a Gaussian, in units of 1/ω: f(0) is e^{−18} ≈ 1.5e-8 of the
    /// peak, so a run from t = 0 starts at rest.
    pub const GAUSSIAN_DELAY: f64 = 6.0;

    /// f(t).
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            TimeFunction::Gaussian { omega, t0 } => {
                let tau = t - t0;
                omega / (2.0 * PI).sqrt() * (-0.5 * (omega * tau).powi(2)).exp()
            }
            TimeFunction::Brune { omega, t0 } => {
                let wt = omega * (t - t0);
                if wt <= 0.0 {
                    0.0
                } else {
                    1.0 - (1.0 + wt) * (-wt).exp()
                }
            }
            TimeFunction::Derivative(ref f) => f.derivative(t),
            TimeFunction::Triangle { t1 } => {
                if t <= 0.0 || t >= 2.0 * t1 {
                    0.0
                } else if t < t1 {
                    t / t1
                } else {
                    (2.0 * t1 - t) / t1
                }
            }
            TimeFunction::Ricker { f, t0 } => {
                let a = (PI * f * (t - t0)).powi(2);
                (1.0 - 2.0 * a) * (-a).exp()
            }
            TimeFunction::Step { t0 } => {
                if t >= t0 {
                    1.0
                } else {
                    0.0
                }
            }
            TimeFunction::Table { t: ref ts, ref f } => {
                if t < ts[0] {
                    return 0.0;
                }
                let last = ts.len() - 1;
                if t >= ts[last] {
                    return f[last];
                }
                // First sample strictly after t: ts[k-1] <= t < ts[k].
                let k = ts.partition_point(|&x| x <= t);
                let w = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
                f[k - 1] + w * (f[k] - f[k - 1])
            }
        }
    }
}

impl TimeFunction {
    /// f′(t), in closed form; one-sided where f has a kink (the triangle's corners, a
    /// table's samples: the slope of the segment that starts at t). A step's derivative is
    /// an impulse: 0 here, and `from_spec` refuses it as the function of a `derivative`.
    pub fn derivative(&self, t: f64) -> f64 {
        match *self {
            TimeFunction::Triangle { t1 } => {
                if t < 0.0 || t >= 2.0 * t1 {
                    0.0
                } else if t < t1 {
                    1.0 / t1
                } else {
                    -1.0 / t1
                }
            }
            TimeFunction::Ricker { f, t0 } => {
                let tau = t - t0;
                let a = (PI * f * tau).powi(2);
                let da = 2.0 * (PI * f).powi(2) * tau;
                -da * (3.0 - 2.0 * a) * (-a).exp()
            }
            TimeFunction::Step { .. } | TimeFunction::Derivative(_) => 0.0,
            TimeFunction::Table { t: ref ts, ref f } => {
                if t < ts[0] || t >= ts[ts.len() - 1] {
                    return 0.0;
                }
                let k = ts.partition_point(|&x| x <= t);
                (f[k] - f[k - 1]) / (ts[k] - ts[k - 1])
            }
            TimeFunction::Gaussian { omega, t0 } => -omega * omega * (t - t0) * self.value(t),
            TimeFunction::Brune { omega, t0 } => {
                let wt = omega * (t - t0);
                if wt <= 0.0 {
                    0.0
                } else {
                    omega * wt * (-wt).exp()
                }
            }
        }
    }
}

impl TimeFunction {
    /// f″(t) of the smooth functions (Gaussian, Ricker, Brune), in closed form; `None` for
    /// the others (a triangle's, a step's and a table's are impulses at their kinks).
    pub fn second_derivative(&self, t: f64) -> Option<f64> {
        match *self {
            TimeFunction::Gaussian { omega, t0 } => {
                let w2 = omega * omega;
                let tau = t - t0;
                Some((w2 * w2 * tau * tau - w2) * self.value(t))
            }
            TimeFunction::Ricker { f, t0 } => {
                let b = (PI * f).powi(2);
                let a = b * (t - t0).powi(2);
                Some(-2.0 * b * (-a).exp() * (3.0 - 12.0 * a + 4.0 * a * a))
            }
            TimeFunction::Brune { omega, t0 } => {
                let wt = omega * (t - t0);
                Some(if wt <= 0.0 {
                    0.0
                } else {
                    omega * omega * (1.0 - wt) * (-wt).exp()
                })
            }
            _ => None,
        }
    }

    /// Before this time f, f′ and f″ are 0 to the last bit (the Gaussian's and Ricker's
    /// tails: e^{−800}), and the shortest time over which f varies: what Stokes'
    /// near-field quadrature needs (`spm_analytic::SourceTime`). `None` for the functions
    /// without a closed-form second derivative.
    pub fn support_and_scale(&self) -> Option<(f64, f64)> {
        match *self {
            TimeFunction::Gaussian { omega, t0 } => Some((t0 - 40.0 / omega, 1.0 / omega)),
            TimeFunction::Ricker { f, t0 } => Some((t0 - 9.0 / (PI * f), 0.2 / f)),
            TimeFunction::Brune { omega, t0 } => Some((t0, 1.0 / omega)),
            _ => None,
        }
    }
}

/// The largest time-function table read: 256 MiB of text (10⁷ samples take ~0.5 GB).
const MAX_TABLE_BYTES: u64 = 256 << 20;

/// Why a time-function table could not be read as text.
#[derive(Debug, thiserror::Error)]
enum TableFileError {
    #[error("cannot read {}: {error}", path.display())]
    Io {
        path: std::path::PathBuf,
        error: std::io::Error,
    },
    #[error("{} is not a file (expected a CSV table t,f)", path.display())]
    NotAFile { path: std::path::PathBuf },
    #[error(
        "{} is larger than {} MiB (a time-function table is text t,f)",
        path.display(),
        MAX_TABLE_BYTES >> 20
    )]
    TooLarge { path: std::path::PathBuf },
    #[error("{} is not UTF-8 text (byte {valid_up_to})", path.display())]
    NotUtf8 {
        path: std::path::PathBuf,
        valid_up_to: usize,
    },
}

/// The text of a table file, refused when it is not a regular file, not UTF-8 or larger
/// than [`MAX_TABLE_BYTES`] (read no further than that: `/dev/zero` fails at once).
fn read_table(path: &Path) -> Result<String, TableFileError> {
    use std::io::Read;
    let path_buf = || path.to_path_buf();
    let io = |error| TableFileError::Io {
        path: path_buf(),
        error,
    };
    if !std::fs::metadata(path).map_err(io)?.is_file() {
        return Err(TableFileError::NotAFile { path: path_buf() });
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_TABLE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_TABLE_BYTES {
        return Err(TableFileError::TooLarge { path: path_buf() });
    }
    String::from_utf8(bytes).map_err(|e| TableFileError::NotUtf8 {
        path: path_buf(),
        valid_up_to: e.utf8_error().valid_up_to(),
    })
}

/// Every time function of `spec`'s load cases evaluated into a [`TimeFunction`], CSV tables
/// read and checked, each problem with its key: what the run refuses before it assembles
/// anything, and what `spm check` reports.
pub fn problems(spec: &spm_scene::SceneSpec, base_dir: &Path) -> Vec<RunError> {
    let mut v = Vec::new();
    let mut add = |spec: &TimeFunctionSpec, key: String| {
        if let Err(e) = TimeFunction::from_spec(spec, base_dir, &key) {
            v.push(e);
        }
    };
    let cases = spec.load_cases();
    for (q, (_, c)) in cases.iter().enumerate() {
        let at = if spec.cases.is_empty() {
            String::new()
        } else {
            format!("cases[{q}].")
        };
        for (i, l) in c.loads.iter().enumerate() {
            let spm_scene::spec::LoadSpec::Traction { time, .. } = l;
            add(time, format!("{at}loads[{i}].time"));
        }
        for (i, b) in c.body_forces.iter().enumerate() {
            add(&b.time, format!("{at}body_forces[{i}].time"));
        }
        for (i, src) in c.sources.iter().enumerate() {
            add(src.time(), format!("{at}sources[{i}].time"));
        }
        for (i, d) in c.displacements.iter().enumerate() {
            add(&d.time, format!("{at}displacements[{i}].time"));
        }
    }
    v
}

/// What is wrong with a time-function table's rows (line numbers from 1).
#[derive(Debug, thiserror::Error)]
enum TableError {
    #[error("line {line}: `{text}` is not two numbers t,f")]
    NotNumbers { line: usize, text: String },
    #[error("line {line}: {columns} columns, expected two (t,f)")]
    Columns { line: usize, columns: usize },
    #[error("line {line}: non-finite value")]
    NonFinite { line: usize },
    #[error("line {line}: t = {t} does not increase (previous {previous})")]
    NotIncreasing { line: usize, t: f64, previous: f64 },
    #[error("no samples")]
    Empty,
}

/// Parses `t,f` rows (comma or whitespace separated; `#` comments; one optional header).
fn parse_table(text: &str) -> Result<(Vec<f64>, Vec<f64>), TableError> {
    let (mut t, mut f) = (Vec::new(), Vec::new());
    let mut header_seen = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        let nums: Option<Vec<f64>> = cols.iter().map(|c| c.parse::<f64>().ok()).collect();
        let Some(nums) = nums else {
            if t.is_empty() && !header_seen {
                header_seen = true;
                continue;
            }
            return Err(TableError::NotNumbers {
                line: i + 1,
                text: line.to_string(),
            });
        };
        if nums.len() != 2 {
            return Err(TableError::Columns {
                line: i + 1,
                columns: nums.len(),
            });
        }
        if !nums.iter().all(|x| x.is_finite()) {
            return Err(TableError::NonFinite { line: i + 1 });
        }
        if let Some(&prev) = t.last() {
            if nums[0] <= prev {
                return Err(TableError::NotIncreasing {
                    line: i + 1,
                    t: nums[0],
                    previous: prev,
                });
            }
        }
        t.push(nums[0]);
        f.push(nums[1]);
    }
    if t.is_empty() {
        return Err(TableError::Empty);
    }
    Ok((t, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every closed form's derivative against a centred difference of its value, away
    /// from kinks; the Gaussian's integral is 1 and Brune rises from 0 to 1.
    #[test]
    fn derivatives_match_differences_and_sw4_normalisations() {
        let fs = [
            TimeFunction::Triangle { t1: 0.7 },
            TimeFunction::Ricker { f: 2.0, t0: 0.75 },
            TimeFunction::Gaussian {
                omega: 10.0,
                t0: 0.6,
            },
            TimeFunction::Brune {
                omega: 10.0,
                t0: 0.1,
            },
            TimeFunction::Table {
                t: vec![0.0, 0.5, 1.5],
                f: vec![0.0, 2.0, -1.0],
            },
        ];
        let h = 1e-6;
        for f in &fs {
            for k in 0..200 {
                let t = 0.013 + k as f64 * 0.0101;
                let kink = [0.0, 0.5, 0.7, 1.4, 1.5]
                    .iter()
                    .any(|&c| (t - c).abs() < 2.0 * h);
                if kink {
                    continue;
                }
                let fd = (f.value(t + h) - f.value(t - h)) / (2.0 * h);
                let d = f.derivative(t);
                assert!(
                    (fd - d).abs() <= 1e-6 * (1.0 + d.abs()),
                    "{f:?} at {t}: {d} vs {fd}"
                );
                let df = TimeFunction::Derivative(Box::new(f.clone()));
                assert_eq!(df.value(t), d);
            }
        }
        let g = TimeFunction::Gaussian {
            omega: 10.0,
            t0: 0.6,
        };
        let n = 20000;
        let dt = 1.2 / n as f64;
        let integral: f64 = (0..n).map(|i| g.value((i as f64 + 0.5) * dt) * dt).sum();
        assert!((integral - 1.0).abs() < 1e-7, "{integral}");
        let b = TimeFunction::Brune {
            omega: 10.0,
            t0: 0.1,
        };
        assert_eq!(b.value(0.1), 0.0);
        assert!((b.value(10.0) - 1.0).abs() < 1e-15);
        assert!(g.value(0.0) < 2e-8 * g.value(0.6));
    }

    /// f″ against a centred difference of f′ for the smooth functions.
    #[test]
    fn second_derivatives_match_differences() {
        let fs = [
            TimeFunction::Ricker { f: 2.0, t0: 0.75 },
            TimeFunction::Gaussian {
                omega: 10.0,
                t0: 0.6,
            },
            TimeFunction::Brune {
                omega: 10.0,
                t0: 0.1,
            },
        ];
        let h = 1e-6;
        for f in &fs {
            for k in 0..200 {
                let t = 0.013 + k as f64 * 0.0101;
                if (t - 0.1).abs() < 2.0 * h {
                    continue;
                }
                let fd = (f.derivative(t + h) - f.derivative(t - h)) / (2.0 * h);
                let d = f.second_derivative(t).unwrap();
                let scale = 1.0
                    + (0..50)
                        .map(|i| f.second_derivative(i as f64 * 0.04).unwrap().abs())
                        .fold(0.0, f64::max);
                assert!((fd - d).abs() <= 1e-6 * scale, "{f:?} at {t}: {d} vs {fd}");
            }
        }
    }

    #[test]
    fn the_derivative_of_a_step_is_refused_with_its_key() {
        let spec = TimeFunctionSpec::Derivative {
            of: Box::new(TimeFunctionSpec::Step { start: 0.0 }),
        };
        let e = TimeFunction::from_spec(&spec, Path::new("."), "sources[0].time").unwrap_err();
        assert!(e.to_string().contains("sources[0].time.of.type"), "{e}");
    }

    #[test]
    fn triangle_is_eq_43() {
        let f = TimeFunction::Triangle { t1: 1.0 };
        for (t, v) in [
            (-1.0, 0.0),
            (0.0, 0.0),
            (0.25, 0.25),
            (1.0, 1.0),
            (1.5, 0.5),
            (2.0, 0.0),
            (3.0, 0.0),
        ] {
            assert_eq!(f.value(t), v, "t = {t}");
        }
    }

    #[test]
    fn ricker_peaks_at_its_delay() {
        let f = TimeFunction::Ricker { f: 2.0, t0: 0.75 };
        assert_eq!(f.value(0.75), 1.0);
        assert!(f.value(0.0).abs() < 1e-7);
    }

    #[test]
    fn table_interpolates_and_reports_bad_rows() {
        let (t, f) = parse_table("t,f\n0,0\n1, 2 # ramp\n\n3 2\n").unwrap();
        let tf = TimeFunction::Table { t, f };
        assert_eq!(tf.value(-0.1), 0.0);
        assert_eq!(tf.value(0.5), 1.0);
        assert_eq!(tf.value(2.0), 2.0);
        assert_eq!(tf.value(9.0), 2.0);
        assert!(parse_table("0,0\n0,1\n")
            .unwrap_err()
            .to_string()
            .contains("line 2"));
        assert!(parse_table("0,0\nx,1\n")
            .unwrap_err()
            .to_string()
            .contains("line 2"));
        assert!(parse_table("0,0,1\n")
            .unwrap_err()
            .to_string()
            .contains("columns"));
        assert!(parse_table("# nothing\n")
            .unwrap_err()
            .to_string()
            .contains("no samples"));
    }
}
