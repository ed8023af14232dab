//! Receivers: u and v of the snapped particles at every recorded level, written
//! progressively (a row reaches the file as soon as its velocity is known), so a crash
//! loses nothing already computed.
//!
//! Level n is final once the step to n + 1 is done (the filter with `levels = "both"`
//! smooths uⁿ during that step); its velocity is the central difference
//! vⁿ = (uⁿ⁺¹ − uⁿ⁻¹)/(2Δt) of recorded levels, the velocity of eq. (33a).

use crate::RunError;
use spm_scene::spec::SnappedReceiver;
use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// What one receiver records of the particle values: (column, per-component weight), the
/// receiver's row of the de-convolution D or of galerkin's interpolation Σ_I ψ_I(x) u_I.
pub type ReceiverRow = Vec<(usize, [f64; 3])>;

/// One recorded row: t, u (3), v (3).
pub type Row = [f64; 7];

/// The CSV header of receiver files.
pub const HEADER: &str = "t,ux,uy,uz,vx,vy,vz";

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Level {
    n: i64,
    raw: Vec<[f64; 3]>,
    dec: Option<Vec<[f64; 3]>>,
}

/// What a checkpoint keeps of a recorder: its window of levels, the lengths of its files
/// and the rows recorded so far.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecorderState {
    window: Vec<Level>,
    lengths: Vec<(u64, Option<u64>)>,
    main: Vec<Vec<Row>>,
    smoothed: Vec<Option<Vec<Row>>>,
}

impl RecorderState {
    /// The files this state continues, `dir/NAME.csv` (and `NAME.smoothed.csv`), each with
    /// the length the checkpoint recorded; `names` are the receivers' names in order.
    pub(crate) fn files(&self, dir: &Path, names: &[String]) -> Vec<(PathBuf, u64)> {
        let mut v = Vec::new();
        for (name, (m, s)) in names.iter().zip(&self.lengths) {
            v.push((dir.join(format!("{name}.csv")), *m));
            if let Some(s) = s {
                v.push((dir.join(format!("{name}.smoothed.csv")), *s));
            }
        }
        v
    }

    /// Receivers recorded.
    pub(crate) fn receiver_count(&self) -> usize {
        self.lengths.len()
    }
}

/// Recorded series of one receiver.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// De-convolved rows when de-convolution is on, else the raw rows.
    pub main: Vec<Row>,
    /// Raw (smoothed) rows when de-convolution is on.
    pub smoothed: Option<Vec<Row>>,
}

/// A CSV file written line by line and flushed after each, with its length kept.
pub(crate) struct Sink {
    path: PathBuf,
    file: BufWriter<File>,
    len: u64,
}

impl Sink {
    pub(crate) fn create(path: PathBuf, header: &str) -> Result<Self, RunError> {
        let f = File::create(&path).map_err(|e| RunError::io(&path, e))?;
        let mut s = Sink {
            path,
            file: BufWriter::new(f),
            len: 0,
        };
        s.line(header)?;
        Ok(s)
    }
    /// Reopens a file written by an interrupted run, cut back to `len` bytes.
    pub(crate) fn resume(path: PathBuf, len: u64) -> Result<Self, RunError> {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(|e| RunError::io(&path, e))?;
        let found = f.metadata().map_err(|e| RunError::io(&path, e))?.len();
        if found < len {
            return Err(RunError::Input {
                key: "--resume".into(),
                message: format!(
                    "{} has {found} bytes, fewer than the {len} the checkpoint recorded",
                    path.display()
                ),
            });
        }
        f.set_len(len).map_err(|e| RunError::io(&path, e))?;
        let mut file = BufWriter::new(f);
        use std::io::Seek;
        file.seek(std::io::SeekFrom::Start(len))
            .map_err(|e| RunError::io(&path, e))?;
        Ok(Sink { path, file, len })
    }
    pub(crate) fn line(&mut self, text: &str) -> Result<(), RunError> {
        writeln!(self.file, "{text}")
            .and_then(|_| self.file.flush())
            .map_err(|e| RunError::io(&self.path, e))?;
        self.len += text.len() as u64 + 1;
        Ok(())
    }
    pub(crate) fn len(&self) -> u64 {
        self.len
    }
    /// A sink to be replaced by [`Sink::resume`] (writes go to a closed sink-hole).
    pub(crate) fn placeholder(path: PathBuf) -> Self {
        let f = File::options()
            .append(true)
            .open("/dev/null")
            .expect("/dev/null opens");
        Sink {
            path,
            file: BufWriter::new(f),
            len: 0,
        }
    }
}

fn format_row(r: &Row) -> String {
    let v: Vec<String> = r.iter().map(|x| format!("{x:e}")).collect();
    v.join(",")
}

/// The receivers of a run.
pub struct Recorder {
    pub receivers: Vec<SnappedReceiver>,
    d_rows: Option<Vec<ReceiverRow>>,
    sinks: Vec<(Sink, Option<Sink>)>,
    window: VecDeque<Level>,
    every: u64,
    last: i64,
    dt: f64,
    /// Cases stepped together, and this recorder's case.
    k: usize,
    q: usize,
    pub series: Vec<Series>,
}

impl Recorder {
    /// Files `dir/NAME.csv` (and `NAME.smoothed.csv` with de-convolution, whose rows
    /// `d_rows` has one per receiver) for rows at levels 0, every, 2·every, … ≤ `last`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        dir: &Path,
        receivers: Vec<SnappedReceiver>,
        d_rows: Option<Vec<ReceiverRow>>,
        every: u64,
        last: i64,
        dt: f64,
        k: usize,
        q: usize,
        create: bool,
    ) -> Result<Self, RunError> {
        std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
        assert!(d_rows.as_ref().is_none_or(|d| d.len() == receivers.len()));
        let mut sinks = Vec::new();
        // Resumed runs open their files in `restore` instead.
        if create {
            for r in &receivers {
                let main = Sink::create(dir.join(format!("{}.csv", r.name)), HEADER)?;
                let smoothed = match d_rows {
                    Some(_) => Some(Sink::create(
                        dir.join(format!("{}.smoothed.csv", r.name)),
                        HEADER,
                    )?),
                    None => None,
                };
                sinks.push((main, smoothed));
            }
        }
        let series = vec![
            Series {
                main: vec![],
                smoothed: d_rows.as_ref().map(|_| vec![]),
            };
            receivers.len()
        ];
        Ok(Self {
            receivers,
            d_rows,
            sinks,
            window: VecDeque::new(),
            every,
            last,
            dt,
            k,
            q,
            series,
        })
    }

    /// The state a checkpoint keeps.
    pub fn state(&self) -> RecorderState {
        RecorderState {
            window: self.window.iter().cloned().collect(),
            lengths: self
                .sinks
                .iter()
                .map(|(m, s)| (m.len(), s.as_ref().map(Sink::len)))
                .collect(),
            main: self.series.iter().map(|s| s.main.clone()).collect(),
            smoothed: self.series.iter().map(|s| s.smoothed.clone()).collect(),
        }
    }

    /// Continues from a checkpoint: files cut back to their recorded lengths, window and
    /// rows restored.
    pub fn restore(&mut self, dir: &Path, st: RecorderState) -> Result<(), RunError> {
        if st.lengths.len() != self.receivers.len() || st.main.len() != self.receivers.len() {
            return Err(RunError::Input {
                key: "--resume".into(),
                message: "the checkpoint records other receivers than the scene has".into(),
            });
        }
        self.sinks.clear();
        for (i, r) in self.receivers.iter().enumerate() {
            let (m, s) = st.lengths[i];
            let main = Sink::resume(dir.join(format!("{}.csv", r.name)), m)?;
            let smoothed = match s {
                Some(len) => Some(Sink::resume(
                    dir.join(format!("{}.smoothed.csv", r.name)),
                    len,
                )?),
                None => None,
            };
            self.sinks.push((main, smoothed));
        }
        self.window = st.window.into_iter().collect();
        for (i, (m, s)) in st.main.into_iter().zip(st.smoothed).enumerate() {
            self.series[i] = Series {
                main: m,
                smoothed: s,
            };
        }
        Ok(())
    }

    /// Records the final level `n` of the full displacement `u` (all cases, dof-major);
    /// writes the row of level n − 1 when it is due.
    pub fn push(&mut self, n: i64, u: &[f64]) -> Result<(), RunError> {
        let (k, q) = (self.k, self.q);
        let at = |dof: usize| u[dof * k + q];
        let raw = self
            .receivers
            .iter()
            .map(|r| {
                let p = 3 * r.particle;
                [at(p), at(p + 1), at(p + 2)]
            })
            .collect();
        let dec = self.d_rows.as_ref().map(|rows| {
            rows.iter()
                .map(|row| {
                    let mut s = [0.0; 3];
                    for &(b, w) in row {
                        for i in 0..3 {
                            s[i] += w[i] * at(3 * b + i);
                        }
                    }
                    s
                })
                .collect()
        });
        self.window.push_back(Level { n, raw, dec });
        if self.window.len() > 3 {
            self.window.pop_front();
        }
        if self.window.len() == 3 {
            let j = self.window[1].n;
            if j >= 0 && j <= self.last && j as u64 % self.every == 0 {
                self.write_row(j)?;
            }
        }
        Ok(())
    }

    fn write_row(&mut self, j: i64) -> Result<(), RunError> {
        let t = j as f64 * self.dt;
        let (a, b, c) = (&self.window[0], &self.window[1], &self.window[2]);
        let row = |m: &[[f64; 3]], p: &[[f64; 3]], q: &[[f64; 3]], r: usize| -> Row {
            let mut out = [t, 0., 0., 0., 0., 0., 0.];
            for i in 0..3 {
                out[1 + i] = p[r][i];
                out[4 + i] = (q[r][i] - m[r][i]) / (2.0 * self.dt);
            }
            out
        };
        for r in 0..self.receivers.len() {
            let raw = row(&a.raw, &b.raw, &c.raw, r);
            match (&a.dec, &b.dec, &c.dec) {
                (Some(da), Some(db), Some(dc)) => {
                    let dec = row(da, db, dc, r);
                    self.sinks[r].0.line(&format_row(&dec))?;
                    self.series[r].main.push(dec);
                    if let Some(s) = self.sinks[r].1.as_mut() {
                        s.line(&format_row(&raw))?;
                    }
                    if let Some(s) = self.series[r].smoothed.as_mut() {
                        s.push(raw);
                    }
                }
                _ => {
                    self.sinks[r].0.line(&format_row(&raw))?;
                    self.series[r].main.push(raw);
                }
            }
        }
        Ok(())
    }
}

/// `receivers.npz` (`numpy.load` reads it): the time vector `t` (T,), and per receiver an
/// array `NAME` (T × 6: ux, uy, uz, vx, vy, vz, the columns of `NAME.csv`) and, with
/// de-convolution on, `NAME.smoothed` (the raw particle values). Every receiver records
/// the same levels, so one `t` serves all; rows recorded before a failure are kept.
pub fn write_npz(
    path: &Path,
    receivers: &[SnappedReceiver],
    series: &[Series],
) -> Result<(), RunError> {
    use spm_output::npz::{npy_bytes, zip_bytes};
    let le =
        |v: &mut dyn Iterator<Item = f64>| -> Vec<u8> { v.flat_map(|x| x.to_le_bytes()).collect() };
    let t: Vec<f64> = series
        .first()
        .map_or(Vec::new(), |s| s.main.iter().map(|r| r[0]).collect());
    let mut names: Vec<String> = vec!["t.npy".into()];
    let mut arrays: Vec<Vec<u8>> = vec![npy_bytes("<f8", &[t.len()], &le(&mut t.iter().copied()))];
    let table = |rows: &[Row]| {
        npy_bytes(
            "<f8",
            &[rows.len(), 6],
            &le(&mut rows.iter().flat_map(|r| r[1..].iter().copied())),
        )
    };
    for (r, s) in receivers.iter().zip(series) {
        names.push(format!("{}.npy", r.name));
        arrays.push(table(&s.main));
        if let Some(sm) = &s.smoothed {
            names.push(format!("{}.smoothed.npy", r.name));
            arrays.push(table(sm));
        }
    }
    let refs: Vec<(&str, Vec<u8>)> = names.iter().map(String::as_str).zip(arrays).collect();
    let bytes = zip_bytes(&refs).map_err(|e| RunError::io(path, e))?;
    std::fs::write(path, bytes).map_err(|e| RunError::io(path, e))
}
