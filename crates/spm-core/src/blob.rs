//! Arrays serialised as a sequence of little-endian byte strings (`serde` `bytes`) of at
//! most [`CHUNK_BYTES`] each, so that binary formats such as bincode write and read them at
//! memory speed instead of element by element, and a writer or a reader of a file holds one
//! chunk besides the array (not a second copy of it). Used with `#[serde(with = "...")]` on
//! the large arrays of the stored operators.

use serde::de::{Error, SeqAccess, Visitor};
use serde::{Deserializer, Serializer};
use std::fmt;

/// Bytes per chunk of a stored array: the most a reader or writer holds besides the array.
pub const CHUNK_BYTES: usize = 1 << 20;

/// A chunk of an array's bytes, serialised as one byte string.
struct Chunk<'a>(&'a [u8]);

impl serde::Serialize for Chunk<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(self.0)
    }
}

/// Serialises `v` as a sequence of byte strings of at most [`CHUNK_BYTES`] each, `to`
/// writing one value's `W` little-endian bytes.
fn serialize_chunks<T, S: Serializer, const W: usize>(
    v: &[T],
    to: fn(&T) -> [u8; W],
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let per = (CHUNK_BYTES / W).max(1);
    let mut seq = s.serialize_seq(Some(v.len().div_ceil(per)))?;
    let mut b = Vec::with_capacity(per.min(v.len()) * W);
    for c in v.chunks(per) {
        b.clear();
        for x in c {
            b.extend_from_slice(&to(x));
        }
        seq.serialize_element(&Chunk(&b))?;
    }
    seq.end()
}

/// Appends the values of one byte string (a whole number of `W`-byte values) to a vector.
struct Append<'v, T, const W: usize> {
    out: &'v mut Vec<T>,
    from: fn(&[u8]) -> T,
    what: &'static str,
}

impl<'de, T, const W: usize> serde::de::DeserializeSeed<'de> for Append<'_, T, W> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_bytes(self)
    }
}

impl<'de, T, const W: usize> Visitor<'de> for Append<'_, T, W> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a byte string of {W}-byte values ({})", self.what)
    }
    fn visit_bytes<E: Error>(self, v: &[u8]) -> Result<(), E> {
        if v.len() % W != 0 {
            return Err(E::custom(format!(
                "{}: {} bytes is not a whole number of {W}-byte values",
                self.what,
                v.len()
            )));
        }
        self.out.extend(v.chunks_exact(W).map(self.from));
        Ok(())
    }
    fn visit_borrowed_bytes<E: Error>(self, v: &'de [u8]) -> Result<(), E> {
        self.visit_bytes(v)
    }
    fn visit_byte_buf<E: Error>(self, v: Vec<u8>) -> Result<(), E> {
        self.visit_bytes(&v)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut v: Vec<u8> = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 20));
        while let Some(b) = seq.next_element()? {
            v.push(b);
        }
        self.visit_bytes(&v)
    }
}

/// Reads the sequence of chunks into one vector: a reader holds one chunk at a time besides
/// the vector (whose growth maps fresh pages, so its resident size is its length).
struct Chunks<T, const W: usize>(fn(&[u8]) -> T, &'static str);

impl<'de, T, const W: usize> Visitor<'de> for Chunks<T, W> {
    type Value = Vec<T>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a sequence of byte strings of {W}-byte values ({})",
            self.1
        )
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut out = Vec::new();
        while seq
            .next_element_seed(Append::<T, W> {
                out: &mut out,
                from: self.0,
                what: self.1,
            })?
            .is_some()
        {}
        Ok(out)
    }
}

macro_rules! blob {
    ($name:ident, $t:ty, $w:expr, $to:expr, $from:expr) => {
        pub mod $name {
            use super::*;
            pub fn serialize<S: Serializer>(v: &[$t], s: S) -> Result<S::Ok, S::Error> {
                serialize_chunks::<$t, S, $w>(v, $to, s)
            }
            pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<$t>, D::Error> {
                d.deserialize_seq(Chunks::<$t, $w>($from, stringify!($name)))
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
