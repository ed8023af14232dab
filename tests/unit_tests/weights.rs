//! Σ V = |Ω| and Σ A = |∂Ω| of the paper's weights, and their convergence under refinement.

use super::common::assembled;
use spm::core::Par;

/// Relative errors of Σ_a V_a and Σ_a A_a on the paper's box [0, 7]³ (h = dx). Measured
/// (rel. error ΣV, ΣA): n = 8: 3.60e-2, 6.67e-2; n = 15: 2.75e-2, 3.72e-2;
/// n = 29: 1.63e-2, 1.92e-2; n = 57: 8.80e-3, 9.45e-3 — first order in dx once the support
/// no longer spans a quarter of the box: the Shepard volumes and areas of points near ∂Ω
/// over-count (FORMULATION.md). The test asserts, for n = 15, 29, 57, an error below C·dx/L
/// with C = 0.55 (volume; measured 0.39, 0.46, 0.49) and C = 0.6 (area; measured 0.52, 0.54,
/// 0.53), falling by at least 1.6× per halving of dx (measured 1.69, 1.85 and 1.93, 2.03).
#[test]
fn volumes_and_areas_sum_to_the_box_first_order() {
    let mut prev: Option<(f64, f64)> = None;
    for n in [15usize, 29, 57] {
        let (_, p, ops) = assembled(
            &[
                &format!("lattice.n={n}"),
                "deconvolution.method=\"none\"",
                "filter.alpha=0",
            ],
            Par::Rayon,
        );
        let sv: f64 = ops.weights.volume.iter().sum();
        let sa: f64 = ops.weights.area.iter().sum();
        let ev = (sv / p.domain.volume() - 1.0).abs();
        let ea = (sa / p.domain.surface_area() - 1.0).abs();
        eprintln!("n = {n}: ΣV = {sv:.6} (rel. err {ev:.3e}), ΣA = {sa:.6} (rel. err {ea:.3e})");
        let dx_over_l = 1.0 / (n - 1) as f64;
        assert!(ev < 0.55 * dx_over_l, "n = {n}: ΣV error {ev}");
        assert!(ea < 0.6 * dx_over_l, "n = {n}: ΣA error {ea}");
        if let Some((pv, pa)) = prev {
            assert!(
                pv / ev > 1.6 && pa / ea > 1.6,
                "n = {n}: errors must fall about 2× per halving"
            );
        }
        prev = Some((ev, ea));
    }
}

/// Interior volumes far from the boundary are all equal (1/Σ_b W_ab of the same stencil), and
/// α = 1 there with the paper's `shepard = "boundary"`.
#[test]
fn interior_weights_are_uniform() {
    let (_, p, ops) = assembled(&["lattice.n=13"], Par::Seq);
    let r = 2.0 * ops.h;
    let far: Vec<usize> = (0..p.len())
        .filter(|&a| p.domain.distance_to_boundary(&p.positions[a]) >= r)
        .collect();
    assert!(!far.is_empty());
    let v0 = ops.weights.volume[far[0]];
    for &a in &far {
        // Same terms, summed in the same neighbour order up to the lattice's translation:
        // equal to rounding (≈ 30 terms of size ≤ 1/(π h³)).
        assert!((ops.weights.volume[a] - v0).abs() < 64.0 * f64::EPSILON * v0);
        assert_eq!(ops.weights.alpha[a], 1.0);
        assert_eq!(ops.weights.fv[a], 1.0);
    }
}
