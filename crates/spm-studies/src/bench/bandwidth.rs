//! Measurements behind `spm bench`: how close the stepping operator's mat-vec and a full
//! time step come to the machine's memory bandwidth, and what each storage of L saves.
//!
//! - a STREAM triad `a = b + s c` (McCalpin 1995; 24 bytes per element, the STREAM count)
//!   on arrays far larger than the last-level cache, at 1 and at the pool's threads: the
//!   bandwidth a kernel that streams its operands can reach;
//! - the mat-vec `y = L x` of every storage ([`Storage`] × f64/f32), at 1 and 2 threads: the
//!   bytes it must move (the stored arrays, x once and y once) over its time, against the
//!   triad at the same threads, and against sprs's CSR mat-vec (serial) of the same matrix;
//! - a full central-difference step (the mat-vec, 1/ρ, the load, the dashpots, the update
//!   and the blow-up check) over one mat-vec;
//! - k load cases stepped together: time per step per case for k = 1, 2, 4, 8, 16;
//! - the assembly: blocks assembled per second, and the memory estimate made before it.
//!
//! Every timing is the best of several repeats (the least disturbed), on the embedded scene
//! with the paper's formulation at n³ and h/dx (the bench scene), filter off.

use super::timing::bench_scene;
use crate::table::Table;
use rayon::prelude::*;
use serde::Serialize;
use spm_assembly::{assemble_run, available_memory, AssemblyParams, LocalContext};
use spm_core::{Par, Real, StepMatrix, Storage};
use spm_run::forcing;
use spm_run::system::{CaseTerms, OperatorSystem};
use spm_run::RunError;
use spm_scene::spec::SceneSpec;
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
    /// sprs's serial CSR mat-vec of the same matrix over this one.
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
    pub n: usize,
    pub h_over_dx: f64,
    pub reason: String,
}

/// Everything one `spm bench` measures.
#[derive(Clone, Debug, Default, Serialize)]
pub struct BandwidthReport {
    pub triad: Vec<Triad>,
    pub kernels: Vec<KernelRow>,
    pub cases: Vec<CaseRow>,
    pub assembly: Vec<AssemblyRow>,
    pub skipped: Vec<Skipped>,
}

/// What `spm bench` measures, and how long.
#[derive(Clone, Debug)]
pub struct BandwidthPlan {
    pub sizes: Vec<usize>,
    pub h_over_dx: Vec<f64>,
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
    /// Skip a lattice whose estimate (assembly, sprs copy and the largest storage) exceeds
    /// this share of the available memory.
    pub memory_share: f64,
}

impl Default for BandwidthPlan {
    fn default() -> Self {
        Self {
            sizes: vec![15, 31, 63, 95],
            h_over_dx: vec![1.0, 1.5],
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

/// The bench scene without its filter (the step measured is the integrator's).
fn scene(n: usize, h_over_dx: f64) -> SceneSpec {
    let mut spec = bench_scene(n, h_over_dx);
    spec.filter.alpha = 0.0;
    spec
}

/// The estimate (bytes) of assembling the bench scene at n³ and h/dx, the pairs per
/// particle it assumes, and the number of particles (the assembly's own estimate).
pub fn estimate(n: usize, h_over_dx: f64) -> Result<(u64, f64, usize), RunError> {
    let e = spm_assembly::memory_estimate(&scene(n, h_over_dx))?;
    Ok((e.bytes, e.pairs_per_particle, e.particles as usize))
}

/// Runs the plan; `progress` receives one line per measurement.
pub fn bandwidth(
    plan: &BandwidthPlan,
    mut progress: impl FnMut(&str),
) -> Result<BandwidthReport, RunError> {
    let mut report = BandwidthReport {
        triad: triad(plan.triad_len, &plan.threads, plan.repeats),
        ..Default::default()
    };
    for t in &report.triad {
        progress(&format!(
            "triad, {} thread(s): {:.2} GB/s",
            t.threads, t.gb_s
        ));
    }
    let triad_at = |threads: usize| {
        report
            .triad
            .iter()
            .find(|t| t.threads == threads)
            .map_or(f64::NAN, |t| t.gb_s)
    };
    let (mut kernels, mut cases, mut assembly, mut skipped) = (vec![], vec![], vec![], vec![]);
    let max_threads = plan.threads.iter().copied().max().unwrap_or(1);
    for &n in &plan.sizes {
        for &hdx in &plan.h_over_dx {
            let (est, ball, particles) = estimate(n, hdx)?;
            // The sprs copy: 9 values and 9 usize indices per block.
            let need = est as f64 + particles as f64 * ball * 9.0 * 16.0;
            let avail = available_memory().map_or(f64::INFINITY, |b| b as f64);
            progress(&format!(
                "{n}^3, h/dx {hdx}: {particles} particles, about {ball:.0} blocks per row; \
                 estimated {:.2} GB to assemble and copy to sprs ({:.2} GB available)",
                need / 1e9,
                avail / 1e9
            ));
            if need > plan.memory_share * avail {
                let reason = format!(
                    "needs about {:.1} GB, more than {:.0} % of the {:.1} GB available",
                    need / 1e9,
                    100.0 * plan.memory_share,
                    avail / 1e9
                );
                progress(&format!("  skipped: {reason}"));
                skipped.push(Skipped {
                    n,
                    h_over_dx: hdx,
                    reason,
                });
                continue;
            }
            let spec = scene(n, hdx);
            let t = Instant::now();
            let (p, ops) = with_threads(max_threads, || {
                assemble_run(&spec, AssemblyParams::default())
            })?;
            let seconds = t.elapsed().as_secs_f64();
            let blocks = ops.system.nnz_blocks();
            assembly.push(AssemblyRow {
                n,
                h_over_dx: hdx,
                particles: p.len(),
                blocks,
                estimate_mb: est as f64 / 1e6,
                l_mb: ops.system.bytes() as f64 / 1e6,
                threads: max_threads,
                seconds,
                blocks_per_s: blocks as f64 / seconds,
            });
            progress(&format!(
                "  assembled in {seconds:.2} s ({:.2e} blocks/s, {blocks} blocks, L {:.1} MB)",
                blocks as f64 / seconds,
                ops.system.bytes() as f64 / 1e6
            ));
            if plan.threads.contains(&1) && max_threads > 1 && n <= 31 {
                let t = Instant::now();
                with_threads(1, || assemble_run(&spec, AssemblyParams::default()))?;
                let s1 = t.elapsed().as_secs_f64();
                assembly.push(AssemblyRow {
                    threads: 1,
                    seconds: s1,
                    blocks_per_s: blocks as f64 / s1,
                    ..assembly.last().expect("just pushed").clone()
                });
            }
            let (k_rows, c_rows) =
                measure_lattice((n, &spec), &p, &ops, plan, &triad_at, &mut progress)?;
            kernels.extend(k_rows);
            cases.extend(c_rows);
        }
    }
    report.kernels = kernels;
    report.cases = cases;
    report.assembly = assembly;
    report.skipped = skipped;
    Ok(report)
}

/// The kernel and load-case rows of one assembled lattice.
fn measure_lattice(
    (n, spec): (usize, &SceneSpec),
    p: &spm_scene::Particles,
    ops: &spm_assembly::RunOperators,
    plan: &BandwidthPlan,
    triad_at: &dyn Fn(usize) -> f64,
    progress: &mut dyn FnMut(&str),
) -> Result<(Vec<KernelRow>, Vec<CaseRow>), RunError> {
    let hdx = spec.kernel.h_over_dx;
    let l = &ops.system;
    let dofs = 3 * l.nrows();
    let rho = spec.operator_density()?;
    let local = LocalContext::new(spec, p, ops, Par::Rayon)?;
    let (terms, _) = forcing::forcing(spec, p, ops, &local, Path::new("."))?;
    drop(local);
    let crit = spm_spectra::critical::critical_step(l, rho, 1e-3, 100, Par::Rayon);
    let dt = 0.5 * crit.dt_critical;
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
    let sprs_s = {
        let csr = l.to_sprs();
        let mut y = vec![0.0; dofs];
        best_of(plan.repeats, || {
            y.iter_mut().for_each(|v| *v = 0.0);
            sprs::prod::mul_acc_mat_vec_csr(csr.view(), &x[..], &mut y[..]);
            std::hint::black_box(&mut y);
        })
    };
    progress(&format!("  sprs CSR (serial): {sprs_s:.3e} s"));
    let mut reference = vec![0.0; dofs];
    l.mul_vec(&x, &mut reference, Par::Rayon);
    let ref_max = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut rows: Vec<KernelRow> = Vec::new();
    for (storage, f32) in STORAGES {
        let m = (storage != Storage::Blocks || f32)
            .then(|| StepMatrix::build(l, storage, f32, Par::Rayon));
        let describe = m.as_ref().map_or("blocks f64", |m| m.describe());
        let bytes = m.as_ref().map_or(l.bytes(), |m| m.bytes());
        let mul = |x: &[Real], y: &mut [Real]| match &m {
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
        let cases1 = case(1);
        let sys = OperatorSystem::new(ops, rho, &cases1, spec.filter.levels, Par::Rayon)
            .with_stepping(m.clone());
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
            let row = KernelRow {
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
                of_triad: gb_s / triad_at(threads),
                vs_sprs: sprs_s / matvec_s,
                step_s,
                step_over_matvec: step_s / matvec_s,
                speedup: base / matvec_s,
                max_rel_diff,
            };
            progress(&format!(
                "  {describe:>13}, {threads} thread(s): {:.1} MB, mat-vec {matvec_s:.3e} s = {gb_s:.2} GB/s \
                 ({:.2} of the triad, {:.2}x sprs), step {step_s:.3e} s ({:.2}x mat-vec), diff {max_rel_diff:.1e}",
                bytes as f64 / 1e6,
                row.of_triad,
                row.vs_sprs,
                row.step_over_matvec
            ));
            rows.push(row);
        }
    }
    // k load cases, blocks f64, the pool's threads.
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
            n,
            h_over_dx: hdx,
            k,
            matvec_s,
            matvec_per_case_s: matvec_s / k as f64,
            step_s,
            step_per_case_s: per_case,
            relative: per_case / base,
        });
    }
    Ok((rows, case_rows))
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

/// The machine the bench ran on: CPU model (from /proc/cpuinfo), logical cores, memory, and
/// the UTC date.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(String::new(), |kb| {
            format!(", {:.0} GiB", kb / 1024.0 / 1024.0)
        });
    format!("{cpu}, {cores} cores{mem}; {}", utc_date())
}

/// Today's date (UTC) as YYYY-MM-DD, from the system clock (Hinnant's civil-from-days).
fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The report's tables as Markdown.
pub fn markdown(r: &BandwidthReport) -> String {
    let mut triad = Table::new(["threads", "triad GB/s"]);
    for t in &r.triad {
        triad.row([t.threads.to_string(), format!("{:.2}", t.gb_s)]);
    }
    let mut kernels = Table::new([
        "n",
        "h/dx",
        "storage",
        "threads",
        "MB moved",
        "mat-vec s",
        "GB/s",
        "of triad",
        "× sprs",
        "step / mat-vec",
        "speed-up 1→2",
        "max rel. diff",
    ]);
    for k in &r.kernels {
        kernels.row([
            format!("{}³", k.n),
            k.h_over_dx.to_string(),
            k.storage.clone(),
            k.threads.to_string(),
            format!("{:.1}", k.matvec_bytes as f64 / 1e6),
            format!("{:.3e}", k.matvec_s),
            format!("{:.2}", k.gb_s),
            format!("{:.2}", k.of_triad),
            format!("{:.2}", k.vs_sprs),
            format!("{:.2}", k.step_over_matvec),
            if k.threads == 1 || !k.speedup.is_finite() {
                "".into()
            } else {
                format!("{:.2}", k.speedup)
            },
            format!("{:.1e}", k.max_rel_diff),
        ]);
    }
    let mut cases = Table::new([
        "n",
        "h/dx",
        "k",
        "mat-vec s per case",
        "step s per case",
        "per case / k = 1",
    ]);
    for c in &r.cases {
        cases.row([
            format!("{}³", c.n),
            c.h_over_dx.to_string(),
            c.k.to_string(),
            format!("{:.3e}", c.matvec_per_case_s),
            format!("{:.3e}", c.step_per_case_s),
            format!("{:.2}", c.relative),
        ]);
    }
    let mut assembly = Table::new([
        "n",
        "h/dx",
        "particles",
        "blocks",
        "estimate MB",
        "L MB",
        "threads",
        "assembly s",
        "blocks/s",
    ]);
    for a in &r.assembly {
        assembly.row([
            format!("{}³", a.n),
            a.h_over_dx.to_string(),
            a.particles.to_string(),
            a.blocks.to_string(),
            format!("{:.0}", a.estimate_mb),
            format!("{:.0}", a.l_mb),
            a.threads.to_string(),
            format!("{:.2}", a.seconds),
            format!("{:.2e}", a.blocks_per_s),
        ]);
    }
    let mut md = format!("{triad}\n{kernels}\n{cases}\n{assembly}");
    for s in &r.skipped {
        md += &format!(
            "\nSkipped {}³ at h/dx {}: {}.\n",
            s.n, s.h_over_dx, s.reason
        );
    }
    md
}

/// The rows as CSV, one column per field in declaration order.
pub fn csv<T: Serialize>(rows: &[T]) -> String {
    let mut out = String::new();
    for (i, r) in rows.iter().enumerate() {
        let fields = fields(r);
        if i == 0 {
            out += &fields
                .iter()
                .map(|(k, _)| k.as_str())
                .collect::<Vec<_>>()
                .join(",");
            out.push('\n');
        }
        out += &fields
            .iter()
            .map(|(_, v)| v.as_str())
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
    }
    out
}

/// The fields of a struct row in declaration order (the JSON of a struct keeps it; serde_json
/// without `preserve_order` sorts maps, so the order is read back from the serialised text).
fn fields<T: Serialize>(r: &T) -> Vec<(String, String)> {
    let text = serde_json::to_string(r).expect("rows serialise");
    let mut de = serde_json::Deserializer::from_str(&text);
    let mut out = Vec::new();
    // A struct serialises as one flat object of scalars: walk it token by token.
    use serde::de::{Deserializer, MapAccess, Visitor};
    struct Fields<'a>(&'a mut Vec<(String, String)>);
    impl<'de> Visitor<'de> for Fields<'_> {
        type Value = ();
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a flat struct")
        }
        fn visit_map<M: MapAccess<'de>>(self, mut m: M) -> Result<(), M::Error> {
            while let Some((k, v)) = m.next_entry::<String, serde_json::Value>()? {
                let cell = match v {
                    serde_json::Value::String(s) => s,
                    other => other.to_string(),
                };
                self.0.push((k, cell));
            }
            Ok(())
        }
    }
    de.deserialize_map(Fields(&mut out)).expect("a flat struct");
    out
}
