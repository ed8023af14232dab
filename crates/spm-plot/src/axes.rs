//! Axis ranges (auto range with margins, checks of explicit ranges) and the
//! ticks of one axis thinned until their labels fit.

use crate::series::{Panel, SeriesKind};
use crate::{text, ticks, PlotError};

/// One axis: its range and whether it is logarithmic.
///
/// Drawing works in *axis space*: `log10(v)` on a log axis and `v / 2` on a
/// linear one (halved so that `hi - lo` cannot overflow for ranges as wide as
/// `[-f64::MAX, f64::MAX]`); plotters maps axis space linearly onto pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    /// axis-space image of lo and hi
    pub ulo: f64,
    pub uhi: f64,
}

impl Axis {
    pub fn new(lo: f64, hi: f64, log: bool) -> Axis {
        let u = |v: f64| if log { v.log10() } else { v * 0.5 };
        Axis {
            lo,
            hi,
            log,
            ulo: u(lo),
            uhi: u(hi),
        }
    }
    /// Axis-space value of `v`, or `None` if it cannot be placed (NaN, ±inf, <= 0 on log).
    pub fn u(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        Some(if self.log { v.log10() } else { v * 0.5 })
    }
    /// Position of v as a fraction of the axis (0 = lo, 1 = hi).
    pub fn frac(&self, v: f64) -> Option<f64> {
        let f = (self.u(v)? - self.ulo) / (self.uhi - self.ulo);
        f.is_finite().then_some(f)
    }
}

fn valid(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

fn sat(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-f64::MAX, f64::MAX)
    }
}

/// Pad a data range [lo, hi] (lo <= hi, valid values) into a display range.
fn pad_range(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let (a, b) = if b - a < 1e-9 {
            (a - 0.5, b + 0.5)
        } else {
            (a - 0.05 * (b - a), b + 0.05 * (b - a))
        };
        let lo = 10f64.powf(a).clamp(f64::MIN_POSITIVE, f64::MAX);
        let hi = 10f64.powf(b).clamp(f64::MIN_POSITIVE, f64::MAX);
        if hi > lo {
            (lo, hi)
        } else {
            (lo, lo * 10.0)
        }
    } else {
        let half = hi * 0.5 - lo * 0.5;
        let scale = lo.abs().max(hi.abs());
        if half <= scale * 1e-12 || half == 0.0 {
            let c = lo * 0.5 + hi * 0.5;
            let d = if c == 0.0 { 1.0 } else { c.abs() * 0.1 };
            (sat(c - d), sat(c + d))
        } else {
            let pad = half * 0.1;
            (sat(lo - pad), sat(hi + pad))
        }
    }
}

fn check_range(
    r: (f64, f64),
    log: bool,
    panel: usize,
    axis: char,
) -> Result<(f64, f64), PlotError> {
    let (lo, hi) = r;
    if !(lo.is_finite() && hi.is_finite()) || lo > hi || (log && lo <= 0.0) {
        return Err(PlotError::InvalidRange {
            panel,
            axis,
            lo,
            hi,
        });
    }
    if lo == hi {
        return Ok(pad_range(lo, hi, log));
    }
    Ok((lo, hi))
}

pub(crate) type Range = (f64, f64);

/// The x and y ranges of a panel: explicit ones checked, the others from the
/// valid data (only points inside an explicit range of the other axis count).
pub(crate) fn resolve_ranges(p: &Panel, idx: usize) -> Result<(Range, Range), PlotError> {
    let xr = p
        .x_range
        .map(|r| check_range(r, p.log_x, idx, 'x'))
        .transpose()?;
    let yr = p
        .y_range
        .map(|r| check_range(r, p.log_y, idx, 'y'))
        .transpose()?;
    let inside = |v: f64, r: Option<(f64, f64)>| r.is_none_or(|(a, b)| v >= a && v <= b);
    let mut xmm: Option<(f64, f64)> = None;
    let mut ymm: Option<(f64, f64)> = None;
    let grow = |mm: &mut Option<(f64, f64)>, v: f64| {
        *mm = Some(match *mm {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        })
    };
    for s in &p.series {
        match s.kind {
            SeriesKind::Line | SeriesKind::Points => {
                for (&x, &y) in s.xs.iter().zip(&s.ys) {
                    if valid(x, p.log_x) && valid(y, p.log_y) {
                        if inside(y, yr) {
                            grow(&mut xmm, x);
                        }
                        if inside(x, xr) {
                            grow(&mut ymm, y);
                        }
                    }
                }
            }
            SeriesKind::HLine(y) => {
                if valid(y, p.log_y) {
                    grow(&mut ymm, y);
                }
            }
            SeriesKind::VLine(x) => {
                if valid(x, p.log_x) {
                    grow(&mut xmm, x);
                }
            }
        }
    }
    let default = |log: bool| if log { (1.0, 10.0) } else { (0.0, 1.0) };
    let x = xr.unwrap_or_else(|| {
        xmm.map(|(a, b)| pad_range(a, b, p.log_x))
            .unwrap_or(default(p.log_x))
    });
    let y = yr.unwrap_or_else(|| {
        ymm.map(|(a, b)| pad_range(a, b, p.log_y))
            .unwrap_or(default(p.log_y))
    });
    Ok((x, y))
}

/// The ticks of one axis, with their labels (plain text, drawn by plotters).
#[derive(Clone, Debug, Default)]
pub(crate) struct AxisTicks {
    pub major: Vec<f64>,
    pub minor: Vec<f64>,
    pub labels: Vec<String>,
    /// common multiplier text, e.g. "×10⁻³"
    pub mult: Option<String>,
}

fn compute_ticks(ax: &Axis, n: usize) -> AxisTicks {
    if ax.log {
        let lt = ticks::log_ticks_full(ax.lo, ax.hi, n);
        let labels = if lt.decades {
            lt.major.iter().map(|&v| ticks::decade_label(v)).collect()
        } else {
            lt.major.iter().map(|&v| ticks::format_compact(v)).collect()
        };
        AxisTicks {
            major: lt.major,
            minor: lt.minor,
            labels,
            mult: None,
        }
    } else {
        let major = ticks::linear_ticks(ax.lo, ax.hi, n);
        let (labels, m) = ticks::linear_labels(&major);
        AxisTicks {
            major,
            minor: Vec::new(),
            labels,
            mult: m.map(|e| text::plain(&format!("×10^{{{e}}}"))),
        }
    }
}

/// Ticks whose labels (at `px`) fit along an axis `len` pixels long.
pub(crate) fn axis_ticks(ax: &Axis, len: i64, px: f64, horizontal: bool) -> AxisTicks {
    let len = len.max(1) as f64;
    // desired density (about one tick per 3.7 label heights across, 2.7 up),
    // but at least 4 so that short axes still get two or three ticks; the
    // label-overlap test below thins them as needed
    let per = if horizontal { 3.73 } else { 2.67 };
    let n0 = ((len / (per * px)) as usize).clamp(4, 12);
    let mut last = AxisTicks::default();
    let mut single: Option<AxisTicks> = None;
    for n in (2..=n0).rev() {
        let t = compute_ticks(ax, n);
        if t.major.len() < 2 {
            // a lone tick says nothing about the scale: only a last resort
            if single.is_none() {
                single = Some(t);
            }
            continue;
        }
        let pos: Vec<f64> = t
            .major
            .iter()
            .map(|&v| ax.frac(v).unwrap_or(0.0) * len)
            .collect();
        let ok = pos.windows(2).enumerate().all(|(i, w)| {
            let d = (w[1] - w[0]).abs();
            if horizontal {
                let wl = text::plain_width(&t.labels[i], px);
                let wr = text::plain_width(&t.labels[i + 1], px);
                d >= (wl + wr) as f64 / 2.0 + 0.7 * px
            } else {
                d >= 1.6 * px
            }
        });
        if ok {
            return t;
        }
        last = t;
    }
    if last.major.is_empty() {
        return single.unwrap_or_default();
    }
    // Nothing fits: keep the sparsest set, but only its end ticks if they still collide.
    if last.major.len() > 2 {
        let n = last.major.len();
        last.major = vec![last.major[0], last.major[n - 1]];
        last.labels = vec![last.labels[0].clone(), last.labels[n - 1].clone()];
    }
    last
}
