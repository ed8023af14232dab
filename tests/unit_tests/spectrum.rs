//! Spectra of the operator and of the time step.

use spm::assembly::{assemble_run, AssemblyParams};
use spm::core::{BlockCsr, Mat3, Par};
use spm::run::Scheme;
use spm::scene::spec::SceneSpec;
use spm::spectra::spectrum::{
    amplification_eigenvalues, arnoldi_extreme, dense_eigenvalues, stats, Tolerances,
};

fn tiny(extra: &[&str]) -> SceneSpec {
    let mut o: Vec<String> = [
        "lattice.n=5",
        "domain.max=[2,2,2]",
        "loads=[]",
        "receivers=[]",
        "reference.kind=\"none\"",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    super::common::parse_paper(&o).unwrap()
}

#[test]
fn krylov_extreme_eigenvalue_equals_the_dense_one() {
    for h in ["kernel.h_over_dx=1.0", "kernel.h_over_dx=1.5"] {
        let spec = tiny(&[h]);
        let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let dense = dense_eigenvalues(&ops.system, 1.0);
        let s = stats(&dense, Tolerances::default(), Scheme::CentralDifference);
        let ex = arnoldi_extreme(&ops.system, 1.0, 1e-12, 1000, Par::Seq);
        let (top, dim) = (ex.eigenvalue, ex.dimension);
        let m = top.0.hypot(top.1);
        eprintln!("{h}: dense max|λ| {} (n {}), Arnoldi {m} at dim {dim}; complex {}, positive {}, near zero {}, growth {}", s.lambda_max_abs, s.n, s.n_complex, s.n_positive_real, s.n_near_zero, s.max_growth_rate);
        assert!(
            ((m - s.lambda_max_abs) / s.lambda_max_abs).abs() < 1e-8,
            "{h}: {m} vs {}",
            s.lambda_max_abs
        );
    }
}

/// A chain of N particles joined by springs of stiffness s (each component alike), both
/// ends fixed to the wall: a symmetric negative definite L with a known spectrum
/// λ_j = −4 s sin²(jπ/(2(N+1))).
fn chain(n: usize, s: f64) -> BlockCsr {
    let rows = (0..n)
        .map(|a| {
            let mut r = vec![];
            if a > 0 {
                r.push(((a - 1) as u32, Mat3::identity() * s));
            }
            r.push((a as u32, Mat3::identity() * (-2.0 * s)));
            if a + 1 < n {
                r.push(((a + 1) as u32, Mat3::identity() * s));
            }
            r
        })
        .collect();
    BlockCsr::from_rows(n, rows)
}

struct Plain<'a>(&'a BlockCsr);
impl spm::time::SecondOrderSystem for Plain<'_> {
    fn dofs(&self) -> usize {
        3 * self.0.nrows()
    }
    fn apply(&self, u: &[f64], out: &mut [f64]) {
        self.0.mul_vec(u, out, Par::Seq)
    }
    fn add_forcing(&self, _t: f64, _out: &mut [f64]) {}
}

#[test]
fn central_differences_are_stable_just_below_the_critical_step_and_not_above() {
    let l = chain(40, 2.5);
    let n = 40usize;
    let exact = 4.0
        * 2.5
        * (n as f64 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0)))
            .sin()
            .powi(2);
    let top = arnoldi_extreme(&l, 1.0, 1e-13, 1000, Par::Seq).eigenvalue;
    let lmax = top.0.hypot(top.1);
    // The spectrum is real and negative, so Δt_c = 2/sqrt(max|λ|) is the bound.
    assert!((lmax - exact).abs() < 1e-10 * exact, "{lmax} vs {exact}");
    let s = stats(
        &dense_eigenvalues(&l, 1.0),
        Tolerances::default(),
        Scheme::CentralDifference,
    );
    assert_eq!(
        (s.n_complex, s.n_positive_real, s.max_growth_rate),
        (0, 0, 0.0)
    );
    let dt_c = 2.0 / lmax.sqrt();
    // The stats' critical step is the named integrator's: Ω_crit/sqrt(max|λ|), with Ω_crit
    // = 2 for central differences and sqrt(24/10) = 1.549 for generalized-α at ρ_b = 0.
    assert!((s.dt_critical - dt_c).abs() < 1e-10 * dt_c);
    let ga = stats(
        &dense_eigenvalues(&l, 1.0),
        Tolerances::default(),
        Scheme::GeneralizedAlpha { rho_b: 0.0 },
    );
    assert_eq!(ga.critical_omega, 2.4f64.sqrt());
    assert!((ga.dt_critical - 2.4f64.sqrt() / lmax.sqrt()).abs() < 1e-10 * dt_c);
    let sys = Plain(&l);
    let u0: Vec<f64> = (0..3 * n)
        .map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.5)
        .collect();
    let run = |dt: f64, steps: usize| {
        let mut cd = spm::time::Integrator::central_difference(dt, 3 * n);
        cd.blow_up = 1e6;
        let mut st = cd.start(&sys, u0.clone(), &vec![0.0; 3 * n]);
        for k in 0..steps {
            if let Err(e) = cd.step(&sys, &mut st) {
                return Err((k, e));
            }
        }
        Ok(st.u.iter().fold(0.0f64, |m, x| m.max(x.abs())))
    };
    let bounded = run(0.99 * dt_c, 10_000).expect("0.99 Δt_c stays bounded");
    assert!(bounded < 50.0, "max |u| = {bounded}");
    let (k, e) = run(1.01 * dt_c, 10_000).expect_err("1.01 Δt_c blows up");
    assert!(k < 10_000 && e.to_string().contains("unknown"), "{e}");
}

#[test]
fn the_amplification_factor_predicts_the_growth_of_the_actual_scheme() {
    // The paper's operator on 5³, with its filter and dashpots at Δt = 0.5 Δt_c: the
    // spectral radius ρ(G) of one full step equals the per-step growth of `spm run`'s scheme
    // (measured by stepping a random state for many steps).
    let spec = tiny(&[]);
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let dense = dense_eigenvalues(&ops.system, 1.0);
    let dt = 0.5 * stats(&dense, Tolerances::default(), Scheme::CentralDifference).dt_critical;
    for filter in [false, true] {
        let f = if filter { ops.filter.as_ref() } else { None };
        let g = amplification_eigenvalues(&ops.system, 1.0, dt, ops.dashpot.as_deref(), f);
        let radius = g.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max);
        let cases = [spm::run::system::CaseTerms::default()];
        let mut o = ops.clone();
        if !filter {
            o.filter = None;
        }
        let sys = spm::run::OperatorSystem::new(&o, 1.0, &cases, spec.filter.levels, Par::Seq);
        let n = 3 * o.particles;
        let mut rng = spm::core::SplitMix64::new(3);
        let u0: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
        let mut cd = spm::time::Integrator::central_difference(dt, n);
        let mut st = cd.start(&sys, u0, &vec![0.0; n]);
        let norm =
            |s: &spm::time::State| (s.u.iter().chain(&s.u_prev).map(|x| x * x).sum::<f64>()).sqrt();
        let (mut logs, steps) = (Vec::new(), 3000);
        for _ in 0..steps {
            cd.step(&sys, &mut st).unwrap();
            logs.push(norm(&st).ln());
        }
        let measured = ((logs[steps - 1] - logs[steps - 1001]) / 1000.0).exp();
        eprintln!("filter {filter}: ρ(G) = {radius}, measured growth per step {measured}");
        // The stepped state is a power iteration of G: after 2000 steps its growth is ρ(G) up
        // to the ratio of the next eigenvalue (measured agreement 4e-5 and 1e-14).
        assert!(
            (measured - radius).abs() < 1e-3 * radius,
            "filter {filter}: {measured} vs {radius}"
        );
    }
}

#[test]
fn spm_spectrum_writes_the_spectrum_and_its_summary() {
    let out = std::env::temp_dir().join(format!("spm-spectrum-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    spm::cli::run([
        "spm",
        "spectrum",
        "--no-store",
        "--set",
        "lattice.n=5",
        "--set",
        "domain.max=[2,2,2]",
        "--set",
        "loads=[]",
        "--set",
        "receivers=[]",
        "--set",
        "reference.kind=\"none\"",
        "--modes",
        "2",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    // Modes for ParaView: VTK XML PolyData with the particles and the mode's arrays.
    for i in 0..2 {
        let vtp = std::fs::read_to_string(out.join(format!("mode_{i:03}.vtp"))).unwrap();
        assert!(vtp.contains("<VTKFile type=\"PolyData\""));
        assert!(vtp.contains("NumberOfPoints=\"125\""));
        for name in ["mode_re", "mode_im", "mode_abs", "connectivity", "offsets"] {
            assert!(vtp.contains(&format!("Name=\"{name}\"")), "{name}");
        }
        assert_eq!(
            vtp.matches("<DataArray").count(),
            vtp.matches("</DataArray>").count()
        );
    }
    assert!(!out.join("mode_002.vtp").exists());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "lambda_max_abs",
        "dt_critical",
        "n_complex",
        "n_positive_real",
        "max_growth_rate",
        "n_near_zero",
        "tolerances",
    ] {
        assert!(
            json["full"].get(key).is_some(),
            "summary.json lacks full.{key}"
        );
    }
    let lanczos = json["lambda_max_abs"].as_f64().unwrap();
    let dense = json["full"]["lambda_max_abs"].as_f64().unwrap();
    assert!(((lanczos - dense) / dense).abs() < 1e-8);
    // Both critical steps are the scene's integrator's (the same Ω_crit).
    let (top, full) = (
        json["dt_critical"].as_f64().unwrap(),
        json["full"]["dt_critical"].as_f64().unwrap(),
    );
    assert!(((top - full) / full).abs() < 1e-8, "{top} vs {full}");
    assert!(json["amplification_spectral_radius"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(out.join("spectrum.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("re,im"));
    assert_eq!(csv.lines().count(), 1 + 375);
    assert!(out.join("spectrum.png").exists() && out.join("amplification.csv").exists());
}

#[test]
fn the_long_wave_limit_of_a_consistent_stencil_is_c_p_and_c_s() {
    use spm::spectra::dispersion::{
        finite_difference_stencil, paper_stencil, point, symbol, Form, DIRECTIONS,
    };
    // Navier's equation by second-order finite differences: consistent, so the Bloch
    // analysis must return c_p and c_s in the long-wave limit (error O((k dx)²): 4e-7 at
    // 10⁴ points per wavelength).
    for m in [
        spm::core::Material::new(1.0, 1.0, 1.0).unwrap(),
        spm::core::Material::new(3.0, 0.5, 2.0).unwrap(),
    ] {
        let st = finite_difference_stencil(&m);
        for (name, d) in DIRECTIONS {
            let q = point(&st, &m, &spm::core::Vec3::from(d), 1e4);
            for (w, r) in [("P", q.p_ratio), ("S1", q.s1_ratio), ("S2", q.s2_ratio)] {
                assert!((r - 1.0).abs() < 1e-6, "[{name}] {w}: {r}");
            }
        }
    }
    // The paper's interior stencil carries the constant term K0/dx² of the assembled
    // operator (the spurious foundation; `interior_lattice_sum_k0`), the difference form none.
    let m = spm::core::Material::new(1.0, 1.0, 1.0).unwrap();
    let zero = spm::core::Vec3::zeros();
    for (h, k0) in [(1.0, -0.05592264160), (1.5, -0.2239405204)] {
        let s0 = symbol(
            &paper_stencil(
                spm::scene::spec::KernelType::CubicSpline,
                h,
                &m,
                Form::Paper,
            ),
            &zero,
        );
        assert!((s0[(0, 0)] - k0).abs() < 1e-10, "h/dx {h}: {}", s0[(0, 0)]);
        let d0 = symbol(
            &paper_stencil(
                spm::scene::spec::KernelType::CubicSpline,
                h,
                &m,
                Form::Difference,
            ),
            &zero,
        );
        assert!(d0.norm() < 1e-12, "h/dx {h}: difference form S(0) = {d0}");
    }
}
