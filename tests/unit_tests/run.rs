//! Scenes with loads, boundaries and receivers, run end to end on small lattices.

use spm::core::{Material, Par};
use spm::run::forcing::sample_traction;
use spm::run::{run, RunError, RunOptions};
use spm::scene::spec::{snap_receivers, DeconvolutionMethod, SceneSpec};

fn parse(overrides: &[&str]) -> Result<SceneSpec, String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    super::common::parse_paper(&o).map_err(|e| e.to_string())
}

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("spm-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn scene_errors_name_the_key_and_the_expectation() {
    for (o, key, expected) in [
        ("boundary.x_min=\"sticky\"", "boundary.x_min", "unknown variant"),
        ("boundary.z_min=\"fixed\"", "loads[0].face", "a free face"),
        ("loads=[{type=\"traction\",face=\"z_min\",min=[3,3,0.5],max=[4,4,0],traction=[0,0,1]}]", "loads[0].min[2]", "the face z_min"),
        ("loads=[{type=\"traction\",face=\"z_min\",min=[4,3,0],max=[3,4,0],traction=[0,0,1]}]", "loads[0].max[0]", "> loads[0].min[0]"),
        ("loads=[{type=\"traction\",face=\"z_min\",min=[8,3,0],max=[9,4,0],traction=[0,0,1]}]", "loads[0]", "overlapping the face"),
        ("loads=[{type=\"traction\",face=\"z_min\",min=[3,3,0],max=[4,4,0],traction=[0,0,1],time={type=\"triangle\",peak_time=0}}]", "loads[0].time.peak_time", "> 0"),
        ("loads=[{type=\"traction\",face=\"z_min\",min=[3,3,0],max=[4,4,0],traction=[0,0,1],time={type=\"ricker\"}}]", "loads[0]", "frequency"),
        ("loads=[{type=\"traction\",face=\"z_min\",min=[3,3,0],max=[4,4,0],traction=[0,0,1],time={type=\"wave\"}}]", "loads[0]", "unknown variant `wave`"),
        ("loads=[{type=\"pressure\",face=\"z_min\"}]", "loads[0]", "unknown variant"),
        ("receivers=[{name=\"a\",position=[3,3,9]}]", "receivers[0].position[2]", "inside the box"),
        ("receivers=[{name=\"a/b\",position=[3,3,0]}]", "receivers[0].name", "file-name safe"),
        ("receivers=[{name=\"a\",position=[3,3,0]},{name=\"a\",position=[1,1,0]}]", "receivers[1].name", "no other receiver"),
        ("receivers=[{name=\"a\",position=[3,3,0],where=1}]", "receivers[0]", "unknown field"),
        ("time.duration=0", "time.duration", "> 0"),
        ("time.dt=-1", "time.dt", "\"auto\""),
        ("time.dt=\"often\"", "time.dt", ""),
        ("time.safety=0", "time.safety", "> 0"),
        ("output.record_every=0", "output.record_every", ">= 1"),
        ("material.young=2.5", "material", "exactly one pair"),
        ("material={young=2.5,rho=1}", "material", "half a pair"),
        ("material={young=2.5,poisson=0.5,rho=1}", "material.poisson", "(-1, 0.5)"),
        ("material={c_p=1,c_s=1,rho=1}", "material.c_p", "bulk modulus"),
        ("material={lambda=2,mu=1,rho=1}", "material", "Poisson solid"),
        ("displacements=[{face=\"x_min\",displacement=[0,0,1]}]", "displacements[0].face", "a fixed face"),
        ("reference.kind=\"plane_wave\"", "boundary.x_min", "mirror faces"),
        ("reference.kind=\"lamb\"", "", ""),
    ] {
        match parse(&[o]) {
            Ok(_) if key.is_empty() => {}
            Ok(_) => panic!("{o}: accepted"),
            Err(e) => {
                assert!(
                    e.contains(key) && e.contains(expected),
                    "{o}: `{e}` does not name `{key}` / `{expected}`"
                );
            }
        }
    }
}

#[test]
fn material_from_any_pair_of_constants() {
    let lame = Material::new(1.0, 1.0, 1.0).unwrap();
    for m in [
        "material={young=2.5,poisson=0.25,rho=1}",
        "material={c_p=1.7320508075688772,c_s=1,rho=1}",
    ] {
        let got = parse(&[m]).unwrap().material().unwrap();
        for (a, b) in [
            (got.lambda, lame.lambda),
            (got.mu, lame.mu),
            (got.rho, lame.rho),
        ] {
            // A few roundings of the conversion formulas.
            assert!((a - b).abs() <= 8.0 * f64::EPSILON, "{m}: {got:?}");
        }
    }
}

#[test]
fn receivers_snap_to_the_nearest_particle_and_say_how_far() {
    let s = parse(&["receivers=[{name=\"on\",position=[3.5,3.5,0]},{name=\"off\",position=[3.6,3.4,0.1]},{name=\"tie\",position=[3.75,3.5,0]}]", "reference.kind=\"none\""]).unwrap();
    let p = s.particles().unwrap();
    let r = snap_receivers(&p, &s.receivers, DeconvolutionMethod::Eq38);
    assert_eq!(r[0].position, [3.5, 3.5, 0.0]);
    assert_eq!(r[0].distance, 0.0);
    assert_eq!(r[1].particle, r[0].particle);
    let d: f64 = (0.01f64 + 0.01 + 0.01).sqrt();
    assert!((r[1].distance - d).abs() < 1e-15, "{}", r[1].distance);
    // Halfway between x = 3.5 and 4.0: the lower index (x = 3.5) wins.
    assert_eq!(r[2].particle, r[0].particle);
    assert_eq!(r[2].distance, 0.25);
}

#[test]
fn exact_receivers_keep_the_requested_position_and_the_nearest_particle_row() {
    let s = parse(&["formulation.variant=galerkin", "lattice.n=22", "receivers=[{name=\"c\",position=[3.5,3.5,0],snap=\"exact\"},{name=\"n\",position=[3.5,3.5,0],snap=\"nearest\"},{name=\"d\",position=[3.5,3.5,0]}]", "reference.kind=\"none\""]).unwrap();
    let p = s.particles().unwrap();
    let r = snap_receivers(&p, &s.receivers, s.deconvolution.method);
    // 3.5 is no lattice plane at 22^3: the exact receiver stays there, the nearest one moves.
    assert_eq!(r[0].position, [3.5, 3.5, 0.0]);
    assert_eq!(r[0].distance, 0.0);
    assert_eq!(r[0].particle, r[1].particle);
    assert!(r[1].distance > 0.2, "{}", r[1].distance);
    // galerkin's interpolated receivers are exact unless told otherwise.
    let at = |r: &spm::scene::spec::SnappedReceiver| (r.particle, r.position, r.distance);
    assert_eq!(at(&r[2]), at(&r[0]));
    // The paper's de-convolved field lives on particles: nearest by default.
    let paper = parse(&[
        "lattice.n=22",
        "receivers=[{name=\"d\",position=[3.5,3.5,0]}]",
        "reference.kind=\"none\"",
    ])
    .unwrap();
    let r = snap_receivers(&p, &paper.receivers, paper.deconvolution.method);
    assert!(r[0].distance > 0.2, "{}", r[0].distance);
}

#[test]
fn sampled_load_resultant_equals_the_integral_of_the_traction() {
    // Aligned (the paper's patch), misaligned, clipped at the box edge, on several faces, on
    // regular and jittered lattices: Σ_j T_j |cell_j| = T |patch ∩ face| to rounding.
    for jitter in ["lattice.jitter=0", "lattice.jitter=0.3"] {
        for (load, area) in [
            ("{type=\"traction\",face=\"z_min\",min=[3,3,0],max=[4,4,0],traction=[0,0,1]}", 1.0),
            ("{type=\"traction\",face=\"z_min\",min=[3.13,2.71,0],max=[4.02,3.9,0],traction=[0.5,-1,2]}", 0.89 * 1.19),
            ("{type=\"traction\",face=\"x_max\",min=[7,-1,6.5],max=[7,0.3,8],traction=[-1,0,0]}", 0.3 * 0.5),
            ("{type=\"traction\",face=\"y_min\",min=[0,0,0],max=[7,0,7],traction=[0,2,0]}", 49.0),
        ] {
            let s = parse(&[
                jitter,
                &format!("loads=[{load}]"),
                "boundary={}",
                "reference.kind=\"none\"",
            ])
            .unwrap();
            let p = s.particles().unwrap();
            let (_, exact, sampled, _) = sample_traction(&p, &s.loads[0]);
            for i in 0..3 {
                // ≤ 225 cells, areas ≤ 0.25: rounding ≤ 256 ε |resultant|.
                let tol = 256.0 * f64::EPSILON * exact[i].abs().max(1.0);
                assert!((sampled[i] - exact[i]).abs() <= tol, "{load}: {sampled:?} vs {exact:?}");
            }
            let t = match &s.loads[0] {
                spm::scene::spec::LoadSpec::Traction { traction, .. } => *traction,
            };
            for i in 0..3 {
                assert!((exact[i] - t[i] * area).abs() <= 1e-12 * area, "{load}");
            }
        }
    }
}

fn small(name: &str, extra: &[&str]) -> (SceneSpec, RunOptions) {
    let mut o = vec![
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}]",
        "receivers=[{name=\"centre\",position=[2,2,0]},{name=\"side\",position=[3,2,0]}]",
        "time.duration=3",
    ];
    o.extend_from_slice(extra);
    let spec = parse(&o).unwrap();
    let mut opts = RunOptions::new(out_dir(name));
    opts.quiet = true;
    (spec, opts)
}

fn read_csv(path: &std::path::Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn end_to_end_small_scene_writes_finite_outputs_of_the_right_shape() {
    let (spec, opts) = small("e2e", &[]);
    let s = run(&spec, &opts).unwrap();
    assert_eq!(s.status, "completed");
    assert_eq!(s.particles, 729);
    let rows_expected = (3.0 / s.dt).ceil() as usize + 1;
    for name in ["centre", "side"] {
        for file in [format!("{name}.csv"), format!("{name}.smoothed.csv")] {
            let (h, rows) = read_csv(&opts.out.join("receivers").join(&file));
            assert_eq!(h, "t,ux,uy,uz,vx,vy,vz");
            assert_eq!(rows.len(), rows_expected, "{file}");
            assert!(rows
                .iter()
                .all(|r| r.len() == 7 && r.iter().all(|x| x.is_finite())));
            assert_eq!(rows[0][0], 0.0);
            assert!((rows.last().unwrap()[0] - (rows_expected - 1) as f64 * s.dt).abs() < 1e-12);
        }
        // The reference is on the comparison grid t_k = k Δs up to the run's end.
        let (h, rows) = read_csv(&opts.out.join("analytic").join(format!("{name}.csv")));
        assert_eq!(h, "t,uz,vz");
        let ds = s.comparison.unwrap().sample_interval;
        assert_eq!(ds, 0.005, "1/400 of the triangle's period 2");
        assert_eq!(rows.len(), (3.0 / ds).round() as usize + 1);
        assert!(rows.iter().enumerate().all(|(k, r)| r[0] == k as f64 * ds));
        let m = s.results.receivers[name].metrics.as_ref().unwrap();
        assert!(m.rel_l2.is_finite() && m.peak_ratio > 0.0);
    }
    // The load pushes into the medium: the centre first moves in +x3.
    let (_, rows) = read_csv(&opts.out.join("receivers/centre.smoothed.csv"));
    assert!(rows[1][6] > 0.0 && rows[1][4] == 0.0 && rows[1][5] == 0.0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(opts.out.join("summary.json")).unwrap())
            .unwrap();
    for key in [
        "dt",
        "steps",
        "particles",
        "nnz",
        "wall_seconds",
        "peak_memory_bytes",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!(json["receivers"]["centre"]["vz_rel_l2_0_6"].is_f64());
    assert!(opts.out.join("vz.png").exists());
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (spec, mut a) = small("threads-seq", &["output.plots=false"]);
    a.par = Par::Seq;
    run(&spec, &a).unwrap();
    let (_, b) = small("threads-par", &["output.plots=false"]);
    run(&spec, &b).unwrap();
    for f in [
        "receivers/centre.csv",
        "receivers/side.smoothed.csv",
        "analytic/side.csv",
    ] {
        assert_eq!(
            std::fs::read(a.out.join(f)).unwrap(),
            std::fs::read(b.out.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn an_unstable_step_is_refused_with_the_critical_value() {
    let (spec, opts) = small("unstable", &["time.dt=10"]);
    let e = run(&spec, &opts).unwrap_err();
    assert!(matches!(e, RunError::Unstable { .. }), "{e}");
    assert!(e.to_string().contains("critical step"), "{e}");
}

#[test]
fn a_diverging_run_stops_naming_where_and_keeps_its_records() {
    // 1.5 Δt_c, forced, no filter and no dashpots: the state explodes.
    let (spec, opts) = small(
        "diverge",
        &[
            "time.dt=\"auto\"",
            "time.safety=1.5",
            "time.allow_unstable=true",
            "time.duration=1000",
            "filter.alpha=0",
            "boundary={}",
            "output.plots=false",
        ],
    );
    let e = run(&spec, &opts).unwrap_err();
    let RunError::Diverged { step, particle, .. } = e else {
        panic!("{e}");
    };
    assert!(step > 1 && particle < 729);
    let msg = e.to_string();
    assert!(msg.contains("particle") && msg.contains("step"), "{msg}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(opts.out.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["status"], "diverged");
    let (_, rows) = read_csv(&opts.out.join("receivers/centre.csv"));
    assert!(!rows.is_empty() && rows.len() < step as usize);
}

#[test]
fn a_fixed_face_holds_its_prescribed_displacement() {
    // z_max fixed with g = (0, 0, 0.01) from t = 0 (eq. 30): on the face away from its
    // edges every boundary neighbour is on the face and F^A = 1, so u = g exactly
    // (S A_a Σ_b W_ab = F^A = 1, to rounding); at an edge eq. 30 gives F^A · (share of the
    // boundary kernel sum on the face) < 1.
    let (spec, opts) = small(
        "fixed",
        &[
            "boundary.z_max=\"fixed\"",
            "displacements=[{face=\"z_max\",displacement=[0,0,0.01]}]",
            "receivers=[{name=\"face\",position=[2,2,4]},{name=\"edge\",position=[0,2,4]},{name=\"inside\",position=[2,2,2]}]",
            "reference.kind=\"none\"",
            "output.plots=false",
        ],
    );
    run(&spec, &opts).unwrap();
    let (_, face) = read_csv(&opts.out.join("receivers/face.smoothed.csv"));
    for r in &face {
        assert!((r[3] - 0.01).abs() < 1e-15, "u_z = {}", r[3]);
        assert_eq!((r[1], r[2]), (0.0, 0.0));
    }
    let (_, edge) = read_csv(&opts.out.join("receivers/edge.smoothed.csv"));
    assert!(edge.iter().all(|r| r[3] > 0.0 && r[3] < 0.01));
    let (_, inside) = read_csv(&opts.out.join("receivers/inside.smoothed.csv"));
    assert!(
        inside.last().unwrap()[3] != 0.0,
        "the prescribed motion propagates inside"
    );
    // Fixed at zero (no [[displacements]]): exactly still.
    let (spec, opts) = small(
        "fixed0",
        &[
            "boundary.z_max=\"fixed\"",
            "receivers=[{name=\"face\",position=[2,2,4]}]",
            "reference.kind=\"none\"",
            "output.plots=false",
        ],
    );
    run(&spec, &opts).unwrap();
    let (_, face) = read_csv(&opts.out.join("receivers/face.smoothed.csv"));
    assert!(face.iter().all(|r| r[1..].iter().all(|&x| x == 0.0)));
}

#[test]
fn body_forces_act_on_their_region_only() {
    use spm::assembly::{assemble_run, AssemblyParams, LocalContext};
    let spec = parse(&[
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "loads=[]",
        "receivers=[]",
        "reference.kind=\"none\"",
        "material.rho=2",
        "body_forces=[{force=[0,0,-3],min=[0,0,0],max=[4,4,1]}]",
    ])
    .unwrap();
    let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let local = LocalContext::new(&spec, &p, &ops, Par::Seq).unwrap();
    let (terms, _) =
        spm::run::forcing::forcing(&spec, &p, &ops, &local, std::path::Path::new(".")).unwrap();
    assert_eq!(terms.len(), 1);
    // Layers x3 = 0, 0.5, 1: 3 × 81 particles, z component only, f/ρ = −1.5.
    assert_eq!(terms[0].entries.len(), 3 * 81);
    for &(k, v) in &terms[0].entries {
        let a = k as usize / 3;
        assert_eq!(k % 3, 2);
        assert!(p.positions[a].z <= 1.0);
        assert_eq!(v, -1.5);
    }
    assert_eq!(
        terms[0].time.value(0.0),
        1.0,
        "default time function: a step at t = 0"
    );
}

#[test]
fn both_filter_levels_run_and_differ() {
    let (spec, a) = small("levels-new", &["output.plots=false"]);
    run(&spec, &a).unwrap();
    let (spec, b) = small(
        "levels-both",
        &["output.plots=false", "filter.levels=\"both\""],
    );
    run(&spec, &b).unwrap();
    let x = std::fs::read(a.out.join("receivers/centre.csv")).unwrap();
    let y = std::fs::read(b.out.join("receivers/centre.csv")).unwrap();
    assert_ne!(x, y, "filter.levels = \"both\" must change the result");
}

#[test]
fn energy_is_sampled_when_asked() {
    let (spec, opts) = small(
        "energy",
        &[
            "output.energy_every=2",
            "output.plots=false",
            "filter.alpha=0",
            "boundary={}",
        ],
    );
    let s = run(&spec, &opts).unwrap();
    let (h, rows) = read_csv(&opts.out.join("energy.csv"));
    assert_eq!(h, "t,kinetic,potential,total");
    assert_eq!(rows.len() as u64, s.steps.div_ceil(2));
    assert!(rows
        .iter()
        .all(|r| r.iter().all(|x| x.is_finite()) && r[1] >= 0.0));
    assert_eq!(s.results.energy.unwrap().samples, rows.len());
}

#[test]
fn plane_wave_reference_is_dalembert() {
    // P column: v_z(x3, t) = f(t − x3/c_p)/(ρ c_p), peak 1/√3 at t = x3/c_p + 1.
    let text = std::fs::read_to_string("crates/spm-scene/scenes/column_p.toml").unwrap();
    let spec = SceneSpec::parse_with_overrides(
        &text,
        &["time.duration=6".into(), "output.plots=false".into()],
    )
    .unwrap();
    let mut opts = RunOptions::new(out_dir("column"));
    opts.quiet = true;
    let s = run(&spec, &opts).unwrap();
    let (h, rows) = read_csv(&opts.out.join("analytic/z2.5.csv"));
    assert_eq!(h, "t,uz,vz");
    let c = 3f64.sqrt();
    for r in &rows {
        let tau = r[0] - 2.5 / c;
        let f = if tau <= 0.0 || tau >= 2.0 {
            0.0
        } else if tau < 1.0 {
            tau
        } else {
            2.0 - tau
        };
        assert!((r[2] - f / c).abs() < 1e-15, "t = {}", r[0]);
    }
    // Causality of the computed wave: nothing before the kernel support (2h = 1) can reach.
    let (_, num) = read_csv(&opts.out.join("receivers/z2.5.smoothed.csv"));
    for r in num.iter().filter(|r| r[0] < (2.5 - 1.0) / c - s.dt) {
        assert!(r[6].abs() < 1e-3, "t = {}: v_z = {}", r[0], r[6]);
    }
    assert!(s.results.receivers["z2.5"]
        .metrics
        .as_ref()
        .unwrap()
        .reflection_coefficient
        .is_some());
}

#[test]
fn cli_runs_the_default_scene_and_a_scene_file_with_a_csv_load() {
    // `spm run` without a scene: the paper's test.
    let out = out_dir("cli-default");
    let store = out_dir("cli-store");
    let st = store.to_str().unwrap();
    spm::cli::run([
        "spm",
        "run",
        "--quiet",
        "--store",
        st,
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["particles"], 3375);
    for r in ["centre", "x5", "x6"] {
        assert!(json["receivers"][r]["vz_rel_l2_0_6"].as_f64().unwrap() > 0.0);
        assert!(out.join(format!("receivers/{r}.csv")).exists());
    }
    assert!(out.join("vz.png").exists() && out.join("vz_deconvolution.png").exists());

    // A scene file whose load is a CSV table equal to the triangle, path relative to the
    // scene file: the same receivers as the triangle to rounding.
    let dir = out_dir("cli-csv");
    std::fs::create_dir_all(dir.join("tables")).unwrap();
    std::fs::write(dir.join("tables/f.csv"), "t,f\n0,0\n1,1\n2,0\n").unwrap();
    let spec = parse(&[
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1],time={type=\"csv\",file=\"tables/f.csv\"}}]",
        "receivers=[{name=\"c\",position=[2,2,0]}]",
        "reference.kind=\"none\"",
        "time.duration=3",
        "output.plots=false",
    ])
    .unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, spec.to_toml()).unwrap();
    let (a, b) = (dir.join("out-csv"), dir.join("out-tri"));
    spm::cli::run([
        "spm",
        "run",
        "--quiet",
        scene.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ])
    .unwrap();
    let tri = spec.to_toml().replace(
        "type = \"csv\"\nfile = \"tables/f.csv\"",
        "type = \"triangle\"\npeak_time = 1.0",
    );
    assert_ne!(tri, spec.to_toml(), "the scene text names the CSV table");
    std::fs::write(dir.join("tri.toml"), tri).unwrap();
    spm::cli::run([
        "spm",
        "run",
        "--quiet",
        "--no-store",
        dir.join("tri.toml").to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ])
    .unwrap();
    let (_, x) = read_csv(&a.join("receivers/c.csv"));
    let (_, y) = read_csv(&b.join("receivers/c.csv"));
    let scale = y.iter().map(|r| r[6].abs()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    for (r, s) in x.iter().zip(&y) {
        for c in 1..7 {
            assert!((r[c] - s[c]).abs() <= 1e-12 * scale, "t = {}", r[0]);
        }
    }
    // A missing table is an error naming the key and the file.
    std::fs::remove_file(dir.join("tables/f.csv")).unwrap();
    let e = spm::cli::run([
        "spm",
        "run",
        "--quiet",
        scene.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ])
    .unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("loads[0].time.file") && msg.contains("f.csv"),
        "{msg}"
    );
}

/// Receivers record one row each: two exact receivers whose nearest particle is the same
/// record their own positions (they were refused while the row was the particle's).
#[test]
fn exact_receivers_sharing_a_nearest_particle_record_their_own_fields() {
    let (spec, opts) = small(
        "shared",
        &[
            "formulation.variant=galerkin",
            "receivers=[{name=\"a\",position=[2,2,0]},{name=\"b\",position=[2.1,2.05,0]}]",
        ],
    );
    let s = run(&spec, &opts).unwrap();
    let (a, b) = (&s.results.receivers["a"], &s.results.receivers["b"]);
    assert_eq!(a.particle, b.particle);
    assert_eq!(b.position, [2.1, 2.05, 0.0]);
    let (_, ra) = read_csv(&opts.out.join("receivers/a.csv"));
    let (_, rb) = read_csv(&opts.out.join("receivers/b.csv"));
    let (_, sa) = read_csv(&opts.out.join("receivers/a.smoothed.csv"));
    let (_, sb) = read_csv(&opts.out.join("receivers/b.smoothed.csv"));
    assert_eq!(sa, sb, "the raw series is the shared particle's");
    assert_ne!(ra, rb, "each receiver's field at its own position");
    assert!(a.metrics.is_some() && b.metrics.is_some());
}
