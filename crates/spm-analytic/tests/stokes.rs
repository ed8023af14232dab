//! Checks of Stokes' whole-space solutions (`spm_analytic::stokes`), each against something
//! the formula under test does not contain: Kelvin's static solution, the plane-wave far
//! field, causality, the elastic wave equation, and (for eq. 4.29) a centred difference of
//! the force solution (eq. 4.23) in the source position. Run with `--nocapture` to see the
//! achieved errors.

use spm_analytic::stokes::{Field, ForceTerms};
use spm_analytic::{ErfStep, Gaussian, Ricker, SourceTime, Stokes};
use std::f64::consts::PI;

type Mat = [[f64; 3]; 3];

/// A response u(x, t, field) of one source.
type Response<'a> = &'a dyn Fn([f64; 3], f64, Field) -> [f64; 3];

fn medium() -> Stokes {
    Stokes::new(1.7, 1.3, 2.1).unwrap() // α ≈ 1.431, β ≈ 0.787, ν ≈ 0.28
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    a.map(|v| v * s)
}

fn add(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + s * b[i])
}

/// Receiver directions: axes, diagonals and two generic ones.
fn directions() -> Vec<[f64; 3]> {
    let d = [
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [1.0, -2.0, 3.0],
        [-0.3, 0.8, -0.5],
    ];
    d.iter().map(|v| scale(*v, 1.0 / norm(*v))).collect()
}

fn e(q: usize) -> [f64; 3] {
    std::array::from_fn(|i| if i == q { 1.0 } else { 0.0 })
}

/// Times sampling a trace at r from before the P arrival to after the S arrival.
fn trace_times(m: &Stokes, r: f64, src: &dyn SourceTime, n: usize) -> Vec<f64> {
    let t0 = r / m.c_p() + src.support_start().max(-1.0);
    let t1 = r / m.c_s() + 1.5;
    (0..n)
        .map(|i| t0 + (t1 - t0) * i as f64 / (n - 1) as f64)
        .collect()
}

// ------------------------------------------------------------------ static limit

#[test]
fn static_limit_is_kelvin() {
    let m = medium();
    let step = ErfStep::new(1.0, 0.2);
    let f = [0.3, -1.2, 0.7];
    let mut worst: f64 = 0.0;
    let mut worst_early: f64 = 0.0;
    for d in directions() {
        for r in [0.5, 2.0, 7.0] {
            let x = scale(d, r);
            let k = m.kelvin_static(f, x);
            // Independent form of Kelvin's solution: G = [(λ+3μ)δ + (λ+μ)γγ]/(8πμ(λ+2μ)r).
            let (l, mu) = (m.lambda(), m.mu());
            let fg = (f[0] * d[0] + f[1] * d[1] + f[2] * d[2]) * (l + mu);
            for i in 0..3 {
                let g = ((l + 3.0 * mu) * f[i] + fg * d[i]) / (8.0 * PI * mu * (l + 2.0 * mu) * r);
                assert!((g - k[i]).abs() <= 1e-15 * norm(k));
            }
            // late: X₀(t − r/β) = 1 to the last bit; earlier: erfc(5)/2 = 8e-13 short of it
            for (t, w) in [
                (r / m.c_s() + 20.0, &mut worst),
                (r / m.c_s() + 2.0, &mut worst_early),
            ] {
                let u = m.force_displacement(f, &step, x, t);
                *w = w.max(norm(add(u, k, -1.0)) / norm(k));
            }
        }
    }
    println!(
        "static limit: |u − Kelvin|/|Kelvin| = {worst:.1e} (t − r/β − t₀ = 5σ: {worst_early:.1e})"
    );
    assert!(worst < 1e-14, "{worst:e}");
    assert!(worst_early < 1e-11, "{worst_early:e}");
}

#[test]
fn moment_static_limit_is_derivative_of_kelvin() {
    // u_n = M_pq ∂G_np/∂ξ_q with G Kelvin's tensor, by a centred difference in ξ.
    let m = medium();
    let step = ErfStep::new(1.0, 0.2);
    let mt: Mat = [[0.4, 1.0, -0.2], [1.0, -0.7, 0.3], [-0.2, 0.3, 0.9]];
    let mut worst: f64 = 0.0;
    for d in directions() {
        for r in [0.5, 3.0] {
            let x = scale(d, r);
            let h = 1e-4 * r;
            let mut fd = [0.0; 3];
            for q in 0..3 {
                let fq = std::array::from_fn(|p| mt[p][q]);
                let um = m.kelvin_static(fq, add(x, e(q), -h));
                let up = m.kelvin_static(fq, add(x, e(q), h));
                fd = add(fd, add(um, up, -1.0), 0.5 / h);
            }
            let u = m.moment_displacement(mt, &step, x, r / m.c_s() + 20.0);
            worst = worst.max(norm(add(u, fd, -1.0)) / norm(fd));
        }
    }
    println!("moment static limit vs ∂Kelvin/∂ξ (h = 1e-4 r): {worst:.1e}");
    assert!(worst < 1e-7, "{worst:e}");
}

// ------------------------------------------------------------------ far field

/// Far field along and across a force F = e₃: u₃ = P + 2N on the axis, u₃ = S − N across it
/// (N the near-field scalar), so |u₃ − far| ≤ 2|N|, and
/// |N| = |I|/(4πρr³) ≤ (r/β) ∫|X₀| /(4πρr³) = (r/β) σ√π/(4πρr³) for the Gaussian.
#[test]
fn far_field_amplitudes() {
    let m = medium();
    let (rho, a, b) = (m.rho(), m.c_p(), m.c_s());
    let sigma = 0.05;
    let g = Gaussian::new(1.5, sigma);
    let f = [0.0, 0.0, 1.0];
    for r in [50.0, 500.0] {
        let bound = 2.0 * (r / b) * sigma * PI.sqrt() / (4.0 * PI * rho * r * r * r);
        let (p_peak, s_peak) = (
            1.0 / (4.0 * PI * rho * a * a * r),
            1.0 / (4.0 * PI * rho * b * b * r),
        );
        let (mut ep, mut es): (f64, f64) = (0.0, 0.0);
        for i in 0..=400 {
            let tau = 1.5 + 8.0 * sigma * (i as f64 / 200.0 - 1.0);
            // P along the force
            let u = m.force_displacement(f, &g, [0.0, 0.0, r], r / a + tau);
            let p = g.value(tau) * p_peak;
            assert!(u[0] == 0.0 && u[1] == 0.0);
            ep = ep.max((u[2] - p).abs());
            // S across it (x₁ axis); there the P term and u₁ vanish
            let u = m.force_displacement(f, &g, [r, 0.0, 0.0], r / b + tau);
            let s = g.value(tau) * s_peak;
            assert!(u[0].abs() < 1e-16 * s_peak && u[1] == 0.0);
            es = es.max((u[2] - s).abs());
        }
        println!(
            "far field r = {r}: P error {:.2e} of its peak (bound {:.2e}), S error {:.2e} of \
             its peak (bound {:.2e})",
            ep / p_peak,
            bound / p_peak,
            es / s_peak,
            0.5 * bound / s_peak
        );
        assert!(ep <= bound && es <= 0.5 * bound);
        assert!(ep / p_peak < 20.0 / r && es / s_peak < 20.0 / r);
    }
}

// ------------------------------------------------------------------ causality

/// A compactly supported pulse of the caller's: (1 − s²)⁴ on |s| < 1, s = (t − c)/w.
struct Bump {
    c: f64,
    w: f64,
}

impl SourceTime for Bump {
    fn value(&self, t: f64) -> f64 {
        let s = (t - self.c) / self.w;
        if s.abs() >= 1.0 {
            0.0
        } else {
            (1.0 - s * s).powi(4)
        }
    }
    fn derivative(&self, t: f64) -> f64 {
        let s = (t - self.c) / self.w;
        if s.abs() >= 1.0 {
            0.0
        } else {
            -8.0 * s * (1.0 - s * s).powi(3) / self.w
        }
    }
    fn second_derivative(&self, t: f64) -> f64 {
        let s = (t - self.c) / self.w;
        if s.abs() >= 1.0 {
            0.0
        } else {
            (-8.0 * (1.0 - s * s).powi(3) + 48.0 * s * s * (1.0 - s * s).powi(2))
                / (self.w * self.w)
        }
    }
    fn support_start(&self) -> f64 {
        self.c - self.w
    }
    fn settle_time(&self) -> f64 {
        self.c + self.w
    }
    fn time_scale(&self) -> f64 {
        self.w / 4.0
    }
}

#[test]
fn causal_before_the_p_arrival() {
    let m = medium();
    let sigma = 0.1;
    let g = Gaussian::new(27.5 * sigma, sigma); // X₀ = 0 for t < 0 (support_start = 0)
    assert_eq!(g.support_start(), 0.0);
    let bump = Bump { c: 0.5, w: 0.5 };
    let f = [0.3, -1.2, 0.7];
    let mt: Mat = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    for src in [&g as &dyn SourceTime, &bump] {
        for d in directions() {
            for r in [0.1, 1.0, 10.0] {
                let x = scale(d, r);
                let tp = norm(x) / m.c_p();
                for t in [-1.0, 0.0, 0.5 * tp, tp * (1.0 - 1e-12), tp] {
                    assert_eq!(m.force_displacement(f, src, x, t), [0.0; 3]);
                    assert_eq!(m.force_velocity(f, src, x, t), [0.0; 3]);
                    assert_eq!(m.moment_displacement(mt, src, x, t), [0.0; 3]);
                    assert_eq!(m.moment_velocity(mt, src, x, t), [0.0; 3]);
                }
                // and something arrives afterwards (x₃ is a nodal line of this double
                // couple: there a general tensor is used)
                let t = tp + 0.5 * (src.support_start() + src.settle_time());
                let general: Mat = [[0.4, 1.0, -0.2], [1.0, -0.7, 0.3], [-0.2, 0.3, 0.9]];
                assert!(norm(m.force_displacement(f, src, x, t)) > 0.0);
                assert!(norm(m.moment_displacement(general, src, x, t)) > 0.0);
            }
        }
    }
}

// ------------------------------------------------------------------ eq. 4.29 from eq. 4.23

/// Σ_q [U(M_·q, x − h e_q) − U(M_·q, x + h e_q)]/(2h): M_pq ∂G_np/∂ξ_q by centred
/// differences of the force solution in the source position (∂/∂ξ = −∂/∂x); with
/// `fourth`, the fourth-order centred stencil (±h, ±2h) instead.
#[allow(clippy::too_many_arguments)]
fn moment_by_fd(
    m: &Stokes,
    mt: &Mat,
    src: &dyn SourceTime,
    x: [f64; 3],
    t: f64,
    field: Field,
    h: f64,
    fourth: bool,
) -> [f64; 3] {
    let u = |f: [f64; 3], y: [f64; 3]| m.force_terms(f, src, y, t, field).total();
    let stencil: &[(f64, f64)] = if fourth {
        &[
            (-2.0, -1.0 / 12.0),
            (-1.0, 8.0 / 12.0),
            (1.0, -8.0 / 12.0),
            (2.0, 1.0 / 12.0),
        ]
    } else {
        &[(-1.0, 0.5), (1.0, -0.5)]
    };
    let mut fd = [0.0; 3];
    for q in 0..3 {
        let fq = std::array::from_fn(|p| mt[p][q]);
        for &(k, c) in stencil {
            fd = add(fd, u(fq, add(x, e(q), k * h)), c / h);
        }
    }
    fd
}

#[test]
fn moment_equals_source_derivative_of_force() {
    let m = medium();
    let tensors: [(&str, Mat); 4] = [
        (
            "double couple",
            [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        ),
        (
            "explosion",
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            "general symmetric",
            [[0.4, 1.0, -0.2], [1.0, -0.7, 0.3], [-0.2, 0.3, 0.9]],
        ),
        (
            "single couple (asymmetric)",
            [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        ),
    ];
    let g = Gaussian::new(1.0, 0.25);
    let step = ErfStep::new(1.0, 0.25);
    let srcs: [(&str, &dyn SourceTime); 2] = [("Gaussian", &g), ("erf step", &step)];
    for (name, mt) in tensors {
        for (sname, src) in srcs {
            for field in [Field::Displacement, Field::Velocity] {
                let (mut worst, mut worst4): (f64, f64) = (0.0, 0.0);
                for r in [0.7, 2.5] {
                    // all receivers at this distance, normalised by their largest |u| (some
                    // directions are nodal for some tensors)
                    let h = 1e-4 * r;
                    let mut rows = Vec::new();
                    for d in directions() {
                        let x = scale(d, r);
                        for t in trace_times(&m, r, src, 60) {
                            let u = m.moment_terms(mt, src, x, t, field).total();
                            let fd2 = moment_by_fd(&m, &mt, src, x, t, field, h, false);
                            let fd4 = moment_by_fd(&m, &mt, src, x, t, field, h, true);
                            rows.push((u, fd2, fd4));
                        }
                    }
                    let peak = rows.iter().fold(0.0f64, |p, (u, ..)| p.max(norm(*u)));
                    assert!(peak > 0.0);
                    for (u, fd2, fd4) in &rows {
                        for n in 0..3 {
                            worst = worst.max((u[n] - fd2[n]).abs() / peak);
                            worst4 = worst4.max((u[n] - fd4[n]).abs() / peak);
                        }
                    }
                }
                println!(
                    "4.29 vs centred difference of 4.23 in ξ (h = 1e-4 r), {name}, {sname}, \
                     {field:?}: max component error {worst:.1e} of the peak |u| at that r \
                     (4th-order stencil: {worst4:.1e})"
                );
                // the 2nd-order difference is truncation-limited, h²X⁽³⁾/6 ~ 1e-6 at
                // r = 2.5 where h = 2.5e-4 against βσ = 0.2; the 4th-order one is not
                assert!(worst < 3e-6, "{name} {sname} {field:?}: {worst:e}");
                assert!(worst4 < 1e-8, "{name} {sname} {field:?}: {worst4:e}");
            }
        }
    }
}

// ------------------------------------------------------------------ explosion

#[test]
fn explosion_is_radial_and_pure_p() {
    let m = medium();
    let (rho, a) = (m.rho(), m.c_p());
    let m0 = 2.5;
    let mt: Mat = [[m0, 0.0, 0.0], [0.0, m0, 0.0], [0.0, 0.0, m0]];
    let ricker = Ricker::new(1.0, 1.2);
    let (mut tangential, mut s_terms, mut potential): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for d in directions() {
        for r in [0.4, 3.0] {
            let x = scale(d, r);
            let times = trace_times(&m, r, &ricker, 80);
            let peak = times.iter().fold(0.0f64, |p, &t| {
                p.max(norm(m.moment_displacement(mt, &ricker, x, t)))
            });
            for &t in &times {
                let terms = m.moment_terms(mt, &ricker, x, t, Field::Displacement);
                let u = terms.total();
                let ur = u[0] * d[0] + u[1] * d[1] + u[2] * d[2];
                tangential = tangential.max(norm(add(u, d, -ur)) / peak);
                let s = norm(add(terms.s_intermediate, terms.s_far, 1.0));
                s_terms = s_terms.max((s + norm(terms.near)) / peak);
                // u = ∇φ, φ = −M₀ X₀(t − r/α)/(4πρα² r): u_r = M₀/(4πρα²)[X₀/r² + Ẋ₀/(αr)]
                let tp = t - r / a;
                let exact = m0 / (4.0 * PI * rho * a * a)
                    * (ricker.value(tp) / (r * r) + ricker.derivative(tp) / (a * r));
                potential = potential.max((ur - exact).abs() / peak);
            }
        }
    }
    println!(
        "explosion: tangential {tangential:.1e}, S + near terms {s_terms:.1e}, u_r − ∂φ/∂r \
         {potential:.1e} (of the trace peak)"
    );
    assert!(tangential < 1e-14 && s_terms < 1e-14 && potential < 1e-14);
}

// ------------------------------------------------------------------ velocity

#[test]
fn velocity_is_time_derivative_of_displacement() {
    let m = medium();
    let g = Gaussian::new(1.0, 0.2);
    let step = ErfStep::new(1.0, 0.2);
    let f = [0.3, -1.2, 0.7];
    let dc: Mat = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let ex: Mat = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let h = 1e-4 * 0.2;
    for (sname, src) in [("Gaussian", &g as &dyn SourceTime), ("erf step", &step)] {
        let cases: [(&str, Response); 3] = [
            ("force", &|x, t, fl| m.force_terms(f, src, x, t, fl).total()),
            ("double couple", &|x, t, fl| {
                m.moment_terms(dc, src, x, t, fl).total()
            }),
            ("explosion", &|x, t, fl| {
                m.moment_terms(ex, src, x, t, fl).total()
            }),
        ];
        for (name, u) in cases {
            let mut worst: f64 = 0.0;
            for r in [0.5, 2.0] {
                let mut rows = Vec::new();
                for d in directions() {
                    let x = scale(d, r);
                    for t in trace_times(&m, r, src, 60) {
                        let du = |s: f64| u(x, t + s, Field::Displacement);
                        let fd = scale(add(du(h), du(-h), -1.0), 0.5 / h);
                        rows.push((u(x, t, Field::Velocity), fd));
                    }
                }
                let peak = rows.iter().fold(0.0f64, |p, (v, _)| p.max(norm(*v)));
                assert!(peak > 0.0);
                for (v, fd) in &rows {
                    worst = worst.max(norm(add(*v, *fd, -1.0)) / peak);
                }
            }
            println!("velocity vs centred difference of displacement (h = 1e-4 σ), {name}, {sname}: {worst:.1e}");
            assert!(worst < 1e-6, "{name} {sname}: {worst:e}");
        }
    }
}

// ------------------------------------------------------------------ wave equation

/// ρ ∂²u/∂t² − (λ+μ)∇(∇·u) − μ∇²u by fourth-order differences (space step hx, time step ht),
/// and the size of ρ ∂²u/∂t².
fn navier_residual(
    m: &Stokes,
    u: Response,
    x: [f64; 3],
    t: f64,
    hx: f64,
    ht: f64,
) -> ([f64; 3], f64) {
    let c1 = [
        (-2.0, 1.0 / 12.0),
        (-1.0, -8.0 / 12.0),
        (1.0, 8.0 / 12.0),
        (2.0, -1.0 / 12.0),
    ];
    let c2 = [
        (-2.0, -1.0 / 12.0),
        (-1.0, 16.0 / 12.0),
        (0.0, -30.0 / 12.0),
        (1.0, 16.0 / 12.0),
        (2.0, -1.0 / 12.0),
    ];
    // acceleration from the velocity
    let mut acc = [0.0; 3];
    for (k, c) in c1 {
        acc = add(acc, u(x, t + k * ht, Field::Velocity), c / ht);
    }
    // hess[i][j] = ∂_i∂_j u (a 3-vector)
    let mut hess = [[[0.0; 3]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut s = [0.0; 3];
            if i == j {
                for (k, c) in c2 {
                    s = add(
                        s,
                        u(add(x, e(i), k * hx), t, Field::Displacement),
                        c / (hx * hx),
                    );
                }
            } else {
                for (k, ck) in c1 {
                    for (l, cl) in c1 {
                        let y = add(add(x, e(i), k * hx), e(j), l * hx);
                        s = add(s, u(y, t, Field::Displacement), ck * cl / (hx * hx));
                    }
                }
            }
            hess[i][j] = s;
        }
    }
    let (l, mu, rho) = (m.lambda(), m.mu(), m.rho());
    let res = std::array::from_fn(|i| {
        let grad_div: f64 = (0..3).map(|j| hess[i][j][j]).sum();
        let lap: f64 = (0..3).map(|j| hess[j][j][i]).sum();
        rho * acc[i] - (l + mu) * grad_div - mu * lap
    });
    (res, rho * norm(acc))
}

#[test]
fn solves_the_elastic_wave_equation() {
    let m = medium();
    let sigma = 0.3;
    let g = Gaussian::new(1.0, sigma);
    let f = [0.3, -1.2, 0.7];
    let mt: Mat = [[0.4, 1.0, -0.2], [1.0, -0.7, 0.3], [-0.2, 0.3, 0.9]];
    let force = |x, t, fl| m.force_terms(f, &g, x, t, fl).total();
    let moment = |x, t, fl| m.moment_terms(mt, &g, x, t, fl).total();
    let cases: [(&str, Response); 2] = [("force (4.23)", &force), ("moment (4.29)", &moment)];
    for (name, u) in cases {
        let mut worst: f64 = 0.0;
        for d in directions().into_iter().take(4) {
            let r = 1.0;
            let x = scale(d, r);
            let times = trace_times(&m, r, &g, 25);
            let rows: Vec<_> = times
                .iter()
                .map(|&t| navier_residual(&m, u, x, t, 0.003 * r, 0.01 * sigma))
                .collect();
            let peak = rows.iter().fold(0.0f64, |p, (_, a)| p.max(*a));
            for (res, _) in &rows {
                worst = worst.max(norm(*res) / peak);
            }
        }
        println!("wave equation residual, {name}: {worst:.1e} of max ρ|ü| (4th-order differences)");
        assert!(worst < 1e-6, "{name}: {worst:e}");
    }
}

#[test]
fn terms_split_as_documented() {
    // On the force axis the S term vanishes; across it the P term vanishes.
    let m = medium();
    let g = Gaussian::new(1.0, 0.2);
    let f = [0.0, 0.0, 2.0];
    let ForceTerms { p, s, .. } = m.force_terms(
        f,
        &g,
        [0.0, 0.0, 1.0],
        1.0 + 1.0 / m.c_p(),
        Field::Displacement,
    );
    assert!(s == [0.0; 3] && p[2] > 0.0);
    let ForceTerms { p, s, .. } = m.force_terms(
        f,
        &g,
        [1.0, 0.0, 0.0],
        1.0 + 1.0 / m.c_s(),
        Field::Displacement,
    );
    assert!(p == [0.0; 3] && s[2] > 0.0);
}
