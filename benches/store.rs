//! What the operator store buys: loading a geometry's run operators against assembling them,
//! for 15³, 31³, 63³ particles at h/dx = 1.0 and 1.5; and stepping k = 1, 2, 4, 8, 16 load cases
//! together (one read of L per step for all k). `spm bench store` reports the same as tables.

#[path = "common.rs"]
mod common;

use common::{H_OVER_DX, SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use spm::assembly::{assemble_run, AssemblyParams, LocalContext};
use spm::core::Par;
use spm::run::system::{CaseTerms, OperatorSystem};
use spm::store::{key_of, Store};
use spm::studies::bench::timing::bench_scene;
use spm::time::{Integrator, SecondOrderSystem};
use std::hint::black_box;

fn store(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("spm-bench-store-{}", std::process::id()));
    for &n in &SIZES {
        for &hdx in &H_OVER_DX {
            let spec = bench_scene(n, hdx);
            let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
            let s = Store::new(&dir);
            let key = key_of(&spec).unwrap();
            s.save(&key, &spec, &ops, 0.0).unwrap();
            let mut g = c.benchmark_group(format!("store n={n}^3 h/dx={hdx}"));
            g.sample_size(10);
            g.throughput(Throughput::Bytes(ops.bytes() as u64));
            g.bench_function("assemble", |b| {
                b.iter(|| assemble_run(black_box(&spec), AssemblyParams::default()).unwrap())
            });
            g.bench_function("load", |b| {
                b.iter(|| s.load(black_box(&key), p.len(), u64::MAX).unwrap().unwrap())
            });
            g.finish();
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn cases(c: &mut Criterion) {
    for &n in &SIZES[..2] {
        let spec = bench_scene(n, 1.0);
        let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
        let local = LocalContext::new(&spec, &p, &ops, Par::Rayon).unwrap();
        let (terms, _) =
            spm::run::forcing::forcing(&spec, &p, &ops, &local, std::path::Path::new(".")).unwrap();
        let mut g = c.benchmark_group(format!("step k cases n={n}^3 h/dx=1"));
        for k in [1usize, 2, 4, 8, 16] {
            let cs: Vec<CaseTerms> = (0..k)
                .map(|_| CaseTerms {
                    forcing: terms.clone(),
                    prescribed: None,
                })
                .collect();
            let sys = OperatorSystem::new(&ops, 1.0, &cs, spec.filter.levels, Par::Rayon);
            let mut cd = Integrator::central_difference(0.05, sys.dofs());
            let mut st = cd.start(&sys, vec![0.0; sys.dofs()], &vec![0.0; sys.dofs()]);
            // Elements = cases, so criterion reports cases per second.
            g.throughput(Throughput::Elements(k as u64));
            g.bench_function(BenchmarkId::new("step", k), |b| {
                b.iter(|| cd.step(&sys, &mut st).unwrap())
            });
        }
        g.finish();
    }
}

criterion_group!(benches, store, cases);
criterion_main!(benches);
