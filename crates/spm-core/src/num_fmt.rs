//! Numbers as messages show them.

use std::fmt;

/// An `f64` in the shortest form that reads back to the same value: plain decimal
/// (`0.5`, `7`, `123456.75`) for magnitudes in [1e-5, 1e16), scientific beyond (`1e300`,
/// `2.5e-7`), where `{}` of an `f64` would print every digit of the integer or the leading
/// zeros (1e300 as 301 digits); `NaN`, `inf` and `-inf` as such.
///
/// ```
/// use spm_core::Num;
/// assert_eq!(Num(1e300).to_string(), "1e300");
/// assert_eq!(Num(-2.5e-7).to_string(), "-2.5e-7");
/// assert_eq!(Num(7.0).to_string(), "7");
/// assert_eq!(Num(0.1).to_string(), "0.1");
/// assert_eq!(Num(f64::INFINITY).to_string(), "inf");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x.is_finite() && x != 0.0 && !(1e-5..1e16).contains(&a) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

/// A 3-vector of [`Num`]s, `[a, b, c]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num3(pub [f64; 3]);

impl fmt::Display for Num3 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b, c] = self.0;
        write!(f, "[{}, {}, {}]", Num(a), Num(b), Num(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_round_trip_in_either_notation() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.5,
            1e-5,
            9.99e15,
            1e16,
            1e300,
            1e-300,
            5e-324,
            0.1 + 0.2,
            -1.7976931348623157e308,
        ] {
            let s = Num(x).to_string();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(Num(1e16).to_string(), "1e16");
        assert_eq!(Num(123456.75).to_string(), "123456.75");
        assert_eq!(Num(f64::NAN).to_string(), "NaN");
        assert_eq!(Num3([0.0, 1e-300, 2.5]).to_string(), "[0, 1e-300, 2.5]");
    }
}
