//! Text rendering with the public-domain `font8x8` bitmap font.
//!
//! Glyphs are drawn at an integer scale with proportional advance (each glyph is
//! trimmed to its inked columns plus one column of spacing), which reads much
//! better than the fixed 8-pixel cell. A tiny markup is understood:
//! `^{...}` renders a superscript and `_{...}` a subscript (smaller scale when
//! the base scale is at least 2). A bare `^` or `_` is drawn literally.

use crate::raster::Image;
use crate::Color;
use font8x8::legacy::{BASIC_LEGACY, GREEK_LEGACY, LATIN_LEGACY};

/// Bitmap of one character: 8 rows, bit `c` of a row is column `c` (LSB = left).
pub(crate) fn glyph(ch: char) -> [u8; 8] {
    let u = ch as u32;
    match u {
        // the font's '|' is a broken bar; draw a solid one
        0x7C => [0x18, 0x18, 0x18, 0x18, 0x18, 0x18, 0x18, 0x18],
        0x20..=0x7E => BASIC_LEGACY[u as usize],
        0xA0..=0xFF => LATIN_LEGACY[(u - 0xA0) as usize],
        0x390..=0x3C9 => GREEK_LEGACY[(u - 0x390) as usize],
        // minus sign, en dash -> hyphen-minus
        0x2212 | 0x2013 => BASIC_LEGACY[b'-' as usize],
        // multiplication dot -> middle dot
        0x22C5 | 0x2219 => LATIN_LEGACY[0xB7 - 0xA0],
        _ => BASIC_LEGACY[b'?' as usize],
    }
}

/// (first inked column, advance in font units) of a glyph.
fn metrics(ch: char) -> (u32, u32) {
    if ch == ' ' {
        return (0, 4);
    }
    let g = glyph(ch);
    let mask = g.iter().fold(0u8, |a, &r| a | r);
    if mask == 0 {
        return (0, 4);
    }
    let first = mask.trailing_zeros();
    let last = 7 - mask.leading_zeros();
    (first, last - first + 2)
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Level {
    Normal,
    Sup,
    Sub,
}

/// Split a string into runs of (level, text) according to the `^{}` / `_{}` markup.
fn runs(s: &str) -> Vec<(Level, String)> {
    let mut out: Vec<(Level, String)> = Vec::new();
    let chars: Vec<char> = s.chars().collect();
    let mut cur = String::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if (c == '^' || c == '_') && i + 1 < chars.len() && chars[i + 1] == '{' {
            if let Some(close) = chars[i + 2..].iter().position(|&d| d == '}') {
                if !cur.is_empty() {
                    out.push((Level::Normal, std::mem::take(&mut cur)));
                }
                let inner: String = chars[i + 2..i + 2 + close].iter().collect();
                out.push((if c == '^' { Level::Sup } else { Level::Sub }, inner));
                i += close + 3;
                continue;
            }
        }
        cur.push(c);
        i += 1;
    }
    if !cur.is_empty() {
        out.push((Level::Normal, cur));
    }
    out
}

fn small_scale(scale: u32) -> u32 {
    if scale >= 2 {
        scale - 1
    } else {
        1
    }
}

/// Width in pixels of `s` drawn at `scale` (trailing spacing column removed).
pub(crate) fn text_width(s: &str, scale: u32) -> u32 {
    let mut w = 0u32;
    let mut last_gap = 0u32;
    for (lvl, t) in runs(s) {
        let sc = if lvl == Level::Normal {
            scale
        } else {
            small_scale(scale)
        };
        for ch in t.chars() {
            w += metrics(ch).1 * sc;
            last_gap = if ch == ' ' { 0 } else { sc };
        }
    }
    w.saturating_sub(last_gap)
}

/// Nominal line height of text drawn at `scale` (superscripts may reach a few
/// pixels above, subscripts below).
pub(crate) fn text_height(scale: u32) -> u32 {
    8 * scale
}

/// Visit every inked pixel of `s` laid out horizontally with its top-left corner
/// at (0, 0); `f(x, y)` gets coordinates relative to that corner (y may be
/// negative for superscripts).
fn for_each_pixel(s: &str, scale: u32, mut f: impl FnMut(i64, i64)) {
    let mut pen = 0i64;
    for (lvl, t) in runs(s) {
        let sc = if lvl == Level::Normal {
            scale
        } else {
            small_scale(scale)
        };
        let y_off: i64 = match lvl {
            Level::Normal => 0,
            Level::Sup => -(3 * sc as i64),
            Level::Sub => 8 * scale as i64 - 5 * sc as i64,
        };
        for ch in t.chars() {
            let (first, adv) = metrics(ch);
            if ch != ' ' {
                let g = glyph(ch);
                // The font's vertical strokes are two columns wide and its
                // horizontal strokes one row high; at scale >= 2 each
                // horizontal run of two or more columns is trimmed by
                // scale/2 pixels on its right so strokes look balanced.
                let trim = if sc >= 2 { (sc / 2) as i64 } else { 0 };
                for (row, &bits) in g.iter().enumerate() {
                    let bits = bits >> first;
                    let mut col = 0u32;
                    while col < 8 {
                        if bits & (1 << col) == 0 {
                            col += 1;
                            continue;
                        }
                        let c0 = col;
                        while col < 8 && bits & (1 << col) != 0 {
                            col += 1;
                        }
                        let run = col - c0;
                        let x0 = pen + (c0 * sc) as i64;
                        let x1 = pen + (col * sc) as i64 - if run >= 2 { trim } else { 0 };
                        let gy = y_off + (row as u32 * sc) as i64;
                        for dy in 0..sc as i64 {
                            for x in x0..x1 {
                                f(x, gy + dy);
                            }
                        }
                    }
                }
            }
            pen += (adv * sc) as i64;
        }
    }
}

/// Horizontal anchor of a text box.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum HAlign {
    Left,
    Center,
    Right,
}

/// Draw `s` with its box's top edge at `y` and horizontal anchor at `x`.
pub(crate) fn draw_text(
    img: &mut Image,
    x: i64,
    y: i64,
    s: &str,
    scale: u32,
    color: Color,
    align: HAlign,
) {
    let w = text_width(s, scale) as i64;
    let x0 = match align {
        HAlign::Left => x,
        HAlign::Center => x - w / 2,
        HAlign::Right => x - w,
    };
    for_each_pixel(s, scale, |px, py| img.put(x0 + px, y + py, color));
}

/// Bold variant (each glyph drawn twice, one pixel apart).
pub(crate) fn draw_text_bold(
    img: &mut Image,
    x: i64,
    y: i64,
    s: &str,
    scale: u32,
    color: Color,
    align: HAlign,
) {
    let w = text_width(s, scale) as i64 + 1;
    let x0 = match align {
        HAlign::Left => x,
        HAlign::Center => x - w / 2,
        HAlign::Right => x - w,
    };
    for_each_pixel(s, scale, |px, py| {
        img.put(x0 + px, y + py, color);
        img.put(x0 + px + 1, y + py, color);
    });
}

/// Draw `s` rotated 90° counter-clockwise (reading bottom to top), vertically
/// centred on `cy`, with the left edge of the rotated box at `x`.
pub(crate) fn draw_text_vertical(
    img: &mut Image,
    x: i64,
    cy: i64,
    s: &str,
    scale: u32,
    color: Color,
) {
    let w = text_width(s, scale) as i64;
    let y_bottom = cy + w / 2;
    // A pixel at (px, py) of the horizontal layout goes to (x + py, y_bottom - px).
    for_each_pixel(s, scale, |px, py| img.put(x + py, y_bottom - px, color));
}
