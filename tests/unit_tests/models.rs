//! Gridded material models (`material.model`): the `.npz` and SW4 rfile readers against
//! files written here (a round trip, trilinear interpolation exact on a linear field, the
//! depth blocks of an rfile), every refusal with its key and grid index, a model equal to a
//! homogeneous material or to a `[[materials]]` layer giving those scenes' operators, the
//! store key following the file's content, and the path relative to the scene file.

use super::common::{linspace, scratch, write_model_npz};
use spm::scene::spec::model::{material_of_speeds, ModelFormat};
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;
use std::path::Path;

/// The galerkin Lamb box [0, 7]³ at `n`³ with `extra` overrides.
fn galerkin(n: usize, extra: &[String]) -> Result<SceneSpec, spm::scene::SceneError> {
    let mut o = vec![
        "formulation.variant=galerkin".to_string(),
        format!("lattice.n={n}"),
        "reference.kind=none".to_string(),
    ];
    o.extend(extra.iter().cloned());
    SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o)
}

/// `[material]` replaced by a model at `path`.
fn with_model(path: &str) -> String {
    format!("material={{model={path:?}}}")
}

/// A linear ρ, c_p, c_s (admissible on [−1, 8]³).
fn linear(x: [f64; 3]) -> [f64; 3] {
    [
        2.0 + 0.1 * x[0] - 0.05 * x[1] + 0.02 * x[2],
        3.0 + 0.2 * x[0] + 0.1 * x[1] + 0.1 * x[2],
        1.5 + 0.05 * x[0] + 0.03 * x[1] - 0.02 * x[2],
    ]
}

/// An SW4 rfile (the layout of `spm_scene::spec::model::rfile`): little-endian, precision
/// `prec`, a flat topography block, then `blocks` of (hh, hv, z0, [ni, nj, nk]) whose values
/// at (x, y, z) are `f(block, x)` (ρ, c_p, c_s, and Q_p = 100, Q_s = 50 with attenuation).
fn rfile_bytes(
    prec: usize,
    attenuation: bool,
    blocks: &[(f64, f64, f64, [usize; 3])],
    f: impl Fn(usize, [f64; 3]) -> [f64; 3],
) -> Vec<u8> {
    let mut b = Vec::new();
    let i32 = |b: &mut Vec<u8>, v: i32| b.extend_from_slice(&v.to_le_bytes());
    let f64_ = |b: &mut Vec<u8>, v: f64| b.extend_from_slice(&v.to_le_bytes());
    let val = |b: &mut Vec<u8>, v: f64| match prec {
        8 => b.extend_from_slice(&v.to_le_bytes()),
        _ => b.extend_from_slice(&(v as f32).to_le_bytes()),
    };
    i32(&mut b, 1);
    i32(&mut b, prec as i32);
    i32(&mut b, attenuation as i32);
    f64_(&mut b, 0.0); // azimuth
    f64_(&mut b, -118.5); // lon0
    f64_(&mut b, 34.0); // lat0
    let proj = b"+proj=utm +zone=11";
    i32(&mut b, proj.len() as i32);
    b.extend_from_slice(proj);
    i32(&mut b, blocks.len() as i32 + 1);
    let (hh0, [ni0, nj0, _]) = (blocks[0].0, blocks[0].3);
    let nc = if attenuation { 5 } else { 3 };
    let headers = std::iter::once((hh0, 1.0, 0.0, 1, [ni0, nj0, 1]))
        .chain(blocks.iter().map(|&(hh, hv, z0, d)| (hh, hv, z0, nc, d)));
    for (hh, hv, z0, nc, d) in headers {
        for v in [hh, hv, z0] {
            f64_(&mut b, v);
        }
        for v in [nc, d[0], d[1], d[2]] {
            i32(&mut b, v as i32);
        }
    }
    for _ in 0..ni0 * nj0 {
        val(&mut b, 0.0); // the topography's elevation
    }
    for (q, &(hh, hv, z0, [ni, nj, nk])) in blocks.iter().enumerate() {
        for i in 0..ni {
            for j in 0..nj {
                for k in 0..nk {
                    let x = [i as f64 * hh, j as f64 * hh, z0 + k as f64 * hv];
                    let v = f(q, x);
                    for c in v.into_iter().chain([100.0, 50.0]).take(nc) {
                        val(&mut b, c);
                    }
                }
            }
        }
    }
    b
}

/// Points of [0, 7]³ from a fixed sequence (a Weyl sequence of the golden ratio's powers).
fn points(count: usize) -> Vec<[f64; 3]> {
    let g = [
        0.618_033_988_749_895,
        0.754_877_666_246_693,
        0.569_840_290_998_053,
    ];
    (1..=count)
        .map(|i| std::array::from_fn(|a| 7.0 * (i as f64 * g[a]).fract()))
        .collect()
}

/// Relative difference of two materials (the largest over λ, μ, ρ).
fn rel(a: spm::core::Material, b: spm::core::Material) -> f64 {
    [(a.lambda, b.lambda), (a.mu, b.mu), (a.rho, b.rho)]
        .iter()
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn an_npz_model_is_read_back_and_trilinear_exact_on_a_linear_field() {
    let dir = scratch("model-npz");
    // Uneven axes beyond the box.
    let x = [-0.5, 1.0, 3.2, 7.5];
    let y = [0.0, 2.0, 7.0];
    let z = [-1.0, 0.3, 0.9, 4.0, 8.0];
    write_model_npz(&dir.join("m.npz"), [&x, &y, &z], linear);
    let spec = galerkin(7, &[with_model("m.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap();
    let grid = spec.material.grid.as_ref().unwrap();
    assert_eq!(grid.format, ModelFormat::Npz);
    assert_eq!(grid.blocks.len(), 1);
    let b = &grid.blocks[0];
    assert_eq!(b.dims(), [4, 3, 5]);
    assert_eq!(b.axes, [x.to_vec(), y.to_vec(), z.to_vec()]);
    // Node (i, j, k) at (i·ny + j)·nz + k, bit for bit.
    let n = (2 * 3 + 1) * 5 + 3;
    assert_eq!([b.rho[n], b.c_p[n], b.c_s[n]], linear([x[2], y[1], z[3]]));
    // The path made absolute (OUT/scene.toml names the file from anywhere).
    assert!(Path::new(spec.material.model.as_ref().unwrap()).is_absolute());
    // Trilinear interpolation reproduces a linear ρ, c_p, c_s to rounding.
    let field = spec.material_field().unwrap();
    for p in points(200) {
        let want = material_of_speeds(linear(p));
        let got = field.at(p);
        assert!(rel(got, want) < 1e-14, "{p:?}: {got:?} against {want:?}");
    }
    // The node ranges bound the field: the slowest c_s and the fastest c_p.
    let cs: Vec<f64> = b.c_s.clone();
    assert_eq!(
        field.slowest_c_s(),
        cs.iter().cloned().fold(f64::INFINITY, f64::min)
    );
    assert_eq!(
        field.fastest_c_p(),
        b.c_p.iter().cloned().fold(0.0, f64::max)
    );
    // float32 members are read as f32 (either byte order).
    use spm::output::npz::{npy_bytes, zip_bytes};
    let f32s = |v: &[f64], big: bool| -> Vec<u8> {
        v.iter()
            .flat_map(|&x| match big {
                false => (x as f32).to_le_bytes(),
                true => (x as f32).to_be_bytes(),
            })
            .collect()
    };
    let (ax, vals) = ([0.0, 7.0], [1.5f64; 8]);
    let c_p = [3.25f64; 8];
    let members = vec![
        ("x.npy", npy_bytes("<f4", &[2], &f32s(&ax, false))),
        ("y.npy", npy_bytes(">f4", &[2], &f32s(&ax, true))),
        ("z.npy", npy_bytes("<f4", &[2], &f32s(&ax, false))),
        ("rho.npy", npy_bytes("<f4", &[2, 2, 2], &f32s(&vals, false))),
        ("c_p.npy", npy_bytes(">f4", &[2, 2, 2], &f32s(&c_p, true))),
        (
            "c_s.npy",
            npy_bytes("<f4", &[2, 2, 2], &f32s(&[1.0; 8], false)),
        ),
    ];
    std::fs::write(dir.join("f32.npz"), zip_bytes(&members).unwrap()).unwrap();
    let spec = galerkin(7, &[with_model("f32.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap();
    let m = spec.material_field().unwrap().at([1.0, 2.0, 3.0]);
    assert_eq!(m, material_of_speeds([1.5, 3.25, 1.0]));
}

#[test]
fn an_rfile_is_read_in_both_precisions_with_its_depth_blocks() {
    let dir = scratch("model-rfile");
    // Two material blocks: 0 ≤ z ≤ 4 at hh = 1, hv = 0.5, and 4 ≤ z ≤ 8 at hh = 0.5, hv = 1,
    // each with its own linear field (a jump at z = 4).
    let blocks = [(1.0, 0.5, 0.0, [8, 8, 9]), (0.5, 1.0, 4.0, [15, 15, 5])];
    let f = |q: usize, x: [f64; 3]| {
        let v = linear(x);
        if q == 0 {
            v
        } else {
            [v[0] + 0.5, v[1] + 1.0, v[2] + 0.25]
        }
    };
    for (prec, att) in [(8, false), (4, true)] {
        let name = format!("m{prec}.rfile");
        std::fs::write(dir.join(&name), rfile_bytes(prec, att, &blocks, f)).unwrap();
        let spec = galerkin(7, &[with_model(&name)])
            .unwrap()
            .with_model(&dir)
            .unwrap();
        let grid = spec.material.grid.as_ref().unwrap();
        assert_eq!(
            grid.format,
            ModelFormat::Rfile {
                precision: prec as u32,
                attenuation: att,
                azimuth: 0.0,
                lon0: -118.5,
                lat0: 34.0,
                projection: "+proj=utm +zone=11".into(),
            }
        );
        assert_eq!(grid.blocks.len(), 2);
        assert_eq!(grid.blocks[1].dims(), [15, 15, 5]);
        assert_eq!(grid.blocks[1].axes[2], vec![4.0, 5.0, 6.0, 7.0, 8.0]);
        // f32 rounds each value to 6e-8 of it; f64 interpolation is exact to rounding.
        let tol = if prec == 8 { 1e-14 } else { 3e-7 };
        for p in points(100) {
            let q = usize::from(p[2] >= 4.0);
            let want = material_of_speeds(f(q, p));
            let got = grid.at(p);
            assert!(
                rel(got, want) < tol,
                "{prec}: {p:?}: {got:?} against {want:?}"
            );
        }
        // A point at z0 of block 1 belongs to it (SW4's rule).
        let want = material_of_speeds(f(1, [3.0, 3.0, 4.0]));
        assert!(rel(grid.at([3.0, 3.0, 4.0]), want) < tol);
    }
}

/// The problem of a scene whose model is the file `name` written with `bytes`.
fn problem(dir: &Path, name: &str, bytes: &[u8], extra: &[String]) -> String {
    std::fs::write(dir.join(name), bytes).unwrap();
    let mut o = vec![with_model(name)];
    o.extend(extra.iter().cloned());
    galerkin(7, &o)
        .and_then(|s| s.with_model(dir))
        .unwrap_err()
        .to_string()
}

/// The bytes of an `.npz` written by [`write_model_npz`] on the given axes with `f`.
fn npz(dir: &Path, axes: [&[f64]; 3], f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<u8> {
    let p = dir.join("tmp.npz");
    write_model_npz(&p, axes, f);
    std::fs::read(p).unwrap()
}

#[test]
fn bad_models_are_refused_with_the_key_and_the_grid_index() {
    let dir = scratch("model-bad");
    let ax = linspace(0.0, 7.0, 4);
    let at = |i: usize, j: usize, k: usize| [ax[i], ax[j], ax[k]];
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "nan.npz",
            npz(&dir, [&ax, &ax, &ax], |x| {
                let mut v = linear(x);
                if x == at(1, 2, 0) {
                    v[1] = f64::NAN;
                }
                v
            }),
            "c_p = NaN at node [1, 2, 0] at (x, y, z) = (2.3333333333333335, 4.666666666666667, 0): expected finite values",
        ),
        (
            "negative.npz",
            npz(&dir, [&ax, &ax, &ax], |x| {
                let mut v = linear(x);
                if x == at(3, 0, 2) {
                    v[0] = -1.0;
                }
                v
            }),
            "rho = -1 at node [3, 0, 2]",
        ),
        (
            "bulk.npz",
            npz(&dir, [&ax, &ax, &ax], |x| {
                let mut v = linear(x);
                if x == at(0, 1, 3) {
                    v[1] = 1.1 * v[2];
                }
                v
            }),
            "at node [0, 1, 3] at (x, y, z) = (0, 2.3333333333333335, 7): expected c_p² > 4/3 c_s² (a positive bulk modulus)",
        ),
        (
            "short.npz",
            npz(&dir, [&linspace(0.0, 6.5, 3), &ax, &ax], linear),
            "the grid spans x in [0, 6.5], 0.5 short of the box's max x = 7: expected a grid that covers the box [0, 7] in x",
        ),
        (
            "low.npz",
            npz(&dir, [&ax, &ax, &linspace(0.25, 7.0, 3)], linear),
            "the grid spans z in [0.25, 7], 0.25 short of the box's min z = 0",
        ),
        (
            "unsorted.npz",
            npz(&dir, [&ax, &[0.0, 5.0, 3.0, 7.0], &ax], linear),
            "y[2] = 3 after y[1] = 5: expected strictly increasing coordinates along y",
        ),
        (
            "big-endian.rfile",
            {
                let mut b = rfile_bytes(8, false, &[(1.0, 1.0, 0.0, [8, 8, 8])], |_, x| linear(x));
                b[..4].copy_from_slice(&1i32.to_be_bytes());
                b
            },
            "a big-endian SW4 rfile (magic number 1 in big-endian byte order): expected a little-endian rfile",
        ),
        (
            "truncated.rfile",
            {
                let b = rfile_bytes(4, false, &[(1.0, 1.0, 0.0, [8, 8, 8])], |_, x| linear(x));
                b[..b.len() - 4].to_vec()
            },
            "bytes, the header gives",
        ),
        (
            "gap.rfile",
            rfile_bytes(
                8,
                false,
                &[(1.0, 1.0, 0.0, [8, 8, 3]), (1.0, 1.0, 3.0, [8, 8, 5])],
                |_, x| linear(x),
            ),
            "block 1 ends at depth 2, 1 above block 2's z0 = 3",
        ),
        (
            "rfile-bulk.rfile",
            rfile_bytes(8, false, &[(1.0, 1.0, 0.0, [8, 8, 8])], |_, x| {
                let v = linear(x);
                if x == [2.0, 3.0, 4.0] {
                    [v[0], v[2], v[2]]
                } else {
                    v
                }
            }),
            "at node [2, 3, 4] at (x, y, z) = (2, 3, 4): expected c_p² > 4/3 c_s²",
        ),
        (
            "notzip.npz",
            b"not a zip".to_vec(),
            "not a zip archive",
        ),
    ];
    for (name, bytes, want) in &cases {
        let e = problem(&dir, name, bytes, &[]);
        assert!(e.starts_with("material.model = \""), "{name}: {e}");
        assert!(e.contains(name), "{name}: the path in {e}");
        assert!(
            e.contains(want),
            "{name}: {e}\n  expected to contain {want}"
        );
    }
    // Missing arrays and wrong shapes, from .npy members written here.
    use spm::output::npz::{npy_bytes, zip_bytes};
    let le = |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let axis = npy_bytes("<f8", &[4], &le(&ax));
    let cube = npy_bytes("<f8", &[4, 4, 4], &le(&[1.0; 64]));
    let flat = npy_bytes("<f8", &[4, 16], &le(&[1.0; 64]));
    let missing = [
        ("x.npy", axis.clone()),
        ("y.npy", axis.clone()),
        ("z.npy", axis.clone()),
        ("rho.npy", cube.clone()),
        ("c_p.npy", cube.clone()),
    ];
    let e = problem(&dir, "missing.npz", &zip_bytes(&missing).unwrap(), &[]);
    assert!(
        e.contains("no array c_s (arrays: c_p, rho, x, y, z)"),
        "{e}"
    );
    let mut shape = missing.to_vec();
    shape[3].1 = flat;
    shape.push(("c_s.npy", cube.clone()));
    let e = problem(&dir, "shape.npz", &zip_bytes(&shape).unwrap(), &[]);
    assert!(
        e.contains("rho has shape [4, 16]: expected shape (len(x), len(y), len(z)) = (4, 4, 4)"),
        "{e}"
    );
    // A file that is not there: the resolved path.
    let e = galerkin(7, &[with_model("none/m.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap_err()
        .to_string();
    let resolved = std::path::absolute(dir.join("none/m.npz")).unwrap();
    assert!(
        e.starts_with(&format!(
            "material.model = \"{}\": cannot read it",
            resolved.display()
        )),
        "{e}"
    );
    // The paper's formulation refuses a model as it refuses [[materials]]; a constant
    // beside the model, and a model in a region, are refused at their keys.
    let e = galerkin(
        7,
        &[with_model("m.npz"), "formulation.variant=paper".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("material.model = \"m.npz\" with formulation.variant = \"paper\": expected formulation.variant = \"galerkin\""),
        "{e}"
    );
    let e = galerkin(7, &["material={model=\"m.npz\",rho=2}".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("material.rho = 2: expected no constant beside material.model"),
        "{e}"
    );
    let region = r#"materials=[{region={type="layer",z_min=0,z_max=1},material={model="m.npz"}}]"#;
    let e = galerkin(7, &[region.into()]).unwrap_err().to_string();
    assert!(
        e.starts_with("materials[0].material.model = \"m.npz\""),
        "{e}"
    );
    let e = galerkin(7, &[with_model("m.npz"), "reference.kind=lamb".into()]);
    assert!(e.unwrap_err().to_string().contains("with material.model"));
    // A run refuses a bad model before it writes anything.
    let out = dir.join("out");
    let spec = galerkin(7, &[with_model("negative.npz")]).unwrap();
    let mut opts = spm::run::RunOptions::new(&out);
    opts.base_dir = dir.clone();
    opts.quiet = true;
    let e = spm::run::run(&spec, &opts).unwrap_err().to_string();
    assert!(e.contains("rho = -1 at node [3, 0, 2]"), "{e}");
    assert!(!out.exists(), "nothing written");
}

/// Max over entries of |a − b|, relative to the largest |b|.
fn rel_diff(a: &spm::core::BlockCsr, b: &spm::core::BlockCsr, scale_a: f64) -> f64 {
    let mut diff: f64 = 0.0;
    let mut norm: f64 = 0.0;
    for r in 0..b.nrows() {
        let ra: Vec<_> = a.row(r).collect();
        let rb: Vec<_> = b.row(r).collect();
        assert_eq!(ra.len(), rb.len(), "the same pattern, row {r}");
        for ((ca, ma), (cb, mb)) in ra.iter().zip(&rb) {
            assert_eq!(ca, cb);
            diff = diff.max((*ma * scale_a - *mb).abs().max());
            norm = norm.max(mb.abs().max());
        }
    }
    diff / norm
}

#[test]
fn a_model_of_one_material_gives_the_homogeneous_operators() {
    let dir = scratch("model-uniform");
    let (c_p, c_s, rho) = (2.5, 1.25, 2.0);
    let ax = [0.0, 7.0];
    write_model_npz(&dir.join("u.npz"), [&ax, &ax, &ax], |_| [rho, c_p, c_s]);
    let model = galerkin(9, &[with_model("u.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap();
    let plain = galerkin(9, &[format!("material={{c_p={c_p},c_s={c_s},rho={rho}}}")]).unwrap();
    let (_, a) = spm::assembly::assemble_scene(&model, Default::default()).unwrap();
    let (_, b) = spm::assembly::assemble_scene(&plain, Default::default()).unwrap();
    // K the same; L holds ρ with the model (ρ applied when stepping without): L/1 = L/ρ.
    assert_eq!(model.operator_density().unwrap(), 1.0);
    assert_eq!(plain.operator_density().unwrap(), rho);
    let dk = rel_diff(&a.stiffness, &b.stiffness, 1.0);
    let dl = rel_diff(&a.system, &b.system, rho);
    assert!(dk < 1e-14 && dl < 1e-14, "K {dk:e}, L {dl:e}");
    // The store key: not the homogeneous scene's; the same content elsewhere, the same key;
    // another content, another key.
    let key = spm::store::key_of(&model).unwrap();
    assert_ne!(key, spm::store::key_of(&plain).unwrap());
    std::fs::create_dir_all(dir.join("elsewhere")).unwrap();
    std::fs::copy(dir.join("u.npz"), dir.join("elsewhere/v.npz")).unwrap();
    let moved = galerkin(9, &[with_model("elsewhere/v.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap();
    assert_eq!(key, spm::store::key_of(&moved).unwrap());
    write_model_npz(&dir.join("u.npz"), [&ax, &ax, &ax], |_| [rho, c_p, 1.0]);
    let edited = galerkin(9, &[with_model("u.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap();
    assert_ne!(key, spm::store::key_of(&edited).unwrap());
    // A model not read has no key.
    assert!(spm::store::key_of(&galerkin(9, &[with_model("u.npz")]).unwrap()).is_err());
}

#[test]
fn a_two_layer_model_gives_the_layer_scene_s_operators() {
    let dir = scratch("model-layers");
    // [[materials]]: z < 2.5 has c_p = 2, c_s = 1, ρ = 0.8 over λ = μ = ρ = 1; the model
    // holds the same with its jump between nodes 1e-9 apart (no cell sample between them).
    let layer = r#"materials=[{region={type="layer",z_min=0.0,z_max=2.5},material={c_p=2.0,c_s=1.0,rho=0.8}}]"#;
    let (top, bottom) = ([0.8, 2.0, 1.0], [1.0, 3f64.sqrt(), 1.0]);
    let ax = [0.0, 7.0];
    let z = [0.0, 2.5 - 1e-9, 2.5, 7.0];
    write_model_npz(&dir.join("l.npz"), [&ax, &ax, &z], |x| {
        if x[2] < 2.5 {
            top
        } else {
            bottom
        }
    });
    let model = galerkin(9, &[with_model("l.npz")])
        .unwrap()
        .with_model(&dir)
        .unwrap();
    let regions = galerkin(9, &[layer.into()]).unwrap();
    let (p, a) = spm::assembly::assemble_scene(&model, Default::default()).unwrap();
    let (_, b) = spm::assembly::assemble_scene(&regions, Default::default()).unwrap();
    let dk = rel_diff(&a.stiffness, &b.stiffness, 1.0);
    let dl = rel_diff(&a.system, &b.system, 1.0);
    assert!(dk < 1e-14 && dl < 1e-14, "K {dk:e}, L {dl:e}");
    let (ra, rb) = (
        spm::assembly::galerkin::cell_densities(&p, &model.material_field().unwrap()).unwrap(),
        spm::assembly::galerkin::cell_densities(&p, &regions.material_field().unwrap()).unwrap(),
    );
    // A sum of CELL_SAMPLES³ = 512 densities against count-weighted means: 512 roundings.
    let dr = ra
        .iter()
        .zip(&rb)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max);
    assert!(dr < 512.0 * f64::EPSILON, "ρ_I {dr:e}");
    assert!(rb.iter().any(|&r| r > 0.8 && r < 1.0), "a cut cell");
    // The notes spm check prints: the grid, the node ranges and the speeds.
    let notes = model.notes().join("\n");
    assert!(
        notes.contains("npz, 1 block of 2×2×4 nodes; rho in [0.8, 1], c_p in [1.7320508075688772, 2], c_s in [1, 1]"),
        "{notes}"
    );
    assert!(
        notes.contains("a gridded model: c_s from 1 to 1, c_p up to 2"),
        "{notes}"
    );
}

/// `spm check SCENE` reads a relative model next to the scene file (not the working
/// directory) and checks the assembly and critical step with it.
#[test]
fn a_relative_model_is_read_from_the_scene_file_s_directory() {
    let dir = scratch("model-relative");
    std::fs::create_dir_all(dir.join("models")).unwrap();
    let ax = [0.0, 7.0];
    write_model_npz(&dir.join("models/m.npz"), [&ax, &ax, &ax], linear);
    let scene = dir.join("scene.toml");
    // The embedded scene's [material] constants removed: the model alone.
    let mut spec = galerkin(7, &[]).unwrap();
    spec.material = Default::default();
    spec.material.model = Some("models/m.npz".into());
    std::fs::write(&scene, spec.to_toml()).unwrap();
    let scene = scene.to_str().unwrap();
    spm::cli::run(["spm", "check", "--no-store", scene]).unwrap();
    let e = spm::cli::run([
        "spm",
        "check",
        "--no-store",
        "--set",
        "domain.max=[8,7,7]",
        scene,
    ])
    .unwrap_err();
    assert!(e.to_string().contains("1 problem"), "{e}");
}

/// Models written by numpy itself (`np.savez`, and `np.savez_compressed` with a float32
/// array: Deflate members) are read to the same linear field.
#[test]
fn models_written_by_numpy_are_read() {
    let dir = scratch("model-numpy");
    super::python::python("tests/python/model_npz.py", &[&dir]);
    for (name, tol) in [("plain.npz", 1e-14), ("compressed.npz", 1e-7)] {
        let spec = galerkin(7, &[with_model(name)])
            .unwrap()
            .with_model(&dir)
            .unwrap();
        let field = spec.material_field().unwrap();
        for p in points(100) {
            let want = material_of_speeds(linear(p));
            assert!(rel(field.at(p), want) < tol, "{name} {p:?}");
        }
    }
}
