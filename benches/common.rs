//! Scenes shared by the benchmarks: the paper's material on a cube with n points per side.
#![allow(dead_code)]

use spm::assembly::kernel::CubicSpline;
use spm::assembly::Discretization;
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::Neighbors;
use spm::scene::{Particles, SceneSpec};

/// Lattice sizes (points per side) and h/dx of every benchmark.
pub const SIZES: [usize; 3] = [15, 31, 63];
pub const H_OVER_DX: [f64; 2] = [1.0, 1.5];

/// The embedded scene with the paper's formulation at `n` points per side and `h_over_dx`,
/// its particles and h.
pub fn scene(n: usize, h_over_dx: f64) -> (SceneSpec, Particles, f64) {
    let spec = SceneSpec::parse_with_overrides(
        DEFAULT_SCENE_TOML,
        &[
            "formulation.variant=paper".into(),
            format!("lattice.n={n}"),
            format!("kernel.h_over_dx={h_over_dx}"),
            "domain.max=[7,7,7]".into(),
        ],
    )
    .expect("bench scene");
    let p = spec.particles().expect("bench particles");
    let h = spec.smoothing_length(&p);
    (spec, p, h)
}

pub const KERNEL: CubicSpline = CubicSpline;

/// The discretisation of a bench scene.
pub fn discretization<'a>(
    spec: &SceneSpec,
    p: &'a Particles,
    nb: &'a Neighbors,
    h: f64,
) -> Discretization<'a> {
    Discretization {
        particles: p,
        neighbors: nb,
        kernel: &KERNEL,
        h,
        material: spec.material().expect("bench material"),
        formulation: spec.formulation,
    }
}
