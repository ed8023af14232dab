//! Conjugate gradients for the symmetric positive definite systems of the reciprocal mass
//! (P = V − γ dx² D, diagonally dominant): one loop for every caller, serial sums in a fixed
//! order (deterministic whatever the operator's own parallelism); the vector updates, one
//! writer per entry, in parallel with `Par::Rayon` (the same bits).

use crate::Par;
use rayon::prelude::*;

/// Entries per parallel piece of a vector update.
const PIECE: usize = 1 << 14;

/// x with A x = b by conjugate gradients from x = 0, `apply(d, out)` writing A d into `out`
/// (restricted by the caller to the unknowns it solves for; `b` restricted the same way).
/// Stops when ‖r‖² ≤ `rel_residual_sq` · ‖b‖², or after `max_iter` iterations.
pub fn conjugate_gradients(
    b: Vec<f64>,
    rel_residual_sq: f64,
    max_iter: usize,
    par: Par,
    mut apply: impl FnMut(&[f64], &mut [f64]),
) -> Vec<f64> {
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
    let mut x = vec![0.0; b.len()];
    let mut r = b;
    let mut d = r.clone();
    let mut ad = vec![0.0; r.len()];
    let mut rr = dot(&r, &r);
    let stop = rel_residual_sq * rr;
    for _ in 0..max_iter {
        if rr <= stop || rr == 0.0 {
            break;
        }
        apply(&d, &mut ad);
        let alpha = rr / dot(&d, &ad);
        let step = |x: &mut [f64], r: &mut [f64], d: &[f64], ad: &[f64]| {
            for i in 0..x.len() {
                x[i] += alpha * d[i];
                r[i] -= alpha * ad[i];
            }
        };
        match par {
            Par::Seq => step(&mut x, &mut r, &d, &ad),
            Par::Rayon => x
                .par_chunks_mut(PIECE)
                .zip(r.par_chunks_mut(PIECE))
                .zip(d.par_chunks(PIECE).zip(ad.par_chunks(PIECE)))
                .for_each(|((x, r), (d, ad))| step(x, r, d, ad)),
        }
        let next = dot(&r, &r);
        let beta = next / rr;
        rr = next;
        let direction = |d: &mut [f64], r: &[f64]| {
            for i in 0..d.len() {
                d[i] = r[i] + beta * d[i];
            }
        };
        match par {
            Par::Seq => direction(&mut d, &r),
            Par::Rayon => d
                .par_chunks_mut(PIECE)
                .zip(r.par_chunks(PIECE))
                .for_each(|(d, r)| direction(d, r)),
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_spd_system_to_its_tolerance() {
        // A = [[4, 1], [1, 3]], b = [1, 2]: x = [1/11, 7/11].
        let a = [[4.0, 1.0], [1.0, 3.0]];
        let x = conjugate_gradients(vec![1.0, 2.0], 1e-28, 50, Par::Seq, |d, out| {
            for i in 0..2 {
                out[i] = a[i][0] * d[0] + a[i][1] * d[1];
            }
        });
        assert!((x[0] - 1.0 / 11.0).abs() < 1e-14 && (x[1] - 7.0 / 11.0).abs() < 1e-14);
    }
}
