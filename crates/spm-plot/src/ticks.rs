//! Tick placement ("nice" 1-2-5 steps, log decades) and compact number formatting.
//!
//! These functions are public so that callers (and tests) can see exactly which
//! ticks a panel will use; the renderer additionally thins ticks until their
//! labels do not overlap.

/// `10^e`, correctly rounded (parsed from its decimal form, so exact for every
/// power that is representable and deterministic everywhere).
pub(crate) fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
}

/// Decimal exponent of |v| (floor(log10|v|)), robust to rounding; v must be finite and non-zero.
pub(crate) fn exponent10(v: f64) -> i32 {
    let s = format!("{:e}", v.abs());
    s.rsplit('e')
        .next()
        .and_then(|e| e.parse().ok())
        .unwrap_or(0)
}

/// A tick step `mantissa * 10^exponent` with mantissa in {1, 2, 5}.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Step {
    m: u32,
    e: i32,
}

impl Step {
    /// The smallest nice step >= raw (raw > 0, finite).
    fn at_least(raw: f64) -> Step {
        let e = exponent10(raw);
        let f = raw / pow10(e);
        let tol = 1.0 + 1e-9;
        if f <= tol {
            Step { m: 1, e }
        } else if f <= 2.0 * tol {
            Step { m: 2, e }
        } else if f <= 5.0 * tol {
            Step { m: 5, e }
        } else {
            Step { m: 1, e: e + 1 }
        }
    }

    fn next(self) -> Step {
        match self.m {
            1 => Step { m: 2, e: self.e },
            2 => Step { m: 5, e: self.e },
            _ => Step {
                m: 1,
                e: self.e + 1,
            },
        }
    }

    fn value(self) -> f64 {
        self.m as f64 * pow10(self.e)
    }

    /// `k * step`, computed so that decimal steps give the nearest double
    /// (e.g. 3 * 0.1 -> 0.3, not 0.30000000000000004).
    fn tick(self, k: f64) -> f64 {
        let km = k * self.m as f64;
        let v = if self.e >= 0 || self.e < -300 {
            km * pow10(self.e)
        } else {
            km / pow10(-self.e)
        };
        v + 0.0 // normalise -0.0
    }
}

fn ticks_for(lo: f64, hi: f64, step: Step) -> Vec<f64> {
    let sv = step.value();
    if sv.is_nan() || sv <= 0.0 || sv.is_infinite() {
        return Vec::new();
    }
    let kmin = (lo / sv - 1e-9).ceil();
    let kmax = (hi / sv + 1e-9).floor();
    if !(kmin.is_finite() && kmax.is_finite()) || kmax < kmin || kmax - kmin > 10_000.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut k = kmin;
    while k <= kmax {
        let v = step.tick(k);
        if v.is_finite() {
            out.push(v);
        }
        k += 1.0;
    }
    out
}

/// "Nice" linear ticks in [lo, hi]: multiples of a 1-2-5 step, at most
/// `max_ticks` of them (and as many as possible under that bound).
///
/// `linear_ticks(0.0, 7.0, 8) == [0, 1, 2, 3, 4, 5, 6, 7]`.
pub fn linear_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    linear_ticks_step(lo, hi, max_ticks).0
}

fn linear_ticks_step(lo: f64, hi: f64, max_ticks: usize) -> (Vec<f64>, Option<Step>) {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return (Vec::new(), None);
    }
    if hi == lo {
        return (vec![lo], None);
    }
    let n = max_ticks.max(2);
    // start below the answer and coarsen until at most n ticks remain, so the
    // densest admissible 1-2-5 step wins
    let raw = ((hi * 0.5 - lo * 0.5) / (2 * n) as f64 * 2.0).min(f64::MAX);
    let mut step = Step::at_least(raw);
    for _ in 0..64 {
        let t = ticks_for(lo, hi, step);
        if t.len() <= n {
            return (t, Some(step));
        }
        step = step.next();
    }
    (Vec::new(), None)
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
            let v = Step { m: 1, e }.tick(m as f64);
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

/// Label of a power of ten on a log axis, using the `^{}` superscript markup.
pub(crate) fn decade_label(v: f64) -> String {
    format!("10^{{{}}}", exponent10(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps() {
        assert_eq!(Step::at_least(0.875), Step { m: 1, e: 0 });
        assert_eq!(Step::at_least(1.0), Step { m: 1, e: 0 });
        assert_eq!(Step::at_least(1.2), Step { m: 2, e: 0 });
        assert_eq!(Step::at_least(0.0068), Step { m: 1, e: -2 });
        assert_eq!(Step::at_least(0.0049), Step { m: 5, e: -3 });
        assert_eq!(Step { m: 1, e: -1 }.tick(3.0), 0.3);
    }

    #[test]
    fn pow10_exact() {
        assert_eq!(pow10(-3), 0.001);
        assert_eq!(pow10(2), 100.0);
        assert_eq!(exponent10(999.9), 2);
        assert_eq!(exponent10(1000.0), 3);
        assert_eq!(exponent10(0.00099), -4);
    }
}
