//! Checks of the Lamb/Pekeris reference solution (see docs/lamb-analytic.md).

use spm_analytic::quad::{clustered_rule, gauss_legendre};
use spm_analytic::{pekeris, LambHalfSpace, RectPatch, Triangle};
use std::f64::consts::PI;

fn unit() -> LambHalfSpace {
    LambHalfSpace::new(1.0, 1.0, 1.0).unwrap()
}

/// The receivers of the paper's test (load centre, and two free-surface points outside).
const RECEIVERS: [[f64; 2]; 3] = [[3.5, 3.5], [5.0, 3.5], [6.0, 3.5]];

// ------------------------------------------------------------------ helpers

/// ∫_a^b f with Gauss–Legendre composed with the cubic end-point map (handles √ and 1/√
/// behaviour at either end), on `sub` equal sub-intervals.
fn quad(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize, sub: usize) -> f64 {
    let rule = clustered_rule(n);
    let h = (b - a) / sub as f64;
    let mut s = 0.0;
    for k in 0..sub {
        let lo = a + h * k as f64;
        for &(m, w) in &rule {
            s += w * h * f(lo + h * m);
        }
    }
    s
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// ------------------------------------------------------------------ point force

#[test]
fn point_static_boussinesq_limit() {
    // For t ≥ r/c_R the Pekeris solution *is* the static one: G = 3/8 exactly, so the
    // tolerance is rounding (1e-15).
    for (lam, rho) in [(1.0, 1.0), (3.0, 0.5)] {
        let m = LambHalfSpace::new(lam, lam, rho).unwrap();
        for &r in &[0.1, 1.0, 7.3] {
            let nu = 0.25;
            let exact = (1.0 - nu) / (2.0 * PI * lam * r);
            for &f in &[1.0000001, 1.5, 10.0, 1e4] {
                let t = f * r / m.c_r();
                assert!(rel(m.point_step_uz(r, t), exact) < 1e-15);
            }
            assert!(rel(m.point_static_uz(r), exact) < 1e-15);
        }
    }
}

#[test]
fn point_zero_before_p_arrival() {
    let m = unit();
    for &r in &[0.5, 1.0, 2.5] {
        let tp = r / m.c_p();
        for &f in &[0.0, 0.3, 0.9, 0.999_999_9] {
            assert_eq!(m.point_step_uz(r, f * tp), 0.0);
            assert_eq!(m.point_ramp_uz(r, f * tp), 0.0);
            assert_eq!(m.point_step_vz(r, f * tp), 0.0);
        }
        assert_eq!(m.point_step_uz(r, -1.0), 0.0);
        // continuous start: small just after the arrival
        let u = m.point_step_uz(r, tp * (1.0 + 1e-6));
        assert!(u.abs() < 1e-6 / r && u != 0.0, "{u}");
    }
}

#[test]
fn point_rayleigh_arrival() {
    let m = unit();
    // c_R/c_s = √(2 − 2/√3) and it solves the Rayleigh equation
    // (2 − ξ²)² = 4 √(1 − ξ²/3) √(1 − ξ²), ξ = c_R/c_s, to rounding.
    let xi = m.c_r() / m.c_s();
    assert!((xi - (2.0 - 2.0 / 3f64.sqrt()).sqrt()).abs() < 1e-15);
    assert!((xi - 0.919_401_6).abs() < 1e-7);
    let ray = (2.0 - xi * xi).powi(2) - 4.0 * (1.0 - xi * xi / 3.0).sqrt() * (1.0 - xi * xi).sqrt();
    assert!(ray.abs() < 1e-14, "{ray}");

    let r = 2.0;
    let tr = r / m.c_r();
    // singular from below like −C/√(t_R − t): halving the distance multiplies by √2 → 2 for ×4
    let e = 1e-8;
    let u1 = m.point_step_uz(r, tr * (1.0 - e));
    let u4 = m.point_step_uz(r, tr * (1.0 - 4.0 * e));
    assert!(u1 < -1e2 / r, "{u1}");
    assert!((u1 / u4 - 2.0).abs() < 1e-3, "{}", u1 / u4);
    // right limit (and value at t_R): the static value
    let stat = m.point_static_uz(r);
    assert!(rel(m.point_step_uz(r, tr), stat) < 1e-15);
    assert!(rel(m.point_step_uz(r, tr * (1.0 + 1e-12)), stat) < 1e-15);
    // on a uniform time grid the minimum is the sample just before t_R
    let n = 20_000;
    let dt = 3.0 * tr / n as f64;
    let (imin, _) = (1..n)
        .map(|i| (i, m.point_step_uz(r, i as f64 * dt)))
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let tmin = imin as f64 * dt;
    assert!(tmin < tr && tr - tmin <= dt, "{tmin} vs {tr}");
    // the ramp response is continuous through the arrival (√ singularity integrated)
    let rl = m.point_ramp_uz(r, tr * (1.0 - 1e-12));
    let rr = m.point_ramp_uz(r, tr * (1.0 + 1e-12));
    assert!((rl - rr).abs() < 1e-6, "{rl} {rr}");
}

#[test]
fn point_scaling_with_lame_and_density() {
    // u = G(c_s t/r)/(π μ r): at fixed c_s t/r, μ r u is invariant; changing ρ only rescales
    // time. Tolerance 1e-14 (same G evaluated, different rounding of τ).
    let a = unit();
    let b = LambHalfSpace::new(2.5, 2.5, 0.7).unwrap();
    for &r in &[0.7, 1.3] {
        for &tau in &[0.6, 0.8, 0.99, 1.05, 1.0876, 1.2] {
            let ua = a.point_step_uz(r, tau * r / a.c_s()) * a.mu() * r;
            let ub = b.point_step_uz(r, tau * r / b.c_s()) * b.mu() * r;
            assert!(rel(ub, ua) < 1e-12, "{tau}: {ua} {ub}");
            // ramp: μ c_s u_ramp is invariant
            let ra = a.point_ramp_uz(r, tau * r / a.c_s()) * a.mu() * a.c_s();
            let rb = b.point_ramp_uz(r, tau * r / b.c_s()) * b.mu() * b.c_s();
            assert!(rel(rb, ra) < 1e-12);
        }
    }
    // only ρ changes: same curve on a stretched time axis
    let c = LambHalfSpace::new(1.0, 1.0, 4.0).unwrap(); // c_s halves
    for &t in &[0.4, 0.7, 1.0, 1.6] {
        assert!(rel(c.point_step_uz(1.0, 2.0 * t), a.point_step_uz(1.0, t)) < 1e-14);
    }
}

#[test]
fn point_velocity_vs_finite_difference() {
    // Centred FD, h = 1e-5: error O(h² u''') ≲ 1e-8 at these smooth points.
    let m = unit();
    let r = 1.0;
    for &t in &[0.7, 0.9, 1.02, 1.06, 1.3] {
        let h = 1e-5;
        let fd = (m.point_step_uz(r, t + h) - m.point_step_uz(r, t - h)) / (2.0 * h);
        let v = m.point_step_vz(r, t);
        assert!(
            (fd - v).abs() < 1e-6 * (1.0 + v.abs()),
            "t={t}: {fd} vs {v}"
        );
        let fdr = (m.point_ramp_uz(r, t + h) - m.point_ramp_uz(r, t - h)) / (2.0 * h);
        assert!((fdr - m.point_step_uz(r, t)).abs() < 1e-7, "ramp' at {t}");
    }
    // triangle point load: v = a[S(t) − 2S(t−1) + S(t−2)] vs FD of u
    let tri = Triangle::paper();
    for &t in &[0.8, 1.5, 2.3, 2.9] {
        let h = 1e-5;
        let fd =
            (m.point_triangle(r, &tri, t + h).0 - m.point_triangle(r, &tri, t - h).0) / (2.0 * h);
        let v = m.point_triangle(r, &tri, t).1;
        assert!(
            (fd - v).abs() < 1e-7 * (1.0 + v.abs()),
            "t={t}: {fd} vs {v}"
        );
    }
}

/// Second published form: Eringen & Suhubi / Kausel (arbitrary ν, here ν = 1/4), written in
/// the roots x₁ < x₂ < x₃ of the rationalised Rayleigh function
/// 16(1−a²)x³ − 8(3−2a²)x² + 8x − 1 = 0, a² = (c_s/c_p)², computed numerically here:
///   τ_P<τ<1: u = f/2 [1 − A₁/√(τ²−x₁) − A₂/√(τ²−x₂) − A₃/√(x₃−τ²)],
///   1<τ<√x₃: u = f [1 − A₃/√(x₃−τ²)],   τ > √x₃: u = f,
/// f = (1−ν)/(2πμr), A_i = (x_i − ½)² √|a² − x_i| / Π_{j≠i}(x_i − x_j).
#[test]
fn pekeris_matches_general_root_form() {
    let nu: f64 = 0.25;
    let a2 = (1.0 - 2.0 * nu) / (2.0 - 2.0 * nu);
    let p = |x: f64| ((16.0 * (1.0 - a2) * x - 8.0 * (3.0 - 2.0 * a2)) * x + 8.0) * x - 1.0;
    // bracket the three real roots by scanning, then bisect
    let mut roots = vec![];
    let n = 4000;
    for i in 0..n {
        let (mut lo, mut hi) = (2.0 * i as f64 / n as f64, 2.0 * (i + 1) as f64 / n as f64);
        if p(lo) == 0.0 {
            roots.push(lo);
            continue;
        }
        if p(lo) * p(hi) < 0.0 {
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if p(lo) * p(mid) <= 0.0 {
                    hi = mid
                } else {
                    lo = mid
                }
            }
            roots.push(0.5 * (lo + hi));
        }
    }
    assert_eq!(roots.len(), 3, "{roots:?}");
    let (x1, x2, x3) = (roots[0], roots[1], roots[2]);
    let a1 = (x1 - 0.5).powi(2) * (a2 - x1).abs().sqrt() / ((x1 - x2) * (x1 - x3));
    let a2c = (x2 - 0.5).powi(2) * (a2 - x2).abs().sqrt() / ((x2 - x1) * (x2 - x3));
    let a3 = (x3 - 0.5).powi(2) * (x3 - a2).abs().sqrt() / ((x3 - x1) * (x3 - x2));
    let m = unit();
    let r = 1.0;
    let f = (1.0 - nu) / (2.0 * PI * m.mu() * r);
    let taus = [
        0.58, 0.6, 0.7, 0.8, 0.9, 0.95, 0.999, 1.001, 1.03, 1.06, 1.08, 1.087, 1.1, 2.0,
    ];
    let mut worst: f64 = 0.0;
    for &tau in &taus {
        let t2 = tau * tau;
        let kausel = if tau < 1.0 {
            0.5 * f * (1.0 - a1 / (t2 - x1).sqrt() - a2c / (t2 - x2).sqrt() - a3 / (x3 - t2).sqrt())
        } else if tau < x3.sqrt() {
            f * (1.0 - a3 / (x3 - t2).sqrt())
        } else {
            f
        };
        let u = m.point_step_uz(r, tau * r / m.c_s());
        // Tolerance: roots by bisection and τ² are exact to ~2e-16; the 1/√(x₃ − τ²) factor
        // amplifies that by 1/(x₃ − τ²) (≈ 700 at τ = 1.087) → 1e-14 f (1 + 1/|x₃ − τ²|).
        let tol = 1e-14 * f * (1.0 + 1.0 / (x3 - t2).abs());
        assert!((u - kausel).abs() < tol, "τ={tau}: {u} vs {kausel}");
        worst = worst.max((u - kausel).abs() / u.abs());
    }
    eprintln!("Pekeris vs general-root form: worst relative difference {worst:.2e}");
    assert!((x3.sqrt() - pekeris::tau_r()).abs() < 1e-14);
}

/// Independent check from first principles: the Laplace transform of the Pekeris step
/// response equals the exact transform-domain solution (Hankel integral of the half-space
/// transfer function). With r = μ = c_s = 1 (c_p = √3), unit force:
///   ū(s) = ∫₀^∞ e^{−st} u dt = (1/2π) ∫₀^∞ q a(q)/R(q) J₀(sq) dq,
///   a = √(q²+1/3), b = √(q²+1), R = (2q²+1)² − 4q²ab  (Laplace-domain Rayleigh function),
/// from ū_z(k,s) = (P/s) k_s² α /(μ[(2k²+k_s²)² − 4k²αβ]) scaled by k = sq.
#[test]
fn pekeris_matches_laplace_domain_transfer_function() {
    let m = unit();
    let gam = pekeris::tau_r();
    let tp = pekeris::tau_p();
    let u = |t: f64| m.point_step_uz(1.0, t);
    // R(q) in a cancellation-free form: [(2Q+1)⁴ − 16Q²a²b²]/[(2Q+1)² + 4Qab], Q = q².
    let kern = |q: f64| {
        let qq = q * q;
        let a = (qq + 1.0 / 3.0).sqrt();
        let b = (qq + 1.0).sqrt();
        let num = ((32.0 / 3.0 * qq + 56.0 / 3.0) * qq + 8.0) * qq + 1.0;
        let den = (2.0 * qq + 1.0).powi(2) + 4.0 * qq * a * b;
        q * a * den / num - 0.75 // → c₂/q² at large q
    };
    let c2 = {
        let q: f64 = 3e3;
        q * q * kern(q)
    };
    // J₀ by the (exponentially convergent) trapezoid rule on (1/2π)∫₀^{2π} cos(x sin θ) dθ
    let j0 = |x: f64| {
        let n = (1.1 * x.abs()) as usize + 40;
        (0..n)
            .map(|k| (x * (2.0 * PI * k as f64 / n as f64).sin()).cos())
            .sum::<f64>()
            / n as f64
    };
    for &s in &[0.5, 1.0, 2.0, 4.0] {
        // time side: ∫ e^{−st} u dt, with t = γ − w² on [1, γ] (1/√ singularity)
        let i1 = quad(&|t| (-s * t).exp() * u(t), tp, 1.0, 40, 4);
        let i2 = quad(
            &|w| {
                let t = gam - w * w;
                (-s * t).exp() * u(t) * 2.0 * w
            },
            0.0,
            (gam - 1.0).sqrt(),
            40,
            4,
        );
        let i3 = 0.375 / PI * (-s * gam).exp() / s;
        let lhs = i1 + i2 + i3;
        // transform side: (1/2π)[ (3/4)/s + ∫ (kern − c₂ q/(q²+1)^{3/2}) J₀(sq) dq + c₂ e^{−s} ]
        // using ∫₀^∞ q (q²+1)^{−3/2} J₀(sq) dq = e^{−s}; the remainder decays as q⁻⁴.
        let qmax = 400.0;
        let panel = (PI / (2.0 * s)).min(0.5);
        let npan = (qmax / panel).ceil() as usize;
        let f = |q: f64| (kern(q) - c2 * q / (q * q + 1.0).powf(1.5)) * j0(s * q);
        let (x, w) = gauss_legendre(16);
        let mut integral = 0.0;
        for k in 0..npan {
            let (lo, hi) = (k as f64 * panel, (k + 1) as f64 * panel);
            for (xi, wi) in x.iter().zip(&w) {
                integral += 0.5 * (hi - lo) * wi * f(0.5 * (lo + hi) + 0.5 * (hi - lo) * xi);
            }
        }
        let rhs = (0.75 / s + integral + c2 * (-s).exp()) / (2.0 * PI);
        // Tolerance 1e-7: the transform side is limited by truncating the q⁻⁴·q^{-1/2} tail
        // at q = 400 (absolute ~1e-10 at s = 0.5, less for larger s). Measured relative
        // differences: 4e-10 (s = 0.5) … 2e-8 (s = 4, where ū itself is ~6e-5).
        assert!(
            rel(lhs, rhs) < 1e-7,
            "s={s}: {lhs} vs {rhs} (rel {})",
            rel(lhs, rhs)
        );
        eprintln!(
            "Laplace check s={s}: {lhs:.15e} vs {rhs:.15e}, rel {:.1e}",
            rel(lhs, rhs)
        );
    }
}

// ------------------------------------------------------------------ rectangular patch

#[test]
fn patch_static_limit() {
    // Late time (t > max distance / c_R): every radial segment is in the closed-form regime,
    // so the result must equal the Boussinesq value (1−ν)/(2πμ)∫dA/r to rounding (1e-13).
    let m = unit();
    let nu = 0.25;
    // centre of a square of side 2a: ∫dA/r = 8a ln(1+√2)
    for &a in &[0.5, 1.7] {
        let p = RectPatch::new([0.0, 0.0], [a, a]);
        let exact = (1.0 - nu) / (2.0 * PI) * 8.0 * a * (1.0 + 2f64.sqrt()).ln();
        assert!(rel(m.patch_static_uz(&p, [0.0, 0.0]), exact) < 1e-14);
        let t = 2.0 * p.max_distance_to([0.0, 0.0]) / m.c_r();
        assert!(rel(m.patch_step_uz(&p, [0.0, 0.0], t), exact) < 1e-13);
    }
    // off-centre, edge, corner, outside: the corner-sum closed form, written here with logs
    let p = RectPatch::paper();
    // x ln(y + r) + y ln(x + r) per corner; the terms −x ln|x| − y ln|y| added to keep it
    // finite where x + r = 0 cancel in the corner sum.
    let ln_form = |rx: f64, ry: f64| {
        let f = |x: f64, y: f64| {
            let r = x.hypot(y);
            let a = if x == 0.0 {
                0.0
            } else {
                x * ((y + r) / x.abs()).ln()
            };
            let b = if y == 0.0 {
                0.0
            } else {
                y * ((x + r) / y.abs()).ln()
            };
            a + b
        };
        let (x0, x1, y0, y1) = (3.0 - rx, 4.0 - rx, 3.0 - ry, 4.0 - ry);
        f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)
    };
    let recs = [
        [3.5, 3.5],
        [3.8, 3.2],
        [4.0, 3.5],
        [4.0, 4.0],
        [3.0, 3.7],
        [5.0, 3.5],
        [6.0, 3.5],
        [2.0, 5.0],
        [3.5, 1.0],
    ];
    for rec in recs {
        let exact = (1.0 - nu) / (2.0 * PI) * ln_form(rec[0], rec[1]);
        assert!(rel(m.patch_static_uz(&p, rec), exact) < 1e-13, "{rec:?}");
        let t = 1.5 * p.max_distance_to(rec) / m.c_r();
        let u = m.patch_step_uz(&p, rec, t);
        assert!(rel(u, exact) < 1e-13, "{rec:?}: {u} vs {exact}");
        // velocity of the step response vanishes once the Rayleigh wave has passed
        assert!(m.patch_step_vz(&p, rec, t).abs() < 1e-14);
    }
}

#[test]
fn patch_zero_before_p_arrival() {
    let m = unit();
    let p = RectPatch::paper();
    for rec in [[5.0, 3.5], [6.0, 3.5], [5.0, 5.0]] {
        let tp = p.distance_to(rec) / m.c_p();
        for &f in &[0.0, 0.5, 0.999_999, 1.0] {
            assert_eq!(m.patch_step_uz(&p, rec, f * tp), 0.0);
            assert_eq!(m.patch_ramp_uz(&p, rec, f * tp), 0.0);
            assert_eq!(m.patch_step_vz(&p, rec, f * tp), 0.0);
            assert_eq!(
                m.patch_triangle(&p, rec, &Triangle::paper(), f * tp),
                (0.0, 0.0)
            );
        }
        // starts continuously, moving opposite to the load (as the point solution does
        // between the P and Rayleigh arrivals)
        let u = m.patch_step_uz(&p, rec, tp * 1.01);
        assert!(
            u < 0.0 && u.abs() < 1e-3 * m.patch_static_uz(&p, rec),
            "{u}"
        );
    }
}

/// Receiver inside a patch larger than the P circle: the response is that of a uniform load
/// on the whole surface (1-D P plane wave): u = c_p t/(λ+2μ), ramp c_p t²/(2(λ+2μ)),
/// v = c_p/(λ+2μ) = 1/(ρ c_p). Tolerance 1e-14: all segments are in the constant regime.
#[test]
fn patch_plane_wave_limit() {
    for (lam, rho) in [(1.0, 1.0), (2.0, 3.0)] {
        let m = LambHalfSpace::new(lam, lam, rho).unwrap();
        let p = RectPatch::new([0.3, -0.2], [5.0, 4.0]);
        let rec = [0.5, 0.1];
        let t = 3.0 / m.c_p();
        let z = lam + 2.0 * lam;
        assert!(rel(m.patch_step_uz(&p, rec, t), m.c_p() * t / z) < 1e-14);
        assert!(rel(m.patch_ramp_uz(&p, rec, t), m.c_p() * t * t / (2.0 * z)) < 1e-14);
        assert!(rel(m.patch_step_vz(&p, rec, t), 1.0 / (rho * m.c_p())) < 1e-14);
    }
}

/// Arc length L(r) of the circle of radius r about the receiver inside the rectangle
/// (coordinates relative to the receiver).
fn arc_length(v: [f64; 4], r: f64) -> f64 {
    let mut th = vec![-PI, PI];
    for &x in &v[0..2] {
        if x.abs() < r {
            let a = (x / r).acos();
            th.push(a);
            th.push(-a);
        }
    }
    for &y in &v[2..4] {
        if y.abs() < r {
            let a = (y / r).asin();
            th.push(a);
            th.push(if a >= 0.0 { PI - a } else { -PI - a });
        }
    }
    th.sort_by(|a, b| a.partial_cmp(b).unwrap());
    th.windows(2)
        .filter(|w| {
            let m = 0.5 * (w[0] + w[1]);
            let (x, y) = (r * m.cos(), r * m.sin());
            v[0] <= x && x <= v[1] && v[2] <= y && y <= v[3]
        })
        .map(|w| (w[1] - w[0]) * r)
        .sum()
}

/// Independent route for the patch: S(t) = (1/πμ)∫ G(c_s t/r) L(r)/r dr and
/// R(t) = (1/(πμc_s))∫ G₁(c_s t/r) L(r) dr — integrates G and G₁ themselves (not the
/// closed forms H, J) against the arc length, split at every distance where L or G is not
/// analytic (edge-line and corner distances, c_R t, c_s t, c_p t).
fn radial_route(m: &LambHalfSpace, p: &RectPatch, rec: [f64; 2], t: f64) -> (f64, f64) {
    let v = [
        p.centre[0] - p.half_width[0] - rec[0],
        p.centre[0] + p.half_width[0] - rec[0],
        p.centre[1] - p.half_width[1] - rec[1],
        p.centre[1] + p.half_width[1] - rec[1],
    ];
    let rmin = p.distance_to(rec);
    let rmax = p.max_distance_to(rec).min(m.c_p() * t);
    if rmax <= rmin {
        return (0.0, 0.0);
    }
    let mut br = vec![rmin, rmax];
    for &x in &v[0..2] {
        br.push(x.abs());
        for &y in &v[2..4] {
            br.push(x.hypot(y));
        }
    }
    for &y in &v[2..4] {
        br.push(y.abs());
    }
    br.extend([m.c_r() * t, m.c_s() * t]);
    br.retain(|&b| b >= rmin && b <= rmax);
    br.sort_by(|a, b| a.partial_cmp(b).unwrap());
    br.dedup_by(|a, b| (*a - *b).abs() < 1e-14);
    let (mut s, mut r) = (0.0, 0.0);
    let r_r = m.c_r() * t;
    let gam = pekeris::tau_r();
    for w in br.windows(2) {
        if (w[0] - r_r).abs() <= 1e-14 * r_r {
            // G ~ 1/√(r − r_R) just beyond the Rayleigh circle: r = r_R + w², and the gap
            // γ − τ = γ w²/r is passed exactly (forming it from a rounded τ would limit the
            // accuracy to ~√ε).
            let f = |x: f64| {
                let rr = r_r + x * x;
                let tau = m.c_s() * t / rr;
                // r > r_R: the region-II branch, whatever the rounding of τ says
                let g = if x > 0.0 {
                    pekeris::g_gap(tau.min(gam), gam * x * x / rr)
                } else {
                    0.0
                };
                g * arc_length(v, rr) / rr * 2.0 * x
            };
            s += quad(&f, 0.0, (w[1] - r_r).sqrt(), 64, 4);
        } else {
            s += quad(
                &|rr| pekeris::g(m.c_s() * t / rr) * arc_length(v, rr) / rr,
                w[0],
                w[1],
                64,
                4,
            );
        }
        r += quad(
            &|rr| pekeris::g1(m.c_s() * t / rr) * arc_length(v, rr),
            w[0],
            w[1],
            64,
            4,
        );
    }
    (s / (PI * m.mu()), r / (PI * m.mu() * m.c_s()))
}

#[test]
fn patch_matches_independent_radial_route() {
    // Tolerance 1e-11 relative to the static value; measured ~1e-13 (printed).
    let m = unit();
    let p = RectPatch::paper();
    let recs = [
        [3.5, 3.5],
        [5.0, 3.5],
        [6.0, 3.5],
        [4.0, 3.5],
        [4.0, 4.0],
        [3.7, 3.1],
        [4.6, 2.2],
    ];
    let mut worst: f64 = 0.0;
    for rec in recs {
        let scale = m.patch_static_uz(&p, rec);
        let t0 = p.distance_to(rec) / m.c_p();
        let t1 = p.max_distance_to(rec) / m.c_r();
        for k in 0..=23 {
            let t = t0 + (t1 - t0) * (k as f64 + 0.37) / 22.0;
            let (s_ref, r_ref) = radial_route(&m, &p, rec, t);
            let s = m.patch_step_uz(&p, rec, t);
            let r = m.patch_ramp_uz(&p, rec, t);
            let es = (s - s_ref).abs() / scale;
            let er = (r - r_ref).abs() / (scale * t.max(1e-3));
            worst = worst.max(es).max(er);
            assert!(es < 1e-11, "{rec:?} t={t}: S {s} vs {s_ref}");
            assert!(er < 1e-11, "{rec:?} t={t}: R {r} vs {r_ref}");
        }
    }
    eprintln!("patch vs radial route: worst error / static = {worst:.2e}");
}

#[test]
fn patch_theta_quadrature_converged() {
    // The radial integrals are exact; the only approximation is the θ quadrature. Default
    // order (24 points per panel) against 80 points:
    // (a) the triangle response on a dense time grid at the paper's receivers;
    // (b) step and ramp responses at instants just before/after the P, S and Rayleigh
    //     circles become tangent to an edge line or pass through a corner (the hardest
    //     cases for the θ integrand), geometric offsets 1e-10 … 1e-1.
    // Measured: (a) ~1e-13, (b) ~1e-13 of the static response; asserted 1e-11.
    let m = unit();
    let hi = unit().with_theta_order(80);
    let p = RectPatch::paper();
    let tri = Triangle::paper();
    let mut worst_a: f64 = 0.0;
    for rec in RECEIVERS {
        let scale = m.patch_static_uz(&p, rec);
        for i in 1..=1500 {
            let t = i as f64 * 0.004;
            let (u, v) = m.patch_triangle(&p, rec, &tri, t);
            let (uh, vh) = hi.patch_triangle(&p, rec, &tri, t);
            worst_a = worst_a.max(((u - uh).abs()).max((v - vh).abs()) / scale);
        }
    }
    let mut worst_b: f64 = 0.0;
    for rec in [[3.5, 3.5], [5.0, 3.5], [6.0, 3.5], [3.7, 3.6], [4.3, 2.1]] {
        let scale = m.patch_static_uz(&p, rec);
        let (x0, x1, y0, y1) = (3.0 - rec[0], 4.0 - rec[0], 3.0 - rec[1], 4.0 - rec[1]);
        let mut dists: Vec<f64> = vec![x0.abs(), x1.abs(), y0.abs(), y1.abs()];
        for x in [x0, x1] {
            for y in [y0, y1] {
                dists.push(x.hypot(y));
            }
        }
        for d in dists.into_iter().filter(|&d| d > 0.0) {
            for c in [m.c_r(), m.c_s(), m.c_p()] {
                for k in 0..=18 {
                    let e = 10f64.powf(-10.0 + 0.5 * k as f64);
                    for sg in [-1.0, 1.0] {
                        let t = d / c * (1.0 + sg * e);
                        let a = (m.patch_step_uz(&p, rec, t), m.patch_ramp_uz(&p, rec, t));
                        let b = (hi.patch_step_uz(&p, rec, t), hi.patch_ramp_uz(&p, rec, t));
                        let err = ((a.0 - b.0).abs()).max((a.1 - b.1).abs() / t) / scale;
                        worst_b = worst_b.max(err);
                    }
                }
            }
        }
    }
    eprintln!("theta order 24 vs 80: dense grid {worst_a:.2e}, tangency/corner scan {worst_b:.2e}");
    assert!(worst_a < 1e-11, "{worst_a}");
    assert!(worst_b < 1e-11, "{worst_b}");
}

#[test]
fn patch_velocities_vs_finite_differences() {
    // Checks only (the API velocities are exact). Centred differences with h = 1e-5:
    // truncation O(h² S''') ~ 1e-9 away from kinks; tolerance 1e-6 relative to the static
    // value. Times avoid arrival kinks and Rayleigh tangencies.
    let m = unit();
    let p = RectPatch::paper();
    let tri = Triangle::paper();
    let h = 1e-5;
    for rec in RECEIVERS {
        let scale = m.patch_static_uz(&p, rec);
        for &t in &[0.33, 0.41, 0.63, 0.71, 0.95, 1.37, 1.9, 2.21, 2.6, 3.3] {
            let tp = p.distance_to(rec) / m.c_p();
            if t <= tp {
                continue;
            }
            let fd =
                (m.patch_step_uz(&p, rec, t + h) - m.patch_step_uz(&p, rec, t - h)) / (2.0 * h);
            let v = m.patch_step_vz(&p, rec, t);
            assert!(
                (fd - v).abs() < 1e-6 * scale,
                "{rec:?} t={t}: dS/dt {v} vs FD {fd}"
            );
            let fdr =
                (m.patch_ramp_uz(&p, rec, t + h) - m.patch_ramp_uz(&p, rec, t - h)) / (2.0 * h);
            let s = m.patch_step_uz(&p, rec, t);
            assert!(
                (fdr - s).abs() < 1e-7 * scale,
                "{rec:?} t={t}: dR/dt {fdr} vs S {s}"
            );
            let fdu = (m.patch_triangle(&p, rec, &tri, t + h).0
                - m.patch_triangle(&p, rec, &tri, t - h).0)
                / (2.0 * h);
            let vt = m.patch_triangle(&p, rec, &tri, t).1;
            assert!(
                (fdu - vt).abs() < 1e-7 * scale,
                "{rec:?} t={t}: v {vt} vs FD {fdu}"
            );
        }
    }
}

#[test]
fn patch_scaling_with_lame_and_density() {
    // Dimensional analysis: S(x; t) = (L/μ) Ŝ(x/L, c_s t/L). Medium b has μ ×2.5 and
    // c_s ×(√(2.5/0.7)); geometry ×1.7 → S_b(1.7x, 1.7 t c_sa/c_sb) = 1.7/2.5 S_a(x, t).
    let a = unit();
    let b = LambHalfSpace::new(2.5, 2.5, 0.7).unwrap();
    let pa = RectPatch::paper();
    let sc = 1.7;
    let pb = RectPatch::new([3.5 * sc, 3.5 * sc], [0.5 * sc, 0.5 * sc]);
    for rec in RECEIVERS {
        let recb = [rec[0] * sc, rec[1] * sc];
        for &t in &[0.4, 0.9, 1.3, 2.0, 3.5] {
            let tb = t * sc * a.c_s() / b.c_s();
            let sa = a.patch_step_uz(&pa, rec, t);
            let sb = b.patch_step_uz(&pb, recb, tb);
            assert!(
                (sb - sa * sc / 2.5).abs() < 1e-12 * a.patch_static_uz(&pa, rec),
                "{rec:?} {t}"
            );
            // ramp: R ~ L²/(μ c_s)
            let ra = a.patch_ramp_uz(&pa, rec, t);
            let rb = b.patch_ramp_uz(&pb, recb, tb);
            let f = sc * sc / (2.5 * b.c_s() / a.c_s());
            assert!(
                (rb - ra * f).abs() < 1e-11 * a.patch_static_uz(&pa, rec),
                "{rec:?} {t}"
            );
        }
    }
}

#[test]
fn triangle_response_paper_case() {
    let m = unit();
    let p = RectPatch::paper();
    let tri = Triangle::paper();
    let times: Vec<f64> = (0..3000).map(|i| i as f64 * 0.004).collect();
    for rec in RECEIVERS {
        let ser = m.series(&p, rec, &tri, &times);
        for (&t, &(u, v)) in times.iter().zip(&ser) {
            assert_eq!((u, v), m.patch_triangle(&p, rec, &tri, t));
        }
        // after the load ends and the Rayleigh wave has passed, the response is the static
        // response to zero load: exactly 0 up to rounding (R is linear in t there).
        let tl = 2.0 + p.max_distance_to(rec) / m.c_r() + 0.01;
        let scale = m.patch_static_uz(&p, rec);
        for &t in &[tl, tl + 1.0, 50.0] {
            let (u, v) = m.patch_triangle(&p, rec, &tri, t);
            assert!(
                u.abs() < 1e-13 * scale * t && v.abs() < 1e-14 * scale,
                "{rec:?} {t}: {u} {v}"
            );
        }
    }
    // at the centre the peak displacement is close to the static response to the peak load
    let (u, _) = m.patch_triangle(&p, [3.5, 3.5], &tri, 1.0);
    let st = m.patch_static_uz(&p, [3.5, 3.5]);
    assert!(u > 0.5 * st && u < 1.2 * st, "{u} vs static {st}");
}

/// ∫_{t_a}^{t_b} ∂S/∂t dt = S(t_b) − S(t_a) on windows between consecutive kink times
/// (arrival of the P, S, Rayleigh circles at edge lines and corners), where ∂S/∂t is smooth
/// in t: checks the exact velocity kernel K without finite differences.
#[test]
fn patch_step_velocity_integrates_to_step() {
    let m = unit();
    let p = RectPatch::paper();
    let mut worst: f64 = 0.0;
    for rec in [[3.5, 3.5], [5.0, 3.5], [6.0, 3.5], [3.7, 3.6]] {
        let scale = m.patch_static_uz(&p, rec);
        let (x0, x1, y0, y1) = (3.0 - rec[0], 4.0 - rec[0], 3.0 - rec[1], 4.0 - rec[1]);
        let mut dists: Vec<f64> = vec![x0.abs(), x1.abs(), y0.abs(), y1.abs()];
        for x in [x0, x1] {
            for y in [y0, y1] {
                dists.push(x.hypot(y));
            }
        }
        let mut kinks: Vec<f64> = vec![];
        for &d in &dists {
            for c in [m.c_r(), m.c_s(), m.c_p()] {
                kinks.push(d / c);
            }
        }
        kinks.retain(|&k| k > 0.0);
        kinks.sort_by(|a, b| a.partial_cmp(b).unwrap());
        kinks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        for w in kinks.windows(2) {
            let (ta, tb) = (w[0], w[1]);
            if tb - ta < 1e-3 {
                continue;
            }
            // stay a little inside: at Rayleigh tangencies ∂S/∂t is log-singular
            let (a, b) = (ta + 0.05 * (tb - ta), tb - 0.05 * (tb - ta));
            let q = quad(&|t| m.patch_step_vz(&p, rec, t), a, b, 40, 16);
            let ds = m.patch_step_uz(&p, rec, b) - m.patch_step_uz(&p, rec, a);
            let e = (q - ds).abs() / scale;
            worst = worst.max(e);
            assert!(e < 1e-9, "{rec:?} [{a}, {b}]: ∫V = {q} vs ΔS = {ds}");
        }
    }
    eprintln!("∫ ∂S/∂t dt vs ΔS: worst / static = {worst:.2e}");
}
