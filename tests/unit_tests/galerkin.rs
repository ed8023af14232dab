//! `formulation.variant = "galerkin"` (docs/galerkin.md): patch tests in every row class,
//! symmetry and determinism of the stiffness, the spectrum of the undamped operator, energy
//! with transmitting faces, and convergence on a manufactured solution (with the paper's
//! formulation measured on the same problem).

use spm::assembly::galerkin::{self, Rk};
use spm::assembly::patch::{galerkin_strain_forcing, patch_residuals, RowClass};
use spm::assembly::{assemble_run, assemble_scene, AssemblyParams, CubicSpline};
use spm::core::{BlockCsr, Mat3, Material, Par, Vec3};
use spm::scene::spec::{IntegratorKind, Variant};
use spm::scene::surface::FaceRect;
use spm::scene::{Face, Particles, SceneSpec};

/// Residual bound of the patch tests: |r_a| ≤ C ε ‖L‖∞ max|u| with ‖L‖∞ the largest absolute
/// row sum of L. The residual is a cancelling sum of the row's ~100–500 block products (and,
/// for constant strain, of the face terms), each of size ≤ ‖L‖∞ max|u|; measured C ≤ 2.54 over
/// the cases below, so C = 16 bounds rounding without admitting any O(h) inconsistency
/// (which would be ~1e13 times larger).
const PATCH_C: f64 = 16.0;

fn galerkin_scene(extra: &[&str]) -> SceneSpec {
    let mut o = vec!["formulation.variant=galerkin"];
    o.extend_from_slice(extra);
    super::common::scene(&o)
}

fn row_sum_norm(l: &BlockCsr) -> f64 {
    (0..l.nrows())
        .map(|a| {
            let mut s = [0.0f64; 3];
            for (_, m) in l.row(a) {
                for i in 0..3 {
                    for j in 0..3 {
                        s[i] += m[(i, j)].abs();
                    }
                }
            }
            s.into_iter().fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The worst |r_a| / (ε ‖L‖∞ max|u|) of the three patches over all rows, per class.
fn patch_constants(spec: &SceneSpec) -> Vec<(RowClass, f64, f64, f64)> {
    let (p, ops) = assemble_scene(spec, AssemblyParams::default()).unwrap();
    let m = spec.material().unwrap();
    let rk = Rk::of(spec);
    let f = galerkin_strain_forcing(&p, &CubicSpline, ops.h, rk, &m, &spec.boundary).unwrap();
    let report = patch_residuals(&p, ops.h, &ops.system, &f, &m, 2.0 * ops.h);
    let norm = row_sum_norm(&ops.system);
    let half = (p.domain.max - p.domain.min).norm() / 2.0;
    let eps = spm::assembly::patch::patch_strain();
    let sigma = m.stress(&eps);
    // Undo the report's normalisation: translation × μ/h², rotation × μ/h (|u| ≤ half the
    // diagonal), strain × |σ|/h (|u| ≤ |ε| × half the diagonal).
    let h = ops.h;
    report
        .classes
        .iter()
        .map(|c| {
            let e = f64::EPSILON * norm;
            (
                c.class,
                c.translation * (m.mu / (h * h)) / e,
                c.rotation * (m.mu / h) / (e * half),
                c.constant_strain * (sigma.norm() / h) / (e * eps.norm() * half),
            )
        })
        .collect()
}

/// The three patches (translation, rotation, constant strain) leave residuals at rounding,
/// |r_a| ≤ PATCH_C ε ‖L‖∞ max|u|, in every row class, at λ = μ = ρ = 1 and at λ = 2, μ = 0.5,
/// ρ = 3. The second material shows what the first cannot: λ and μ swapped in the stiffness,
/// or the forcing's σ taken with another material than K's, would leave O(1) strain
/// residuals; L and the forcing are both per unit volume (ρ ü = L u + f), so a ρ in one of
/// them and not in the other would leave O(1) residuals too.
#[test]
fn patch_tests_pass_to_rounding_in_every_row_class_on_regular_and_jittered_lattices() {
    // The galerkin scene's default reciprocal mass γ = 0.13 unless a case sets it.
    let unit: [&[&str]; 7] = [
        &["lattice.n=11"],
        &["lattice.n=11", "kernel.h_over_dx=1.0"],
        &["lattice.n=11", "lattice.jitter=0.1"],
        // Jitter 0.3 leaves boundary points whose 1.4 dx support holds only coplanar
        // particles (refused, see below); h = dx covers them.
        &["lattice.n=11", "lattice.jitter=0.3", "kernel.h_over_dx=1.0"],
        &[
            "lattice.n=11",
            "lattice.jitter=0.3",
            "formulation.basis=quadratic",
            "kernel.h_over_dx=1.2",
        ],
        &[
            "lattice.n=[9,11,7]",
            "domain.max=[7,5,3]",
            "formulation.subcells=3",
        ],
        // The lumped mass (the reciprocal mass multiplies residual and forcing alike; with
        // the default faces its Laplacian stops at the transmitting ones).
        &["lattice.n=11", "formulation.reciprocal_mass=0"],
    ];
    // (The Lamb reference needs λ = μ.)
    const MATERIAL: [&str; 4] = [
        "material.lambda=2",
        "material.mu=0.5",
        "material.rho=3",
        "reference.kind=none",
    ];
    let other: [&[&str]; 3] = [
        &["lattice.n=11"],
        &[
            "lattice.n=11",
            "lattice.jitter=0.1",
            "formulation.reciprocal_mass=0",
        ],
        &["lattice.n=11", "lattice.jitter=0.3", "kernel.h_over_dx=1.0"],
    ];
    let with_material = other.iter().map(|c| [*c, &MATERIAL[..]].concat());
    let mut worst = [0.0f64; 2];
    for extra in unit.iter().map(|c| c.to_vec()).chain(with_material) {
        let spec = galerkin_scene(&extra);
        let m = spec.material().unwrap();
        let rows = patch_constants(&spec);
        let classes: Vec<RowClass> = rows.iter().map(|r| r.0).collect();
        assert_eq!(
            classes,
            RowClass::ALL.to_vec(),
            "{extra:?}: every class present"
        );
        // The worst translation, rotation and constant-strain constants of the case.
        let mut case_worst = [0.0f64; 3];
        for (class, t, r, s) in rows {
            for (k, name, c) in [(0, "translation", t), (1, "rotation", r), (2, "strain", s)] {
                case_worst[k] = case_worst[k].max(c);
                assert!(
                    c <= PATCH_C,
                    "{extra:?} {class:?} {name}: |r| = {c:.2} ε‖L‖ max|u| > {PATCH_C}"
                );
            }
        }
        let i = usize::from((m.lambda, m.mu, m.rho) != (1.0, 1.0, 1.0));
        worst[i] = case_worst.into_iter().fold(worst[i], f64::max);
        eprintln!("{extra:?}: translation, rotation, strain {case_worst:.3?} ε ‖L‖∞ max|u|");
    }
    eprintln!(
        "largest patch-test residual: {:.3} (λ = μ = ρ = 1), {:.3} (λ = 2, μ = 0.5, ρ = 3) \
         ε ‖L‖∞ max|u|",
        worst[0], worst[1]
    );
}

#[test]
fn the_stiffness_is_bit_symmetric_and_identical_for_any_thread_count() {
    // The lumped mass, so that L = −V⁻¹K (the reciprocal mass multiplies it by R).
    let spec = galerkin_scene(&[
        "lattice.n=9",
        "lattice.jitter=0.2",
        "kernel.h_over_dx=0.7",
        "formulation.reciprocal_mass=0",
    ]);
    let p = spec.particles().unwrap();
    let m = spec.material().unwrap();
    let h = spec.smoothing_length(&p);
    let rk = Rk::of(&spec);
    let none = vec![false; p.len()];
    let seq = galerkin::assemble(&p, &CubicSpline, h, &m, rk, &none, Par::Seq).unwrap();
    let par = galerkin::assemble(&p, &CubicSpline, h, &m, rk, &none, Par::Rayon).unwrap();
    assert_eq!(seq.stiffness, par.stiffness);
    assert_eq!(seq.system, par.system);
    let k = &seq.stiffness;
    for a in 0..k.nrows() {
        for (b, block) in k.row(a) {
            let t = k
                .row(b)
                .find(|(c, _)| *c == a)
                .map(|(_, m)| m)
                .expect("the pattern is symmetric");
            assert_eq!(block, t.transpose(), "K[{a},{b}] = K[{b},{a}]ᵀ bit for bit");
        }
    }
    // L = −V⁻¹K: V L symmetric to the rounding of one division.
    for a in 0..k.nrows() {
        for (b, l_ab) in seq.system.row(a) {
            let l_ba = seq.system.row(b).find(|(c, _)| *c == a).unwrap().1;
            let d: Mat3 = l_ab * seq.volume[a] - l_ba.transpose() * seq.volume[b];
            assert!(d.norm() <= 4.0 * f64::EPSILON * (l_ab * seq.volume[a]).norm().max(1e-300));
        }
    }
}

#[test]
fn the_cell_volumes_and_areas_are_the_box_s_exactly() {
    let spec = galerkin_scene(&[
        "lattice.n=[6,9,7]",
        "domain.max=[3,2,5]",
        "loads=[]",
        "receivers=[]",
        "reference.kind=none",
    ]);
    let p = spec.particles().unwrap();
    let w = galerkin::weights(&p, &CubicSpline);
    let v: f64 = w.volume.iter().sum();
    let a: f64 = p
        .boundary
        .iter()
        .flat_map(|&b| {
            let idx = p.lattice_index(b);
            let cells = galerkin::Cells::of(&p, 1);
            p.facets_of(b)
                .iter()
                .map(move |f| cells.face_area(idx, f.face))
                .collect::<Vec<_>>()
        })
        .sum();
    assert!((v - 30.0).abs() <= 8.0 * f64::EPSILON * 30.0, "Σ V = {v}");
    let area = 2.0 * (3.0 * 2.0 + 2.0 * 5.0 + 3.0 * 5.0);
    assert!((a - area).abs() <= 8.0 * f64::EPSILON * area, "Σ A = {a}");
}

/// The free cube's undamped operator L with the lumped mass (γ = 0) and with the reciprocal
/// mass (γ = 0.13, the default) at 7³ and 9³: L is similar to a symmetric negative
/// semi-definite matrix, so its dense spectrum has no complex and no positive eigenvalue and
/// exactly six near zero, the rigid motions (`stats`' tolerances, 1e-8 max|λ|, against the
/// solver's rounding of ~1e-14 max|λ|), and no mode grows faster than 1e-6 √max|λ| (the
/// square root of rounding-size real parts). No spurious low modes: the lowest elastic mode is
/// double, as the continuum's (unit::free_cube; the lattice has the cube's symmetry), λ₇ = λ₈
/// to 1e-9 (rounding splits them by ≤ 2.1e-13), and λ₇ at 7³ is within 5 % of 9³'s (measured
/// 2.7 % lumped, 0.5 % reciprocal; a spurious mode would not converge).
#[test]
fn the_undamped_spectrum_is_real_non_positive_with_exactly_the_six_rigid_modes() {
    use spm::spectra::spectrum::{dense_eigenvalues, stats, Tolerances};
    // (λ₇, λ₈/λ₇ − 1, max|λ|) at n³ with reciprocal mass γ (|λ| ascending).
    let lowest = |n: usize, gamma: f64| {
        let spec = galerkin_scene(&[
            &format!("lattice.n={n}"),
            "boundary={}",
            &format!("formulation.reciprocal_mass={gamma}"),
        ]);
        assert_eq!(spec.formulation.reciprocal_mass, gamma);
        let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let v = dense_eigenvalues(&ops.system, 1.0);
        let s = stats(
            &v,
            Tolerances::default(),
            spm::run::Scheme::CentralDifference,
        );
        let case = format!("{n}³, γ = {gamma}");
        assert_eq!(s.n_complex, 0, "{case}: complex eigenvalues");
        assert_eq!(s.n_positive_real, 0, "{case}: positive eigenvalues");
        assert_eq!(s.n_near_zero, 6, "{case}: the six rigid modes and no other");
        assert!(s.max_growth_rate <= 1e-6 * s.lambda_max_abs.sqrt());
        let mut mag: Vec<f64> = v.iter().map(|z| z.0.hypot(z.1)).collect();
        mag.sort_by(f64::total_cmp);
        let split = mag[7] / mag[6] - 1.0;
        assert!(split <= 1e-9, "{case}: λ₇ = {}, λ₈ = {}", mag[6], mag[7]);
        (mag[6], split, s.lambda_max_abs)
    };
    for gamma in [0.0, 0.13] {
        let (a7, split7, max7) = lowest(7, gamma);
        let (a9, split9, max9) = lowest(9, gamma);
        eprintln!(
            "γ = {gamma}: 7³ λ₇ = {a7:.5} (λ₈/λ₇ − 1 = {split7:.1e}), max {max7:.3}; \
             9³ λ₇ = {a9:.5} ({split9:.1e}), max {max9:.3}"
        );
        assert!((a7 / a9 - 1.0).abs() < 0.05, "γ = {gamma}: {a7} vs {a9}");
    }
}

/// The energy of a galerkin run with transmitting faces, t ∈ [0, 12] at 11³: (t, E) rows.
fn energy_with_dashpots(extra: &[&str], name: &str) -> Vec<(f64, f64)> {
    // Central differences, whose energy is the invariant (generalized-α's: unit::integrator).
    let mut o = vec![
        "lattice.n=11",
        "output.energy_every=1",
        "output.plots=false",
        "time.duration=12",
        "time.integrator=central_difference",
    ];
    o.extend_from_slice(extra);
    let spec = galerkin_scene(&o);
    let out = super::common::scratch(name);
    let mut opts = spm::run::RunOptions::new(&out);
    opts.quiet = true;
    spm::run::run(&spec, &opts).unwrap();
    let text = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[3])
        })
        .collect()
}

/// E never grows once the load has stopped (t > 2), to 1e-12 of its maximum; returns the
/// maximum and the last value.
fn assert_non_increasing_after_the_load(rows: &[(f64, f64)]) -> (f64, f64) {
    let emax = rows.iter().map(|r| r.1).fold(0.0, f64::max);
    assert!(emax > 0.0);
    let after: Vec<&(f64, f64)> = rows.iter().filter(|r| r.0 > 2.0).collect();
    assert!(after.len() > 20, "{} samples after the load", after.len());
    for w in after.windows(2) {
        assert!(
            w[1].1 <= w[0].1 + 1e-12 * emax,
            "energy grows at t = {}: {} → {}",
            w[1].0,
            w[0].1,
            w[1].1
        );
    }
    (emax, after.last().unwrap().1)
}

#[test]
fn with_transmitting_faces_the_energy_never_grows_after_the_load() {
    let rows = energy_with_dashpots(&[], "galerkin_energy");
    let (emax, last) = assert_non_increasing_after_the_load(&rows);
    // And the dashpots absorb: measured E(12)/max E = 0.28 at 11³.
    eprintln!("E(12) / max E = {:.4}", last / emax);
    assert!(last < 0.5 * emax, "E(12) / max E = {}", last / emax);
}

#[test]
fn with_the_reciprocal_mass_its_energy_never_grows_after_the_load() {
    // E with the mass ρ V P⁻¹ V (energy.csv); the dashpot rows keep their lumped mass.
    let rows = energy_with_dashpots(&["formulation.reciprocal_mass=0.13"], "galerkin_energy_rm");
    assert_non_increasing_after_the_load(&rows);
    // Without dashpots it is the scheme's invariant: constant after the load to rounding
    // (measured relative spread 1.6e-14).
    let free = energy_with_dashpots(
        &["formulation.reciprocal_mass=0.13", "boundary={}"],
        "galerkin_energy_rm_free",
    );
    let spread = |rows: &[(f64, f64)]| {
        let e: Vec<f64> = rows.iter().filter(|r| r.0 > 2.2).map(|r| r.1).collect();
        let (lo, hi) = e
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        (hi - lo) / hi
    };
    assert!(spread(&free) <= 1e-12, "spread {}", spread(&free));
    // So with mirror faces, whose mass is V P_ff⁻¹ V over the components the particles have.
    let mirrored = energy_with_dashpots(
        &[
            "formulation.reciprocal_mass=0.13",
            "boundary={}",
            "boundary.x_min=symmetry",
            "boundary.y_min=antisymmetry",
        ],
        "galerkin_energy_rm_mirrored",
    );
    assert!(
        spread(&mirrored) <= 1e-12,
        "mirrored: spread {}",
        spread(&mirrored)
    );
}

#[test]
fn galerkin_refuses_what_it_does_not_implement_and_the_paper_refuses_its_options() {
    let base = spm::scene::spec::DEFAULT_SCENE_TOML;
    for (sets, key) in [
        (
            vec!["formulation.variant=galerkin", "deconvolution.method=eq38"],
            "deconvolution.method",
        ),
        (
            vec![
                "formulation.variant=galerkin",
                "formulation.volume_factor=all",
            ],
            "formulation.volume_factor",
        ),
        (
            vec!["formulation.variant=galerkin", "boundary.z_max=fixed"],
            "boundary.z_max",
        ),
        (
            vec!["formulation.variant=galerkin", "formulation.subcells=1"],
            "formulation.subcells",
        ),
        (
            vec!["formulation.variant=paper", "formulation.basis=quadratic"],
            "formulation.basis",
        ),
        (
            vec![
                "formulation.variant=paper",
                "formulation.reciprocal_mass=0.1",
            ],
            "formulation.reciprocal_mass",
        ),
        (
            vec![
                "formulation.variant=paper",
                "deconvolution.method=interpolate",
            ],
            "deconvolution.method",
        ),
    ] {
        let o: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = SceneSpec::parse_with_overrides(base, &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{sets:?}: {e}");
    }
    // A support too small for the basis is refused with the point and the particle count.
    let spec = galerkin_scene(&["lattice.n=7", "kernel.h_over_dx=0.5"]);
    let e = assemble_run(&spec, AssemblyParams::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("kernel.h_over_dx") && e.contains("moment matrix"),
        "{e}"
    );
    // Switching the variant alone switches the defaults that follow it.
    let g = galerkin_scene(&[]);
    assert_eq!(g.filter.alpha, 0.0);
    assert_eq!(g.kernel.h_over_dx, 0.65);
    assert_eq!(g.time.integrator, IntegratorKind::GeneralizedAlpha);
    assert_eq!((g.time.rho_b, g.time.safety), (Some(0.0), 0.65));
    let p = super::common::scene(&[]);
    assert_eq!((p.filter.alpha, p.kernel.h_over_dx), (0.1, 1.0));
    assert_eq!(p.formulation.variant, Variant::Paper);
    assert_eq!(p.time.integrator, IntegratorKind::CentralDifference);
    assert_eq!((p.time.rho_b, p.time.safety), (None, 0.5));
}

/// The manufactured solution u(x, t) = a(x) cos(ωt) on the free box [0,1]³, a a sum of two
/// plane waves; the body force ρü − ∇·σ and the face tractions σ(a)·n follow.
struct Manufactured {
    waves: [(Vec3, Vec3, f64); 2],
    omega: f64,
    m: Material,
}

impl Manufactured {
    fn new() -> Self {
        Self {
            waves: [
                (Vec3::new(1.0, 0.5, -0.3), Vec3::new(2.1, 1.1, 1.4), 0.3),
                (Vec3::new(-0.4, 0.8, 0.6), Vec3::new(0.8, -1.7, 2.2), 1.1),
            ],
            omega: 2.0,
            m: Material {
                lambda: 2.0,
                mu: 1.0,
                rho: 1.0,
            },
        }
    }
    fn a(&self, x: &Vec3) -> Vec3 {
        self.waves
            .iter()
            .map(|(amp, k, ph)| amp * (k.dot(x) + ph).sin())
            .sum()
    }
    fn stress(&self, x: &Vec3) -> Mat3 {
        let g: Mat3 = self
            .waves
            .iter()
            .map(|(amp, k, ph)| amp * k.transpose() * (k.dot(x) + ph).cos())
            .sum();
        self.m.stress(&((g + g.transpose()) * 0.5))
    }
    /// ρ(−ω²)a − ∇·σ(a) (the spatial factor of the body force).
    fn body(&self, x: &Vec3) -> Vec3 {
        let (l, mu) = (self.m.lambda, self.m.mu);
        let div: Vec3 = self
            .waves
            .iter()
            .map(|(amp, k, ph)| {
                -(k * ((l + mu) * amp.dot(k)) + amp * (mu * k.dot(k))) * (k.dot(x) + ph).sin()
            })
            .sum();
        -self.a(x) * (self.m.rho * self.omega * self.omega) - div
    }
}

/// ü = L u/ρ + f cos(ωt)/ρ as a [`SecondOrderSystem`] (no dashpots, no filter).
struct Forced<'a> {
    l: &'a BlockCsr,
    f: &'a [f64],
    rho: f64,
    omega: f64,
}

impl spm::time::SecondOrderSystem for Forced<'_> {
    fn dofs(&self) -> usize {
        self.f.len()
    }
    fn apply(&self, u: &[f64], out: &mut [f64]) {
        self.l.mul_vec(u, out, Par::Rayon);
        out.iter_mut().for_each(|x| *x /= self.rho);
    }
    fn add_forcing(&self, t: f64, out: &mut [f64]) {
        let c = (self.omega * t).cos() / self.rho;
        out.iter_mut().zip(self.f).for_each(|(o, f)| *o += f * c);
    }
    fn has_filter(&self) -> bool {
        false
    }
}

/// Steps ü = L u/ρ + f cos(ωt)/ρ to t = 1 with the scene's integrator: central differences
/// from the exact u⁰, u⁻¹ (`filter` applied to each new level), generalized-α from the exact
/// u⁰ and v⁰ = 0 (a⁰ from the equation; no filter), at Δt ≤ 0.5 Δt_c of central differences
/// and the scene's `time.safety` · Δt_c of generalized-α. Returns the relative L2 error of
/// the nodal values at t = 1 against a(x_I) cos ω.
fn march(
    p: &Particles,
    l: &BlockCsr,
    f: &[f64],
    filter: Option<&spm::core::ComponentOperator>,
    ms: &Manufactured,
    spec: &SceneSpec,
) -> f64 {
    let rho = ms.m.rho;
    let scheme = spm::run::scheme_of(spec);
    let crit =
        spm::spectra::critical::critical_step(l, rho, 1e-4, 400, Par::Rayon).for_scheme(scheme);
    let exact = |t: f64| -> Vec<f64> {
        p.positions
            .iter()
            .flat_map(|x| {
                let a = ms.a(x) * (ms.omega * t).cos();
                [a.x, a.y, a.z]
            })
            .collect()
    };
    let rel = |u: &[f64]| {
        let e = exact(1.0);
        let num: f64 = u.iter().zip(&e).map(|(a, b)| (a - b) * (a - b)).sum();
        let den: f64 = e.iter().map(|b| b * b).sum();
        (num / den).sqrt()
    };
    if scheme != spm::time::Scheme::CentralDifference {
        assert!(filter.is_none(), "generalized-α runs without the filter");
        let steps = (1.0 / (spec.time.safety * crit.dt_critical)).ceil() as usize;
        let dt = 1.0 / steps as f64;
        let sys = Forced {
            l,
            f,
            rho,
            omega: ms.omega,
        };
        let mut it = spm::time::Integrator::new(scheme, dt, f.len());
        let mut s = it.start(&sys, exact(0.0), &vec![0.0; f.len()]);
        for _ in 0..steps {
            it.step(&sys, &mut s).unwrap();
        }
        return rel(&s.u);
    }
    let steps = (1.0 / (0.5 * crit.dt_critical)).ceil() as usize;
    let dt = 1.0 / steps as f64;
    let mut prev = exact(-dt);
    let mut u = exact(0.0);
    let mut lu = vec![0.0; u.len()];
    let mut tmp = vec![0.0; u.len()];
    for n in 0..steps {
        let t = n as f64 * dt;
        l.mul_vec(&u, &mut lu, Par::Rayon);
        let c = (ms.omega * t).cos();
        for i in 0..u.len() {
            let next = 2.0 * u[i] - prev[i] + dt * dt * (lu[i] + f[i] * c) / rho;
            prev[i] = u[i];
            u[i] = next;
        }
        if let Some(phi) = filter {
            phi.mul_vec3(&u, &mut tmp, Par::Rayon);
            u.copy_from_slice(&tmp);
        }
    }
    rel(&u)
}

fn manufactured_error(variant: Variant, n: usize, extra: &[&str]) -> f64 {
    let ms = Manufactured::new();
    let mut sets = vec![
        format!("formulation.variant={}", variant.name()),
        format!("lattice.n={n}"),
        "domain.max=[1,1,1]".into(),
        "boundary={}".into(),
        "material={ lambda = 2.0, mu = 1.0, rho = 1.0 }".into(),
        "loads=[]".into(),
        "receivers=[]".into(),
        "reference.kind=none".into(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let spec =
        SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &sets).unwrap();
    let (p, ops) = assemble_scene(&spec, AssemblyParams::default()).unwrap();
    let mut f: Vec<f64> = p
        .positions
        .iter()
        .flat_map(|x| {
            let b = ms.body(x);
            [b.x, b.y, b.z]
        })
        .collect();
    match variant {
        Variant::Galerkin => {
            let rk = Rk::of(&spec);
            for face in Face::ALL {
                // The unit cube: every face's tangential range is [0, 1]².
                let rect = FaceRect {
                    u: [0.0, 1.0],
                    v: [0.0, 1.0],
                };
                let n = face.normal();
                let t = |x: &Vec3| ms.stress(x) * n;
                let y = galerkin::traction_forcing(&p, &CubicSpline, ops.h, face, &rect, &t, rk)
                    .unwrap();
                for (a, b) in f.iter_mut().zip(&y) {
                    *a += b;
                }
            }
            // ü = R (L u + f): the stored system is R L, the forcing takes R here (as in a
            // run); R = I with the lumped mass.
            let free = galerkin::transmitting_points(&p, &spec.boundary);
            f = galerkin::Reciprocal::new(&p, spec.formulation.reciprocal_mass, &free).apply(&f);
        }
        _ => {
            // The paper's trace B of the per-point tractions Σ_f s_f σ(x_b) n_f.
            let t: Vec<f64> = p
                .boundary
                .iter()
                .zip(&p.facets)
                .flat_map(|(&b, fs)| {
                    let s = ms.stress(&p.positions[b]);
                    let t: Vec3 = fs.iter().map(|f| s * f.normal * f.share).sum();
                    [t.x, t.y, t.z]
                })
                .collect();
            let mut bt = vec![0.0; f.len()];
            ops.traction.mul_vec3(&t, &mut bt, Par::Seq);
            for (a, b) in f.iter_mut().zip(&bt) {
                *a += b;
            }
        }
    }
    march(&p, &ops.system, &f, ops.filter.as_ref(), &ms, &spec)
}

#[test]
fn manufactured_solution_converges_for_galerkin_and_not_for_the_paper() {
    let ns = [7, 11, 15];
    let dx = |n: usize| 1.0 / (n - 1) as f64;
    let order = |e: &[f64], i: usize| (e[i] / e[i + 1]).ln() / (dx(ns[i]) / dx(ns[i + 1])).ln();
    let g: Vec<f64> = ns
        .iter()
        .map(|&n| manufactured_error(Variant::Galerkin, n, &[]))
        .collect();
    let gl: Vec<f64> = ns
        .iter()
        .map(|&n| manufactured_error(Variant::Galerkin, n, &["formulation.reciprocal_mass=0"]))
        .collect();
    let gc: Vec<f64> = ns
        .iter()
        .map(|&n| {
            manufactured_error(
                Variant::Galerkin,
                n,
                &["time.integrator=\"central_difference\""],
            )
        })
        .collect();
    let p: Vec<f64> = ns
        .iter()
        .map(|&n| manufactured_error(Variant::Paper, n, &[]))
        .collect();
    eprintln!(
        "manufactured, relative L2 at t = 1: galerkin {g:.3?} (orders {:.2}, {:.2}); galerkin \
         lumped mass {gl:.3?} (orders {:.2}, {:.2}); galerkin central differences {gc:.3?} \
         (orders {:.2}, {:.2}); paper (alpha 0.1) {p:.3?} (orders {:.2}, {:.2})",
        order(&g, 0),
        order(&g, 1),
        order(&gl, 0),
        order(&gl, 1),
        order(&gc, 0),
        order(&gc, 1),
        order(&p, 0),
        order(&p, 1)
    );
    for (name, e) in [
        ("galerkin", &g),
        ("galerkin lumped", &gl),
        ("galerkin central differences", &gc),
    ] {
        for i in 0..2 {
            assert!(order(e, i) >= 1.5, "{name} order {} on {ns:?}", order(e, i));
        }
        // Measured (h/dx 0.65) 0.189, 0.068, 0.035 (orders 1.99, 2.00) with the defaults
        // (reciprocal mass, generalized-α), 0.207, 0.074, 0.038 (orders 2.00, 2.00) with the
        // lumped mass, 0.200, 0.071, 0.036 (orders 2.02, 2.01) with central differences.
        assert!(e[2] < 0.05, "{name} error at 15³: {}", e[2]);
    }
    // The paper's formulation, with its filter, does not converge on this problem: its
    // error at 15³ is not below half of its error at 7³ (measured, docs/galerkin.md).
    assert!(p[2] > 0.5 * p[0], "paper: {p:?}");
    assert!(p[2] > 10.0 * g[2], "paper {} vs galerkin {}", p[2], g[2]);
}

/// Phase speed of a P wave along a lattice axis, from one interior row of a 21³ lattice:
/// √((L u)_a / (−c_p² k² u_a)) for u = cos(k x − k x_a) e_x. Long waves travel at c_p;
/// the table (printed with `--nocapture`) is the dispersion quoted in docs/galerkin.md.
#[test]
fn galerkin_long_waves_travel_at_c_p_and_the_axis_dispersion_is_as_documented() {
    let spec = galerkin_scene(&[
        "lattice.n=21",
        "loads=[]",
        "receivers=[]",
        "reference.kind=none",
        "boundary={}",
    ]);
    let p = spec.particles().unwrap();
    let m = spec.material().unwrap();
    let cp2 = m.c_p() * m.c_p();
    let mut table = String::new();
    for (basis, hdx, gamma) in [
        ("linear", 0.6, 0.0),
        ("linear", 0.65, 0.13),
        ("linear", 0.7, 0.0),
        ("linear", 0.7, 0.13),
        ("linear", 1.0, 0.0),
        ("quadratic", 1.2, 0.0),
    ] {
        let s = galerkin_scene(&[
            "lattice.n=21",
            "loads=[]",
            "receivers=[]",
            "reference.kind=none",
            &format!("formulation.basis={basis}"),
            &format!("kernel.h_over_dx={hdx}"),
            &format!("formulation.reciprocal_mass={gamma}"),
        ]);
        let h = s.smoothing_length(&p);
        let none = vec![false; p.len()];
        let g = galerkin::assemble(&p, &CubicSpline, h, &m, Rk::of(&s), &none, Par::Rayon).unwrap();
        let c = p.len() / 2;
        let mut line = format!("{basis} h/dx {hdx} reciprocal mass {gamma}:");
        let mut r = Vec::new();
        // (k dx = 2.0 and 2.5, 3.1 and 2.5 points per wavelength, are printed for
        // docs/galerkin.md's resolution floor; only the first two are asserted.)
        for kdx in [0.2, 0.4, 0.8, 1.2, std::f64::consts::FRAC_PI_2, 2.0, 2.5] {
            let k = kdx / p.dx();
            let u: Vec<f64> = p
                .positions
                .iter()
                .flat_map(|x| [(k * (x[0] - p.positions[c][0])).cos(), 0.0, 0.0])
                .collect();
            let mut y = vec![0.0; u.len()];
            g.system.mul_vec(&u, &mut y, Par::Seq);
            let ratio = (-y[3 * c] / (cp2 * k * k)).sqrt();
            line += &format!(" {:.1} ppw {ratio:.4}", 2.0 * std::f64::consts::PI / kdx);
            r.push(ratio);
        }
        // Consistency: within 1 % of c_p at 31 points per wavelength, and the error falls
        // like (k dx)^p with p ≥ 2 (halving k dx divides it by at least 3.5). The lumped
        // mass is slow; at h/dx 0.7 the reciprocal mass cancels the leading lag (measured
        // +1.8e-5 at 31 and −2.7e-3 at 7.9 points per wavelength), at 0.65 it over-corrects
        // it slightly (+5e-4 at 31, +5.4e-3 at 7.9).
        let e: Vec<f64> = r.iter().map(|x| (1.0 - x).abs()).collect();
        assert!(e[0] < 0.01, "{basis} {hdx}: {r:?}");
        assert!(gamma > 0.0 || r[0] < 1.0, "{basis} {hdx}: {r:?}");
        assert!(e[1] / e[0] > 3.5, "{basis} {hdx}: {r:?}");
        table += &line;
        table += "\n";
    }
    eprintln!("{table}");
}
