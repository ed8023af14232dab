//! `spm compare-formulations`: the paper's formulation against `galerkin` on the paper's Lamb
//! test (errors at the three receivers, observed orders, spectrum summary, cost), written as
//! a doc page with its CSV and PNG files.

use crate::runs::{column as col, read_rows, run_scene};
use crate::table::Table;
use anyhow::Result;
use spm_plot::{Color, Figure, Marker, Panel, Series};
use spm_run::Summary;
use spm_scene::spec::{SceneSpec, Variant, DEFAULT_SCENE_TOML};
use std::fmt::Write as _;
use std::path::PathBuf;

/// What to compare.
pub struct CompareArgs {
    pub out: PathBuf,
    pub runs: PathBuf,
    pub n: Vec<usize>,
    /// h/dx of the paper's formulation.
    pub paper_h: Vec<f64>,
    /// h/dx of galerkin (its default reciprocal mass).
    pub galerkin_h: Vec<f64>,
    /// h/dx of galerkin with the lumped mass (`formulation.reciprocal_mass = 0`).
    pub lumped_h: Vec<f64>,
    /// h/dx of galerkin with central differences (`time.integrator = "central_difference"`).
    pub central_h: Vec<f64>,
}

const RECEIVERS: [&str; 3] = ["centre", "x5", "x6"];

/// One compared setup: a variant at one h/dx, galerkin with its default or the lumped mass,
/// with the variant's integrator or central differences.
#[derive(Clone, Copy, PartialEq)]
struct Config {
    variant: Variant,
    h: f64,
    lumped: bool,
    /// `time.integrator = "central_difference"` where it is not the variant's default.
    central: bool,
}

impl Config {
    fn label(self) -> String {
        let mut l = self.variant.name().to_string();
        if self.lumped {
            l += " (lumped)";
        }
        if self.central {
            l += " (central differences)";
        }
        l
    }

    fn dir_name(self, n: usize) -> String {
        let lumped = if self.lumped { "_lumped" } else { "" };
        let central = if self.central { "_cd" } else { "" };
        format!("{}{lumped}{central}_h{}_n{n}", self.variant.name(), self.h)
    }

    fn sets(self, n: usize) -> Vec<String> {
        let mut s = vec![
            format!("formulation.variant={}", self.variant.name()),
            format!("kernel.h_over_dx={}", self.h),
            format!("lattice.n={n}"),
        ];
        if self.lumped {
            s.push("formulation.reciprocal_mass=0".into());
        }
        if self.central {
            s.push("time.integrator=central_difference".into());
        }
        s
    }

    /// The time integration of this setup, as the page names it.
    fn integrator(self) -> &'static str {
        if self.central {
            return "central_difference";
        }
        self.variant.default_integrator().name()
    }
}

struct Row {
    config: Config,
    n: usize,
    s: Summary,
    dir: PathBuf,
}

/// A metric of receiver `r` of a run (NaN where the run has none).
fn metric(s: &Summary, r: &str, f: impl Fn(&spm_run::Metrics) -> f64) -> f64 {
    s.results.receivers[r].metrics.as_ref().map_or(f64::NAN, f)
}

/// The raw error of receiver `r`.
fn err(s: &Summary, r: &str) -> f64 {
    metric(s, r, |m| m.rel_l2)
}

/// The band-limited error of receiver `rec` with the low-pass at `hz`, recomputed from the
/// run's outputs (NaN where that fails).
fn fixed_band(r: &Row, rec: &str, hz: f64) -> f64 {
    let Some(cmp) = r.s.comparison else {
        return f64::NAN;
    };
    let cmp = spm_scene::spec::Comparison {
        lowpass_hz: hz,
        lowpass_ppw: None,
        ..cmp
    };
    match spm_run::metrics::from_outputs(&r.dir, rec, false, 2, &cmp) {
        Ok(Some(m)) => m.rel_l2_lowpass,
        _ => f64::NAN,
    }
}

/// Least-squares slope of log(error) against log(dx) (dx ∝ 1/(n − 1)).
fn fitted_order(pts: &[(usize, f64)]) -> f64 {
    let xy: Vec<(f64, f64)> = pts
        .iter()
        .map(|&(n, e)| ((1.0 / (n - 1) as f64).ln(), e.ln()))
        .collect();
    let k = xy.len() as f64;
    let mx = xy.iter().map(|p| p.0).sum::<f64>() / k;
    let my = xy.iter().map(|p| p.1).sum::<f64>() / k;
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// The spectrum summary of (variant, h) at 7³ as the cells of its table row: free faces
/// without filter (real? rigid modes?), and the default faces with the variant's filter (one
/// step's spectral radius, damped growth).
fn spectrum_row(c: Config) -> Result<Vec<String>> {
    use spm_spectra::spectrum::{dense_eigenvalues, stats, Tolerances};
    let mut s = c.sets(7);
    s.push("boundary={}".into());
    s.push("filter.alpha=0".into());
    let free = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &s)?;
    let (_, ops, _) = spm_store::obtain_operators(
        &free,
        &spm_store::StorePolicy::Off,
        Default::default(),
        true,
    )?;
    let f = stats(
        &dense_eigenvalues(&ops.system, free.operator_density()?),
        Tolerances::default(),
        spm_run::scheme_of(&free),
    );
    let dflt = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &c.sets(7))?;
    let d = crate::spectra::spectrum(&dflt, &spm_store::StorePolicy::Off, None, 0)?;
    Ok(vec![
        c.label(),
        c.h.to_string(),
        f.n.to_string(),
        f.n_complex.to_string(),
        f.n_positive_real.to_string(),
        f.n_near_zero.to_string(),
        format!("{:.3e}", f.max_growth_rate),
        format!(
            "{:.3e}",
            d.amplification_spectral_radius_no_filter
                .or(d.amplification_spectral_radius)
                .unwrap_or(f64::NAN)
        ),
        format!("{:.6}", d.amplification_spectral_radius.unwrap_or(f64::NAN)),
        format!("{:.3e}", d.damped_max_real.unwrap_or(f64::NAN)),
    ])
}

/// The page's title and its description of the scene and the measures.
fn page_head(cmd: &str) -> Result<String> {
    let mut md = String::new();
    writeln!(
        md,
        "# The paper's formulation against galerkin on the Lamb test\n"
    )?;
    writeln!(md, "Regenerate everything on this page: `{cmd}`.\n")?;
    writeln!(
        md,
        "Scene: the embedded default (box [0,7]³, λ = μ = ρ = 1, the triangle load of eqs. \
         42–43 on the unit square at the centre of the free face x3 = 0, transmitting other \
         faces), with `formulation.variant`, `kernel.h_over_dx` and `lattice.n` as listed and \
         every other option at the variant's default: `paper` with the filter α = 0.1, \
         eq. (38) de-convolution and central differences (eq. 23); `galerkin` without filter, \
         receivers interpolated, the reciprocal mass γ = {} (docs/galerkin.md) and the \
         integrator `{}`; `galerkin (lumped)` is galerkin with \
         `formulation.reciprocal_mass = 0`, `(central differences)` with \
         `time.integrator = \"central_difference\"`. Δt = 0.5 Δt_c with central differences, \
         {} Δt_c with generalized-α (ρ_b = 0), Δt_c the integrator's critical step \
         (2/√max|λ(L/ρ)| and 1.549/√max|λ(L/ρ)|); t ∈ [0, 10].\n\n\
         Errors are at fixed positions (README, *Accuracy at fixed positions*): every receiver \
         against Pekeris' closed form at its requested position, the recorded v_z resampled by \
         a natural cubic spline onto the grid t_k = 0.005 k. galerkin records its field \
         Σ ψ_I u_I there; the paper's formulation its de-convolved field at the nearest \
         particle, which at 22³ (dx = 1/3) is 0.236 from the centre (x5 and x6 are lattice \
         points on every lattice here, the centre on all but 22³), so the paper's 22³ centre \
         error includes that offset. Order: −d log(error)/d log(dx) between consecutive \
         lattices, and the least-squares slope over all of them.\n",
        Variant::Galerkin.default_reciprocal_mass(),
        Variant::Galerkin.default_integrator().name(),
        spm_scene::spec::GENERALIZED_ALPHA_SAFETY
    )?;
    Ok(md)
}

/// One error table (each receiver's `m` with the orders between consecutive lattices) and
/// its least-squares orders.
fn error_table(
    md: &mut String,
    title: &str,
    configs: &[Config],
    rows: &[Row],
    n: &[usize],
    m: &dyn Fn(&Row, &str) -> f64,
) -> Result<()> {
    // "Heading: what it measures".
    let (heading, what) = title.split_once(": ").unwrap_or((title, ""));
    writeln!(md, "## {heading}\n\n{what}.\n")?;
    let mut table = Table::new([
        "variant",
        "h/dx",
        "integrator",
        "n",
        "centre",
        "x5",
        "x6",
        "order centre",
        "order x5",
        "order x6",
    ]);
    let mut orders = Table::new(["variant", "h/dx", "centre", "x5", "x6"]);
    for &c in configs {
        let group: Vec<&Row> = rows.iter().filter(|r| r.config == c).collect();
        for (i, r) in group.iter().enumerate() {
            let order = |rec: &str| match i {
                0 => String::new(),
                _ => {
                    let p = group[i - 1];
                    let o =
                        (m(p, rec) / m(r, rec)).ln() / ((r.n - 1) as f64 / (p.n - 1) as f64).ln();
                    format!("{o:.2}")
                }
            };
            table.row([
                c.label(),
                c.h.to_string(),
                c.integrator().to_string(),
                r.n.to_string(),
                format!("{:.3}", m(r, "centre")),
                format!("{:.3}", m(r, "x5")),
                format!("{:.3}", m(r, "x6")),
                order("centre"),
                order("x5"),
                order("x6"),
            ]);
        }
        let fit =
            |rec: &str| fitted_order(&group.iter().map(|r| (r.n, m(r, rec))).collect::<Vec<_>>());
        orders.row([
            c.label(),
            c.h.to_string(),
            format!("{:.2}", fit("centre")),
            format!("{:.2}", fit("x5")),
            format!("{:.2}", fit("x6")),
        ]);
    }
    md.push_str(&table.render());
    let ns: Vec<String> = n.iter().map(|n| n.to_string()).collect();
    writeln!(
        md,
        "\nLeast-squares order over n = {}:\n\n{orders}",
        ns.join(", ")
    )?;
    Ok(())
}

/// The cost of every run: assembly, time per step, steps, blocks of L, operator bytes.
fn cost_table(md: &mut String, configs: &[Config], rows: &[Row]) -> Result<()> {
    writeln!(
        md,
        "## Cost\n\nWall seconds on this machine (2 cores, all runs in one process, one after \
         the other), blocks of L, bytes of the operators a run holds (the process's peak memory \
         is in each run's `summary.json` when it runs alone).\n"
    )?;
    let mut table = Table::new([
        "variant",
        "h/dx",
        "n",
        "assembly s",
        "s/step",
        "steps",
        "blocks of L",
        "operator MB",
    ]);
    for &c in configs {
        for r in rows.iter().filter(|r| r.config == c) {
            let s = &r.s;
            table.row([
                c.label(),
                c.h.to_string(),
                r.n.to_string(),
                format!("{:.2}", s.wall_seconds.assembly),
                format!("{:.2e}", s.wall_seconds.stepping / s.steps as f64),
                s.steps.to_string(),
                s.nnz_blocks.to_string(),
                format!("{:.1}", s.operator_bytes as f64 / 1e6),
            ]);
        }
    }
    writeln!(md, "{table}")?;
    Ok(())
}

/// One table's number for a row and receiver.
type RowMetric = dyn Fn(&Row, &str) -> f64;

pub fn compare(args: &CompareArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let cmd = command(args);
    let mut rows: Vec<Row> = Vec::new();
    let configs = configs(args);
    for &c in &configs {
        for &n in &args.n {
            let dir = args.runs.join(c.dir_name(n));
            let s = run_scene(&[], DEFAULT_SCENE_TOML, &c.sets(n), &dir)?;
            rows.push(Row {
                config: c,
                n,
                s,
                dir,
            });
        }
    }

    let mut md = page_head(&cmd)?;
    let fixed_hz = {
        let coarse = args.n.iter().copied().min().unwrap_or(15);
        let (_, _, dx) =
            SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &[format!("lattice.n={coarse}")])?
                .lattice_geometry()?;
        1.0 / (spm_scene::spec::ReferenceSection::DEFAULT_LOWPASS_PPW * dx)
    };
    let metrics: [(&str, Box<RowMetric>); 3] = [
        (
            "Raw error: relative L2 of v_z over t ∈ [0, 6] against Pekeris at the receiver",
            Box::new(|r, rec| metric(&r.s, rec, |m| m.rel_l2)),
        ),
        (
            "Band-limited error at each lattice's resolution: both traces low-passed at 6 \
             points per S wavelength of the lattice (`lowpass_hz` = c_s/(6 dx), the band widens \
             as the lattice refines), relative L2 over [0, 6]",
            Box::new(|r, rec| metric(&r.s, rec, |m| m.rel_l2_lowpass)),
        ),
        (
            "Band-limited error at a fixed band: both traces low-passed at the coarsest \
             lattice's 6 points per S wavelength on every lattice (recomputed from each run's \
             outputs), relative L2 over [0, 6]",
            Box::new(move |r, rec| fixed_band(r, rec, fixed_hz)),
        ),
    ];
    for (title, m) in &metrics {
        error_table(&mut md, title, &configs, &rows, &args.n, m.as_ref())?;
    }
    cost_table(&mut md, &configs, &rows)?;
    comparison_csv(args, &rows, fixed_hz)?;
    convergence_figure(args, &configs, &rows, &mut md)?;
    vz_figure(args, &mut md)?;
    spectra_section(&configs, &mut md)?;
    std::fs::write(args.out.join("README.md"), md)?;
    eprintln!("wrote {}", args.out.join("README.md").display());
    Ok(())
}

/// The command line that regenerates the page.
fn command(args: &CompareArgs) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    format!(
        "cargo run --release -- compare-formulations --out {} --n {} --paper-h {} --galerkin-h {} \
         --lumped-h {} --central-h {}",
        args.out.display(),
        args.n
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(","),
        list(&args.paper_h),
        list(&args.galerkin_h),
        list(&args.lumped_h),
        list(&args.central_h)
    )
}

/// A setup of the comparison: `variant` at h/dx `h`, lumped or consistent mass.
fn config(variant: Variant, h: f64, lumped: bool) -> Config {
    Config {
        variant,
        h,
        lumped,
        central: false,
    }
}

/// The setups compared: the paper's formulation, galerkin, galerkin lumped, and galerkin
/// with central differences (when that is not its default integrator).
fn configs(args: &CompareArgs) -> Vec<Config> {
    (args
        .paper_h
        .iter()
        .map(|&h| config(Variant::Paper, h, false)))
    .chain(
        args.galerkin_h
            .iter()
            .map(|&h| config(Variant::Galerkin, h, false)),
    )
    .chain(
        args.lumped_h
            .iter()
            .map(|&h| config(Variant::Galerkin, h, true)),
    )
    // (When central differences are galerkin's default, these are the `galerkin` rows.)
    .chain(
        args.central_h
            .iter()
            .filter(|_| {
                Variant::Galerkin.default_integrator()
                    != spm_scene::spec::IntegratorKind::CentralDifference
            })
            .map(|&h| Config {
                central: true,
                ..config(Variant::Galerkin, h, false)
            }),
    )
    .collect()
}

/// `comparison.csv`: one row per setup and lattice.
fn comparison_csv(args: &CompareArgs, rows: &[Row], fixed_hz: f64) -> Result<()> {
    let mut csv = String::from(
        "variant,h_over_dx,reciprocal_mass,integrator,n,particles,centre_l2_0_6,x5_l2_0_6,x6_l2_0_6,\
         centre_l2_lowpass,x5_l2_lowpass,x6_l2_lowpass,lowpass_hz,centre_l2_fixed_band,\
         x5_l2_fixed_band,x6_l2_fixed_band,fixed_band_hz,centre_tf_em,x5_tf_em,x6_tf_em,\
         centre_tf_pm,x5_tf_pm,x6_tf_pm,assembly_s,seconds_per_step,steps,blocks,operator_bytes\n",
    );
    for r in rows {
        let (c, s) = (r.config, &r.s);
        let each = |f: &dyn Fn(&str) -> f64| RECEIVERS.map(|rec| f(rec).to_string()).join(",");
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.variant.name(),
            c.h,
            if c.lumped {
                0.0
            } else {
                c.variant.default_reciprocal_mass()
            },
            c.integrator(),
            r.n,
            s.particles,
            each(&|rec| metric(s, rec, |m| m.rel_l2)),
            each(&|rec| metric(s, rec, |m| m.rel_l2_lowpass)),
            metric(s, "centre", |m| m.lowpass_hz),
            each(&|rec| fixed_band(r, rec, fixed_hz)),
            fixed_hz,
            each(&|rec| metric(s, rec, |m| m.tf_em)),
            each(&|rec| metric(s, rec, |m| m.tf_pm)),
            s.wall_seconds.assembly,
            s.wall_seconds.stepping / s.steps as f64,
            s.steps,
            s.nnz_blocks,
            s.operator_bytes,
        )?;
    }
    std::fs::write(args.out.join("comparison.csv"), &csv)?;

    Ok(())
}

/// The error against n at the centre and x5, every setup (`convergence.png`).
fn convergence_figure(
    args: &CompareArgs,
    configs: &[Config],
    rows: &[Row],
    md: &mut String,
) -> Result<()> {
    // Convergence plot.
    let mut fig = Figure::grid(1, 2, 1200, 480).title("v_{z} error, t in [0, 6], against n");
    for rec in ["centre", "x5"] {
        let mut p = Panel::new()
            .title(rec)
            .x_label("particles per side n")
            .y_label("relative L_{2} error")
            .log_x()
            .log_y();
        for &c in configs {
            let pts: Vec<&Row> = rows.iter().filter(|r| r.config == c).collect();
            let x: Vec<f64> = pts.iter().map(|r| r.n as f64).collect();
            let y: Vec<f64> = pts.iter().map(|r| err(&r.s, rec)).collect();
            p = p.plot(
                Series::line(format!("{}, h/dx {}", c.label(), c.h), &x, &y).marker(Marker::Circle),
            );
        }
        fig.add_panel(p);
    }
    fig.write_png(args.out.join("convergence.png"))?;
    writeln!(
        md,
        "![error against n](convergence.png)\n\nCSV: [comparison.csv](comparison.csv).\n"
    )?;

    Ok(())
}

/// v_z of the paper's formulation and galerkin against Pekeris at 29³ (`vz_29.png`).
fn vz_figure(args: &CompareArgs, md: &mut String) -> Result<()> {
    // v_z at 29^3 (or the finest lattice below it).
    let n29 = args
        .n
        .iter()
        .copied()
        .filter(|&n| n <= 29)
        .max()
        .unwrap_or(args.n[0]);
    let mut fig = Figure::grid(3, 1, 900, 300).title(format!(
        "v_{{z}} at {n29}^{{3}}: paper (h = dx, α = 0.1) and galerkin against Pekeris"
    ));
    let paper_dir = args.runs.join(format!(
        "paper_h{}_n{n29}",
        args.paper_h.first().copied().unwrap_or(1.0)
    ));
    let gal = config(
        Variant::Galerkin,
        Variant::Galerkin.default_h_over_dx(),
        false,
    );
    let gal_dir = args.runs.join(gal.dir_name(n29));
    if !gal_dir.exists() {
        run_scene(&[], DEFAULT_SCENE_TOML, &gal.sets(n29), &gal_dir)?;
    }
    for rec in RECEIVERS {
        let mut p = Panel::new().title(rec).x_label("t").y_label("v_{z}");
        if paper_dir.exists() {
            let r = read_rows(&paper_dir.join(format!("receivers/{rec}.csv")))?;
            p = p.plot(Series::line("paper", &col(&r, 0), &col(&r, 6)));
        }
        let r = read_rows(&gal_dir.join(format!("receivers/{rec}.csv")))?;
        p = p.plot(Series::line("galerkin", &col(&r, 0), &col(&r, 6)).width(1.5));
        let e = read_rows(&gal_dir.join(format!("analytic/{rec}.csv")))?;
        p = p.plot(
            Series::line("analytic (Pekeris)", &col(&e, 0), &col(&e, 2))
                .color(Color::BLACK)
                .dashed(),
        );
        fig.add_panel(p.plot(Series::hline(0.0)));
    }
    fig.write_png(args.out.join("vz_29.png"))?;
    writeln!(md, "## v_z at {n29}³\n\n![v_z at {n29}^3](vz_29.png)\n")?;

    Ok(())
}

/// The spectrum summary of every setup at 7³.
fn spectra_section(configs: &[Config], md: &mut String) -> Result<()> {
    // Spectra.
    writeln!(
        md,
        "## Spectrum summary (7³)\n\n\
         L/ρ of the free cube without filter (`boundary = {{}}`, `filter.alpha = 0`): \
         unknowns, eigenvalues with |Im λ| > 1e-8 max|λ|, with Re λ > 1e-8 max|λ|, with \
         |λ| < 1e-8 max|λ| (the six rigid motions are the only exact ones), the largest \
         growth rate max Re √λ; then, with the default faces (dashpots), the spectral radius \
         of one step of the setup's integrator at its Δt without filter and with the \
         variant's default filter (paper α = 0.1, galerkin none), and the largest Re s of the \
         damped system ü + C u̇ = A u (docs/spectra). A radius of exactly 1 is the rigid \
         translation that dashpots do not hold.\n"
    )?;
    let mut table = Table::new([
        "variant",
        "h/dx",
        "unknowns",
        "complex",
        "positive",
        "near zero",
        "growth rate",
        "ρ(G), no filter",
        "ρ(G), default filter",
        "damped max Re s",
    ]);
    for &c in configs {
        let t = std::time::Instant::now();
        table.row(spectrum_row(c)?);
        eprintln!(
            "  spectra of {} at h/dx {}: {:.1} s",
            c.label(),
            c.h,
            t.elapsed().as_secs_f64()
        );
    }
    md.push_str(&table.render());
    Ok(())
}
