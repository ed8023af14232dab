//! Drawing a laid-out figure with plotters into an RGB buffer.
//!
//! Per panel: plotters' mesh (grid lines, axes, tick marks and tick labels)
//! and our rich-text titles and axis labels on the whole image; then the
//! series on a copy of the plot area, whose own bitmap backend clips what
//! leaves it; the pixels that changed there tell where data were drawn, and
//! plotters' legend goes where it hides the fewest of them; finally the frame.

use crate::axes::Axis;
use crate::elements::{Glyph, Mark, Pt, Stroke, Ticked};
use crate::layout::{Geom, Metrics};
use crate::series::{LegendPos, LineStyle, Panel, Series, SeriesKind};
use crate::text::{self, draw_err, rgb, Align};
use crate::{Color, Figure, Image, PlotError, FRAME, GRID, GRID_MINOR, REFLINE, TEXT};
use plotters::chart::{ChartBuilder, SeriesLabelPosition};
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, MultiLineText, PathElement, Rectangle};
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};
use plotters::style::{Color as _, RGBAColor, ShapeStyle, WHITE};

type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn root(img: &mut Image) -> Root<'_> {
    BitMapBackend::with_buffer(&mut img.data, (img.width, img.height)).into_drawing_area()
}

/// Draw every panel of `fig` (laid out as `geoms`) into `img`.
pub(crate) fn render(fig: &Figure, geoms: &[Geom], img: &mut Image) -> Result<(), PlotError> {
    text::ensure_font()?;
    let s = fig.text_scale;
    let m = Metrics::new(s);
    if !fig.title.is_empty() {
        let r = root(img);
        let at = (img_half(&r), m.pad);
        text::draw(
            &r,
            &fig.title,
            m.fig_title_px,
            TEXT,
            at,
            Align::Center,
            false,
        )?;
    }
    for (p, g) in fig.panels.iter().zip(geoms) {
        draw_axes(&root(img), p, g, &m)?;
        let colors = resolved_colors(p);
        let mut plot = img.crop(g.x0, g.y0, g.size());
        let before = plot.data.clone();
        draw_series(&mut plot, p, g, &colors)?;
        if p.legend && p.series.iter().any(|s| !s.label.is_empty()) {
            let occupied: Vec<bool> = before
                .chunks(3)
                .zip(plot.data.chunks(3))
                .map(|(a, b)| a != b)
                .collect();
            draw_legend(&mut plot, p, g, &colors, &occupied, &m)?;
        }
        img.paste(g.x0, g.y0, &plot);
        draw_frame(&root(img), g)?;
    }
    Ok(())
}

fn img_half(r: &Root<'_>) -> i64 {
    r.dim_in_pixel().0 as i64 / 2
}

fn resolved_colors(p: &Panel) -> Vec<Color> {
    let mut next = 0;
    p.series
        .iter()
        .map(|s| match (s.color, s.is_data()) {
            (Some(c), _) => c,
            (None, true) => {
                let c = Color::palette(next);
                next += 1;
                c
            }
            (None, false) => REFLINE,
        })
        .collect()
}

/// Grid, axes, ticks and tick labels (plotters' mesh), then titles and labels.
fn draw_axes(root: &Root<'_>, p: &Panel, g: &Geom, m: &Metrics) -> Result<(), PlotError> {
    let (_, h) = root.dim_in_pixel();
    let h = h as i64;
    let xc = Ticked::new(&g.ax, &g.xt);
    let yc = Ticked::new(&g.ay, &g.yt);
    // the chart's area runs from the image's left edge and down to its bottom,
    // so that the label areas hold the labels whatever the cell's size
    let area = root
        .clone()
        .shrink((0, g.y0 as i32), (g.x1 as u32, (h - g.y0) as u32));
    let mut chart = ChartBuilder::on(&area)
        .y_label_area_size(g.x0 as i32)
        .x_label_area_size((h - g.y1) as i32)
        .build_cartesian_2d(xc, yc)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .bold_line_style(rgb(GRID))
        .light_line_style(rgb(GRID_MINOR))
        .axis_style(rgb(FRAME))
        .set_all_tick_mark_size(m.tick as i32)
        .label_style(text::style(m.px, TEXT))
        // plotters centres a label's box, which sits above the glyphs' middle
        .y_label_offset((0.2 * m.px).round() as i32)
        .draw()
        .map_err(draw_err)?;
    draw_labels(root, p, g, m)
}

/// Panel title, axis labels and the power-of-ten multipliers.
fn draw_labels(root: &Root<'_>, p: &Panel, g: &Geom, m: &Metrics) -> Result<(), PlotError> {
    let (cx, cy, _, _) = g.cell;
    let xmid = (g.x0 + g.x1) / 2;
    let mut row_y = cy + m.pad;
    if !p.title.is_empty() {
        text::draw(
            root,
            &p.title,
            m.title_px,
            TEXT,
            (xmid, row_y),
            Align::Center,
            false,
        )?;
        if g.ymult_in_title_row {
            if let Some(mu) = &g.yt.mult {
                text::draw(root, mu, m.px, TEXT, (g.x0, row_y), Align::Left, false)?;
            }
        }
        row_y += m.gt + m.pad;
    }
    if !g.ymult_in_title_row {
        if let Some(mu) = &g.yt.mult {
            text::draw(root, mu, m.px, TEXT, (g.x0, row_y), Align::Left, false)?;
        }
    }
    let mut brow = g.y1 + m.label_dist + m.g + m.pad;
    if !p.x_label.is_empty() {
        text::draw(
            root,
            &p.x_label,
            m.px,
            TEXT,
            (xmid, brow),
            Align::Center,
            false,
        )?;
    }
    if let Some(mu) = &g.xt.mult {
        if !g.xmult_in_label_row {
            brow += m.g + m.pad;
        }
        text::draw(root, mu, m.px, TEXT, (g.x1, brow), Align::Right, false)?;
    }
    if !p.y_label.is_empty() {
        let at = (cx + m.pad, (g.y0 + g.y1) / 2);
        text::draw(root, &p.y_label, m.px, TEXT, at, Align::Center, true)?;
    }
    Ok(())
}

/// The frame just outside the plot area.
fn draw_frame(root: &Root<'_>, g: &Geom) -> Result<(), PlotError> {
    let r = Rectangle::new(
        [
            (g.x0 as i32 - 1, g.y0 as i32 - 1),
            (g.x1 as i32, g.y1 as i32),
        ],
        rgb(FRAME),
    );
    root.draw(&r).map_err(draw_err)
}

/// Plotters' style of a series: colour, opacity and a whole-pixel width.
fn shape(sr: &Series, c: Color, alpha: f64) -> ShapeStyle {
    ShapeStyle {
        color: RGBAColor(c.r, c.g, c.b, alpha),
        filled: false,
        stroke_width: sr.width.round().max(1.0) as u32,
    }
}

/// Dash and gap lengths in pixels of a dashed or dotted line.
fn dash(style: LineStyle, width: u32) -> Option<(i32, i32)> {
    let w = width as f64;
    match style {
        LineStyle::Solid => None,
        LineStyle::Dashed => Some(((4.0 * w).max(7.0), (2.5 * w).max(4.0))),
        LineStyle::Dotted => Some((w.max(1.5), (1.6 * w).max(3.0))),
    }
    .map(|(d, g)| (d.round() as i32, g.round() as i32))
}

/// Clip the segment p0-p1 to the box [xmin, xmax] x [ymin, ymax]
/// (Liang-Barsky, written to avoid overflow for huge coordinates).
///
/// Plotters moves a point outside the drawing area onto its border, which
/// would bend a line that leaves the plot; clipping keeps its direction.
fn clip_segment(
    p0: (f64, f64),
    p1: (f64, f64),
    (xmin, xmax): (f64, f64),
    (ymin, ymax): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (a, b, lo, hi) in [(p0.0, p1.0, xmin, xmax), (p0.1, p1.1, ymin, ymax)] {
        let h = b * 0.5 - a * 0.5;
        if h == 0.0 {
            if a < lo || a > hi {
                return None;
            }
            continue;
        }
        let ta = (lo * 0.5 - a * 0.5) / h;
        let tb = (hi * 0.5 - a * 0.5) / h;
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return None;
        }
    }
    let lerp = |a: f64, b: f64, t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            a * (1.0 - t) + b * t
        }
    };
    Some((
        (lerp(p0.0, p1.0, t0), lerp(p0.1, p1.1, t0)),
        (lerp(p0.0, p1.0, t1), lerp(p0.1, p1.1, t1)),
    ))
}

/// The visible parts of a line series in axis space: polylines broken at
/// invalid samples and clipped to the plot area, and the lone valid samples
/// (no valid neighbour), which are drawn as dots.
fn pieces(sr: &Series, ax: &Axis, ay: &Axis) -> (Vec<Vec<Pt>>, Vec<Pt>) {
    let bx = (ax.ulo, ax.uhi);
    let by = (ay.ulo, ay.uhi);
    let inside = |p: Pt| p.0 >= bx.0 && p.0 <= bx.1 && p.1 >= by.0 && p.1 <= by.1;
    let pts: Vec<Option<Pt>> = sr
        .xs
        .iter()
        .zip(&sr.ys)
        .map(|(&x, &y)| Some((ax.u(x)?, ay.u(y)?)))
        .collect();
    let mut lines: Vec<Vec<Pt>> = Vec::new();
    let mut dots = Vec::new();
    for run in pts.split(|p| p.is_none()) {
        let run: Vec<Pt> = run.iter().flatten().copied().collect();
        if run.len() == 1 {
            if inside(run[0]) {
                dots.push(run[0]);
            }
            continue;
        }
        let mut cur: Vec<Pt> = Vec::new();
        for w in run.windows(2) {
            let Some((a, b)) = clip_segment(w[0], w[1], bx, by) else {
                lines.extend((cur.len() > 1).then(|| std::mem::take(&mut cur)));
                cur.clear();
                continue;
            };
            if cur.last() != Some(&a) {
                lines.extend((cur.len() > 1).then(|| std::mem::take(&mut cur)));
                cur = vec![a];
            }
            cur.push(b);
        }
        lines.extend((cur.len() > 1).then_some(cur));
    }
    (lines, dots)
}

type PlotArea<'a> = DrawingArea<BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_polyline(
    area: &PlotArea<'_>,
    pts: Vec<Pt>,
    style: LineStyle,
    st: ShapeStyle,
) -> Result<(), PlotError> {
    match dash(style, st.stroke_width) {
        None => area.draw(&Stroke { pts, style: st }),
        Some((d, gap)) => area.draw(&DashedPathElement::new(pts, d, gap, st)),
    }
    .map_err(draw_err)
}

/// One series into the plot area (axis-space coordinates).
fn draw_one(
    area: &PlotArea<'_>,
    sr: &Series,
    c: Color,
    ax: &Axis,
    ay: &Axis,
) -> Result<(), PlotError> {
    let st = shape(sr, c, sr.alpha);
    let on = |f: Option<f64>| f.is_some_and(|f| (0.0..=1.0).contains(&f));
    match sr.kind {
        SeriesKind::HLine(y) if on(ay.frac(y)) => {
            let v = ay.u(y).unwrap_or(0.0);
            draw_polyline(area, vec![(ax.ulo, v), (ax.uhi, v)], sr.style, st)
        }
        SeriesKind::VLine(x) if on(ax.frac(x)) => {
            let u = ax.u(x).unwrap_or(0.0);
            draw_polyline(area, vec![(u, ay.ulo), (u, ay.uhi)], sr.style, st)
        }
        SeriesKind::HLine(_) | SeriesKind::VLine(_) => Ok(()),
        SeriesKind::Line | SeriesKind::Points => {
            if sr.kind == SeriesKind::Line {
                let (lines, dots) = pieces(sr, ax, ay);
                for l in lines {
                    draw_polyline(area, l, sr.style, st)?;
                }
                let r = (st.stroke_width as i32 / 2).max(1);
                for d in dots {
                    area.draw(&Circle::new(d, r, st.filled()))
                        .map_err(draw_err)?;
                }
            }
            let Some(mk) = sr.marker else {
                return Ok(());
            };
            for (&x, &y) in sr.xs.iter().zip(&sr.ys) {
                if let (true, true, Some(u), Some(v)) =
                    (on(ax.frac(x)), on(ay.frac(y)), ax.u(x), ay.u(y))
                {
                    let e = Glyph {
                        at: (u, v),
                        mark: Mark::Marker(mk, sr.marker_size),
                        style: st,
                    };
                    area.draw(&e).map_err(draw_err)?;
                }
            }
            Ok(())
        }
    }
}

/// All series of a panel into `plot`, a copy of its plot area.
fn draw_series(plot: &mut Image, p: &Panel, g: &Geom, colors: &[Color]) -> Result<(), PlotError> {
    let r = root(plot);
    let chart = ChartBuilder::on(&r)
        .build_cartesian_2d(g.ax.ulo..g.ax.uhi, g.ay.ulo..g.ay.uhi)
        .map_err(draw_err)?;
    for (sr, &c) in p.series.iter().zip(colors) {
        draw_one(chart.plotting_area(), sr, c, &g.ax, &g.ay)?;
    }
    Ok(())
}

/// Top-left corner of the legend box (plot-area pixels): the explicit
/// position, or the first candidate covering the fewest drawn data pixels.
fn legend_spot(
    pos: LegendPos,
    (bw, bh): (i64, i64),
    (pw, ph): (i64, i64),
    off: i64,
    occupied: &[bool],
) -> (i64, i64) {
    let place = |hx: u8, vy: u8| -> (i64, i64) {
        let x = [off, (pw - bw) / 2, pw - bw - off][hx as usize];
        let y = [off, (ph - bh) / 2, ph - bh - off][vy as usize];
        (x, y)
    };
    let cands: &[(u8, u8)] = match pos {
        LegendPos::Best => &[
            (2, 0),
            (0, 0),
            (0, 2),
            (2, 2),
            (2, 1),
            (0, 1),
            (1, 2),
            (1, 0),
            (1, 1),
        ],
        LegendPos::TopRight => &[(2, 0)],
        LegendPos::TopLeft => &[(0, 0)],
        LegendPos::BottomRight => &[(2, 2)],
        LegendPos::BottomLeft => &[(0, 2)],
    };
    let count = |x: i64, y: i64| -> usize {
        let mut c = 0;
        for j in y.max(0)..(y + bh).min(ph) {
            for i in x.max(0)..(x + bw).min(pw) {
                c += occupied[(j * pw + i) as usize] as usize;
            }
        }
        c
    };
    let mut best = (usize::MAX, place(cands[0].0, cands[0].1));
    for &(hx, vy) in cands {
        let (x, y) = place(hx, vy);
        let n = if cands.len() > 1 { count(x, y) } else { 0 };
        if n < best.0 {
            best = (n, (x, y));
        }
        if n == 0 {
            break;
        }
    }
    best.1
}

/// Plotters' legend of the labelled series, drawn into `plot`.
fn draw_legend(
    plot: &mut Image,
    p: &Panel,
    g: &Geom,
    colors: &[Color],
    occupied: &[bool],
    m: &Metrics,
) -> Result<(), PlotError> {
    let font = text::style(m.px, TEXT);
    let entries: Vec<(String, Glyph<(i32, i32)>)> = p
        .series
        .iter()
        .zip(colors)
        .filter(|(sr, _)| !sr.label.is_empty())
        .map(|(sr, &c)| {
            let style = shape(sr, c, sr.alpha.max(0.3));
            let mark = Mark::Swatch {
                len: (3.7 * m.px).round() as i32,
                line: sr.kind != SeriesKind::Points,
                dash: dash(sr.style, style.stroke_width),
                marker: sr.marker.map(|mk| (mk, sr.marker_size.min(m.px))),
                lift: (0.17 * m.px).round() as i32,
            };
            let glyph = Glyph {
                at: (0, 0),
                mark,
                style,
            };
            (text::plain(&sr.label), glyph)
        })
        .collect();
    let margin = (0.45 * m.px).round() as i64;
    let area_size = (4.1 * m.px).round() as i64;
    let mut lines = MultiLineText::<(i32, i32), &str>::new((0, 0), font.clone());
    for (t, _) in &entries {
        lines.push_line(t.as_str());
    }
    let (tw, th) = lines.estimate_dimension().map_err(draw_err)?;
    let bsize = (tw as i64 + area_size + 2 * margin, th as i64 + 2 * margin);
    let (pw, ph) = (plot.width as i64, plot.height as i64);
    let (lx, ly) = legend_spot(
        p.legend_pos,
        bsize,
        (pw, ph),
        (0.4 * m.px).round() as i64,
        occupied,
    );
    let r = root(plot);
    let mut chart = ChartBuilder::on(&r)
        .build_cartesian_2d(g.ax.ulo..g.ax.uhi, g.ay.ulo..g.ay.uhi)
        .map_err(draw_err)?;
    for (t, glyph) in entries {
        let none = std::iter::empty::<PathElement<(f64, f64)>>();
        chart
            .draw_series(none)
            .map_err(draw_err)?
            .label(t)
            .legend(move |at| Glyph { at, ..glyph });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(lx as i32, ly as i32))
        .margin(margin as i32)
        .legend_area_size(area_size as i32)
        .label_font(font)
        .background_style(WHITE.mix(0.88).filled())
        .border_style(RGBAColor(200, 200, 200, 1.0))
        .draw()
        .map_err(draw_err)
}
