//! Bloch-wave (dispersion) analysis of the interior operator on an infinite lattice.
//!
//! A plane wave u = U e^{i(k·x − ωt)} on the lattice (spacing dx) solves ρ ü = L u when
//! −ρ ω² U = S(k) U with the 3×3 symbol S(k) = Σ_d K(d) e^{i k·d} over the stencil offsets
//! d = x_b − x_a (K(d) = K(−d), so S is real and symmetric). Its eigenvalues give ω² for the
//! P (polarisation closest to k) and the two S waves, and the phase velocity ω/|k|, against
//! points per wavelength 2π/(|k| dx).
//!
//! The paper's interior row is K(x_ab) V with V = 1/Σ_b W(x_ab) (eq. 25 on the infinite
//! lattice; α = 1 there). Its constant term S(0) = Σ_d K(d) V = K0/dx² ≠ 0 (FORMULATION.md)
//! is a spurious elastic foundation: ω(k → 0) ↛ 0 and the long-wave phase velocity diverges.
//! The `difference` form (diagonal := −Σ of the others, S(k) − S(0)) removes it.
//!
//! The smoothing transfer function Ŵ(k) = Σ_d W(d) V cos(k·d) is what the computed (kernel-
//! smoothed) field carries; eq. (38) multiplies it by D(k) = (1 − (Ŵ(k) − W(0)V))/(W(0)V),
//! so the recorded amplitude error is Ŵ − 1 without and D Ŵ − 1 with de-convolution (phase
//! velocities do not change).

use serde::Serialize;
use spm_assembly::kernel::kernel_of;
use spm_core::{Mat3, Material, Vec3};
use spm_scene::spec::KernelType;

/// Which interior row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// K(x_ab) V_b as assembled (paper).
    Paper,
    /// The same with the diagonal block replaced by −Σ of the others.
    Difference,
}

/// A stencil: offsets (in units of dx) and 3×3 blocks (per dx², for dx = 1).
#[derive(Clone, Debug)]
pub struct Stencil {
    pub blocks: Vec<(Vec3, Mat3)>,
    /// The smoothing weights W(d) V of the same offsets (for the transfer functions).
    pub smoothing: Vec<(Vec3, f64)>,
    /// W(0) V.
    pub self_weight: f64,
}

/// The paper's interior stencil at h/dx on a unit lattice.
pub fn paper_stencil(kind: KernelType, h_over_dx: f64, m: &Material, form: Form) -> Stencil {
    let k = kernel_of(kind);
    let h = h_over_dx;
    let r = (k.support() * h).ceil() as i64;
    let mut offsets = Vec::new();
    for z in -r..=r {
        for y in -r..=r {
            for x in -r..=r {
                let d = Vec3::new(x as f64, y as f64, z as f64);
                if d.norm_squared() < (k.support() * h).powi(2) {
                    offsets.push(d);
                }
            }
        }
    }
    let v = 1.0 / offsets.iter().map(|d| k.value(d, h)).sum::<f64>();
    let block = |d: &Vec3| -> Mat3 {
        let hs = k.hessian(d, h);
        (Mat3::identity() * (m.mu * hs.trace()) + hs * (m.lambda + m.mu)) * v
    };
    let mut blocks: Vec<(Vec3, Mat3)> = offsets.iter().map(|d| (*d, block(d))).collect();
    if form == Form::Difference {
        let others: Mat3 = blocks
            .iter()
            .filter(|(d, _)| d.norm_squared() > 0.0)
            .map(|(_, b)| *b)
            .sum();
        for (d, b) in &mut blocks {
            if d.norm_squared() == 0.0 {
                *b = -others;
            }
        }
    }
    Stencil {
        smoothing: offsets.iter().map(|d| (*d, k.value(d, h) * v)).collect(),
        self_weight: k.value(&Vec3::zeros(), h) * v,
        blocks,
    }
}

/// S(k) = Σ_d K(d) cos(k·d) (the sine parts cancel for an even stencil).
pub fn symbol(s: &Stencil, k: &Vec3) -> Mat3 {
    s.blocks.iter().map(|(d, b)| *b * k.dot(d).cos()).sum()
}

/// One point of a dispersion curve.
#[derive(Clone, Debug, Serialize)]
pub struct DispersionPoint {
    pub points_per_wavelength: f64,
    /// Phase velocities over the exact ones (NaN where ω² < 0: an unstable wave).
    pub p_ratio: f64,
    pub s1_ratio: f64,
    pub s2_ratio: f64,
    /// Ŵ(k) and D(k) Ŵ(k): recorded amplitude without and with eq. (38).
    pub amplitude_smoothed: f64,
    pub amplitude_deconvolved: f64,
}

/// Phase velocities along `direction` at `ppw` points per wavelength (dx = 1).
pub fn point(s: &Stencil, m: &Material, direction: &Vec3, ppw: f64) -> DispersionPoint {
    let e = direction.normalize();
    let kn = 2.0 * std::f64::consts::PI / ppw;
    let kv = e * kn;
    let sym = symbol(s, &kv);
    let eig = nalgebra::SymmetricEigen::new(sym);
    // P: the eigenvector most parallel to k.
    let mut idx: Vec<usize> = (0..3).collect();
    idx.sort_by(|&a, &b| {
        let pa = eig.eigenvectors.column(a).dot(&e).abs();
        let pb = eig.eigenvectors.column(b).dot(&e).abs();
        pb.total_cmp(&pa)
    });
    let speed = |i: usize| {
        let w2 = -eig.eigenvalues[i] / m.rho;
        if w2 >= 0.0 {
            w2.sqrt() / kn
        } else {
            f64::NAN
        }
    };
    let mut s_speeds = [speed(idx[1]) / m.c_s(), speed(idx[2]) / m.c_s()];
    s_speeds.sort_by(|a, b| a.total_cmp(b));
    let w_hat: f64 = s.smoothing.iter().map(|(d, w)| w * kv.dot(d).cos()).sum();
    let d_k = (1.0 - (w_hat - s.self_weight)) / s.self_weight;
    DispersionPoint {
        points_per_wavelength: ppw,
        p_ratio: speed(idx[0]) / m.c_p(),
        s1_ratio: s_speeds[0],
        s2_ratio: s_speeds[1],
        amplitude_smoothed: w_hat,
        amplitude_deconvolved: d_k * w_hat,
    }
}

/// The directions of the analysis.
pub const DIRECTIONS: [(&str, [f64; 3]); 3] = [
    ("100", [1.0, 0.0, 0.0]),
    ("110", [1.0, 1.0, 0.0]),
    ("111", [1.0, 1.0, 1.0]),
];

/// A standard second-order finite-difference stencil of Navier's equation (unit lattice),
/// whose long-wave limit is exactly c_p and c_s: the check of this module's machinery.
pub fn finite_difference_stencil(m: &Material) -> Stencil {
    let mut blocks: Vec<(Vec3, Mat3)> = Vec::new();
    let mut add = |d: Vec3, b: Mat3| match blocks.iter_mut().find(|(e, _)| *e == d) {
        Some((_, x)) => *x += b,
        None => blocks.push((d, b)),
    };
    for i in 0..3 {
        let mut e = Vec3::zeros();
        e[i] = 1.0;
        // μ Δ u_k + (λ+μ) u_i,ik: second differences along each axis…
        add(e, Mat3::identity() * m.mu);
        add(-e, Mat3::identity() * m.mu);
        add(Vec3::zeros(), Mat3::identity() * (-2.0 * m.mu));
        let mut b = Mat3::zeros();
        b[(i, i)] = m.lambda + m.mu;
        add(e, b);
        add(-e, b);
        add(Vec3::zeros(), b * -2.0);
        // …and central mixed differences for i ≠ k.
        for k in 0..3 {
            if k == i {
                continue;
            }
            let mut f = Vec3::zeros();
            f[k] = 1.0;
            let mut b = Mat3::zeros();
            b[(i, k)] = 0.25 * (m.lambda + m.mu);
            add(e + f, b);
            add(-e - f, b);
            add(e - f, -b);
            add(-e + f, -b);
        }
    }
    Stencil {
        blocks,
        smoothing: vec![(Vec3::zeros(), 1.0)],
        self_weight: 1.0,
    }
}

/// The smallest resolution (points per wavelength, ≤ 40) from which every P and S phase
/// velocity in the three directions stays within `tol` of the exact one up to 40 points per
/// wavelength; `None` when even 40 is not enough.
pub fn ppw_for(s: &Stencil, m: &Material, tol: f64) -> Option<f64> {
    let ok = |ppw: f64| {
        DIRECTIONS.iter().all(|(_, d)| {
            let q = point(s, m, &Vec3::from(*d), ppw);
            [q.p_ratio, q.s1_ratio, q.s2_ratio]
                .iter()
                .all(|r| (r - 1.0).abs() <= tol)
        })
    };
    let grid: Vec<f64> = (0..=120)
        .map(|i| 2.0 * 20f64.powf(i as f64 / 120.0))
        .collect();
    let mut best = None;
    for &p in grid.iter().rev() {
        if ok(p) {
            best = Some(p);
        } else {
            break;
        }
    }
    best
}

/// The measured P phase speed of `galerkin` along a lattice axis at 8 and 4 points per
/// wavelength, for the setups of the test
/// `unit::galerkin::galerkin_long_waves_travel_at_c_p_and_the_axis_dispersion_is_as_documented`
/// (docs/galerkin.md), as a sentence and the two ratios; other setups are referred to that
/// test.
pub fn galerkin_axis_dispersion(
    f: &spm_scene::spec::Formulation,
    h_over_dx: f64,
) -> (String, Option<(f64, f64)>) {
    use spm_scene::spec::Basis;
    const MEASURED: [(Basis, f64, f64, f64, f64); 6] = [
        (Basis::Linear, 0.6, 0.0, 0.9721, 0.8958),
        (Basis::Linear, 0.65, 0.13, 1.0054, 0.9915),
        (Basis::Linear, 0.7, 0.0, 0.9601, 0.8588),
        (Basis::Linear, 0.7, 0.13, 0.9973, 0.9640),
        (Basis::Linear, 1.0, 0.0, 0.9020, 0.6691),
        (Basis::Quadratic, 1.2, 0.0, 0.9873, 0.9057),
    ];
    let setup = format!(
        "galerkin ({} basis, h/dx {h_over_dx}, reciprocal mass {})",
        if f.basis == Basis::Linear {
            "linear"
        } else {
            "quadratic"
        },
        f.reciprocal_mass
    );
    let phase = |r: f64| {
        format!(
            "{:.1} % {}",
            100.0 * (1.0 - r).abs(),
            if r < 1.0 { "slow" } else { "fast" }
        )
    };
    match MEASURED
        .iter()
        .find(|m| m.0 == f.basis && m.1 == h_over_dx && m.2 == f.reciprocal_mass && f.subcells == 2)
    {
        Some(&(_, _, _, at8, at4)) => (
            format!(
                "{setup} is {} at 8 and {} at 4 points per wavelength along a lattice axis \
                 (docs/galerkin.md)",
                phase(at8),
                phase(at4)
            ),
            Some((at8, at4)),
        ),
        None => (
            format!(
                "the axis dispersion of {setup} is not tabulated; the test \
                 unit::galerkin::galerkin_long_waves... measures it (docs/galerkin.md)"
            ),
            None,
        ),
    }
}
