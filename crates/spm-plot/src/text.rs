//! Text: the embedded DejaVu Sans font (drawn by plotters through `ab_glyph`)
//! and the `^{...}` / `_{...}` markup of titles, axis labels and legends.
//!
//! Plotters draws one string at one size; superscripts and subscripts are
//! therefore laid out here as runs of smaller text on a common baseline, the
//! one piece of text layout plotters does not offer. Strings that plotters
//! draws by itself (tick labels, legend entries) get the markup turned into
//! Unicode super- and subscript characters instead, which the font has.

use crate::{Color, PlotError};
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    register_font, FontDesc, FontFamily, FontStyle, FontTransform, RGBColor, TextStyle,
};
use std::sync::OnceLock;

/// The family name the embedded font is registered under (unique, so that no
/// other font registered in the process can replace it).
const FAMILY: &str = "spm-plot DejaVu Sans";

/// DejaVu Sans 2.37 (see `fonts/LICENSE`).
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Register the embedded font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static READY: OnceLock<bool> = OnceLock::new();
    let ok = *READY.get_or_init(|| register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Draw(
            "the embedded font could not be loaded".into(),
        ))
    }
}

/// The embedded font at `px` pixels (ascent + descent).
pub(crate) fn font(px: f64) -> FontDesc<'static> {
    // a failure shows as zero widths here and as an error of the first drawing
    let _ = ensure_font();
    FontDesc::new(FontFamily::Name(FAMILY), px, FontStyle::Normal)
}

/// A plotters text style of the embedded font.
pub(crate) fn style(px: f64, c: Color) -> TextStyle<'static> {
    font(px).color(&rgb(c))
}

pub(crate) fn rgb(c: Color) -> RGBColor {
    RGBColor(c.r, c.g, c.b)
}

/// Advance width in pixels of plain text (no markup).
pub(crate) fn plain_width(s: &str, px: f64) -> i64 {
    if s.is_empty() {
        return 0;
    }
    font(px).box_size(s).map(|(w, _)| w as i64).unwrap_or(0)
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Level {
    Normal,
    Sup,
    Sub,
}

/// Split a string into runs of (level, text) according to the `^{}` / `_{}`
/// markup; a `^` or `_` not followed by a closed brace group is literal.
fn runs(s: &str) -> Vec<(Level, String)> {
    let mut out: Vec<(Level, String)> = Vec::new();
    let chars: Vec<char> = s.chars().collect();
    let mut cur = String::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if (c == '^' || c == '_') && chars.get(i + 1) == Some(&'{') {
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

/// Size of a run relative to the line's size.
const SCRIPT: f64 = 0.72;

fn run_px(level: Level, px: f64) -> f64 {
    match level {
        Level::Normal => px,
        _ => px * SCRIPT,
    }
}

/// Baseline of a run below the top of the line box.
fn run_baseline(level: Level, px: f64) -> f64 {
    let base = 0.78 * px;
    match level {
        Level::Normal => base,
        Level::Sup => base - 0.36 * px,
        Level::Sub => base + 0.16 * px,
    }
}

/// Width in pixels of marked-up text at `px`.
pub(crate) fn width(s: &str, px: f64) -> i64 {
    runs(s)
        .iter()
        .map(|(l, t)| plain_width(t, run_px(*l, px)))
        .sum()
}

/// Horizontal alignment of a text anchor.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Align {
    Left,
    Center,
    Right,
}

/// Draw marked-up text. `at` is the top of the line box, at the left edge,
/// centre or right edge of the text as `align` says. With `vertical` the text
/// reads upwards: `at.0` is then the left edge of the (rotated) line box and
/// `at.1` the point of the text that `align` names, measured along it.
pub(crate) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &str,
    px: f64,
    c: Color,
    at: (i64, i64),
    align: Align,
    vertical: bool,
) -> Result<(), PlotError> {
    let total = width(s, px);
    let start = match align {
        Align::Left => 0,
        Align::Center => -total / 2,
        Align::Right => -total,
    };
    let mut pen = start;
    for (level, t) in runs(s) {
        let rpx = run_px(level, px);
        // plotters puts the baseline of text anchored at its top `size / 2` below it
        let top = (run_baseline(level, px) - rpx / 2.0).round() as i64;
        let mut st = style(rpx, c).pos(Pos::new(HPos::Left, VPos::Top));
        let pos = if vertical {
            st = st.transform(FontTransform::Rotate270);
            (at.0 + top, at.1 - pen)
        } else {
            (at.0 + pen, at.1 + top)
        };
        area.draw_text(&t, &st, (pos.0 as i32, pos.1 as i32))
            .map_err(draw_err)?;
        pen += plain_width(&t, rpx);
    }
    Ok(())
}

pub(crate) fn draw_err<E: std::error::Error + Send + Sync>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn superscript(c: char) -> Option<char> {
    Some(match c {
        '0' => '⁰',
        '1' => '¹',
        '2' => '²',
        '3' => '³',
        '4'..='9' => char::from_u32(0x2070 + c as u32 - '0' as u32)?,
        '+' => '⁺',
        '-' | '−' => '⁻',
        '=' => '⁼',
        '(' => '⁽',
        ')' => '⁾',
        'n' => 'ⁿ',
        'i' => 'ⁱ',
        _ => return None,
    })
}

fn subscript(c: char) -> Option<char> {
    Some(match c {
        '0'..='9' => char::from_u32(0x2080 + c as u32 - '0' as u32)?,
        '+' => '₊',
        '-' | '−' => '₋',
        '=' => '₌',
        '(' => '₍',
        ')' => '₎',
        'a' => 'ₐ',
        'e' => 'ₑ',
        'o' => 'ₒ',
        'x' => 'ₓ',
        'i' => 'ᵢ',
        'r' => 'ᵣ',
        'u' => 'ᵤ',
        'v' => 'ᵥ',
        _ => return None,
    })
}

/// Marked-up text as one plain string: scripts become Unicode super- or
/// subscript characters where every character has one, and `^x` / `_x` (or
/// `^(xy)`) otherwise.
pub(crate) fn plain(s: &str) -> String {
    let mut out = String::new();
    for (level, t) in runs(s) {
        let (map, mark): (fn(char) -> Option<char>, char) = match level {
            Level::Normal => {
                out.push_str(&t);
                continue;
            }
            Level::Sup => (superscript, '^'),
            Level::Sub => (subscript, '_'),
        };
        match t.chars().map(map).collect::<Option<String>>() {
            Some(u) => out.push_str(&u),
            None if t.chars().count() == 1 => {
                out.push(mark);
                out.push_str(&t);
            }
            None => {
                out.push(mark);
                out.push('(');
                out.push_str(&t);
                out.push(')');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_runs_and_plain_forms() {
        assert_eq!(
            runs("v_{x} [m/s^{2}]"),
            vec![
                (Level::Normal, "v".into()),
                (Level::Sub, "x".into()),
                (Level::Normal, " [m/s".into()),
                (Level::Sup, "2".into()),
                (Level::Normal, "]".into()),
            ]
        );
        assert_eq!(runs("a^b_{c"), vec![(Level::Normal, "a^b_{c".into())]);
        assert_eq!(plain("10^{-12}"), "10⁻¹²");
        assert_eq!(plain("L_{2} error"), "L₂ error");
        assert_eq!(plain("v_{z}"), "v_z");
        assert_eq!(plain("M^{-1}K"), "M⁻¹K");
        assert_eq!(plain("e^{ikx}"), "e^(ikx)");
    }

    /// The pixels of one character drawn at 20 px.
    fn glyph_pixels(c: char) -> Vec<u8> {
        use plotters::prelude::{BitMapBackend, IntoDrawingArea};
        let mut buf = vec![255u8; 40 * 40 * 3];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (40, 40)).into_drawing_area();
            draw(
                &area,
                &c.to_string(),
                20.0,
                Color::BLACK,
                (10, 10),
                Align::Left,
                false,
            )
            .unwrap();
        }
        buf
    }

    #[test]
    fn the_font_has_every_script_character() {
        ensure_font().unwrap();
        // a character the font lacks is drawn as its "missing glyph" box
        let missing = glyph_pixels('\u{10FFFD}');
        assert!(missing.iter().any(|&b| b < 128));
        for c in "⁰¹²³⁴⁵⁶⁷⁸⁹⁺⁻⁼⁽⁾ⁿⁱ₀₁₂₃₄₅₆₇₈₉₊₋₌₍₎ₐₑₒₓᵢᵣᵤᵥ×µ±λωΔ²".chars()
        {
            let px = glyph_pixels(c);
            assert!(px.iter().any(|&b| b < 200), "{c} draws nothing");
            assert_ne!(px, missing, "{c} is not in the font");
        }
        assert!(width("x^{2}", 20.0) < plain_width("x2", 20.0));
    }
}
