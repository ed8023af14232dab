//! Measurements behind `spm bench`: how close the stepping operator's mat-vec and a full
//! time step come to the machine's limits, its memory bandwidth and its FMA throughput, and
//! what each storage of L saves, for both formulations.
//!
//! - a STREAM triad `a = b + s c` (McCalpin 1995; 24 bytes per element, the STREAM count)
//!   on arrays far larger than the last-level cache, at 1 and at the pool's threads: the
//!   bandwidth a kernel that streams its operands can reach;
//! - the FMA throughput on independent accumulators at the same threads ([`super::peak`]):
//!   the rate a kernel that only computes can reach;
//! - the mat-vec `y = L x` of every storage ([`Storage`] × f64/f32; `stencil` at one case
//!   is the lattice kernel), at 1 and 2 threads: the bytes it must move (the stored arrays,
//!   x once and y once) over its time against the triad, its 9 FMA a block over its time
//!   against the FMA limit, and sprs's CSR mat-vec (serial) of the same matrix where it fits;
//! - a full central-difference step (the mat-vec, 1/ρ, the load, the dashpots, the update
//!   and the blow-up check) over one mat-vec;
//! - k load cases stepped together: time per step per case for k = 1, 2, 4, 8, 16;
//! - the assembly: blocks assembled per second, and the memory estimate made before it.
//!
//! Every timing is the best of several repeats (the least disturbed), on the embedded Lamb
//! scene at n³, filter off: with the paper's formulation at each h/dx, and with galerkin at
//! its default h/dx.

use super::peak::{fma_peak, FmaPeak};
use super::timing::bench_scene;
use rayon::prelude::*;
use serde::Serialize;
use spm_assembly::{assemble_run, available_memory, AssemblyParams, LocalContext};
use spm_core::{Par, Real, StepMatrix, Storage};
use spm_run::forcing;
use spm_run::system::{CaseTerms, OperatorSystem};
use spm_run::RunError;
use spm_scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm_time::{Integrator, SecondOrderSystem};
use std::path::Path;
use std::time::Instant;

/// Elements of each triad array: 2²⁶ (three arrays of 512 MiB, far above any cache).
pub const TRIAD_LEN: usize = 1 << 26;

/// Runs `f` in a rayon pool of `threads` threads.
fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
        .install(f)
}

/// Best wall seconds of `repeats` calls of `f` (after one warm-up call).
fn best_of(repeats: usize, mut f: impl FnMut()) -> f64 {
    f();
    (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// One measurement of the triad.
#[derive(Clone, Debug, Serialize)]
pub struct Triad {
    pub threads: usize,
    pub elements: usize,
    pub seconds: f64,
    /// 24 bytes per element (two reads, one write) per second, in GB/s.
    pub gb_s: f64,
}

/// The STREAM triad `a[i] = b[i] + s c[i]` on `len` elements at each thread count, best of
/// `repeats`. The arrays are first touched by the same threads that use them.
pub fn triad(len: usize, threads: &[usize], repeats: usize) -> Vec<Triad> {
    threads
        .iter()
        .map(|&t| {
            with_threads(t, || {
                const CHUNK: usize = 1 << 16;
                let make = |v: f64| -> Vec<f64> {
                    let mut a: Vec<f64> = Vec::with_capacity(len);
                    a.spare_capacity_mut().par_chunks_mut(CHUNK).for_each(|c| {
                        c.iter_mut().for_each(|x| {
                            x.write(v);
                        })
                    });
                    // SAFETY: every element was written above.
                    unsafe { a.set_len(len) };
                    a
                };
                let (mut a, b, c) = (make(0.0), make(1.0), make(2.0));
                let s = 3.0;
                let seconds = best_of(repeats, || {
                    a.par_chunks_mut(CHUNK)
                        .zip(b.par_chunks(CHUNK))
                        .zip(c.par_chunks(CHUNK))
                        .for_each(|((a, b), c)| {
                            for i in 0..a.len() {
                                a[i] = b[i] + s * c[i];
                            }
                        });
                    std::hint::black_box(&mut a);
                });
                assert_eq!(a[len / 2], 7.0, "triad result");
                Triad {
                    threads: t,
                    elements: len,
                    seconds,
                    gb_s: 24.0 * len as f64 / seconds / 1e9,
                }
            })
        })
        .collect()
}

/// One storage of L at one thread count.
#[derive(Clone, Debug, Serialize)]
pub struct KernelRow {
    /// `"paper"` or `"galerkin"`.
    pub formulation: String,
    pub n: usize,
    pub h_over_dx: f64,
    pub particles: usize,
    pub blocks: usize,
    /// `"blocks f64"`, `"symmetric f32"`, ...
    pub storage: String,
    pub threads: usize,
    /// Bytes of the stored arrays.
    pub operator_bytes: usize,
    /// What one mat-vec must move: the stored arrays, x once, y once.
    pub matvec_bytes: usize,
    pub matvec_s: f64,
    pub gb_s: f64,
    /// gb_s over the triad's at the same threads.
    pub of_triad: f64,
    /// 9 FMA a block (a 3×3 block on a 3-vector), whatever the storage.
    pub fma: f64,
    /// 10⁹ FMA per second of the mat-vec.
    pub gfma_s: f64,
    /// gfma_s over the FMA limit at the same threads.
    pub of_fma_peak: f64,
    /// The larger of of_triad and of_fma_peak: how close the kernel comes to the limit that
    /// binds it (the one whose lower bound on the time is the larger).
    pub of_limit: f64,
    /// `"memory"` or `"FMA"`: which limit binds.
    pub bound: String,
    /// sprs's serial CSR mat-vec of the same matrix over this one (NaN where sprs's copy
    /// would not fit in memory).
    pub vs_sprs: f64,
    /// One full step (filter off) over one mat-vec.
    pub step_s: f64,
    pub step_over_matvec: f64,
    /// matvec_s at 1 thread over this one.
    pub speedup: f64,
    /// max |y − y_blocks f64| / max |y_blocks f64| of the mat-vec.
    pub max_rel_diff: f64,
}

/// k load cases stepped together (blocks f64, the pool's threads).
#[derive(Clone, Debug, Serialize)]
pub struct CaseRow {
    pub formulation: String,
    pub n: usize,
    pub h_over_dx: f64,
    pub k: usize,
    pub matvec_s: f64,
    pub matvec_per_case_s: f64,
    pub step_s: f64,
    pub step_per_case_s: f64,
    /// step_per_case_s over its value at k = 1.
    pub relative: f64,
}

/// The assembly of the bench scene.
#[derive(Clone, Debug, Serialize)]
pub struct AssemblyRow {
    pub formulation: String,
    pub n: usize,
    pub h_over_dx: f64,
    pub particles: usize,
    pub blocks: usize,
    /// The estimate made before assembling (the memory check's), MB.
    pub estimate_mb: f64,
    /// Bytes of L as assembled, MB.
    pub l_mb: f64,
    pub threads: usize,
    pub seconds: f64,
    pub blocks_per_s: f64,
}

/// A lattice the bench skipped, and why.
#[derive(Clone, Debug, Serialize)]
pub struct Skipped {
    pub formulation: String,
    pub n: usize,
    pub h_over_dx: f64,
    pub reason: String,
}

/// Everything one `spm bench` measures.
#[derive(Clone, Debug, Default, Serialize)]
pub struct BandwidthReport {
    pub triad: Vec<Triad>,
    pub fma_peak: Vec<FmaPeak>,
    pub kernels: Vec<KernelRow>,
    pub cases: Vec<CaseRow>,
    pub assembly: Vec<AssemblyRow>,
    pub skipped: Vec<Skipped>,
}

/// What `spm bench` measures, and how long.
#[derive(Clone, Debug)]
pub struct BandwidthPlan {
    /// Lattices of the paper's formulation, each at every `h_over_dx`.
    pub sizes: Vec<usize>,
    pub h_over_dx: Vec<f64>,
    /// Lattices of galerkin, at its default h/dx.
    pub galerkin_sizes: Vec<usize>,
    /// Thread counts of the kernel rows (and the triad).
    pub threads: Vec<usize>,
    /// Numbers of load cases.
    pub cases: Vec<usize>,
    /// Repeats of each mat-vec timing (best kept).
    pub repeats: usize,
    /// Steps per step timing, three times over; the fastest single step is kept.
    pub steps: usize,
    /// Elements of each triad array.
    pub triad_len: usize,
    /// Skip a lattice whose estimate (assembly and a converted copy of L) exceeds this
    /// share of the available memory; sprs's comparison is skipped where its copy would not
    /// fit beside them.
    pub memory_share: f64,
}

impl Default for BandwidthPlan {
    fn default() -> Self {
        Self {
            sizes: vec![15, 31, 63, 95],
            h_over_dx: vec![1.0, 1.5],
            galerkin_sizes: vec![15, 31, 63, 95],
            threads: vec![1, 2],
            cases: vec![1, 2, 4, 8, 16],
            repeats: 5,
            steps: 5,
            triad_len: TRIAD_LEN,
            memory_share: 0.7,
        }
    }
}

/// Every storage of the bench, in report order.
pub const STORAGES: [(Storage, bool); 6] = [
    (Storage::Blocks, false),
    (Storage::Blocks, true),
    (Storage::Symmetric, false),
    (Storage::Symmetric, true),
    (Storage::Stencil, false),
    (Storage::Stencil, true),
];

/// The bench scene without its filter (the step measured is the integrator's): the
/// paper's at n³ and `h_over_dx`, or galerkin's (the embedded scene) at n³ and its default
/// h/dx (`h_over_dx` None).
fn scene(n: usize, h_over_dx: Option<f64>) -> SceneSpec {
    let mut spec = match h_over_dx {
        Some(h) => bench_scene(n, h),
        None => SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &[format!("lattice.n={n}")])
            .expect("a valid bench scene"),
    };
    spec.filter.alpha = 0.0;
    spec
}

/// The estimate (bytes) of assembling a bench scene, the pairs per particle it assumes, and
/// the number of particles (the assembly's own estimate).
fn estimate(spec: &SceneSpec) -> Result<(u64, f64, usize), RunError> {
    let e = spm_assembly::memory_estimate(spec)?;
    Ok((e.bytes, e.pairs_per_particle, e.particles as usize))
}

/// Runs the plan; `progress` receives one line per measurement.
pub fn bandwidth(
    plan: &BandwidthPlan,
    mut progress: impl FnMut(&str),
) -> Result<BandwidthReport, RunError> {
    let mut report = BandwidthReport {
        triad: triad(plan.triad_len, &plan.threads, plan.repeats),
        fma_peak: fma_peak(&plan.threads, plan.repeats),
        ..Default::default()
    };
    for t in &report.triad {
        progress(&format!(
            "triad, {} thread(s): {:.2} GB/s",
            t.threads, t.gb_s
        ));
    }
    for p in &report.fma_peak {
        progress(&format!(
            "FMA ({}), {} thread(s): {:.2} GFMA/s",
            p.instructions, p.threads, p.gfma_s
        ));
    }
    let limits = Limits {
        triad: report.triad.iter().map(|t| (t.threads, t.gb_s)).collect(),
        fma: report
            .fma_peak
            .iter()
            .map(|p| (p.threads, p.gfma_s))
            .collect(),
    };
    let scenes = plan
        .sizes
        .iter()
        .flat_map(|&n| plan.h_over_dx.iter().map(move |&h| (n, Some(h))))
        .chain(plan.galerkin_sizes.iter().map(|&n| (n, None)));
    for (n, hdx) in scenes {
        let spec = scene(n, hdx);
        if let Some(rows) = measure_scene(n, &spec, plan, &limits, &mut progress)? {
            report.kernels.extend(rows.0);
            report.cases.extend(rows.1);
            report.assembly.extend(rows.2);
            report.skipped.extend(rows.3);
        } else {
            report.skipped.push(Skipped {
                formulation: spec.formulation.variant.name().into(),
                n,
                h_over_dx: spec.kernel.h_over_dx,
                reason: format!(
                    "needs more than {:.0} % of the memory available",
                    100.0 * plan.memory_share
                ),
            });
        }
    }
    Ok(report)
}

/// The machine's limits measured by the run, by thread count.
struct Limits {
    triad: Vec<(usize, f64)>,
    fma: Vec<(usize, f64)>,
}

impl Limits {
    fn at(v: &[(usize, f64)], threads: usize) -> f64 {
        v.iter().find(|t| t.0 == threads).map_or(f64::NAN, |t| t.1)
    }
}

type SceneRows = (Vec<KernelRow>, Vec<CaseRow>, Vec<AssemblyRow>, Vec<Skipped>);

/// The kernel and load-case rows of one lattice, and the storages skipped (why).
type LatticeRows = (Vec<KernelRow>, Vec<CaseRow>, Vec<String>);

/// Assembles one bench scene and measures it; None when it would not fit in memory.
fn measure_scene(
    n: usize,
    spec: &SceneSpec,
    plan: &BandwidthPlan,
    limits: &Limits,
    progress: &mut dyn FnMut(&str),
) -> Result<Option<SceneRows>, RunError> {
    let (formulation, hdx) = (spec.formulation.variant.name(), spec.kernel.h_over_dx);
    let (est, ball, particles) = estimate(spec)?;
    // The stencil copy of L beside it (a tenth of L's 76 B a block at most: most rows are
    // in classes), and sprs's copy (9 values and 9 usize indices a block) for its comparison.
    // The other storages are converted where they fit (measured after the assembly).
    let copy = particles as f64 * ball * 7.6;
    let sprs = particles as f64 * ball * 9.0 * 16.0;
    let avail = available_memory().map_or(f64::INFINITY, |b| b as f64);
    let budget = plan.memory_share * avail;
    progress(&format!(
        "{formulation} {n}^3, h/dx {hdx}: {particles} particles, about {ball:.0} blocks per \
         row; estimated {:.2} GB to assemble and convert, {:.2} GB more for sprs's copy \
         ({:.2} GB available)",
        (est as f64 + copy) / 1e9,
        sprs / 1e9,
        avail / 1e9
    ));
    if est as f64 + copy > budget {
        progress("  skipped: it would not fit");
        return Ok(None);
    }
    let max_threads = plan.threads.iter().copied().max().unwrap_or(1);
    let t = Instant::now();
    let (p, ops) = with_threads(max_threads, || {
        assemble_run(spec, AssemblyParams::default())
    })?;
    let seconds = t.elapsed().as_secs_f64();
    let blocks = ops.system.nnz_blocks();
    let mut assembly = vec![AssemblyRow {
        formulation: formulation.into(),
        n,
        h_over_dx: hdx,
        particles: p.len(),
        blocks,
        estimate_mb: est as f64 / 1e6,
        l_mb: ops.system.bytes() as f64 / 1e6,
        threads: max_threads,
        seconds,
        blocks_per_s: blocks as f64 / seconds,
    }];
    progress(&format!(
        "  assembled in {seconds:.2} s ({:.2e} blocks/s, {blocks} blocks, L {:.1} MB)",
        blocks as f64 / seconds,
        ops.system.bytes() as f64 / 1e6
    ));
    if plan.threads.contains(&1) && max_threads > 1 && n <= 31 {
        let t = Instant::now();
        with_threads(1, || assemble_run(spec, AssemblyParams::default()))?;
        let s1 = t.elapsed().as_secs_f64();
        assembly.push(AssemblyRow {
            threads: 1,
            seconds: s1,
            blocks_per_s: blocks as f64 / s1,
            ..assembly[0].clone()
        });
    }
    let with_sprs = est as f64 + copy + sprs <= budget;
    let (k_rows, c_rows, storages) =
        measure_lattice((n, spec), &p, &ops, plan, limits, with_sprs, progress)?;
    let skipped = storages
        .into_iter()
        .map(|reason| Skipped {
            formulation: formulation.into(),
            n,
            h_over_dx: hdx,
            reason,
        })
        .collect();
    Ok(Some((k_rows, c_rows, assembly, skipped)))
}

/// The kernel and load-case rows of one assembled lattice.
fn measure_lattice(
    (n, spec): (usize, &SceneSpec),
    p: &spm_scene::Particles,
    ops: &spm_assembly::RunOperators,
    plan: &BandwidthPlan,
    limits: &Limits,
    with_sprs: bool,
    progress: &mut dyn FnMut(&str),
) -> Result<LatticeRows, RunError> {
    let (formulation, hdx) = (spec.formulation.variant.name(), spec.kernel.h_over_dx);
    let l = &ops.system;
    let dofs = 3 * l.nrows();
    let rho = spec.operator_density()?;
    let local = LocalContext::new(spec, p, ops, Par::Rayon)?;
    let (terms, _) = forcing::forcing(spec, p, ops, &local, Path::new("."))?;
    drop(local);
    // Half the step Gershgorin's bound on max |λ| allows: a few stable steps, no eigen-solve.
    let dt = 0.5 * 2.0 / (spm_spectra::critical::gershgorin(l) / rho).sqrt();
    let case = |k: usize| -> Vec<CaseTerms> {
        (0..k)
            .map(|_| CaseTerms {
                forcing: terms.clone(),
                prescribed: None,
            })
            .collect()
    };
    let mut rng = spm_core::SplitMix64::new(7);
    let x: Vec<Real> = (0..dofs).map(|_| rng.next_symmetric()).collect();
    let vector_bytes = 2 * 8 * dofs;
    // sprs's serial CSR product of the same matrix.
    let sprs_s = if with_sprs {
        let csr = l.to_sprs();
        let mut y = vec![0.0; dofs];
        let s = best_of(plan.repeats, || {
            y.iter_mut().for_each(|v| *v = 0.0);
            sprs::prod::mul_acc_mat_vec_csr(csr.view(), &x[..], &mut y[..]);
            std::hint::black_box(&mut y);
        });
        progress(&format!("  sprs CSR (serial): {s:.3e} s"));
        s
    } else {
        progress("  sprs CSR: skipped (its copy would not fit)");
        f64::NAN
    };
    let mut reference = vec![0.0; dofs];
    l.mul_vec(&x, &mut reference, Par::Rayon);
    let ref_max = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let fma = 9.0 * l.nnz_blocks() as f64;
    let mut rows: Vec<KernelRow> = Vec::new();
    let mut skipped = Vec::new();
    for (storage, f32) in STORAGES {
        if let Err(reason) = copy_fits(storage, f32, l.bytes(), plan.memory_share) {
            progress(&format!("  skipped: {reason}"));
            skipped.push(reason);
            continue;
        }
        let m = (storage != Storage::Blocks || f32)
            .then(|| StepMatrix::build(l, storage, f32, Par::Rayon));
        let cases1 = case(1);
        // The system owns the converted copy (no second one); the timings read it there.
        let sys =
            OperatorSystem::new(ops, rho, &cases1, spec.filter.levels, Par::Rayon).with_stepping(m);
        let m = sys.stepping.as_ref();
        let describe = m.map_or("blocks f64", |m| m.describe());
        let bytes = m.map_or(l.bytes(), |m| m.bytes());
        let mul = |x: &[Real], y: &mut [Real]| match m {
            Some(m) => m.mul_multi_scaled(x, y, 1, 1.0, Par::Rayon),
            None => l.mul_multi_scaled(x, y, 1, 1.0, Par::Rayon),
        };
        let mut y = vec![0.0; dofs];
        mul(&x, &mut y);
        let max_rel_diff = y
            .iter()
            .zip(&reference)
            .fold(0.0f64, |d, (a, b)| d.max((a - b).abs()))
            / ref_max;
        let mut base = f64::NAN;
        for &threads in &plan.threads {
            let (matvec_s, step_s) = with_threads(threads, || {
                let mv = best_of(plan.repeats, || {
                    mul(&x, &mut y);
                    std::hint::black_box(&mut y);
                });
                (mv, step_time(&sys, dt, plan.steps))
            });
            if threads == 1 {
                base = matvec_s;
            }
            let gb_s = (bytes + vector_bytes) as f64 / matvec_s / 1e9;
            let gfma_s = fma / matvec_s / 1e9;
            let of_triad = gb_s / Limits::at(&limits.triad, threads);
            let of_fma_peak = gfma_s / Limits::at(&limits.fma, threads);
            let row = KernelRow {
                formulation: formulation.into(),
                n,
                h_over_dx: hdx,
                particles: l.nrows(),
                blocks: l.nnz_blocks(),
                storage: describe.into(),
                threads,
                operator_bytes: bytes,
                matvec_bytes: bytes + vector_bytes,
                matvec_s,
                gb_s,
                of_triad,
                fma,
                gfma_s,
                of_fma_peak,
                of_limit: of_triad.max(of_fma_peak),
                bound: if of_triad >= of_fma_peak {
                    "memory"
                } else {
                    "FMA"
                }
                .into(),
                vs_sprs: sprs_s / matvec_s,
                step_s,
                step_over_matvec: step_s / matvec_s,
                speedup: base / matvec_s,
                max_rel_diff,
            };
            progress(&format!(
                "  {describe:>13}, {threads} thread(s): {:.1} MB, mat-vec {matvec_s:.3e} s = \
                 {gb_s:.2} GB/s ({of_triad:.2} of the triad), {gfma_s:.2} GFMA/s \
                 ({of_fma_peak:.2} of the FMA limit), {:.2}x sprs, step {step_s:.3e} s \
                 ({:.2}x mat-vec), diff {max_rel_diff:.1e}",
                bytes as f64 / 1e6,
                row.vs_sprs,
                row.step_over_matvec
            ));
            rows.push(row);
        }
    }
    let case_rows = measure_cases((n, spec), ops, &x, &case, dt, plan, progress);
    Ok((rows, case_rows, skipped))
}

/// Whether `storage`'s copy of an L of `l_bytes` (as `blocks` f64) fits in `share` of the
/// memory available now, beside L; else why not. Its bytes per block of the 76 of `blocks`
/// f64 (`stencil`: most rows in classes, at most a tenth).
fn copy_fits(storage: Storage, f32: bool, l_bytes: usize, share: f64) -> Result<(), String> {
    let per_block = match (storage, f32) {
        (Storage::Blocks, false) => 0.0,
        (Storage::Blocks, true) => 40.0 / 76.0,
        (Storage::Symmetric, false) => 52.0 / 76.0,
        (Storage::Symmetric, true) => 28.0 / 76.0,
        (Storage::Stencil, _) => 0.1,
    };
    let need = per_block * l_bytes as f64;
    let avail = available_memory().map_or(f64::INFINITY, |b| b as f64);
    if need > share * avail {
        return Err(format!(
            "{storage:?} {}: its copy needs about {:.1} GB beside L, {:.1} GB available",
            if f32 { "f32" } else { "f64" },
            need / 1e9,
            avail / 1e9
        ));
    }
    Ok(())
}

/// k load cases stepped together: blocks f64, the pool's threads.
fn measure_cases(
    (n, spec): (usize, &SceneSpec),
    ops: &spm_assembly::RunOperators,
    x: &[Real],
    case: &dyn Fn(usize) -> Vec<CaseTerms>,
    dt: f64,
    plan: &BandwidthPlan,
    progress: &mut dyn FnMut(&str),
) -> Vec<CaseRow> {
    let l = &ops.system;
    let dofs = 3 * l.nrows();
    let rho = spec.operator_density().expect("checked by the caller");
    let mut case_rows: Vec<CaseRow> = Vec::new();
    for &k in &plan.cases {
        let cases_k = case(k);
        let sys = OperatorSystem::new(ops, rho, &cases_k, spec.filter.levels, Par::Rayon);
        let xk: Vec<Real> = (0..dofs * k).map(|i| x[i / k]).collect();
        let mut yk = vec![0.0; dofs * k];
        let matvec_s = best_of(plan.repeats, || {
            l.mul_multi(&xk, &mut yk, k, Par::Rayon);
            std::hint::black_box(&mut yk);
        });
        let step_s = step_time(&sys, dt, plan.steps);
        let per_case = step_s / k as f64;
        let base = case_rows.first().map_or(per_case, |r| r.step_per_case_s);
        progress(&format!(
            "  k = {k:>2}: mat-vec {:.3e} s per case, step {per_case:.3e} s per case ({:.2} of k = 1)",
            matvec_s / k as f64,
            per_case / base
        ));
        case_rows.push(CaseRow {
            formulation: spec.formulation.variant.name().into(),
            n,
            h_over_dx: spec.kernel.h_over_dx,
            k,
            matvec_s,
            matvec_per_case_s: matvec_s / k as f64,
            step_s,
            step_per_case_s: per_case,
            relative: per_case / base,
        });
    }
    case_rows
}

/// Seconds per central-difference step of `sys`: the fastest of 3·`steps` steps, each timed
/// on its own — the statistic of the mat-vec's timing (the fastest of its repeats), so that
/// step / mat-vec compares like with like on a machine whose bandwidth varies from one
/// moment to the next.
fn step_time(sys: &OperatorSystem, dt: f64, steps: usize) -> f64 {
    let mut cd = Integrator::central_difference(dt, sys.dofs());
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let mut s = cd.start(sys, vec![0.0; sys.dofs()], &vec![0.0; sys.dofs()]);
        for _ in 0..steps.max(1) {
            let t = Instant::now();
            cd.step(sys, &mut s).expect("a stable bench step");
            best = best.min(t.elapsed().as_secs_f64());
        }
    }
    best
}
