//! Point sources (`[[sources]]`): the nodal forces of galerkin's consistent distribution
//! against the moments they must reproduce, and the scene's refusals of bad sources.

use spm::assembly::galerkin::{point_source_forces, PointSource, Rk};
use spm::assembly::CubicSpline;
use spm::core::Vec3;
use spm::scene::SceneSpec;

/// A galerkin scene of the embedded Lamb box at 11³, with `extra` overrides.
fn galerkin(extra: &[&str]) -> SceneSpec {
    let mut o = vec!["formulation.variant=galerkin", "lattice.n=11"];
    o.extend_from_slice(extra);
    super::common::scene(&o)
}

/// Σ_I f_I and Σ_I x_I ⊗ f_I (component [p][l] = Σ_I f_Ip x_Il) of nodal forces.
fn moments(positions: &[Vec3], f: &[f64]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut sum = [0.0; 3];
    let mut first = [[0.0; 3]; 3];
    for (i, x) in positions.iter().enumerate() {
        for p in 0..3 {
            sum[p] += f[3 * i + p];
            for l in 0..3 {
                first[p][l] += f[3 * i + p] * x[l];
            }
        }
    }
    (sum, first)
}

/// ψ_I(x_s) F sums to F, its first moment is F ⊗ x_s (ψ reproduces 1 and x); M ∇ψ_I(x_s)
/// sums to 0 and its first moment is M — at a point between particles, near a face and
/// at a corner cell, both bases.
#[test]
fn consistent_point_forces_reproduce_the_force_and_the_moment_tensor() {
    for degree in [
        &["formulation.basis=linear"][..],
        &["formulation.basis=quadratic", "kernel.h_over_dx=1.3"],
    ] {
        let spec = galerkin(degree);
        let p = spec.particles().unwrap();
        let h = spec.smoothing_length(&p);
        let rk = Rk::of(&spec);
        let force = Vec3::new(0.3, -1.1, 2.0);
        let m = [[1.0, 0.4, -0.2], [0.4, -0.7, 0.9], [-0.2, 0.9, 0.25]];
        for x in [[3.37, 2.91, 4.13], [0.21, 3.5, 6.9], [6.95, 0.04, 0.1]] {
            let position = Vec3::from(x);
            let src = PointSource {
                position,
                force: Some(force),
                moment: None,
            };
            let f = point_source_forces(&p, &CubicSpline, h, rk, &src).unwrap();
            let (sum, first) = moments(&p.positions, &f);
            for a in 0..3 {
                assert!(
                    (sum[a] - force[a]).abs() < 1e-13,
                    "{degree:?} {x:?}: {sum:?}"
                );
                for l in 0..3 {
                    let want = force[a] * x[l];
                    assert!((first[a][l] - want).abs() < 1e-12, "{x:?}: {first:?}");
                }
            }
            let src = PointSource {
                position,
                force: None,
                moment: Some(m),
            };
            let f = point_source_forces(&p, &CubicSpline, h, rk, &src).unwrap();
            let (sum, first) = moments(&p.positions, &f);
            for a in 0..3 {
                assert!(sum[a].abs() < 1e-8, "{degree:?} {x:?}: net force {sum:?}");
                for l in 0..3 {
                    assert!(
                        (first[a][l] - m[a][l]).abs() < 1e-7,
                        "{degree:?} {x:?}: first moment {first:?}"
                    );
                }
            }
        }
    }
}

/// The paper's kernel-smoothed source: Σ_a V_a b_a = F for a force, and for a moment tensor
/// a net force Σ_a V_a b_a = 0 and first moment Σ_a V_a b_a ⊗ (x_a − x_s) = M (its
/// normalisations make all three exact): at a lattice point, between points and at a face.
#[test]
fn the_paper_s_smoothed_sources_carry_the_force_and_the_moment() {
    let spec = SceneSpec::parse_with_overrides(
        spm::scene::spec::DEFAULT_SCENE_TOML,
        &[
            "formulation.variant=paper".to_string(),
            "lattice.n=11".into(),
        ],
    )
    .unwrap();
    let (p, ops) = spm::assembly::assemble_run(&spec, Default::default()).unwrap();
    let force = Vec3::new(0.3, -1.1, 2.0);
    let m = [[1.0, 0.4, -0.2], [0.4, -0.7, 0.9], [-0.2, 0.9, 0.25]];
    let dx = p.dx();
    for x in [[3.5, 3.5, 3.5], [3.37, 2.91, 4.13], [0.21, 3.5, 6.9]] {
        let position = Vec3::from(x);
        let forcing = |force, moment| {
            let src = PointSource {
                position,
                force,
                moment,
            };
            let b = spm::assembly::paper::source::point_source_forcing(
                &p,
                &ops.weights,
                &CubicSpline,
                ops.h,
                &src,
            )
            .unwrap();
            // V_a b_a: the nodal forces.
            b.chunks(3)
                .zip(&ops.weights.volume)
                .flat_map(|(c, v)| c.iter().map(move |x| x * v))
                .collect::<Vec<f64>>()
        };
        let shifted: Vec<Vec3> = p.positions.iter().map(|y| y - position).collect();
        let (sum, _) = moments(&p.positions, &forcing(Some(force), None));
        for a in 0..3 {
            assert!((sum[a] - force[a]).abs() < 1e-13, "{x:?}: {sum:?}");
        }
        let (sum, first) = moments(&shifted, &forcing(None, Some(m)));
        for a in 0..3 {
            for l in 0..3 {
                assert!(
                    (first[a][l] - m[a][l]).abs() < 1e-12,
                    "{x:?}: first moment {first:?}"
                );
            }
        }
        // Forces of size ‖M‖/dx cancel: rounding of that size.
        let net = sum.iter().map(|v| v * v).sum::<f64>().sqrt() * dx;
        assert!(net < 1e-12, "{x:?}: net force {sum:?}");
    }
}

/// The key path and the expectation of every refusal of a bad source.
#[test]
fn bad_sources_are_refused_with_their_key() {
    let base = "formulation.variant=galerkin";
    let cases: [(&str, &str); 7] = [
        (
            r#"sources=[{type="force",position=[3.5,3.5,8.0],force=[0,0,1],time={type="gaussian",frequency=10}}]"#,
            "sources[0].position[2]",
        ),
        (
            r#"sources=[{type="moment_tensor",position=[3,3,3],moment={xy=1},double_couple={strike=0,dip=90,rake=0,m0=1},time={type="brune",frequency=10}}]"#,
            "sources[0]",
        ),
        (
            r#"sources=[{type="moment_tensor",position=[3,3,3],time={type="brune",frequency=10}}]"#,
            "sources[0]",
        ),
        (
            r#"sources=[{type="moment_tensor",position=[3,3,3],double_couple={strike=0,dip=95,rake=0,m0=1},time={type="brune",frequency=10}}]"#,
            "sources[0].double_couple.dip",
        ),
        (
            r#"sources=[{type="force",position=[3,3,3],force=[0,0,1],time={type="derivative",of={type="step"}}}]"#,
            "sources[0].time.of.type",
        ),
        (
            r#"sources=[{type="force",position=[3,3,3],force=[0,0,1],time={type="gaussian",frequency=-1}}]"#,
            "sources[0].time.frequency",
        ),
        (
            r#"sources=[{type="force",position=[3,3,3],force=[0,0,1],time={type="gaussian",frequency=10}}]"#,
            "",
        ),
    ];
    for (set, key) in cases {
        let r = SceneSpec::parse_with_overrides(
            spm::scene::spec::DEFAULT_SCENE_TOML,
            &[base.to_string(), set.to_string()],
        );
        match (key, r) {
            ("", Ok(s)) => assert_eq!(s.sources.len(), 1),
            ("", Err(e)) => panic!("{set}: refused: {e}"),
            (_, Ok(_)) => panic!("{set}: accepted"),
            (key, Err(e)) => {
                let text = e.to_string();
                assert!(
                    text.starts_with(&format!("{key}:"))
                        || text.contains(&format!("`{key}`"))
                        || text.contains(key),
                    "{set}: {text}"
                );
            }
        }
    }
    // The paper's formulation takes sources, but not folded across mirror faces.
    let paper = |extra: &[&str]| {
        let mut o = vec![
            "formulation.variant=paper".to_string(),
            r#"sources=[{type="force",position=[3,3,3],force=[0,0,1],time={type="gaussian",frequency=10}}]"#.to_string(),
        ];
        o.extend(extra.iter().map(|s| s.to_string()));
        SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &o)
    };
    paper(&[]).unwrap();
    let e = paper(&["boundary.x_min=symmetry"]).unwrap_err().to_string();
    assert!(e.starts_with("sources[0]") && e.contains("galerkin"), "{e}");
}

/// A point-source run against Stokes' solution: each receiver's window ends at the first
/// reflection (the source's nearest mirror image over c_p), the compared component is the
/// one of the largest reference velocity, and the reference written is Stokes' at the
/// requested position.
#[test]
fn point_source_reference_windows_and_components() {
    use spm::analytic::{SourceTime, Stokes};
    let text = r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [6.0, 6.0, 6.0]
[lattice]
n = 13
[kernel]
type = "cubic_spline"
[material]
c_p = 1.5
c_s = 1.0
rho = 1.0
[formulation]
variant = "galerkin"
[[sources]]
type = "force"
position = [3.0, 3.0, 3.0]
force = [0.0, 0.0, 1.0]
time = { type = "gaussian", frequency = 3.0 }
[[receivers]]
name = "axial"
position = [3.0, 3.0, 4.5]
[[receivers]]
name = "transverse"
position = [4.5, 3.0, 3.0]
[time]
duration = 4.0
[reference]
kind = "point_source"
"#;
    let spec = SceneSpec::parse(text).unwrap();
    let (s, dir) = super::common::run_quiet(&spec, "point_source_reference");
    // The nearest mirror image of the source is in the face beyond each receiver (axial:
    // z = 6, image at z = 9, 4.5 from the receiver; transverse likewise in x): 4.5 / c_p.
    for name in ["axial", "transverse"] {
        let r = &s.results.receivers[name];
        assert!(
            (r.window_end.unwrap() - 4.5 / 1.5).abs() < 1e-12,
            "{name}: {:?}",
            r.window_end
        );
        assert_eq!(r.component, Some("z"), "{name}");
        assert!(r.metrics.is_some(), "{name}: no metrics");
    }
    // The reference CSV is Stokes' velocity at the requested position.
    struct G;
    impl SourceTime for G {
        fn value(&self, t: f64) -> f64 {
            let w = 3.0;
            w / (2.0 * std::f64::consts::PI).sqrt() * (-0.5 * (w * (t - 2.0)).powi(2)).exp()
        }
        fn derivative(&self, t: f64) -> f64 {
            -9.0 * (t - 2.0) * self.value(t)
        }
        fn second_derivative(&self, t: f64) -> f64 {
            (81.0 * (t - 2.0).powi(2) - 9.0) * self.value(t)
        }
        fn support_start(&self) -> f64 {
            2.0 - 40.0 / 3.0
        }
        fn time_scale(&self) -> f64 {
            1.0 / 3.0
        }
    }
    let stokes = Stokes::from_speeds(1.5, 1.0, 1.0).unwrap();
    let text = std::fs::read_to_string(dir.join("analytic/transverse.csv")).unwrap();
    let mut checked = 0;
    for line in text.lines().skip(1).step_by(97) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let want = stokes.force_velocity([0.0, 0.0, 1.0], &G, [1.5, 0.0, 0.0], v[0])[2];
        assert!(
            (v[2] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "t = {}: {} vs {want}",
            v[0],
            v[2]
        );
        assert!(v[0] < 3.0);
        checked += 1;
    }
    assert!(checked > 5);
}

/// What `reference.kind = "point_source"` refuses, each with its key.
#[test]
fn point_source_reference_refusals() {
    let src = r#"sources=[{type="force",position=[3.5,3.5,3.5],force=[0,0,1],time={type="gaussian",frequency=3}}]"#;
    let two = r#"sources=[{type="force",position=[3.5,3.5,3.5],force=[0,0,1],time={type="gaussian",frequency=3}},{type="force",position=[2,2,2],force=[0,0,1],time={type="gaussian",frequency=3}}]"#;
    let step = r#"sources=[{type="force",position=[3.5,3.5,3.5],force=[0,0,1],time={type="brune",frequency=3}}]"#;
    let table = r#"sources=[{type="force",position=[3.5,3.5,3.5],force=[0,0,1],time={type="triangle",peak_time=1}}]"#;
    let near = r#"receivers=[{name="r",position=[3.5,3.5,3.7]}]"#;
    let cases: [(&[&str], &str); 4] = [
        (&[src], "loads"),
        (&[two, "loads=[]"], "sources"),
        (&[table, "loads=[]"], "sources[0].time.type"),
        (&[src, "loads=[]", near], "receivers[0].position"),
    ];
    for (sets, key) in cases {
        let mut o = vec![
            "formulation.variant=galerkin".to_string(),
            "reference.kind=point_source".to_string(),
        ];
        o.extend(sets.iter().map(|s| s.to_string()));
        let e = SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("{key} "))
                || e.starts_with(&format!("{key}:"))
                || e.contains(&format!("{key} =")),
            "{sets:?}: {e}"
        );
    }
    let mut o = vec![
        "formulation.variant=galerkin".to_string(),
        "reference.kind=point_source".to_string(),
        "loads=[]".to_string(),
        step.to_string(),
    ];
    o.push(r#"receivers=[{name="r",position=[5,3.5,3.5]}]"#.to_string());
    SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &o).unwrap();
}

/// The point-force scene of docs/sources-and-media.md.
const POINT_FORCE_SCENE: &str = include_str!("../../crates/spm-scene/scenes/point_force.toml");

/// The band-limited errors against Stokes of the point-force scene at n³ with `extra`
/// overrides, at its axial, transverse and oblique receivers.
fn stokes_errors(n: usize, extra: &[&str], name: &str) -> [f64; 3] {
    let mut o = vec![format!("lattice.n={n}")];
    o.extend(extra.iter().map(|s| s.to_string()));
    let spec = SceneSpec::parse_with_overrides(POINT_FORCE_SCENE, &o).unwrap();
    let (s, _) = super::common::run_quiet(&spec, &format!("stokes_{name}_{n}"));
    ["axial", "transverse", "oblique"].map(|r| {
        s.results.receivers[r]
            .metrics
            .as_ref()
            .expect("compared")
            .rel_l2_lowpass
    })
}

/// The band-limited error of a point force against Stokes falls at least as dx² from
/// dx = 0.5 to 0.375 at every receiver (measured: 0.43 → 0.099, 0.89 → 0.33, 0.11 → 0.046;
/// at 0.25, 0.017, 0.079, 0.020: docs/sources-and-media.md).
#[test]
fn a_point_force_converges_to_stokes_in_the_band() {
    let (coarse, fine) = (
        stokes_errors(25, &[], "force"),
        stokes_errors(33, &[], "force"),
    );
    let order: Vec<f64> = (0..3)
        .map(|i| (coarse[i] / fine[i]).ln() / (0.5f64 / 0.375).ln())
        .collect();
    println!("point force vs Stokes, band-limited: {coarse:?} -> {fine:?}, orders {order:?}");
    for (i, o) in order.iter().enumerate() {
        assert!(
            *o >= 2.0,
            "receiver {i}: order {o} ({coarse:?} -> {fine:?})"
        );
    }
}

/// A double couple M_xz = 1 against Stokes' field of a moment tensor (A&R eq. 4.29) in the
/// band: on the axial and transverse receivers (the nodal planes' normals, each seeing the
/// largest velocity) the error falls at least as dx² from dx = 0.5 to 0.375 (measured 0.941 →
/// 0.398, order 3.0, both), and on the oblique one it stays at the level of the finest
/// lattice's (measured 0.054 → 0.048; 0.024 at dx = 0.25): docs/sources-and-media.md.
#[test]
fn a_double_couple_converges_to_stokes_in_the_band() {
    let source = r#"sources=[{type="moment_tensor",position=[6,6,6],moment={xz=1},time={type="gaussian",frequency=2,delay=2}}]"#;
    let error = |n| stokes_errors(n, &[source], "dc");
    let (coarse, fine) = (error(25), error(33));
    println!("double couple vs Stokes, band-limited: {coarse:?} -> {fine:?}");
    for i in 0..2 {
        let order = (coarse[i] / fine[i]).ln() / (0.5f64 / 0.375).ln();
        assert!(
            order >= 2.0,
            "receiver {i}: order {order} ({coarse:?} -> {fine:?})"
        );
    }
    assert!(fine[2] <= 0.06, "oblique: {fine:?}");
}

/// A double couple's tensor (Aki & Richards Box 4.4): a vertical strike-slip fault striking
/// north is M_xy = M₀ alone; a 45° thrust striking north is M_yy = −M₀, M_zz = M₀; every
/// double couple is symmetric, traceless, of norm √(Σ M_ij²/2) = M₀ and determinant 0.
#[test]
fn double_couples_are_aki_and_richards_box_4_4() {
    use spm::scene::spec::DoubleCoupleSpec;
    let dc = |strike, dip, rake| {
        DoubleCoupleSpec {
            strike,
            dip,
            rake,
            m0: 2.0,
        }
        .moment()
        .matrix()
    };
    let close = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() < 1e-14))
    };
    assert!(close(
        dc(0.0, 90.0, 0.0),
        [[0.0, 2.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    ));
    assert!(close(
        dc(0.0, 45.0, 90.0),
        [[0.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 2.0]]
    ));
    for (s, d, r) in [
        (33.0, 71.0, -124.0),
        (250.0, 12.0, 45.0),
        (359.0, 89.0, 179.0),
    ] {
        let m = dc(s, d, r);
        let trace = m[0][0] + m[1][1] + m[2][2];
        let norm = ((0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j] * m[i][j])
            .sum::<f64>()
            / 2.0)
            .sqrt();
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        assert!(
            trace.abs() < 1e-14 && (norm - 2.0).abs() < 1e-14 && det.abs() < 1e-13,
            "{m:?}"
        );
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(m[i][j], m[j][i]);
            }
        }
    }
}

/// The LOH.1 example scene is valid as it stands: a galerkin quarter model with its two
/// antisymmetry planes through the source, M_xy alone (the only moment component those
/// planes allow), the layer over the half-space, stations 1 and 10 on the free surface.
#[test]
fn the_loh1_scene_is_the_benchmark_s_quarter_model() {
    use spm::scene::spec::{FaceType, Variant};
    use spm::scene::Face;
    let spec = SceneSpec::parse(include_str!("../../crates/spm-scene/scenes/loh1.toml")).unwrap();
    assert_eq!(spec.formulation.variant, Variant::Galerkin);
    assert_eq!(spec.boundary.of(Face::XMin), FaceType::Antisymmetry);
    assert_eq!(spec.boundary.of(Face::YMin), FaceType::Antisymmetry);
    assert_eq!(spec.boundary.of(Face::ZMin), FaceType::Free);
    let m = spec.sources[0].moment().unwrap();
    assert_eq!(m[0][1], 1e18);
    assert_eq!(spec.sources[0].position(), [0.0, 0.0, 2000.0]);
    let field = spec.material_field().unwrap();
    let at = |z: f64| field.cell_average([10.0, 10.0, z], [20.0, 20.0, z + 10.0]);
    let (layer, half) = (at(500.0), at(1500.0));
    assert!((layer.c_s() - 2000.0).abs() < 1e-9 && (layer.c_p() - 4000.0).abs() < 1e-9);
    assert!((half.c_s() - 3464.0).abs() < 1e-9 && (half.c_p() - 6000.0).abs() < 1e-9);
    assert_eq!((layer.rho, half.rho), (2600.0, 2700.0));
    let names: Vec<_> = spec
        .receivers
        .iter()
        .map(|r| (r.name.as_str(), r.position))
        .collect();
    assert_eq!(
        names,
        [
            ("sta01", [600.0, 800.0, 0.0]),
            ("sta10", [6000.0, 8000.0, 0.0])
        ]
    );
}
