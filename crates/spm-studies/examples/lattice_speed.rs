//! Mat-vec times of galerkin's L in each storage (the lattice kernel is the stencil
//! storage's one-case product): `cargo run --release -p spm-studies --example lattice_speed -- 43 63`.

use spm_core::{Par, StepMatrix, Storage};
use std::time::Instant;

fn main() {
    for n in std::env::args()
        .skip(1)
        .map(|a| a.parse::<usize>().unwrap())
    {
        let mut o = vec![format!("lattice.n={n}")];
        // Extra overrides, e.g. SPM_SET="formulation.variant=paper;kernel.h_over_dx=1".
        if let Ok(extra) = std::env::var("SPM_SET") {
            o.extend(extra.split(';').map(String::from));
        }
        let spec =
            spm_scene::SceneSpec::parse_with_overrides(spm_scene::spec::DEFAULT_SCENE_TOML, &o)
                .unwrap();
        let (_, ops) = spm_assembly::assemble_run(&spec, Default::default()).unwrap();
        let l = ops.system;
        let x: Vec<f64> = (0..3 * l.nrows())
            .map(|i| (i as f64 * 0.37).sin())
            .collect();
        let mut y = vec![0.0; x.len()];
        let blocks = l.nnz_blocks() as f64;
        for (storage, f32) in [
            (Storage::Blocks, false),
            (Storage::Stencil, false),
            (Storage::Stencil, true),
        ] {
            let m = StepMatrix::build(&l, storage, f32, Par::Rayon);
            let mut best = f64::INFINITY;
            for _ in 0..8 {
                let t = Instant::now();
                m.mul_multi_scaled(&x, &mut y, 1, 1.0, Par::Rayon);
                best = best.min(t.elapsed().as_secs_f64());
            }
            println!(
                "n {n} {}: {:.3e} s, {:.2} G block-products/s ({:.1} GFMA/s), {:.1} GB/s of its bytes ({})",
                m.describe(),
                best,
                blocks / best / 1e9,
                9.0 * blocks / best / 1e9,
                (m.bytes() + 16 * x.len()) as f64 / best / 1e9,
                m.summary()
            );
        }
    }
}
