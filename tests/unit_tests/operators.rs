//! Structure of the assembled operators: block symmetry, parallel = serial, mat-vec = sprs.

use super::common::assembled;
use spm::core::Par;
use spm::scene::Neighbors;

#[test]
fn stiffness_blocks_are_symmetric_and_uniform_interior_is_pair_symmetric() {
    for hdx in ["1.0", "1.5"] {
        let (_, p, ops) = assembled(
            &["lattice.n=11", &format!("kernel.h_over_dx={hdx}")],
            Par::Rayon,
        );
        let r = 2.0 * ops.h;
        let scale = ops
            .stiffness
            .blocks()
            .iter()
            .flat_map(|b| b.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for a in 0..p.len() {
            for (b, m) in ops.stiffness.row(a) {
                // K_ik^ab = K_ki^ab exactly: the Hessian W_,ik is built from products x_i x_k.
                assert_eq!(m, m.transpose(), "block ({a}, {b})");
                let far = |c: usize| p.domain.distance_to_boundary(&p.positions[c]) >= r;
                if far(a) && far(b) {
                    // K^ab = K(x_ab) V_b and K^ba = K(x_ba) V_a with V_a = V_b to rounding.
                    let mt = ops.stiffness.block(b, a).expect("symmetric pattern");
                    assert!(
                        (m - mt).norm() <= 64.0 * f64::EPSILON * scale,
                        "pair ({a}, {b})"
                    );
                }
            }
        }
    }
}

#[test]
fn parallel_assembly_equals_serial_bit_for_bit() {
    let over = [
        "lattice.n=9",
        "kernel.h_over_dx=1.5",
        "lattice.jitter=0.2",
        "lattice.seed=5",
        "formulation.traction=\"consistent\"",
    ];
    let (_, _, s) = assembled(&over, Par::Seq);
    let (_, _, r) = assembled(&over, Par::Rayon);
    assert_eq!(s.weights, r.weights);
    assert_eq!(s.stiffness, r.stiffness);
    assert_eq!(s.boundary, r.boundary);
    assert_eq!(s.system, r.system);
    assert_eq!(s.traction, r.traction);
    assert_eq!(s.filter, r.filter);
    assert_eq!(s.deconvolution, r.deconvolution);
}

#[test]
fn block_matvec_equals_sprs_and_is_thread_independent() {
    let (_, p, ops) = assembled(&["lattice.n=10", "kernel.h_over_dx=1.2"], Par::Rayon);
    let n = 3 * p.len();
    let x: Vec<f64> = (0..n)
        .map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    for m in [&ops.stiffness, &ops.boundary, &ops.system] {
        let (mut ys, mut yr, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        m.mul_vec(&x, &mut ys, Par::Seq);
        m.mul_vec(&x, &mut yr, Par::Rayon);
        assert_eq!(ys, yr, "one writer per row: bit-identical");
        let s = m.to_sprs();
        sprs::prod::mul_acc_mat_vec_csr(s.view(), &x[..], &mut z[..]);
        // Different summation order: |Δ| ≤ 2 k ε Σ_j |a_ij x_j| with k ≤ row length.
        for (row, (a, b)) in ys.iter().zip(&z).enumerate() {
            let vec = s.outer_view(row).unwrap();
            let abs: f64 = vec.iter().map(|(c, v)| (v * x[c]).abs()).sum();
            let k = vec.nnz() as f64;
            assert!(
                (a - b).abs() <= 2.0 * k * f64::EPSILON * abs,
                "row {row}: {a} vs {b}"
            );
        }
    }
    // The scalar operators against sprs, per component.
    let f = ops.filter.as_ref().unwrap().as_scalar().unwrap();
    let (mut y3, mut z) = (vec![0.0; n], vec![0.0; p.len()]);
    f.mul_vec3(&x, &mut y3, Par::Rayon);
    let xs: Vec<f64> = x.iter().skip(1).step_by(3).copied().collect();
    sprs::prod::mul_acc_mat_vec_csr(f.to_sprs().view(), &xs[..], &mut z[..]);
    for a in 0..p.len() {
        assert!((y3[3 * a + 1] - z[a]).abs() <= 1e3 * f64::EPSILON);
    }
}

#[test]
fn neighbours_of_jittered_lattices_equal_brute_force() {
    for (hdx, jitter) in [(1.0, 0.0), (1.2, 0.1), (2.0, 0.3)] {
        let spec = super::common::scene(&[
            "lattice.n=[9,7,5]",
            &format!("lattice.jitter={jitter}"),
            "lattice.seed=11",
        ]);
        let p = spec.particles().unwrap();
        let r = 2.0 * hdx * p.dx();
        assert_eq!(
            Neighbors::build(&p.positions, r, Par::Rayon),
            Neighbors::brute_force(&p.positions, r)
        );
    }
}

/// Φ 1 = 1 (a convex combination), and what D (eq. 38) does to a constant smoothed field.
///
/// D 1 = 1 needs Σ_b Ŵ_ab V_b = 1 on row a. With `deconvolution_kernel = "shepard"` that holds
/// on every row that α multiplies (the boundary rows, with the paper's `shepard = "boundary"`)
/// and on interior rows far from ∂Ω (uniform V). On interior rows whose support reaches ∂Ω it
/// does not: measured max |D 1 − 1| = 0.7179 there at h = dx (independent of n), a defect of
/// the paper's formulation that `shepard = "all"` removes (every row exact).
#[test]
fn filter_rows_sum_to_one_and_deconvolution_on_constants() {
    use spm::assembly::patch::RowClass;
    let (_, p, ops) = assembled(&["lattice.n=9"], Par::Rayon);
    let one = vec![1.0; p.len()];
    let mut y = vec![0.0; p.len()];
    ops.filter
        .as_ref()
        .unwrap()
        .as_scalar()
        .unwrap()
        .mul_vec(&one, &mut y, Par::Seq);
    assert!(y.iter().all(|v| (v - 1.0).abs() < 16.0 * f64::EPSILON));
    ops.deconvolution
        .as_ref()
        .unwrap()
        .as_scalar()
        .unwrap()
        .mul_vec(&one, &mut y, Par::Seq);
    // Entries of size up to 1/(W0 V) ≈ π (h/dx)³ · 6 at corners, ~30 terms: rounding ≤ 1e3 ε.
    let tol = 1e3 * f64::EPSILON;
    let mut near = 0.0f64;
    for a in 0..p.len() {
        match RowClass::of(&p, a, 2.0 * ops.h) {
            RowClass::InteriorNear => near = near.max((y[a] - 1.0).abs()),
            c => assert!((y[a] - 1.0).abs() < tol, "{c:?} row {a}: D·1 = {}", y[a]),
        }
    }
    assert!(
        (near - 0.7178625843).abs() < 1e-9,
        "near-boundary interior rows: max |D·1 - 1| = {near}"
    );
    // shepard = "all": constants reproduced on every row.
    let (_, _, all) = assembled(&["lattice.n=9", "formulation.shepard=\"all\""], Par::Rayon);
    all.deconvolution
        .as_ref()
        .unwrap()
        .as_scalar()
        .unwrap()
        .mul_vec(&one, &mut y, Par::Seq);
    assert!(y.iter().all(|v| (v - 1.0).abs() < tol));
    // The literal reading of eq. (38) does not reproduce constants at the surface.
    let (_, _, lit) = assembled(
        &[
            "lattice.n=9",
            "formulation.deconvolution_kernel=\"literal\"",
        ],
        Par::Rayon,
    );
    lit.deconvolution
        .as_ref()
        .unwrap()
        .as_scalar()
        .unwrap()
        .mul_vec(&one, &mut y, Par::Seq);
    assert!(y[0] > 3.0, "literal eq. 38 at a corner: {}", y[0]);
}

/// The continuum identity behind eqs. (13)–(16): for a static linear field u = ε y with
/// traction T = σ(ε) n, ∫ K(x − y) u dy + ∮ Γ(x − y) u dS + ∮ W(x − y) T dS = 0 at any x.
/// Evaluated at a point x on the face z = 0 of the half-space z ≥ 0 (n = −e_z) with the
/// trapezoid rule on a lattice of h/dx = 8 (weights dx³, dx³/2 on the face, dx² on it), using
/// spm's own `stiffness_block` and `boundary_block`: the residual is a quadrature error
/// (measured: 4.6e-4 σ/h at h/dx = 8, 1.7e-3 at 4 — second order) instead of the O(1)
/// residual of a sign or index error. This pins the signs and index placement of K and Γ.
#[test]
fn very_weak_form_identity_holds_in_the_continuum_limit() {
    use spm::assembly::{operators, CubicSpline, Discretization, Kernel};
    use spm::core::Vec3;
    let spec = super::common::scene(&["lattice.n=2"]);
    let p = spec.particles().unwrap();
    let nb = Neighbors::build(&p.positions, 1.0, Par::Seq);
    let material = spm::core::Material::new(1.3, 0.7, 1.0).unwrap();
    let eps = spm::assembly::patch::patch_strain();
    let sigma = material.stress(&eps);
    let n = Vec3::new(0.0, 0.0, -1.0);
    let t = sigma * n;
    let mut residuals = vec![];
    for ratio in [4i64, 8] {
        let h = 1.0;
        let dx = h / ratio as f64;
        let d = Discretization {
            particles: &p,
            neighbors: &nb,
            kernel: &CubicSpline,
            h,
            material,
            formulation: spec.formulation,
        };
        let m = 2 * ratio;
        let mut r = Vec3::zeros();
        for i in -m..=m {
            for j in -m..=m {
                for k in 0..=m {
                    let y = Vec3::new(i as f64, j as f64, k as f64) * dx;
                    let x_ab = -y; // x = 0
                    if x_ab.norm() >= 2.0 * h {
                        continue;
                    }
                    let u = eps * y;
                    let v = if k == 0 { 0.5 } else { 1.0 } * dx * dx * dx;
                    r += operators::stiffness_block(&d, &x_ab) * u * v;
                    if k == 0 {
                        let a = dx * dx;
                        r += operators::boundary_block(&d, &x_ab, &n) * u * a;
                        r += t * (CubicSpline.value(&x_ab, h) * a);
                    }
                }
            }
        }
        residuals.push(r.norm() / (sigma.norm() / h));
    }
    eprintln!("continuum identity residuals (σ/h) at h/dx = 4, 8: {residuals:?}");
    assert!(residuals[1] < 1e-3, "{residuals:?}");
    assert!(
        residuals[0] / residuals[1] > 3.0,
        "second-order quadrature convergence: {residuals:?}"
    );
}

/// The receiver rows of k sweeps (eq. 38 as Jacobi, and Van Cittert), built from the rows
/// of D near the receivers only, equal k sweeps of the full N × N operator D of the operator
/// set applied to a field: to 1e-13 of the field's size (the constant: k sums of at most
/// ~300 terms each, against a rounding of 1e-16 per term; measured 1e-15).
#[test]
fn iterated_deconvolution_rows_equal_sweeps_of_the_full_operator() {
    use spm::assembly::{assemble_run, AssemblyParams, LocalContext};
    use spm::scene::spec::DeconvolutionMethod as M;
    let over = ["lattice.n=9", "kernel.h_over_dx=1.2"];
    let (spec, p, set) = assembled(&over, Par::Seq);
    let d = set.deconvolution.expect("the paper's default de-convolves");
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let local = LocalContext::new(&spec, &p, &ops, Par::Seq).unwrap();
    let n = p.len();
    let mut rng = spm::core::SplitMix64::new(7);
    let ubar: Vec<f64> = (0..3 * n).map(|_| rng.next_symmetric()).collect();
    let mul = |x: &[f64]| {
        let mut y = vec![0.0; 3 * n];
        d.mul_vec3(x, &mut y, Par::Seq);
        y
    };
    let diag: Vec<f64> = (0..n)
        .map(|a| d.row(a).iter().find(|(b, _)| *b == a).unwrap().1[0])
        .collect();
    // Receivers: the centre of the free face, an edge point, an interior point.
    let rows = [4 * 81 + 4 * 9, 8, 4 * 81 + 4 * 9 + 4];
    for (method, k) in [
        (M::Eq38, 2),
        (M::Eq38, 4),
        (M::VanCittert, 1),
        (M::VanCittert, 3),
    ] {
        // k full sweeps.
        let mut u = ubar.clone();
        for _ in 0..k {
            u = match method {
                // u ← D_d ū + (D − D_d) u.
                M::Eq38 => {
                    let du = mul(&u);
                    (0..3 * n)
                        .map(|i| diag[i / 3] * ubar[i] + du[i] - diag[i / 3] * u[i])
                        .collect()
                }
                // u ← u + ū − S u, with S = D_d⁻¹ (I + D_d − D) (S_aa = 1/D_aa,
                // S_ab = −D_ab/D_aa).
                _ => {
                    let du = mul(&u);
                    (0..3 * n)
                        .map(|i| {
                            let su = (u[i] + diag[i / 3] * u[i] - du[i]) / diag[i / 3];
                            u[i] + ubar[i] - su
                        })
                        .collect()
                }
            };
        }
        let r = local.iterated_deconvolution_rows(&rows, method, k);
        let mut y = vec![0.0; 3 * n];
        r.mul_vec3(&ubar, &mut y, Par::Seq);
        let scale = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for &a in &rows {
            for c in 0..3 {
                let (got, want) = (y[3 * a + c], u[3 * a + c]);
                assert!(
                    (got - want).abs() <= 1e-13 * scale,
                    "{method:?} k = {k}, row {a}.{c}: {got} against {want}"
                );
            }
        }
    }
}

/// `operators.precision = "f32"`: the f32 block matrix multiplies exactly as the f64 matrix
/// of its rounded values (same order, same operations: bit for bit), and differs from the
/// f64 product by the rounding of the values, at most 2⁻²⁴ Σ_b |L_ab| |x_b| per entry.
#[test]
fn f32_operator_values_multiply_as_the_rounded_matrix() {
    use spm::core::{BlockCsr, BlockCsrF32, BlockCsrParts};
    let (_, _, ops) = assembled(&["lattice.n=7", "kernel.h_over_dx=1.2"], Par::Rayon);
    let m = &ops.system;
    let m32 = BlockCsrF32::from_f64(m);
    let mut parts = BlockCsrParts::from(m.clone());
    let abs_parts = BlockCsrParts {
        blocks: parts.blocks.iter().map(|b| b.map(f64::abs)).collect(),
        ..parts.clone()
    };
    parts.blocks = parts
        .blocks
        .iter()
        .map(|b| b.map(|v| v as f32 as f64))
        .collect();
    let rounded = BlockCsr::try_from(parts).unwrap();
    let abs = BlockCsr::try_from(abs_parts).unwrap();
    let n = 3 * m.nrows();
    let mut rng = spm::core::SplitMix64::new(3);
    let x: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
    let xa: Vec<f64> = x.iter().map(|v| v.abs()).collect();
    let (mut y32, mut yr, mut y64, mut bound) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for par in [Par::Seq, Par::Rayon] {
        m32.mul_multi(&x, &mut y32, 1, par);
        rounded.mul_vec(&x, &mut yr, Par::Seq);
        assert_eq!(y32, yr, "{par:?}");
    }
    m.mul_vec(&x, &mut y64, Par::Seq);
    abs.mul_vec(&xa, &mut bound, Par::Seq);
    for i in 0..n {
        assert!(
            (y32[i] - y64[i]).abs() <= 2f64.powi(-24) * bound[i] * (1.0 + 1e-12),
            "entry {i}"
        );
    }
    assert!(
        m32.bytes() < m.bytes() * 55 / 100,
        "{} of {}",
        m32.bytes(),
        m.bytes()
    );
}
