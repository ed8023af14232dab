//! Assembly: the pattern (cell-list neighbour search) and the values (weights and the system
//! operator L), serial and rayon, for 15³, 31³, 63³ particles at h/dx = 1.0 and 1.5.
//! Throughput is in stored 3×3 blocks (= neighbour pairs).

#[path = "common.rs"]
mod common;

use common::{discretization, scene, H_OVER_DX, KERNEL, SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use spm::assembly::{operators, Kernel, Weights};
use spm::core::Par;
use spm::scene::Neighbors;
use std::hint::black_box;

fn assembly(c: &mut Criterion) {
    for &n in &SIZES {
        for &hdx in &H_OVER_DX {
            let (spec, p, h) = scene(n, hdx);
            let radius = KERNEL.support() * h;
            let nb = Neighbors::build(&p.positions, radius, Par::Rayon);
            let mut g = c.benchmark_group(format!("assembly n={n}^3 h/dx={hdx}"));
            g.throughput(Throughput::Elements(nb.pairs() as u64));
            if n >= 63 {
                g.sample_size(10);
            }
            for (name, par) in [("seq", Par::Seq), ("rayon", Par::Rayon)] {
                g.bench_function(BenchmarkId::new("pattern", name), |b| {
                    b.iter(|| black_box(Neighbors::build(&p.positions, radius, par)))
                });
                let d = discretization(&spec, &p, &nb, h);
                g.bench_function(BenchmarkId::new("values", name), |b| {
                    b.iter(|| {
                        let w = Weights::compute(&d, par);
                        black_box(operators::system(&d, &w, par))
                    })
                });
            }
            g.finish();
        }
    }
}

criterion_group!(benches, assembly);
criterion_main!(benches);
