//! Property tests (proptest) on random boxes, lattices, h/dx and jitter: what must hold for
//! every scene, not only the ones the other tests chose.
//!
//! - galerkin's cells tile the box: Σ V_I = |Ω| to 1e-12 relative, jitter or not, and their
//!   faces tile each face of the box: Σ A_If over the particles of face f = |f| to 1e-12, so
//!   Σ A_I (the stored weights, summed over each particle's faces) = |∂Ω|;
//! - galerkin's stiffness is symmetric: V_a L_ab = (V_b L_ba)ᵀ with the lumped mass (γ = 0), to
//!   rounding (1e-12 of max |V L|);
//! - the block mat-vec equals sprs's CSR mat-vec of the same matrix: two summation orders of
//!   the row's m = 3 × (blocks in the row) products, so per entry within 2 γ_m Σ|L||x| with
//!   γ_m = m ε / (1 − m ε) (Higham, Accuracy and Stability of Numerical Algorithms, §4.2);
//! - a store entry loads back equal to what was saved;
//! - a scene printed and parsed again is the same scene.

use proptest::prelude::*;
use spm::assembly::{assemble_run, AssemblyParams};
use spm::core::Par;
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};

/// A random free box without loads or receivers: corner, extents, points per side, h/dx,
/// jitter, formulation.
fn scene(
    (corner, size, n, hdx, jitter, galerkin): ([f64; 3], [f64; 3], usize, f64, f64, bool),
) -> SceneSpec {
    let max: Vec<f64> = (0..3).map(|i| corner[i] + size[i]).collect();
    let o: Vec<String> = vec![
        format!(
            "formulation.variant={}",
            if galerkin { "galerkin" } else { "paper" }
        ),
        format!("domain.min=[{},{},{}]", corner[0], corner[1], corner[2]),
        format!("domain.max=[{},{},{}]", max[0], max[1], max[2]),
        format!("lattice.n={n}"),
        format!("lattice.jitter={jitter}"),
        format!("kernel.h_over_dx={hdx}"),
        "boundary={}".into(),
        "loads=[]".into(),
        "receivers=[]".into(),
        "reference.kind=\"none\"".into(),
        "deconvolution.method=\"none\"".into(),
    ];
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).expect("a valid random scene")
}

fn boxes() -> impl Strategy<Value = ([f64; 3], [f64; 3], usize, f64, f64, bool)> {
    (
        prop::array::uniform3(-5.0f64..5.0),
        prop::array::uniform3(0.5f64..4.0),
        4usize..8,
        // galerkin needs h/dx ≥ 0.6 on a regular lattice, more with jitter: 1.0–1.5.
        1.0f64..1.5,
        prop_oneof![Just(0.0), 0.0f64..0.1],
        any::<bool>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 24,
        // A fixed seed: the same 24 scenes at every run (CI must not be a lottery); change
        // it to explore others.
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_2026),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn galerkin_cells_tile_the_box(b in boxes()) {
        let spec = scene((b.0, b.1, b.2, b.3, b.4, true));
        let p = spec.particles().unwrap();
        let v: f64 = spm::assembly::galerkin::Cells::of(&p, 2).volumes().iter().sum();
        let exact = p.domain.volume();
        prop_assert!((v / exact - 1.0).abs() < 1e-12, "Σ V = {v}, |Ω| = {exact}");
    }

    #[test]
    fn galerkin_cell_faces_tile_the_faces(b in boxes()) {
        let spec = scene((b.0, b.1, b.2, b.3, b.4, true));
        let p = spec.particles().unwrap();
        let cells = spm::assembly::galerkin::Cells::of(&p, 2);
        let size = p.domain.size();
        for face in spm::scene::Face::ALL {
            let k = face.axis();
            let exact: f64 = (0..3).filter(|&a| a != k).map(|a| size[a]).product();
            let sum: f64 = p
                .boundary
                .iter()
                .enumerate()
                .filter(|(bi, _)| p.facets[*bi].iter().any(|f| f.face == face))
                .map(|(_, &a)| cells.face_area(p.lattice_index(a), face))
                .sum();
            prop_assert!((sum / exact - 1.0).abs() < 1e-12, "{face:?}: Σ A = {sum}, |f| = {exact}");
        }
        let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let total: f64 = ops.weights.area.iter().sum();
        let surface = 2.0 * (size[0] * size[1] + size[1] * size[2] + size[2] * size[0]);
        prop_assert!((total / surface - 1.0).abs() < 1e-12, "Σ A = {total}, |∂Ω| = {surface}");
    }

    #[test]
    fn galerkin_stiffness_is_symmetric(b in boxes()) {
        let mut spec = scene((b.0, b.1, b.2, b.3, b.4, true));
        spec.formulation.reciprocal_mass = 0.0;
        let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let (l, v) = (&ops.system, &ops.weights.volume);
        let scale = (0..l.nrows())
            .flat_map(|a| l.row(a).map(move |(_, m)| m.abs().max() * v[a]))
            .fold(0.0f64, f64::max);
        for a in 0..l.nrows() {
            for (b, m) in l.row(a) {
                let t = l.block(b, a).expect("the pattern is symmetric");
                let d = (m * v[a] - t.transpose() * v[b]).abs().max();
                prop_assert!(d <= 1e-12 * scale, "block ({a},{b}): {d:e} of {scale:e}");
            }
        }
    }

    #[test]
    fn the_block_matvec_equals_sprs(b in boxes(), seed in any::<u64>()) {
        let spec = scene(b);
        let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let l = &ops.system;
        let mut rng = spm::core::SplitMix64::new(seed);
        let x: Vec<f64> = (0..3 * l.ncols()).map(|_| rng.next_symmetric()).collect();
        let mut y = vec![0.0; x.len()];
        l.mul_vec(&x, &mut y, Par::Rayon);
        let mut z = vec![0.0; x.len()];
        sprs::prod::mul_acc_mat_vec_csr(l.to_sprs().view(), &x[..], &mut z[..]);
        let mut bound = vec![0.0; x.len()];
        for (r, c, v) in l.triplets() {
            bound[r] += (v * x[c]).abs();
        }
        for i in 0..x.len() {
            let m = 3.0 * (l.row_ptr()[i / 3 + 1] - l.row_ptr()[i / 3]) as f64;
            let gamma = m * f64::EPSILON / (1.0 - m * f64::EPSILON);
            prop_assert!((y[i] - z[i]).abs() <= 2.0 * gamma * bound[i], "entry {i}");
        }
    }

    #[test]
    fn a_store_entry_loads_back_equal(b in boxes()) {
        let spec = scene(b);
        let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let dir = super::common::scratch(&format!("prop-store-{}", std::process::id()));
        let store = spm::store::Store::new(&dir);
        let key = spm::store::key_of(&spec).unwrap();
        store.save(&key, &spec, &ops, 0.0).unwrap();
        let (loaded, _) = store.load(&key, p.len(), u64::MAX).unwrap().expect("just saved");
        prop_assert!(loaded.system == ops.system);
        prop_assert!(loaded.weights == ops.weights);
        prop_assert!(loaded.dashpot == ops.dashpot);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_printed_scene_parses_back_the_same(b in boxes()) {
        let spec = scene(b);
        let again = SceneSpec::parse(&spec.to_toml()).unwrap();
        prop_assert_eq!(again, spec);
    }
}
