//! `[lattice]` and `[kernel]`: the points of the box and the kernel that couples them.

use serde::{Deserialize, Serialize};

/// `n = 15` or `n = [40, 40, 3]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PointsPerSide {
    Same(usize),
    PerAxis([usize; 3]),
}

/// What `lattice.n` must be, for the messages.
const POINTS_PER_SIDE: &str =
    "an integer >= 2 (points per side, boundary included) or [nx, ny, nz]";

/// One count of points (`n = 15`, or an entry of `n = [40, 40, 3]`): an integer >= 0
/// (the range, >= 2, is checked with the lattice).
struct Count(usize);

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Count;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an integer >= 2 (points on that side, boundary included)")
            }
            fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<Count, E> {
                usize::try_from(n)
                    .map(Count)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(n), &self))
            }
            fn visit_i64<E: serde::de::Error>(self, n: i64) -> Result<Count, E> {
                match u64::try_from(n) {
                    Ok(n) => self.visit_u64(n),
                    Err(_) => Err(E::invalid_value(serde::de::Unexpected::Signed(n), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for PointsPerSide {
    /// An integer or an array of three; anything else is refused with what `lattice.n` takes
    /// (not serde's "did not match any variant of untagged enum").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, IgnoredAny, SeqAccess, Unexpected, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PointsPerSide;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(POINTS_PER_SIDE)
            }
            fn visit_u64<E: Error>(self, n: u64) -> Result<PointsPerSide, E> {
                usize::try_from(n)
                    .map(PointsPerSide::Same)
                    .map_err(|_| E::invalid_value(Unexpected::Unsigned(n), &self))
            }
            fn visit_i64<E: Error>(self, n: i64) -> Result<PointsPerSide, E> {
                match u64::try_from(n) {
                    Ok(n) => self.visit_u64(n),
                    Err(_) => Err(E::invalid_value(Unexpected::Signed(n), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PointsPerSide, A::Error> {
                let mut n = [0; 3];
                for (i, slot) in n.iter_mut().enumerate() {
                    match seq.next_element::<Count>()? {
                        Some(Count(k)) => *slot = k,
                        None => return Err(A::Error::invalid_length(i, &self)),
                    }
                }
                let mut len = 3;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len != 3 {
                    return Err(A::Error::invalid_length(len, &self));
                }
                Ok(PointsPerSide::PerAxis(n))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[lattice]`: exactly one of `n` (points per side, boundary included) or `spacing`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n: Option<PointsPerSide>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// Jitter amplitude as a fraction of the spacing (default 0: a regular lattice).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jitter: f64,
    /// Seed of the jitter stream (default 0).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub seed: u64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}
fn is_zero_u64(x: &u64) -> bool {
    *x == 0
}

/// Kernel families (one today; the trait in spm-assembly admits more).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelType {
    /// The cubic spline of eq. (39).
    CubicSpline,
}

/// `[kernel]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelSection {
    #[serde(rename = "type")]
    pub kind: KernelType,
    /// Smoothing length over the lattice spacing, h/dx; the support radius is 2h.
    pub h_over_dx: f64,
}
