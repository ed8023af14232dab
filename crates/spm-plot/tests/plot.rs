use spm_plot::ticks::{format_compact, linear_labels, linear_ticks, log_ticks};
use spm_plot::{Color, Figure, Image, LegendPos, Marker, Panel, PlotError, Series};

fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn is_red(p: [u8; 3]) -> bool {
    p[0] > 150 && p[1] < 110 && p[2] < 110
}

/// Any pixel with a clearly non-grey colour.
fn is_colored(p: [u8; 3]) -> bool {
    let mx = p.iter().max().unwrap();
    let mn = p.iter().min().unwrap();
    mx - mn > 40
}

fn count(img: &Image, f: impl Fn(u32, u32, [u8; 3]) -> bool) -> usize {
    let mut n = 0;
    for y in 0..img.height {
        for x in 0..img.width {
            if f(x, y, img.pixel(x, y)) {
                n += 1;
            }
        }
    }
    n
}

fn sample_figure() -> Figure {
    let t: Vec<f64> = (0..500).map(|i| i as f64 * 1e-3).collect();
    let v: Vec<f64> = t.iter().map(|t| (40.0 * t).sin() * 1e-6).collect();
    let w: Vec<f64> = t.iter().map(|t| (40.0 * t + 0.1).sin() * 1e-6).collect();
    let mut fig = Figure::grid(2, 2, 400, 260).title("determinism");
    fig.add_panel(
        Panel::new()
            .title("receiver")
            .x_label("t [s]")
            .y_label("v [m/s]")
            .plot(Series::line("num", &t, &v))
            .plot(Series::line("ana", &t, &w).dashed().color(Color::BLACK))
            .plot(Series::hline(0.0)),
    );
    let xs: Vec<f64> = (0..3000).map(|i| -(i % 37) as f64 * 0.01).collect();
    let ys: Vec<f64> = (0..3000).map(|i| (i as f64 * 0.7).sin() * 100.0).collect();
    fig.add_panel(Panel::new().plot(Series::points("eig", &xs, &ys).marker_size(3.0).alpha(0.5)));
    fig.add_panel(Panel::new().log_x().log_y().plot(
        Series::line("front", &[1.0, 10.0, 100.0], &[1e-1, 1e-3, 1e-4]).marker(Marker::Square),
    ));
    fig.add_panel(
        Panel::new().log_x().plot(
            Series::line("disp", &[3.0, 5.0, 10.0, 20.0], &[0.1, 0.03, 0.01, 0.002]).dotted(),
        ),
    );
    fig
}

#[test]
fn png_decodes_with_requested_size_and_is_deterministic() {
    let fig = Figure::new(320, 200).with_panel(Panel::new().plot(Series::line(
        "a",
        &[0.0, 1.0],
        &[0.0, 1.0],
    )));
    let bytes = fig.to_png_bytes().unwrap();
    let (w, h, data) = decode(&bytes);
    assert_eq!((w, h), (320, 200));
    assert_eq!(data, fig.render().unwrap().data);

    let a = sample_figure().to_png_bytes().unwrap();
    let b = sample_figure().to_png_bytes().unwrap();
    assert_eq!(a, b, "two renders of the same figure differ");
    let (w, h, _) = decode(&a);
    assert_eq!(sample_figure().size(), (w, h));
    assert_eq!(w, 800);
    assert!(h > 520, "title band is added to a grid figure");
}

#[test]
fn write_png_is_atomic_and_reports_errors() {
    let dir = std::env::temp_dir().join(format!("spm-plot-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("fig.png");
    let fig = sample_figure();
    fig.write_png(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes, fig.to_png_bytes().unwrap());
    // no temporary file left behind
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    // a failing render writes nothing
    let bad = Figure::new(100, 100).with_panel(Panel::new().plot(Series::line(
        "bad",
        &[1.0, 2.0],
        &[1.0],
    )));
    let bad_path = dir.join("bad.png");
    assert!(matches!(
        bad.write_png(&bad_path),
        Err(PlotError::LengthMismatch { .. })
    ));
    assert!(!bad_path.exists());
    // a missing directory is an I/O error
    assert!(matches!(
        fig.write_png(dir.join("no/such/dir/x.png")),
        Err(PlotError::Io(_))
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn red_diagonal_stays_in_plot_area() {
    let fig = Figure::new(400, 300).with_panel(
        Panel::new()
            .legend(false)
            .plot(Series::line("", &[0.0, 1.0], &[0.0, 1.0]).color(Color::rgb(230, 0, 0))),
    );
    let img = fig.render().unwrap();
    let lay = &fig.layout().unwrap()[0];
    let rect = lay.plot;
    assert!(rect.width > 200 && rect.height > 150, "{rect:?}");
    // nothing red outside the plot area
    let outside = count(&img, |x, y, p| !rect.contains(x, y) && is_colored(p));
    assert_eq!(outside, 0);
    // red pixels along the diagonal, all of them close to it
    for k in 0..=20 {
        let t = k as f64 / 20.0;
        let (px, py) = lay.to_pixel(t, t).unwrap();
        let (px, py) = (px.floor() as u32, py.floor() as u32);
        let near = (px.saturating_sub(1)..=px + 1)
            .flat_map(|x| (py.saturating_sub(1)..=py + 1).map(move |y| (x, y)))
            .any(|(x, y)| rect.contains(x, y) && is_red(img.pixel(x, y)));
        assert!(
            near,
            "no red pixel near data point ({t}, {t}) at ({px}, {py})"
        );
    }
    let (ax, ay) = lay.to_pixel(0.0, 0.0).unwrap();
    let (bx, by) = lay.to_pixel(1.0, 1.0).unwrap();
    let far = count(&img, |x, y, p| {
        if !is_red(p) {
            return false;
        }
        // distance from the pixel centre to the line through a and b
        let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
        let (dx, dy) = (bx - ax, by - ay);
        ((cx - ax) * dy - (cy - ay) * dx).abs() / (dx * dx + dy * dy).sqrt() > 2.5
    });
    assert_eq!(far, 0);
    let n_red = count(&img, |_, _, p| is_red(p));
    assert!(n_red > 200, "only {n_red} red pixels");
}

#[test]
fn auto_range_has_margins_and_constant_data_is_padded() {
    let fig = Figure::new(300, 200)
        .with_panel(Panel::new().plot(Series::line("c", &[0.0, 1.0, 2.0], &[5.0, 5.0, 5.0])))
        .with_panel(Panel::new().plot(Series::points("one", &[3.0], &[-2.0])))
        .with_panel(Panel::new().plot(Series::line("z", &[1.0, 1.0], &[0.0, 0.0])));
    let lay = fig.layout().unwrap();
    let (x0, x1) = lay[0].x_range;
    assert!(x0 < 0.0 && x1 > 2.0 && x1 < 2.2);
    let (y0, y1) = lay[0].y_range;
    assert!(y0 < 5.0 && y1 > 5.0 && y1 - y0 < 2.0, "{y0} {y1}");
    let (a, b) = lay[1].x_range;
    assert!(a < 3.0 && b > 3.0);
    let (a, b) = lay[2].y_range;
    assert!(a < 0.0 && b > 0.0);
    fig.to_png_bytes().unwrap();
    // the single point is drawn
    let img = Figure::new(300, 200)
        .with_panel(Panel::new().plot(Series::points("one", &[3.0], &[-2.0]).color(Color::RED)))
        .render()
        .unwrap();
    assert!(count(&img, |_, _, p| is_red(p)) > 10);
}

#[test]
fn nan_samples_break_the_line() {
    let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
    let ys = [0.0, 0.0, f64::NAN, f64::INFINITY, 0.0, 0.0];
    let fig = Figure::new(400, 300).with_panel(
        Panel::new()
            .legend(false)
            .x_range(0.0, 5.0)
            .y_range(-1.0, 1.0)
            .plot(Series::line("", &xs, &ys).color(Color::RED)),
    );
    let img = fig.render().unwrap();
    let lay = &fig.layout().unwrap()[0];
    let red_near = |x: f64| {
        let (px, py) = lay.to_pixel(x, 0.0).unwrap();
        (py as u32 - 2..=py as u32 + 2).any(|y| is_red(img.pixel(px as u32, y)))
    };
    assert!(red_near(0.5));
    assert!(red_near(4.5));
    assert!(!red_near(2.5), "line drawn across the NaN gap");
    assert!(!red_near(1.7));
    assert!(!red_near(3.3));
    // x NaN too, and all-NaN series
    let fig = Figure::new(300, 200)
        .with_panel(Panel::new().plot(Series::line(
            "a",
            &[f64::NAN, 1.0, 2.0],
            &[1.0, f64::NAN, 3.0],
        )))
        .with_panel(Panel::new().plot(Series::points("b", &[f64::NAN], &[f64::NAN])));
    fig.to_png_bytes().unwrap();
    assert_eq!(fig.layout().unwrap()[1].x_range, (0.0, 1.0));
}

#[test]
fn empty_series_and_empty_figure() {
    let fig = Figure::new(300, 200).with_panel(Panel::new().title("empty").plot(Series::line(
        "nothing",
        &[],
        &[],
    )));
    let (w, h, _) = decode(&fig.to_png_bytes().unwrap());
    assert_eq!((w, h), (300, 200));
    let (w, h, data) = decode(&Figure::new(50, 40).to_png_bytes().unwrap());
    assert_eq!((w, h), (50, 40));
    assert!(data.iter().all(|&b| b == 255));
    assert!(matches!(
        Figure::new(0, 10).to_png_bytes(),
        Err(PlotError::InvalidSize { .. })
    ));
}

#[test]
fn log_axes_skip_non_positive_values() {
    let xs = [-1.0, 0.0, 1.0, 10.0, 100.0];
    let ys = [1.0, 1.0, 1e-3, 0.0, 1e-1];
    let fig = Figure::new(400, 300).with_panel(
        Panel::new()
            .log_x()
            .log_y()
            .plot(Series::line("l", &xs, &ys).color(Color::RED)),
    );
    let lay = &fig.layout().unwrap()[0];
    // only (1, 1e-3) and (100, 1e-1) are valid: the range is built from them
    assert!(
        lay.x_range.0 > 0.5 && lay.x_range.0 < 1.0,
        "{:?}",
        lay.x_range
    );
    assert!(lay.x_range.1 > 100.0 && lay.x_range.1 < 200.0);
    assert!(lay.y_range.0 > 5e-4 && lay.y_range.0 < 1e-3);
    let img = fig.render().unwrap();
    // both valid samples are isolated (neighbours invalid): drawn as dots
    let (px, py) = lay.to_pixel(1.0, 1e-3).unwrap();
    assert!(is_red(img.pixel(px as u32, py as u32)));
    // explicit non-positive log range is an error
    let bad = Figure::new(100, 100).with_panel(Panel::new().log_y().y_range(0.0, 1.0));
    assert!(matches!(
        bad.render(),
        Err(PlotError::InvalidRange { axis: 'y', .. })
    ));
    let bad = Figure::new(100, 100).with_panel(Panel::new().x_range(2.0, 1.0));
    assert!(matches!(
        bad.render(),
        Err(PlotError::InvalidRange { axis: 'x', .. })
    ));
    // all non-positive on a log axis: default range, still renders
    let fig = Figure::new(200, 150).with_panel(Panel::new().log_y().plot(Series::line(
        "n",
        &[1.0, 2.0],
        &[-1.0, 0.0],
    )));
    fig.to_png_bytes().unwrap();
}

#[test]
fn mismatched_lengths_are_an_error() {
    let fig = Figure::new(200, 100)
        .with_panel(Panel::new())
        .with_panel(Panel::new().plot(Series::points("p", &[1.0, 2.0, 3.0], &[1.0, 2.0])));
    match fig.to_png_bytes() {
        Err(PlotError::LengthMismatch {
            panel,
            series,
            x_len,
            y_len,
        }) => {
            assert_eq!((panel, series.as_str(), x_len, y_len), (1, "p", 3, 2));
        }
        other => panic!("expected LengthMismatch, got {other:?}"),
    }
    assert!(fig.render().is_err());
    assert!(fig.layout().is_err());
}

#[test]
fn huge_values_do_not_break_rendering() {
    let xs = [0.0, 1.0, 2.0, 3.0];
    let ys = [1e300, -1e300, f64::MAX, -f64::MAX];
    let fig = Figure::new(300, 200)
        .with_panel(Panel::new().plot(Series::line("big", &xs, &ys)))
        .with_panel(
            Panel::new()
                .y_range(-1.0, 1.0)
                .plot(Series::line("clipped", &xs, &ys).marker(Marker::Circle)),
        )
        .with_panel(Panel::new().plot(Series::line(
            "tiny",
            &[1e-300, 2e-300],
            &[1.0, 1.0 + 1e-15],
        )));
    fig.to_png_bytes().unwrap();
    let lay = fig.layout().unwrap();
    assert!(lay[0].y_range.0.is_finite() && lay[0].y_range.1.is_finite());
}

#[test]
fn legend_avoids_data() {
    // data fill the top-right corner: the legend must move elsewhere
    let xs: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
    let ys: Vec<f64> = xs.iter().map(|x| x * x).collect();
    let fig = Figure::new(400, 300)
        .with_panel(Panel::new().plot(Series::line("x²", &xs, &ys).color(Color::RED).width(3.0)));
    let img = fig.render().unwrap();
    let r = fig.layout().unwrap()[0].plot;
    // the legend box is light grey outlined white; check that the curve near (1, 1) is intact
    let lay = &fig.layout().unwrap()[0];
    let (px, py) = lay.to_pixel(0.97, 0.97 * 0.97).unwrap();
    assert!(is_red(img.pixel(px as u32, py as u32)));
    // and the legend swatch exists somewhere in the plot area (red pixels far from the curve)
    let off_curve = count(&img, |x, y, p| {
        if !r.contains(x, y) || !is_red(p) {
            return false;
        }
        let fx = (x as f64 + 0.5 - r.x as f64) / r.width as f64;
        let fy = 1.0 - (y as f64 + 0.5 - r.y as f64) / r.height as f64;
        // data coords
        let dx = lay.x_range.0 + fx * (lay.x_range.1 - lay.x_range.0);
        let dy = lay.y_range.0 + fy * (lay.y_range.1 - lay.y_range.0);
        (dy - dx * dx).abs() > 0.1
    });
    assert!(off_curve > 20, "legend swatch not found");
    // explicit positions are honoured
    let fig2 = Figure::new(400, 300).with_panel(
        Panel::new()
            .legend_pos(LegendPos::TopRight)
            .plot(Series::line("x²", &xs, &ys).color(Color::RED)),
    );
    assert_ne!(fig2.render().unwrap(), fig.render().unwrap());
}

#[test]
fn palette_and_markers() {
    let fig = Figure::new(300, 200).with_panel(
        Panel::new()
            .legend(false)
            .plot(Series::line("a", &[0.0, 1.0], &[0.0, 0.0]))
            .plot(Series::hline(0.5))
            .plot(Series::line("b", &[0.0, 1.0], &[1.0, 1.0])),
    );
    let img = fig.render().unwrap();
    let has = |c: Color| count(&img, |_, _, p| p == [c.r, c.g, c.b]) > 20;
    assert!(has(Color::palette(0)));
    assert!(
        has(Color::palette(1)),
        "the reference line must not consume a palette colour"
    );
    for m in [
        Marker::Circle,
        Marker::Square,
        Marker::Diamond,
        Marker::Triangle,
        Marker::Cross,
        Marker::Plus,
    ] {
        let f = Figure::new(200, 150).with_panel(
            Panel::new().plot(
                Series::points("m", &[0.0, 1.0], &[0.0, 1.0])
                    .marker(m)
                    .color(Color::RED),
            ),
        );
        let img = f.render().unwrap();
        assert!(count(&img, |_, _, p| is_red(p)) > 10, "{m:?}");
    }
}

// ---------------------------------------------------------------------------
// ticks
// ---------------------------------------------------------------------------

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300))
}

#[test]
fn linear_ticks_are_nice() {
    assert_eq!(
        linear_ticks(0.0, 7.0, 8),
        vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    );
    assert_eq!(linear_ticks(0.0, 7.0, 5), vec![0.0, 2.0, 4.0, 6.0]);
    assert_eq!(linear_ticks(0.0, 7.0, 2), vec![0.0, 5.0]);
    // exact decimals, no 0.30000000000000004
    assert_eq!(
        linear_ticks(-0.013, 0.021, 8),
        vec![-0.01, -0.005, 0.0, 0.005, 0.01, 0.015, 0.02]
    );
    assert_eq!(linear_ticks(-0.013, 0.021, 5), vec![-0.01, 0.0, 0.01, 0.02]);
    assert_eq!(
        linear_ticks(0.0, 1.0, 11),
        vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    );
    assert!(close(&linear_ticks(2.5e4, 1.1e5, 5), &[4e4, 6e4, 8e4, 1e5]));
    assert_eq!(linear_ticks(3.0, 3.0, 5), vec![3.0]);
    assert!(linear_ticks(f64::NAN, 1.0, 5).is_empty());
    // huge ranges
    let t = linear_ticks(-f64::MAX, f64::MAX, 5);
    assert!(!t.is_empty() && t.iter().all(|v| v.is_finite()));
}

#[test]
fn log_ticks_are_decades() {
    assert!(close(
        &log_ticks(1e-3, 1e2, 8),
        &[1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0]
    ));
    // too many decades: every other one, aligned on 10^0
    assert!(close(&log_ticks(1e-3, 1e2, 4), &[1e-2, 1.0, 100.0]));
    assert!(close(
        &log_ticks(1e-12, 1e0, 5),
        &[1e-12, 1e-9, 1e-6, 1e-3, 1.0]
    ));
    // narrow range: 1-2-5 multiples
    assert!(close(&log_ticks(3.0, 60.0, 8), &[5.0, 10.0, 20.0, 50.0]));
    assert!(close(
        &log_ticks(2.0, 8.0, 10),
        &[2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    ));
    assert!(log_ticks(-1.0, 10.0, 5).is_empty());
}

#[test]
fn labels_are_compact() {
    assert_eq!(format_compact(0.5), "0.5");
    assert_eq!(format_compact(1e-3), "1e-3");
    assert_eq!(format_compact(2.5e4), "2.5e4");
    assert_eq!(format_compact(100.0), "100");
    assert_eq!(format_compact(-0.013), "-0.013");
    assert_eq!(format_compact(0.0), "0");
    let (l, m) = linear_labels(&[0.0, 0.5, 1.0]);
    assert_eq!(
        (l, m),
        (vec!["0.0".to_string(), "0.5".into(), "1.0".into()], None)
    );
    let (l, m) = linear_labels(&linear_ticks(-0.013, 0.021, 5));
    assert_eq!(
        (l, m),
        (
            vec![
                "-0.01".to_string(),
                "0.00".into(),
                "0.01".into(),
                "0.02".into()
            ],
            None
        )
    );
    let (l, m) = linear_labels(&[-1e-6, -5e-7, 0.0, 5e-7, 1e-6]);
    assert_eq!(
        (l, m),
        (
            vec![
                "-1.0".to_string(),
                "-0.5".into(),
                "0.0".into(),
                "0.5".into(),
                "1.0".into()
            ],
            Some(-6)
        )
    );
    let (l, m) = linear_labels(&[0.0, 2.5e5, 5e5]);
    assert_eq!(
        (l, m),
        (vec!["0.0".to_string(), "2.5".into(), "5.0".into()], Some(5))
    );
    let (l, _) = linear_labels(&linear_ticks(-0.3, 0.0, 4));
    assert_eq!(
        l,
        vec![
            "-0.3".to_string(),
            "-0.2".into(),
            "-0.1".into(),
            "0.0".into()
        ]
    );
}

#[test]
fn many_points_render_quickly() {
    let n = 200_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
    let v: Vec<f64> = t.iter().map(|t| (300.0 * t).sin()).collect();
    let re: Vec<f64> = (0..50_000u64)
        .map(|i| -(((i * 7919) % 1000) as f64))
        .collect();
    let im: Vec<f64> = (0..50_000u64)
        .map(|i| ((i * 104729) % 2001) as f64 - 1000.0)
        .collect();
    let fig = Figure::grid(1, 2, 500, 300)
        .with_panel(Panel::new().plot(Series::line("long", &t, &v)))
        .with_panel(Panel::new().plot(Series::points("scatter", &re, &im).marker_size(3.0)));
    let start = std::time::Instant::now();
    let bytes = fig.to_png_bytes().unwrap();
    assert!(start.elapsed().as_secs_f64() < 20.0);
    assert_eq!(decode(&bytes).0, 1000);
}

#[test]
fn same_bytes_on_every_run_and_thread() {
    let reference = sample_figure().to_png_bytes().unwrap();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(|| {
                    (0..2)
                        .map(|_| sample_figure().to_png_bytes().unwrap())
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for bytes in h.join().unwrap() {
                assert!(bytes == reference, "a render on another thread differs");
            }
        }
    });
}

/// Text-coloured pixels (the renderer draws text in near-black grey).
fn is_text(p: [u8; 3]) -> bool {
    p.iter().all(|&c| c < 90)
}

#[test]
fn titles_labels_and_legend_are_drawn_as_text() {
    let xs: Vec<f64> = (0..50).map(|i| i as f64).collect();
    let ys: Vec<f64> = xs.iter().map(|x| (x * 0.2).sin()).collect();
    let panel = Panel::new()
        .title("receiver 1")
        .x_label("t [s]")
        .y_label("v_{z} [m/s]")
        .plot(Series::line("numerical", &xs, &ys).color(Color::RED));
    let fig = Figure::grid(1, 1, 500, 300)
        .title("figure")
        .with_panel(panel.clone());
    let img = fig.render().unwrap();
    let r = fig.layout().unwrap()[0].plot;
    let in_rows = |y0: u32, y1: u32| count(&img, |_, y, p| y >= y0 && y < y1 && is_text(p));
    // figure title above the panel title, panel title above the plot
    assert!(in_rows(0, 25) > 30, "figure title");
    assert!(in_rows(30, r.y - 2) > 30, "panel title");
    // x tick labels and the x label below the frame, y label and tick labels left of it
    assert!(in_rows(r.y + r.height + 2, img.height) > 60, "x labels");
    let left = count(&img, |x, y, p| {
        x + 2 < r.x && y >= r.y && y < r.y + r.height && is_text(p)
    });
    assert!(left > 60, "y labels");
    // the legend's text is inside the plot area; without a legend nothing dark is
    let legend_text = count(&img, |x, y, p| r.contains(x, y) && is_text(p));
    assert!(legend_text > 30, "legend text: {legend_text} pixels");
    let bare = Figure::grid(1, 1, 500, 300).with_panel(panel.legend(false));
    let img = bare.render().unwrap();
    let r = bare.layout().unwrap()[0].plot;
    assert_eq!(count(&img, |x, y, p| r.contains(x, y) && is_text(p)), 0);
}

#[test]
fn lines_leaving_the_range_are_clipped_not_bent() {
    let fig = Figure::new(400, 300).with_panel(
        Panel::new()
            .legend(false)
            .x_range(0.0, 1.0)
            .y_range(-1.0, 1.0)
            .plot(Series::line("", &[0.0, 1.0], &[5.0, 5.0]).color(Color::RED))
            .plot(Series::line("", &[0.0, 1.0], &[-5.0, 5.0]).color(Color::BLUE))
            .plot(Series::hline(3.0).color(Color::GREEN))
            .plot(Series::points("", &[0.5], &[-2.0]).color(Color::PURPLE)),
    );
    let img = fig.render().unwrap();
    let lay = &fig.layout().unwrap()[0];
    // nothing at y = 5 or y = 3 (plotters alone would move it onto the frame)
    assert_eq!(count(&img, |_, _, p| is_red(p)), 0);
    assert_eq!(count(&img, |_, _, p| p == [44, 160, 44]), 0);
    assert_eq!(count(&img, |_, _, p| p == [148, 103, 189]), 0);
    // the steep line is drawn only between y = -1 and 1, along its true direction
    let blue = |p: [u8; 3]| p[2] > 150 && p[0] < 90;
    let (ax, ay) = lay.to_pixel(0.4, -1.0).unwrap();
    let (bx, by) = lay.to_pixel(0.6, 1.0).unwrap();
    let n = count(&img, |x, y, p| {
        if !blue(p) {
            return false;
        }
        let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
        let (dx, dy) = (bx - ax, by - ay);
        let d = ((cx - ax) * dy - (cy - ay) * dx).abs() / (dx * dx + dy * dy).sqrt();
        assert!(d < 2.5, "blue pixel ({x}, {y}) off the line");
        true
    });
    assert!(n > 100, "{n}");
}

#[test]
fn linear_ticks_end_on_every_range() {
    // plotters' step search would loop forever on an infinite width and gives
    // one key point on a range narrower than f64::EPSILON: both are handled
    let mut checked = 0;
    for e in (-300..=300).step_by(7) {
        for &w in &[1e-12, 1e-6, 0.3, 1.0, 7.0, 1e3] {
            for &c in &[-3.7, 0.0, 1.0, 250.0] {
                let scale = 10f64.powi(e);
                let (lo, hi) = ((c - w) * scale, (c + w) * scale);
                if !(lo.is_finite() && hi.is_finite()) {
                    continue;
                }
                for n in [2, 5, 12] {
                    let t = linear_ticks(lo, hi, n);
                    assert!(t.len() <= n.max(2), "{lo} {hi} {n}: {t:?}");
                    assert!(t.windows(2).all(|p| p[0] < p[1]), "{t:?}");
                    let tol = (hi - lo) * 1e-6;
                    assert!(
                        t.iter().all(|&v| v >= lo - tol && v <= hi + tol),
                        "{lo} {hi}: {t:?}"
                    );
                    if w / c.abs().max(w) > 1e-9 && n >= 5 {
                        assert!(t.len() >= 2, "{lo} {hi} {n}: {t:?}");
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 5000);
    let t = linear_ticks(-f64::MAX, f64::MAX, 5);
    assert!(t.len() >= 2 && t.iter().all(|v| v.is_finite()), "{t:?}");
}

#[test]
fn other_text_scales_render() {
    for s in [1, 3] {
        let fig = sample_figure().text_scale(s);
        let (w, h, _) = decode(&fig.to_png_bytes().unwrap());
        assert_eq!((w, h), fig.size());
    }
}
