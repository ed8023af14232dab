//! Scan of the θ-quadrature error near Rayleigh/S/P tangency times (c_x t = edge distance).
use spm_analytic::{LambHalfSpace, RectPatch};

fn main() {
    let p = RectPatch::paper();
    let recs = [[3.5, 3.5], [5.0, 3.5], [6.0, 3.5], [3.7, 3.6]];
    for order in [12usize, 20, 32] {
        let m = LambHalfSpace::new(1.0, 1.0, 1.0)
            .unwrap()
            .with_theta_order(order);
        let rf = LambHalfSpace::new(1.0, 1.0, 1.0)
            .unwrap()
            .with_theta_order(200);
        let mut worst = (0.0f64, 0.0, [0.0; 2], "");
        for rec in recs {
            let scale = m.patch_static_uz(&p, rec);
            let dx = [
                (rec[0] - 3.0f64).abs(),
                (rec[0] - 4.0f64).abs(),
                (rec[1] - 3.0f64).abs(),
                (rec[1] - 4.0f64).abs(),
            ];
            for &d in &dx {
                if d == 0.0 {
                    continue;
                }
                for (name, c) in [("R", m.c_r()), ("S", m.c_s()), ("P", m.c_p())] {
                    let t0 = d / c;
                    for k in -40..400 {
                        let e = if k < 0 {
                            -(10f64).powf(-2.0 - 8.0 * (-k) as f64 / 40.0)
                        } else {
                            (10f64).powf(-10.0 + 9.0 * k as f64 / 400.0)
                        };
                        let t = t0 * (1.0 + e);
                        let a = m.patch_step_uz(&p, rec, t);
                        let b = rf.patch_step_uz(&p, rec, t);
                        let ar = m.patch_ramp_uz(&p, rec, t);
                        let br = rf.patch_ramp_uz(&p, rec, t);
                        let err = ((a - b).abs() / scale).max((ar - br).abs() / (scale * t));
                        if err > worst.0 {
                            worst = (err, t, rec, name);
                        }
                    }
                }
            }
        }
        println!(
            "order {order}: worst {:.2e} at t={} rec={:?} ({} tangency)",
            worst.0, worst.1, worst.2, worst.3
        );
    }
}
