//! Plotters elements and coordinates of our own, for what plotters' stock
//! ones cannot do here (each says why).

use crate::axes::{Axis, AxisTicks};
use crate::series::Marker;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::element::{DashedPathElement, Drawable, PointCollection};
use plotters::prelude::DrawingBackend;
use plotters::style::ShapeStyle;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// A point in axis space.
pub(crate) type Pt = (f64, f64);

/// A linear coordinate over axis space whose key points are our ticks, so
/// that plotters' mesh draws their grid lines, tick marks and labels.
pub(crate) struct Ticked {
    inner: RangedCoordf64,
    /// axis-space positions of the major ticks, with their labels
    major: Vec<(f64, String)>,
    minor: Vec<f64>,
}

impl Ticked {
    pub fn new(ax: &Axis, t: &AxisTicks) -> Ticked {
        Ticked {
            inner: (ax.ulo..ax.uhi).into(),
            major: t
                .major
                .iter()
                .zip(&t.labels)
                .filter_map(|(&v, l)| Some((ax.u(v)?, l.clone())))
                .collect(),
            minor: t.minor.iter().filter_map(|&v| ax.u(v)).collect(),
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(v, limit)
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.iter().map(|(u, _)| *u).collect()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

impl ValueFormatter<f64> for Ticked {
    fn format_ext(&self, u: &f64) -> String {
        let d = |a: f64| (a - u).abs();
        self.major
            .iter()
            .min_by(|a, b| d(a.0).total_cmp(&d(b.0)))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    }
}

/// What a [`Glyph`] draws around its point.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mark {
    /// A data marker of this shape and size (pixels).
    Marker(Marker, f64),
    /// A legend swatch starting at the point: a line `len` pixels long
    /// (dashed, or none for a point series) and the series' marker on its
    /// middle, `lift` pixels above the point.
    Swatch {
        len: i32,
        line: bool,
        dash: Option<(i32, i32)>,
        marker: Option<(Marker, f64)>,
        lift: i32,
    },
}

/// A marker or legend swatch at one point: a plotters element of our own,
/// drawn with plotters' elements and backend primitives. (Plotters' composed
/// elements cannot serve: its legend and dynamic elements need a `'static`
/// backend, which a backend drawing into a borrowed buffer is not.)
#[derive(Clone, Copy, Debug)]
pub(crate) struct Glyph<C> {
    pub at: C,
    pub mark: Mark,
    pub style: ShapeStyle,
}

impl<'a, C> PointCollection<'a, C> for &'a Glyph<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Glyph<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        b: &mut DB,
        ps: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        match self.mark {
            Mark::Marker(m, size) => draw_marker(b, (x, y), m, size, self.style),
            Mark::Swatch {
                len,
                line,
                dash,
                marker,
                lift,
            } => {
                let y = y - lift;
                let seg = [(x, y), (x + len, y)];
                match (line, dash) {
                    (false, _) => {}
                    (true, None) => b.draw_path(seg, &self.style)?,
                    (true, Some((d, g))) => DashedPathElement::new(seg, d, g, self.style).draw(
                        seg.into_iter(),
                        b,
                        ps,
                    )?,
                }
                match marker {
                    Some((m, size)) => draw_marker(b, (x + len / 2, y), m, size, self.style),
                    None => Ok(()),
                }
            }
        }
    }
}

/// A marker of `size` pixels centred on `(x, y)`.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    b: &mut DB,
    (x, y): BackendCoord,
    m: Marker,
    size: f64,
    st: ShapeStyle,
) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
    let h = size / 2.0;
    let k = |f: f64| (h * f).round() as i32;
    let fill = st.filled();
    match m {
        Marker::Circle => {
            let r = ((size - 1.0) / 2.0).round().max(1.0) as u32;
            b.draw_circle((x, y), r, &fill, true)
        }
        Marker::Square => {
            let d = k(0.85);
            b.draw_rect((x - d, y - d), (x + d, y + d), &fill, true)
        }
        Marker::Diamond => {
            let d = k(1.15);
            b.fill_polygon([(x, y - d), (x + d, y), (x, y + d), (x - d, y)], &fill)
        }
        Marker::Triangle => {
            let (d, w, l) = (k(1.15), k(1.0), k(0.58));
            b.fill_polygon([(x, y - d), (x + w, y + l), (x - w, y + l)], &fill)
        }
        Marker::Cross => {
            let d = k(0.8);
            b.draw_line((x - d, y - d), (x + d, y + d), &st)?;
            b.draw_line((x - d, y + d), (x + d, y - d), &st)
        }
        Marker::Plus => {
            let d = k(1.0);
            b.draw_line((x - d, y), (x + d, y), &st)?;
            b.draw_line((x, y - d), (x, y + d), &st)
        }
    }
}

/// A solid polyline drawn segment by segment with a disc on every joint.
///
/// Plotters strokes a wide polyline as one polygon around it, which the
/// even-odd fill leaves with holes wherever a dense trace folds back on
/// itself (a seismogram with many samples per pixel); separate segments
/// cover the same pixels without holes.
pub(crate) struct Stroke {
    pub pts: Vec<Pt>,
    pub style: ShapeStyle,
}

impl<'a> PointCollection<'a, Pt> for &'a Stroke {
    type Point = &'a Pt;
    type IntoIter = std::slice::Iter<'a, Pt>;
    fn point_iter(self) -> Self::IntoIter {
        self.pts.iter()
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Stroke {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        pos: I,
        b: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let w = self.style.stroke_width;
        let mut prev: Option<BackendCoord> = None;
        for p in pos {
            if prev == Some(p) {
                continue;
            }
            if let Some(q) = prev {
                b.draw_path([q, p], &self.style)?;
            }
            if w > 1 {
                b.draw_circle(p, w / 2, &self.style.filled(), true)?;
            }
            prev = Some(p);
        }
        Ok(())
    }
}
