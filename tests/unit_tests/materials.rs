//! Heterogeneous media (`[[materials]]`): the cell averages of a cut cell, a region equal to
//! the background changing nothing, K symmetric and rigid motions in its null space with a
//! layer, the store key, and the refusals of bad regions.

use spm::assembly::galerkin::{self, Rk};
use spm::assembly::CubicSpline;
use spm::core::{Material, Par};
use spm::scene::spec::{MaterialField, RegionSpec, DEFAULT_SCENE_TOML};
use spm::scene::SceneSpec;

const LAYER: &str =
    r#"materials=[{region={type="layer",z_min=0.0,z_max=2.5},material={c_p=2.0,c_s=1.0,rho=0.8}}]"#;

fn galerkin(extra: &[&str]) -> SceneSpec {
    let mut o = vec![
        "formulation.variant=galerkin".to_string(),
        "lattice.n=9".to_string(),
        "reference.kind=none".to_string(),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap()
}

/// A cell cut in half by a layer interface (on a sample plane): the harmonic means of λ and
/// μ and the arithmetic mean of ρ; a cell inside one material: that material, bit for bit;
/// λ of both signs: the bulk modulus's harmonic mean.
#[test]
fn a_cut_cell_takes_harmonic_moduli_and_the_mean_density() {
    let a = Material::new(2.0, 1.0, 1.0).unwrap();
    let b = Material::new(6.0, 3.0, 2.0).unwrap();
    let field = MaterialField {
        background: a,
        model: None,
        extrude: None,
        regions: vec![(
            RegionSpec::Layer {
                z_min: 0.5,
                z_max: 10.0,
            },
            b,
        )],
    };
    let m = field.cell_average([0.0; 3], [1.0; 3]);
    assert!(
        (m.mu - 2.0 / (1.0 / 1.0 + 1.0 / 3.0)).abs() < 1e-15,
        "{m:?}"
    );
    assert!(
        (m.lambda - 2.0 / (1.0 / 2.0 + 1.0 / 6.0)).abs() < 1e-15,
        "{m:?}"
    );
    assert!((m.rho - 1.5).abs() < 1e-15, "{m:?}");
    assert_eq!(field.cell_average([0.0, 0.0, 0.6], [1.0, 1.0, 1.6]), b);
    assert_eq!(field.cell_average([0.0, 0.0, -0.6], [1.0, 1.0, 0.4]), a);
    let negative = Material::new(-0.5, 1.0, 1.0).unwrap();
    let field = MaterialField {
        background: negative,
        model: None,
        extrude: None,
        regions: vec![(
            RegionSpec::Layer {
                z_min: 0.5,
                z_max: 10.0,
            },
            b,
        )],
    };
    let m = field.cell_average([0.0; 3], [1.0; 3]);
    let kappa = 2.0 / (1.0 / (-0.5 + 2.0 / 3.0) + 1.0 / (6.0 + 2.0));
    assert!((m.lambda + 2.0 * m.mu / 3.0 - kappa).abs() < 1e-14, "{m:?}");
}

/// A region with the background's own material changes neither L nor a run's receivers
/// (ρ = 1: L = −(ρV)⁻¹K is −V⁻¹K bit for bit).
#[test]
fn a_region_of_the_background_material_changes_nothing() {
    let same = r#"materials=[{region={type="box",min=[1,1,1],max=[4,4,4]},material={lambda=1,mu=1,rho=1}}]"#;
    // The lumped mass in both (the default with [[materials]]).
    let lumped = "formulation.reciprocal_mass=0";
    let (plain, with) = (galerkin(&[lumped]), galerkin(&[same, lumped]));
    let (_, a) = spm::assembly::assemble_scene(&plain, Default::default()).unwrap();
    let (_, b) = spm::assembly::assemble_scene(&with, Default::default()).unwrap();
    assert_eq!(a.system, b.system);
    assert_eq!(a.stiffness, b.stiffness);
    assert_ne!(
        spm::store::key_of(&plain).unwrap(),
        spm::store::key_of(&with).unwrap()
    );
}

/// With a soft layer cutting sub-cells (its interface off the lattice planes): K bit-symmetric,
/// rigid translations in the null space of L to rounding, and L's rows scaled by 1/(ρ_I V_I).
#[test]
fn a_layered_stiffness_is_symmetric_and_free_of_rigid_forces() {
    let spec = galerkin(&[LAYER, "formulation.reciprocal_mass=0"]);
    let p = spec.particles().unwrap();
    let h = spec.smoothing_length(&p);
    let field = spec.material_field().unwrap();
    let rk = Rk::of(&spec);
    let none = vec![false; p.len()];
    let g = galerkin::assemble_in(&p, &CubicSpline, h, &field, rk, &none, Par::Rayon).unwrap();
    let seq = galerkin::assemble_in(&p, &CubicSpline, h, &field, rk, &none, Par::Seq).unwrap();
    assert_eq!(g.system, seq.system, "any thread count, the same bits");
    let k = &g.stiffness;
    let rho = galerkin::cell_densities(&p, &field).unwrap();
    let mut norm: f64 = 0.0;
    for a in 0..k.nrows() {
        let mut row_sum = [0.0f64; 3];
        for (b, block) in k.row(a) {
            let t = k.row(b).find(|(c, _)| *c == a).unwrap().1;
            assert_eq!(block, t.transpose(), "K[{a},{b}]");
            for i in 0..3 {
                for j in 0..3 {
                    row_sum[i] += block[(i, j)] * [1.0, -2.0, 0.5][j];
                }
            }
            norm = norm.max(block.norm());
        }
        let l: f64 = g.system.row(a).map(|(_, m)| m.norm()).fold(0.0, f64::max);
        let kk: f64 = k.row(a).map(|(_, m)| m.norm()).fold(0.0, f64::max);
        assert!(
            (l * rho[a] * g.volume[a] / kk - 1.0).abs() < 1e-12,
            "row {a}"
        );
        assert!(
            row_sum.iter().all(|s| s.abs() < 1e-11 * norm.max(1.0)),
            "row {a}: {row_sum:?}"
        );
    }
    assert!(rho.contains(&0.8) && rho.contains(&1.0));
    assert!(rho.iter().any(|&r| r > 0.8 && r < 1.0), "a cut cell");
}

/// The refusals: the paper's formulation, an analytic reference, a region outside the box,
/// an empty layer, a bad material at its own key.
#[test]
fn bad_material_regions_are_refused_with_their_key() {
    let base = |extra: &[&str]| {
        let mut o = vec!["formulation.variant=galerkin".to_string()];
        o.extend(extra.iter().map(|s| s.to_string()));
        SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o)
            .unwrap_err()
            .to_string()
    };
    let e = base(&[LAYER, "formulation.variant=paper", "reference.kind=none"]);
    assert!(e.starts_with("materials = "), "{e}");
    let e = base(&[LAYER]);
    assert!(e.starts_with("reference.kind = "), "{e}");
    let e = base(&[
        r#"materials=[{region={type="sphere",centre=[20,3,3],radius=1},material={lambda=1,mu=1,rho=1}}]"#,
        "reference.kind=none",
    ]);
    assert!(e.starts_with("materials[0].region = "), "{e}");
    let e = base(&[
        r#"materials=[{region={type="layer",z_min=2,z_max=1},material={lambda=1,mu=1,rho=1}}]"#,
        "reference.kind=none",
    ]);
    assert!(e.starts_with("materials[0].region.z_max = "), "{e}");
    let e = base(&[
        r#"materials=[{region={type="layer",z_min=0,z_max=1},material={c_p=1,c_s=1,rho=1}}]"#,
        "reference.kind=none",
    ]);
    assert!(e.starts_with("materials[0].material.c_p = "), "{e}");
}

/// A layered run steps to the end; its pre-run report counts points per wavelength with the
/// slowest shear speed, and a fast layer shortens the critical step (it is L's, with ρ_I in
/// its rows).
#[test]
fn a_layered_run_reports_the_slowest_shear_speed_and_the_fastest_step() {
    let run = |extra: &[&str], name: &str| {
        let spec = galerkin(extra);
        super::common::run_quiet(&spec, name).0
    };
    let slow = r#"materials=[{region={type="layer",z_min=0.0,z_max=2.5},material={c_p=1.0,c_s=0.5,rho=1.0}}]"#;
    let fast = r#"materials=[{region={type="layer",z_min=0.0,z_max=2.5},material={c_p=3.5,c_s=2.0,rho=1.0}}]"#;
    let h = run(&[], "layered_homogeneous");
    let s = run(&[slow], "layered_slow");
    let f = run(&[fast], "layered_fast");
    for r in [&h, &s, &f] {
        assert_eq!(r.status, "completed");
    }
    let ppw = |r: &spm::run::Summary| r.pre_run.points_per_s_wavelength.unwrap();
    assert!(
        (ppw(&s) / ppw(&h) - 0.5).abs() < 1e-12,
        "{} vs {}",
        ppw(&s),
        ppw(&h)
    );
    let ratio = f.pre_run.dt_critical / h.pre_run.dt_critical;
    assert!(
        ratio < 0.75 && ratio > 0.35,
        "Δt_c ratio {ratio} (c_p ratio {})",
        3f64.sqrt() / 3.5
    );
}

/// The incident displacement pulse of a unit normal traction with the paper's triangle on
/// the free face of medium 1: u = F(t − z/c₁)/(ρ₁c₁), F the triangle's integral.
struct TrianglePulse {
    amplitude: f64,
}

impl spm::analytic::SourceTime for TrianglePulse {
    fn value(&self, t: f64) -> f64 {
        self.amplitude
            * if t <= 0.0 {
                0.0
            } else if t < 1.0 {
                0.5 * t * t
            } else if t < 2.0 {
                1.0 - 0.5 * (2.0 - t).powi(2)
            } else {
                1.0
            }
    }
    fn derivative(&self, t: f64) -> f64 {
        self.amplitude
            * (if t <= 0.0 || t >= 2.0 {
                0.0
            } else {
                1.0 - (t - 1.0).abs()
            })
    }
    fn second_derivative(&self, t: f64) -> f64 {
        self.amplitude
            * (if t <= 0.0 || t >= 2.0 {
                0.0
            } else if t < 1.0 {
                1.0
            } else {
                -1.0
            })
    }
    fn support_start(&self) -> f64 {
        0.0
    }
    fn settle_time(&self) -> f64 {
        2.0
    }
    fn time_scale(&self) -> f64 {
        0.1
    }
}

/// A plane P pulse at normal incidence on a welded interface (the free face loaded whole, a
/// box wide enough that its side faces are heard only after the windows below): the
/// reflected and transmitted pulses against the exact column (spm_analytic::layered), their
/// peak ratios against R = (Z₁ − Z₂)/(Z₁ + Z₂) and T = 2Z₁/(Z₁ + Z₂).
#[test]
fn a_plane_p_pulse_reflects_and_transmits_at_a_layer_interface() {
    use spm::analytic::layered::{reflection, transmission, Column, Layer};
    let text = r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [16.0, 16.0, 10.0]
[lattice]
n = [33, 33, 21]
[kernel]
type = "cubic_spline"
[material]
lambda = 1.0
mu = 1.0
rho = 1.0
[[materials]]
region = { type = "layer", z_min = 4.0, z_max = 11.0 }
material = { c_p = 3.0, c_s = 1.5, rho = 2.0 }
[boundary]
x_min = "transmitting"
x_max = "transmitting"
y_min = "transmitting"
y_max = "transmitting"
z_min = "free"
z_max = "transmitting"
[formulation]
variant = "galerkin"
[[loads]]
type = "traction"
face = "z_min"
min = [0.0, 0.0, 0.0]
max = [16.0, 16.0, 0.0]
traction = [0.0, 0.0, 1.0]
time = { type = "triangle", peak_time = 1.0 }
[[receivers]]
name = "above"
position = [8.0, 8.0, 2.0]
[[receivers]]
name = "below"
position = [8.0, 8.0, 6.0]
[time]
duration = 5.0
"#;
    let spec = SceneSpec::parse(text).unwrap();
    let (_, dir) = super::common::run_quiet(&spec, "layered_column");
    let c1 = 3f64.sqrt();
    let (z1, z2) = (c1, 2.0 * 3.0);
    let column = Column::two_media(
        Layer::new(1.0, c1).unwrap(),
        Layer::new(2.0, 3.0).unwrap(),
        4.0,
    )
    .unwrap();
    let pulse = TrianglePulse {
        amplitude: 1.0 / z1,
    };
    let trace = |name: &str| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(dir.join(format!("receivers/{name}.csv"))).unwrap();
        text.lines()
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                (v[0], v[6])
            })
            .collect()
    };
    let peak = |rows: &[(f64, f64)], lo: f64, hi: f64, sign: f64| {
        rows.iter()
            .filter(|(t, _)| *t >= lo && *t <= hi)
            .map(|(_, v)| sign * v)
            .fold(f64::NEG_INFINITY, f64::max)
            * sign
    };
    let (above, below) = (trace("above"), trace("below"));
    let exact_r = reflection(z1, z2);
    let exact_t = transmission(z1, z2);
    // Incident at z = 2 peaks at 2/c₁ + 1; reflected at 6/c₁ + 1; transmitted at z = 6 at
    // 4/c₁ + 2/3 + 1.
    let incident = peak(&above, 1.0, 3.3, 1.0);
    let reflected = peak(&above, 3.6, 4.7, -1.0);
    let transmitted = peak(&below, 3.0, 5.0, 1.0);
    let r = reflected / incident;
    let t = transmitted / incident;
    // The misfit of each whole trace against the exact column, over its window.
    let misfit = |rows: &[(f64, f64)], z: f64, end: f64| {
        let (mut num, mut den) = (0.0, 0.0);
        for (t, v) in rows.iter().filter(|(t, _)| *t <= end) {
            let e = column.velocity(&pulse, z, *t);
            num += (v - e).powi(2);
            den += e * e;
        }
        (num / den).sqrt()
    };
    let (ma, mb) = (misfit(&above, 2.0, 4.7), misfit(&below, 6.0, 5.0));
    println!(
        "layered column: incident peak {incident:.4} (exact {:.4}), R {r:.4} (exact {exact_r:.4}), \
         T {t:.4} (exact {exact_t:.4}); rel. L2 above {ma:.4}, below {mb:.4}",
        1.0 / z1
    );
    // Measured: R −0.5514 (exact −0.5520), T 0.4368 (0.4480), misfits 0.058 / 0.058 (T was
    // 0.4372 with Δt from power iteration's estimate of Δt_c, from below; Lanczos' upper
    // bound makes Δt 0.2 % smaller and the time step's phase error, which offset a little of
    // the lattice's, smaller with it). At 7
    // points per P wavelength the triangle's kinks disperse (the incident peak is 9 % low),
    // which the ratios of peaks mostly cancel (T least: its pulse crossed 2 more units of
    // medium 1 than the incident peak it is divided by); the interface is smeared over one
    // cell. 2.5 % on R and 3 % on T (its error is 2.5 % at this resolution, from the
    // dispersion above, and moves with Δt) and 8 % on the traces hold that with room for
    // rounding, not for a wrong impedance (Z₂ off by 10 % moves R by 6 % and T by 7 %).
    assert!(
        (r - exact_r).abs() < 0.025 * exact_r.abs(),
        "R {r} vs {exact_r}"
    );
    assert!((t - exact_t).abs() < 0.03 * exact_t, "T {t} vs {exact_t}");
    assert!(ma < 0.08 && mb < 0.08, "misfits {ma} {mb}");
}

/// With a dense, stiff layer the undamped L (free faces) is real and non-positive with
/// exactly the six rigid modes, for the lumped and the reciprocal mass: the density enters
/// as ρ^{-1/2} R ρ^{-1/2} (with R ρ⁻¹ instead, measured at 9³: 224 complex eigenvalues and a
/// growth rate of 0.06).
#[test]
fn a_layered_spectrum_is_real_for_both_masses() {
    use spm::spectra::spectrum::{dense_eigenvalues, stats, Tolerances};
    let dense = r#"materials=[{region={type="layer",z_min=2.2,z_max=99},material={c_p=4.0,c_s=2.0,rho=5.0}}]"#;
    for gamma in ["0", "0.13"] {
        let spec = galerkin(&[
            dense,
            "lattice.n=7",
            "boundary={}",
            &format!("formulation.reciprocal_mass={gamma}"),
        ]);
        let (_, ops) = spm::assembly::assemble_run(&spec, Default::default()).unwrap();
        let v = dense_eigenvalues(&ops.system, spec.operator_density().unwrap());
        let s = stats(
            &v,
            Tolerances::default(),
            spm::run::Scheme::CentralDifference,
        );
        assert_eq!(s.n_complex, 0, "γ = {gamma}: complex eigenvalues");
        assert_eq!(s.n_positive_real, 0, "γ = {gamma}: positive eigenvalues");
        assert_eq!(
            s.n_near_zero, 6,
            "γ = {gamma}: the six rigid modes and no other"
        );
        assert!(s.max_growth_rate <= 1e-6 * s.lambda_max_abs.sqrt());
    }
}

/// With free faces and central differences, a layered body's discrete energy (its mass
/// ρ^{1/2} V P⁻¹ V ρ^{1/2}) is constant after the load ends, to rounding (measured 1.7e-14
/// relative at 9³ with the reciprocal mass).
#[test]
fn a_layered_body_conserves_its_energy() {
    let dense = r#"materials=[{region={type="layer",z_min=2.2,z_max=99},material={c_p=4.0,c_s=2.0,rho=5.0}}]"#;
    let spec = galerkin(&[
        dense,
        "boundary={}",
        "output.energy_every=1",
        "time.integrator=central_difference",
    ]);
    assert!(spec.formulation.reciprocal_mass > 0.0);
    let (_, dir) = super::common::run_quiet(&spec, "layered_energy");
    let text = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    let after: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[0] > 2.2)
        .map(|r| r[3])
        .collect();
    let (lo, hi) = after
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
    assert!(after.len() > 50 && hi > 0.0);
    assert!(
        (hi - lo) / hi < 1e-12,
        "energy drifts by {:e}",
        (hi - lo) / hi
    );
}
