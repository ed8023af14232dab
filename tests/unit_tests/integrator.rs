//! `time.integrator = "generalized_alpha"` end to end: the scene's checks, the critical step,
//! the amplification matrix against the step itself, prescribed displacements, energy,
//! checkpoint and resume.

use spm::run::{run, RunOptions};
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm::spectra::spectrum::{alpha_amplification_eigenvalues, alpha_amplification_matrix};
use spm::time::{Integrator, Scheme, SecondOrderSystem};

/// The embedded (galerkin) scene with `overrides`.
fn galerkin(overrides: &[&str]) -> Result<SceneSpec, String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).map_err(|e| e.to_string())
}

const GA: &str = "time.integrator=\"generalized_alpha\"";

#[test]
fn the_scene_refuses_what_generalized_alpha_does_not_mean() {
    for (o, key, expected) in [
        (
            vec!["time.integrator=\"central_difference\"", "time.rho_b=0.5"],
            "time.rho_b",
            "central_difference",
        ),
        (vec![GA, "time.rho_b=1"], "time.rho_b", "[0, 1)"),
        (vec![GA, "time.rho_b=-0.1"], "time.rho_b", "[0, 1)"),
        (vec![GA, "time.rho_b=nan"], "time.rho_b", "[0, 1)"),
        (
            vec![GA, "filter.alpha=0.1"],
            "filter.alpha",
            "generalized_alpha",
        ),
        // The paper's formulation brings its filter (α = 0.1) by default.
        (
            vec!["formulation.variant=paper", GA],
            "filter.alpha",
            "eq. 35",
        ),
        (
            vec![GA, "time.integrator=\"leapfrog\""],
            "time.integrator",
            "unknown variant",
        ),
    ] {
        match galerkin(&o) {
            Ok(_) => panic!("{o:?}: accepted"),
            Err(e) => assert!(
                e.contains(key) && e.contains(expected),
                "{o:?}: `{e}` does not name `{key}` / `{expected}`"
            ),
        }
    }
    // Accepted: the paper's operator without its filter, and ρ_b filled in with its default.
    galerkin(&["formulation.variant=paper", "filter.alpha=0", GA]).unwrap();
    let s = galerkin(&[GA]).unwrap();
    assert_eq!(s.time.rho_b, Some(0.0));
    assert!(s.to_toml().contains("rho_b = 0.0"), "{}", s.to_toml());
    let cd = galerkin(&["formulation.variant=paper"]).unwrap();
    assert_eq!(cd.time.rho_b, None);
    assert!(!cd.to_toml().contains("rho_b"));
}

/// A scene's L/ρ and dashpots as a [`SecondOrderSystem`] without forcing.
struct Free<'a> {
    l: &'a spm::core::BlockCsr,
    inv_rho: f64,
    c: Option<&'a [f64]>,
}

impl SecondOrderSystem for Free<'_> {
    fn dofs(&self) -> usize {
        3 * self.l.nrows()
    }
    fn apply(&self, u: &[f64], out: &mut [f64]) {
        self.l.mul_vec(u, out, spm::core::Par::Seq);
        out.iter_mut().for_each(|x| *x *= self.inv_rho);
    }
    fn add_forcing(&self, _t: f64, _out: &mut [f64]) {}
    fn damping(&self) -> Option<&[f64]> {
        self.c
    }
    fn has_filter(&self) -> bool {
        false
    }
}

#[test]
fn the_amplification_matrix_is_the_step_and_its_radius_obeys_the_critical_step() {
    // 5³ galerkin with its transmitting faces (dashpots) and the free surface.
    let spec = galerkin(&[
        "lattice.n=5",
        "domain.max=[2,2,2]",
        "loads=[]",
        "receivers=[]",
        "reference.kind=\"none\"",
        GA,
    ])
    .unwrap();
    let (_, ops) = spm::assembly::assemble_scene(&spec, Default::default()).unwrap();
    let rho = spec.material().unwrap().rho;
    let c = ops.dashpot.as_deref();
    assert!(c.is_some(), "the scene has dashpots");
    // max|λ(L/ρ)| from the full spectrum (power iteration would bound it from below).
    let lambda = spm::spectra::spectrum::dense_eigenvalues(&ops.system, rho)
        .iter()
        .map(|z| z.0.hypot(z.1))
        .fold(0.0, f64::max);
    let n = 3 * ops.system.nrows();
    for rho_b in [0.0, 0.5] {
        let s = Scheme::GeneralizedAlpha { rho_b };
        let dt_c = s.critical_omega() / lambda.sqrt();
        let dt = 0.9 * dt_c;
        // G applied to a state = one step of the integrator from that state (to rounding:
        // the same operations in another order).
        let (g, damped) = alpha_amplification_matrix(&ops.system, rho, dt, c, rho_b);
        let m = 3 * n + damped.len();
        assert_eq!(g.nrows(), m);
        assert!(!damped.is_empty() && damped.len() < n);
        let sys = Free {
            l: &ops.system,
            inv_rho: 1.0 / rho,
            c,
        };
        let mut rng = spm::core::SplitMix64::new(7);
        let x: Vec<f64> = (0..m).map(|_| rng.next_symmetric()).collect();
        let mut it = Integrator::new(s, dt, n);
        let mut st = it.start(&sys, vec![0.0; n], &vec![0.0; n]);
        st.u = x[..n].to_vec();
        st.v = x[n..2 * n].iter().map(|v| v / dt).collect();
        st.a = x[2 * n..3 * n].iter().map(|a| a / (dt * dt)).collect();
        // uⁿ⁻¹ matters only where there is a dashpot: elsewhere any value gives the same step.
        st.u_prev = (0..n).map(|_| rng.next_symmetric()).collect();
        for (q, &i) in damped.iter().enumerate() {
            st.u_prev[i] = x[3 * n + q];
        }
        it.step(&sys, &mut st).unwrap();
        let gx: Vec<f64> = (0..m)
            .map(|i| (0..m).map(|j| g[(i, j)] * x[j]).sum())
            .collect();
        let stepped: Vec<f64> =
            st.u.iter()
                .copied()
                .chain(st.v.iter().map(|v| v * dt))
                .chain(st.a.iter().map(|a| a * dt * dt))
                .chain(damped.iter().map(|&i| st.u_prev[i]))
                .collect();
        let scale = gx.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..m {
            assert!(
                (gx[i] - stepped[i]).abs() <= 1e-12 * scale,
                "ρ_b {rho_b}, entry {i}: G x = {} against the step's {}",
                gx[i],
                stepped[i]
            );
        }
        let radius = |dt: f64| {
            alpha_amplification_eigenvalues(&ops.system, rho, dt, c, rho_b)
                .iter()
                .map(|z| z.0.hypot(z.1))
                .fold(0.0, f64::max)
        };
        // Stable (ρ(G) ≤ 1) just below the scheme's Δt_c, unstable just above; the dashpots do
        // not move the limit (spm-time's damped-oscillator test, here on a real operator).
        let below = radius(0.995 * dt_c);
        let above = radius(1.02 * dt_c);
        eprintln!("ρ_b {rho_b}: ρ(G) = {below} at 0.995 Δt_c, {above} at 1.02 Δt_c");
        assert!(
            below <= 1.0 + 1e-9,
            "ρ_b {rho_b}: ρ(G) = {below} below Δt_c"
        );
        assert!(above > 1.0 + 1e-3, "ρ_b {rho_b}: ρ(G) = {above} above Δt_c");
    }
}

fn out(name: &str) -> RunOptions {
    let mut o = RunOptions::new(super::common::scratch(name));
    o.quiet = true;
    o
}

fn read_csv(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn a_fixed_face_holds_its_prescribed_displacement_under_generalized_alpha() {
    // The paper's operator without its filter (galerkin has no fixed faces).
    let spec = galerkin(&[
        GA,
        "formulation.variant=paper",
        "filter.alpha=0",
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "loads=[]",
        "boundary.z_max=\"fixed\"",
        "displacements=[{face=\"z_max\",displacement=[0,0,0.01],time={type=\"triangle\",peak_time=1.0}}]",
        "receivers=[{name=\"face\",position=[2,2,4]},{name=\"inside\",position=[2,2,2]}]",
        "reference.kind=\"none\"",
        "output.plots=false",
        "time.duration=3",
    ])
    .unwrap();
    let o = out("ga_prescribed");
    run(&spec, &o).unwrap();
    // The raw particle values (galerkin's receivers/*.csv hold the interpolated field, the
    // `smoothed` series the particle's own coefficient) of the face: g f(t), the triangle
    // rising to 1 at t = 1, back to 0 at 2.
    let face = read_csv(&o.out.join("receivers/face.smoothed.csv"));
    let tri = |t: f64| (1.0 - (t - 1.0).abs()).max(0.0);
    for r in &face {
        let want = 0.01 * tri(r[0]);
        assert!(
            (r[3] - want).abs() <= 1e-15,
            "t = {}: u_z = {} not {want}",
            r[0],
            r[3]
        );
        assert_eq!((r[1], r[2]), (0.0, 0.0));
    }
    let inside = read_csv(&o.out.join("receivers/inside.csv"));
    assert!(
        inside.iter().any(|r| r[3] != 0.0),
        "the motion propagates inside"
    );
}

/// The energy E = ½ vᵀMv + ½ uᵀKu of the level (uⁿ, vⁿ) after the load has stopped acting
/// (t > 2 + 2Δt: g(tⁿ) enters aⁿ⁺¹, and vⁿ⁺² still takes (1 − γ) aⁿ⁺¹ of it), over
/// t ∈ [0, 30] at 11³, relative to its value E₀ then: (max E / E₀, E(30) / E₀, the largest
/// rise of one step / E₀).
fn energy_after_the_load(extra: &[&str], name: &str) -> (f64, f64, f64) {
    let mut o = vec![
        GA,
        "lattice.n=11",
        "output.energy_every=1",
        "output.plots=false",
    ];
    o.push("time.duration=30");
    o.extend_from_slice(extra);
    let o_run = out(name);
    let summary = run(&galerkin(&o).unwrap(), &o_run).unwrap();
    assert_eq!(
        (summary.integrator, summary.rho_b),
        ("generalized_alpha", Some(0.0))
    );
    // Δt_c is generalized-α's, Ω_crit = 1.549 over sqrt(max|λ|), and Δt its default 0.65 of it.
    let omega = summary.dt_critical * summary.critical.lambda_max_abs.sqrt();
    assert!((omega - 1.549_193_338_482_967).abs() < 1e-12, "{omega}");
    assert!((summary.dt_over_critical - 0.65).abs() < 1e-12);
    let rows = read_csv(&o_run.out.join("energy.csv"));
    let dt = rows[1][0] - rows[0][0];
    let after: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] > 2.0 + 2.0 * dt)
        .map(|r| r[3])
        .collect();
    assert!(after.len() > 100);
    let e0 = after[0];
    let max = after.iter().cloned().fold(0.0, f64::max);
    let rise = after
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::MIN, f64::max);
    (max / e0, after.last().unwrap() / e0, rise / e0)
}

/// Generalized-α does not keep ½ vᵀMv + ½ uᵀKu of its levels monotone: one undamped mode's
/// level energy runs around a discrete orbit whose largest and smallest values differ by the
/// factor κ(Ω) (1.006 at Ω = 0.05, 2.10 at 0.7, 3.99 at the default step's Ω_max = 0.65 ×
/// 1.549 = 1.007; numpy, the 3 × 3 amplification matrix, docs/galerkin.md) while the orbit
/// shrinks by |λ(Ω)|² per step. So single steps may raise it; what the scheme guarantees is a
/// bound by its value E₀ when the load stops: with the dashpots (which only remove energy),
/// never above E₀; without them, within κ of it (a mode on its orbit; the modes are
/// energy-orthogonal). Measured at 11³: with dashpots the largest rise of one step is
/// 1.0e-5 E₀ and E never exceeds E₀; with free faces 2.7e-3 E₀, and again never above E₀;
/// E(30) is 2.5e-4 E₀ and 0.32 E₀ (the dissipation of the top of the spectrum).
#[test]
fn the_generalized_alpha_energy_stays_below_its_value_when_the_load_stops() {
    const KAPPA: f64 = 3.99;
    let (max, end, rise) = energy_after_the_load(&[], "ga_energy_dashpots");
    eprintln!("dashpots: max E / E0 = {max}, E(30) / E0 = {end:.3e}, largest rise {rise:.2e}");
    assert!(max <= 1.0 + 1e-12, "with dashpots E rose to {max} E0");
    assert!(
        end < 1e-3,
        "the dashpots absorb the motion: E(30) = {end} E0"
    );
    let (max, end, rise) = energy_after_the_load(&["boundary={}"], "ga_energy_free");
    eprintln!("free faces: max E / E0 = {max}, E(30) / E0 = {end:.3e}, largest rise {rise:.2e}");
    assert!(max <= KAPPA, "without dashpots E rose to {max} E0");
    assert!(
        rise > 0.0,
        "single steps do raise the level energy (the scheme's orbit)"
    );
    assert!(
        end < 0.5,
        "generalized-α dissipates the top of the spectrum: E(30) = {end} E0"
    );
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = ["receivers/centre.csv", "receivers/x5.csv", "energy.csv"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(dir.join(f)).unwrap()))
        .collect();
    v.sort();
    v
}

#[test]
fn a_killed_generalized_alpha_run_resumes_bit_identically() {
    let dir = super::common::scratch("ga_resume");
    let spec = galerkin(&[
        GA,
        "time.rho_b=0.3",
        "lattice.n=9",
        // About 40 steps (killed after 17).
        "time.duration=10",
        "output.plots=false",
        "output.energy_every=1",
        "output.checkpoint_every=7",
    ])
    .unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, spec.to_toml()).unwrap();
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let status = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_spm"))
            .args(args)
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap()
    };
    let sc = scene.to_str().unwrap();
    let w = whole.to_str().unwrap();
    assert!(status(&["run", "--quiet", "--no-store", sc, "--out", w]).success());
    let c = cut.to_str().unwrap();
    let killed = status(&[
        "run",
        "--quiet",
        "--no-store",
        sc,
        "--out",
        c,
        "--abort-after-step",
        "17",
    ]);
    assert!(!killed.success(), "the run was not killed");
    assert!(cut.join("checkpoint.bin").exists());
    assert!(status(&["run", "--quiet", "--no-store", "--resume", c]).success());
    for ((f, a), (_, b)) in files(&whole).iter().zip(&files(&cut)) {
        assert!(a == b, "{f}: the resumed run differs");
    }
}

#[test]
fn bytes_per_step_counts_the_four_passes_over_v_and_a_of_generalized_alpha() {
    // The same operator stepped by both integrators: generalized-α also reads and writes
    // vⁿ and aⁿ, 4 passes of 8 bytes over the 3N unknowns (one load case).
    let mut bytes = Vec::new();
    for (name, integrator) in [
        ("bytes_cd", "central_difference"),
        ("bytes_ga", "generalized_alpha"),
    ] {
        let spec = galerkin(&[
            &format!("time.integrator=\"{integrator}\""),
            "lattice.n=7",
            "output.plots=false",
            "time.duration=0.5",
        ])
        .unwrap();
        let summary = run(&spec, &out(name)).unwrap();
        bytes.push((summary.bytes_per_step, summary.particles));
    }
    let (cd, ga) = (bytes[0], bytes[1]);
    assert_eq!(cd.1, ga.1);
    assert_eq!(ga.0 - cd.0, 4 * 8 * 3 * ga.1, "{cd:?} {ga:?}");
}
