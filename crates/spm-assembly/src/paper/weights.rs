//! Statistical volumes V (eqs. 4, 24, 25), statistical areas A (eqs. 20, 26, 27) and the
//! kernel modification α (eqs. 28, 29).

use super::geometry_factor::{area_fraction, volume_fraction};
use crate::discretization::Discretization;
use crate::rows::map_rows;
use crate::weights::Weights;
use spm_core::Par;
use spm_scene::spec::{Shepard, VolumeFactor};

impl Weights {
    /// Computes V, A and α (each row independently; `par` does not change the result).
    pub fn compute(d: &Discretization, par: Par) -> Self {
        Self::compute_with_images(d, None, par)
    }

    /// As [`Weights::compute`], where particle g is a mirror image of `source[g]` (symmetry
    /// planes): every weight of an image is its source's, taken before α is formed (α_a sums
    /// W_ab V_b over images b too).
    #[allow(non_snake_case)]
    pub fn compute_with_images(d: &Discretization, source: Option<&[u32]>, par: Par) -> Self {
        let p = d.particles;
        let h = d.h;
        let R = d.support_radius();
        let W = |a: usize, b: usize| d.kernel.value(&(p.positions[a] - p.positions[b]), h);
        let n = p.len();
        let s = h / d.kernel.plane_integral_times_h();

        let kernel_sum = map_rows(n, par, |a| {
            d.neighbors
                .of(a)
                .iter()
                .map(|&b| W(a, b as usize))
                .sum::<f64>()
        });
        let fv = map_rows(n, par, |a| {
            let x = &p.positions[a];
            let applies = match d.formulation.volume_factor {
                VolumeFactor::Boundary => p.boundary_index[a].is_some(),
                VolumeFactor::All => p.domain.distance_to_boundary(x) < R,
                VolumeFactor::None => false,
            };
            if applies {
                volume_fraction(x, R, &p.domain)
            } else {
                1.0
            }
        });
        let mut kernel_sum = kernel_sum;
        let mut fv = fv;
        let image_of = |v: &mut Vec<f64>| {
            if let Some(src) = source {
                for g in 0..n {
                    let s = src[g] as usize;
                    if s != g {
                        v[g] = v[s];
                    }
                }
            }
        };
        image_of(&mut kernel_sum);
        image_of(&mut fv);
        let volume: Vec<f64> = (0..n).map(|a| fv[a] / kernel_sum[a]).collect();
        let fa_area = map_rows(n, par, |a| {
            if p.boundary_index[a].is_none() {
                return (0.0, 0.0);
            }
            let fa = area_fraction(&p.positions[a], R, &p.domain);
            let bsum: f64 = d
                .neighbors
                .of(a)
                .iter()
                .filter(|&&b| p.boundary_index[b as usize].is_some())
                .map(|&b| W(a, b as usize))
                .sum();
            (fa, fa / (s * bsum))
        });
        let alpha = map_rows(n, par, |a| {
            let applies = match d.formulation.shepard {
                Shepard::Boundary => p.boundary_index[a].is_some(),
                Shepard::All => true,
                Shepard::None => false,
            };
            if applies {
                1.0 / d
                    .neighbors
                    .of(a)
                    .iter()
                    .map(|&b| W(a, b as usize) * volume[b as usize])
                    .sum::<f64>()
            } else {
                1.0
            }
        });
        let (mut fa, mut area): (Vec<f64>, Vec<f64>) = fa_area.into_iter().unzip();
        let mut alpha = alpha;
        image_of(&mut fa);
        image_of(&mut area);
        image_of(&mut alpha);
        Self {
            kernel_sum,
            fv,
            volume,
            fa,
            area,
            alpha,
            s,
        }
    }
}
