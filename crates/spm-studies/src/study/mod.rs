//! `spm study`: the speed/accuracy trade of every knob, measured on a scene with an analytic
//! reference (the embedded Lamb scene by default).
//!
//! Each point of the grid is one `spm run` of this executable in its own process (so its
//! peak memory is its own, a failed point does not stop the sweep, and `--jobs` bounds how
//! many are in memory at once). Points that share a geometry (the operator store's key) run
//! one after the other in the same job: the first assembles with `--rebuild` (its assembly
//! time is the geometry's), the others load the stored operators.
//!
//! Outputs: `study.csv` (one row per point), `pareto.png` (error against cost, the front
//! marked) and `study.md` (the front and the recommended settings for three budgets).

mod grid;
mod page;

pub use grid::{grid, Point};
use page::write_outputs;
pub use page::{pareto, FRONT_RESOLUTION};

use anyhow::{Context, Result};
use serde_json::Value;
use spm_scene::spec::SceneSpec;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

/// What one point measured.
#[derive(Clone, Debug, Default)]
pub struct Row {
    pub status: String,
    pub message: String,
    pub particles: u64,
    pub nnz_blocks: u64,
    pub bytes_per_step: u64,
    pub steps: u64,
    pub assembly_s: f64,
    pub load_s: f64,
    pub critical_s: f64,
    pub stepping_s: f64,
    pub peak_memory_mb: f64,
    /// Where the run's operators came from: `assembled_and_saved` (its peak memory includes
    /// the assembly) or `store`.
    pub operators: String,
    /// vz relative L2 over [0, window] per receiver.
    pub errors: BTreeMap<String, f64>,
}

impl Row {
    /// Mean of the receivers' errors (NaN when the run failed).
    pub fn error(&self) -> f64 {
        if self.errors.is_empty() {
            return f64::NAN;
        }
        self.errors.values().sum::<f64>() / self.errors.len() as f64
    }
    /// What the point costs from scratch: assembling its geometry, the critical step and
    /// the stepping.
    pub fn cost(&self) -> f64 {
        self.assembly_s + self.critical_s + self.stepping_s
    }
}

fn f(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64().unwrap_or(f64::NAN)
}

fn read_row(dir: &Path) -> Result<Row> {
    let s: Value = serde_json::from_slice(
        &std::fs::read(dir.join("summary.json"))
            .with_context(|| format!("reading {}", dir.join("summary.json").display()))?,
    )?;
    let mut errors = BTreeMap::new();
    if let Some(Value::Object(r)) = s.get("receivers") {
        for (name, m) in r {
            if let Some(e) = m.get("vz_rel_l2_0_6").and_then(|e| e.as_f64()) {
                errors.insert(name.clone(), e);
            }
        }
    }
    Ok(Row {
        status: s["status"].as_str().unwrap_or("").into(),
        message: s["error"].as_str().unwrap_or("").into(),
        particles: s["particles"].as_u64().unwrap_or(0),
        nnz_blocks: s["nnz_blocks"].as_u64().unwrap_or(0),
        bytes_per_step: s["bytes_per_step"].as_u64().unwrap_or(0),
        steps: s["steps"].as_u64().unwrap_or(0),
        assembly_s: f(&s, &["wall_seconds", "assembly"]),
        load_s: f(&s, &["operators", "seconds"]),
        critical_s: f(&s, &["wall_seconds", "critical_step"]),
        stepping_s: f(&s, &["wall_seconds", "stepping"]),
        peak_memory_mb: f(&s, &["peak_memory_bytes"]) / 1e6,
        operators: s["operators"]["source"].as_str().unwrap_or("").into(),
        errors,
    })
}

/// Options of `spm study`.
pub struct StudyArgs<'a> {
    pub scene: Option<&'a Path>,
    pub sets: &'a [String],
    pub out: &'a Path,
    pub runs: &'a Path,
    pub full: bool,
    pub jobs: usize,
    pub threads: Option<usize>,
    pub n: &'a [usize],
    pub only: &'a [String],
    pub store: Option<&'a Path>,
    /// Do not run: rebuild the outputs from the runs already in `runs`.
    pub report_only: bool,
}

pub fn study(a: &StudyArgs) -> Result<()> {
    let text = match a.scene {
        Some(p) => spm_scene::read_scene_file(p)?,
        None => spm_scene::spec::DEFAULT_SCENE_TOML.to_string(),
    };
    let points = selected_points(a)?;
    let groups = geometry_groups(a, &text, &points)?;
    std::fs::create_dir_all(a.out)?;
    std::fs::create_dir_all(a.runs)?;
    let scene_file = a.runs.join("study_scene.toml");
    std::fs::write(&scene_file, &text)?;
    let exe = std::env::current_exe()?;
    let jobs = a.jobs.max(1);
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let threads = a.threads.unwrap_or((cores / jobs).max(1));
    eprintln!(
        "spm study: {} points in {} geometries, {jobs} job(s) of {threads} thread(s); runs in {}",
        points.len(),
        groups.len(),
        a.runs.display()
    );
    let bar = study_bar(points.len());
    // Without a terminal (a log file) the bar is hidden: one line per point instead.
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let queue: Mutex<Vec<Vec<usize>>> = Mutex::new(groups.into_values().rev().collect());
    let rows: Mutex<BTreeMap<usize, Row>> = Mutex::new(BTreeMap::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let Some(group) = queue.lock().unwrap().pop() else {
                    break;
                };
                // What the geometry costs once (the assembly and the critical step, stored
                // with its operators), measured by its first point; the others load both.
                let mut geometry = (f64::NAN, f64::NAN);
                for (j, &i) in group.iter().enumerate() {
                    let p = &points[i];
                    let mut row = run_point(a, p, &exe, &scene_file, threads, j == 0);
                    if j == 0 {
                        geometry = (row.assembly_s, row.critical_s);
                    } else {
                        (row.assembly_s, row.critical_s) = geometry;
                    }
                    bar.set_message(p.name.clone());
                    bar.inc(1);
                    if !tty {
                        eprintln!(
                            "  [{}/{}] {}: {}, error {:.3}, cost {:.2} s",
                            bar.position(),
                            points.len(),
                            p.name,
                            row.status,
                            row.error(),
                            row.cost()
                        );
                    }
                    rows.lock().unwrap().insert(i, row);
                }
            });
        }
    });
    bar.finish_and_clear();
    let rows = rows.into_inner().unwrap();
    let rows: Vec<(&Point, Row)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (p, rows[&i].clone()))
        .collect();
    write_outputs(a, &rows)
}

/// The grid's points that `--only` selects; each `--only` pattern must select something.
fn selected_points(a: &StudyArgs) -> Result<Vec<Point>> {
    let all = grid(a.full, a.n);
    // Each --only pattern must select something: a misspelt or outdated name is an error,
    // not a silently smaller study.
    if let Some(o) = a
        .only
        .iter()
        .find(|o| !all.iter().any(|p| p.name.contains(o.as_str())))
    {
        anyhow::bail!(
            "spm study: --only {o}: no point of the {} grid has it in its name{}",
            if a.full { "full" } else { "default" },
            if a.full {
                ""
            } else {
                " (its galerkin points are at h/dx 0.65 and 1; `--full` for every combination)"
            }
        );
    }
    let points: Vec<Point> = all
        .into_iter()
        .filter(|p| a.only.is_empty() || a.only.iter().any(|o| p.name.contains(o.as_str())))
        .collect();
    anyhow::ensure!(
        !points.is_empty(),
        "spm study: no point of the grid is selected"
    );
    Ok(points)
}

/// The points by geometry (the operator store's key), after checking that each parses and
/// has a reference.
fn geometry_groups(
    a: &StudyArgs,
    text: &str,
    points: &[Point],
) -> Result<BTreeMap<String, Vec<usize>>> {
    // Every point parses (a bad --set fails here, before any run), has a reference, and
    // belongs to the group of its geometry.
    let mut groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        let sets: Vec<String> = a.sets.iter().cloned().chain(p.sets()).collect();
        let spec = SceneSpec::parse_with_overrides(text, &sets)
            .with_context(|| format!("study point {}", p.name))?;
        anyhow::ensure!(
            spec.reference.kind != spm_scene::spec::ReferenceKind::None,
            "spm study: the scene has no analytic reference (reference.kind = none); the study \
             measures errors against one (lamb or plane_wave)"
        );
        groups
            .entry(spm_store::key_of(&spec)?.hex())
            .or_default()
            .push(i);
    }
    Ok(groups)
}

/// The study's progress bar.
fn study_bar(points: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(points as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "  study [{bar:40}] {pos}/{len} points, elapsed {elapsed}, eta {eta} {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// One point run as `spm run` in its own process (`first` of its geometry: `--rebuild`,
/// so its assembly time is the geometry's), and its row of the table.
fn run_point(
    a: &StudyArgs,
    p: &Point,
    exe: &Path,
    scene_file: &Path,
    threads: usize,
    first: bool,
) -> Row {
    let dir = a.runs.join(&p.name);
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("--threads").arg(threads.to_string());
    cmd.arg("run").arg(scene_file).arg("--quiet");
    cmd.arg("--out").arg(&dir);
    if let Some(st) = a.store {
        cmd.arg("--store").arg(st);
    }
    if first {
        cmd.arg("--rebuild");
    }
    for x in a.sets.iter().cloned().chain(p.sets()) {
        cmd.arg("--set").arg(x);
    }
    let out = if a.report_only {
        Err(std::io::Error::other("--report-only: not run"))
    } else {
        let _ = std::fs::remove_dir_all(&dir);
        cmd.output()
    };
    match read_row(&dir) {
        Ok(r) => r,
        Err(e) => Row {
            status: "failed".into(),
            message: match &out {
                Ok(o) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
                Err(x) => x.to_string(),
            }
            .lines()
            .last()
            .map_or(e.to_string(), |l| l.to_string()),
            ..Default::default()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::grid::point;
    use super::*;

    fn row(cost: f64, error: f64) -> Row {
        Row {
            stepping_s: cost,
            errors: BTreeMap::from([("r".to_string(), error)]),
            ..Default::default()
        }
    }

    #[test]
    fn the_front_keeps_each_point_cheaper_than_every_more_accurate_one() {
        let p = point("paper", 9, 1.0, None, 0.1, "eq38", 1, "f64");
        let rows: Vec<(&Point, Row)> = [
            (1.0, 0.9),
            (2.0, 0.5),
            (3.0, 0.6),                // dearer and worse than the point at 2 s: off
            (4.0, 0.5 * (1.0 - 1e-4)), // better only in the fourth digit: off
            (5.0, 0.2),
            (0.5, f64::NAN), // failed: off
        ]
        .iter()
        .map(|&(c, e)| (&p, row(c, e)))
        .collect();
        assert_eq!(pareto(&rows), vec![0, 1, 4]);
    }

    #[test]
    fn point_names_and_overrides_say_every_axis() {
        let p = point("paper", 29, 1.2, None, 0.5, "van_cittert", 4, "f32");
        assert_eq!(p.name, "paper_h1.2_n29_a0.5_van_cittert_k4_f32");
        let g = point(
            "galerkin",
            15,
            0.7,
            Some(0.13),
            0.0,
            "interpolate",
            1,
            "f64",
        );
        assert_eq!(g.name, "galerkin_h0.7_n15_g0.13_a0_interpolate_f64");
        for q in [&p, &g] {
            SceneSpec::parse_with_overrides(spm_scene::spec::DEFAULT_SCENE_TOML, &q.sets())
                .unwrap_or_else(|e| panic!("{}: {e}", q.name));
        }
        // The default and the full grid: every point parses, names are unique.
        // Full: the paper's 4 lattices × 4 h × 3 α × 6 de-convolutions × 2 precisions (576)
        // and galerkin's 4 × 5 h × 2 γ × 2 receiver kinds × 2 precisions (160).
        for (full, size) in [(false, 114), (true, 736)] {
            let grid = grid(full, &[]);
            assert_eq!(grid.len(), size);
            let mut names: Vec<&str> = grid.iter().map(|p| p.name.as_str()).collect();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), grid.len());
            for q in &grid {
                SceneSpec::parse_with_overrides(spm_scene::spec::DEFAULT_SCENE_TOML, &q.sets())
                    .unwrap_or_else(|e| panic!("{}: {e}", q.name));
                // A storage or precision point has its blocks-f64 twin in the grid.
                if let Some(b) = q.baseline_name() {
                    assert!(names.contains(&b.as_str()), "{}: no twin {b}", q.name);
                }
            }
        }
    }
}
