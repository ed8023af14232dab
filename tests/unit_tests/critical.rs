//! The critical step, once per geometry: Lanczos' upper bound on max |λ(L)| against every
//! eigenvalue of L computed densely (an independent algorithm: faer's dense eigensolver),
//! the bound stored with the operators and read back by a store hit without an eigen-solve,
//! the store's streamed files, and the memory a run reports.

use spm::assembly::{ExtremeMethod, RunOperators};
use spm::core::Par;
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;
use spm::store::{obtain_operators, StorePolicy};

fn galerkin(o: &[&str]) -> SceneSpec {
    let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap()
}

fn operators(spec: &SceneSpec) -> RunOperators {
    obtain_operators(spec, &StorePolicy::Off, Default::default(), true)
        .unwrap()
        .1
}

/// max |λ(L)| from every eigenvalue of the dense L.
fn dense_max(ops: &RunOperators) -> f64 {
    spm::spectra::spectrum::dense_eigenvalues(&ops.system, 1.0)
        .iter()
        .map(|e| e.0.hypot(e.1))
        .fold(0.0, f64::max)
}

#[test]
fn lanczos_bounds_max_eig_from_above_within_its_tolerance_in_every_kind_of_scene() {
    let free = [
        "boundary.x_min=\"free\"",
        "boundary.x_max=\"free\"",
        "boundary.y_min=\"free\"",
        "boundary.y_max=\"free\"",
        "boundary.z_max=\"free\"",
    ];
    let layered = r#"materials=[{region={type="layer",z_min=0.0,z_max=2.5},material={c_p=2.0,c_s=1.0,rho=0.8}}]"#;
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (
            "free cube, reciprocal mass",
            [&free[..], &["lattice.n=7"]].concat(),
        ),
        (
            "free cube, lumped mass",
            [&free[..], &["lattice.n=7", "formulation.reciprocal_mass=0"]].concat(),
        ),
        ("Lamb box (transmitting faces)", vec!["lattice.n=8"]),
        (
            "quarter box, two symmetry planes",
            vec![
                "lattice.n=8",
                "boundary.x_min=\"symmetry\"",
                "boundary.y_min=\"antisymmetry\"",
            ],
        ),
        (
            "layered density and moduli",
            vec!["lattice.n=7", layered, "reference.kind=\"none\""],
        ),
        (
            "jittered lattice",
            vec!["lattice.n=7", "lattice.jitter=0.15", "kernel.h_over_dx=0.9"],
        ),
    ];
    for (name, o) in cases {
        let spec = galerkin(&o);
        let ops = operators(&spec);
        let e = ops.extreme.expect("computed with the operators");
        assert_eq!(e.method, ExtremeMethod::Lanczos, "{name}");
        let exact = dense_max(&ops);
        let over = e.bound / exact - 1.0;
        eprintln!(
            "{name}: exact {exact:.10e}, Ritz {:.10e}, bound {:.10e} ({over:+.2e}), {} products",
            e.estimate, e.bound, e.matvecs
        );
        assert!(
            e.bound >= exact * (1.0 - 1e-12),
            "{name}: bound below max|λ|"
        );
        assert!(
            e.estimate <= exact * (1.0 + 1e-12),
            "{name}: Ritz value above max|λ|"
        );
        assert!(
            over <= 2.0 * spm::spectra::critical::LANCZOS_TOLERANCE,
            "{name}: bound {over:e} above max|λ|"
        );
        assert!(e.gershgorin >= exact * (1.0 - 1e-12), "{name}");
    }
}

#[test]
fn the_paper_s_operator_keeps_power_iteration_and_its_number() {
    let spec = galerkin(&["formulation.variant=paper", "lattice.n=9"]);
    let ops = operators(&spec);
    let e = ops.extreme.unwrap();
    assert_eq!(e.method, ExtremeMethod::Power);
    let c = spm::spectra::critical::critical_step(&ops.system, 1.0, 1e-4, 400, Par::Rayon);
    assert_eq!(e.bound.to_bits(), c.lambda_max_abs.to_bits());
    assert_eq!(e.matvecs as usize, c.iterations);
}

#[test]
fn a_store_hit_reads_the_critical_step_and_solves_no_eigenproblem() {
    let dir = super::common::scratch("critical-store");
    let spec = galerkin(&["output.plots=false"]);
    let run = |name: &str| {
        let mut opts = spm::run::RunOptions::new(dir.join(name));
        opts.quiet = true;
        opts.store = StorePolicy::Use(spm::store::Store::new(dir.join("store")));
        spm::run::run(&spec, &opts).unwrap()
    };
    let (miss, hit) = (run("miss"), run("hit"));
    assert_eq!(miss.operators.source, "assembled_and_saved");
    assert_eq!(hit.operators.source, "store");
    assert!(miss.wall_seconds.critical_step > 0.0);
    assert_eq!(hit.wall_seconds.critical_step, 0.0);
    assert_eq!(
        miss.critical.lambda_max_abs.to_bits(),
        hit.critical.lambda_max_abs.to_bits()
    );
    assert_eq!(miss.dt.to_bits(), hit.dt.to_bits());
    // The 15³ Lamb box: about 24 products (power iteration took 352).
    assert!(hit.critical.iterations <= 40, "{}", hit.critical.iterations);
    // Δt_c from the bound: never above the Ritz value's.
    assert!(hit.critical.lambda_max_abs >= hit.critical.lambda_estimate);
    let phases = hit.wall_seconds.phases();
    assert!(phases.contains("critical step 0.00 s"), "{phases}");
}

#[test]
fn a_store_entry_is_streamed_to_and_from_its_file_with_the_bytes_of_encode() {
    use spm::store::format;
    let dir = super::common::scratch("critical-stream");
    let spec = galerkin(&["lattice.n=9"]);
    let ops = operators(&spec);
    let key = spm::store::key_of(&spec).unwrap();
    let path = dir.join("entry.bin");
    let mut f = std::fs::File::create(&path).unwrap();
    let len = format::write_file_as(&format::MAGIC, &mut f, &key, &ops).unwrap();
    drop(f);
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes, format::encode(&key, &ops));
    assert_eq!(len as usize, bytes.len());
    let mut f = std::fs::File::open(&path).unwrap();
    let (_, back): (_, RunOperators) =
        format::read_file_as(&format::MAGIC, &mut f, &key, u64::MAX).unwrap();
    assert_eq!(back, ops);
    // A flipped payload byte is refused by the checksum before anything is decoded.
    let mut bad = bytes.clone();
    let at = bad.len() - 100;
    bad[at] ^= 1;
    std::fs::write(&path, &bad).unwrap();
    let mut f = std::fs::File::open(&path).unwrap();
    match format::read_file_as::<RunOperators>(&format::MAGIC, &mut f, &key, u64::MAX) {
        Err(format::ReadError::Format(format::FormatError::Checksum)) => {}
        other => panic!("{:?}", other.map(|_| ())),
    }
}

#[test]
fn the_memory_report_accounts_the_operators_and_the_state() {
    let spec = galerkin(&["lattice.n=11", "output.plots=false"]);
    let (s, _) = super::common::run_quiet(&spec, "critical-memory");
    let m = &s.memory;
    // The default storage steps with the stored f64 blocks: the operators held are the
    // stored ones and the receivers' rows.
    assert_eq!(m.operators_bytes, s.operator_bytes);
    // Generalized-α: four levels and two work vectors over 3N unknowns, the dashpots, and
    // the load's forcing entries (12 bytes each).
    let dofs = 3 * s.particles;
    let base = 8 * dofs * 6 + 8 * dofs;
    assert!(
        m.state_bytes >= base && (m.state_bytes - base) % 12 == 0,
        "{} vs {base}",
        m.state_bytes
    );
    let peak = m.peak_memory_bytes.unwrap();
    assert!(peak >= (m.operators_bytes + m.state_bytes) as u64);
    assert_eq!(
        m.scratch_bytes.unwrap(),
        peak - (m.operators_bytes + m.state_bytes) as u64
    );
    assert_eq!(
        m.peak_bytes_per_particle.unwrap(),
        peak as f64 / s.particles as f64
    );
}

/// What `spm check` predicts (the assembly's `memory_estimate`, the number its `memory:` line
/// prints) against the peak resident memory of a run's own process (VmHWM, in its
/// summary.json) on a store miss, at three lattices of each formulation, and of galerkin
/// assembled straight into the stencil storage (`operators.storage = "stencil"`, no store):
/// within 20 %. A separate process each: the test binary's own peak is every test's.
#[test]
fn spm_check_predicts_a_run_s_peak_within_20_percent_at_three_sizes() {
    for (variant, storage, sizes) in [
        ("galerkin", "blocks", [15, 21, 27]),
        ("paper", "blocks", [15, 21, 27]),
        ("galerkin", "stencil", [15, 21, 27]),
    ] {
        for n in sizes {
            let set = [
                format!("formulation.variant={variant}"),
                format!("lattice.n={n}"),
                format!("operators.storage=\"{storage}\""),
                "time.duration=0.5".into(),
                "output.plots=false".into(),
                "reference.kind=none".into(),
            ];
            let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &set).unwrap();
            let target = spm::store::system_target(&spec, true, &Default::default());
            let predicted = spm::assembly::memory_estimate_into(&spec, target)
                .unwrap()
                .bytes as f64;
            let dir = super::common::scratch(&format!("critical-peak-{variant}-{storage}-{n}"));
            let mut args: Vec<String> = vec!["run".into(), "--no-store".into()];
            for s in &set {
                args.extend(["--set".into(), s.clone()]);
            }
            args.extend(["--out".into(), dir.to_string_lossy().into_owned()]);
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_spm"))
                .args(&args)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let summary: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                    .unwrap();
            let Some(peak) = summary["memory"]["peak_memory_bytes"].as_f64() else {
                eprintln!("no VmHWM on this system: the peak is not checked");
                return;
            };
            let r = peak / predicted;
            eprintln!(
                "{variant} {storage} {n}^3: predicted {:.1} MB, peak {:.1} MB, ratio {r:.3}",
                predicted / 1e6,
                peak / 1e6
            );
            assert!(
                (0.8..=1.2).contains(&r),
                "{variant} {storage} {n}^3: peak / predicted = {r}"
            );
        }
    }
}
