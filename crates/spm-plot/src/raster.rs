//! Pixel buffer and anti-aliased coverage rasterisation.

use crate::Color;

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
        let mut data = Vec::with_capacity(n * 3);
        for _ in 0..n {
            data.extend_from_slice(&[bg.r, bg.g, bg.b]);
        }
        Image {
            width,
            height,
            data,
        }
    }

    /// The RGB value at (x, y); panics if out of bounds.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(x < self.width && y < self.height, "pixel out of bounds");
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    #[inline]
    fn index(&self, x: i64, y: i64) -> Option<usize> {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            None
        } else {
            Some((y as usize * self.width as usize + x as usize) * 3)
        }
    }

    /// Set one pixel (ignored outside the image).
    #[inline]
    pub(crate) fn put(&mut self, x: i64, y: i64, c: Color) {
        if let Some(i) = self.index(x, y) {
            self.data[i] = c.r;
            self.data[i + 1] = c.g;
            self.data[i + 2] = c.b;
        }
    }

    /// Alpha-blend `c` with opacity `a` in [0, 1] over one pixel.
    #[inline]
    pub(crate) fn blend(&mut self, x: i64, y: i64, c: Color, a: f64) {
        if a <= 0.0 {
            return;
        }
        if a >= 1.0 {
            self.put(x, y, c);
            return;
        }
        if let Some(i) = self.index(x, y) {
            let mix = |s: u8, d: u8| -> u8 { (s as f64 * a + d as f64 * (1.0 - a)).round() as u8 };
            self.data[i] = mix(c.r, self.data[i]);
            self.data[i + 1] = mix(c.g, self.data[i + 1]);
            self.data[i + 2] = mix(c.b, self.data[i + 2]);
        }
    }

    /// Fill the half-open rectangle [x0, x1) x [y0, y1), blending with opacity `a`.
    pub(crate) fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Color, a: f64) {
        for y in y0.max(0)..y1.min(self.height as i64) {
            for x in x0.max(0)..x1.min(self.width as i64) {
                self.blend(x, y, c, a);
            }
        }
    }

    /// One-pixel rectangle outline around [x0, x1) x [y0, y1) (drawn on its border pixels).
    pub(crate) fn rect_outline(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Color) {
        for x in x0..x1 {
            self.put(x, y0, c);
            self.put(x, y1 - 1, c);
        }
        for y in y0..y1 {
            self.put(x0, y, c);
            self.put(x1 - 1, y, c);
        }
    }
}

/// Per-pixel coverage in [0, 1] over a rectangular window, combined with `max`
/// so that overlapping pieces of one series do not darken each other.
pub(crate) struct Coverage {
    pub w: usize,
    pub h: usize,
    data: Vec<f32>,
    // touched bounding box (inclusive min, exclusive max)
    bx0: usize,
    by0: usize,
    bx1: usize,
    by1: usize,
}

impl Coverage {
    pub fn new(w: usize, h: usize) -> Coverage {
        Coverage {
            w,
            h,
            data: vec![0.0; w * h],
            bx0: w,
            by0: h,
            bx1: 0,
            by1: 0,
        }
    }

    #[inline]
    fn set_max(&mut self, x: usize, y: usize, v: f64) {
        let i = y * self.w + x;
        let v = v as f32;
        if v > self.data[i] {
            self.data[i] = v;
            self.bx0 = self.bx0.min(x);
            self.by0 = self.by0.min(y);
            self.bx1 = self.bx1.max(x + 1);
            self.by1 = self.by1.max(y + 1);
        }
    }

    /// Pixel range [lo, hi) in one dimension covering [a, b] (clamped to [0, n)).
    fn span(a: f64, b: f64, n: usize) -> (usize, usize) {
        let lo = a.floor().max(0.0);
        let hi = (b.ceil() + 1.0).min(n as f64);
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            return (0, 0);
        }
        (lo as usize, hi as usize)
    }

    /// A capsule (segment with round caps) of radius `r` from `a` to `b`, in
    /// window pixel coordinates (pixel (i, j) has its centre at (i+0.5, j+0.5)).
    pub fn capsule(&mut self, a: (f64, f64), b: (f64, f64), r: f64) {
        let (ax, ay) = a;
        let (bx, by) = b;
        let dx = bx - ax;
        let dy = by - ay;
        let len2 = dx * dx + dy * dy;
        let reach = r + 1.0;
        let (ys, ye) = Self::span(ay.min(by) - reach, ay.max(by) + reach, self.h);
        for j in ys..ye {
            let py = j as f64 + 0.5;
            // x-interval of the segment points whose y is within `reach` of this row
            let (xa, xb) = if dy.abs() < 1e-12 {
                (ax.min(bx), ax.max(bx))
            } else {
                let t0 = ((py - reach - ay) / dy).clamp(0.0, 1.0);
                let t1 = ((py + reach - ay) / dy).clamp(0.0, 1.0);
                let x0 = ax + dx * t0;
                let x1 = ax + dx * t1;
                (x0.min(x1), x0.max(x1))
            };
            let (xs, xe) = Self::span(xa - reach, xb + reach, self.w);
            for i in xs..xe {
                let px = i as f64 + 0.5;
                let t = if len2 > 0.0 {
                    (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let qx = ax + t * dx - px;
                let qy = ay + t * dy - py;
                let d = (qx * qx + qy * qy).sqrt();
                let cov = (r + 0.5 - d).clamp(0.0, 1.0);
                if cov > 0.0 {
                    self.set_max(i, j, cov);
                }
            }
        }
    }

    /// Generic convex marker given a signed "inside distance" function
    /// (positive inside, in pixels) evaluated at offsets from the centre.
    fn shape(&mut self, c: (f64, f64), extent: f64, inside: impl Fn(f64, f64) -> f64) {
        let (ys, ye) = Self::span(c.1 - extent - 1.0, c.1 + extent + 1.0, self.h);
        let (xs, xe) = Self::span(c.0 - extent - 1.0, c.0 + extent + 1.0, self.w);
        for j in ys..ye {
            for i in xs..xe {
                let cov =
                    (inside(i as f64 + 0.5 - c.0, j as f64 + 0.5 - c.1) + 0.5).clamp(0.0, 1.0);
                if cov > 0.0 {
                    self.set_max(i, j, cov);
                }
            }
        }
    }

    pub fn disc(&mut self, c: (f64, f64), r: f64) {
        self.shape(c, r, |dx, dy| r - (dx * dx + dy * dy).sqrt());
    }

    pub fn square(&mut self, c: (f64, f64), half: f64) {
        self.shape(c, half, |dx, dy| half - dx.abs().max(dy.abs()));
    }

    pub fn diamond(&mut self, c: (f64, f64), half: f64) {
        self.shape(c, half, |dx, dy| {
            (half - dx.abs() - dy.abs()) * std::f64::consts::FRAC_1_SQRT_2
        });
    }

    pub fn triangle(&mut self, c: (f64, f64), half: f64) {
        // upward triangle inscribed in a circle of radius `half`
        let s3 = 3f64.sqrt();
        self.shape(c, half, |dx, dy| {
            // edges: bottom y = half/2 ; two slanted edges through the apex (0, -half)
            let bottom = half * 0.5 - dy;
            // distance to the slanted edges: normal (±sqrt3/2, -1/2) · (p - apex) <= 0
            let e1 = -((s3 / 2.0) * dx - 0.5 * (dy + half));
            let e2 = -((-s3 / 2.0) * dx - 0.5 * (dy + half));
            bottom.min(e1).min(e2)
        });
    }

    /// Blend the accumulated coverage into `img` (window origin at (ox, oy))
    /// with colour `c` and overall opacity `alpha`, record occupied pixels in
    /// `occ` (same window) when given, and clear the buffer.
    pub fn flush(
        &mut self,
        img: &mut Image,
        ox: i64,
        oy: i64,
        c: Color,
        alpha: f64,
        mut occ: Option<&mut [bool]>,
    ) {
        if self.bx0 < self.bx1 {
            for j in self.by0..self.by1 {
                for i in self.bx0..self.bx1 {
                    let k = j * self.w + i;
                    let v = self.data[k];
                    if v > 0.0 {
                        img.blend(ox + i as i64, oy + j as i64, c, v as f64 * alpha);
                        if let Some(o) = occ.as_deref_mut() {
                            if v > 0.2 {
                                o[k] = true;
                            }
                        }
                        self.data[k] = 0.0;
                    }
                }
            }
        }
        self.bx0 = self.w;
        self.by0 = self.h;
        self.bx1 = 0;
        self.by1 = 0;
    }
}

/// Clip the segment p0-p1 to the box [xmin, xmax] x [ymin, ymax]
/// (Liang-Barsky, written to avoid overflow for huge coordinates).
pub(crate) fn clip_segment(
    p0: (f64, f64),
    p1: (f64, f64),
    xmin: f64,
    xmax: f64,
    ymin: f64,
    ymax: f64,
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
