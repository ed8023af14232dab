//! A 1-D layered column at normal incidence: a plane P or S pulse crossing welded
//! interfaces between homogeneous layers (d'Alembert solution traced ray by ray).
//!
//! # Setting and conventions
//!
//! The column is infinite in x and y and stratified in z (z increases **downward**, in the
//! direction of incidence). Layer k (k = 0 at the top) has density ρ_k and speed c_k — the P
//! speed √((λ+2μ)/ρ) for a P pulse (displacement u_z), the S speed √(μ/ρ) for an S pulse
//! (displacement u_x) — so that the only elastic constant that enters is the modulus
//! M_k = ρ_k c_k² (λ+2μ for P, μ for S) and the traction on a horizontal plane is
//! σ = M ∂u/∂z (σ_zz for P, σ_xz for S). Impedance Z_k = ρ_k c_k. The top and bottom layers
//! are half-spaces (no free surface); interfaces z₁ < z₂ < ⋯ are welded (u and σ
//! continuous).
//!
//! The incident field, in layer 0, is the down-going displacement pulse
//! u_inc(z, t) = X₀(t − z/c₀): X₀ ([`SourceTime`]) is the displacement recorded at z = 0.
//! Every function returns the scalar displacement component along the polarisation.
//!
//! # One interface
//!
//! At z = z_i between medium 1 (above) and medium 2 (below),
//!
//! ```text
//! z < z_i:  u = X₀(t − z/c₁) + R X₀(t − (2z_i − z)/c₁)            (incident + reflected)
//! z > z_i:  u = T X₀(t − z_i/c₁ − (z − z_i)/c₂)                    (transmitted)
//! R = (Z₁ − Z₂)/(Z₁ + Z₂),   T = 2Z₁/(Z₁ + Z₂)                     (displacement ratios)
//! ```
//!
//! Continuity of u at z_i gives 1 + R = T; continuity of σ = M∂u/∂z gives
//! (M₁/c₁)(1 − R) = (M₂/c₂)T, i.e. Z₁(1 − R) = Z₂T; together they give R and T. These are
//! ratios of **displacement** (and of particle velocity); the stress ratios are
//! −R (reflected) and T Z₂/Z₁ (transmitted). Limits: Z₂ = Z₁ gives R = 0, T = 1 (even when
//! c₂ ≠ c₁: the pulse is only stretched in space); a rigid medium 2 (Z₂ → ∞) gives R → −1,
//! T → 0 (u = 0 at the wall); a free surface (Z₂ → 0) gives R = 1, T = 2 (σ = 0, u doubled).
//!
//! **Energy.** A pulse u = X₀(t ∓ z/c) carries the energy flux −σ u̇ = Z u̇² per unit area
//! (its kinetic and strain energy densities are equal, ½ρu̇² each, moving at c), the same time
//! function at every depth of a layer. Over the passage of the pulse the energy that arrives
//! at the interface leaves it, Z₁∫Ẋ₀² = Z₁R²∫Ẋ₀² + Z₂T²∫Ẋ₀², i.e.
//!
//! <div>$$ R^2 + \frac{Z_2}{Z_1}\,T^2 = 1 \qquad\Big(= \frac{(Z_1-Z_2)^2 + 4Z_1Z_2}{(Z_1+Z_2)^2}\Big). $$</div>
//!
//! (With the stress ratio T_σ = T Z₂/Z₁ the same identity reads R² + (Z₁/Z₂)T_σ² = 1; the
//! weighting Z₁R² + Z₂T²(Z₁/Z₂)² mixes the two and is not conserved.) The tests check it both
//! as an identity and by integrating Z u̇² of the computed field over time at receivers, and
//! the total energy ∫(½ρu̇² + ½M(∂u/∂z)²)dz of the column over time.
//!
//! # Several interfaces
//!
//! [`Column::new`] traces rays: every ray reaching an interface splits into a reflected ray
//! (factor R_ab = (Z_a − Z_b)/(Z_a + Z_b), a the layer it comes from, b the other) and a
//! transmitted one (T_ab = 2Z_a/(Z_a + Z_b)), up to `max_interactions` interactions per ray
//! path (≤ [`Column::MAX_INTERACTIONS`]; at most 2^(n+1) − 1 rays). A ray of amplitude A that
//! left interface z_j (or z = 0 for the incident one) at delay d in layer k contributes
//! A X₀(t − d ∓ (z − z_j)/c_k) (− for down-going). The rays not traced leave an interface at
//! delays ≥ [`Column::truncation_delay`] = d_min, so the sum is **exact** (to rounding) for
//! t < d_min + support_start of X₀ ([`Column::exact_until`]); with one interface
//! ([`Column::two_media`], one interaction) it is exact at all times.
//!
//! # Example
//!
//! ```
//! use spm_analytic::{Column, Gaussian, Layer};
//! let top = Layer::new(1.0, 2.0).unwrap(); // ρ = 1, c = 2: Z = 2
//! let bottom = Layer::new(3.0, 2.0).unwrap(); // Z = 6: R = −1/2, T = 1/2
//! let col = Column::two_media(top, bottom, 10.0).unwrap();
//! let pulse = Gaussian::new(0.0, 0.2);
//! // at z = 4 the reflected pulse arrives at (2·10 − 4)/2 = 8
//! assert!((col.displacement(&pulse, 4.0, 8.0) + 0.5).abs() < 1e-15);
//! // at z = 14 the transmitted pulse arrives at 10/2 + 4/2 = 7
//! assert!((col.displacement(&pulse, 14.0, 7.0) - 0.5).abs() < 1e-15);
//! ```

use crate::source_time::SourceTime;
use crate::AnalyticError;

/// Wave type of [`Layer::from_lame`]: which speed the layer carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wave {
    /// Compressional, c = √((λ+2μ)/ρ), displacement u_z.
    P,
    /// Shear, c = √(μ/ρ), displacement u_x (or u_y).
    S,
}

/// One homogeneous layer: density ρ and the speed c of the wave type considered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer {
    rho: f64,
    c: f64,
}

impl Layer {
    /// Layer of density `rho` > 0 and speed `c` > 0 (both finite).
    pub fn new(rho: f64, c: f64) -> Result<Self, AnalyticError> {
        for (name, value) in [("rho", rho), ("c", c)] {
            if !value.is_finite() {
                return Err(AnalyticError::NonFinite { name, value });
            }
            if value <= 0.0 {
                return Err(AnalyticError::NonPositive { name, value });
            }
        }
        Ok(Self { rho, c })
    }

    /// Layer of Lamé constants λ, μ and density ρ for a P or S pulse; validated as
    /// [`crate::Stokes::new`] (finite, μ > 0, ρ > 0, λ + 2μ/3 > 0).
    pub fn from_lame(lambda: f64, mu: f64, rho: f64, wave: Wave) -> Result<Self, AnalyticError> {
        let m = crate::Stokes::new(lambda, mu, rho)?;
        let c = match wave {
            Wave::P => m.c_p(),
            Wave::S => m.c_s(),
        };
        Self::new(rho, c)
    }

    /// ρ.
    pub fn rho(&self) -> f64 {
        self.rho
    }
    /// c.
    pub fn c(&self) -> f64 {
        self.c
    }
    /// Impedance Z = ρc.
    pub fn impedance(&self) -> f64 {
        self.rho * self.c
    }
    /// Modulus M = ρc² (λ+2μ for P, μ for S): traction = M ∂u/∂z.
    pub fn modulus(&self) -> f64 {
        self.rho * self.c * self.c
    }
}

/// Displacement reflection coefficient R = (Z₁ − Z₂)/(Z₁ + Z₂) for a pulse in medium 1
/// (impedance `z1`) hitting medium 2 (`z2`).
pub fn reflection(z1: f64, z2: f64) -> f64 {
    (z1 - z2) / (z1 + z2)
}

/// Displacement transmission coefficient T = 2Z₁/(Z₁ + Z₂) = 1 + R.
pub fn transmission(z1: f64, z2: f64) -> f64 {
    2.0 * z1 / (z1 + z2)
}

/// A traced ray in one layer: amplitude · X₀(t − delay − dir·(z − z0)/c).
#[derive(Clone, Copy, Debug)]
struct Ray {
    amp: f64,
    delay: f64,
    z0: f64,
    /// +1 down-going, −1 up-going.
    dir: f64,
}

/// A column of layers with the rays of a normally incident plane pulse traced through it.
#[derive(Clone, Debug)]
pub struct Column {
    layers: Vec<Layer>,
    interfaces: Vec<f64>,
    /// Rays by layer.
    rays: Vec<Vec<Ray>>,
    truncation: f64,
}

impl Column {
    /// Largest `max_interactions` of [`Column::new`] (up to 2¹⁷ − 1 rays).
    pub const MAX_INTERACTIONS: usize = 16;

    /// Column of `layers` (top to bottom) separated by `interfaces` (depths, strictly
    /// increasing, one fewer than the layers), with every ray path traced through up to
    /// `max_interactions` interface interactions (reflections or transmissions).
    pub fn new(
        layers: &[Layer],
        interfaces: &[f64],
        max_interactions: usize,
    ) -> Result<Self, AnalyticError> {
        if layers.is_empty() || interfaces.len() + 1 != layers.len() {
            return Err(AnalyticError::InterfaceCount {
                layers: layers.len(),
                interfaces: interfaces.len(),
            });
        }
        for (index, z) in interfaces.iter().enumerate() {
            if !z.is_finite() || (index > 0 && *z <= interfaces[index - 1]) {
                return Err(AnalyticError::InterfacesNotIncreasing { index });
            }
        }
        if max_interactions > Self::MAX_INTERACTIONS {
            return Err(AnalyticError::TooManyInteractions {
                max: Self::MAX_INTERACTIONS,
                got: max_interactions,
            });
        }
        let mut col = Self {
            layers: layers.to_vec(),
            interfaces: interfaces.to_vec(),
            rays: vec![Vec::new(); layers.len()],
            truncation: f64::INFINITY,
        };
        col.trace(max_interactions);
        Ok(col)
    }

    /// Two half-spaces welded at z = `z_i` (one interface; exact at all times).
    pub fn two_media(upper: Layer, lower: Layer, z_i: f64) -> Result<Self, AnalyticError> {
        Self::new(&[upper, lower], &[z_i], 1)
    }

    fn trace(&mut self, max_interactions: usize) {
        let incident = Ray {
            amp: 1.0,
            delay: 0.0,
            z0: 0.0,
            dir: 1.0,
        };
        let mut stack = vec![(0usize, incident, 0usize)];
        let last = self.layers.len() - 1;
        while let Some((k, ray, n)) = stack.pop() {
            self.rays[k].push(ray);
            let down = ray.dir > 0.0;
            let (j, next) = match (down, k) {
                (true, k) if k == last => continue,
                (false, 0) => continue,
                (true, k) => (k, k + 1),
                (false, k) => (k - 1, k - 1),
            };
            let zj = self.interfaces[j];
            let arrival = ray.delay + ray.dir * (zj - ray.z0) / self.layers[k].c;
            if n == max_interactions {
                self.truncation = self.truncation.min(arrival);
                continue;
            }
            let (za, zb) = (self.layers[k].impedance(), self.layers[next].impedance());
            let r = ray.amp * reflection(za, zb);
            let t = ray.amp * transmission(za, zb);
            for (layer, amp, dir) in [(k, r, -ray.dir), (next, t, ray.dir)] {
                if amp != 0.0 {
                    let child = Ray {
                        amp,
                        delay: arrival,
                        z0: zj,
                        dir,
                    };
                    stack.push((layer, child, n + 1));
                }
            }
        }
    }

    /// The layers, top to bottom.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }
    /// The interface depths.
    pub fn interfaces(&self) -> &[f64] {
        &self.interfaces
    }
    /// Index of the layer holding depth z (an interface depth belongs to the layer below;
    /// u, u̇ and σ are continuous there).
    pub fn layer_at(&self, z: f64) -> usize {
        self.interfaces.partition_point(|&zi| zi <= z)
    }
    /// Number of rays traced.
    pub fn ray_count(&self) -> usize {
        self.rays.iter().map(Vec::len).sum()
    }
    /// Earliest delay at which an untraced ray leaves an interface (+∞ if every ray path was
    /// followed to the end, as for one interface).
    pub fn truncation_delay(&self) -> f64 {
        self.truncation
    }
    /// The ray sum is exact for t < this at every depth: truncation delay + support start.
    pub fn exact_until<S: SourceTime + ?Sized>(&self, src: &S) -> f64 {
        self.truncation + src.support_start()
    }

    /// Σ_rays amp · coef · X₀^{(order)}(t − delay − dir(z − z0)/c), coef = 1 or −dir/c.
    fn sum<S: SourceTime + ?Sized>(&self, src: &S, order: usize, z: f64, t: f64, dz: bool) -> f64 {
        if z.is_nan() || t.is_nan() {
            return f64::NAN;
        }
        let k = self.layer_at(z);
        let c = self.layers[k].c;
        self.rays[k]
            .iter()
            .map(|ray| {
                let coef = if dz { -ray.dir / c } else { 1.0 };
                ray.amp * coef * src.nth(order, t - ray.delay - ray.dir * (z - ray.z0) / c)
            })
            .sum()
    }

    /// Displacement u(z, t) along the polarisation.
    pub fn displacement<S: SourceTime + ?Sized>(&self, src: &S, z: f64, t: f64) -> f64 {
        self.sum(src, 0, z, t, false)
    }
    /// Particle velocity ∂u/∂t (X₀ replaced by Ẋ₀; exact).
    pub fn velocity<S: SourceTime + ?Sized>(&self, src: &S, z: f64, t: f64) -> f64 {
        self.sum(src, 1, z, t, false)
    }
    /// Strain ∂u/∂z (exact).
    pub fn strain<S: SourceTime + ?Sized>(&self, src: &S, z: f64, t: f64) -> f64 {
        self.sum(src, 1, z, t, true)
    }
    /// Traction σ = M ∂u/∂z on a horizontal plane (σ_zz for P, σ_xz for S).
    pub fn traction<S: SourceTime + ?Sized>(&self, src: &S, z: f64, t: f64) -> f64 {
        self.layers[self.layer_at(z)].modulus() * self.strain(src, z, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quad::gauss_legendre;
    use crate::source_time::{Gaussian, Ricker};

    fn layer(rho: f64, c: f64) -> Layer {
        Layer::new(rho, c).unwrap()
    }

    /// ∫_a^b f by composite 24-point Gauss–Legendre on `n` panels.
    fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let (x, w) = gauss_legendre(24);
        let h = (b - a) / n as f64;
        (0..n)
            .map(|p| {
                let lo = a + h * p as f64;
                x.iter()
                    .zip(&w)
                    .map(|(x, w)| 0.5 * h * w * f(lo + 0.5 * h * (x + 1.0)))
                    .sum::<f64>()
            })
            .sum()
    }

    #[test]
    fn validation() {
        assert!(matches!(
            Layer::new(0.0, 1.0),
            Err(AnalyticError::NonPositive { name: "rho", .. })
        ));
        assert!(matches!(
            Layer::new(1.0, f64::NAN),
            Err(AnalyticError::NonFinite { name: "c", .. })
        ));
        assert!(matches!(
            Layer::from_lame(-1.0, 1.0, 1.0, Wave::P),
            Err(AnalyticError::NonPositiveBulkModulus { .. })
        ));
        let p = Layer::from_lame(2.0, 1.0, 2.0, Wave::P).unwrap();
        let s = Layer::from_lame(2.0, 1.0, 2.0, Wave::S).unwrap();
        assert!((p.modulus() - 4.0).abs() < 1e-14 && (s.modulus() - 1.0).abs() < 1e-15);
        let l = layer(1.0, 1.0);
        assert!(matches!(
            Column::new(&[l, l], &[], 1),
            Err(AnalyticError::InterfaceCount {
                layers: 2,
                interfaces: 0
            })
        ));
        assert!(matches!(
            Column::new(&[l, l, l], &[1.0, 1.0], 1),
            Err(AnalyticError::InterfacesNotIncreasing { index: 1 })
        ));
        let e = Column::new(&[l, l], &[0.0], 17).unwrap_err();
        assert!(
            matches!(e, AnalyticError::TooManyInteractions { max: 16, got: 17 }),
            "{e}"
        );
        let c = Column::new(&[l, l, l], &[0.0, 1.0], 3).unwrap();
        assert_eq!(
            (
                c.layer_at(-1.0),
                c.layer_at(0.0),
                c.layer_at(0.5),
                c.layer_at(9.0)
            ),
            (0, 1, 1, 2)
        );
    }

    #[test]
    fn coefficients_energy_and_limits() {
        let mut worst: f64 = 0.0;
        for z1 in [0.1, 1.0, 3.7] {
            for z2 in [1e-3, 0.1, 0.5, 1.0, 2.0, 40.0] {
                let (r, t) = (reflection(z1, z2), transmission(z1, z2));
                assert!((1.0 + r - t).abs() < 1e-15); // continuity of u
                assert!((z1 * (1.0 - r) - z2 * t).abs() < 1e-15 * (z1 + z2)); // of σ
                worst = worst.max((r * r + z2 / z1 * t * t - 1.0).abs()); // energy flux
            }
        }
        println!("R² + (Z₂/Z₁)T² − 1: max {worst:.1e}");
        assert!(worst < 1e-15);
        assert_eq!((reflection(2.0, 2.0), transmission(2.0, 2.0)), (0.0, 1.0));
        // rigid (Z₂ → ∞): R → −1, T → 0; free (Z₂ → 0): R → 1, T → 2
        assert!((reflection(1.0, 1e12) + 1.0).abs() < 1e-11 && transmission(1.0, 1e12) < 1e-11);
        assert!((reflection(1.0, 1e-12) - 1.0).abs() < 1e-11);
        assert!((transmission(1.0, 1e-12) - 2.0).abs() < 1e-11);
        // the weighting Z₁R² + Z₂T²(Z₁/Z₂)² is not conserved
        let (z1, z2) = (1.0, 3.0);
        let (r, t) = (reflection(z1, z2), transmission(z1, z2));
        assert!((z1 * r * r + z2 * t * t * (z1 / z2).powi(2) - z1).abs() > 0.1);
    }

    #[test]
    fn single_interface_is_the_documented_field() {
        let (c1, c2, zi) = (2.0, 3.0, 5.0);
        let col = Column::two_media(layer(1.0, c1), layer(2.5, c2), zi).unwrap();
        let (r, t) = (reflection(2.0, 7.5), transmission(2.0, 7.5));
        let x = Ricker::new(1.0, 2.0);
        assert_eq!(
            (col.ray_count(), col.truncation_delay()),
            (3, f64::INFINITY)
        );
        for z in [-3.0, 0.0, 4.9, 5.0, 5.1, 12.0] {
            for k in 0..200 {
                let tt = 0.05 * k as f64;
                let exact = if z < zi {
                    x.value(tt - z / c1) + r * x.value(tt - (2.0 * zi - z) / c1)
                } else {
                    t * x.value(tt - zi / c1 - (z - zi) / c2)
                };
                assert!((col.displacement(&x, z, tt) - exact).abs() < 1e-15);
            }
        }
    }

    /// Worst |[u]| and |[σ]| across each interface of `col` (one-sided second-order
    /// differences for σ, step h), relative to the peaks of |u| and |σ| there.
    fn interface_jumps(col: &Column, src: &dyn SourceTime, times: &[f64], h: f64) -> (f64, f64) {
        let (mut ju, mut js): (f64, f64) = (0.0, 0.0);
        for (j, &zi) in col.interfaces().iter().enumerate() {
            let (above, below) = (col.layers()[j].modulus(), col.layers()[j + 1].modulus());
            let u = |z: f64, t: f64| col.displacement(src, z, t);
            let (mut pu, mut ps): (f64, f64) = (0.0, 0.0);
            let mut rows = Vec::new();
            for &t in times {
                // u(z_i⁻) from the layer above (evaluated an ulp above the interface)
                let zm = zi - zi.abs().max(1.0) * f64::EPSILON;
                let (um, up) = (u(zm, t), u(zi, t));
                let sm =
                    above * (3.0 * u(zm, t) - 4.0 * u(zm - h, t) + u(zm - 2.0 * h, t)) / (2.0 * h);
                let sp = below * (-3.0 * up + 4.0 * u(zi + h, t) - u(zi + 2.0 * h, t)) / (2.0 * h);
                pu = pu.max(um.abs());
                ps = ps.max(sm.abs());
                rows.push(((um - up).abs(), (sm - sp).abs()));
                // the exact traction agrees with the differences
                assert!((col.traction(src, zi, t) - sp).abs() <= 1e-6 * ps.max(1e-300) + 1e-300);
            }
            for (du, ds) in rows {
                ju = ju.max(du / pu);
                js = js.max(ds / ps);
            }
        }
        (ju, js)
    }

    #[test]
    fn welded_interfaces_are_continuous() {
        let g = Gaussian::new(0.0, 0.3);
        let two = Column::two_media(layer(1.0, 2.0), layer(3.0, 0.7), 4.0).unwrap();
        let three = Column::new(
            &[layer(1.0, 2.0), layer(3.0, 0.7), layer(0.5, 4.0)],
            &[4.0, 5.5],
            12,
        )
        .unwrap();
        let times: Vec<f64> = (0..120).map(|k| 0.1 * k as f64).collect();
        for (name, col) in [("two media", &two), ("three layers", &three)] {
            let h = 1e-4 * 0.7 * 0.3; // 1e-4 of the shortest pulse length c σ
            let (ju, js) = interface_jumps(col, &g, &times, h);
            println!("{name}: jump of u {ju:.1e}, of σ {js:.1e} (of their peaks; h = 1e-4 cσ)");
            assert!(ju < 1e-12 && js < 1e-6, "{name}: {ju:e} {js:e}");
        }
        assert!(three.exact_until(&g) > 12.0, "{}", three.exact_until(&g));
    }

    /// Total energy ∫ (½ρu̇² + ½M(∂u/∂z)²) dz over [za, zb] at time t.
    fn energy(col: &Column, src: &dyn SourceTime, t: f64, za: f64, zb: f64) -> f64 {
        let mut cuts = vec![za];
        cuts.extend(
            col.interfaces()
                .iter()
                .copied()
                .filter(|&z| z > za && z < zb),
        );
        cuts.push(zb);
        cuts.windows(2)
            .map(|w| {
                let l = col.layers()[col.layer_at(0.5 * (w[0] + w[1]))];
                let f = |z: f64| {
                    let (v, e) = (col.velocity(src, z, t), col.strain(src, z, t));
                    0.5 * l.rho() * v * v + 0.5 * l.modulus() * e * e
                };
                integrate(&f, w[0], w[1], 400)
            })
            .sum()
    }

    #[test]
    fn energy_is_conserved() {
        let sigma = 0.2;
        let g = Gaussian::new(0.0, sigma);
        let (l1, l2, l3) = (layer(1.0, 2.0), layer(3.0, 0.7), layer(0.5, 4.0));
        // incident energy: Z₀ ∫ Ẋ₀² dt = Z₀ · √(π/2)/σ for the Gaussian
        let e_inc = l1.impedance() * (0.5 * std::f64::consts::PI).sqrt() / sigma;
        let two = Column::two_media(l1, l2, 4.0).unwrap();
        let three = Column::new(&[l1, l2, l3], &[4.0, 5.5], 14).unwrap();
        for (name, col, times) in [
            ("two media", &two, [-1.0, 2.0, 4.0, 9.0]),
            ("three layers", &three, [-1.0, 2.2, 4.5, 7.0]),
        ] {
            let mut worst: f64 = 0.0;
            for t in times {
                assert!(t < col.exact_until(&g));
                let e = energy(col, &g, t, -2.0 * t.abs() - 20.0, 2.0 * t.abs() + 60.0);
                worst = worst.max((e - e_inc).abs() / e_inc);
            }
            println!("{name}: total energy vs incident, max relative error {worst:.1e}");
            assert!(worst < 1e-10, "{name}: {worst:e}");
        }
        // Flux at receivers, from the computed time series: Z₁∫u̇² of the incident pulse =
        // Z₁∫u̇² of the reflected + Z₂∫u̇² of the transmitted (pulses separated in time).
        let (z1, z2) = (l1.impedance(), l2.impedance());
        let v = |z: f64, t: f64| two.velocity(&g, z, t);
        // windows of ±10σ about the arrivals 0, 2·4/2 = 4 (at z = 0) and 4/2 + 2/0.7 (z = 6)
        let w = 10.0 * sigma;
        let inc = z1 * integrate(&|t| v(0.0, t).powi(2), -w, w, 200);
        let refl = z1 * integrate(&|t| v(0.0, t).powi(2), 4.0 - w, 4.0 + w, 200);
        let ta = 2.0 + 2.0 / 0.7;
        let tran = z2 * integrate(&|t| v(6.0, t).powi(2), ta - w, ta + w, 200);
        let r = reflection(z1, z2);
        assert!((refl / inc - r * r).abs() < 1e-13, "{}", refl / inc);
        let rel = ((refl + tran) / inc - 1.0).abs();
        println!("receiver fluxes: (Z₁∫u̇²_R + Z₂∫u̇²_T)/(Z₁∫u̇²_inc) − 1 = {rel:.1e}");
        assert!(rel < 1e-12);
    }

    #[test]
    fn limits_of_the_impedance_contrast() {
        let g = Gaussian::new(0.0, 0.25);
        // Z₂ = Z₁ with c₂ ≠ c₁: no reflection; the pulse is only re-timed
        let col = Column::two_media(layer(2.0, 1.5), layer(1.0, 3.0), 2.0).unwrap();
        for k in 0..100 {
            let t = 0.1 * k as f64;
            assert!((col.displacement(&g, 1.0, t) - g.value(t - 1.0 / 1.5)).abs() < 1e-16);
            let exact = g.value(t - 2.0 / 1.5 - 3.0 / 3.0);
            assert!((col.displacement(&g, 5.0, t) - exact).abs() < 1e-16);
        }
        // three identical layers are a homogeneous medium
        let l = layer(1.3, 2.1);
        let same = Column::new(&[l, l, l], &[1.0, 2.0], 8).unwrap();
        assert_eq!(same.ray_count(), 3);
        for k in 0..50 {
            let (z, t) = (-1.0 + 0.1 * k as f64, 0.07 * k as f64);
            assert!((same.displacement(&g, z, t) - g.value(t - z / 2.1)).abs() < 1e-16);
        }
        // nearly rigid lower medium: u(z_i) → 0, full reflection R → −1
        let rigid = Column::two_media(layer(1.0, 1.0), layer(1e9, 1e3), 2.0).unwrap();
        let peak = (0..200)
            .map(|k| rigid.displacement(&g, 2.0, 0.05 * k as f64).abs())
            .fold(0.0, f64::max);
        assert!(peak < 1e-11, "{peak:e}");
        let u = rigid.displacement(&g, 0.0, 4.0); // reflected pulse back at z = 0
        assert!((u + 1.0).abs() < 1e-11, "{u}");
        // nearly free lower medium: σ(z_i) → 0, u(z_i) → 2X₀, R → 1
        let free = Column::two_media(layer(1.0, 1.0), layer(1e-9, 1e-3), 2.0).unwrap();
        assert!((free.displacement(&g, 2.0, 2.0) - 2.0).abs() < 1e-11);
        assert!((free.displacement(&g, 0.0, 4.0) - 1.0).abs() < 1e-11);
    }

    #[test]
    fn velocity_and_strain_are_derivatives() {
        let g = Ricker::new(0.0, 1.0);
        let col = Column::new(
            &[layer(1.0, 2.0), layer(3.0, 0.7), layer(0.5, 4.0)],
            &[4.0, 5.5],
            10,
        )
        .unwrap();
        let h = 1e-5;
        let (mut ev, mut es, mut pv, mut ps): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
        for z in [-2.0, 3.0, 4.7, 7.0] {
            for k in 0..100 {
                let t = 0.1 * k as f64;
                let u = |z: f64, t: f64| col.displacement(&g, z, t);
                let dv = (u(z, t + h) - u(z, t - h)) / (2.0 * h);
                let ds = (u(z + h, t) - u(z - h, t)) / (2.0 * h);
                let (v, s) = (col.velocity(&g, z, t), col.strain(&g, z, t));
                (pv, ps) = (pv.max(v.abs()), ps.max(s.abs()));
                ev = ev.max((dv - v).abs());
                es = es.max((ds - s).abs());
            }
        }
        let (ev, es) = (ev / pv, es / ps);
        println!("velocity, strain vs centred differences (h = 1e-5): {ev:.1e}, {es:.1e} of peak");
        assert!(ev < 1e-8 && es < 1e-8);
    }

    #[test]
    fn truncation_bounds_the_exact_times() {
        let g = Gaussian::new(0.0, 0.1);
        let layers = [
            layer(1.0, 2.0),
            layer(3.0, 0.7),
            layer(0.5, 4.0),
            layer(2.0, 1.0),
        ];
        let zs = [1.0, 1.6, 3.0];
        let few = Column::new(&layers, &zs, 4).unwrap();
        let many = Column::new(&layers, &zs, 14).unwrap();
        let until = few.exact_until(&g);
        assert!(until.is_finite() && many.exact_until(&g) > until);
        let mut late: f64 = 0.0;
        for z in [-1.0, 0.5, 1.3, 2.0, 4.0] {
            for k in 0..400 {
                let t = 0.025 * k as f64;
                let d = (few.displacement(&g, z, t) - many.displacement(&g, z, t)).abs();
                if t < until {
                    assert!(d < 1e-15, "z = {z}, t = {t}: {d:e}");
                } else {
                    late = late.max(d);
                }
            }
        }
        assert!(late > 1e-5, "{late}"); // the neglected rays do arrive later
    }
}
