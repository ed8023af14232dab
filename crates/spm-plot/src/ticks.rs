//! Tick placement and compact number formatting.
//!
//! Linear axes take plotters' "nice" 1-2-5 key points; logarithmic axes use
//! the decade / 1-2-5 selection below, because plotters' log coordinate gives
//! no key point at all on a range narrower than a decade (a convergence plot
//! between 2 and 8) and does not align thinned decades on 10^0. The labels
//! share one number of decimals and, for very large or small values, one
//! power-of-ten multiplier, which a per-value formatter cannot know.
//!
//! These functions are public so that callers (and tests) can see exactly which
//! ticks a panel will use; the renderer additionally thins ticks until their
//! labels do not overlap.

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;

/// `10^e`, correctly rounded (parsed from its decimal form, so exact for every
/// power that is representable and deterministic everywhere).
pub(crate) fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
}

/// `m * 10^e` as the nearest double (`decimal(3, -1) == 0.3`).
fn decimal(m: u32, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// Decimal exponent of |v| (floor(log10|v|)), robust to rounding; v must be finite and non-zero.
pub(crate) fn exponent10(v: f64) -> i32 {
    let s = format!("{:e}", v.abs());
    s.rsplit('e')
        .next()
        .and_then(|e| e.parse().ok())
        .unwrap_or(0)
}

/// The nearest double to `v` written with 15 significant digits: removes the
/// rounding noise of `k * step` (0.30000000000000004 -> 0.3).
fn snap(v: f64) -> f64 {
    let r: f64 = format!("{v:.14e}").parse().unwrap_or(v);
    r + 0.0 // normalise -0.0
}

/// Ticks made exact decimals: each is rounded to a tenth of the step's
/// leading digit (1.7e-18 -> 0 among ticks 0.005 apart).
fn snap_all(t: Vec<f64>) -> Vec<f64> {
    let step = match t.as_slice() {
        [a, b, ..] => snap(b - a).abs(),
        _ => return t.into_iter().map(snap).collect(),
    };
    if !(step > 0.0 && step.is_finite()) {
        return t.into_iter().map(snap).collect();
    }
    let e = exponent10(step) - 1;
    t.into_iter()
        .map(|v| {
            let k = (v / pow10(e)).round();
            let r: f64 = format!("{k}e{e}").parse().unwrap_or(v);
            if r.is_finite() {
                r + 0.0
            } else {
                snap(v)
            }
        })
        .collect()
}

/// "Nice" linear ticks in [lo, hi]: multiples of a 1-2-5 step, at most
/// `max_ticks` of them (plotters' key points of the range).
///
/// `linear_ticks(0.0, 7.0, 8) == [0, 1, 2, 3, 4, 5, 6, 7]`.
pub fn linear_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return Vec::new();
    }
    if hi == lo {
        return vec![lo];
    }
    let half = hi * 0.5 - lo * 0.5;
    if half <= lo.abs().max(hi.abs()) * 1e-13 {
        // a range of a few ulps has no nice step
        return vec![snap(lo * 0.5 + hi * 0.5)];
    }
    // Plotters' step search works on absolute sizes (a range narrower than
    // f64::EPSILON gets one key point, an infinite width never ends): hand it
    // the range scaled to a width between 1 and 20, and scale the ticks back.
    let k = pow10(exponent10(half).clamp(-300, 300));
    let (a, b) = (lo / k, hi / k);
    // the ends count up to a relative 1e-9 (plotters alone may drop one to rounding)
    let tol = (b - a) * 1e-9;
    let t = RangedCoordf64::from(a - tol..b + tol).key_points(max_ticks.max(2));
    let tol = half * 2e-9;
    snap_all(t.into_iter().map(|v| v * k).collect())
        .into_iter()
        .filter(|&v| v.is_finite() && v >= lo - tol && v <= hi + tol)
        .collect()
}

/// Ticks for a logarithmic axis over [lo, hi] (both > 0), at most `max_ticks`.
///
/// When the range spans three or more decades the ticks are powers of ten
/// (every 2nd, 3rd, 5th... decade when there are too many); for narrower
/// ranges 1-2-5 multiples (or 1..9 multiples) of powers of ten are used, and
/// as a last resort linear nice ticks.
///
/// `log_ticks(1e-3, 1e2, 8) == [1e-3, 1e-2, 1e-1, 1, 10, 100]`.
pub fn log_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    log_ticks_full(lo, hi, max_ticks).major
}

pub(crate) struct LogTicks {
    pub major: Vec<f64>,
    pub minor: Vec<f64>,
    /// true when the major ticks are all powers of ten
    pub decades: bool,
}

fn mult_set(lo: f64, hi: f64, mults: &[u32]) -> Vec<f64> {
    let e0 = exponent10(lo) - 1;
    let e1 = exponent10(hi) + 1;
    let mut out = Vec::new();
    for e in e0..=e1 {
        for &m in mults {
            let v = decimal(m, e);
            if v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12) {
                out.push(v);
            }
        }
    }
    out
}

pub(crate) fn log_ticks_full(lo: f64, hi: f64, max_ticks: usize) -> LogTicks {
    let none = LogTicks {
        major: Vec::new(),
        minor: Vec::new(),
        decades: false,
    };
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return none;
    }
    let n = max_ticks.max(2);
    let k0 = (lo.log10() - 1e-9).ceil() as i32;
    let k1 = (hi.log10() + 1e-9).floor() as i32;
    let ndec = if k1 >= k0 { (k1 - k0 + 1) as usize } else { 0 };
    let all19: Vec<u32> = (1..=9).collect();
    if ndec >= 3 {
        for stride in [1i32, 2, 3, 4, 5, 10, 20, 25, 50, 100] {
            let major: Vec<f64> = (k0..=k1)
                .filter(|k| k.rem_euclid(stride) == 0)
                .map(pow10)
                .collect();
            if major.len() <= n && major.len() >= 2 {
                let minor = if stride == 1 {
                    if ndec <= 12 {
                        mult_set(lo, hi, &[2, 3, 4, 5, 6, 7, 8, 9])
                    } else {
                        Vec::new()
                    }
                } else {
                    (k0..=k1)
                        .filter(|k| k.rem_euclid(stride) != 0)
                        .map(pow10)
                        .collect()
                };
                return LogTicks {
                    major,
                    minor,
                    decades: true,
                };
            }
        }
        return none;
    }
    let s125 = mult_set(lo, hi, &[1, 2, 5]);
    if s125.len() >= 3 && s125.len() <= n {
        let minor = mult_set(lo, hi, &[3, 4, 6, 7, 8, 9]);
        return LogTicks {
            major: s125,
            minor,
            decades: false,
        };
    }
    if ndec == 2 {
        let major: Vec<f64> = (k0..=k1).map(pow10).collect();
        return LogTicks {
            major,
            minor: mult_set(lo, hi, &[2, 3, 4, 5, 6, 7, 8, 9]),
            decades: true,
        };
    }
    let s19 = mult_set(lo, hi, &all19);
    if s19.len() >= 2 && s19.len() <= n {
        return LogTicks {
            major: s19,
            minor: Vec::new(),
            decades: false,
        };
    }
    if s125.len() >= 2 && s125.len() <= n {
        return LogTicks {
            major: s125,
            minor: Vec::new(),
            decades: false,
        };
    }
    let lin: Vec<f64> = linear_ticks(lo, hi, n)
        .into_iter()
        .filter(|&v| v > 0.0)
        .collect();
    LogTicks {
        major: lin,
        minor: Vec::new(),
        decades: false,
    }
}

/// Labels for linear ticks with a common number of decimals, plus an
/// optional common power-of-ten multiplier (returned as its exponent) used when
/// the ticks are very large (>= 1e5) or very small (< 1e-2).
///
/// `[0.0, 0.5, 1.0]` -> `(["0.0", "0.5", "1.0"], None)`;
/// `[0.0, 1e-6, 2e-6]` -> `(["0", "1", "2"], Some(-6))`.
pub fn linear_labels(ticks: &[f64]) -> (Vec<String>, Option<i32>) {
    if ticks.is_empty() {
        return (Vec::new(), None);
    }
    let maxabs = ticks.iter().fold(0.0f64, |a, &t| a.max(t.abs()));
    // resolution of the tick set: smallest positive gap (or the value itself)
    let mut step = f64::INFINITY;
    for w in ticks.windows(2) {
        let d = (w[1] - w[0]).abs();
        if d > 0.0 {
            step = step.min(d);
        }
    }
    if !step.is_finite() {
        step = if maxabs > 0.0 { maxabs } else { 1.0 };
    }
    // drop subtraction noise (0.09999999999999998 -> 0.1)
    step = format!("{:.9e}", step).parse().unwrap_or(step);
    // exponent of the last significant decimal of the step (handles 2.5-like steps too)
    let mut e_step = exponent10(step);
    let m = step / pow10(e_step);
    if (m - m.round()).abs() > 1e-6 {
        e_step -= 1;
    }
    let mult = if maxabs > 0.0 && !(1e-2..1e5).contains(&maxabs) {
        Some(exponent10(maxabs))
    } else {
        None
    };
    let shift = mult.unwrap_or(0);
    let decimals = (shift - e_step).max(0) as usize;
    let labels = ticks
        .iter()
        .map(|&t| {
            let v = if shift >= 0 {
                t / pow10(shift)
            } else {
                t * pow10(-shift)
            };
            clean_zero(format!("{:.*}", decimals, v))
        })
        .collect();
    (labels, mult)
}

fn clean_zero(s: String) -> String {
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Shortest readable form of one number: `0.5`, `100`, `1e-3`, `2.5e4`
/// (plain decimals for 1e-2 <= |v| < 1e4, otherwise `{mantissa}e{exp}`),
/// at most 6 significant digits.
pub fn format_compact(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let r: f64 = format!("{:.5e}", v).parse().unwrap_or(v);
    let a = r.abs();
    if (1e-2..1e4).contains(&a) {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}

/// Label of a power of ten on a log axis, with Unicode superscripts (`10⁻³`).
pub(crate) fn decade_label(v: f64) -> String {
    crate::text::plain(&format!("10^{{{}}}", exponent10(v)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_decimals() {
        assert_eq!(pow10(-3), 0.001);
        assert_eq!(pow10(2), 100.0);
        assert_eq!(decimal(3, -1), 0.3);
        assert_eq!(snap(0.1 + 0.2), 0.3);
        assert_eq!(
            snap_all(vec![-0.005, 1.7e-18, 0.005]),
            vec![-0.005, 0.0, 0.005]
        );
        assert_eq!(exponent10(999.9), 2);
        assert_eq!(exponent10(1000.0), 3);
        assert_eq!(exponent10(0.00099), -4);
        assert_eq!(decade_label(1e-3), "10⁻³");
    }
}
