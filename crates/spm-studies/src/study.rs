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

use anyhow::{Context, Result};
use serde_json::Value;
use spm_plot::{Figure, Marker, Panel, Series};
use spm_scene::spec::SceneSpec;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;

/// One point of the sweep.
#[derive(Clone, Debug)]
pub struct Point {
    pub name: String,
    pub variant: &'static str,
    pub n: usize,
    pub h: f64,
    /// galerkin's γ (none for the paper).
    pub gamma: Option<f64>,
    pub alpha: f64,
    pub deconvolution: &'static str,
    pub iterations: usize,
    pub precision: &'static str,
    /// `operators.storage` (`blocks`, `symmetric`, `stencil`).
    pub storage: &'static str,
}

impl Point {
    /// The same point with L stored as `storage` (named with a `_storage` suffix).
    fn with_storage(mut self, storage: &'static str) -> Self {
        self.storage = storage;
        self.name += &format!("_{storage}");
        self
    }

    /// The point this one's storage and precision are compared with: blocks, f64.
    fn baseline_name(&self) -> Option<String> {
        if self.storage == "blocks" && self.precision == "f64" {
            return None;
        }
        let mut name = self.name.clone();
        if self.storage != "blocks" {
            name = name
                .trim_end_matches(&format!("_{}", self.storage))
                .to_string();
        }
        Some(format!(
            "{}_f64",
            name.trim_end_matches(&format!("_{}", self.precision))
        ))
    }

    fn sets(&self) -> Vec<String> {
        let mut s = vec![
            format!("formulation.variant={}", self.variant),
            format!("lattice.n={}", self.n),
            format!("kernel.h_over_dx={}", self.h),
            format!("filter.alpha={}", self.alpha),
            format!("deconvolution.method={}", self.deconvolution),
            format!("deconvolution.iterations={}", self.iterations),
            format!("operators.precision={}", self.precision),
            format!("operators.storage={}", self.storage),
            "output.plots=false".into(),
        ];
        if let Some(g) = self.gamma {
            s.push(format!("formulation.reciprocal_mass={g}"));
        }
        s
    }
}

#[allow(clippy::too_many_arguments)]
fn point(
    variant: &'static str,
    n: usize,
    h: f64,
    gamma: Option<f64>,
    alpha: f64,
    deconvolution: &'static str,
    iterations: usize,
    precision: &'static str,
) -> Point {
    let mut name = format!("{variant}_h{h}_n{n}");
    if let Some(g) = gamma {
        name += &format!("_g{g}");
    }
    name += &format!("_a{alpha}_{deconvolution}");
    if iterations != 1 {
        name += &format!("_k{iterations}");
    }
    name += &format!("_{precision}");
    Point {
        name,
        variant,
        n,
        h,
        gamma,
        alpha,
        deconvolution,
        iterations,
        precision,
        storage: "blocks",
    }
}

/// The default grid (about 10 minutes on 2 cores), or with `full` every combination of the
/// issue's axes for both formulations. `ns` replaces the lattices when not empty.
pub fn grid(full: bool, ns: &[usize]) -> Vec<Point> {
    let pick = |d: &[usize]| -> Vec<usize> {
        if ns.is_empty() {
            d.to_vec()
        } else {
            ns.to_vec()
        }
    };
    // galerkin has no filter; γ, h/dx, receivers and precision vary.
    let galerkin = |n, h, gamma, d, p| point("galerkin", n, h, Some(gamma), 0.0, d, 1, p);
    let all_n = pick(&[15, 22, 29, 43]);
    let mut v = Vec::new();
    // Paper: de-convolution none, eq. (38) with 1, 2, 4 sweeps, Van Cittert with 2, 4.
    let deconvs: [(&str, usize); 6] = [
        ("none", 1),
        ("eq38", 1),
        ("eq38", 2),
        ("eq38", 4),
        ("van_cittert", 2),
        ("van_cittert", 4),
    ];
    if full {
        for &n in &all_n {
            for h in [1.0, 1.2, 1.5, 2.0] {
                for alpha in [0.0, 0.1, 0.5] {
                    for (d, k) in deconvs {
                        for p in ["f64", "f32"] {
                            v.push(point("paper", n, h, None, alpha, d, k, p));
                        }
                    }
                }
            }
            for h in [0.65, 0.7, 1.0, 1.2, 1.5] {
                for g in [0.0, 0.13] {
                    for d in ["none", "interpolate"] {
                        for p in ["f64", "f32"] {
                            v.push(galerkin(n, h, g, d, p));
                        }
                    }
                }
            }
        }
        return v;
    }
    // Resolution × smoothing length at each formulation's default options.
    for &n in &all_n {
        for h in [1.0, 1.2, 1.5, 2.0] {
            v.push(point("paper", n, h, None, 0.1, "eq38", 1, "f64"));
        }
        v.push(galerkin(n, 0.65, 0.13, "interpolate", "f64"));
    }
    let small = pick(&[15, 22, 29]);
    for &n in &small {
        v.push(galerkin(n, 0.65, 0.0, "interpolate", "f64"));
        v.push(galerkin(n, 1.0, 0.13, "interpolate", "f64"));
    }
    // The paper's filter and de-convolution knobs at h/dx 1 and 1.2.
    let knobs = pick(&[15, 29]);
    for &n in &knobs {
        for h in [1.0, 1.2] {
            for alpha in [0.0, 0.1, 0.5] {
                for (d, k) in deconvs {
                    if !(alpha == 0.1 && d == "eq38" && k == 1) {
                        v.push(point("paper", n, h, None, alpha, d, k, "f64"));
                    }
                }
            }
        }
        // galerkin's raw particle values against its interpolated field.
        v.push(galerkin(n, 0.65, 0.13, "none", "f64"));
    }
    // Operator precision.
    for &n in &all_n {
        v.push(galerkin(n, 0.65, 0.13, "interpolate", "f32"));
    }
    for &n in &knobs {
        v.push(point("paper", n, 1.0, None, 0.1, "eq38", 1, "f32"));
    }
    // Storage of L (the same operator in fewer bytes: symmetric 3×3 blocks as 6 values, one
    // shared interior stencil), at each formulation's defaults.
    for &n in &all_n {
        for st in ["symmetric", "stencil"] {
            v.push(galerkin(n, 0.65, 0.13, "interpolate", "f64").with_storage(st));
        }
    }
    for &n in &knobs {
        for st in ["symmetric", "stencil"] {
            v.push(point("paper", n, 1.0, None, 0.1, "eq38", 1, "f64").with_storage(st));
        }
    }
    v
}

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
                let mut assembly = f64::NAN;
                for (j, &i) in group.iter().enumerate() {
                    let p = &points[i];
                    let mut row = run_point(a, p, &exe, &scene_file, threads, j == 0);
                    if j == 0 {
                        assembly = row.assembly_s;
                    } else {
                        row.assembly_s = assembly;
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

/// Indices of the Pareto front of (cost, error): each point is cheaper than every point
/// with a lower error (lower by more than [`FRONT_RESOLUTION`]). Sorted by cost; ties by
/// error, then name.
pub fn pareto(rows: &[(&Point, Row)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].1.error().is_finite() && rows[i].1.cost().is_finite())
        .collect();
    idx.sort_by(|&i, &j| {
        rows[i]
            .1
            .cost()
            .total_cmp(&rows[j].1.cost())
            .then(rows[i].1.error().total_cmp(&rows[j].1.error()))
            .then(rows[i].0.name.cmp(&rows[j].0.name))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if rows[i].1.error() < best * (1.0 - FRONT_RESOLUTION) {
            best = rows[i].1.error();
            front.push(i);
        }
    }
    front
}

/// Relative error differences below which two points count as equally accurate on the front
/// (so a dearer point that is better only in the fourth digit, e.g. f32 values against
/// f64, does not join it).
pub const FRONT_RESOLUTION: f64 = 1e-3;

fn write_outputs(a: &StudyArgs, rows: &[(&Point, Row)]) -> Result<()> {
    let receivers: Vec<String> = {
        let mut r: Vec<String> = rows
            .iter()
            .flat_map(|(_, r)| r.errors.keys().cloned())
            .collect();
        r.sort();
        r.dedup();
        r
    };
    let front = pareto(rows);
    study_csv(a, rows, &receivers, &front)?;
    pareto_figure(a, rows, &front)?;
    let mut md = String::new();
    page_head(a, rows, &receivers, &mut md)?;
    front_table(rows, &receivers, &front, &mut md)?;
    budget_table(rows, &front, &mut md)?;
    storage_table(rows, &mut md)?;
    let failed: Vec<&(&Point, Row)> = rows
        .iter()
        .filter(|(_, r)| r.status != "completed")
        .collect();
    if !failed.is_empty() {
        writeln!(md, "\n## Points that did not complete\n")?;
        for (p, r) in failed {
            writeln!(md, "- `{}`: {} — {}", p.name, r.status, r.message)?;
        }
    }
    std::fs::write(a.out.join("study.md"), &md)?;
    println!("{md}");
    Ok(())
}

/// `study.csv`: every point, its costs and per-receiver errors, and whether it is on the
/// Pareto front.
fn study_csv(
    a: &StudyArgs,
    rows: &[(&Point, Row)],
    receivers: &[String],
    front: &[usize],
) -> Result<()> {
    let on_front = |i: usize| front.contains(&i);
    let mut csv = String::from(
        "name,variant,n,h_over_dx,reciprocal_mass,filter_alpha,deconvolution,iterations,\
         precision,storage,status,particles,nnz_blocks,bytes_per_step,steps,assembly_s,load_s,\
         critical_s,stepping_s,cost_s,peak_memory_mb,operators",
    );
    for r in receivers {
        write!(csv, ",error_{r}")?;
    }
    csv += ",error_mean,pareto,message\n";
    for (i, (p, r)) in rows.iter().enumerate() {
        write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.1},{}",
            p.name,
            p.variant,
            p.n,
            p.h,
            p.gamma.map_or(String::new(), |g| g.to_string()),
            p.alpha,
            p.deconvolution,
            p.iterations,
            p.precision,
            p.storage,
            r.status,
            r.particles,
            r.nnz_blocks,
            r.bytes_per_step,
            r.steps,
            r.assembly_s,
            r.load_s,
            r.critical_s,
            r.stepping_s,
            r.cost(),
            r.peak_memory_mb,
            r.operators
        )?;
        for name in receivers {
            write!(
                csv,
                ",{}",
                r.errors
                    .get(name)
                    .map_or(String::new(), |e| format!("{e:.5}"))
            )?;
        }
        writeln!(
            csv,
            ",{},{},\"{}\"",
            if r.error().is_finite() {
                format!("{:.5}", r.error())
            } else {
                String::new()
            },
            on_front(i),
            r.message.replace('"', "'")
        )?;
    }
    std::fs::write(a.out.join("study.csv"), &csv)?;

    Ok(())
}

/// `pareto.png`: every point by formulation and precision, the front as a line.
fn pareto_figure(a: &StudyArgs, rows: &[(&Point, Row)], front: &[usize]) -> Result<()> {
    let mut panel = Panel::new()
        .title("mean v_z error of the receivers against cost (assembly + critical step + stepping)")
        .x_label("cost [s]")
        .y_label("relative L2 error of v_z, mean of the receivers")
        .log_x()
        .log_y();
    for (k, variant) in ["paper", "galerkin"].iter().enumerate() {
        for prec in ["f64", "f32"] {
            let sel: Vec<&(&Point, Row)> = rows
                .iter()
                .filter(|(p, r)| {
                    p.variant == *variant && p.precision == prec && r.error().is_finite()
                })
                .collect();
            if sel.is_empty() {
                continue;
            }
            let x: Vec<f64> = sel.iter().map(|(_, r)| r.cost().max(1e-3)).collect();
            let y: Vec<f64> = sel.iter().map(|(_, r)| r.error()).collect();
            panel = panel.plot(
                Series::points(format!("{variant} ({prec})"), &x, &y)
                    .color(spm_plot::Color::palette(k))
                    .marker(if prec == "f64" {
                        Marker::Circle
                    } else {
                        Marker::Square
                    }),
            );
        }
    }
    let fx: Vec<f64> = front.iter().map(|&i| rows[i].1.cost().max(1e-3)).collect();
    let fy: Vec<f64> = front.iter().map(|&i| rows[i].1.error()).collect();
    if !fx.is_empty() {
        panel = panel.plot(
            Series::line("Pareto front", &fx, &fy)
                .color(spm_plot::Color::palette(3))
                .width(2.0),
        );
    }
    Figure::grid(1, 1, 1300, 700)
        .title("spm study: the speed/accuracy trade (Lamb test)")
        .with_panel(panel)
        .write_png(a.out.join("pareto.png"))?;

    Ok(())
}

/// The page's title, the command that regenerates it, and what error and cost mean.
fn page_head(
    a: &StudyArgs,
    rows: &[(&Point, Row)],
    receivers: &[String],
    md: &mut String,
) -> Result<()> {
    let mut cmd = String::from("cargo run --release -- study");
    if let Some(s) = a.scene {
        write!(cmd, " {}", s.display())?;
    }
    for s in a.sets {
        write!(cmd, " --set '{s}'")?;
    }
    write!(cmd, " --out {}", a.out.display())?;
    if a.full {
        cmd += " --full";
    }
    if !a.n.is_empty() {
        write!(
            cmd,
            " --n {}",
            a.n.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )?;
    }
    if !a.only.is_empty() {
        write!(cmd, " --only {}", a.only.join(","))?;
    }
    writeln!(md, "# The speed/accuracy trade\n")?;
    writeln!(
        md,
        "Regenerate: `{cmd}` ({} points; machine: {} cores). Error: the relative L2 error of \
         v_z over t ∈ [0, 6] against the analytic solution, mean of the receivers ({}). \
         Cost: the seconds a fresh geometry costs — assembly (measured by the first point of \
         each geometry, which rebuilds its store entry; the others load it), the critical \
         step, and the stepping. Peak memory is the run's process; the first point of a \
         geometry includes its assembly. Every row, with per-receiver errors, nnz, bytes \
         per step and peak memory: [study.csv](study.csv).\n",
        rows.len(),
        std::thread::available_parallelism().map_or(1, |c| c.get()),
        receivers.join(", ")
    )?;
    writeln!(md, "![error against cost](pareto.png)\n")?;
    Ok(())
}

/// The points of the Pareto front.
fn front_table(
    rows: &[(&Point, Row)],
    receivers: &[String],
    front: &[usize],
    md: &mut String,
) -> Result<()> {
    writeln!(md, "## The Pareto front\n")?;
    writeln!(
        md,
        "| point | cost s | error (mean) | {} | steps | blocks of L | MB per step | peak MB |",
        receivers.join(" | ")
    )?;
    writeln!(
        md,
        "|---|---|---|{}---|---|---|---|",
        "---|".repeat(receivers.len())
    )?;
    for &i in front {
        let (p, r) = &rows[i];
        write!(md, "| `{}` | {:.2} | {:.3} |", p.name, r.cost(), r.error())?;
        for name in receivers {
            write!(
                md,
                " {} |",
                r.errors.get(name).map_or("—".into(), |e| format!("{e:.3}"))
            )?;
        }
        writeln!(
            md,
            " {} | {} | {:.1} | {:.0} |",
            r.steps,
            r.nnz_blocks,
            r.bytes_per_step as f64 / 1e6,
            r.peak_memory_mb
        )?;
    }
    Ok(())
}

/// The point of lowest error within each of three budgets.
fn budget_table(rows: &[(&Point, Row)], front: &[usize], md: &mut String) -> Result<()> {
    writeln!(md, "\n## Recommended settings by budget\n")?;
    writeln!(
        md,
        "The point of lowest mean error that costs at most the budget (the dearest point of \
         this grid costs {:.0} s; a larger budget needs larger lattices, `--n`):\n",
        rows.iter()
            .map(|(_, r)| r.cost())
            .filter(|c| c.is_finite())
            .fold(0.0, f64::max)
    )?;
    writeln!(
        md,
        "| budget | point | cost s | error (mean) | overrides |\n|---|---|---|---|---|"
    )?;
    for (label, budget) in [
        ("seconds (≤ 5 s)", 5.0),
        ("a minute", 60.0),
        ("ten minutes", 600.0),
    ] {
        let best = front
            .iter()
            .filter(|&&i| rows[i].1.cost() <= budget)
            .min_by(|&&i, &&j| rows[i].1.error().total_cmp(&rows[j].1.error()));
        match best {
            Some(&i) => {
                let (p, r) = &rows[i];
                writeln!(
                    md,
                    "| {label} | `{}` | {:.2} | {:.3} | `{}` |",
                    p.name,
                    r.cost(),
                    r.error(),
                    p.sets()
                        .into_iter()
                        .filter(|s| !s.starts_with("output."))
                        .collect::<Vec<_>>()
                        .join("` `")
                )?;
            }
            None => writeln!(md, "| {label} | none of the grid fits | | | |")?,
        }
    }
    Ok(())
}

/// What storage and precision cost: each point against its blocks-f64 twin.
fn storage_table(rows: &[(&Point, Row)], md: &mut String) -> Result<()> {
    let twins: Vec<(&Point, &Row, &Row)> = rows
        .iter()
        .filter_map(|(p, r)| {
            let base = p.baseline_name()?;
            let (_, b) = rows.iter().find(|(q, _)| q.name == base)?;
            Some((*p, r, b))
        })
        .collect();
    if !twins.is_empty() {
        writeln!(md, "\n## Storage and precision of L\n")?;
        writeln!(
            md,
            "Each point against the same point with L as assembled (9 `f64` values per block): \
             the largest change of a receiver's error, the bytes per step and the stepping \
             time (one process each, so the times carry the machine's noise).\n"
        )?;
        writeln!(
            md,
            "| point | storage | precision | max Δ error | MB per step | of blocks f64 | stepping s | of blocks f64 |\n|---|---|---|---|---|---|---|---|"
        )?;
        for (p, r, b) in twins {
            let d = r
                .errors
                .iter()
                .filter_map(|(k, e)| b.errors.get(k).map(|f| (e - f).abs()))
                .fold(0.0f64, f64::max);
            writeln!(
                md,
                "| `{}` | {} | {} | {:.1e} | {:.1} | {:.2} | {:.2} | {:.2} |",
                p.name,
                p.storage,
                p.precision,
                d,
                r.bytes_per_step as f64 / 1e6,
                r.bytes_per_step as f64 / b.bytes_per_step as f64,
                r.stepping_s,
                r.stepping_s / b.stepping_s
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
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
