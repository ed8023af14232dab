//! `spm lamb-table`: the paper's Lamb test measured against the analytic solution over
//! lattices, h/dx, filter and de-convolution, plus the paper's Figs. 2–5, the discrete energy
//! with free faces, the 1-D plane-wave sanity case and the quarter model — written as a doc
//! page with its CSV and PNG files.

use crate::runs::{column, read_rows, run_scene, PAPER};
use crate::table::Table;
use anyhow::{Context, Result};
use spm_plot::{Color, Figure, Panel, Series};
use spm_run::Summary;
use spm_scene::spec::DEFAULT_SCENE_TOML;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const COLUMN_P: &str = include_str!("../../spm-scene/scenes/column_p.toml");
const COLUMN_S: &str = include_str!("../../spm-scene/scenes/column_s.toml");

/// What to sweep.
pub struct TableArgs {
    pub out: PathBuf,
    pub runs: PathBuf,
    pub n: Vec<usize>,
    pub h_over_dx: Vec<f64>,
    /// Overrides applied to every run (e.g. `formulation.variant=difference`).
    pub set: Vec<String>,
}

pub fn lamb_table(args: &TableArgs) -> Result<()> {
    // The paper's formulation, whatever the embedded scene's default; `--set` may still
    // choose another variant (`formulation.variant=difference`).
    let sweep = Sweep {
        args,
        base: [vec![PAPER.to_string()], args.set.clone()].concat(),
    };
    std::fs::create_dir_all(&args.out)?;
    let mut md = String::new();
    sweep.head(&mut md)?;
    sweep.error_table(&mut md)?;
    sweep.paper_figures(&mut md)?;
    sweep.energy(&mut md)?;
    sweep.columns(&mut md)?;
    sweep.quarter_model(&mut md)?;
    std::fs::write(args.out.join("README.md"), &md)?;
    println!("{md}");
    Ok(())
}

/// The sweep of one `spm lamb-table`: its arguments and the overrides of every run.
struct Sweep<'a> {
    args: &'a TableArgs,
    base: Vec<String>,
}

impl Sweep<'_> {
    /// One run of `text` with the table's overrides, then `sets`.
    fn run_one(&self, text: &str, sets: &[String], dir: &Path) -> Result<Summary> {
        run_scene(&self.base, text, sets, dir)
    }

    /// The page's title, the command that regenerates it, and the scene.
    fn head(&self, md: &mut String) -> Result<()> {
        let args = self.args;
        let cmd = format!(
            "cargo run --release -- lamb-table --out {} --n {} --h-over-dx {}{}",
            args.out.display(),
            args.n
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(","),
            args.h_over_dx
                .iter()
                .map(|h| h.to_string())
                .collect::<Vec<_>>()
                .join(","),
            args.set
                .iter()
                .map(|s| format!(" --set '{s}'"))
                .collect::<String>()
        );
        writeln!(
            md,
            "# The paper's Lamb test against the analytic solution\n"
        )?;
        if !args.set.is_empty() {
            writeln!(md, "With `{}` on every run.\n", args.set.join("`, `"))?;
        }
        writeln!(md, "Regenerate everything on this page: `{cmd}`.\n")?;
        writeln!(
            md,
            "Scene: the embedded default (the paper's Section 7: box [0,7]³, λ = μ = ρ = 1, \
             transmitting faces but x3 = 0, the triangle load of eqs. 42–43 on the unit square at \
             the centre of x3 = 0), with `lattice.n` and `kernel.h_over_dx` as listed; Δt = 0.5 Δt_c \
             (the default policy); t ∈ [0, 10]. Error: relative L2 of v_z over t ∈ [0, 6] against \
             Pekeris' closed form integrated over the patch (`spm-analytic`) at the receiver's \
             requested position, on the grid t_k = 0.005 k (the recorded trace resampled by a \
             natural cubic spline), raw / low-passed (both traces through a zero-phase 4th-order \
             Butterworth at 6 points per S wavelength of the lattice, c_s/(6 dx)); the recorded \
             field is the nearest particle's, 0.236 from the centre at 22³ (x5 and x6, and the \
             centre on the other lattices, are lattice points); peak: the largest \
             excursion of v_z with the sign of the exact solution's largest excursion, over that \
             excursion. *De-convolved* is eq. (38) applied to the recorded fields \
             (`NAME.csv`), *smoothed* the raw fields (`NAME.smoothed.csv`) of the same run.\n"
        )?;
        Ok(())
    }

    /// The error table over lattices, h/dx and filter, with the convergence figure.
    fn error_table(&self, md: &mut String) -> Result<()> {
        let args = self.args;
        let mut table = Table::new([
            "n",
            "h/dx",
            "filter α",
            "de-convolution",
            "centre L2 raw / low-passed",
            "x5",
            "x6",
            "centre peak",
            "x5 peak",
            "x6 peak",
            "Δt",
            "steps",
            "assembly s",
            "stepping s",
        ]);
        let mut csv = String::from(
            "n,h_over_dx,filter_alpha,deconvolution,particles,dt,steps,assembly_s,stepping_s,\
             centre_l2_0_6,x5_l2_0_6,x6_l2_0_6,centre_l2_lowpass,x5_l2_lowpass,x6_l2_lowpass,\
             lowpass_hz,centre_peak_ratio,x5_peak_ratio,x6_peak_ratio\n",
        );
        let mut conv: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for &h in &args.h_over_dx {
            for alpha in [0.1, 0.0] {
                let mut curve_dec = Vec::new();
                let mut curve_raw = Vec::new();
                for &n in &args.n {
                    let dir = args.runs.join(format!("n{n}_h{h}_f{alpha}"));
                    let s = match self.run_one(
                        DEFAULT_SCENE_TOML,
                        &[
                            format!("lattice.n={n}"),
                            format!("kernel.h_over_dx={h}"),
                            format!("filter.alpha={alpha}"),
                        ],
                        &dir,
                    ) {
                        Ok(s) => s,
                        Err(e) => {
                            let failed = format!("failed: {}", format!("{e:#}").replace('|', "/"));
                            let mut cells = vec![n.to_string(), h.to_string(), alpha.to_string()];
                            cells.extend(["—".to_string(), failed]);
                            cells.resize(14, String::new());
                            table.row(cells);
                            continue;
                        }
                    };
                    for dec in [true, false] {
                        let m = |name: &str| {
                            let r = &s.results.receivers[name];
                            if dec {
                                r.metrics.clone()
                            } else {
                                r.smoothed.clone()
                            }
                            .expect("the default scene has a reference and de-convolution")
                        };
                        let (c, a, b) = (m("centre"), m("x5"), m("x6"));
                        let l2 = |x: f64, y: f64| format!("{x:.3} / {y:.3}");
                        table.row([
                            n.to_string(),
                            h.to_string(),
                            alpha.to_string(),
                            (if dec { "eq. 38" } else { "none" }).to_string(),
                            l2(c.rel_l2, c.rel_l2_lowpass),
                            l2(a.rel_l2, a.rel_l2_lowpass),
                            l2(b.rel_l2, b.rel_l2_lowpass),
                            format!("{:.3}", c.peak_ratio),
                            format!("{:.3}", a.peak_ratio),
                            format!("{:.3}", b.peak_ratio),
                            format!("{:.4}", s.dt),
                            s.steps.to_string(),
                            format!("{:.2}", s.wall_seconds.assembly),
                            format!("{:.2}", s.wall_seconds.stepping),
                        ]);
                        writeln!(
                            csv,
                            "{n},{h},{alpha},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                            if dec { "eq38" } else { "none" },
                            s.particles,
                            s.dt,
                            s.steps,
                            s.wall_seconds.assembly,
                            s.wall_seconds.stepping,
                            c.rel_l2,
                            a.rel_l2,
                            b.rel_l2,
                            c.rel_l2_lowpass,
                            a.rel_l2_lowpass,
                            b.rel_l2_lowpass,
                            c.lowpass_hz,
                            c.peak_ratio,
                            a.peak_ratio,
                            b.peak_ratio
                        )?;
                        if dec {
                            curve_dec.push((n as f64, c.rel_l2));
                        } else {
                            curve_raw.push((n as f64, c.rel_l2));
                        }
                    }
                }
                conv.push((format!("h/dx {h}, α {alpha}, eq. 38"), curve_dec));
                conv.push((format!("h/dx {h}, α {alpha}, smoothed"), curve_raw));
            }
        }
        md.push_str(&table.render());
        std::fs::write(args.out.join("lamb-errors.csv"), &csv)?;
        let mut fig =
            Figure::grid(1, 1, 900, 520).title("v_{z} error at the load centre, t in [0, 6]");
        let mut p = Panel::new()
            .x_label("particles per side n")
            .y_label("relative L_{2} error")
            .log_x()
            .log_y();
        for (label, pts) in &conv {
            let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
            p = p.plot(Series::line(label, &x, &y).marker(spm_plot::Marker::Circle));
        }
        fig.add_panel(p);
        fig.write_png(args.out.join("convergence.png"))?;
        writeln!(
            md,
            "\n![centre error vs n](convergence.png)\n\nCSV: [lamb-errors.csv](lamb-errors.csv).\n"
        )?;

        Ok(())
    }

    /// The paper's Figs. 2–5 at 15³, h = dx.
    fn paper_figures(&self, md: &mut String) -> Result<()> {
        let args = self.args;
        // The paper's figures at 15^3, h = dx.
        let base = args.runs.join("n15_h1_f0.1");
        let base = if base.exists() {
            base
        } else {
            let d = args.runs.join("paper");
            self.run_one(DEFAULT_SCENE_TOML, &[], &d)?;
            d
        };
        for (from, to) in [
            ("vz.png", "fig2_3_vz.png"),
            ("vz_deconvolution.png", "fig4_deconvolution.png"),
        ] {
            std::fs::copy(base.join(from), args.out.join(to))
                .with_context(|| format!("copying {}", base.join(from).display()))?;
        }
        let a05 = args.runs.join("paper_alpha0.5");
        self.run_one(DEFAULT_SCENE_TOML, &["filter.alpha=0.5".into()], &a05)?;
        let mut fig = Figure::grid(1, 1, 900, 400)
            .title("v_{z} at the load centre, filter α = 0.1 and 0.5 (Fig. 5), 15^{3}, h = dx");
        let mut p = Panel::new().x_label("t").y_label("v_{z}");
        for (dir, label) in [(&base, "α = 0.1"), (&a05, "α = 0.5")] {
            let r = read_rows(&dir.join("receivers/centre.csv"))?;
            p = p.plot(Series::line(
                format!("spm, {label}, eq. 38"),
                &column(&r, 0),
                &column(&r, 6),
            ));
        }
        let e = read_rows(&base.join("analytic/centre.csv"))?;
        p = p.plot(
            Series::line("analytic (Pekeris)", &column(&e, 0), &column(&e, 2))
                .color(Color::BLACK)
                .dashed(),
        );
        fig.add_panel(p.plot(Series::hline(0.0)));
        fig.write_png(args.out.join("fig5_filter.png"))?;
        writeln!(
            md,
            "## The paper's figures (15³, h = dx, α = 0.1, eq. 38)\n\n\
             ![Figs. 2-3](fig2_3_vz.png)\n\n![Fig. 4](fig4_deconvolution.png)\n\n![Fig. 5](fig5_filter.png)\n"
        )?;

        Ok(())
    }

    /// The discrete energy with free faces and no filter.
    fn energy(&self, md: &mut String) -> Result<()> {
        let args = self.args;
        // Energy with free faces and no filter.
        writeln!(
            md,
            "## Discrete energy without the filter\n\n\
             E^{{n+1/2}} = ½ Σ m ((uⁿ⁺¹ − uⁿ)/Δt)² − ½ Σ m uⁿ⁺¹ (L uⁿ/ρ), m = ρV (conserved by central \
             differences when M L is symmetric; the paper's L is not). The paper's load, t ∈ [0, 100], \
             15³, `filter.alpha = 0`, `output.energy_every = 1`; all faces free (`boundary = {{}}`), \
             and the default transmitting faces for comparison (their dashpots take energy out).\n"
        )?;
        let mut table = Table::new([
            "faces",
            "h/dx",
            "E after the load (t = 2)",
            "max E",
            "E at t = 100",
            "growth (max |E| / max |E| over the first 10 %)",
            "status",
        ]);
        let mut efig = Figure::grid(1, 1, 900, 420).title("discrete energy, no filter, 15^{3}");
        let mut ep = Panel::new().x_label("t").y_label("|E|").log_y();
        for (faces, h) in [
            ("free", 1.0),
            ("free", 1.2),
            ("free", 1.5),
            ("transmitting", 1.0),
        ] {
            let dir = args.runs.join(format!("energy_{faces}_h{h}"));
            let boundary = if faces == "free" {
                "boundary={}".to_string()
            } else {
                "boundary.z_min=\"free\"".to_string()
            };
            let res = self.run_one(
                DEFAULT_SCENE_TOML,
                &[
                    format!("kernel.h_over_dx={h}"),
                    boundary,
                    "filter.alpha=0".into(),
                    "time.duration=100".into(),
                    "output.energy_every=1".into(),
                    "output.plots=false".into(),
                    "reference.kind=\"none\"".into(),
                ],
                &dir,
            );
            let rows = read_rows(&dir.join("energy.csv")).unwrap_or_default();
            let after = rows
                .iter()
                .find(|r| r[0] >= 2.0)
                .map(|r| r[3])
                .unwrap_or(f64::NAN);
            let status = match &res {
                Ok(_) => "completed".to_string(),
                Err(e) => format!("{e:#}").replace('|', "/"),
            };
            let (mx, last, growth) = match &res {
                Ok(s) => {
                    let e = s.results.energy.as_ref().expect("energy asked for");
                    (e.max, e.last, e.growth)
                }
                Err(_) => (f64::NAN, f64::NAN, f64::NAN),
            };
            table.row([
                faces.to_string(),
                h.to_string(),
                format!("{after:.4e}"),
                format!("{mx:.4e}"),
                format!("{last:.4e}"),
                format!("{growth:.3e}"),
                status,
            ]);
            let t = column(&rows, 0);
            let e: Vec<f64> = column(&rows, 3).iter().map(|x| x.abs()).collect();
            ep = ep.plot(Series::line(format!("{faces} faces, h/dx {h}"), &t, &e));
        }
        md.push_str(&table.render());
        efig.add_panel(ep);
        efig.write_png(args.out.join("energy.png"))?;
        writeln!(md, "\n![energy](energy.png)\n")?;

        Ok(())
    }

    /// The 1-D plane P and S waves down a column, with the reflection of its transmitting end.
    fn columns(&self, md: &mut String) -> Result<()> {
        let args = self.args;
        // 1-D plane waves: error, and the reflection of the transmitting end from the difference
        // with a column twice as long (no reflection in the window).
        writeln!(
            md,
            "## 1-D sanity case: plane P and S waves down a column\n\n\
             `crates/spm-scene/scenes/column_p.toml` and `column_s.toml`: [0,2]² × [0,10], dx = 0.5, \
             mirror faces on the four sides (P: symmetry; S: antisymmetry on x faces, symmetry on y \
             faces), uniform traction with the triangle of eq. (43) on x3 = 0, transmitting x3 = 10; \
             the paper's options. Exact: v(x3, t) = f(t − x3/c)/(ρc) (d'Alembert). Reflection \
             coefficient at normal incidence: the largest |v(L=10) − v(L=20)| at the receiver in the \
             window of the reflected arrival, over the exact peak (the longer column reflects \
             nothing into that window).\n"
        )?;
        let mut table = Table::new([
            "wave",
            "receiver",
            "L2 [0,6] (eq. 38)",
            "peak ratio (eq. 38)",
            "L2 [0,6] (smoothed)",
            "peak ratio (smoothed)",
            "reflection coefficient",
        ]);
        for (wave, text, c) in [("P", COLUMN_P, 3f64.sqrt()), ("S", COLUMN_S, 1.0)] {
            let short = args.runs.join(format!("column_{wave}"));
            let long = args.runs.join(format!("column_{wave}_long"));
            let s = self.run_one(text, &["time.dt=0.1".into()], &short)?;
            self.run_one(
                text,
                &[
                    "time.dt=0.1".into(),
                    "domain.max=[2,2,20]".into(),
                    "boundary.z_max=\"transmitting\"".into(),
                ],
                &long,
            )?;
            let comp = if wave == "P" { 6 } else { 4 };
            for (name, z) in [("z2.5", 2.5), ("z5", 5.0)] {
                let a = read_rows(&short.join(format!("receivers/{name}.csv")))?;
                let b = read_rows(&long.join(format!("receivers/{name}.csv")))?;
                let (t0, t1) = ((20.0 - z) / c - 1.0, (20.0 - z) / c + 3.0);
                let refl = a
                    .iter()
                    .zip(&b)
                    .filter(|(r, _)| r[0] >= t0 && r[0] <= t1)
                    .map(|(r, q)| (r[comp] - q[comp]).abs())
                    .fold(0.0, f64::max)
                    * c;
                let r = &s.results.receivers[name];
                let (m, sm) = (r.metrics.as_ref().unwrap(), r.smoothed.as_ref().unwrap());
                table.row([
                    wave.to_string(),
                    format!("x3 = {z}"),
                    format!("{:.3}", m.rel_l2),
                    format!("{:.3}", m.peak_ratio),
                    format!("{:.3}", sm.rel_l2),
                    format!("{:.3}", sm.peak_ratio),
                    format!("{refl:.4}"),
                ]);
            }
            std::fs::copy(
                short.join(if wave == "P" { "vz.png" } else { "vx.png" }),
                args.out.join(format!("column_{wave}.png")),
            )?;
        }
        md.push_str(&table.render());
        writeln!(
            md,
            "\n![P column](column_P.png)\n\n![S column](column_S.png)\n"
        )?;

        Ok(())
    }

    /// The quarter model with two symmetry faces against the full model.
    fn quarter_model(&self, md: &mut String) -> Result<()> {
        let args = self.args;
        // Quarter model.
        let n = args
            .n
            .iter()
            .copied()
            .filter(|&n| n <= 29)
            .max()
            .unwrap_or(15);
        let q = n / 2 + 1;
        let full_dir = args.runs.join(format!("full_{n}"));
        let quarter_dir = args.runs.join(format!("quarter_{n}"));
        let sets = |extra: &[String]| {
            let mut v = vec![
                format!("lattice.n={n}"),
                "time.dt=0.05".into(),
                "output.plots=false".into(),
            ];
            v.extend_from_slice(extra);
            v
        };
        let full = self.run_one(DEFAULT_SCENE_TOML, &sets(&[]), &full_dir)?;
        let quarter = self.run_one(
            DEFAULT_SCENE_TOML,
            &sets(&[
                format!("lattice.n=[{q},{q},{n}]"),
                "domain.min=[3.5,3.5,0]".into(),
                "boundary.x_min=\"symmetry\"".into(),
                "boundary.y_min=\"symmetry\"".into(),
                "loads=[{type=\"traction\",face=\"z_min\",min=[3.5,3.5,0],max=[4,4,0],traction=[0,0,1],time={type=\"triangle\",peak_time=1}}]".into(),
            ]),
            &quarter_dir,
        )?;
        let mut diff = 0.0f64;
        let mut size = 0.0f64;
        for name in ["centre", "x5", "x6"] {
            for suffix in [".csv", ".smoothed.csv"] {
                let a = read_rows(&full_dir.join(format!("receivers/{name}{suffix}")))?;
                let b = read_rows(&quarter_dir.join(format!("receivers/{name}{suffix}")))?;
                for (r, s) in a.iter().zip(&b) {
                    for c in 1..7 {
                        diff = diff.max((r[c] - s[c]).abs());
                        size = size.max(r[c].abs());
                    }
                }
            }
        }
        writeln!(
            md,
            "## Quarter model (symmetry faces x1 = 3.5, x2 = 3.5)\n\n\
             The default scene at n = {n} (Δt = 0.05 fixed, so both runs take the same steps) against its \
             quarter x1, x2 ≥ 3.5 ({q}×{q}×{n} particles) with two symmetry faces and the quarter of the \
             load: largest receiver difference {:.2e} relative to the largest value.\n",
            diff / size,
        )?;
        let mut table = Table::new(["model", "particles", "L blocks", "assembly s", "stepping s"]);
        for (model, s) in [("full", &full), ("quarter", &quarter)] {
            table.row([
                model.to_string(),
                s.particles.to_string(),
                s.nnz_blocks.to_string(),
                format!("{:.2}", s.wall_seconds.assembly),
                format!("{:.2}", s.wall_seconds.stepping),
            ]);
        }
        writeln!(md, "{table}")?;
        Ok(())
    }
}
