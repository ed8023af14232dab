//! Geometric factors of the support ball B(x_a, R), R = 2h, against the box Ω:
//! F^V (eq. 24), the fraction of the ball's volume inside Ω, and F^A (eq. 26), the area of
//! the ball's intersection with ∂Ω over the area of a plane section through its centre.

use spm_core::quadrature::GaussLegendre;
use spm_core::Vec3;
use spm_scene::{AxisBox, Face};

/// Gauss–Legendre points per smooth piece of the slice integral in [`volume_fraction`].
///
/// The slice area is piecewise analytic in the slice coordinate, with (t − t₀)^{3/2}
/// behaviour at the breakpoints; with the end-clustering substitution the error falls from
/// 4e-7 (8 points) to 1e-12 (24) and 4e-17 (48) on a ball cut by three faces (measured
/// against 200 points). 48 points give the fraction to rounding, < 1e-14 (see the tests).
pub const VOLUME_FRACTION_POINTS: usize = 48;

/// F^V: |B(c, R) ∩ Ω| / |B(c, R)|, by an exact slice area integrated with Gauss–Legendre
/// over the pieces between breakpoints (error < 1e-14, see [`VOLUME_FRACTION_POINTS`]).
pub fn volume_fraction(c: &Vec3, radius: f64, domain: &AxisBox) -> f64 {
    // The rule is built once per process (its nodes come from Newton iterations).
    static RULE: std::sync::OnceLock<GaussLegendre> = std::sync::OnceLock::new();
    volume_fraction_with(
        c,
        radius,
        domain,
        RULE.get_or_init(|| GaussLegendre::new(VOLUME_FRACTION_POINTS)),
    )
}

/// [`volume_fraction`] with a given rule (for convergence checks).
pub fn volume_fraction_with(c: &Vec3, r: f64, domain: &AxisBox, gl: &GaussLegendre) -> f64 {
    let ball = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let lo = (c.x - r).max(domain.min.x);
    let hi = (c.x + r).min(domain.max.x);
    if hi <= lo {
        return 0.0;
    }
    if domain.distance_to_boundary(c) >= r
        && (0..3).all(|i| c[i] >= domain.min[i] && c[i] <= domain.max[i])
    {
        return 1.0;
    }
    // Breakpoints: where the slice disc's radius equals the distance from the centre to a
    // rectangle edge line or corner of the (y, z) face rectangle.
    let dy = [domain.min.y - c.y, domain.max.y - c.y];
    let dz = [domain.min.z - c.z, domain.max.z - c.z];
    let mut dists: Vec<f64> = dy.iter().chain(&dz).map(|d| d.abs()).collect();
    for a in dy {
        for b in dz {
            dists.push((a * a + b * b).sqrt());
        }
    }
    let mut cuts = vec![lo, hi];
    for d in dists {
        if d < r {
            let s = (r * r - d * d).sqrt();
            for t in [c.x - s, c.x + s] {
                if t > lo && t < hi {
                    cuts.push(t);
                }
            }
        }
    }
    if c.x > lo && c.x < hi {
        cuts.push(c.x);
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let area = |t: f64| {
        let rho2 = r * r - (t - c.x) * (t - c.x);
        if rho2 <= 0.0 {
            0.0
        } else {
            disc_rectangle_area(rho2.sqrt(), dy[0], dy[1], dz[0], dz[1])
        }
    };
    let v: f64 = cuts
        .windows(2)
        .map(|w| gl.integrate_clustered(w[0], w[1], area))
        .sum();
    (v / ball).clamp(0.0, 1.0)
}

/// F^A (eq. 26, read literally): Σ over the faces of |B(c, R) ∩ face| / (π R²), exact.
/// On a face far from edges it is 1, on an edge 1 (two half discs), at a corner 3/4.
pub fn area_fraction(c: &Vec3, r: f64, domain: &AxisBox) -> f64 {
    let mut area = 0.0;
    for face in Face::ALL {
        let k = face.axis();
        let d = (c[k] - domain.face_coordinate(face)).abs();
        if d >= r {
            continue;
        }
        let rho = (r * r - d * d).sqrt();
        let (u, v) = ((k + 1) % 3, (k + 2) % 3);
        area += disc_rectangle_area(
            rho,
            domain.min[u] - c[u],
            domain.max[u] - c[u],
            domain.min[v] - c[v],
            domain.max[v] - c[v],
        );
    }
    area / (std::f64::consts::PI * r * r)
}

/// Area of the disc of radius ρ centred at the origin intersected with [y0, y1] × [z0, z1],
/// in closed form.
pub fn disc_rectangle_area(rho: f64, y0: f64, y1: f64, z0: f64, z1: f64) -> f64 {
    if y1 <= y0 || z1 <= z0 {
        return 0.0;
    }
    let f = |a, b| disc_quadrant_area(rho, a, b);
    (f(y1, z1) - f(y0, z1) - f(y1, z0) + f(y0, z0)).max(0.0)
}

/// Area of the disc of radius ρ at the origin intersected with {y < a, z < b}.
fn disc_quadrant_area(rho: f64, a: f64, b: f64) -> f64 {
    // ∫_{−ρ}^{a} g(y) dy with g = max(0, min(b, s) + s), s = sqrt(ρ² − y²).
    let a = a.clamp(-rho, rho);
    if a <= -rho || b <= -rho {
        return 0.0;
    }
    // ∫ s dy between l and u (both in [−ρ, ρ]).
    let p = |y: f64| {
        let y = y.clamp(-rho, rho);
        0.5 * (y * (rho * rho - y * y).max(0.0).sqrt()
            + rho * rho * (y / rho).clamp(-1.0, 1.0).asin())
    };
    let int_s = |l: f64, u: f64| if u > l { p(u) - p(l) } else { 0.0 };
    if b >= rho {
        return 2.0 * int_s(-rho, a);
    }
    let c = (rho * rho - b * b).sqrt();
    // The piece (b + s) on [−c, min(a, c)].
    let u = a.min(c);
    let mid = if u > -c {
        b * (u + c) + int_s(-c, u)
    } else {
        0.0
    };
    let outer = if b >= 0.0 {
        2.0 * int_s(-rho, a.min(-c)) + 2.0 * int_s(c, a)
    } else {
        0.0
    };
    mid + outer
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn cube() -> AxisBox {
        AxisBox::new(Vec3::zeros(), Vec3::new(7.0, 7.0, 7.0)).unwrap()
    }

    #[test]
    fn disc_rectangle_closed_forms() {
        let rho = 1.3;
        assert!((disc_rectangle_area(rho, -5.0, 5.0, -5.0, 5.0) - PI * rho * rho).abs() < 1e-14);
        assert!(
            (disc_rectangle_area(rho, 0.0, 5.0, -5.0, 5.0) - 0.5 * PI * rho * rho).abs() < 1e-14
        );
        assert!(
            (disc_rectangle_area(rho, 0.0, 5.0, 0.0, 5.0) - 0.25 * PI * rho * rho).abs() < 1e-14
        );
        // A segment: area of {y > d} = ρ² acos(d/ρ) − d sqrt(ρ² − d²).
        for d in [-1.0, -0.2, 0.0, 0.4, 1.2] {
            let seg = rho * rho * (d / rho).acos() - d * (rho * rho - d * d).sqrt();
            assert!(
                (disc_rectangle_area(rho, d, 9.0, -9.0, 9.0) - seg).abs() < 1e-14,
                "d={d}"
            );
            assert!(
                (disc_rectangle_area(rho, -9.0, 9.0, d, 9.0) - seg).abs() < 1e-14,
                "d={d} (z)"
            );
        }
        // A small rectangle fully inside the disc.
        assert!((disc_rectangle_area(rho, -0.3, 0.2, 0.1, 0.5) - 0.5 * 0.4).abs() < 1e-14);
        // Against a fine midpoint grid for an off-centre rectangle cutting the circle twice.
        let (y0, y1, z0, z1) = (-0.4, 1.0, 0.3, 2.0);
        let m = 2000;
        let mut s = 0.0;
        for i in 0..m {
            for j in 0..m {
                let y = y0 + (i as f64 + 0.5) * (y1 - y0) / m as f64;
                let z = z0 + (j as f64 + 0.5) * (z1 - z0) / m as f64;
                if y * y + z * z < rho * rho {
                    s += 1.0;
                }
            }
        }
        s *= (y1 - y0) * (z1 - z0) / (m * m) as f64;
        // Midpoint counting converges like the boundary's share of cells, ~1/m.
        assert!((disc_rectangle_area(rho, y0, y1, z0, z1) - s).abs() < 2e-3);
    }

    #[test]
    fn volume_fraction_closed_forms() {
        let b = cube();
        let r = 1.0;
        let tol = 1e-14;
        assert_eq!(volume_fraction(&Vec3::new(3.5, 3.5, 3.5), r, &b), 1.0);
        assert!((volume_fraction(&Vec3::new(0.0, 3.5, 3.5), r, &b) - 0.5).abs() < tol);
        assert!((volume_fraction(&Vec3::new(0.0, 0.0, 3.5), r, &b) - 0.25).abs() < tol);
        assert!((volume_fraction(&Vec3::new(0.0, 7.0, 0.0), r, &b) - 0.125).abs() < tol);
        // One cutting plane at distance d: 1 − cap/ball, cap = π (R − d)² (2R + d) / 3.
        for d in [0.1, 0.5, 0.93] {
            let cap = PI * (r - d).powi(2) * (2.0 * r + d) / 3.0;
            let exact = 1.0 - cap / (4.0 / 3.0 * PI);
            let f = volume_fraction(&Vec3::new(3.5, 7.0 - d, 3.5), r, &b);
            assert!((f - exact).abs() < tol, "d={d}: {f} vs {exact}");
        }
    }

    #[test]
    fn volume_fraction_quadrature_error_is_below_1e_14() {
        // Two and three cutting planes at arbitrary distances have no short closed form:
        // compare 48 points per piece against 128.
        let b = cube();
        let fine = GaussLegendre::new(128);
        for c in [
            Vec3::new(0.3, 0.6, 3.5),
            Vec3::new(0.2, 6.55, 0.45),
            Vec3::new(0.0, 0.5, 0.9),
            Vec3::new(6.8, 6.9, 6.95),
        ] {
            let f = volume_fraction(&c, 1.0, &b);
            let g = volume_fraction_with(&c, 1.0, &b, &fine);
            assert!((f - g).abs() < 1e-14, "{c}: {f} vs {g}");
        }
        // A thin plate, thinner than the ball: both faces of one axis cut it.
        let plate = AxisBox::new(Vec3::zeros(), Vec3::new(4.0, 4.0, 0.5)).unwrap();
        let c = Vec3::new(2.0, 2.0, 0.25);
        // The slab |z| < 0.25 of the unit ball: π (2·0.25 − 2·0.25³/3) / (4π/3).
        let exact = PI * (0.5 - 2.0 * 0.25f64.powi(3) / 3.0) / (4.0 / 3.0 * PI);
        assert!((volume_fraction(&c, 1.0, &plate) - exact).abs() < 1e-14);
    }

    #[test]
    fn area_fraction_of_faces_edges_corners() {
        let b = cube();
        let tol = 1e-14;
        assert!((area_fraction(&Vec3::new(3.5, 3.5, 0.0), 1.0, &b) - 1.0).abs() < tol);
        assert!((area_fraction(&Vec3::new(3.5, 0.0, 0.0), 1.0, &b) - 1.0).abs() < tol);
        assert!((area_fraction(&Vec3::new(0.0, 0.0, 0.0), 1.0, &b) - 0.75).abs() < tol);
        assert_eq!(area_fraction(&Vec3::new(3.5, 3.5, 3.5), 1.0, &b), 0.0);
    }
}
