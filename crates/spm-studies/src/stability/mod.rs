//! Stability at the extremes: the cases of `spm stability` (docs/stability/README.md) and of
//! the tests `unit::stability`, one definition for both.
//!
//! Every case is a small variation of the embedded Lamb scene. It either runs bounded, or
//! stops with an error that names the cause; a silent NaN is a failed case. Each case states
//! what it expects ([`Expect`]), and [`run_case`] checks it.

pub mod page;

use spm_run::{run, RunError, RunOptions, Summary};
use spm_scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm_store::{obtain_operators, StorePolicy};
use std::path::Path;

/// What a case must do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expect {
    /// Complete with finite receivers; with `energy_tol`, the energy after the load stays
    /// within that relative spread (free faces) or never grows (transmitting faces).
    Bounded { energy_tol: Option<f64> },
    /// Stop with [`RunError::Diverged`] (named step, particle and value).
    Diverges,
    /// Be refused before stepping with an error naming `key`.
    Refused { key: &'static str },
    /// Complete with every receiver exactly zero at every step.
    Zero,
}

/// How a case is run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// The scene as given.
    Plain,
    /// `steps` steps at `safety` · Δt_c (Δt_c measured first, as a run measures it).
    Steps { steps: u64, safety: f64 },
    /// The scene with every length and time scaled by `scale`: the receivers (t/s, u/s, v)
    /// must equal the unscaled run's to `tol` relative.
    Scaled { scale: f64, tol: f64 },
}

/// One extreme.
#[derive(Clone, Debug)]
pub struct Case {
    pub name: &'static str,
    /// What is extreme about it, for the report.
    pub what: &'static str,
    /// Overrides of the embedded scene (after `formulation.variant`).
    pub sets: Vec<String>,
    pub mode: Mode,
    pub expect: Expect,
}

/// What a case did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Outcome {
    pub name: String,
    pub what: String,
    pub sets: Vec<String>,
    /// `completed`, `diverged` or `refused`.
    pub status: String,
    /// The error's message, when the run stopped.
    pub message: String,
    pub particles: usize,
    pub steps: u64,
    pub dt: f64,
    pub dt_over_critical: f64,
    /// Δt_c c_p / dx: how the automatic step follows the P speed.
    pub dt_c_cp_over_dx: f64,
    /// max |v| over every receiver and step.
    pub max_abs_v: f64,
    /// Relative spread (max − min)/max of the energy after the load, or its largest
    /// relative increase between samples with dashpots; with generalized-α its largest
    /// excess over its value where the check starts.
    pub energy_drift: Option<f64>,
    /// v_z error at `centre` against the reference, when there is one.
    pub centre_error: Option<f64>,
    /// The same for the smoothed (not de-convolved) series, with eq. (38) de-convolution.
    pub centre_error_smoothed: Option<f64>,
    /// The largest relative deviation of the scaled run's dimensionless receivers.
    pub scale_deviation: Option<f64>,
    pub warnings: Vec<String>,
    /// Whether the case did what it expects, and if not, why.
    pub as_expected: bool,
    pub verdict: String,
}

/// The energy spread allowed over 10⁵ undamped steps. The scheme's energy is invariant in
/// exact arithmetic (constant to 1.6e-14 over a Lamb run, `unit::galerkin`); over 10⁵ steps
/// rounding moves it by 4.9e-9 at 0.5 Δt_c and 2.1e-8 at 0.99 Δt_c (measured, 5³ free
/// cube), where the invariant's norm nearly degenerates. 1e-7 leaves five times that; an
/// unstable mode at 1.01 Δt_c grows it without bound.
pub const LONG_ENERGY_TOL: f64 = 1e-7;

/// The free cube's lattice (`n`³) of the cases that run 10⁵ steps or sit at the critical
/// step: a spectral property, which 125 particles show as well as more (7³ cost 14 s a case).
const LONG_CUBE: usize = 5;

const QUIET_OUTPUTS: [&str; 2] = ["output.plots=false", "output.record_every=1"];

fn s(x: &str) -> String {
    x.to_string()
}

/// A free cube (no dashpot, no filter) of `n`³ particles with the Lamb load, no reference,
/// stepped by central differences (whose energy is an invariant).
fn free_cube(variant: &str, n: usize) -> Vec<String> {
    [
        free_cube_alpha(variant, n),
        vec![s("time.integrator=central_difference")],
    ]
    .concat()
}

/// [`free_cube`] with the variant's default integrator (generalized-α for galerkin, whose
/// energy never grows after the load).
fn free_cube_alpha(variant: &str, n: usize) -> Vec<String> {
    vec![
        format!("formulation.variant={variant}"),
        format!("lattice.n={n}"),
        s("boundary={}"),
        s("filter.alpha=0"),
        s("reference.kind=none"),
        s("output.energy_every=100"),
    ]
}

/// The Lamb scene with `variant` and `extra` overrides.
fn lamb(variant: &str, extra: &[&str]) -> Vec<String> {
    std::iter::once(format!("formulation.variant={variant}"))
        .chain(extra.iter().map(|x| x.to_string()))
        .collect()
}

impl Case {
    /// The scene as given, expecting `expect`.
    fn plain(name: &'static str, what: &'static str, sets: Vec<String>, expect: Expect) -> Self {
        Self {
            name,
            what,
            sets,
            mode: Mode::Plain,
            expect,
        }
    }
    /// `steps` steps at `safety` Δt_c.
    fn steps(
        name: &'static str,
        what: &'static str,
        sets: Vec<String>,
        (steps, safety): (u64, f64),
        expect: Expect,
    ) -> Self {
        Self {
            mode: Mode::Steps { steps, safety },
            ..Self::plain(name, what, sets, expect)
        }
    }
    /// Lengths and times scaled by `scale`, receivers compared to 1e-10.
    fn scaled(name: &'static str, what: &'static str, variant: &str, scale: f64) -> Self {
        Self {
            mode: Mode::Scaled { scale, tol: 1e-10 },
            ..Self::plain(
                name,
                what,
                lamb(variant, &["lattice.n=9", "reference.kind=none"]),
                BOUNDED,
            )
        }
    }
}

/// Bounded, with no energy check.
const BOUNDED: Expect = Expect::Bounded { energy_tol: None };
/// Bounded, with an energy that never grows after the load (dashpots) to rounding
/// (generalized-α: never above its value when the load has stopped acting).
const NEVER_GROWS: Expect = Expect::Bounded {
    energy_tol: Some(1e-12),
};
/// Bounded over 10⁵ undamped steps.
const CONSERVED_LONG: Expect = Expect::Bounded {
    energy_tol: Some(LONG_ENERGY_TOL),
};

/// The cases of the report, cheap enough for the default test suite (about a minute in all
/// on 2 cores).
pub fn cases() -> Vec<Case> {
    [
        time_step_cases(),
        material_cases(),
        support_cases(),
        jitter_cases(),
        extreme_cases(),
        layer_cases(),
    ]
    .concat()
}

/// The free cube with absorbing layers of 2 spacings outside its five non-loaded faces (the
/// Lamb load on z_min, free), its defaults otherwise.
fn layered_cube(variant: &str, alpha: bool) -> Vec<String> {
    let mut o = free_cube_alpha(variant, LONG_CUBE);
    if !alpha {
        o.push(s("time.integrator=central_difference"));
    }
    if variant == "paper" {
        // The paper's formulation keeps its filter (its own L has growing modes).
        o.retain(|x| x != "filter.alpha=0");
    }
    o.extend(
        ["x_min", "x_max", "y_min", "y_max", "z_max"].map(|f| format!("boundary.{f}=absorbing")),
    );
    o.push(s("absorbing.width=2"));
    o
}

/// 10⁵ steps at 0.99 Δt_c with absorbing layers: the energy never grows after the load (the
/// layers' damping and dashpots only take it away), for both integrators and formulations.
fn layer_cases() -> Vec<Case> {
    vec![
        Case::steps(
            "layer_dt_0.99",
            "absorbing layers (2 spacings, five faces), Δt = 0.99 Δt_c, 10⁵ steps, cube 5³ (galerkin, central differences)",
            layered_cube("galerkin", false),
            (100_000, 0.99),
            NEVER_GROWS,
        ),
        Case::steps(
            "layer_dt_0.99_alpha",
            "absorbing layers (2 spacings, five faces), Δt = 0.99 Δt_c of generalized-α, 10⁵ steps, cube 5³ (galerkin)",
            layered_cube("galerkin", true),
            (100_000, 0.99),
            NEVER_GROWS,
        ),
        Case::steps(
            "layer_dt_0.99_paper",
            "absorbing layers (2 spacings, five faces), Δt = 0.99 Δt_c, 10⁵ steps, cube 5³ (paper with its filter, central differences)",
            layered_cube("paper", false),
            (100_000, 0.99),
            NEVER_GROWS,
        ),
    ]
}

/// Δt around the critical step of both integrators, and the refusal above it.
fn time_step_cases() -> Vec<Case> {
    vec![
        Case::steps(
            "dt_0.99",
            "Δt = 0.99 Δt_c, 10⁵ steps, free cube 5³ (galerkin, no filter)",
            free_cube("galerkin", LONG_CUBE),
            (100_000, 0.99),
            CONSERVED_LONG,
        ),
        Case::steps(
            "dt_1.01",
            "Δt = 1.01 Δt_c (time.allow_unstable), free cube 5³ (galerkin)",
            [
                free_cube("galerkin", LONG_CUBE),
                vec![s("time.allow_unstable=true")],
            ]
            .concat(),
            (100_000, 1.01),
            Expect::Diverges,
        ),
        Case::steps(
            "dt_0.99_alpha",
            "Δt = 0.99 Δt_c of generalized-α (ρ_b = 0), 10⁵ steps, free cube 5³ (galerkin)",
            free_cube_alpha("galerkin", LONG_CUBE),
            (100_000, 0.99),
            NEVER_GROWS,
        ),
        Case::steps(
            "dt_1.01_alpha",
            "Δt = 1.01 Δt_c of generalized-α (time.allow_unstable), free cube 5³ (galerkin)",
            [
                free_cube_alpha("galerkin", LONG_CUBE),
                vec![s("time.allow_unstable=true")],
            ]
            .concat(),
            (100_000, 1.01),
            Expect::Diverges,
        ),
        Case::steps(
            "dt_1.01_refused",
            "Δt = 1.01 Δt_c without time.allow_unstable",
            free_cube("galerkin", LONG_CUBE),
            (100, 1.01),
            Expect::Refused { key: "time.dt" },
        ),
    ]
}

/// Nearly incompressible materials.
fn material_cases() -> Vec<Case> {
    let incompressible = |l: &str| format!("material={{ lambda = {l}, mu = 1.0, rho = 1.0 }}");
    let (l100, l1000) = (incompressible("100.0"), incompressible("1000.0"));
    vec![
        Case::plain(
            "lambda_mu_1",
            "λ/μ = 1 (the reference for the two below), Lamb 11³ (galerkin)",
            lamb("galerkin", &["lattice.n=11", "output.energy_every=10"]),
            NEVER_GROWS,
        ),
        Case::plain(
            "lambda_mu_100",
            "nearly incompressible, λ/μ = 100, Lamb 11³ (galerkin)",
            lamb(
                "galerkin",
                &[
                    "lattice.n=11",
                    &l100,
                    "reference.kind=none",
                    "output.energy_every=10",
                ],
            ),
            NEVER_GROWS,
        ),
        Case::plain(
            "lambda_mu_1000",
            "nearly incompressible, λ/μ = 1000, Lamb 11³ (galerkin)",
            lamb(
                "galerkin",
                &[
                    "lattice.n=11",
                    &l1000,
                    "reference.kind=none",
                    "output.energy_every=10",
                ],
            ),
            NEVER_GROWS,
        ),
        Case::plain(
            "lambda_mu_100_paper",
            "λ/μ = 100, Lamb 11³ (paper, filter 0.1)",
            lamb("paper", &["lattice.n=11", &l100, "reference.kind=none"]),
            BOUNDED,
        ),
    ]
}

/// Kernel supports from the smallest to a nearly dense stencil.
fn support_cases() -> Vec<Case> {
    vec![
        Case::plain(
            "h_0.8_paper",
            "h/dx = 0.8: the support reaches face and edge neighbours only (paper, 15³)",
            lamb("paper", &["kernel.h_over_dx=0.8"]),
            BOUNDED,
        ),
        Case::plain(
            "h_0.8_galerkin",
            "h/dx = 0.8 (galerkin, 15³)",
            lamb("galerkin", &["kernel.h_over_dx=0.8"]),
            BOUNDED,
        ),
        Case::plain(
            "h_3.0_paper",
            "h/dx = 3: a stencil of radius 6 dx (paper, 9³: nearly every pair coupled; \
             0.05 Δt_c, as the smooth operator's Δt_c under-samples the load)",
            lamb(
                "paper",
                &["kernel.h_over_dx=3.0", "lattice.n=9", "time.safety=0.05"],
            ),
            BOUNDED,
        ),
        Case::plain(
            "h_3.0_galerkin",
            "h/dx = 3 (galerkin, 7³, 0.05 Δt_c)",
            lamb(
                "galerkin",
                &[
                    "kernel.h_over_dx=3.0",
                    "lattice.n=7",
                    "time.safety=0.05",
                    "output.energy_every=10",
                ],
            ),
            NEVER_GROWS,
        ),
    ]
}

/// Irregular particle positions.
fn jitter_cases() -> Vec<Case> {
    vec![
        Case::plain(
            "jitter_0.1_paper",
            "jitter 10 % of dx (paper, 15³)",
            lamb("paper", &["lattice.jitter=0.1", "lattice.seed=1"]),
            BOUNDED,
        ),
        Case::plain(
            "jitter_0.3_paper",
            "jitter 30 % of dx (paper, 15³)",
            lamb("paper", &["lattice.jitter=0.3", "lattice.seed=1"]),
            BOUNDED,
        ),
        Case::plain(
            "jitter_0.1_galerkin",
            "jitter 10 % of dx (galerkin, 15³)",
            lamb(
                "galerkin",
                &[
                    "lattice.jitter=0.1",
                    "lattice.seed=1",
                    "output.energy_every=10",
                ],
            ),
            NEVER_GROWS,
        ),
        Case::plain(
            "jitter_0.3_galerkin",
            "jitter 30 % of dx (galerkin, h/dx 1.0, 15³)",
            lamb(
                "galerkin",
                &[
                    "lattice.jitter=0.3",
                    "lattice.seed=1",
                    "kernel.h_over_dx=1.0",
                    "output.energy_every=10",
                ],
            ),
            NEVER_GROWS,
        ),
        Case::plain(
            "jitter_0.3_galerkin_default_h",
            "jitter 30 % at galerkin's default h/dx 0.65 (support too small somewhere)",
            lamb("galerkin", &["lattice.jitter=0.3", "lattice.seed=1"]),
            Expect::Refused {
                key: "kernel.h_over_dx",
            },
        ),
    ]
}

/// Long runs, scaled units, tiny and thin lattices, and runs that must stay at zero.
fn extreme_cases() -> Vec<Case> {
    let long = (100_000, 0.5);
    let zero_load = "loads=[{ type = \"traction\", face = \"z_min\", min = [3.0, 3.0, 0.0], \
                     max = [4.0, 4.0, 0.0], traction = [0.0, 0.0, 0.0] }]";
    vec![
        Case::steps(
            "long_galerkin",
            "10⁵ steps at 0.5 Δt_c, free cube 5³, no filter (galerkin)",
            free_cube("galerkin", LONG_CUBE),
            long,
            CONSERVED_LONG,
        ),
        Case::steps(
            "long_paper",
            "10⁵ steps at 0.5 Δt_c, free cube 5³, no filter (paper)",
            free_cube("paper", LONG_CUBE),
            long,
            Expect::Diverges,
        ),
        Case::scaled(
            "scale_1e-3",
            "lengths and times × 10⁻³ (galerkin, 9³)",
            "galerkin",
            1e-3,
        ),
        Case::scaled(
            "scale_1e3",
            "lengths and times × 10³ (galerkin, 9³)",
            "galerkin",
            1e3,
        ),
        Case::scaled(
            "scale_1e3_paper",
            "lengths and times × 10³ (paper, 9³)",
            "paper",
            1e3,
        ),
        Case::plain(
            "n_3",
            "n = 3 per side: every particle on the boundary (galerkin)",
            lamb("galerkin", &["lattice.n=3"]),
            BOUNDED,
        ),
        Case::plain(
            "n_3_paper",
            "n = 3 per side (paper)",
            lamb("paper", &["lattice.n=3"]),
            BOUNDED,
        ),
        Case::plain(
            "thin_plate",
            "a thin plate, 40 × 40 × 3 particles (galerkin)",
            lamb(
                "galerkin",
                &[
                    "lattice.n=[40,40,3]",
                    "domain.max=[7.8,7.8,0.4]",
                    "reference.kind=none",
                    "time.duration=4",
                ],
            ),
            BOUNDED,
        ),
        Case::plain(
            "all_transmitting_no_load",
            "every face transmitting, no load (galerkin): stays at zero",
            lamb(
                "galerkin",
                &[
                    "boundary.z_min=transmitting",
                    "loads=[]",
                    "reference.kind=none",
                ],
            ),
            Expect::Zero,
        ),
        Case::plain(
            "zero_amplitude",
            "a load of zero amplitude, Lamb reference on (galerkin)",
            lamb("galerkin", &[zero_load]),
            Expect::Zero,
        ),
    ]
}

/// The case called `name`.
pub fn case(name: &str) -> Option<Case> {
    cases().into_iter().find(|c| c.name == name)
}

fn parse(sets: &[String]) -> Result<SceneSpec, RunError> {
    let all: Vec<String> = sets
        .iter()
        .cloned()
        .chain(QUIET_OUTPUTS.iter().map(|x| x.to_string()))
        .collect();
    Ok(SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &all)?)
}

/// The rows of a receiver file (none when it is missing or unreadable: the case failed).
fn read_csv(path: &Path) -> Vec<Vec<f64>> {
    spm_output::csv::read_rows(path).unwrap_or_default()
}

/// max |u|, |v| component over every receiver file of a run directory (NaN if any is not
/// finite), and the rows of each receiver.
fn receivers(dir: &Path, names: &[String]) -> (f64, Vec<Vec<Vec<f64>>>) {
    let mut m = 0.0f64;
    let mut all = Vec::new();
    for n in names {
        let rows = read_csv(&dir.join(format!("receivers/{n}.csv")));
        for r in &rows {
            for &x in &r[4..] {
                m = if x.is_finite() {
                    m.max(x.abs())
                } else {
                    f64::NAN
                };
            }
        }
        all.push(rows);
    }
    (m, all)
}

/// The energy after the load: the relative spread (max − min)/max without dashpots, or the
/// largest relative increase between samples with them.
/// How the energy after the load is judged.
#[derive(Clone, Copy, PartialEq)]
enum EnergyCheck {
    /// Central differences without dashpots: the relative spread (max − min)/max.
    Constant,
    /// Central differences with dashpots: the largest increase between samples over max.
    NeverGrows,
    /// Generalized-α: the largest excess over the value where the window starts, over that
    /// value. Its energy E(uⁿ, vⁿ) is not the scheme's invariant: it wobbles within each
    /// mode's discrete orbit (by up to 7e-8 of its maximum between samples at 0.99 Δt_c on
    /// the 7³ free cube) while the dissipation makes it fall (to 0.19 of its start there).
    NeverAbove,
}

fn energy_drift(dir: &Path, t_after: f64, check: EnergyCheck) -> Option<f64> {
    let rows = read_csv(&dir.join("energy.csv"));
    let e: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] > t_after)
        .map(|r| r[3])
        .collect();
    if e.len() < 2 {
        return None;
    }
    let max = e.iter().cloned().fold(f64::MIN, f64::max);
    match check {
        EnergyCheck::NeverGrows => Some(
            e.windows(2)
                .map(|w| (w[1] - w[0]) / max)
                .fold(f64::MIN, f64::max)
                .max(0.0),
        ),
        EnergyCheck::Constant => {
            let min = e.iter().cloned().fold(f64::MAX, f64::min);
            Some((max - min) / max)
        }
        EnergyCheck::NeverAbove => Some(((max - e[0]) / e[0]).max(0.0)),
    }
}

/// Where the energy check starts, and how it judges: central differences conserve their
/// energy after the load (dashpots only take it away); generalized-α dissipates it, and its
/// load still acts two steps after it ends (g(tⁿ) enters aⁿ⁺¹, whose (1 − γ) share enters
/// vⁿ⁺²).
fn energy_window(spec: &SceneSpec, dt: f64) -> (f64, EnergyCheck) {
    let damped = spec.boundary.any_dashpots();
    match spec.time.integrator {
        spm_scene::spec::IntegratorKind::CentralDifference if damped => {
            (load_end(spec), EnergyCheck::NeverGrows)
        }
        spm_scene::spec::IntegratorKind::CentralDifference => {
            (load_end(spec), EnergyCheck::Constant)
        }
        spm_scene::spec::IntegratorKind::GeneralizedAlpha => {
            (load_end(spec) + 2.0 * dt, EnergyCheck::NeverAbove)
        }
    }
}

/// When the loads of `spec` end (the triangle's 2 t₁; a step or a Ricker never ends: the
/// run's duration).
fn load_end(spec: &SceneSpec) -> f64 {
    use spm_scene::spec::{LoadSpec, TimeFunctionSpec};
    spec.loads
        .iter()
        .map(|l| {
            let LoadSpec::Traction { time, .. } = l;
            match time {
                TimeFunctionSpec::Triangle { peak_time } => 2.0 * peak_time,
                _ => spec.time.duration,
            }
        })
        .fold(0.0, f64::max)
}

/// Runs one case in `dir` (created) and checks it.
pub fn run_case(case: &Case, dir: &Path) -> Outcome {
    let mut o = Outcome {
        name: case.name.into(),
        what: case.what.into(),
        sets: case.sets.clone(),
        ..Default::default()
    };
    match run_mode(case, dir, &mut o) {
        Ok(summary) => {
            o.status = "completed".into();
            fill(&mut o, &summary, dir);
        }
        Err(e) => {
            o.status = match e {
                RunError::Diverged { step, .. } => {
                    o.steps = step;
                    "diverged".into()
                }
                _ => "refused".into(),
            };
            o.message = e.to_string();
        }
    }
    check(case, &mut o);
    o
}

fn fill(o: &mut Outcome, s: &Summary, dir: &Path) {
    o.particles = s.particles;
    o.steps = s.steps;
    o.dt = s.dt;
    o.dt_over_critical = s.dt_over_critical;
    o.warnings = s.pre_run.warnings.clone();
    o.centre_error = s
        .results
        .receivers
        .get("centre")
        .and_then(|r| r.metrics.as_ref())
        .map(|m| m.rel_l2);
    o.centre_error_smoothed = s
        .results
        .receivers
        .get("centre")
        .and_then(|r| r.smoothed.as_ref())
        .map(|m| m.rel_l2);
    let names: Vec<String> = s.results.receivers.keys().cloned().collect();
    o.max_abs_v = receivers(dir, &names).0;
}

fn run_mode(case: &Case, dir: &Path, o: &mut Outcome) -> Result<Summary, RunError> {
    let opts = |d: &Path| {
        let mut r = RunOptions::new(d);
        r.quiet = true;
        // The case's directory is the report's own (a scaled case holds its unscaled twin).
        r.overwrite = true;
        r
    };
    let spec = parse(&case.sets)?;
    let m = spec.material()?;
    let p = spec.particles()?;
    match case.mode {
        Mode::Plain => {
            let s = run(&spec, &opts(dir));
            if let Ok(s) = &s {
                o.dt_c_cp_over_dx = s.dt_critical * m.c_p() / p.dx();
                if spec.output.energy_every > 0 {
                    let (t, check) = energy_window(&spec, s.dt);
                    o.energy_drift = energy_drift(dir, t, check);
                }
            }
            s
        }
        Mode::Steps { steps, safety } => {
            // Δt_c as the run measures it, then the duration of `steps` steps.
            let (_, ops, _) = obtain_operators(&spec, &StorePolicy::Off, Default::default(), true)?;
            let extreme = ops.extreme.expect("obtain_operators computes it");
            let crit = spm_spectra::critical::Critical::from_extreme(&extreme, m.rho)
                .for_scheme(spm_run::scheme_of(&spec));
            drop(ops);
            let dt = safety * crit.dt_critical;
            o.dt_c_cp_over_dx = crit.dt_critical * m.c_p() / p.dx();
            // Known before the run, so a diverged run reports them too.
            o.dt = dt;
            o.dt_over_critical = safety;
            let every = (steps / 1000).max(1);
            let sets = [
                case.sets.clone(),
                vec![
                    format!("time.dt={dt:e}"),
                    // A run takes ⌈duration/Δt⌉ + 2 steps (the last two close the
                    // staggered velocity and the receivers' last row).
                    format!("time.duration={:e}", dt * ((steps - 2) as f64 - 0.5)),
                    format!("output.record_every={every}"),
                    format!(
                        "output.energy_every={}",
                        if spec.output.energy_every > 0 {
                            every
                        } else {
                            0
                        }
                    ),
                ],
            ]
            .concat();
            let spec = parse(&sets)?;
            let s = run(&spec, &opts(dir));
            if s.is_ok() && spec.output.energy_every > 0 {
                let (t, check) = energy_window(&spec, dt);
                o.energy_drift = energy_drift(dir, t, check);
            }
            s
        }
        Mode::Scaled { scale, .. } => {
            let base = run(&spec, &opts(&dir.join("unscaled")))?;
            let s = run(&scaled(&spec, scale), &opts(dir))?;
            o.dt_c_cp_over_dx = s.dt_critical * m.c_p() / (p.dx() * scale);
            let names: Vec<String> = base.results.receivers.keys().cloned().collect();
            let (_, a) = receivers(&dir.join("unscaled"), &names);
            let (_, b) = receivers(dir, &names);
            let mut dev = 0.0f64;
            for (ra, rb) in a.iter().zip(&b) {
                if ra.len() != rb.len() {
                    dev = f64::INFINITY;
                    continue;
                }
                // Columns t, u (3), v (3): dimensionless t/s, u/s, v, each relative to the
                // receiver's peak of its kind (|t|, max |u_i|, max |v_i|): a component that
                // vanishes by symmetry holds rounding noise only.
                let factor = |c: usize| if c < 4 { scale } else { 1.0 };
                let kind = |c: usize| match c {
                    0 => 0..1,
                    1..=3 => 1..4,
                    _ => 4..7,
                };
                for c in 0..7 {
                    let peak = ra
                        .iter()
                        .flat_map(|r| r[kind(c)].iter().map(|x| x.abs()))
                        .fold(0.0, f64::max);
                    for (x, y) in ra.iter().zip(rb) {
                        let d = (y[c] / factor(c) - x[c]).abs() / peak.max(f64::MIN_POSITIVE);
                        dev = dev.max(if d.is_finite() { d } else { f64::INFINITY });
                    }
                }
            }
            o.scale_deviation = Some(dev);
            Ok(s)
        }
    }
}

/// The scene with its lengths and times scaled by `s` (domain, loads, receivers, duration,
/// peak time); the material stays, so the wave speeds stay and u scales with s.
fn scaled(spec: &SceneSpec, s: f64) -> SceneSpec {
    use spm_scene::spec::{LoadSpec, TimeFunctionSpec};
    let v = |x: [f64; 3]| x.map(|c| c * s);
    let mut out = spec.clone();
    out.domain.min = v(spec.domain.min);
    out.domain.max = v(spec.domain.max);
    out.time.duration = spec.time.duration * s;
    for r in &mut out.receivers {
        r.position = v(r.position);
    }
    for l in &mut out.loads {
        let LoadSpec::Traction { min, max, time, .. } = l;
        *min = v(*min);
        *max = v(*max);
        if let TimeFunctionSpec::Triangle { peak_time } = time {
            *peak_time *= s;
        }
    }
    out
}

fn check(case: &Case, o: &mut Outcome) {
    let fail = |why: String| (false, why);
    let (ok, why) = match case.expect {
        Expect::Bounded { energy_tol } => {
            if o.status != "completed" {
                fail(format!("expected a bounded run, got {}", o.status))
            } else if !o.max_abs_v.is_finite() {
                fail("a receiver is not finite".into())
            } else if let (Some(tol), Some(d)) = (energy_tol, o.energy_drift) {
                if d <= tol {
                    (true, format!("bounded; energy drift {d:.1e} ≤ {tol:.0e}"))
                } else {
                    fail(format!("energy drift {d:.1e} above {tol:.0e}"))
                }
            } else if let (Some(d), Mode::Scaled { tol, .. }) = (o.scale_deviation, case.mode) {
                if d <= tol {
                    (
                        true,
                        format!("bounded; scaled receivers within {d:.1e} ≤ {tol:.0e}"),
                    )
                } else {
                    fail(format!("scaled receivers deviate by {d:.1e} > {tol:.0e}"))
                }
            } else if energy_tol.is_some() {
                fail("no energy samples after the load".into())
            } else {
                (true, "bounded".into())
            }
        }
        Expect::Diverges => {
            if o.status == "diverged" && o.message.contains("diverged at step") {
                (
                    true,
                    format!("stopped at step {} with the cause named", o.steps),
                )
            } else {
                fail(format!("expected divergence, got {}", o.status))
            }
        }
        Expect::Refused { key } => {
            if o.status == "refused" && o.message.contains(key) {
                (true, format!("refused, naming {key}"))
            } else {
                fail(format!("expected a refusal naming {key}, got {}", o.status))
            }
        }
        Expect::Zero => {
            if o.status == "completed" && o.max_abs_v == 0.0 {
                (true, "every receiver exactly zero".into())
            } else {
                fail(format!("{}, max |v| = {:e}", o.status, o.max_abs_v))
            }
        }
    };
    o.as_expected = ok;
    o.verdict = why;
}
