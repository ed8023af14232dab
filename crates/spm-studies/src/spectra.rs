//! `spm spectrum` (one scene) and `spm spectra-report` (the baseline doc page).

use crate::table::Table;
use anyhow::{Context, Result};
use spm_plot::{Color, Figure, Panel, Series};
use spm_scene::spec::{DtSpec, SceneSpec, DEFAULT_SCENE_TOML};
use spm_spectra::spectrum::{
    amplification_eigenvalues, arnoldi_extreme, dense_eigenvalues, growth_rate, stats, Eig,
    SpectrumStats, Tolerances,
};
use spm_store::StorePolicy;
use std::fmt::Write as _;
use std::path::Path;

/// Unknowns up to which the full spectrum of L/ρ is computed (dense, O(n³)).
pub const DENSE_LIMIT: usize = 3000;
/// Unknowns (3N) up to which the amplification factor of a full step is computed (dense, 6N).
pub const AMPLIFICATION_LIMIT: usize = 1500;
/// The same limit on the state of a generalized-α step (dense, 9N + the damped unknowns): a
/// 7³ lattice with the default dashpots fits.
pub const ALPHA_AMPLIFICATION_STATE_LIMIT: usize = 4200;

/// Everything `spm spectrum` reports.
#[derive(serde::Serialize)]
pub struct SpectrumReport {
    pub unknowns: usize,
    /// Largest |λ| of L/ρ by Arnoldi, and the Krylov dimension it took.
    pub lambda_max_abs: f64,
    pub arnoldi_dimension: usize,
    /// Relative change of max|λ| at the last doubling of the Krylov dimension (0: exact).
    pub arnoldi_relative_change: f64,
    pub dt_critical: f64,
    /// The scene's Δt (its `time` policy applied to this Δt_c).
    pub dt: f64,
    /// Full-spectrum numbers (when 3N ≤ the dense limit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub full: Option<SpectrumStats>,
    /// Spectral radius of one full step at Δt with the scene's filter and dashpots, and
    /// without the filter (when 3N ≤ the amplification limit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplification_spectral_radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplification_spectral_radius_no_filter: Option<f64>,
    /// max Re s of the damped system ü + C u̇ = A u (companion form; when 3N is at most the
    /// amplification limit): > 0 means a growing mode despite the dashpots.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damped_max_real: Option<f64>,
}

fn radius(v: &[Eig]) -> f64 {
    v.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max)
}

/// The spectra of one scene; writes `spectrum.csv`, `spectrum.png`, `amplification.csv`,
/// `summary.json` and `modes` eigenvectors as `mode_NNN.vtp` into `out` when given.
pub fn spectrum(
    spec: &SceneSpec,
    store: &StorePolicy,
    out: Option<&Path>,
    modes: usize,
) -> Result<SpectrumReport> {
    let (particles, ops, _) = spm_store::obtain_operators(spec, store, Default::default(), true)?;
    let rho = spec.operator_density()?;
    let n = 3 * ops.particles;
    let ex = arnoldi_extreme(&ops.system, rho, 1e-10, 400, spm_core::Par::Rayon);
    let ((re, im), dim) = (ex.eigenvalue, ex.dimension);
    let lambda = re.hypot(im);
    let scheme = spm_run::scheme_of(spec);
    let dt_c = scheme.critical_omega() / lambda.sqrt();
    let dt = match spec.time.dt {
        DtSpec::Auto(_) => spec.time.safety * dt_c,
        DtSpec::Fixed(dt) => dt,
    };
    let mut report = SpectrumReport {
        unknowns: n,
        lambda_max_abs: lambda,
        arnoldi_dimension: dim,
        arnoldi_relative_change: ex.relative_change,
        dt_critical: dt_c,
        dt,
        full: None,
        amplification_spectral_radius: None,
        amplification_spectral_radius_no_filter: None,
        damped_max_real: None,
    };
    let mut full = None;
    if n <= DENSE_LIMIT {
        let v = dense_eigenvalues(&ops.system, rho);
        report.full = Some(stats(&v, Tolerances::default(), scheme));
        full = Some(v);
    }
    let mut amp = None;
    // Generalized-α's state is u, Δt v, Δt² a and the damped unknowns' u⁻.
    if let spm_run::Scheme::GeneralizedAlpha { rho_b } = scheme {
        let damped = ops
            .dashpot
            .as_ref()
            .map_or(0, |c| c.iter().filter(|&&c| c > 0.0).count());
        if 3 * n + damped <= ALPHA_AMPLIFICATION_STATE_LIMIT {
            let g = spm_spectra::spectrum::alpha_amplification_eigenvalues(
                &ops.system,
                rho,
                dt,
                ops.dashpot.as_deref(),
                rho_b,
            );
            report.amplification_spectral_radius = Some(radius(&g));
            amp = Some(g);
        }
    } else if n <= AMPLIFICATION_LIMIT {
        let g = amplification_eigenvalues(
            &ops.system,
            rho,
            dt,
            ops.dashpot.as_deref(),
            ops.filter.as_ref(),
        );
        report.amplification_spectral_radius = Some(radius(&g));
        if ops.filter.is_some() {
            let g0 = amplification_eigenvalues(&ops.system, rho, dt, ops.dashpot.as_deref(), None);
            report.amplification_spectral_radius_no_filter = Some(radius(&g0));
        }
        amp = Some(g);
    }
    if n <= AMPLIFICATION_LIMIT && ops.dashpot.is_some() {
        let d = spm_spectra::spectrum::damped_eigenvalues(&ops.system, rho, ops.dashpot.as_deref());
        report.damped_max_real = Some(d.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max));
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)?;
        let write = |name: &str, v: &[Eig]| -> Result<()> {
            let mut s = String::from("re,im\n");
            for z in v {
                writeln!(s, "{:e},{:e}", z.0, z.1)?;
            }
            std::fs::write(dir.join(name), s).with_context(|| format!("writing {name}"))
        };
        if let Some(v) = &full {
            write("spectrum.csv", v)?;
            let re: Vec<f64> = v.iter().map(|z| z.0).collect();
            let im: Vec<f64> = v.iter().map(|z| z.1).collect();
            let mut fig = Figure::grid(1, 1, 900, 600).title(format!(
                "eigenvalues of L/ρ: {} of {} complex, growth rate {:.3}",
                report.full.as_ref().map_or(0, |s| s.n_complex),
                v.len(),
                growth_rate(v)
            ));
            fig.add_panel(
                Panel::new()
                    .x_label("Re λ")
                    .y_label("Im λ")
                    .plot(Series::points("eigenvalues", &re, &im).marker_size(4.0))
                    .plot(Series::hline(0.0))
                    .plot(Series::vline(0.0).color(Color::GRAY)),
            );
            fig.write_png(dir.join("spectrum.png"))?;
        }
        if let Some(g) = &amp {
            write("amplification.csv", g)?;
        }
        if modes > 0 && n <= DENSE_LIMIT {
            // The fastest-growing modes first (largest Re sqrt(λ)), then the slowest.
            let mut pairs = spm_spectra::spectrum::dense_eigenpairs(&ops.system, rho);
            pairs.sort_by(|a, b| {
                growth_rate(&[b.0])
                    .total_cmp(&growth_rate(&[a.0]))
                    .then((a.0 .0.hypot(a.0 .1)).total_cmp(&(b.0 .0.hypot(b.0 .1))))
            });
            for (i, (z, re, im)) in pairs.iter().take(modes).enumerate() {
                write_mode_vtp(
                    &dir.join(format!("mode_{i:03}.vtp")),
                    &particles.positions,
                    re,
                    im,
                    *z,
                )?;
            }
        }
        std::fs::write(
            dir.join("summary.json"),
            serde_json::to_string_pretty(&report)? + "\n",
        )?;
    }
    Ok(report)
}

/// `spm spectra-report`: the paper's formulation on a small box at several h/dx.
pub fn spectra_report(out: &Path, n: usize, h_over_dx: &[f64]) -> Result<()> {
    std::fs::create_dir_all(out)?;
    let side = 0.5 * (n - 1) as f64;
    let mut md = String::new();
    writeln!(md, "# Spectra of the paper's formulation\n")?;
    writeln!(
        md,
        "Regenerate: `cargo run --release -- spectra-report --out {} --n {n} --h-over-dx {}`.\n",
        out.display(),
        h_over_dx
            .iter()
            .map(|h| h.to_string())
            .collect::<Vec<_>>()
            .join(",")
    )?;
    writeln!(
        md,
        "Scene: the default (paper) scene on the box [0,{side}]³ with {n}³ particles (dx = 0.5, \
         λ = μ = ρ = 1, the paper's options), every eigenvalue of L/ρ (dense, {} unknowns), and \
         the largest real part of the damped system (companion form of ü + C u̇ = L u/ρ with the \
         dashpots), and the amplification factor ρ(G) of one full central-difference step at \
         Δt = 0.5 Δt_c with \
         the dashpots of the default faces (transmitting but x3 = 0), with and without the filter \
         α = 0.1. Tolerances relative to max|λ|: complex |Im λ| > 1e-8, positive Re λ > 1e-8, \
         near zero |λ| < 1e-8. Growth rate: max Re sqrt(λ), the exponential rate of the fastest \
         undamped mode; ρ(G) > 1 means the scheme grows by that factor per step. These numbers \
         are the baseline a consistent formulation must beat (6 rigid-body zero modes, no complex \
         or positive eigenvalue, growth 0).\n",
        3 * n * n * n
    )?;
    let mut table = Table::new([
        "h/dx",
        "max|λ|",
        "Δt_c",
        "complex",
        "positive real",
        "near zero",
        "growth rate max Re√λ",
        "max |Im λ|",
        "max Re s with dashpots",
        "ρ(G), dashpots",
        "ρ(G), dashpots + filter",
    ]);
    let mut fig = Figure::grid(h_over_dx.len().div_ceil(2), 2, 600, 420)
        .title("eigenvalues of L/ρ, paper formulation");
    for &h in h_over_dx {
        let spec = SceneSpec::parse_with_overrides(
            DEFAULT_SCENE_TOML,
            &[
                crate::runs::PAPER.to_string(),
                format!("lattice.n={n}"),
                format!("domain.max=[{side},{side},{side}]"),
                format!("kernel.h_over_dx={h}"),
                "loads=[]".into(),
                "receivers=[]".into(),
                "reference.kind=\"none\"".into(),
            ],
        )?;
        let dir = out.join(format!("h{h}"));
        let r = spectrum(&spec, &StorePolicy::Off, Some(&dir), 0)?;
        let s = r
            .full
            .as_ref()
            .expect("a small scene gets its full spectrum");
        table.row([
            h.to_string(),
            format!("{:.4}", s.lambda_max_abs),
            format!("{:.4}", s.dt_critical),
            format!("{} of {}", s.n_complex, s.n),
            s.n_positive_real.to_string(),
            s.n_near_zero.to_string(),
            format!("{:.4}", s.max_growth_rate),
            format!("{:.4}", s.max_imag),
            r.damped_max_real.map_or("—".into(), |x| format!("{x:.4}")),
            r.amplification_spectral_radius_no_filter
                .map_or("—".into(), |x| format!("{x:.6}")),
            r.amplification_spectral_radius
                .map_or("—".into(), |x| format!("{x:.6}")),
        ]);
        let rows = crate::runs::read_rows(&dir.join("spectrum.csv"))?;
        let (re, im) = (crate::runs::column(&rows, 0), crate::runs::column(&rows, 1));
        fig.add_panel(
            Panel::new()
                .title(format!("h/dx = {h}"))
                .x_label("Re λ")
                .y_label("Im λ")
                .legend(false)
                .plot(Series::points("", &re, &im).marker_size(3.0))
                .plot(Series::hline(0.0)),
        );
    }
    md.push_str(&table.render());
    fig.write_png(out.join("spectra.png"))?;
    writeln!(
        md,
        "\n![spectra](spectra.png)\n\nPer h/dx: `h*/spectrum.csv` (`re,im`), `h*/amplification.csv`, \
         `h*/summary.json`, `h*/spectrum.png`.\n"
    )?;
    std::fs::write(out.join("README.md"), &md)?;
    println!("{md}");
    Ok(())
}

/// `spm dispersion`: phase-velocity error of P and S waves vs points per wavelength.
pub fn dispersion(out: &Path, h_over_dx: &[f64]) -> Result<()> {
    use spm_spectra::dispersion::{paper_stencil, point, Form, DIRECTIONS};
    std::fs::create_dir_all(out)?;
    let m = spm_core::Material::new(1.0, 1.0, 1.0)?;
    let ppws: Vec<f64> = (0..=60)
        .map(|i| 2.0 * (20.0f64).powf(i as f64 / 60.0))
        .collect();
    let mut csv = String::from(
        "h_over_dx,form,direction,points_per_wavelength,p_ratio,s1_ratio,s2_ratio,amplitude_smoothed,amplitude_deconvolved\n",
    );
    let mut md = String::new();
    writeln!(md, "# Dispersion of the paper's interior operator\n")?;
    writeln!(
        md,
        "Regenerate: `cargo run --release -- dispersion --out {} --h-over-dx {}`.\n\nBloch waves on \
         the infinite lattice (λ = μ = ρ = 1, cubic spline): phase velocity over the exact c_p, c_s \
         from the symbol S(k) = Σ_d K(d) V e^(ik·d) (`spm-run::dispersion`), for the paper's \
         interior row (`paper`) and with its constant term removed (`difference`: diagonal = −Σ \
         of the others). Amplitude: the smoothing transfer function Ŵ(k) the computed field \
         carries, and D(k)Ŵ(k) after eq. (38). NaN: ω² < 0 (an unstable wave). CSV: \
         [dispersion.csv](dispersion.csv).\n",
        out.display(),
        h_over_dx.iter().map(|h| h.to_string()).collect::<Vec<_>>().join(",")
    )?;
    let mut table = Table::new([
        "h/dx",
        "form",
        "direction",
        "P at 40 ppw",
        "S at 40 ppw",
        "P at 10 ppw",
        "S at 10 ppw",
        "P at 5 ppw",
        "S at 5 ppw",
        "ppw for 5 % P/S error",
    ]);
    let mut fig = Figure::grid(h_over_dx.len(), 2, 560, 360)
        .title("phase velocity / exact (paper left, difference form right)");
    for &h in h_over_dx {
        for form in [Form::Paper, Form::Difference] {
            let st = paper_stencil(spm_scene::spec::KernelType::CubicSpline, h, &m, form);
            let mut panel = Panel::new()
                .title(format!("h/dx = {h}, {form:?}").to_lowercase())
                .x_label("points per wavelength")
                .y_label("c / c_exact")
                .log_x()
                .y_range(0.0, 2.0);
            for (name, d) in DIRECTIONS {
                let dir = spm_core::Vec3::from(d);
                let pts: Vec<_> = ppws.iter().map(|&p| point(&st, &m, &dir, p)).collect();
                for q in &pts {
                    writeln!(
                        csv,
                        "{h},{},{name},{},{},{},{},{},{}",
                        format!("{form:?}").to_lowercase(),
                        q.points_per_wavelength,
                        q.p_ratio,
                        q.s1_ratio,
                        q.s2_ratio,
                        q.amplitude_smoothed,
                        q.amplitude_deconvolved
                    )?;
                }
                let at = |ppw: f64| point(&st, &m, &dir, ppw);
                let (a, b, c) = (at(40.0), at(10.0), at(5.0));
                let need = ppws
                    .iter()
                    .rev()
                    .map(|&p| (p, at(p)))
                    .take_while(|(_, q)| {
                        (q.p_ratio - 1.0).abs() <= 0.05
                            && (q.s1_ratio - 1.0).abs() <= 0.05
                            && (q.s2_ratio - 1.0).abs() <= 0.05
                    })
                    .last()
                    .map(|(p, _)| p);
                let need = match need {
                    Some(p) if (at(40.0).p_ratio - 1.0).abs() <= 0.05 => format!("{p:.1}"),
                    _ => "not reached (> 5 % at 40 ppw)".into(),
                };
                table.row([
                    h.to_string(),
                    format!("{form:?}").to_lowercase(),
                    format!("[{name}]"),
                    format!("{:.4}", a.p_ratio),
                    format!("{:.4}", a.s1_ratio),
                    format!("{:.4}", b.p_ratio),
                    format!("{:.4}", b.s1_ratio),
                    format!("{:.4}", c.p_ratio),
                    format!("{:.4}", c.s1_ratio),
                    need,
                ]);
                let x: Vec<f64> = pts.iter().map(|q| q.points_per_wavelength).collect();
                panel = panel
                    .plot(Series::line(
                        format!("P [{name}]"),
                        &x,
                        &pts.iter().map(|q| q.p_ratio).collect::<Vec<_>>(),
                    ))
                    .plot(
                        Series::line(
                            format!("S [{name}]"),
                            &x,
                            &pts.iter().map(|q| q.s1_ratio).collect::<Vec<_>>(),
                        )
                        .dashed(),
                    );
            }
            fig.add_panel(panel.plot(Series::hline(1.0)));
        }
    }
    md.push_str(&table.render());
    fig.write_png(out.join("dispersion.png"))?;
    std::fs::write(out.join("dispersion.csv"), &csv)?;
    writeln!(md, "\n![dispersion](dispersion.png)\n")?;
    std::fs::write(out.join("README.md"), &md)?;
    println!("{md}");
    Ok(())
}

/// Writes a mode as VTK XML PolyData (ParaView opens it): the particles as vertices with
/// point data `mode_re`, `mode_im` (3-vectors) and `mode_abs`.
fn write_mode_vtp(
    path: &Path,
    positions: &[spm_core::Vec3],
    re: &[f64],
    im: &[f64],
    eig: Eig,
) -> std::io::Result<()> {
    use spm_output::vtk::{point_cloud, Array, Values};
    let abs: Vec<f64> = (0..positions.len())
        .map(|a| {
            (0..3)
                .map(|i| re[3 * a + i].powi(2) + im[3 * a + i].powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let points: Vec<[f64; 3]> = positions.iter().map(|x| [x.x, x.y, x.z]).collect();
    let text = point_cloud(
        &format!("spm mode: eigenvalue of L/rho = {:e} {:+e} i", eig.0, eig.1),
        &points,
        &[
            Array::new("mode_re", 3, Values::F64(re)),
            Array::new("mode_im", 3, Values::F64(im)),
            Array::new("mode_abs", 1, Values::F64(&abs)),
        ],
        Some(("mode_re", "mode_abs")),
    );
    std::fs::write(path, text)
}
