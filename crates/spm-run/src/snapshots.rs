//! Wavefield snapshots for ParaView: `OUT/snapshots/step_NNNNNN.vtp` (VTK XML PolyData, a
//! point cloud with one vertex cell per particle) and `OUT/snapshots.pvd`, the collection
//! that lists each file with its time, so ParaView plays them as a movie.
//!
//! Each file holds the point data the scene asks for (`output.snapshot_fields`: `u`, `v`,
//! `speed` = |v|) and the particle tags: `face_x_min` … `face_z_max` (0 when the particle is
//! not on that face, else 1 + the face's type: 1 free, 2 transmitting, 3 fixed, 4 symmetry,
//! 5 antisymmetry), `load` (1 + the index of the traction load whose patch holds the
//! particle, 0 none) and `receiver` (1 + the index of the receiver snapped to it, 0 none).
//! Arrays are inline base64 binary (`format="binary"`, a UInt64 byte count first), the
//! compact form every VTK reader accepts without an appended section.
//!
//! The velocity of level n is the recorder's, (uⁿ⁺¹ − uⁿ⁻¹)/(2Δt): uⁿ⁻¹ is copied when
//! level n is due, and the file is written once uⁿ⁺¹ is known. Encoding and writing run on
//! a thread of their own; the stepping thread only copies the case's fields (and waits only
//! when two snapshots are already queued), and the run reports both times.

use crate::RunError;
use spm_scene::spec::{LoadSpec, SceneSpec, SnappedReceiver};
use spm_scene::{Face, Particles};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

/// The static per-particle data of every snapshot file.
struct Static {
    positions: Vec<[f64; 3]>,
    /// (name, values) of the UInt8 face tag arrays.
    tags: Vec<(String, Vec<u8>)>,
    /// Per case: the `load` and `receiver` tags (each case has its own loads and receivers).
    case_tags: Vec<(Vec<i32>, Vec<i32>)>,
    fields: Fields,
}

/// One load case of the snapshots: its output directory, loads and snapped receivers.
pub struct SnapshotCase<'a> {
    pub dir: PathBuf,
    pub loads: &'a [LoadSpec],
    pub receivers: &'a [SnappedReceiver],
}

/// Which point fields the files hold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fields {
    pub u: bool,
    pub v: bool,
    pub speed: bool,
}

/// What the writer thread returns: bytes written, seconds spent, files written.
type WriterResult = Result<(u64, f64, usize), RunError>;

struct Job {
    case: usize,
    dir: PathBuf,
    level: u64,
    u: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
}

/// Times spent on snapshots.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SnapshotReport {
    pub files: usize,
    /// Seconds the stepping thread spent copying fields and handing them over.
    pub stepping_thread_s: f64,
    /// Seconds the writer thread spent encoding and writing.
    pub writer_s: f64,
    pub bytes: u64,
}

/// The snapshots of a run (all its load cases).
pub struct Snapshots {
    levels: BTreeSet<u64>,
    dt: f64,
    k: usize,
    /// Case output directories.
    dirs: Vec<PathBuf>,
    /// uⁿ⁻¹ of the level n due, per case.
    held: Option<(u64, Vec<f64>)>,
    tx: Option<SyncSender<Job>>,
    writer: Option<JoinHandle<WriterResult>>,
    stall: f64,
}

impl Snapshots {
    /// The snapshots `spec` asks for (`None`: none), over levels 0..=`last_level`, for the
    /// load cases `cases` (k cases stored dof-major).
    pub fn new(
        spec: &SceneSpec,
        p: &Particles,
        cases: &[SnapshotCase<'_>],
        dt: f64,
        last_level: u64,
    ) -> Result<Option<Self>, RunError> {
        let dirs: Vec<PathBuf> = cases.iter().map(|c| c.dir.clone()).collect();
        let o = &spec.output;
        let mut levels = BTreeSet::new();
        if o.snapshot_every > 0 {
            levels.extend((0..=last_level).step_by(o.snapshot_every as usize));
        }
        for &t in &o.snapshot_times {
            levels.insert(((t / dt).round() as u64).min(last_level));
        }
        if levels.is_empty() {
            return Ok(None);
        }
        let fields = Fields {
            u: o.snapshot_fields.iter().any(|f| f == "u"),
            v: o.snapshot_fields.iter().any(|f| f == "v"),
            speed: o.snapshot_fields.iter().any(|f| f == "speed"),
        };
        for d in &dirs {
            let s = d.join("snapshots");
            std::fs::create_dir_all(&s).map_err(|e| RunError::io(&s, e))?;
        }
        let st = Arc::new(statics(spec, p, cases, fields));
        let (tx, rx) = sync_channel::<Job>(2);
        let writer = std::thread::spawn(move || {
            let (mut bytes, mut secs, mut files) = (0u64, 0.0, 0usize);
            for job in rx {
                let t = Instant::now();
                let text = vtp(&st, &job);
                let path = job.dir.join("snapshots").join(file_name(job.level));
                std::fs::write(&path, &text).map_err(|e| RunError::io(&path, e))?;
                bytes += text.len() as u64;
                secs += t.elapsed().as_secs_f64();
                files += 1;
            }
            Ok((bytes, secs, files))
        });
        Ok(Some(Self {
            levels,
            dt,
            k: dirs.len().max(1),
            dirs,
            held: None,
            tx: Some(tx),
            writer: Some(writer),
            stall: 0.0,
        }))
    }

    /// After the step that made level `j` (`u` = uʲ, `u_prev` = uʲ⁻¹; j = 0 at the start,
    /// `u_prev` = u⁻¹): hands level j − 1 to the writer when it is due, and keeps uʲ⁻¹ when
    /// level j is.
    pub fn after_step(&mut self, j: u64, u: &[f64], u_prev: &[f64]) -> Result<(), RunError> {
        let t = Instant::now();
        if j >= 1 && self.levels.contains(&(j - 1)) {
            if let Some((level, older)) = self.held.take() {
                debug_assert_eq!(level, j - 1);
                let k = self.k;
                let n = u.len() / (3 * k);
                for (q, dir) in self.dirs.iter().enumerate() {
                    let at = |x: &[f64], a: usize, i: usize| x[(3 * a + i) * k + q];
                    let uu: Vec<[f64; 3]> = (0..n)
                        .map(|a| std::array::from_fn(|i| at(u_prev, a, i)))
                        .collect();
                    let vv: Vec<[f64; 3]> = (0..n)
                        .map(|a| {
                            std::array::from_fn(|i| {
                                (at(u, a, i) - at(&older, a, i)) / (2.0 * self.dt)
                            })
                        })
                        .collect();
                    let job = Job {
                        case: q,
                        dir: dir.clone(),
                        level,
                        u: uu,
                        v: vv,
                    };
                    if let Some(tx) = &self.tx {
                        if tx.send(job).is_err() {
                            // The writer stopped on an error: collect it.
                            self.tx = None;
                            return self.finish().map(|_| ());
                        }
                    }
                }
            }
        }
        if self.levels.contains(&j) {
            self.held = Some((j, u_prev.to_vec()));
        }
        self.stall += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Waits for the writer, writes `snapshots.pvd` in each case directory, and reports.
    pub fn finish(&mut self) -> Result<SnapshotReport, RunError> {
        self.tx = None;
        let Some(w) = self.writer.take() else {
            return Ok(SnapshotReport::default());
        };
        let (bytes, writer_s, files) = w.join().map_err(|_| RunError::Input {
            key: "output.snapshot_every".into(),
            message: "the snapshot writer panicked".into(),
        })??;
        for dir in &self.dirs {
            // Every snapshot file in the directory (a resumed run's earlier ones too).
            let mut levels: Vec<u64> = std::fs::read_dir(dir.join("snapshots"))
                .map_err(|e| RunError::io(&dir.join("snapshots"), e))?
                .filter_map(|e| {
                    let name = e.ok()?.file_name().into_string().ok()?;
                    name.strip_prefix("step_")?
                        .strip_suffix(".vtp")?
                        .parse()
                        .ok()
                })
                .collect();
            levels.sort_unstable();
            let mut pvd = String::from(
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
            );
            for level in levels {
                let _ = writeln!(
                    pvd,
                    "    <DataSet timestep=\"{:e}\" group=\"\" part=\"0\" file=\"snapshots/{}\"/>",
                    level as f64 * self.dt,
                    file_name(level)
                );
            }
            pvd += "  </Collection>\n</VTKFile>\n";
            let path = dir.join("snapshots.pvd");
            std::fs::write(&path, pvd).map_err(|e| RunError::io(&path, e))?;
        }
        Ok(SnapshotReport {
            files,
            stepping_thread_s: self.stall,
            writer_s,
            bytes,
        })
    }
}

/// `step_NNNNNN.vtp`.
pub fn file_name(level: u64) -> String {
    format!("step_{level:06}.vtp")
}

fn statics(spec: &SceneSpec, p: &Particles, cases: &[SnapshotCase<'_>], fields: Fields) -> Static {
    let n = p.positions.len();
    let mut tags = Vec::new();
    for face in Face::ALL {
        let code = 1 + spec.boundary.of(face) as u8;
        let mut v = vec![0u8; n];
        for (bi, &a) in p.boundary.iter().enumerate() {
            if p.facets[bi].iter().any(|f| f.face == face) {
                v[a] = code;
            }
        }
        tags.push((format!("face_{}", face.name()), v));
    }
    // The particles the absorbing layers damp (scene checked before any snapshot).
    if let Ok(Some(d)) = spec.layer_damping(p) {
        tags.push((
            "layer".into(),
            d.iter().map(|&d| u8::from(d > 0.0)).collect(),
        ));
    }
    let case_tags = cases
        .iter()
        .map(|c| {
            let mut load = vec![0i32; n];
            for (li, l) in c.loads.iter().enumerate() {
                let LoadSpec::Traction { face, min, max, .. } = l;
                for (bi, &a) in p.boundary.iter().enumerate() {
                    let x = p.positions[a];
                    let inside = (0..3).all(|i| x[i] >= min[i] - 1e-9 && x[i] <= max[i] + 1e-9);
                    if inside && p.facets[bi].iter().any(|f| f.face == *face) {
                        load[a] = li as i32 + 1;
                    }
                }
            }
            let mut receiver = vec![0i32; n];
            for (ri, r) in c.receivers.iter().enumerate() {
                receiver[r.particle] = ri as i32 + 1;
            }
            (load, receiver)
        })
        .collect();
    Static {
        positions: p.positions.iter().map(|x| [x.x, x.y, x.z]).collect(),
        tags,
        case_tags,
        fields,
    }
}

/// The `.vtp` text of one snapshot.
fn vtp(st: &Static, job: &Job) -> String {
    use spm_output::vtk::{point_cloud, Array, Values};
    let speed: Vec<f64> = if st.fields.speed {
        job.v
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .collect()
    } else {
        Vec::new()
    };
    let mut arrays = Vec::new();
    if st.fields.u {
        arrays.push(Array::new("u", 3, Values::F64(job.u.as_flattened())));
    }
    if st.fields.v {
        arrays.push(Array::new("v", 3, Values::F64(job.v.as_flattened())));
    }
    if st.fields.speed {
        arrays.push(Array::new("speed", 1, Values::F64(&speed)));
    }
    for (name, v) in &st.tags {
        arrays.push(Array::new(name, 1, Values::U8(v)));
    }
    let (load, receiver) = &st.case_tags[job.case];
    arrays.push(Array::new("load", 1, Values::I32(load)));
    arrays.push(Array::new("receiver", 1, Values::I32(receiver)));
    point_cloud(
        "spm snapshot; face_* tags: 0 not on the face, 1 free, 2 transmitting, 3 fixed, 4 symmetry, 5 antisymmetry",
        &st.positions,
        &arrays,
        None,
    )
}
