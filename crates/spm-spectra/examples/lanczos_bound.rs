//! Lanczos' residual bound on max |λ(L)| against power iteration, at the Lamb scene's lattices:
//! `cargo run --release -p spm-spectra --example lanczos_bound -- 15 29 43`.

use spm_core::Par;
use std::time::Instant;

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("lattice sizes"))
        .collect();
    for n in sizes {
        for gamma in [0.13, 0.0] {
            let o = vec![
                format!("lattice.n={n}"),
                format!("formulation.reciprocal_mass={gamma}"),
            ];
            let spec =
                spm_scene::SceneSpec::parse_with_overrides(spm_scene::spec::DEFAULT_SCENE_TOML, &o)
                    .unwrap();
            let (p, ops) = spm_assembly::assemble_run(
                &spec,
                spm_assembly::AssemblyParams {
                    par: Par::Rayon,
                    memory_limit: None,
                },
            )
            .unwrap();
            let mass = spm_spectra::lanczos::Mass::of(&spec, &p, &ops, Par::Rayon).unwrap();
            for tol in [0.02, 0.005, 0.001, 0.0] {
                let t = Instant::now();
                let m = spm_spectra::lanczos::lanczos_max(
                    &ops.system,
                    &|x| mass.apply(x),
                    tol,
                    if tol == 0.0 { 300 } else { 200 },
                    Par::Rayon,
                );
                println!(
                    "n {n} gamma {gamma} tol {tol}: ritz {:.6e} bound {:.6e} ({:+.3e}) matvecs {} in {:.2} s",
                    m.ritz,
                    m.bound(),
                    m.residual / m.ritz,
                    m.matvecs,
                    t.elapsed().as_secs_f64()
                );
            }
            let t = Instant::now();
            let c = spm_spectra::critical_step(&ops.system, 1.0, 1e-4, 400, Par::Rayon);
            println!(
                "n {n} gamma {gamma} power: {:.6e} in {} ({:.2} s), gershgorin {:.6e}",
                c.lambda_max_abs,
                c.iterations,
                t.elapsed().as_secs_f64(),
                c.gershgorin
            );
        }
    }
}
