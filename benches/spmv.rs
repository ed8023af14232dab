//! The block-sparse mat-vec y = L x of spm (serial and rayon) against sprs's CSR mat-vec on
//! the same matrix, for 15³, 31³, 63³ particles at h/dx = 1.0 and 1.5. Throughput is in
//! bytes of the operator (values + indices), so criterion reports GB/s.

#[path = "common.rs"]
mod common;

use common::{discretization, scene, H_OVER_DX, KERNEL, SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use spm::assembly::{operators, Kernel, Weights};
use spm::core::Par;
use spm::scene::Neighbors;
use std::hint::black_box;

fn spmv(c: &mut Criterion) {
    for &n in &SIZES {
        for &hdx in &H_OVER_DX {
            let (spec, p, h) = scene(n, hdx);
            let nb = Neighbors::build(&p.positions, KERNEL.support() * h, Par::Rayon);
            let d = discretization(&spec, &p, &nb, h);
            let w = Weights::compute(&d, Par::Rayon);
            let l = operators::system(&d, &w, Par::Rayon);
            drop(nb);
            let csr = l.to_sprs();
            let x: Vec<f64> = (0..3 * p.len()).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut y = vec![0.0; x.len()];
            let mut g = c.benchmark_group(format!("spmv n={n}^3 h/dx={hdx}"));
            g.throughput(Throughput::Bytes(l.bytes() as u64));
            if n >= 63 {
                g.sample_size(20);
            }
            g.bench_function(BenchmarkId::new("spm block", "seq"), |b| {
                b.iter(|| l.mul_vec(black_box(&x), &mut y, Par::Seq))
            });
            g.bench_function(BenchmarkId::new("spm block", "rayon"), |b| {
                b.iter(|| l.mul_vec(black_box(&x), &mut y, Par::Rayon))
            });
            g.bench_function(BenchmarkId::new("sprs csr", "seq"), |b| {
                b.iter(|| {
                    y.iter_mut().for_each(|v| *v = 0.0);
                    sprs::prod::mul_acc_mat_vec_csr(csr.view(), black_box(&x[..]), &mut y[..])
                })
            });
            g.finish();
        }
    }
}

criterion_group!(benches, spmv);
criterion_main!(benches);
