//! Timing and θ-quadrature convergence of the Lamb patch reference (paper's test case).
//!
//! `cargo run --release -p spm-analytic --example lamb_timing`
use spm_analytic::{LambHalfSpace, RectPatch, Triangle};
use std::time::Instant;

fn main() {
    let m = LambHalfSpace::new(1.0, 1.0, 1.0).unwrap();
    let p = RectPatch::paper();
    let tri = Triangle::paper();
    let recs = [[3.5, 3.5], [5.0, 3.5], [6.0, 3.5]];
    for &(n, t_end) in &[(2000usize, 10.0), (5000, 10.0), (5000, 40.0)] {
        let times: Vec<f64> = (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect();
        let t0 = Instant::now();
        let mut acc = 0.0;
        for rec in recs {
            let s = m.series(&p, rec, &tri, &times);
            acc += s.iter().map(|x| x.0 + x.1).sum::<f64>();
        }
        let dt = t0.elapsed();
        println!("triangle series: 3 receivers x {n} samples on [0,{t_end}]: {:.3} s (checksum {acc:.6e})", dt.as_secs_f64());
    }
    // early window only (every sample needs quadrature): worst case per sample
    let n = 5000;
    let times: Vec<f64> = (0..n).map(|i| 3.0 * i as f64 / (n - 1) as f64).collect();
    let t0 = Instant::now();
    for rec in recs {
        let _ = m.series(&p, rec, &tri, &times);
    }
    println!(
        "triangle series: 3 receivers x {n} samples on [0,3] (all in the wave window): {:.3} s",
        t0.elapsed().as_secs_f64()
    );

    // convergence in the θ order, against order 96
    let times: Vec<f64> = (1..=1500).map(|i| i as f64 * 0.004).collect();
    let refm = LambHalfSpace::new(1.0, 1.0, 1.0)
        .unwrap()
        .with_theta_order(96);
    let refs: Vec<Vec<(f64, f64)>> = recs
        .iter()
        .map(|&r| refm.series(&p, r, &tri, &times))
        .collect();
    // pointwise relative error of the default order where |u|, |v| ≥ 1e-2 of their maxima
    {
        let mut worst: f64 = 0.0;
        for (ri, &rec) in recs.iter().enumerate() {
            let s = m.series(&p, rec, &tri, &times);
            let vmax = refs[ri].iter().map(|x| x.1.abs()).fold(0.0, f64::max);
            let umax = refs[ri].iter().map(|x| x.0.abs()).fold(0.0, f64::max);
            for (a, b) in s.iter().zip(&refs[ri]) {
                if b.0.abs() >= 1e-2 * umax {
                    worst = worst.max(((a.0 - b.0) / b.0).abs());
                }
                if b.1.abs() >= 1e-2 * vmax {
                    worst = worst.max(((a.1 - b.1) / b.1).abs());
                }
            }
        }
        println!("default order: pointwise max relative error (|value| ≥ 1e-2 max) = {worst:.2e}");
    }
    for order in [6usize, 8, 10, 12, 16, 20, 24, 32, 48] {
        let mo = LambHalfSpace::new(1.0, 1.0, 1.0)
            .unwrap()
            .with_theta_order(order);
        let mut worst: f64 = 0.0;
        let mut worst_rel: f64 = 0.0;
        for (ri, &rec) in recs.iter().enumerate() {
            let scale = m.patch_static_uz(&p, rec);
            let s = mo.series(&p, rec, &tri, &times);
            let vmax = refs[ri].iter().map(|x| x.1.abs()).fold(0.0, f64::max);
            let umax = refs[ri].iter().map(|x| x.0.abs()).fold(0.0, f64::max);
            for (a, b) in s.iter().zip(&refs[ri]) {
                worst = worst.max((a.0 - b.0).abs().max((a.1 - b.1).abs()) / scale);
                worst_rel =
                    worst_rel.max(((a.0 - b.0) / umax).abs().max(((a.1 - b.1) / vmax).abs()));
            }
        }
        println!("theta order {order:3}: max |Δ(u,v)|/u_static = {worst:.2e}, max |Δu|/max|u|, |Δv|/max|v| = {worst_rel:.2e}");
    }
}
