//! Where the parts of a panel go: the plot area inside its cell, after room
//! for the title, tick labels, axis labels and power-of-ten multipliers.
//!
//! Plotters' chart builder takes fixed label-area sizes; they are computed
//! here from the widths of the labels actually drawn (measured with the
//! embedded font), so the plot area is as large as the text allows and
//! [`crate::Figure::layout`] knows it without drawing.

use crate::axes::{axis_ticks, Axis, AxisTicks, Range};
use crate::series::Panel;
use crate::text;

/// Text sizes and spacings for a text scale `s` (default 2).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Metrics {
    /// tick labels, axis labels, multipliers and legend entries
    pub px: f64,
    /// panel titles
    pub title_px: f64,
    /// the figure title
    pub fig_title_px: f64,
    /// line height of `px` text
    pub g: i64,
    /// line height of panel titles
    pub gt: i64,
    pub pad: i64,
    pub tick: i64,
    /// distance from an axis to its tick labels (plotters: twice the tick length)
    pub label_dist: i64,
}

impl Metrics {
    pub fn new(s: u32) -> Metrics {
        let s = s as f64;
        let px = 7.5 * s;
        let title_px = 8.0 * s;
        let tick = 2 * s as i64 + 1;
        Metrics {
            px,
            title_px,
            fig_title_px: 10.0 * s,
            g: px.ceil() as i64,
            gt: title_px.ceil() as i64,
            pad: 3 * s as i64,
            tick,
            label_dist: 2 * tick,
        }
    }
}

/// Height of the band that a figure title takes above the panels.
pub(crate) fn title_band(s: u32) -> u32 {
    let m = Metrics::new(s);
    (m.fig_title_px * 1.2).ceil() as u32 + 2 * m.pad as u32
}

/// A panel's geometry: its cell, its plot area `[x0, x1) x [y0, y1)` and its ticks.
#[derive(Clone, Debug)]
pub(crate) struct Geom {
    pub cell: (i64, i64, i64, i64),
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
    pub ax: Axis,
    pub ay: Axis,
    pub xt: AxisTicks,
    pub yt: AxisTicks,
    /// the y multiplier shares the title row
    pub ymult_in_title_row: bool,
    /// the x multiplier shares the x-label row
    pub xmult_in_label_row: bool,
}

impl Geom {
    pub fn size(&self) -> (u32, u32) {
        ((self.x1 - self.x0) as u32, (self.y1 - self.y0) as u32)
    }
}

/// Margins (left, right, top, bottom) around the plot area for given ticks.
struct Margins {
    left: i64,
    right: i64,
    top: i64,
    bottom: i64,
    ymult_in_title_row: bool,
    xmult_in_label_row: bool,
}

fn margins(p: &Panel, m: &Metrics, ax: &Axis, xt: &AxisTicks, yt: &AxisTicks, pw: i64) -> Margins {
    let tw = |t: &str| text::width(t, m.px);
    let pl = |t: &str| text::plain_width(t, m.px);
    // top: title row, y multiplier row, half a label for the top y tick
    let mut rows = 0;
    if !p.title.is_empty() {
        rows += m.gt + m.pad;
    }
    let mut ymult_in_title_row = false;
    if let Some(mu) = &yt.mult {
        let fits =
            !p.title.is_empty() && pl(mu) + m.g + text::width(&p.title, m.title_px) / 2 <= pw / 2;
        if fits {
            ymult_in_title_row = true;
        } else {
            rows += m.g + m.pad;
        }
    }
    let top = m.pad + rows + m.g / 2 + 2;
    // bottom: ticks and tick labels, x label row, x multiplier row
    let mut brows = m.label_dist + m.g;
    let mut xmult_in_label_row = false;
    if !p.x_label.is_empty() {
        brows += m.pad + m.g;
    }
    if let Some(mu) = &xt.mult {
        let fits = p.x_label.is_empty() || tw(&p.x_label) / 2 + m.g + pl(mu) <= pw / 2;
        xmult_in_label_row = fits;
        if !fits || p.x_label.is_empty() {
            brows += m.pad + m.g;
        }
    }
    let bottom = brows + m.pad + 2;
    // left: y label, widest y tick label, ticks; also half of the first x label
    let ytw = yt.labels.iter().map(|l| pl(l)).max().unwrap_or(0);
    let mut left = m.pad + ytw + m.label_dist + 1;
    if !p.y_label.is_empty() {
        left += m.g + m.pad;
    }
    let xpos = |v: f64| ax.frac(v).unwrap_or(0.0) * pw as f64;
    if let (Some(&v), Some(l)) = (xt.major.first(), xt.labels.first()) {
        left = left.max(m.pad + pl(l) / 2 - xpos(v) as i64);
    }
    let mut right = 2 * m.pad;
    if let (Some(&v), Some(l)) = (xt.major.last(), xt.labels.last()) {
        right = right.max(m.pad + xpos(v) as i64 + pl(l) / 2 - pw);
    }
    Margins {
        left,
        right,
        top,
        bottom,
        ymult_in_title_row,
        xmult_in_label_row,
    }
}

/// Lay a panel out in `cell` (x, y, width, height) of an image `img` pixels large.
pub(crate) fn layout_panel(
    p: &Panel,
    cell: (i64, i64, i64, i64),
    img: (u32, u32),
    (xr, yr): (Range, Range),
    s: u32,
) -> Geom {
    let (cx, cy, cw, ch) = cell;
    let m = Metrics::new(s);
    let ax = Axis::new(xr.0, xr.1, p.log_x);
    let ay = Axis::new(yr.0, yr.1, p.log_y);
    // margins and ticks depend on each other: iterate to a fixed point
    let mut mg = Margins {
        left: 8 * m.g,
        right: 2 * m.pad,
        top: 3 * m.g,
        bottom: 4 * m.g,
        ymult_in_title_row: false,
        xmult_in_label_row: false,
    };
    for _ in 0..4 {
        let pw = (cw - mg.left - mg.right).max(10);
        let ph = (ch - mg.top - mg.bottom).max(10);
        let xt = axis_ticks(&ax, pw, m.px, true);
        let yt = axis_ticks(&ay, ph, m.px, false);
        let new = margins(p, &m, &ax, &xt, &yt, pw);
        let stable =
            (new.left, new.right, new.top, new.bottom) == (mg.left, mg.right, mg.top, mg.bottom);
        mg = new;
        if stable {
            break;
        }
    }
    // the plot area stays inside the image, at least one pixel large
    let (iw, ih) = (img.0 as i64, img.1 as i64);
    let x0 = (cx + mg.left).clamp(0, iw - 1);
    let y0 = (cy + mg.top).clamp(0, ih - 1);
    let x1 = (x0 + (cw - mg.left - mg.right).max(10)).min(iw);
    let y1 = (y0 + (ch - mg.top - mg.bottom).max(10)).min(ih);
    // final ticks for the final size (labels are re-checked for fit)
    let xt = axis_ticks(&ax, x1 - x0, m.px, true);
    let yt = axis_ticks(&ay, y1 - y0, m.px, false);
    Geom {
        cell,
        x0,
        y0,
        x1,
        y1,
        ax,
        ay,
        xt,
        yt,
        ymult_in_title_row: mg.ymult_in_title_row,
        xmult_in_label_row: mg.xmult_in_label_row,
    }
}
