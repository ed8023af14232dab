//! Arrays serialised as one little-endian byte string (`serde` `bytes`), so that binary
//! formats such as bincode write and read them at memory speed instead of element by
//! element. Used with `#[serde(with = "...")]` on the large arrays of the stored operators.

use serde::de::{Error, SeqAccess, Visitor};
use serde::{Deserializer, Serializer};
use std::fmt;

fn chunks<'a, const W: usize, E: Error>(
    b: &'a [u8],
    what: &str,
) -> Result<std::slice::ChunksExact<'a, u8>, E> {
    if b.len() % W != 0 {
        return Err(E::custom(format!(
            "{what}: {} bytes is not a whole number of {W}-byte values",
            b.len()
        )));
    }
    Ok(b.chunks_exact(W))
}

/// Converts the byte string straight into the target vector (borrowed bytes are read in
/// place, so a slice decoder copies the data once).
struct Into<T, const W: usize>(fn(&[u8]) -> T, &'static str);

impl<'de, T, const W: usize> Visitor<'de> for Into<T, W> {
    type Value = Vec<T>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a byte string of {W}-byte values ({})", self.1)
    }
    fn visit_bytes<E: Error>(self, v: &[u8]) -> Result<Vec<T>, E> {
        Ok(chunks::<W, E>(v, self.1)?.map(self.0).collect())
    }
    fn visit_borrowed_bytes<E: Error>(self, v: &'de [u8]) -> Result<Vec<T>, E> {
        self.visit_bytes(v)
    }
    fn visit_byte_buf<E: Error>(self, v: Vec<u8>) -> Result<Vec<T>, E> {
        self.visit_bytes(&v)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut v: Vec<u8> = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 20));
        while let Some(b) = seq.next_element()? {
            v.push(b);
        }
        self.visit_bytes(&v)
    }
}

macro_rules! blob {
    ($name:ident, $t:ty, $w:expr, $to:expr, $from:expr) => {
        pub mod $name {
            use super::*;
            pub fn serialize<S: Serializer>(v: &[$t], s: S) -> Result<S::Ok, S::Error> {
                let mut b = Vec::with_capacity(v.len() * $w);
                for x in v {
                    b.extend_from_slice(&$to(x));
                }
                s.serialize_bytes(&b)
            }
            pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<$t>, D::Error> {
                d.deserialize_bytes(Into::<$t, $w>($from, stringify!($name)))
            }
        }
    };
}

fn f64_le(c: &[u8]) -> f64 {
    f64::from_le_bytes(c.try_into().expect("8 bytes"))
}

blob!(f64s, f64, 8, |x: &f64| x.to_le_bytes(), f64_le);
blob!(u32s, u32, 4, |x: &u32| x.to_le_bytes(), |c: &[u8]| {
    u32::from_le_bytes(c.try_into().expect("4 bytes"))
});
blob!(
    usizes,
    usize,
    8,
    |x: &usize| (*x as u64).to_le_bytes(),
    |c: &[u8]| u64::from_le_bytes(c.try_into().expect("8 bytes")) as usize
);
blob!(
    f64x9s,
    [f64; 9],
    72,
    |x: &[f64; 9]| {
        let mut o = [0u8; 72];
        for (i, v) in x.iter().enumerate() {
            o[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
        }
        o
    },
    |c: &[u8]| std::array::from_fn(|i| f64_le(&c[8 * i..8 * i + 8]))
);
blob!(
    f64x3s,
    [f64; 3],
    24,
    |x: &[f64; 3]| {
        let mut o = [0u8; 24];
        for (i, v) in x.iter().enumerate() {
            o[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
        }
        o
    },
    |c: &[u8]| std::array::from_fn(|i| f64_le(&c[8 * i..8 * i + 8]))
);

/// An optional `Vec<f64>` as a byte string.
pub mod opt_f64s {
    use super::*;
    use serde::{Deserialize, Serialize};
    #[derive(Serialize)]
    struct Borrowed<'a>(#[serde(with = "super::f64s")] &'a [f64]);
    #[derive(Deserialize)]
    struct Owned(#[serde(with = "super::f64s")] Vec<f64>);
    pub fn serialize<S: Serializer>(v: &Option<Vec<f64>>, s: S) -> Result<S::Ok, S::Error> {
        v.as_deref().map(Borrowed).serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
        Ok(Option::<Owned>::deserialize(d)?.map(|w| w.0))
    }
}
