//! The machine's floating-point limit, measured in the same run as the kernels it bounds:
//! fused multiply-adds per second on independent f64 accumulators, at each thread count.
//!
//! Each thread runs [`ACCUMULATORS`] independent chains `a ← a·s + t` (one FMA each per
//! iteration): enough chains to cover the FMA latency on every x86-64 core of the last
//! decade (latency 4–5 cycles × 2 pipes = 8–10 in flight), so the loop runs at the pipes'
//! throughput. With AVX2 and FMA (detected at run time) the chains are 256-bit vectors, 4 FMA
//! each; otherwise scalar `f64::mul_add`, and the row says so. The count is of FMA
//! (multiply-add pairs): a 3×3 block applied to a 3-vector is 9 FMA, which is how the kernel
//! rows count their work.

use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Independent accumulator chains per thread (vector registers with AVX2: 12 of 16).
pub const ACCUMULATORS: usize = 12;

/// Iterations of the chains per timed call: 12 · 4 · 2²⁴ ≈ 8·10⁸ FMA, ~50 ms a core.
const ITERATIONS: usize = 1 << 24;

/// One measurement of the FMA limit.
#[derive(Clone, Debug, Serialize)]
pub struct FmaPeak {
    pub threads: usize,
    /// `"avx2+fma"` or `"scalar"`: the instructions the loop ran.
    pub instructions: String,
    pub fma: f64,
    pub seconds: f64,
    /// 10⁹ FMA per second (2 flops each).
    pub gfma_s: f64,
}

/// The FMA throughput at each thread count, best of `repeats` (each thread in a pool of that
/// size runs its own chains; the seconds are those of the slowest thread's pass).
pub fn fma_peak(threads: &[usize], repeats: usize) -> Vec<FmaPeak> {
    let (instructions, per_call) = chains_kind();
    threads
        .iter()
        .map(|&t| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .expect("a rayon pool");
            let seconds = pool.install(|| {
                let pass = || {
                    let start = Instant::now();
                    let sums: Vec<f64> = (0..t).into_par_iter().map(|i| chains(i as f64)).collect();
                    let s = start.elapsed().as_secs_f64();
                    assert!(sums.iter().all(|v| v.is_finite()), "FMA chains overflowed");
                    s
                };
                pass();
                (0..repeats.max(1))
                    .map(|_| pass())
                    .fold(f64::INFINITY, f64::min)
            });
            let fma = (t * per_call) as f64;
            FmaPeak {
                threads: t,
                instructions: instructions.into(),
                fma,
                seconds,
                gfma_s: fma / seconds / 1e9,
            }
        })
        .collect()
}

/// The instructions [`chains`] uses here, and the FMA one call performs.
fn chains_kind() -> (&'static str, usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        return ("avx2+fma", ACCUMULATORS * 4 * ITERATIONS);
    }
    ("scalar", ACCUMULATORS * ITERATIONS)
}

/// One call of the chains, seeded by `seed` (so that no two threads' results coincide); the
/// sum of the accumulators, which a caller checks (the work cannot be optimised away).
fn chains(seed: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        return unsafe { chains_avx2(seed) };
    }
    chains_scalar(seed)
}

/// The chains' multiplier and addend: a ← a·s + t converges to t/(1 − s) = 1, never
/// denormal, never overflowing, whatever the iteration count.
const S: f64 = 0.999_999;
const T: f64 = 1.0 - S;

fn chains_scalar(seed: f64) -> f64 {
    let mut a = [0.0f64; ACCUMULATORS];
    for (i, v) in a.iter_mut().enumerate() {
        *v = seed + i as f64;
    }
    for _ in 0..ITERATIONS {
        for v in &mut a {
            *v = v.mul_add(S, T);
        }
        std::hint::black_box(&mut a);
    }
    a.iter().sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chains_avx2(seed: f64) -> f64 {
    use std::arch::x86_64::*;
    let (s, t) = (_mm256_set1_pd(S), _mm256_set1_pd(T));
    let mut a = [_mm256_setzero_pd(); ACCUMULATORS];
    for (i, v) in a.iter_mut().enumerate() {
        *v = _mm256_set1_pd(seed + i as f64);
    }
    for _ in 0..ITERATIONS {
        // Twelve independent FMA: the array stays in registers (the loop is unrolled).
        for v in &mut a {
            *v = _mm256_fmadd_pd(*v, s, t);
        }
    }
    let mut out = [0.0f64; 4];
    let mut sum = _mm256_setzero_pd();
    for v in a {
        sum = _mm256_add_pd(sum, v);
    }
    _mm256_storeu_pd(out.as_mut_ptr(), sum);
    out.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chains_converge_to_one_and_count_their_work() {
        // t/(1 − s) = 1: after 2²⁴ iterations every chain is within e^{-16.8} of 1 in
        // relative terms from a start of at most seed + 11.
        let sum = chains(0.0);
        assert!((sum / (ACCUMULATORS as f64 * chains_kind_lanes()) - 1.0).abs() < 1e-5);
        let p = fma_peak(&[1], 1);
        assert_eq!(p[0].fma, chains_kind().1 as f64);
        assert!(p[0].gfma_s > 0.0);
    }

    fn chains_kind_lanes() -> f64 {
        if chains_kind().0 == "scalar" {
            1.0
        } else {
            4.0
        }
    }
}
