//! Surface integral of the Pekeris point solution over a uniformly loaded rectangle.
//!
//! Polar coordinates (r, θ) centred at the receiver: dA = r dr dθ cancels the 1/r of the
//! point solution, and for a ray θ that crosses the rectangle on r ∈ [r_in(θ), r_out(θ)]
//!
//! ```text
//! ∫ G(c_s t/r)/(π μ r) r dr          = c_s t  [H(c_s t/r_out) − H(c_s t/r_in)] / (π μ)   (step)
//! ∫ (r/c_s) G₁(c_s t/r)/(π μ r) r dr = c_s t² [J(c_s t/r_out) − J(c_s t/r_in)] / (π μ)   (ramp)
//! ∂/∂t of the step                   = c_s    [K(c_s t/r_out) − K(c_s t/r_in)] / (π μ)
//! ```
//!
//! with H, J, K the closed forms of [`crate::pekeris`] (H(∞) = J(∞) = K(∞) = 0 when the
//! receiver lies in the rectangle and r_in = 0). Along every ray r_in and r_out are the
//! distances d/cos(θ − φ) to one of the four edge lines, so the θ integrand is analytic
//! between
//!
//! * the corner directions (the active edge line changes),
//! * the foot directions θ ∈ {0, ±π/2, π} (r(θ) is monotone between them),
//! * the directions where r_in(θ) or r_out(θ) equals c_R t, c_s t or c_p t (found in closed
//!   form, cos θ = X/ρ or sin θ = Y/ρ).
//!
//! On each such panel every term is in one regime:
//!
//! * r ≤ c_R t (τ ≥ γ): H = 3/(8τ) etc. are elementary in r, and ∫ r dθ, ∫ r² dθ along an edge
//!   line are closed form (X atanh(sin θ), X² tan θ, …): no quadrature;
//! * r ≥ c_p t (τ ≤ τ_P): H, J, K are constants: no quadrature;
//! * otherwise (c_R t < r < c_p t): Gauss–Legendre after the change of variable of
//!   `transition` (sin(|θ−φ|/2) = sin(δ/2) cosh v or a sinh v), which makes √(γ − τ) — the
//!   Rayleigh branch point of H, J and K — analytic even when the Rayleigh circle is nearly
//!   tangent to an edge or passes close to a corner; the rule is additionally clustered at
//!   the ends (cubic map 3u² − 2u³) for the remaining end-point kinks.
//!
//! The radial integral is exact, so the only approximation is this 1-D θ quadrature;
//! with the default 24 points per panel it is converged to ~1e-13 relative to the static
//! response (see docs/lamb-analytic.md).

use crate::pekeris::K as PK;

/// A rectangle on the free surface, loaded by a uniform normal traction of 1 per unit area
/// (pushing into the medium). `half_width` components must be > 0 (a zero half width gives
/// an empty patch and zero response).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectPatch {
    /// Centre (x₁, x₂) of the rectangle.
    pub centre: [f64; 2],
    /// Half side lengths along x₁ and x₂.
    pub half_width: [f64; 2],
}

impl RectPatch {
    /// Rectangle with the given centre and half widths.
    pub fn new(centre: [f64; 2], half_width: [f64; 2]) -> Self {
        Self { centre, half_width }
    }

    /// The load area of Ding et al. (2005), eq. (43): |x₁ − 3.5| ≤ 0.5, |x₂ − 3.5| ≤ 0.5.
    pub fn paper() -> Self {
        Self {
            centre: [3.5, 3.5],
            half_width: [0.5, 0.5],
        }
    }

    /// Area 4 h₁ h₂.
    pub fn area(&self) -> f64 {
        4.0 * self.half_width[0] * self.half_width[1]
    }

    /// Euclidean distance from `p` to the closed rectangle (0 inside or on the boundary).
    pub fn distance_to(&self, p: [f64; 2]) -> f64 {
        let dx = ((p[0] - self.centre[0]).abs() - self.half_width[0]).max(0.0);
        let dy = ((p[1] - self.centre[1]).abs() - self.half_width[1]).max(0.0);
        dx.hypot(dy)
    }

    /// Largest distance from `p` to a point of the rectangle (farthest corner).
    pub fn max_distance_to(&self, p: [f64; 2]) -> f64 {
        let dx = (p[0] - self.centre[0]).abs() + self.half_width[0];
        let dy = (p[1] - self.centre[1]).abs() + self.half_width[1];
        dx.hypot(dy)
    }
}

/// Exact ∫_rect dA / |x − y| (the Boussinesq kernel integral), by the corner sum of
/// F(x, y) = x asinh(y/|x|) + y asinh(x/|y|) (= x ln(y + r) + y ln(x + r) up to terms that
/// cancel in the sum; ∂²F/∂x∂y = 1/√(x²+y²)), coordinates relative to `p`.
pub fn inv_r_integral(patch: &RectPatch, p: [f64; 2]) -> f64 {
    fn f(x: f64, y: f64) -> f64 {
        let a = if x == 0.0 {
            0.0
        } else {
            x * (y / x.abs()).asinh()
        };
        let b = if y == 0.0 {
            0.0
        } else {
            y * (x / y.abs()).asinh()
        };
        a + b
    }
    let x0 = patch.centre[0] - patch.half_width[0] - p[0];
    let x1 = patch.centre[0] + patch.half_width[0] - p[0];
    let y0 = patch.centre[1] - patch.half_width[1] - p[1];
    let y1 = patch.centre[1] + patch.half_width[1] - p[1];
    f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)
}

/// Which of the three responses to compute.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Want {
    pub step: bool,
    pub ramp: bool,
    pub vel: bool,
}

/// Sums (before the common factor 1/(π μ)).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Sums {
    pub step: f64,
    pub ramp: f64,
    pub vel: f64,
}

/// Edge lines in receiver-relative coordinates: 0: x = X0, 1: x = X1, 2: y = Y0, 3: y = Y1.
struct Geom {
    v: [f64; 4],
}

#[derive(Clone, Copy)]
struct Chord {
    r_in: f64,
    l_in: Option<usize>,
    r_out: f64,
    l_out: usize,
}

impl Geom {
    fn new(patch: &RectPatch, p: [f64; 2]) -> Self {
        let hx = patch.half_width[0].abs();
        let hy = patch.half_width[1].abs();
        Self {
            v: [
                patch.centre[0] - hx - p[0],
                patch.centre[0] + hx - p[0],
                patch.centre[1] - hy - p[1],
                patch.centre[1] + hy - p[1],
            ],
        }
    }

    /// Intersection of the ray p + r(cos θ, sin θ), r ≥ 0, with the rectangle.
    fn chord(&self, c: f64, s: f64) -> Option<Chord> {
        let mut r_in = 0.0;
        let mut l_in = None;
        let mut r_out = f64::INFINITY;
        let mut l_out = None;
        for (axis, dir) in [(0usize, c), (2usize, s)] {
            let (lo_v, hi_v) = (self.v[axis], self.v[axis + 1]);
            if dir != 0.0 {
                let a = lo_v / dir;
                let b = hi_v / dir;
                let (lo, llo, hi, lhi) = if a <= b {
                    (a, axis, b, axis + 1)
                } else {
                    (b, axis + 1, a, axis)
                };
                if lo > r_in {
                    r_in = lo;
                    l_in = Some(llo);
                }
                if hi < r_out {
                    r_out = hi;
                    l_out = Some(lhi);
                }
            } else if !(lo_v <= 0.0 && 0.0 <= hi_v) {
                return None;
            }
        }
        let l_out = l_out?;
        if r_out > r_in {
            Some(Chord {
                r_in,
                l_in,
                r_out,
                l_out,
            })
        } else {
            None
        }
    }
}

/// Distance along direction (cos θ, sin θ) to edge line `l` (valid where it is active).
#[inline]
fn line_r(v: &[f64; 4], l: usize, c: f64, s: f64) -> f64 {
    if l < 2 {
        v[l] / c
    } else {
        v[l] / s
    }
}

/// ∫ r dθ and ∫ r² dθ along edge line `l` from θa to θb (closed form).
#[inline]
fn line_moments(v: &[f64; 4], l: usize, ta: f64, tb: f64) -> (f64, f64) {
    let x = v[l];
    if l < 2 {
        // r = X/cos θ: ∫ r = X atanh(sin θ), ∫ r² = X² tan θ
        let (sa, ca) = ta.sin_cos();
        let (sb, cb) = tb.sin_cos();
        (x * (sb.atanh() - sa.atanh()), x * x * (sb / cb - sa / ca))
    } else {
        // r = Y/sin θ: ∫ r = −Y atanh(cos θ), ∫ r² = −Y² cot θ
        let (sa, ca) = ta.sin_cos();
        let (sb, cb) = tb.sin_cos();
        (-x * (cb.atanh() - ca.atanh()), -x * x * (cb / sb - ca / sa))
    }
}

/// The patch integrals S (step), R (ramp), V = ∂S/∂t at time t > 0, without the factor
/// 1/(π μ). `rule` is the clustered Gauss–Legendre rule on (0, 1).
pub(crate) fn patch_sums(
    cs: f64,
    patch: &RectPatch,
    p: [f64; 2],
    t: f64,
    want: Want,
    rule: &[(f64, f64)],
) -> Sums {
    let mut out = Sums::default();
    let patch = &RectPatch::new(
        patch.centre,
        [patch.half_width[0].abs(), patch.half_width[1].abs()],
    );
    if t.is_nan() {
        return Sums {
            step: f64::NAN,
            ramp: f64::NAN,
            vel: f64::NAN,
        };
    }
    if t <= 0.0 || patch.half_width[0] == 0.0 || patch.half_width[1] == 0.0 {
        return out;
    }
    let k = &*PK;
    let gamma = k.gamma;
    let cp_t = cs * t / k.tau_p;
    let cr_t = cs * t / gamma;
    let cs_t = cs * t;
    if cp_t <= patch.distance_to(p) {
        return out; // before the P arrival: exactly zero
    }
    let geom = Geom::new(patch, p);
    let v = geom.v;
    use std::f64::consts::{FRAC_PI_2, PI};

    // Break points in θ ∈ [−π, π], each with a bit mask: bit l set if it is a Rayleigh
    // crossing (r = c_R t) of edge line l, so that `transition` can start its substitution
    // exactly there (v = 0) instead of re-deriving it from rounded angles.
    let mut brk: Vec<(f64, u8)> = Vec::with_capacity(40);
    brk.extend([-PI, -FRAC_PI_2, 0.0, FRAC_PI_2, PI].map(|a| (a, 0u8)));
    for &x in &v[0..2] {
        for &y in &v[2..4] {
            if x != 0.0 || y != 0.0 {
                brk.push((y.atan2(x), 0));
            }
        }
    }
    let radii = [cr_t, cs_t, cp_t];
    for (l, &x) in v.iter().enumerate() {
        if x == 0.0 {
            continue;
        }
        for (ri, &rho) in radii.iter().enumerate() {
            if x.abs() >= rho {
                continue;
            }
            let cands = if l < 2 {
                let a = (x / rho).acos();
                [a, -a]
            } else {
                let a = (x / rho).asin();
                let b = if a >= 0.0 { PI - a } else { -PI - a };
                [a, b]
            };
            for th in cands {
                let (s, c) = th.sin_cos();
                if let Some(ch) = geom.chord(c, s) {
                    let ok = (ch.r_out - rho).abs() <= 1e-9 * rho
                        || (ch.l_in.is_some() && (ch.r_in - rho).abs() <= 1e-9 * rho);
                    if ok {
                        brk.push((th, if ri == 0 { 1u8 << l } else { 0 }));
                    }
                }
            }
        }
    }
    brk.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    // merge coincident break points (keeping their tags)
    let mut pts: Vec<(f64, u8)> = Vec::with_capacity(brk.len());
    for (th, tag) in brk {
        match pts.last_mut() {
            Some(last) if th - last.0 <= 1e-15 => last.1 |= tag,
            _ => pts.push((th, tag)),
        }
    }

    let h_tp = k.h_tp;
    // Inner-regime ramp coefficient (G₁(γ) − 3γ/8)/(2 c_s).
    let c_r2 = (k.g1_gamma - 0.375 * gamma) / (2.0 * cs);

    for w in pts.windows(2) {
        let ((ta, mask_a), (tb, mask_b)) = (w[0], w[1]);
        let dth = tb - ta;
        if dth <= 1e-15 {
            continue;
        }
        let tm = 0.5 * (ta + tb);
        let (sm, cm) = tm.sin_cos();
        let Some(ch) = geom.chord(cm, sm) else {
            continue;
        };
        let terms = [(Some(ch.l_out), ch.r_out, 1.0), (ch.l_in, ch.r_in, -1.0)];
        for (line, rm, sign) in terms {
            let Some(l) = line else { continue };
            if v[l] == 0.0 {
                continue; // r ≡ 0 along this line: H(∞) = J(∞) = K(∞) = 0
            }
            if rm <= cr_t {
                // τ ≥ γ on the whole panel: closed form
                let (m1, m2) = line_moments(&v, l, ta, tb);
                if want.step {
                    out.step += sign * 0.375 * m1;
                }
                if want.ramp {
                    out.ramp += sign * (c_r2 * m2 + 0.375 * t * m1);
                }
            } else if rm >= cp_t {
                // τ ≤ τ_P: constants
                if want.step {
                    out.step += sign * cs_t * h_tp * dth;
                }
                if want.ramp {
                    out.ramp += sign * cs_t * t * 0.5 * h_tp * dth;
                }
                if want.vel {
                    out.vel += sign * cs * h_tp * dth;
                }
            } else {
                let ray = ((mask_a >> l) & 1 == 1, (mask_b >> l) & 1 == 1);
                let q = transition(&v, l, (ta, tb), ray, cs_t, cr_t, want, rule);
                out.step += sign * cs_t * q.step;
                out.ramp += sign * cs_t * t * q.ramp;
                out.vel += sign * cs * q.vel;
            }
        }
    }
    out
}

/// Foot direction φ of edge line `l` (r = d/cos(θ − φ), d = |v[l]|).
fn foot(v: &[f64; 4], l: usize) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    match (l < 2, v[l] > 0.0) {
        (true, true) => 0.0,
        (true, false) => PI,
        (false, true) => FRAC_PI_2,
        (false, false) => -FRAC_PI_2,
    }
}

/// Wrap an angle to (−π, π].
fn wrap(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let y = x - TAU * (x / TAU).round();
    if y <= -PI {
        y + TAU
    } else {
        y
    }
}

/// ∫ over [ta, tb] of (H, J, K)(c_s t/r(θ)) dθ along edge line `l`, for a panel on which
/// c_R t < r(θ) < c_p t (without the factors c_s t, c_s t², c_s). `ray` flags the ends
/// that are Rayleigh crossings of this line.
///
/// With ψ = θ − φ (one sign on the panel) and κ = c_s t/d, τ = κ cos ψ, and γ − τ is the
/// source of the non-analytic behaviour (H, J ~ √(γ − τ), K ~ 1/√(γ − τ)). Its zeros in ψ
/// may sit at a panel end (a Rayleigh crossing) or just outside it (Rayleigh circle nearly
/// tangent to the edge line, or nearly through a corner), which would make plain
/// Gauss–Legendre in θ converge slowly. A change of variable removes them exactly:
///
/// * d < c_R t (cos δ = d/(c_R t)): sin(|ψ|/2) = sin(δ/2) cosh v, so
///   γ − τ = κ(cos δ − cos ψ) = 2κ sin²(δ/2) sinh² v;
/// * d ≥ c_R t: sin(|ψ|/2) = a sinh v, a = √((γ − κ)/(2κ)), so
///   γ − τ = (γ − κ) + 2κ sin²(ψ/2) = (γ − κ) cosh² v.
///
/// Then √(γ − τ) is analytic in v, and so are H, J and K·dψ/dv. The v range is split into
/// pieces of length ≤ 1.5, each integrated with the end-clustered Gauss–Legendre rule (the
/// remaining kinks — S and P crossings, corners — are at panel ends).
#[allow(clippy::too_many_arguments)]
fn transition(
    v: &[f64; 4],
    l: usize,
    (ta, tb): (f64, f64),
    ray: (bool, bool),
    cs_t: f64,
    cr_t: f64,
    want: Want,
    rule: &[(f64, f64)],
) -> Sums {
    let mut q = Sums::default();
    // gap: γ − τ when known analytically (then K is evaluated without cancellation)
    let mut add = |th: f64, wt: f64, gap: Option<f64>| {
        let (s, c) = th.sin_cos();
        let tau = cs_t / line_r(v, l, c, s);
        if want.step {
            q.step += wt * crate::pekeris::h(tau);
        }
        if want.ramp {
            q.ramp += wt * crate::pekeris::j(tau);
        }
        if want.vel {
            q.vel += wt
                * match gap {
                    Some(g) if g > 0.0 && tau > PK.tau_p => crate::pekeris::k_vel_gap(tau, g),
                    _ => crate::pekeris::k_vel(tau),
                };
        }
    };
    let d = v[l].abs();
    let phi = foot(v, l);
    let (pa, pb) = (wrap(ta - phi), wrap(tb - phi));
    let sgn = wrap(0.5 * (ta + tb) - phi).signum();
    // sin(|ψ|/2) = f(v): Crossing: f = s cosh v; Foot: f = s sinh v
    let kappa = cs_t / d;
    let (crossing, s) = if d < cr_t {
        (true, (0.5 * (d / cr_t).acos()).sin())
    } else {
        (false, ((PK.gamma - kappa) / (2.0 * kappa)).max(0.0).sqrt())
    };
    if s <= 1e-12 {
        // exact tangency (or degenerate): γ − τ ∝ sin²(ψ/2) is analytic in θ already
        let dth = tb - ta;
        for &(m, w) in rule {
            add(ta + dth * m, w * dth, None);
        }
        return q;
    }
    let v_of = |psi: f64| {
        let x = (0.5 * psi.abs()).sin() / s;
        if crossing {
            x.max(1.0).acosh()
        } else {
            x.asinh()
        }
    };
    // a Rayleigh-crossing end is v = 0 exactly (acosh of a rounded 1 + O(ε) would be O(√ε))
    let va = if crossing && ray.0 { 0.0 } else { v_of(pa) };
    let vb = if crossing && ray.1 { 0.0 } else { v_of(pb) };
    let (vlo, vhi) = if va <= vb { (va, vb) } else { (vb, va) };
    let pieces = ((vhi - vlo) / 1.5).ceil().max(1.0) as usize;
    let hv = (vhi - vlo) / pieces as f64;
    for k in 0..pieces {
        let v0 = vlo + hv * k as f64;
        for &(m, w) in rule {
            let vv = v0 + hv * m;
            let (f, df) = if crossing {
                (s * vv.cosh(), s * vv.sinh())
            } else {
                (s * vv.sinh(), s * vv.cosh())
            };
            if f >= 1.0 {
                continue;
            }
            let psi = 2.0 * f.asin();
            let dpsi = 2.0 * df / (1.0 - f * f).sqrt();
            // γ − τ = 2κ s² sinh² v (crossing) or (γ − κ) cosh² v = 2κ s² cosh² v (foot)
            let gap = 2.0 * kappa * df * df;
            add(phi + sgn * psi, w * hv * dpsi, Some(gap));
        }
    }
    q
}
