//! `operators.storage` and `operators.precision`: every storage of L multiplies as the
//! blocks it holds, at any thread count and for any number of load cases.
//!
//! - `symmetric` rebuilds each 6-value block into the same 9 values, so its product equals
//!   the 9-value product bit for bit (`f64`, and `f32` against the `f32` blocks);
//! - `stencil` replaces a row by the shared stencil when every value is within
//!   τ = [`STENCIL_TOLERANCE`] × max|L| of it, so each entry moves by at most
//!   τ Σ_b (|x_b0| + |x_b1| + |x_b2|) over the row's blocks (plus the rounding of the sums:
//!   the bound carries a factor 1 + 1e-10 and an absolute 64 ε max|L| Σ|x|);
//! - case q of a k-case product equals the one-case product of case q bit for bit.

use spm::assembly::{assemble_run, AssemblyParams};
use spm::core::{BlockCsr, Par, SplitMix64, StepMatrix, Storage, STENCIL_TOLERANCE};
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};

fn system(overrides: &[&str]) -> BlockCsr {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).expect("valid scene");
    assemble_run(&spec, AssemblyParams::default())
        .expect("assembles")
        .1
        .system
}

fn product(m: &StepMatrix, x: &[f64], k: usize, par: Par) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    m.mul_multi_scaled(x, &mut y, k, 1.0, par);
    y
}

/// The three operators: the paper's at h/dx 1 and 1.5, galerkin's default, at 13³; and the
/// number of rows at least `depth` lattice steps from every face, which the stencil must
/// hold (the rows whose blocks see no boundary).
const CASES: [(&[&str], usize); 3] = [
    (
        &[
            "formulation.variant=paper",
            "lattice.n=13",
            "kernel.h_over_dx=1.0",
        ],
        2,
    ),
    (
        &[
            "formulation.variant=paper",
            "lattice.n=13",
            "kernel.h_over_dx=1.5",
        ],
        4,
    ),
    (&["lattice.n=13"], 4),
];

#[test]
fn every_storage_multiplies_as_the_blocks_it_holds() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for (overrides, depth) in CASES {
        let l = system(overrides);
        let n = 3 * l.nrows();
        let max_l = l
            .blocks()
            .iter()
            .flat_map(|b| b.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let mut rng = SplitMix64::new(11);
        let x: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
        // τ Σ|x| over each row's blocks.
        let row_abs: Vec<f64> = (0..l.nrows())
            .flat_map(|a| {
                let s: f64 = l
                    .row(a)
                    .map(|(b, _)| x[3 * b].abs() + x[3 * b + 1].abs() + x[3 * b + 2].abs())
                    .sum();
                [s; 3]
            })
            .collect();
        for f32 in [false, true] {
            let reference = product(
                &StepMatrix::build(&l, Storage::Blocks, f32, Par::Seq),
                &x,
                1,
                Par::Seq,
            );
            for storage in [Storage::Blocks, Storage::Symmetric, Storage::Stencil] {
                let m = StepMatrix::build(&l, storage, f32, Par::Rayon);
                let what = format!("{overrides:?} {}", m.describe());
                let y = product(&m, &x, 1, Par::Seq);
                match storage {
                    Storage::Stencil => {
                        for i in 0..n {
                            let bound = STENCIL_TOLERANCE * max_l * row_abs[i] * (1.0 + 1e-10)
                                + 64.0 * f64::EPSILON * max_l * row_abs[i];
                            assert!(
                                (y[i] - reference[i]).abs() <= bound,
                                "{what}: entry {i} {} vs {} (bound {bound:e})",
                                y[i],
                                reference[i]
                            );
                        }
                    }
                    _ => assert!(y == reference, "{what}: not bit-identical to blocks"),
                }
                // Threads: the rayon product at 2 threads equals the serial one.
                let y2 = pool.install(|| product(&m, &x, 1, Par::Rayon));
                assert!(y2 == y, "{what}: 2 threads differ from 1");
                // k cases: case q of the k-case product is the one-case product of case q.
                for k in [2, 3, 4, 8, 16] {
                    let xs: Vec<Vec<f64>> = (0..k)
                        .map(|q| x.iter().map(|v| v * (1.0 + q as f64 / 7.0)).collect())
                        .collect();
                    let xk: Vec<f64> = (0..n).flat_map(|i| xs.iter().map(move |c| c[i])).collect();
                    let yk = pool.install(|| product(&m, &xk, k, Par::Rayon));
                    for (q, xq) in xs.iter().enumerate() {
                        let y1 = product(&m, xq, 1, Par::Seq);
                        assert!(
                            (0..n).all(|i| yk[i * k + q] == y1[i]),
                            "{what}: case {q} of {k} differs from its one-case product"
                        );
                    }
                }
            }
            // The symmetric storage holds every block in 6 values (the assembled blocks are
            // exactly symmetric), and the stencil every row that sees no face.
            if let StepMatrix::Sym64(s) = StepMatrix::build(&l, Storage::Symmetric, false, Par::Seq)
            {
                assert_eq!(
                    s.blocks().0,
                    s.blocks().1,
                    "{overrides:?}: a non-symmetric block"
                );
            }
            let side = 13 - 2 * depth;
            let st =
                spm::core::StencilBlockCsr::<f64>::from_blocks(&l, STENCIL_TOLERANCE, Par::Seq);
            assert_eq!(
                st.stencil_rows(),
                side * side * side,
                "{overrides:?}: stencil rows (deviation {:e})",
                st.deviation()
            );
        }
    }
}

/// An assembly streams its rows into the stencil storage a chunk at a time
/// ([`StencilBuilder`]): whatever the chunks (single rows, lattice planes, uneven runs) and
/// the thread count, the result equals the storage built from the whole matrix, f64 and f32.
#[test]
fn the_stencil_built_from_chunks_equals_the_one_built_from_the_matrix() {
    use spm::core::{StencilBlockCsr, StencilBuilder};
    fn chunk(l: &BlockCsr, rows: std::ops::Range<usize>) -> BlockCsr {
        let (s, e) = (l.row_ptr()[rows.start], l.row_ptr()[rows.end]);
        let ptr = l.row_ptr()[rows.start..=rows.end]
            .iter()
            .map(|p| p - s)
            .collect();
        BlockCsr::try_from_parts(
            rows.len(),
            l.ncols(),
            ptr,
            l.cols()[s..e].to_vec(),
            l.blocks()[s..e].to_vec(),
        )
        .expect("a chunk of a valid matrix")
    }
    fn chunked<T: spm::core::BlockValue>(
        l: &BlockCsr,
        cuts: &[usize],
        par: Par,
    ) -> StencilBlockCsr<T> {
        let mut b = StencilBuilder::<T>::new(l.nrows(), l.ncols(), STENCIL_TOLERANCE);
        for w in cuts.windows(2) {
            b.push(&chunk(l, w[0]..w[1]), par);
        }
        b.finish()
    }
    for (overrides, _) in CASES {
        let l = system(overrides);
        let n = l.nrows();
        let plane = 13 * 13;
        let planes: Vec<usize> = (0..=n).step_by(plane).collect();
        let uneven: Vec<usize> = [0, 1, 7, 500, 501, 1200, n - 3, n].into();
        let rows: Vec<usize> = (0..=n).collect();
        let whole = StencilBlockCsr::<f64>::from_blocks(&l, STENCIL_TOLERANCE, Par::Seq);
        let whole32 = StencilBlockCsr::<f32>::from_blocks(&l, STENCIL_TOLERANCE, Par::Seq);
        assert!(
            whole.classes() > 1 && whole.class_rows() > n / 2,
            "{overrides:?}"
        );
        for (cuts, par) in [
            (&planes, Par::Rayon),
            (&uneven, Par::Seq),
            (&rows, Par::Seq),
        ] {
            assert!(
                chunked::<f64>(&l, cuts, par) == whole,
                "{overrides:?}: f64, {} chunks",
                cuts.len() - 1
            );
            assert!(
                chunked::<f32>(&l, cuts, par) == whole32,
                "{overrides:?}: f32, {} chunks",
                cuts.len() - 1
            );
        }
    }
}

/// galerkin's assembly written straight into the stencil storage (`SystemTarget::Stencil`,
/// L never held as blocks) is the storage converted from L's blocks, bit for bit: the
/// default scene, with a symmetry plane (folded shape functions) and with a transmitting
/// face, f64 and f32, at 1 and 2 threads.
#[test]
fn galerkin_assembled_into_the_stencil_equals_its_blocks_converted() {
    use spm::assembly::{assemble_run_into, SystemTarget};
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool");
    for overrides in [
        &["lattice.n=11"][..],
        &["lattice.n=11", "boundary.x_min=\"symmetry\""],
        &["lattice.n=11", "boundary.z_max=\"transmitting\""],
    ] {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).expect("valid scene");
        let l = assemble_run(&spec, AssemblyParams::default())
            .expect("assembles")
            .1
            .system;
        for f32 in [false, true] {
            let converted = StepMatrix::build(&l, Storage::Stencil, f32, Par::Rayon);
            for par in [Par::Seq, Par::Rayon] {
                let ops = pool
                    .install(|| {
                        assemble_run_into(
                            &spec,
                            AssemblyParams {
                                par,
                                ..Default::default()
                            },
                            SystemTarget::Stencil { f32 },
                        )
                    })
                    .expect("assembles")
                    .1;
                assert_eq!(ops.system.nnz_blocks(), 0, "{overrides:?}: blocks held");
                assert!(
                    ops.stepping.as_ref() == Some(&converted),
                    "{overrides:?} f32 {f32} {par:?}: differs from the converted blocks"
                );
            }
        }
    }
}

/// The README's account of the stencil storage of galerkin's default scene: 197 classes and
/// 388 explicit rows at 21³ (as at 128³: the classes of the layers under the faces do not
/// grow with the lattice), so 95.8 % of the rows have a class.
#[test]
fn galerkin_s_stencil_has_197_classes_and_388_explicit_rows() {
    use spm::assembly::{assemble_run_into, SystemTarget};
    let o = vec!["lattice.n=21".to_string()];
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).expect("valid scene");
    let ops = assemble_run_into(
        &spec,
        AssemblyParams::default(),
        SystemTarget::Stencil { f32: false },
    )
    .expect("assembles")
    .1;
    let Some(StepMatrix::Stencil64(st)) = ops.stepping else {
        panic!("not assembled into the stencil storage")
    };
    assert_eq!(st.classes(), 197, "classes");
    assert_eq!(st.nrows() - st.class_rows(), 388, "explicit rows");
    assert_eq!(st.stencil_rows(), 13 * 13 * 13, "the interior class");
}

/// Tolerance 0 drops only zero blocks: the stencil product is then the blocks' bit for bit.
/// (An assembled L repeats no row exactly — its interior rows differ by rounding — so the
/// operator is a lattice Laplacian-like band whose rows repeat exactly: a 20³ lattice,
/// neighbours within one step, the interior rows one class, the rows of each face, edge and
/// corner another.)
#[test]
fn the_exact_stencil_is_bit_identical() {
    let n = 20usize;
    let mut rng = SplitMix64::new(5);
    let values: Vec<[f64; 9]> = (0..27)
        .map(|_| std::array::from_fn(|_| rng.next_symmetric()))
        .collect();
    let rows: Vec<Vec<(u32, spm::core::Mat3)>> = (0..n * n * n)
        .map(|a| {
            let (i, j, k) = ((a % n) as i64, ((a / n) % n) as i64, (a / (n * n)) as i64);
            let mut row = Vec::new();
            for (t, (dk, dj, di)) in (-1..=1)
                .flat_map(|dk| (-1..=1).flat_map(move |dj| (-1..=1).map(move |di| (dk, dj, di))))
                .enumerate()
            {
                let (p, q, r) = (i + di, j + dj, k + dk);
                let inside = |v: i64| (0..n as i64).contains(&v);
                if inside(p) && inside(q) && inside(r) {
                    let b = (p + n as i64 * (q + n as i64 * r)) as u32;
                    row.push((b, spm::core::Mat3::from_row_slice(&values[t])));
                }
            }
            row
        })
        .collect();
    let l = BlockCsr::from_rows(n * n * n, rows);
    let st = spm::core::StencilBlockCsr::<f64>::from_blocks(&l, 0.0, Par::Rayon);
    assert_eq!(st.stencil_rows(), (n - 2).pow(3), "the interior class");
    // Every row but the 8 corners, each a class of one row (stored explicitly).
    assert_eq!(st.class_rows(), n * n * n - 8, "the rows with a class");
    assert_eq!(st.deviation(), 0.0);
    let m = StepMatrix::Stencil64(st);
    let x: Vec<f64> = (0..3 * l.nrows()).map(|_| rng.next_symmetric()).collect();
    let mut y = vec![0.0; x.len()];
    l.mul_vec(&x, &mut y, Par::Seq);
    assert!(product(&m, &x, 1, Par::Rayon) == y);
    assert!(product(&m, &x, 1, Par::Seq) == y);
}

/// The lattice kernel (the stencil storage's one-case product, runs of 8 stencil rows at
/// once on x split by component) sums every row as the row-by-row kernel does: on lattices
/// whose interior runs hold several groups, its product equals case 0 of the two-case
/// product (the row-by-row kernel) bit for bit, at 1 and 2 threads, f64 and f32.
#[test]
fn the_lattice_kernel_gives_the_row_kernel_s_bits() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for o in [
        &["lattice.n=25"][..],
        &["formulation.variant=paper", "lattice.n=21"][..],
    ] {
        let l = system(o);
        let n = 3 * l.nrows();
        let mut rng = SplitMix64::new(3);
        let x: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
        let x2: Vec<f64> = x.iter().flat_map(|&v| [v, -v]).collect();
        for f32 in [false, true] {
            let m = StepMatrix::build(&l, Storage::Stencil, f32, Par::Rayon);
            if let StepMatrix::Stencil64(st) = &m {
                // At least two full groups of 8 per interior x-line.
                let side = (st.stencil_rows() as f64).cbrt().round() as usize;
                assert!(side >= 16, "{o:?}: interior runs of {side}");
                assert!(st.classes() > 1, "{o:?}: the face rows have classes too");
            }
            let one = product(&m, &x, 1, Par::Seq);
            let two = product(&m, &x2, 2, Par::Seq);
            assert!(
                (0..n).all(|i| one[i].to_bits() == two[2 * i].to_bits()),
                "{o:?} {}: the lattice kernel's bits differ",
                m.describe()
            );
            let threads = pool.install(|| product(&m, &x, 1, Par::Rayon));
            assert!(threads == one, "{o:?}: 2 threads differ");
        }
    }
}

/// A run with `storage = "symmetric"` writes the same receivers as with `blocks`, byte for
/// byte; `stencil` within 1e-12 of the peak.
#[test]
fn runs_in_every_storage_record_the_same_receivers() {
    use spm::run::{run, RunOptions};
    let mut traces = Vec::new();
    for storage in ["blocks", "symmetric", "stencil"] {
        let o = vec![
            "lattice.n=9".to_string(),
            "time.duration=2".to_string(),
            format!("operators.storage=\"{storage}\""),
        ];
        let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
        let out = super::common::scratch(&format!("storage-{storage}"));
        let mut opts = RunOptions::new(&out);
        opts.quiet = true;
        let s = run(&spec, &opts).unwrap();
        assert_eq!(s.storage.name(), storage);
        traces.push(std::fs::read_to_string(out.join("receivers").join("centre.csv")).unwrap());
    }
    assert_eq!(
        traces[0], traces[1],
        "symmetric storage changed the receivers"
    );
    let numbers = |t: &str| -> Vec<f64> {
        t.lines()
            .skip(1)
            .flat_map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (a, c) = (numbers(&traces[0]), numbers(&traces[2]));
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(a.iter().zip(&c).all(|(p, q)| (p - q).abs() <= 1e-12 * peak));
}

/// A time step allocates nothing, in every storage, with the load, the dashpots and k = 1
/// or 4 cases (the calling thread's allocations, `Par::Seq`).
#[test]
fn a_step_allocates_nothing() {
    use spm::assembly::LocalContext;
    use spm::run::system::{CaseTerms, OperatorSystem};
    use spm::time::{Integrator, SecondOrderSystem};
    let o = vec!["lattice.n=9".to_string(), "filter.alpha=0".to_string()];
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let local = LocalContext::new(&spec, &p, &ops, Par::Seq).unwrap();
    let (terms, _) =
        spm::run::forcing::forcing(&spec, &p, &ops, &local, std::path::Path::new(".")).unwrap();
    for (storage, f32) in spm::studies::bench::bandwidth::STORAGES {
        for k in [1, 4] {
            let cases: Vec<CaseTerms> = (0..k)
                .map(|_| CaseTerms {
                    forcing: terms.clone(),
                    prescribed: None,
                })
                .collect();
            let m = StepMatrix::build(&ops.system, storage, f32, Par::Seq);
            let sys = OperatorSystem::new(&ops, 1.0, &cases, spec.filter.levels, Par::Seq)
                .with_stepping(Some(m));
            let mut cd = Integrator::central_difference(0.01, sys.dofs());
            let mut s = cd.start(&sys, vec![0.0; sys.dofs()], &vec![0.0; sys.dofs()]);
            cd.step(&sys, &mut s).unwrap();
            let before = crate::counting::allocations();
            for _ in 0..10 {
                cd.step(&sys, &mut s).unwrap();
            }
            let made = crate::counting::allocations() - before;
            assert_eq!(
                made, 0,
                "{storage:?} f32 {f32}, k = {k}: {made} allocations in 10 steps"
            );
            assert!(s.u.iter().any(|&v| v != 0.0), "the load moved nothing");
        }
    }
}

/// `spm bench` on a tiny lattice of each formulation: every storage at 1 and 2 threads
/// reaches kernels.csv, the bit-identical storages report a difference of exactly 0 and the
/// others one below their bound (stencil 1e-12, f32 1e-6 of max|y|), each row's fraction of
/// the binding limit is the larger of its two and names it, and every CSV has its rows.
#[test]
fn the_bench_reports_every_storage_and_its_difference() {
    let out = super::common::scratch("bench-tiny");
    spm::cli::run([
        "spm",
        "bench",
        "--sizes",
        "5",
        "--h-over-dx",
        "1.0",
        "--galerkin-sizes",
        "5",
        "--cases",
        "1,2",
        "--triad-len",
        "100000",
        "--repeats",
        "1",
        "--steps",
        "1",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let csv = std::fs::read_to_string(out.join("kernels.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows.len(),
        24,
        "2 formulations x 6 storages x 2 thread counts:\n{csv}"
    );
    for f in ["paper", "galerkin"] {
        assert_eq!(
            rows.iter().filter(|r| r[col("formulation")] == f).count(),
            12
        );
    }
    for r in &rows {
        let num = |name: &str| r[col(name)].parse::<f64>().unwrap();
        let (m, f) = (num("of_triad"), num("of_fma_peak"));
        assert!(m > 0.0 && f > 0.0, "{r:?}");
        assert_eq!(num("of_limit"), m.max(f));
        assert_eq!(r[col("bound")], if m >= f { "memory" } else { "FMA" });
        assert_eq!(num("fma"), 9.0 * num("blocks"));
    }
    for r in &rows {
        let (storage, diff) = (
            r[col("storage")],
            r[col("max_rel_diff")].parse::<f64>().unwrap(),
        );
        let bound = match storage {
            "blocks f64" | "symmetric f64" => 0.0,
            "stencil f64" => 1e-12,
            _ => 1e-6,
        };
        assert!(diff <= bound, "{storage}: {diff:e}");
    }
    for f in [
        "triad.csv",
        "fma.csv",
        "cases.csv",
        "assembly.csv",
        "bench.md",
    ] {
        assert!(
            std::fs::read_to_string(out.join(f))
                .unwrap()
                .lines()
                .count()
                > 2,
            "{f}"
        );
    }
}
