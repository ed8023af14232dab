//! The absorbing layers (`boundary.* = "absorbing"`, `[absorbing]`): the lattice padded
//! outside the scene's box with the region's particles where they were, the damping profile
//! of spm_scene's `AbsorbingSection` against its closed form, the refusals, the stability of
//! both formulations and both integrators with a layer (spectra), and the Lamb scene's
//! late-time residual with the default layers.

use super::common::{read_csv, relative_difference};
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm::spectra::spectrum::{
    alpha_amplification_eigenvalues, amplification_eigenvalues, damped_eigenvalues,
    dense_eigenvalues,
};

fn scene(overrides: &[&str]) -> Result<SceneSpec, String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).map_err(|e| e.to_string())
}

#[test]
fn a_layer_pads_the_box_outside_and_keeps_the_region_s_particles() {
    let spec = scene(&[
        "lattice.n=7",
        "boundary.x_max=\"absorbing\"",
        "boundary.z_max=\"absorbing\"",
        "absorbing.width=3",
    ])
    .unwrap();
    let bare = spec.without_layers();
    let dx = 7.0 / 6.0;
    let region = spec.region().unwrap();
    let domain = spec.domain().unwrap();
    assert_eq!(
        region,
        bare.domain().unwrap(),
        "the region is the scene's box"
    );
    let expect_max = [7.0 + 3.0 * dx, 7.0, 7.0 + 3.0 * dx];
    for k in 0..3 {
        assert_eq!(domain.min[k], 0.0);
        assert!((domain.max[k] - expect_max[k]).abs() <= 1e-12, "axis {k}");
    }
    assert_eq!(spec.layer_widths().unwrap(), [[0, 3], [0, 0], [0, 3]]);
    let (dims, spacing, _) = spec.lattice_geometry().unwrap();
    assert_eq!(dims, [10, 7, 10]);
    assert!(spacing.iter().all(|s| (s - dx).abs() <= 1e-12));
    // Every particle of the scene without layers is a particle of the padded lattice, at
    // the same position (to rounding).
    let p = spec.particles().unwrap();
    let q = bare.particles().unwrap();
    for (a, x) in q.positions.iter().enumerate() {
        let i = q.lattice_index(a);
        let b = i[0] + dims[0] * (i[1] + dims[1] * i[2]);
        assert!((p.positions[b] - x).norm() <= 1e-12, "particle {a}");
    }
    // The damping: zero in the box, d_max ξ² outside, d_max = 3 c_p ln(1/R) / (3 dx), R the
    // default reflection 0.1.
    let d = spec.layer_damping(&p).unwrap().unwrap();
    let c_p = spec.material().unwrap().c_p();
    let d_max = 3.0 * c_p * (10f64).ln() / (3.0 * dx);
    for (a, x) in p.positions.iter().enumerate() {
        let xi = |k: usize| ((x[k] - 7.0) / (3.0 * dx)).max(0.0);
        let expect = d_max * (xi(0).powi(2) + xi(2).powi(2));
        assert!(
            (d[a] - expect).abs() <= 1e-9 * d_max,
            "particle {a} at {x:?}: d = {} against {expect}",
            d[a]
        );
    }
    assert!(bare.layer_damping(&q).unwrap().is_none());
    // A thickness is rounded up to whole spacings.
    let t = scene(&[
        "lattice.n=7",
        "boundary.x_min=\"absorbing\"",
        "absorbing.thickness=2.5",
    ])
    .unwrap();
    assert_eq!(t.layer_widths().unwrap(), [[3, 0], [0, 0], [0, 0]]);
}

#[test]
fn bad_absorbing_settings_are_refused_with_their_key() {
    for (o, key) in [
        (vec!["absorbing.width=4"], "absorbing"),
        (
            vec!["boundary.x_max=\"absorbing\"", "absorbing.width=0"],
            "absorbing.width",
        ),
        (
            vec![
                "boundary.x_max=\"absorbing\"",
                "absorbing.width=3",
                "absorbing.thickness=1.0",
            ],
            "absorbing",
        ),
        (
            vec!["boundary.x_max=\"absorbing\"", "absorbing.reflection=1"],
            "absorbing.reflection",
        ),
        (
            vec!["boundary.x_max=\"absorbing\"", "absorbing.power=0"],
            "absorbing.power",
        ),
        (
            vec!["boundary.x_max=\"absorbing\"", "absorbing.thickness=-1"],
            "absorbing.thickness",
        ),
    ] {
        let e = scene(&o).unwrap_err();
        assert!(e.starts_with(&format!("{key} ")), "{o:?}: {e}");
    }
    // A receiver in the layer is outside the scene's box.
    let e = scene(&[
        "boundary.x_max=\"absorbing\"",
        "receivers=[{name=\"r\", position=[7.5, 3.5, 0.0]}]",
    ])
    .unwrap_err();
    assert!(e.contains("receivers[0].position[0]"), "{e}");
}

/// A small galerkin or paper scene with a layer of 2 spacings outside x_max and z_max.
fn layered(variant: &str) -> SceneSpec {
    scene(&[
        &format!("formulation.variant=\"{variant}\""),
        "lattice.n=4",
        "domain.max=[3,3,3]",
        "boundary.x_max=\"absorbing\"",
        "boundary.z_max=\"absorbing\"",
        "absorbing.width=2",
        "loads=[]",
        "receivers=[]",
        "reference.kind=\"none\"",
    ])
    .unwrap()
}

/// With the layer (and its dashpots) on: galerkin's damped semi-discrete system has no
/// growing mode (Re s ≤ 0; the paper's non-symmetric L has growing modes of its own, with or
/// without layers), and one step of either integrator (central differences with the
/// paper's filter) has spectral radius ≤ 1 at 0.95 of its critical step.
#[test]
fn with_a_layer_no_mode_grows_for_either_formulation_or_integrator() {
    for variant in ["galerkin", "paper"] {
        let spec = layered(variant);
        let (_, ops) = spm::assembly::assemble_scene(&spec, Default::default()).unwrap();
        let rho = spec.material().unwrap().rho;
        let c = ops.dashpot.as_deref().expect("a layer damps");
        let layer = spec
            .layer_damping(&spec.particles().unwrap())
            .unwrap()
            .unwrap();
        assert!(layer.iter().filter(|&&d| d > 0.0).count() > 0);
        let s = damped_eigenvalues(&ops.system, rho, Some(c));
        let scale = s.iter().fold(0.0f64, |m, z| m.max(z.0.hypot(z.1)));
        let growth = s.iter().fold(f64::NEG_INFINITY, |m, z| m.max(z.0));
        let bare_spec = spec.without_layers();
        let (_, bare) = spm::assembly::assemble_scene(&bare_spec, Default::default()).unwrap();
        let bare_growth = damped_eigenvalues(&bare.system, rho, bare.dashpot.as_deref())
            .iter()
            .fold(f64::NEG_INFINITY, |m, z| m.max(z.0));
        let undamped = damped_eigenvalues(&ops.system, rho, None)
            .iter()
            .fold(f64::NEG_INFINITY, |m, z| m.max(z.0));
        eprintln!(
            "{variant}: max Re s = {growth:e} (|s| up to {scale:e}); without the layer's \
             damping {undamped:e}; the scene without layers {bare_growth:e}"
        );
        if variant == "galerkin" {
            assert!(
                growth <= 1e-9 * scale,
                "{variant}: a mode grows, Re s = {growth}"
            );
        }
        // (The paper's non-symmetric L has growing modes of its own, with or without
        // layers, Re s ≈ 0.05 here: its filter is what keeps its steps stable, below.)
        let lambda = dense_eigenvalues(&ops.system, rho)
            .iter()
            .map(|z| z.0.hypot(z.1))
            .fold(0.0, f64::max);
        let radius = |v: Vec<(f64, f64)>| v.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max);
        let filter = ops.filter.as_ref();
        let dt_cd = 0.95 * 2.0 / lambda.sqrt();
        let cd = radius(amplification_eigenvalues(
            &ops.system,
            rho,
            dt_cd,
            Some(c),
            filter,
        ));
        eprintln!("{variant}: central differences ρ(G) = {cd}");
        assert!(
            cd <= 1.0 + 1e-9,
            "{variant}: central differences ρ(G) = {cd}"
        );
        if filter.is_none() {
            let s = spm::time::Scheme::GeneralizedAlpha { rho_b: 0.0 };
            let dt = 0.95 * s.critical_omega() / lambda.sqrt();
            let ga = radius(alpha_amplification_eigenvalues(
                &ops.system,
                rho,
                dt,
                Some(c),
                0.0,
            ));
            eprintln!("{variant}: generalized-α ρ(G) = {ga}");
            assert!(ga <= 1.0 + 1e-9, "{variant}: generalized-α ρ(G) = {ga}");
        }
    }
}

/// The late-time residual of a Lamb run at `receiver`: the RMS over t ∈ [6, 10] of the
/// recorded v_z (resampled onto the exact trace's grid by the error metrics' natural cubic
/// spline) minus Pekeris' v_z, over the exact peak |v_z| (`unit::transmitting`'s measure,
/// with the exact trace subtracted).
fn late_residual(out: &std::path::Path, ds: f64, receiver: &str) -> f64 {
    let exact = read_csv(&out.join(format!("analytic/{receiver}.csv")));
    let rec = read_csv(&out.join(format!("receivers/{receiver}.csv")));
    let t: Vec<f64> = rec.iter().map(|r| r[0]).collect();
    let vz: Vec<f64> = rec.iter().map(|r| r[6]).collect();
    let v = spm::signal::resample(&t, &vz, ds, exact.last().unwrap()[0]).unwrap();
    let peak = exact.iter().fold(0.0f64, |m, r| m.max(r[2].abs()));
    let late: Vec<usize> = (0..exact.len())
        .filter(|&k| exact[k][0] >= 6.0 && exact[k][0] <= 10.0 + 1e-9)
        .collect();
    let sum: f64 = late.iter().map(|&k| (v[k] - exact[k][2]).powi(2)).sum();
    (sum / late.len() as f64).sqrt() / peak
}

/// The Lamb scene at 29³ with its five non-free faces absorbing (the defaults: 10 spacings,
/// p = 2, R = 0.1): the late-time residual at centre / x5 / x6 is pinned (±3 %) at the
/// README's values, and so is that of the scene with its transmitting faces alone
/// (2.3 / 3.9 / 8.4 %).
#[test]
fn absorbing_layers_cut_the_lamb_late_time_residual_at_29() {
    let mut o = vec!["lattice.n=29".to_string(), "output.plots=false".into()];
    for f in ["x_min", "x_max", "y_min", "y_max", "z_max"] {
        o.push(format!("boundary.{f}=\"absorbing\""));
    }
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let (s, out) = super::common::run_quiet(&spec, "absorbing-lamb-29");
    assert_eq!(s.particles, 49 * 49 * 39);
    let ds = s.comparison.unwrap().sample_interval;
    // The same scene with its transmitting faces (`unit::accuracy`'s run).
    let (bare_summary, bare) = &super::accuracy::runs()["galerkin 29³"];
    let bare_ds = bare_summary.comparison.unwrap().sample_interval;
    for (r, pinned, pinned_bare) in [
        ("centre", 0.0044, 0.0230),
        ("x5", 0.0130, 0.0394),
        ("x6", 0.0184, 0.0844),
    ] {
        let late = late_residual(&out, ds, r);
        let without = late_residual(bare, bare_ds, r);
        eprintln!("{r}: late residual {late} (transmitting faces: {without})");
        assert!(
            (late / pinned - 1.0).abs() <= 0.03,
            "{r}: late residual {late} against the pinned {pinned}"
        );
        assert!(
            (without / pinned_bare - 1.0).abs() <= 0.03,
            "{r}: late residual of the transmitting faces {without} against {pinned_bare}"
        );
    }
}

/// Every receiver file's rows (t and the six columns) of a quiet run of `spec`.
fn receiver_rows(name: &str, spec: &SceneSpec) -> Vec<Vec<Vec<f64>>> {
    let (_, out) = super::common::run_quiet(spec, name);
    spec.receivers
        .iter()
        .map(|r| read_csv(&out.join("receivers").join(format!("{}.csv", r.name))))
        .collect()
}

/// A quarter model (x, y ≥ 2, symmetry faces there) with absorbing outer faces reproduces
/// the full model with absorbing faces all round but the loaded top, for both formulations:
/// the layers (their particles, damping and the outer faces' dashpots) are mirror-symmetric.
#[test]
fn a_quarter_model_with_absorbing_outer_faces_reproduces_the_full_model() {
    const RECEIVERS: &str = "receivers=[{name=\"c\",position=[2,2,0]},{name=\"a\",position=[3,2,0]},{name=\"b\",position=[3.5,3,0]},{name=\"d\",position=[2.5,3.5,1.5]}]";
    for variant in ["galerkin", "paper"] {
        let common = [
            format!("formulation.variant=\"{variant}\""),
            "time.dt=0.05".into(),
            "time.duration=3".into(),
            "reference.kind=\"none\"".into(),
            "output.plots=false".into(),
            "absorbing.width=3".into(),
            "boundary.x_max=\"absorbing\"".into(),
            "boundary.y_max=\"absorbing\"".into(),
            "boundary.z_max=\"absorbing\"".into(),
            RECEIVERS.into(),
        ];
        let mut full = common.to_vec();
        full.extend([
            "lattice.n=9".to_string(),
            "domain.max=[4,4,4]".into(),
            "boundary.x_min=\"absorbing\"".into(),
            "boundary.y_min=\"absorbing\"".into(),
            "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}]".into(),
        ]);
        let mut quarter = common.to_vec();
        quarter.extend([
            "lattice.n=[5,5,9]".to_string(),
            "domain.min=[2,2,0]".into(),
            "domain.max=[4,4,4]".into(),
            "boundary.x_min=\"symmetry\"".into(),
            "boundary.y_min=\"symmetry\"".into(),
            "loads=[{type=\"traction\",face=\"z_min\",min=[2,2,0],max=[2.5,2.5,0],traction=[0,0,1]}]".into(),
        ]);
        let parse = |o: &[String]| SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, o).unwrap();
        let (q, f) = (parse(&quarter), parse(&full));
        assert_eq!(q.particles().unwrap().len(), 8 * 8 * 12);
        let a = receiver_rows(&format!("absorbing-quarter-{variant}"), &q);
        let b = receiver_rows(&format!("absorbing-full-{variant}"), &f);
        let d = relative_difference(&a, &b);
        eprintln!("{variant}: quarter against full, relative difference {d:e}");
        // As `unit::symmetry`'s quarter model: only the order of summation differs.
        assert!(d < 1e-11, "{variant}: relative difference {d:e}");
    }
}

/// The layers are part of the geometry's store key (their presence, width, power and
/// reflection), and a layered scene with two load cases gives the same receivers, bit for
/// bit, assembled, stored and loaded back, stepped together and each case alone.
#[test]
fn layers_enter_the_store_key_and_work_with_load_cases_and_the_store() {
    use spm::run::{run, RunOptions};
    use spm::store::{key_of, Store, StorePolicy};
    let base = [
        "lattice.n=7",
        "domain.max=[3,3,3]",
        "reference.kind=\"none\"",
        "loads=[]",
        "receivers=[]",
    ];
    let key = |extra: &[&str]| {
        let o: Vec<&str> = base.iter().chain(extra).copied().collect();
        key_of(&scene(&o).unwrap()).unwrap()
    };
    let keys = [
        key(&[]),
        key(&["boundary.x_max=\"absorbing\""]),
        key(&["boundary.x_max=\"absorbing\"", "absorbing.width=5"]),
        key(&["boundary.x_max=\"absorbing\"", "absorbing.power=3"]),
        key(&["boundary.x_max=\"absorbing\"", "absorbing.reflection=0.3"]),
        key(&["boundary.y_max=\"absorbing\""]),
    ];
    for i in 0..keys.len() {
        for k in i + 1..keys.len() {
            assert_ne!(keys[i], keys[k], "settings {i} and {k} share a key");
        }
    }
    const CASES: &str = r#"cases=[
      {name="lamb", loads=[{type="traction",face="z_min",min=[1,1,0],max=[2,2,0],traction=[0,0,1]}],
       receivers=[{name="c",position=[1.5,1.5,0]},{name="e",position=[3,1.5,0]}]},
      {name="shear", loads=[{type="traction",face="z_min",min=[0.5,0.5,0],max=[2.5,1.5,0],traction=[1,0,0],time={type="ricker",frequency=1.0}}],
       receivers=[{name="c",position=[1.5,1.5,0]},{name="deep",position=[1.5,1.5,2]}]}
    ]"#;
    let o: Vec<&str> = [
        "lattice.n=7",
        "domain.max=[3,3,3]",
        "reference.kind=\"none\"",
        "loads=[]",
        "receivers=[]",
        "time.duration=4",
        "output.plots=false",
        "boundary.x_max=\"absorbing\"",
        "boundary.y_min=\"absorbing\"",
        "boundary.z_max=\"absorbing\"",
        "absorbing.width=3",
        CASES,
    ]
    .to_vec();
    let spec = scene(&o).unwrap();
    let store = Store::new(super::common::scratch("absorbing-store"));
    let together = |name: &str, policy: StorePolicy| {
        let mut opts = RunOptions::new(super::common::scratch(name));
        opts.quiet = true;
        opts.store = policy;
        let s = run(&spec, &opts).unwrap();
        (s.operators.source.clone(), opts.out)
    };
    let (miss, a) = together("absorbing-miss", StorePolicy::Use(store.clone()));
    let (hit, b) = together("absorbing-hit", StorePolicy::Use(store));
    assert_eq!(
        (miss.as_str(), hit.as_str()),
        ("assembled_and_saved", "store")
    );
    for (name, case) in spec.load_cases() {
        let mut alone = RunOptions::new(super::common::scratch(&format!("absorbing-{name}")));
        alone.quiet = true;
        run(&case, &alone).unwrap();
        for r in &case.receivers {
            let file = |dir: &std::path::Path| {
                std::fs::read(dir.join("receivers").join(format!("{}.csv", r.name))).unwrap()
            };
            let (x, y, z) = (file(&a.join(&name)), file(&b.join(&name)), file(&alone.out));
            assert!(
                x == y,
                "case {name}, {}: the stored operators changed it",
                r.name
            );
            assert!(
                x == z,
                "case {name}, {}: stepping together changed it",
                r.name
            );
        }
    }
}

/// The layers extrude the box's material: a point outside the box takes the material of its
/// nearest point in it, for `[[materials]]` regions and the background alike.
#[test]
fn the_layers_extrude_the_material_of_the_box_s_nearest_point() {
    let spec = scene(&[
        "boundary.x_max=\"absorbing\"",
        "boundary.z_max=\"absorbing\"",
        "reference.kind=\"none\"",
        "materials=[{region={type=\"box\",min=[5,0,0],max=[7,7,2]},material={lambda=2.0,mu=3.0,rho=1.5}}]",
    ])
    .unwrap();
    let field = spec.material_field().unwrap();
    let inside = field.at([6.0, 3.0, 1.0]);
    assert_eq!(inside.mu, 3.0);
    // Beyond x_max at the region's depth: the region's material; beyond z_max: the
    // background's (the nearest box point is below the region).
    assert_eq!(field.at([9.0, 3.0, 1.0]), inside);
    assert_eq!(field.at([9.0, 3.0, 9.0]), spec.material().unwrap());
    assert_eq!(field.at([3.0, 3.0, 9.0]), spec.material().unwrap());
    // Without layers nothing is extruded.
    assert_eq!(
        spec.without_layers().material_field().unwrap().extrude,
        None
    );
}
