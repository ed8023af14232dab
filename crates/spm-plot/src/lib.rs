//! spm figures: small, deterministic line and scatter plots written as PNG.
//!
//! A [`Figure`] is a grid of [`Panel`]s; each panel holds [`Series`] (lines,
//! point markers, horizontal/vertical reference lines) and draws a frame,
//! "nice" 1-2-5 ticks (decades on log axes), light grid lines, tick labels,
//! axis labels, a title and a legend. Rendering is pure Rust (text uses the
//! public-domain `font8x8` bitmap font at an integer scale; lines are
//! anti-aliased by exact coverage), so the same input always yields the same
//! PNG bytes.
//!
//! ```
//! use spm_plot::{Color, Figure, Panel, Series};
//! let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
//! let v: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
//! let mut fig = Figure::grid(2, 1, 640, 260).title("Receiver velocities");
//! fig.add_panel(Panel::new().title("receiver 1").x_label("t [s]").y_label("v_{x} [m/s]")
//!     .plot(Series::line("numerical", &t, &v))
//!     .plot(Series::line("analytic", &t, &v).color(Color::BLACK).dashed())
//!     .plot(Series::hline(0.0)));
//! fig.add_panel(Panel::new().log_x().log_y().plot(Series::points("runs", &[1.0, 10.0], &[1e-2, 1e-4])));
//! let png: Vec<u8> = fig.to_png_bytes()?; // or fig.write_png("fig.png")?
//! assert!(png.starts_with(b"\x89PNG"));
//! # Ok::<(), spm_plot::PlotError>(())
//! ```
//!
//! Text accepts a tiny markup: `^{...}` for superscripts and `_{...}` for
//! subscripts; Latin-1 (`µ`, `±`, `²`, `×`) and Greek (`λ`, `ω`, `Δ`) letters
//! are available.
//!
//! Robustness rules: NaN/±inf samples (and non-positive ones on a log axis)
//! are skipped and break a line; empty series are fine; a constant or
//! single-point data range gets a padded range; x/y length mismatches are
//! reported as [`PlotError::LengthMismatch`] by [`Figure::render`],
//! [`Figure::to_png_bytes`] and [`Figure::write_png`].

mod font;
mod raster;
pub mod ticks;

use font::{draw_text, draw_text_bold, draw_text_vertical, text_height, text_width, HAlign};
pub use raster::Image;
use raster::{clip_segment, Coverage};
use std::fmt;
use std::path::Path;

// ---------------------------------------------------------------------------
// Colours
// ---------------------------------------------------------------------------

/// An opaque 8-bit sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Color {
    pub r: u8,
    pub g: u8,
    pub b: u8,
}

impl Color {
    pub const fn rgb(r: u8, g: u8, b: u8) -> Color {
        Color { r, g, b }
    }
    /// From `0xRRGGBB`.
    pub const fn hex(v: u32) -> Color {
        Color {
            r: (v >> 16) as u8,
            g: (v >> 8) as u8,
            b: v as u8,
        }
    }
    pub const BLACK: Color = Color::rgb(0, 0, 0);
    pub const WHITE: Color = Color::rgb(255, 255, 255);
    pub const GRAY: Color = Color::hex(0x7f7f7f);
    pub const DARK_GRAY: Color = Color::hex(0x505050);
    pub const BLUE: Color = Color::hex(0x1f77b4);
    pub const ORANGE: Color = Color::hex(0xff7f0e);
    pub const GREEN: Color = Color::hex(0x2ca02c);
    pub const RED: Color = Color::hex(0xd62728);
    pub const PURPLE: Color = Color::hex(0x9467bd);
    pub const BROWN: Color = Color::hex(0x8c564b);
    pub const PINK: Color = Color::hex(0xe377c2);
    pub const OLIVE: Color = Color::hex(0xbcbd22);
    pub const CYAN: Color = Color::hex(0x17becf);

    /// The `i`-th colour of the default palette (cycles through [`PALETTE`]).
    pub fn palette(i: usize) -> Color {
        PALETTE[i % PALETTE.len()]
    }
}

/// Default series colours, in order (matplotlib's "tab10").
pub const PALETTE: [Color; 10] = [
    Color::BLUE,
    Color::ORANGE,
    Color::GREEN,
    Color::RED,
    Color::PURPLE,
    Color::BROWN,
    Color::PINK,
    Color::GRAY,
    Color::OLIVE,
    Color::CYAN,
];

const TEXT: Color = Color::rgb(20, 20, 20);
const FRAME: Color = Color::rgb(40, 40, 40);
const GRID: Color = Color::rgb(226, 226, 226);
const GRID_MINOR: Color = Color::rgb(242, 242, 242);
const REFLINE: Color = Color::rgb(90, 90, 90);

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

/// Everything that can go wrong while building or writing a figure.
#[derive(Debug)]
#[non_exhaustive]
pub enum PlotError {
    /// A series has `xs.len() != ys.len()`.
    LengthMismatch {
        panel: usize,
        series: String,
        x_len: usize,
        y_len: usize,
    },
    /// An explicit axis range is not finite, has lo > hi, or is not positive on a log axis.
    InvalidRange {
        panel: usize,
        axis: char,
        lo: f64,
        hi: f64,
    },
    /// Zero or absurdly large image dimensions (limit: 16384 px per side).
    InvalidSize { width: u32, height: u32 },
    /// PNG encoding failed.
    Encode(String),
    /// Writing the file failed.
    Io(std::io::Error),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::LengthMismatch {
                panel,
                series,
                x_len,
                y_len,
            } => write!(
                f,
                "panel {panel}, series {series:?}: {x_len} x values but {y_len} y values"
            ),
            PlotError::InvalidRange {
                panel,
                axis,
                lo,
                hi,
            } => {
                write!(f, "panel {panel}: invalid {axis} range [{lo}, {hi}]")
            }
            PlotError::InvalidSize { width, height } => {
                write!(f, "invalid figure size {width}x{height}")
            }
            PlotError::Encode(e) => write!(f, "PNG encoding failed: {e}"),
            PlotError::Io(e) => write!(f, "writing PNG failed: {e}"),
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for PlotError {
    fn from(e: std::io::Error) -> Self {
        PlotError::Io(e)
    }
}

// ---------------------------------------------------------------------------
// Series
// ---------------------------------------------------------------------------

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
    fn is_data(&self) -> bool {
        matches!(self.kind, SeriesKind::Line | SeriesKind::Points)
    }
}

// ---------------------------------------------------------------------------
// Panel
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// Figure
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum Sizing {
    Fixed(u32, u32),
    Cells(u32, u32),
}

/// A figure: an optional title above a grid of panels, filled row by row.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    sizing: Sizing,
    shape: Option<(usize, usize)>,
    title: String,
    panels: Vec<Panel>,
    text_scale: u32,
}

/// Pixel rectangle of a plot area (inside the frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlotRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl PlotRect {
    /// Whether pixel (px, py) lies inside the plot area.
    pub fn contains(&self, px: u32, py: u32) -> bool {
        px >= self.x && py >= self.y && px < self.x + self.width && py < self.y + self.height
    }
}

/// Where a panel ended up and which ranges it used (see [`Figure::layout`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelLayout {
    pub plot: PlotRect,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub log_x: bool,
    pub log_y: bool,
}

impl PanelLayout {
    /// Image coordinates (continuous, pixel (i, j) spans [i, i+1) x [j, j+1))
    /// of a data point, or `None` if it cannot be placed (NaN, <= 0 on log).
    pub fn to_pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let fx = Axis::new(self.x_range.0, self.x_range.1, self.log_x).frac(x)?;
        let fy = Axis::new(self.y_range.0, self.y_range.1, self.log_y).frac(y)?;
        Some((
            self.plot.x as f64 + fx * self.plot.width as f64,
            self.plot.y as f64 + (1.0 - fy) * self.plot.height as f64,
        ))
    }
}

impl Figure {
    /// A figure of fixed size; panels are stacked in one column unless
    /// [`Figure::grid_shape`] says otherwise.
    pub fn new(width_px: u32, height_px: u32) -> Figure {
        Figure {
            sizing: Sizing::Fixed(width_px, height_px),
            shape: None,
            title: String::new(),
            panels: Vec::new(),
            text_scale: 2,
        }
    }
    /// A `rows x cols` grid of `panel_w x panel_h` cells (the figure title, if
    /// any, adds a band on top). More panels than cells add rows.
    pub fn grid(rows: usize, cols: usize, panel_w: u32, panel_h: u32) -> Figure {
        Figure {
            sizing: Sizing::Cells(panel_w, panel_h),
            shape: Some((rows.max(1), cols.max(1))),
            title: String::new(),
            panels: Vec::new(),
            text_scale: 2,
        }
    }
    /// Lay panels out in `rows x cols` (row by row).
    pub fn grid_shape(mut self, rows: usize, cols: usize) -> Self {
        self.shape = Some((rows.max(1), cols.max(1)));
        self
    }
    /// Figure title (bold, centred above the panels).
    pub fn title(mut self, s: impl Into<String>) -> Self {
        self.title = s.into();
        self
    }
    /// Integer glyph scale of all text (default 2: 16-px glyphs; 1 = 8 px).
    pub fn text_scale(mut self, s: u32) -> Self {
        self.text_scale = s.clamp(1, 8);
        self
    }
    /// Append a panel (filled into the grid row by row).
    pub fn add_panel(&mut self, p: Panel) -> &mut Self {
        self.panels.push(p);
        self
    }
    /// Append a panel (builder form).
    pub fn with_panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }
    pub fn panels(&self) -> &[Panel] {
        &self.panels
    }
    pub fn panels_mut(&mut self) -> &mut Vec<Panel> {
        &mut self.panels
    }

    fn grid_dims(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        match self.shape {
            Some((r, c)) => (r.max(n.div_ceil(c)), c),
            None => (n, 1),
        }
    }

    fn title_band(&self) -> u32 {
        if self.title.is_empty() {
            0
        } else {
            let s = self.text_scale;
            text_height(s) + 6 * s
        }
    }

    /// Final image size in pixels.
    pub fn size(&self) -> (u32, u32) {
        match self.sizing {
            Sizing::Fixed(w, h) => (w, h),
            Sizing::Cells(pw, ph) => {
                let (r, c) = self.grid_dims();
                let w = (pw as u64 * c as u64).min(u32::MAX as u64) as u32;
                let h =
                    (ph as u64 * r as u64 + self.title_band() as u64).min(u32::MAX as u64) as u32;
                (w, h)
            }
        }
    }

    fn check(&self) -> Result<(u32, u32), PlotError> {
        let (w, h) = self.size();
        if w == 0 || h == 0 || w > 16384 || h > 16384 {
            return Err(PlotError::InvalidSize {
                width: w,
                height: h,
            });
        }
        for (i, p) in self.panels.iter().enumerate() {
            for s in &p.series {
                if s.is_data() && s.xs.len() != s.ys.len() {
                    return Err(PlotError::LengthMismatch {
                        panel: i,
                        series: s.label.clone(),
                        x_len: s.xs.len(),
                        y_len: s.ys.len(),
                    });
                }
            }
        }
        Ok((w, h))
    }

    fn geometries(&self) -> Result<Vec<Geom>, PlotError> {
        let (w, h) = self.check()?;
        let (rows, cols) = self.grid_dims();
        let band = self.title_band().min(h);
        let cell_w = w as f64 / cols as f64;
        let cell_h = (h - band) as f64 / rows as f64;
        let mut out = Vec::with_capacity(self.panels.len());
        for (i, p) in self.panels.iter().enumerate() {
            let (r, c) = (i / cols, i % cols);
            let x0 = (c as f64 * cell_w).round() as i64;
            let x1 = ((c + 1) as f64 * cell_w).round() as i64;
            let y0 = band as i64 + (r as f64 * cell_h).round() as i64;
            let y1 = band as i64 + ((r + 1) as f64 * cell_h).round() as i64;
            let (xr, yr) = resolve_ranges(p, i)?;
            out.push(layout_panel(
                p,
                (x0, y0, x1 - x0, y1 - y0),
                xr,
                yr,
                self.text_scale,
            ));
        }
        Ok(out)
    }

    /// Plot areas and resolved axis ranges of every panel, in order.
    pub fn layout(&self) -> Result<Vec<PanelLayout>, PlotError> {
        Ok(self
            .geometries()?
            .iter()
            .zip(&self.panels)
            .map(|(g, p)| PanelLayout {
                plot: PlotRect {
                    x: g.x0 as u32,
                    y: g.y0 as u32,
                    width: (g.x1 - g.x0) as u32,
                    height: (g.y1 - g.y0) as u32,
                },
                x_range: (g.ax.lo, g.ax.hi),
                y_range: (g.ay.lo, g.ay.hi),
                log_x: p.log_x,
                log_y: p.log_y,
            })
            .collect())
    }

    /// Render to an RGB image.
    pub fn render(&self) -> Result<Image, PlotError> {
        let geoms = self.geometries()?;
        let (w, h) = self.size();
        let mut img = Image::new(w, h, Color::WHITE);
        let s = self.text_scale;
        if !self.title.is_empty() {
            draw_text_bold(
                &mut img,
                w as i64 / 2,
                3 * s as i64,
                &self.title,
                s,
                TEXT,
                HAlign::Center,
            );
        }
        for (p, g) in self.panels.iter().zip(&geoms) {
            draw_panel(&mut img, p, g, s);
        }
        Ok(img)
    }

    /// Render and encode as PNG (8-bit RGB).
    pub fn to_png_bytes(&self) -> Result<Vec<u8>, PlotError> {
        let img = self.render()?;
        encode_png(&img)
    }

    /// Render and write a PNG file atomically (temporary file in the same
    /// directory, then rename). Nothing is written if rendering fails.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        let bytes = self.to_png_bytes()?;
        write_atomic(path.as_ref(), &bytes)
    }
}

/// Encode an image as an 8-bit RGB PNG.
pub fn encode_png(img: &Image) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, img.width, img.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        let mut wr = enc
            .write_header()
            .map_err(|e| PlotError::Encode(e.to_string()))?;
        wr.write_image_data(&img.data)
            .map_err(|e| PlotError::Encode(e.to_string()))?;
        wr.finish().map_err(|e| PlotError::Encode(e.to_string()))?;
    }
    Ok(out)
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = dir.join(format!(
        ".{}.{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let res = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(PlotError::Io)
}

// ---------------------------------------------------------------------------
// Axes and ranges
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    llo: f64,
    lhi: f64,
}

impl Axis {
    fn new(lo: f64, hi: f64, log: bool) -> Axis {
        let (llo, lhi) = if log {
            (lo.log10(), hi.log10())
        } else {
            (0.0, 0.0)
        };
        Axis {
            lo,
            hi,
            log,
            llo,
            lhi,
        }
    }
    /// Position of v as a fraction of the axis (0 = lo, 1 = hi).
    fn frac(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        let f = if self.log {
            if v <= 0.0 {
                return None;
            }
            (v.log10() - self.llo) / (self.lhi - self.llo)
        } else {
            (v * 0.5 - self.lo * 0.5) / (self.hi * 0.5 - self.lo * 0.5)
        };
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
    let bad = PlotError::InvalidRange {
        panel,
        axis,
        lo,
        hi,
    };
    if !(lo.is_finite() && hi.is_finite()) || lo > hi || (log && lo <= 0.0) {
        return Err(bad);
    }
    if lo == hi {
        return Ok(pad_range(lo, hi, log));
    }
    Ok((lo, hi))
}

type Range = (f64, f64);

fn resolve_ranges(p: &Panel, idx: usize) -> Result<(Range, Range), PlotError> {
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

// ---------------------------------------------------------------------------
// Ticks for one axis
// ---------------------------------------------------------------------------

#[derive(Clone, Debug, Default)]
struct AxisTicks {
    major: Vec<f64>,
    minor: Vec<f64>,
    labels: Vec<String>,
    /// common multiplier text, e.g. "×10^{-3}"
    mult: Option<String>,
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
            mult: m.map(|e| format!("×10^{{{e}}}")),
        }
    }
}

/// Ticks whose labels fit along an axis `len` pixels long.
fn axis_ticks(ax: &Axis, len: i64, s: u32, horizontal: bool) -> AxisTicks {
    let len = len.max(1) as f64;
    let g = text_height(s) as f64;
    // desired density (about one tick per 56 px across, 40 px up at scale 2),
    // but allow at least 4 so that short axes still get two or three ticks;
    // the label-overlap test below thins them as needed
    let n0 = if horizontal {
        (len / (28.0 * s as f64)) as usize
    } else {
        (len / (20.0 * s as f64)) as usize
    }
    .clamp(4, 12);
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
                let need = (text_width(&t.labels[i], s) + text_width(&t.labels[i + 1], s)) as f64
                    / 2.0
                    + 5.0 * s as f64;
                d >= need
            } else {
                d >= g * 1.6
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

// ---------------------------------------------------------------------------
// Panel layout
// ---------------------------------------------------------------------------

struct Geom {
    cell: (i64, i64, i64, i64),
    // plot area [x0, x1) x [y0, y1)
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
    ax: Axis,
    ay: Axis,
    xt: AxisTicks,
    yt: AxisTicks,
    /// y multiplier shares the title row
    ymult_in_title_row: bool,
    /// x multiplier shares the x-label row
    xmult_in_label_row: bool,
}

struct Metrics {
    g: i64,
    pad: i64,
    tick: i64,
    gap: i64,
}

fn metrics(s: u32) -> Metrics {
    let s = s as i64;
    Metrics {
        g: 8 * s,
        pad: 3 * s,
        tick: 2 * s + 1,
        gap: 2 * s,
    }
}

fn layout_panel(
    p: &Panel,
    cell: (i64, i64, i64, i64),
    xr: (f64, f64),
    yr: (f64, f64),
    s: u32,
) -> Geom {
    let (cx, cy, cw, ch) = cell;
    let m = metrics(s);
    let ax = Axis::new(xr.0, xr.1, p.log_x);
    let ay = Axis::new(yr.0, yr.1, p.log_y);
    let tw = |t: &str| text_width(t, s) as i64;
    // initial guess of margins
    let mut left = 8 * m.g;
    let mut right = 2 * m.pad;
    let mut top = 3 * m.g;
    let mut bottom = 4 * m.g;
    let mut ymult_in_title_row = false;
    let mut xmult_in_label_row = false;
    for _ in 0..4 {
        let pw = (cw - left - right).max(10);
        let ph = (ch - top - bottom).max(10);
        let xt = axis_ticks(&ax, pw, s, true);
        let yt = axis_ticks(&ay, ph, s, false);
        // top: title row, y multiplier row, half a label for the top y tick
        let mut rows = 0;
        if !p.title.is_empty() {
            rows += m.g + m.pad;
        }
        ymult_in_title_row = false;
        if let Some(mu) = &yt.mult {
            let fits = !p.title.is_empty() && tw(mu) + m.g + tw(&p.title) / 2 <= pw / 2;
            if fits {
                ymult_in_title_row = true;
            } else {
                rows += m.g + m.pad;
            }
        }
        let new_top = m.pad + rows + m.g / 2 + 2;
        // bottom: ticks, tick labels, x label row, x multiplier row
        let mut brows = m.tick + m.gap + m.g;
        xmult_in_label_row = false;
        if !p.x_label.is_empty() {
            brows += m.pad + m.g;
        }
        if let Some(mu) = &xt.mult {
            let fits = p.x_label.is_empty() || tw(&p.x_label) / 2 + m.g + tw(mu) <= pw / 2;
            if fits {
                xmult_in_label_row = true;
                if p.x_label.is_empty() {
                    brows += m.pad + m.g;
                }
            } else {
                brows += m.pad + m.g;
            }
        }
        let new_bottom = brows + m.pad + 2;
        // left: y label, widest y tick label, ticks; also half of the first x label
        let ytw = yt.labels.iter().map(|l| tw(l)).max().unwrap_or(0);
        let mut new_left = m.pad + ytw + m.gap + m.tick + 1;
        if !p.y_label.is_empty() {
            new_left += m.g + m.pad;
        }
        let xpos = |v: f64| ax.frac(v).unwrap_or(0.0) * pw as f64;
        if let (Some(&v), Some(l)) = (xt.major.first(), xt.labels.first()) {
            new_left = new_left.max(m.pad + tw(l) / 2 - xpos(v) as i64);
        }
        let mut new_right = 2 * m.pad;
        if let (Some(&v), Some(l)) = (xt.major.last(), xt.labels.last()) {
            new_right = new_right.max(m.pad + xpos(v) as i64 + tw(l) / 2 - pw);
        }
        let stable = (new_left, new_right, new_top, new_bottom) == (left, right, top, bottom);
        left = new_left;
        right = new_right;
        top = new_top;
        bottom = new_bottom;
        if stable {
            break;
        }
    }
    let pw = (cw - left - right).max(10);
    let ph = (ch - top - bottom).max(10);
    // final ticks for the final size (labels are re-checked for fit)
    let xt = axis_ticks(&ax, pw, s, true);
    let yt = axis_ticks(&ay, ph, s, false);
    Geom {
        cell,
        x0: cx + left,
        y0: cy + top,
        x1: cx + left + pw,
        y1: cy + top + ph,
        ax,
        ay,
        xt,
        yt,
        ymult_in_title_row,
        xmult_in_label_row,
    }
}

// ---------------------------------------------------------------------------
// Panel drawing
// ---------------------------------------------------------------------------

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

/// Dash pattern state along a polyline.
struct Dasher {
    on: f64,
    off: f64,
    in_on: bool,
    left: f64,
}

impl Dasher {
    fn new(style: LineStyle, width: f64) -> Option<Dasher> {
        let r = width / 2.0;
        // visible lengths; round caps add r at each end of a dash
        let (d, g) = match style {
            LineStyle::Solid => return None,
            LineStyle::Dashed => ((4.0 * width).max(7.0), (2.5 * width).max(4.0)),
            LineStyle::Dotted => (width, (1.6 * width).max(3.0)),
        };
        let on = (d - 2.0 * r).max(0.0);
        let off = g + 2.0 * r;
        Some(Dasher {
            on,
            off,
            in_on: true,
            left: on,
        })
    }
    fn reset(&mut self) {
        self.in_on = true;
        self.left = self.on;
    }
    fn segment(&mut self, cov: &mut Coverage, a: (f64, f64), b: (f64, f64), r: f64) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt();
        if !(len.is_finite()) {
            return;
        }
        let at = |t: f64| {
            if len > 0.0 {
                (a.0 + dx * t / len, a.1 + dy * t / len)
            } else {
                a
            }
        };
        let mut t = 0.0;
        let mut guard = 0u64;
        loop {
            let step = self.left.min(len - t);
            if self.in_on {
                cov.capsule(at(t), at(t + step), r);
            }
            t += step;
            self.left -= step;
            if self.left <= 1e-12 {
                self.in_on = !self.in_on;
                self.left = if self.in_on { self.on } else { self.off };
            }
            guard += 1;
            if t >= len || guard > 10_000_000 {
                break;
            }
        }
    }
}

fn draw_marker(cov: &mut Coverage, m: Marker, c: (f64, f64), size: f64) {
    let h = size / 2.0;
    match m {
        Marker::Circle => cov.disc(c, h),
        Marker::Square => cov.square(c, h * 0.85),
        Marker::Diamond => cov.diamond(c, h * 1.15),
        Marker::Triangle => cov.triangle(c, h * 1.15),
        Marker::Cross | Marker::Plus => {
            let r = (size / 9.0).max(0.7);
            let k = if m == Marker::Cross { h * 0.8 } else { h };
            if m == Marker::Cross {
                cov.capsule((c.0 - k, c.1 - k), (c.0 + k, c.1 + k), r);
                cov.capsule((c.0 - k, c.1 + k), (c.0 + k, c.1 - k), r);
            } else {
                cov.capsule((c.0 - k, c.1), (c.0 + k, c.1), r);
                cov.capsule((c.0, c.1 - k), (c.0, c.1 + k), r);
            }
        }
    }
}

/// Rasterise one series into `cov` (window = plot area, size w x h).
fn rasterise_series(cov: &mut Coverage, sr: &Series, ax: &Axis, ay: &Axis) {
    let (w, h) = (cov.w as f64, cov.h as f64);
    let r = sr.width / 2.0;
    let to_px = |fx: f64, fy: f64| (fx * w, (1.0 - fy) * h);
    match sr.kind {
        SeriesKind::HLine(y) => {
            if let Some(fy) = ay.frac(y) {
                if (-0.5..=1.5).contains(&fy) {
                    let py = (1.0 - fy) * h;
                    let mut d = Dasher::new(sr.style, sr.width);
                    let (a, b) = ((-r - 1.0, py), (w + r + 1.0, py));
                    match d.as_mut() {
                        Some(d) => d.segment(cov, a, b, r),
                        None => cov.capsule(a, b, r),
                    }
                }
            }
        }
        SeriesKind::VLine(x) => {
            if let Some(fx) = ax.frac(x) {
                if (-0.5..=1.5).contains(&fx) {
                    let px = fx * w;
                    let mut d = Dasher::new(sr.style, sr.width);
                    let (a, b) = ((px, h + r + 1.0), (px, -r - 1.0));
                    match d.as_mut() {
                        Some(d) => d.segment(cov, a, b, r),
                        None => cov.capsule(a, b, r),
                    }
                }
            }
        }
        SeriesKind::Line | SeriesKind::Points => {
            let fr: Vec<Option<(f64, f64)>> = sr
                .xs
                .iter()
                .zip(&sr.ys)
                .map(|(&x, &y)| match (ax.frac(x), ay.frac(y)) {
                    (Some(a), Some(b)) => Some((a, b)),
                    _ => None,
                })
                .collect();
            if sr.kind == SeriesKind::Line {
                let mx = (r + 2.0) / w;
                let my = (r + 2.0) / h;
                let mut dasher = Dasher::new(sr.style, sr.width);
                let n = fr.len();
                let mut i = 0;
                while i < n {
                    if fr[i].is_none() {
                        i += 1;
                        continue;
                    }
                    // run of valid samples [i, j)
                    let mut j = i + 1;
                    while j < n && fr[j].is_some() {
                        j += 1;
                    }
                    if let Some(d) = dasher.as_mut() {
                        d.reset();
                    }
                    if j - i == 1 {
                        let (fx, fy) = fr[i].unwrap();
                        if (-mx..=1.0 + mx).contains(&fx) && (-my..=1.0 + my).contains(&fy) {
                            cov.disc(to_px(fx, fy), r);
                        }
                    }
                    for k in i..j.saturating_sub(1) {
                        let (p0, p1) = (fr[k].unwrap(), fr[k + 1].unwrap());
                        if let Some((a, b)) = clip_segment(p0, p1, -mx, 1.0 + mx, -my, 1.0 + my) {
                            let (a, b) = (to_px(a.0, a.1), to_px(b.0, b.1));
                            match dasher.as_mut() {
                                Some(d) => d.segment(cov, a, b, r),
                                None => cov.capsule(a, b, r),
                            }
                        }
                    }
                    i = j;
                }
            }
            if let Some(m) = sr.marker {
                let ext = sr.marker_size;
                let (ex, ey) = (ext / w, ext / h);
                for &(fx, fy) in fr.iter().flatten() {
                    if (-ex..=1.0 + ex).contains(&fx) && (-ey..=1.0 + ey).contains(&fy) {
                        draw_marker(cov, m, to_px(fx, fy), sr.marker_size);
                    }
                }
            }
        }
    }
}

fn tick_col(g: &Geom, v: f64) -> Option<i64> {
    let f = g.ax.frac(v)?;
    let px = g.x0 as f64 + f * (g.x1 - g.x0) as f64;
    Some((px.floor() as i64).clamp(g.x0, g.x1 - 1))
}

fn tick_row(g: &Geom, v: f64) -> Option<i64> {
    let f = g.ay.frac(v)?;
    let py = g.y0 as f64 + (1.0 - f) * (g.y1 - g.y0) as f64;
    Some((py.floor() as i64).clamp(g.y0, g.y1 - 1))
}

fn draw_panel(img: &mut Image, p: &Panel, g: &Geom, s: u32) {
    let m = metrics(s);
    let (cx, cy, _cw, _ch) = g.cell;
    let (pw, ph) = ((g.x1 - g.x0) as usize, (g.y1 - g.y0) as usize);

    // grid lines: minor first, then major
    for (list, col) in [(&g.xt.minor, GRID_MINOR), (&g.xt.major, GRID)] {
        for &v in list.iter() {
            if let Some(c) = tick_col(g, v) {
                img.fill_rect(c, g.y0, c + 1, g.y1, col, 1.0);
            }
        }
    }
    for (list, col) in [(&g.yt.minor, GRID_MINOR), (&g.yt.major, GRID)] {
        for &v in list.iter() {
            if let Some(r) = tick_row(g, v) {
                img.fill_rect(g.x0, r, g.x1, r + 1, col, 1.0);
            }
        }
    }

    // series
    let colors = resolved_colors(p);
    let mut cov = Coverage::new(pw, ph);
    let mut occ = vec![false; pw * ph];
    for (sr, &c) in p.series.iter().zip(&colors) {
        rasterise_series(&mut cov, sr, &g.ax, &g.ay);
        let o = if sr.is_data() {
            Some(&mut occ[..])
        } else {
            None
        };
        cov.flush(img, g.x0, g.y0, c, sr.alpha, o);
    }

    // frame (just outside the plot area) and outward ticks
    img.rect_outline(g.x0 - 1, g.y0 - 1, g.x1 + 1, g.y1 + 1, FRAME);
    let minor_len = (m.tick + 1) / 2;
    for (list, len) in [(&g.xt.major, m.tick), (&g.xt.minor, minor_len)] {
        for &v in list.iter() {
            if let Some(c) = tick_col(g, v) {
                img.fill_rect(c, g.y1 + 1, c + 1, g.y1 + 1 + len, FRAME, 1.0);
            }
        }
    }
    for (list, len) in [(&g.yt.major, m.tick), (&g.yt.minor, minor_len)] {
        for &v in list.iter() {
            if let Some(r) = tick_row(g, v) {
                img.fill_rect(g.x0 - 1 - len, r, g.x0 - 1, r + 1, FRAME, 1.0);
            }
        }
    }

    // tick labels
    let xl_top = g.y1 + 1 + m.tick + m.gap;
    for (&v, l) in g.xt.major.iter().zip(&g.xt.labels) {
        if let Some(c) = tick_col(g, v) {
            draw_text(img, c, xl_top, l, s, TEXT, HAlign::Center);
        }
    }
    let yl_right = g.x0 - 1 - m.tick - m.gap;
    for (&v, l) in g.yt.major.iter().zip(&g.yt.labels) {
        if let Some(r) = tick_row(g, v) {
            draw_text(img, yl_right, r - m.g / 2, l, s, TEXT, HAlign::Right);
        }
    }

    // title and y multiplier
    let mut row_y = cy + m.pad;
    let xmid = (g.x0 + g.x1) / 2;
    if !p.title.is_empty() {
        draw_text(img, xmid, row_y, &p.title, s, TEXT, HAlign::Center);
        if g.ymult_in_title_row {
            if let Some(mu) = &g.yt.mult {
                draw_text(img, g.x0, row_y, mu, s, TEXT, HAlign::Left);
            }
        }
        row_y += m.g + m.pad;
    }
    if !g.ymult_in_title_row {
        if let Some(mu) = &g.yt.mult {
            draw_text(img, g.x0, row_y, mu, s, TEXT, HAlign::Left);
        }
    }

    // x label and x multiplier
    let mut brow = xl_top + m.g + m.pad;
    if !p.x_label.is_empty() {
        draw_text(img, xmid, brow, &p.x_label, s, TEXT, HAlign::Center);
    }
    if let Some(mu) = &g.xt.mult {
        if !g.xmult_in_label_row {
            brow += m.g + m.pad;
        }
        draw_text(img, g.x1, brow, mu, s, TEXT, HAlign::Right);
    }

    // y label (rotated), centred on the plot area
    if !p.y_label.is_empty() {
        draw_text_vertical(img, cx + m.pad, (g.y0 + g.y1) / 2, &p.y_label, s, TEXT);
    }

    if p.legend {
        draw_legend(img, p, g, &colors, &occ, &mut cov, s);
    }
}

fn draw_legend(
    img: &mut Image,
    p: &Panel,
    g: &Geom,
    colors: &[Color],
    occ: &[bool],
    cov: &mut Coverage,
    s: u32,
) {
    let entries: Vec<(&Series, Color)> = p
        .series
        .iter()
        .zip(colors)
        .filter(|(sr, _)| !sr.label.is_empty())
        .map(|(sr, &c)| (sr, c))
        .collect();
    if entries.is_empty() {
        return;
    }
    let m = metrics(s);
    let si = s as i64;
    let row_h = m.g + 3 * si + 2;
    let swatch = 14 * si;
    let inner = 3 * si + 1;
    let text_w = entries
        .iter()
        .map(|(sr, _)| text_width(&sr.label, s) as i64)
        .max()
        .unwrap_or(0);
    let bw = inner + swatch + 3 * si + text_w + inner + 2;
    let bh = inner * 2 + entries.len() as i64 * row_h - (row_h - m.g);
    let (pw, ph) = (g.x1 - g.x0, g.y1 - g.y0);
    let off = 3 * si;
    // candidate positions as (horizontal, vertical) anchors in {0, 1/2, 1}
    let place = |hx: u8, vy: u8| -> (i64, i64) {
        let x = match hx {
            0 => off,
            1 => (pw - bw) / 2,
            _ => pw - bw - off,
        };
        let y = match vy {
            0 => off,
            1 => (ph - bh) / 2,
            _ => ph - bh - off,
        };
        (x, y)
    };
    let cands: Vec<(u8, u8)> = match p.legend_pos {
        LegendPos::Best => vec![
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
        LegendPos::TopRight => vec![(2, 0)],
        LegendPos::TopLeft => vec![(0, 0)],
        LegendPos::BottomRight => vec![(2, 2)],
        LegendPos::BottomLeft => vec![(0, 2)],
    };
    let count = |x: i64, y: i64| -> usize {
        let mut c = 0;
        for j in y.max(0)..(y + bh).min(ph) {
            for i in x.max(0)..(x + bw).min(pw) {
                if occ[(j * pw + i) as usize] {
                    c += 1;
                }
            }
        }
        c
    };
    let mut best = place(cands[0].0, cands[0].1);
    let mut best_n = usize::MAX;
    for &(hx, vy) in &cands {
        let (x, y) = place(hx, vy);
        let n = if cands.len() > 1 { count(x, y) } else { 0 };
        if n < best_n {
            best_n = n;
            best = (x, y);
        }
        if n == 0 {
            break;
        }
    }
    let (lx, ly) = (g.x0 + best.0, g.y0 + best.1);
    img.fill_rect(lx, ly, lx + bw, ly + bh, Color::WHITE, 0.88);
    img.rect_outline(lx, ly, lx + bw, ly + bh, Color::rgb(200, 200, 200));
    for (k, (sr, c)) in entries.iter().enumerate() {
        let top = ly + inner + k as i64 * row_h;
        let cyl = (top + m.g / 2 - g.y0) as f64; // swatch centre line, window coords
        let sx0 = (lx + inner - g.x0) as f64;
        let sx1 = sx0 + swatch as f64;
        let r = sr.width / 2.0;
        let line_like = matches!(
            sr.kind,
            SeriesKind::Line | SeriesKind::HLine(_) | SeriesKind::VLine(_)
        );
        if line_like {
            let (a, b) = ((sx0 + r, cyl), (sx1 - r, cyl));
            match Dasher::new(sr.style, sr.width).as_mut() {
                Some(d) => d.segment(cov, a, b, r),
                None => cov.capsule(a, b, r),
            }
        }
        if let Some(mk) = sr.marker {
            draw_marker(
                cov,
                mk,
                ((sx0 + sx1) / 2.0, cyl),
                sr.marker_size.min(m.g as f64),
            );
        }
        cov.flush(img, g.x0, g.y0, *c, sr.alpha.max(0.3), None);
        draw_text(
            img,
            lx + inner + swatch + 3 * si,
            top,
            &sr.label,
            s,
            TEXT,
            HAlign::Left,
        );
    }
}
