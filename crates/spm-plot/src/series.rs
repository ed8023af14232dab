//! What a figure shows: series (lines, markers, reference lines) and panels.

use crate::Color;

/// Marker shapes for point series (and optional markers on lines).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Square,
    Diamond,
    Triangle,
    /// A diagonal cross (×).
    Cross,
    /// An upright cross (+).
    Plus,
}

/// Line dash pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LineStyle {
    #[default]
    Solid,
    Dashed,
    Dotted,
}

/// What a series draws.
#[derive(Clone, Debug, PartialEq)]
pub enum SeriesKind {
    /// A polyline through (xs, ys), broken at invalid samples.
    Line,
    /// One marker per valid sample.
    Points,
    /// A horizontal reference line at this y, across the whole panel.
    HLine(f64),
    /// A vertical reference line at this x, across the whole panel.
    VLine(f64),
}

/// One data set of a panel. Build with [`Series::line`], [`Series::points`],
/// [`Series::hline`] or [`Series::vline`] and refine with the builder methods.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text; empty = not in the legend.
    pub label: String,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub kind: SeriesKind,
    /// `None` = next default palette colour (reference lines: dark grey).
    pub color: Option<Color>,
    pub style: LineStyle,
    /// Line width in pixels.
    pub width: f64,
    /// Marker shape (always drawn for `Points`, optional on `Line`).
    pub marker: Option<Marker>,
    /// Marker diameter in pixels.
    pub marker_size: f64,
    /// Opacity in [0, 1].
    pub alpha: f64,
}

impl Series {
    fn base(label: String, xs: &[f64], ys: &[f64], kind: SeriesKind) -> Series {
        Series {
            label,
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            kind,
            color: None,
            style: LineStyle::Solid,
            width: 2.0,
            marker: None,
            marker_size: 7.0,
            alpha: 1.0,
        }
    }
    /// A line through the samples (length mismatch is reported at render time).
    pub fn line(label: impl Into<String>, xs: &[f64], ys: &[f64]) -> Series {
        Series::base(label.into(), xs, ys, SeriesKind::Line)
    }
    /// Filled-circle markers at the samples (change the shape with [`Series::marker`]).
    pub fn points(label: impl Into<String>, xs: &[f64], ys: &[f64]) -> Series {
        let mut s = Series::base(label.into(), xs, ys, SeriesKind::Points);
        s.marker = Some(Marker::Circle);
        s
    }
    /// A horizontal reference line (default: thin, dark grey, no legend entry).
    pub fn hline(y: f64) -> Series {
        let mut s = Series::base(String::new(), &[], &[], SeriesKind::HLine(y));
        s.width = 1.0;
        s
    }
    /// A vertical reference line (default: thin, dark grey, no legend entry).
    pub fn vline(x: f64) -> Series {
        let mut s = Series::base(String::new(), &[], &[], SeriesKind::VLine(x));
        s.width = 1.0;
        s
    }
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
    pub fn color(mut self, c: Color) -> Self {
        self.color = Some(c);
        self
    }
    pub fn style(mut self, s: LineStyle) -> Self {
        self.style = s;
        self
    }
    pub fn dashed(self) -> Self {
        self.style(LineStyle::Dashed)
    }
    pub fn dotted(self) -> Self {
        self.style(LineStyle::Dotted)
    }
    /// Line width in pixels (clamped to [0.5, 50]).
    pub fn width(mut self, px: f64) -> Self {
        self.width = if px.is_finite() {
            px.clamp(0.5, 50.0)
        } else {
            2.0
        };
        self
    }
    /// Marker shape; on a line series this adds markers at the samples.
    pub fn marker(mut self, m: Marker) -> Self {
        self.marker = Some(m);
        self
    }
    /// Marker diameter in pixels (clamped to [1, 100]).
    pub fn marker_size(mut self, px: f64) -> Self {
        self.marker_size = if px.is_finite() {
            px.clamp(1.0, 100.0)
        } else {
            7.0
        };
        self
    }
    /// Opacity in [0, 1] (useful for dense scatter plots).
    pub fn alpha(mut self, a: f64) -> Self {
        self.alpha = if a.is_finite() {
            a.clamp(0.0, 1.0)
        } else {
            1.0
        };
        self
    }
    pub(crate) fn is_data(&self) -> bool {
        matches!(self.kind, SeriesKind::Line | SeriesKind::Points)
    }
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// The first of top-right, top-left, bottom-left, bottom-right, right,
    /// left, bottom, top, centre that covers the fewest drawn data pixels.
    #[default]
    Best,
    TopRight,
    TopLeft,
    BottomRight,
    BottomLeft,
}

/// One set of axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Explicit x range; `None` = data range plus 5 % margins.
    pub x_range: Option<(f64, f64)>,
    /// Explicit y range; `None` = data range plus 5 % margins.
    pub y_range: Option<(f64, f64)>,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
    /// Draw a legend when at least one series has a label (default true).
    pub legend: bool,
    pub legend_pos: LegendPos,
}

impl Default for Panel {
    fn default() -> Self {
        Panel {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_range: None,
            y_range: None,
            log_x: false,
            log_y: false,
            series: Vec::new(),
            legend: true,
            legend_pos: LegendPos::Best,
        }
    }
}

impl Panel {
    pub fn new() -> Panel {
        Panel::default()
    }
    pub fn title(mut self, s: impl Into<String>) -> Self {
        self.title = s.into();
        self
    }
    pub fn x_label(mut self, s: impl Into<String>) -> Self {
        self.x_label = s.into();
        self
    }
    pub fn y_label(mut self, s: impl Into<String>) -> Self {
        self.y_label = s.into();
        self
    }
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
    pub fn legend(mut self, on: bool) -> Self {
        self.legend = on;
        self
    }
    pub fn legend_pos(mut self, p: LegendPos) -> Self {
        self.legend_pos = p;
        self
    }
    /// Append a series (builder form).
    pub fn plot(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// Append a series (in-place form).
    pub fn push(&mut self, s: Series) -> &mut Self {
        self.series.push(s);
        self
    }
}
