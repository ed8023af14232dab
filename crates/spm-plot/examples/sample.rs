//! Renders a sample figure: `cargo run --release -p spm-plot --example sample -- out.png`
use spm_plot::{Color, Figure, Marker, Panel, Series};

fn main() -> Result<(), spm_plot::PlotError> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/spm-plot-sample.png".into());
    let t: Vec<f64> = (0..600).map(|i| i as f64 * 2e-4).collect();
    let wave = |t: f64, t0: f64, f: f64| {
        let a = (std::f64::consts::PI * f * (t - t0)).powi(2);
        (1.0 - 2.0 * a) * (-a).exp() * 1e-6
    };
    let mut fig = Figure::grid(3, 2, 640, 300).title("spm-plot sample figure");
    let ana: Vec<f64> = t.iter().map(|&t| wave(t, 0.04, 60.0)).collect();
    let num: Vec<f64> = t.iter().map(|&t| wave(t, 0.0405, 58.0) * 0.97).collect();
    fig.add_panel(
        Panel::new()
            .title("receiver 1 (r = 200 m)")
            .x_label("time t [s]")
            .y_label("v_{x} [m/s]")
            .plot(Series::line("numerical", &t, &num))
            .plot(
                Series::line("analytic", &t, &ana)
                    .color(Color::BLACK)
                    .dashed()
                    .width(1.5),
            )
            .plot(Series::vline(0.04).dotted()),
    );
    // eigenvalue scatter
    let mut re = Vec::new();
    let mut im = Vec::new();
    for k in 0..4000 {
        let th = k as f64 * 0.0137;
        let rr = 1.0 - 0.3 * ((k as f64) / 4000.0).powi(2);
        re.push(-0.02 * (k % 17) as f64 * rr);
        im.push(rr * 3000.0 * th.sin());
    }
    fig.add_panel(
        Panel::new()
            .title("spectrum of M^{-1}K")
            .x_label("Re λ")
            .y_label("Im λ")
            .plot(
                Series::points("eigenvalues", &re, &im)
                    .marker_size(4.0)
                    .alpha(0.6),
            )
            .plot(Series::hline(0.0)),
    );
    // Pareto
    let tm = [0.5, 1.2, 3.0, 7.5, 20.0, 55.0, 140.0];
    let er = [3e-2, 1.1e-2, 4e-3, 1.2e-3, 5e-4, 1.5e-4, 6e-5];
    let tm2 = [0.8, 2.0, 4.0, 12.0, 30.0, 90.0];
    let er2 = [5e-2, 2.5e-2, 8e-3, 4e-3, 1e-3, 6e-4];
    fig.add_panel(
        Panel::new()
            .title("Pareto: error vs cost")
            .x_label("wall time [s]")
            .y_label("L_{2} error")
            .log_x()
            .log_y()
            .plot(Series::line("front", &tm, &er).marker(Marker::Circle))
            .plot(Series::points("dominated", &tm2, &er2).marker(Marker::Square)),
    );
    // dispersion
    let ppw: Vec<f64> = (0..40).map(|i| 3.0 * 1.08f64.powi(i)).collect();
    let e1: Vec<f64> = ppw.iter().map(|p| 0.8 * p.powi(-2)).collect();
    let e2: Vec<f64> = ppw.iter().map(|p| 0.5 * p.powi(-4)).collect();
    fig.add_panel(
        Panel::new()
            .title("dispersion")
            .x_label("points per wavelength")
            .y_label("|c_{h}/c - 1|")
            .log_x()
            .log_y()
            .plot(Series::line("order 2", &ppw, &e1))
            .plot(
                Series::line("order 4", &ppw, &e2)
                    .marker(Marker::Diamond)
                    .marker_size(6.0),
            ),
    );
    // robustness: NaN gap, markers, linear small values
    let x: Vec<f64> = (0..50).map(|i| i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|&x| {
            if (20.0..25.0).contains(&x) {
                f64::NAN
            } else {
                (x * 0.2).cos() * 0.013 + 0.004
            }
        })
        .collect();
    fig.add_panel(
        Panel::new()
            .title("NaN gap + markers")
            .x_label("sample")
            .plot(Series::line("cos", &x, &y).marker(Marker::Cross))
            .plot(
                Series::points("tri", &x[..10], &y[..10])
                    .marker(Marker::Triangle)
                    .color(Color::PURPLE),
            )
            .plot(Series::hline(0.0).label("zero")),
    );
    fig.add_panel(
        Panel::new()
            .title("big numbers")
            .x_label("x")
            .y_label("y")
            .plot(Series::line(
                "quadratic",
                &x,
                &x.iter().map(|v| 3e5 * v * v).collect::<Vec<_>>(),
            ))
            .plot(
                Series::line(
                    "linear",
                    &x,
                    &x.iter().map(|v| 1.5e7 * v).collect::<Vec<_>>(),
                )
                .dotted(),
            ),
    );
    fig.write_png(&out)?;
    println!("wrote {out}");
    Ok(())
}
