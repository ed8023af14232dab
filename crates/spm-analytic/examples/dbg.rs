use spm_analytic::{LambHalfSpace, RectPatch};
fn main() {
    let p = RectPatch::paper();
    let rec = [6.0, 3.5];
    let t: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(3.262990801115174);
    for order in [8usize, 12, 20, 32, 64, 200] {
        let m = LambHalfSpace::new(1.0, 1.0, 1.0)
            .unwrap()
            .with_theta_order(order);
        println!(
            "{order}: S={:.17e} R={:.17e}",
            m.patch_step_uz(&p, rec, t),
            m.patch_ramp_uz(&p, rec, t)
        );
    }
}
