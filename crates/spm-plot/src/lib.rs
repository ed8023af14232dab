//! spm figures: small, deterministic line and scatter plots written as PNG.
//!
//! A [`Figure`] is a grid of [`Panel`]s; each panel holds [`Series`] (lines,
//! point markers, horizontal/vertical reference lines) and draws a frame,
//! "nice" 1-2-5 ticks (decades on log axes), light grid lines, tick labels,
//! axis labels, a title and a legend. Drawing is done by the `plotters` crate
//! into an RGB buffer (its chart builder, mesh, elements and legend), with
//! text in DejaVu Sans, embedded in the crate and drawn anti-aliased through
//! `ab_glyph`; the buffer is encoded with the `png` crate. Nothing depends on
//! the machine's fonts or on threads, so the same input always yields the
//! same PNG bytes.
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
//! subscripts (set smaller on a raised or lowered baseline in titles and axis
//! labels, as Unicode super- and subscript characters in legends); the font
//! covers Latin, Greek (`λ`, `ω`, `Δ`), Cyrillic and the usual symbols
//! (`µ`, `±`, `²`, `×`).
//!
//! Robustness rules: NaN/±inf samples (and non-positive ones on a log axis)
//! are skipped and break a line; empty series are fine; a constant or
//! single-point data range gets a padded range; x/y length mismatches are
//! reported as [`PlotError::LengthMismatch`] by [`Figure::render`],
//! [`Figure::to_png_bytes`] and [`Figure::write_png`].

mod axes;
mod draw;
mod elements;
mod layout;
mod series;
mod text;
pub mod ticks;

use axes::{resolve_ranges, Axis};
use layout::{layout_panel, title_band, Geom};
pub use series::{LegendPos, LineStyle, Marker, Panel, Series, SeriesKind};
use std::fmt;
use std::path::Path;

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

pub(crate) const TEXT: Color = Color::rgb(20, 20, 20);
pub(crate) const FRAME: Color = Color::rgb(40, 40, 40);
pub(crate) const GRID: Color = Color::rgb(226, 226, 226);
pub(crate) const GRID_MINOR: Color = Color::rgb(242, 242, 242);
pub(crate) const REFLINE: Color = Color::rgb(90, 90, 90);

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
    /// Drawing failed (plotters reported an error, e.g. of its font).
    Draw(String),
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
            PlotError::Draw(e) => write!(f, "drawing the figure failed: {e}"),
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
    /// Figure title (larger text, centred above the panels).
    pub fn title(mut self, s: impl Into<String>) -> Self {
        self.title = s.into();
        self
    }
    /// Scale of all text and spacings (default 2: 15-px labels, 20-px figure
    /// title; each step adds 7.5 px to the labels).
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
            title_band(self.text_scale)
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
        text::ensure_font()?;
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
            let ranges = resolve_ranges(p, i)?;
            out.push(layout_panel(
                p,
                (x0, y0, x1 - x0, y1 - y0),
                (w, h),
                ranges,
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
        draw::render(self, &geoms, &mut img)?;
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

/// An 8-bit RGB image (row-major, 3 bytes per pixel, top row first).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes, RGB, row-major from the top.
    pub data: Vec<u8>,
}

impl Image {
    pub(crate) fn new(width: u32, height: u32, bg: Color) -> Image {
        let n = width as usize * height as usize;
        Image {
            width,
            height,
            data: [bg.r, bg.g, bg.b].repeat(n),
        }
    }

    /// The RGB value at (x, y); panics if out of bounds.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(x < self.width && y < self.height, "pixel out of bounds");
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// A copy of the `size` pixels large rectangle at (x, y) (inside the image).
    pub(crate) fn crop(&self, x: i64, y: i64, size: (u32, u32)) -> Image {
        let (w, h) = (size.0 as usize, size.1 as usize);
        let mut data = Vec::with_capacity(w * h * 3);
        for row in 0..h {
            let i = ((y as usize + row) * self.width as usize + x as usize) * 3;
            data.extend_from_slice(&self.data[i..i + w * 3]);
        }
        Image {
            width: size.0,
            height: size.1,
            data,
        }
    }

    /// Copy `part` back to (x, y), where it was cropped from.
    pub(crate) fn paste(&mut self, x: i64, y: i64, part: &Image) {
        let w = part.width as usize * 3;
        for (row, src) in part.data.chunks(w).enumerate() {
            let i = ((y as usize + row) * self.width as usize + x as usize) * 3;
            self.data[i..i + w].copy_from_slice(src);
        }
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

/// Writes `bytes` to `path` through a temporary file in the same directory (`tempfile`;
/// removed on error) and a rename, so a reader never sees half a figure.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".spm-plot-").suffix(".tmp");
    // The permissions of a file created the usual way (0o666 less the umask), not
    // tempfile's private 0o600: a figure is for everyone who may read the directory.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| PlotError::Io(e.error))?;
    Ok(())
}
