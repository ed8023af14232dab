use spm::assembly::{assemble_scene, AssemblyParams, OperatorSet};
use spm::core::Par;
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::{Particles, SceneSpec};

/// The embedded Lamb scene with the paper's formulation (most tests pin the paper's
/// operators; the embedded default is `galerkin`), then `overrides` (which may choose
/// another variant).
pub fn scene(overrides: &[&str]) -> SceneSpec {
    let o: Vec<String> = std::iter::once("formulation.variant=paper")
        .chain(overrides.iter().copied())
        .map(|s| s.to_string())
        .collect();
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).expect("test scene is valid")
}

/// Particles and operators of the default scene with overrides.
pub fn assembled(overrides: &[&str], par: Par) -> (SceneSpec, Particles, OperatorSet) {
    let spec = scene(overrides);
    let (p, ops) = assemble_scene(
        &spec,
        AssemblyParams {
            par,
            ..Default::default()
        },
    )
    .expect("assembles");
    (spec, p, ops)
}

/// A scratch directory under the target dir (never the source tree).
pub fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The path of scratch directory `name` (not cleared).
pub fn scratch_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// [`SceneSpec::parse_with_overrides`] of the embedded Lamb scene with the paper's
/// formulation first, then `overrides`.
pub fn parse_paper<S: AsRef<str>>(overrides: &[S]) -> Result<SceneSpec, spm::scene::SceneError> {
    let o: Vec<String> = std::iter::once("formulation.variant=paper")
        .chain(overrides.iter().map(|s| s.as_ref()))
        .map(|s| s.to_string())
        .collect();
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o)
}

/// A quiet run of `spec` into the scratch directory `name` (replacing what ran there), and
/// that directory.
pub fn run_quiet(spec: &SceneSpec, name: &str) -> (spm::run::Summary, std::path::PathBuf) {
    let dir = scratch(name);
    let mut opts = spm::run::RunOptions::new(&dir);
    opts.quiet = true;
    opts.overwrite = true;
    (spm::run::run(spec, &opts).expect("the run completes"), dir)
}

/// Writes a gridded model `.npz` (`material.model`) with axes `x`, `y`, `z` and ρ, c_p, c_s
/// from `f(x, y, z)` at every node, C order, as `numpy.savez` does (stored members, `<f8`).
pub fn write_model_npz(
    path: &std::path::Path,
    axes: [&[f64]; 3],
    f: impl Fn([f64; 3]) -> [f64; 3],
) {
    use spm::output::npz::{npy_bytes, zip_bytes};
    let le = |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let dims = [axes[0].len(), axes[1].len(), axes[2].len()];
    let mut values = [Vec::new(), Vec::new(), Vec::new()];
    for &x in axes[0] {
        for &y in axes[1] {
            for &z in axes[2] {
                let v = f([x, y, z]);
                for q in 0..3 {
                    values[q].push(v[q]);
                }
            }
        }
    }
    let mut members: Vec<(&str, Vec<u8>)> = vec![
        ("x.npy", npy_bytes("<f8", &[dims[0]], &le(axes[0]))),
        ("y.npy", npy_bytes("<f8", &[dims[1]], &le(axes[1]))),
        ("z.npy", npy_bytes("<f8", &[dims[2]], &le(axes[2]))),
    ];
    for (q, name) in ["rho.npy", "c_p.npy", "c_s.npy"].into_iter().enumerate() {
        members.push((name, npy_bytes("<f8", &dims, &le(&values[q]))));
    }
    std::fs::write(path, zip_bytes(&members).unwrap()).unwrap();
}

/// `n` evenly spaced values from `a` to `b`.
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// The rows of a CSV file with a header line, every field a number.
pub fn read_csv(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect()
}

/// max |a − b| / max |b| over every receiver file, row and column but t (the rows of
/// `receivers/NAME.csv`: t, u, v).
pub fn relative_difference(a: &[Vec<Vec<f64>>], b: &[Vec<Vec<f64>>]) -> f64 {
    let (mut diff, mut size) = (0.0f64, 0.0f64);
    for (fa, fb) in a.iter().zip(b) {
        assert_eq!(fa.len(), fb.len());
        for (ra, rb) in fa.iter().zip(fb) {
            assert_eq!(ra[0], rb[0]);
            for c in 1..7 {
                diff = diff.max((ra[c] - rb[c]).abs());
                size = size.max(rb[c].abs());
            }
        }
    }
    assert!(size > 0.0);
    diff / size
}
