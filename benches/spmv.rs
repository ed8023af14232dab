//! The mat-vec y = L x of every storage of L (blocks, symmetric, stencil; f64 and f32;
//! serial and rayon) against sprs's CSR mat-vec on the same matrix, a STREAM triad on arrays
//! of the same size as L, and one full central-difference step, for 15³, 31³, 63³ particles
//! at h/dx = 1.0 and 1.5. Throughput is in bytes moved (the stored arrays, x and y once), so
//! criterion reports GB/s. `spm bench` reports the same as tables, with ratios.

#[path = "common.rs"]
mod common;

use common::{H_OVER_DX, SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use spm::assembly::{assemble_run, AssemblyParams, LocalContext};
use spm::core::{Par, StepMatrix};
use spm::run::system::{CaseTerms, OperatorSystem};
use spm::studies::bench::bandwidth::STORAGES;
use spm::studies::bench::timing::bench_scene;
use spm::time::{Integrator, SecondOrderSystem};
use std::hint::black_box;

fn spmv(c: &mut Criterion) {
    for &n in &SIZES {
        for &hdx in &H_OVER_DX {
            let mut spec = bench_scene(n, hdx);
            spec.filter.alpha = 0.0;
            let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
            let l = &ops.system;
            let dofs = 3 * l.nrows();
            let x: Vec<f64> = (0..dofs).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut y = vec![0.0; dofs];
            let mut g = c.benchmark_group(format!("spmv n={n}^3 h/dx={hdx}"));
            if n >= 63 {
                g.sample_size(20);
            }
            for (storage, f32) in STORAGES {
                let m = StepMatrix::build(l, storage, f32, Par::Rayon);
                g.throughput(Throughput::Bytes((m.bytes() + 16 * dofs) as u64));
                for (name, par) in [("seq", Par::Seq), ("rayon", Par::Rayon)] {
                    g.bench_function(BenchmarkId::new(m.describe(), name), |b| {
                        b.iter(|| m.mul_multi_scaled(black_box(&x), &mut y, 1, 1.0, par))
                    });
                }
            }
            g.throughput(Throughput::Bytes((l.bytes() + 16 * dofs) as u64));
            let csr = l.to_sprs();
            g.bench_function(BenchmarkId::new("sprs csr", "seq"), |b| {
                b.iter(|| {
                    y.iter_mut().for_each(|v| *v = 0.0);
                    sprs::prod::mul_acc_mat_vec_csr(csr.view(), black_box(&x[..]), &mut y[..])
                })
            });
            drop(csr);
            // The triad a = b + s c on three arrays holding L's bytes together.
            let len = l.bytes() / 24;
            let (mut a, bv, cv) = (vec![0.0; len], vec![1.0; len], vec![2.0; len]);
            g.throughput(Throughput::Bytes(24 * len as u64));
            g.bench_function(BenchmarkId::new("triad", "seq"), |b| {
                b.iter(|| {
                    for i in 0..len {
                        a[i] = bv[i] + 3.0 * cv[i];
                    }
                    black_box(&mut a);
                })
            });
            drop((a, bv, cv));
            // One full step: mat-vec, 1/ρ, load, dashpots, update, blow-up check.
            let local = LocalContext::new(&spec, &p, &ops, Par::Rayon).unwrap();
            let (terms, _) =
                spm::run::forcing::forcing(&spec, &p, &ops, &local, std::path::Path::new("."))
                    .unwrap();
            let cs = [CaseTerms {
                forcing: terms,
                prescribed: None,
            }];
            let sys = OperatorSystem::new(&ops, 1.0, &cs, spec.filter.levels, Par::Rayon);
            let mut cd = Integrator::central_difference(0.02, sys.dofs());
            let mut st = cd.start(&sys, vec![0.0; sys.dofs()], &vec![0.0; sys.dofs()]);
            g.throughput(Throughput::Bytes((l.bytes() + 16 * dofs) as u64));
            g.bench_function(BenchmarkId::new("step blocks f64", "rayon"), |b| {
                b.iter(|| cd.step(&sys, &mut st).unwrap())
            });
            g.finish();
        }
    }
}

criterion_group!(benches, spmv);
criterion_main!(benches);
