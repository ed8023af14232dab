//! The file format of a store entry:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SPMOPS\0\x1a` |
//! | 4 | format version, u32 LE ([`FORMAT_VERSION`]) |
//! | 2 + n | spm version: u16 LE length, UTF-8 |
//! | 32 | the key |
//! | 8 | payload length, u64 LE |
//! | 32 | BLAKE3 of every byte above (magic, format version, spm version, key, payload length) and of the payload |
//! | payload | bincode 2 (standard config, fixed-width integers, serde) of the stored value, decoded with a limit |
//!
//! The checksum binds the header to the payload: an entry whose key (or spm version) was
//! rewritten fails it like a flipped payload byte. (Format version 1 had the same layout
//! with a checksum of the payload alone; its files are refused by their version.)
//!
//! Every field is checked on load, in this order, and the first failure is reported: the
//! magic, the format version, the spm version (a file of another spm release is refused,
//! [`FormatError::SpmVersion`]), the payload length against the limit and the file's size,
//! the checksum; the key is compared by [`decode`] after the checksum. The payload is
//! decoded only after all of these match, and decoding goes through the validating
//! constructors of the sparse types, so no input produces a panic or garbage.

use crate::Key;
use serde::{de::DeserializeOwned, Serialize};

/// The magic number of operator entries.
pub const MAGIC: [u8; 8] = *b"SPMOPS\0\x1a";
/// The magic number of run checkpoints (same layout).
pub const CHECKPOINT_MAGIC: [u8; 8] = *b"SPMCKPT\x1a";
/// The current format version: 2 (1: the checksum covered the payload only).
pub const FORMAT_VERSION: u32 = 2;
/// The spm version this build writes and accepts.
pub const SPM_VERSION: &str = env!("CARGO_PKG_VERSION");
/// Largest payload ever decoded (bincode's limit), 64 GiB; a smaller limit is passed at
/// load time (the machine's memory).
pub const MAX_PAYLOAD: u64 = 64 << 30;

/// Why an entry could not be read.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum FormatError {
    #[error("the file is empty")]
    Empty,
    #[error("not an spm file of this kind (magic number {found:02x?}, expected {expected:02x?})")]
    BadMagic { found: Vec<u8>, expected: Vec<u8> },
    #[error("the file ends inside its header (at byte {at})")]
    TruncatedHeader { at: usize },
    #[error("written by store format v{found}, this spm reads v{FORMAT_VERSION}")]
    Version { found: u32 },
    #[error("written by spm {found}, this is spm {SPM_VERSION}")]
    SpmVersion { found: String },
    #[error("the entry's key {found} is not the expected {expected}")]
    KeyMismatch { found: String, expected: String },
    #[error("payload of {len} bytes is above the limit of {limit} bytes")]
    TooLarge { len: u64, limit: u64 },
    #[error(
        "payload of {expected} bytes announced, {found} bytes present (truncated or extended file)"
    )]
    Truncated { expected: u64, found: u64 },
    #[error(
        "checksum mismatch: the payload is corrupt or the header (key, spm version) was altered"
    )]
    Checksum,
    #[error("the payload does not decode: {0}")]
    Decode(String),
}

/// Header fields of an entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    pub version: u32,
    pub spm_version: String,
    pub key: Key,
    pub payload_len: u64,
}

/// Encodes `value` under `key` as an operator entry.
pub fn encode<T: Serialize>(key: &Key, value: &T) -> Vec<u8> {
    encode_as(&MAGIC, key, value)
}

/// Encodes `value` under `key` with the magic number `magic`.
pub fn encode_as<T: Serialize>(magic: &[u8; 8], key: &Key, value: &T) -> Vec<u8> {
    encode_written_by(magic, SPM_VERSION, key, value)
}

/// [`encode_as`] as spm `spm_version` writes it: for tests and tools that need a file of
/// another spm release (this build refuses to load it, [`FormatError::SpmVersion`]).
pub fn encode_written_by<T: Serialize>(
    magic: &[u8; 8],
    spm_version: &str,
    key: &Key,
    value: &T,
) -> Vec<u8> {
    let payload = bincode::serde::encode_to_vec(value, config()).expect("stored values encode");
    let spm = spm_version.as_bytes();
    let spm_len = u16::try_from(spm.len()).expect("an spm version of at most 65535 bytes");
    let mut out = Vec::with_capacity(payload.len() + 128);
    out.extend_from_slice(magic);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&spm_len.to_le_bytes());
    out.extend_from_slice(spm);
    out.extend_from_slice(&key.0);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    let sum = checksum(&out, &payload);
    out.extend_from_slice(sum.as_bytes());
    out.extend_from_slice(&payload);
    out
}

/// bincode's standard configuration with fixed-width integers (indices decode as fast as
/// they are read) and the decode limit.
fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_fixed_int_encoding()
        .with_limit::<{ MAX_PAYLOAD as usize }>()
}

/// The checksum of an entry: BLAKE3 of its header up to the checksum field (`header`:
/// magic, format version, spm version, key, payload length) followed by the payload, on all
/// cores for large payloads (the same hash either way).
fn checksum(header: &[u8], payload: &[u8]) -> blake3::Hash {
    let mut h = blake3::Hasher::new();
    h.update(header);
    if payload.len() < 1 << 20 {
        h.update(payload);
    } else {
        h.update_rayon(payload);
    }
    h.finalize()
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], FormatError> {
        if self.bytes.len() - self.at < n {
            return Err(FormatError::TruncatedHeader {
                at: self.bytes.len(),
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
}

/// Reads and checks the header of an operator entry; returns it and the payload.
pub fn split(bytes: &[u8], limit: u64) -> Result<(Header, &[u8]), FormatError> {
    split_as(&MAGIC, bytes, limit)
}

/// [`split`] for files with the magic number `expected`.
pub fn split_as<'a>(
    expected: &[u8; 8],
    bytes: &'a [u8],
    limit: u64,
) -> Result<(Header, &'a [u8]), FormatError> {
    if bytes.is_empty() {
        return Err(FormatError::Empty);
    }
    let mut r = Reader { bytes, at: 0 };
    let magic = r.take(8).map_err(|_| FormatError::BadMagic {
        found: bytes[..bytes.len().min(8)].to_vec(),
        expected: expected.to_vec(),
    })?;
    if magic != expected {
        return Err(FormatError::BadMagic {
            found: magic.to_vec(),
            expected: expected.to_vec(),
        });
    }
    let version = u32::from_le_bytes(r.take(4)?.try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(FormatError::Version { found: version });
    }
    let n = u16::from_le_bytes(r.take(2)?.try_into().expect("2 bytes")) as usize;
    let spm_version = String::from_utf8_lossy(r.take(n)?).into_owned();
    if spm_version != SPM_VERSION {
        return Err(FormatError::SpmVersion { found: spm_version });
    }
    let key = Key(r.take(32)?.try_into().expect("32 bytes"));
    let payload_len = u64::from_le_bytes(r.take(8)?.try_into().expect("8 bytes"));
    let header = &bytes[..r.at];
    let checksum: [u8; 32] = r.take(32)?.try_into().expect("32 bytes");
    let limit = limit.min(MAX_PAYLOAD);
    if payload_len > limit {
        return Err(FormatError::TooLarge {
            len: payload_len,
            limit,
        });
    }
    let rest = &bytes[r.at..];
    if rest.len() as u64 != payload_len {
        return Err(FormatError::Truncated {
            expected: payload_len,
            found: rest.len() as u64,
        });
    }
    if self::checksum(header, rest).as_bytes() != &checksum {
        return Err(FormatError::Checksum);
    }
    Ok((
        Header {
            version,
            spm_version,
            key,
            payload_len,
        },
        rest,
    ))
}

/// Checks `bytes` (header, key, size limit, checksum) and decodes the payload of an
/// operator entry.
pub fn decode<T: DeserializeOwned>(
    bytes: &[u8],
    expected: &Key,
    limit: u64,
) -> Result<(Header, T), FormatError> {
    decode_as(&MAGIC, bytes, expected, limit)
}

/// [`decode`] for files with the magic number `magic`.
pub fn decode_as<T: DeserializeOwned>(
    magic: &[u8; 8],
    bytes: &[u8],
    expected: &Key,
    limit: u64,
) -> Result<(Header, T), FormatError> {
    let (header, payload) = split_as(magic, bytes, limit)?;
    if header.key != *expected {
        return Err(FormatError::KeyMismatch {
            found: header.key.hex(),
            expected: expected.hex(),
        });
    }
    Ok((header, decode_payload(payload)?))
}

/// Decodes a payload whose header and checksum were checked: the whole of it, or an error
/// (the fuzz target `store` feeds it arbitrary bytes, as a corrupt entry whose checksum
/// happened to match would).
pub fn decode_payload<T: DeserializeOwned>(payload: &[u8]) -> Result<T, FormatError> {
    let (value, used) = bincode::serde::borrow_decode_from_slice(payload, config())
        .map_err(|e| FormatError::Decode(e.to_string()))?;
    if used != payload.len() {
        return Err(FormatError::Decode(format!(
            "{} trailing bytes after the payload",
            payload.len() - used
        )));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(key: &Key) -> Vec<u8> {
        encode(key, &vec![1.5f64, -2.0, 3.25])
    }

    fn load(bytes: &[u8], key: &Key) -> Result<Vec<f64>, FormatError> {
        decode::<Vec<f64>>(bytes, key, u64::MAX).map(|(_, v)| v)
    }

    /// The offset of the key: magic, format version, length-prefixed spm version.
    fn key_at(bytes: &[u8]) -> usize {
        14 + u16::from_le_bytes([bytes[12], bytes[13]]) as usize
    }

    #[test]
    fn an_entry_round_trips() {
        let key = Key([3; 32]);
        let (header, v) = decode::<Vec<f64>>(&entry(&key), &key, u64::MAX).unwrap();
        assert_eq!(v, [1.5, -2.0, 3.25]);
        assert_eq!(
            (header.version, header.spm_version.as_str()),
            (2, SPM_VERSION)
        );
    }

    #[test]
    fn the_checksum_covers_the_key_and_the_versions() {
        let (mine, theirs) = (Key([1; 32]), Key([2; 32]));
        // Another key's entry with its key rewritten.
        let mut bytes = entry(&theirs);
        let at = key_at(&bytes);
        bytes[at..at + 32].copy_from_slice(&mine.0);
        assert_eq!(load(&bytes, &mine), Err(FormatError::Checksum));
        // An entry of another spm release with its version rewritten to this one's.
        let other = "9".repeat(SPM_VERSION.len());
        let mut bytes = encode_written_by(&MAGIC, &other, &mine, &vec![1.0f64]);
        bytes[14..14 + other.len()].copy_from_slice(SPM_VERSION.as_bytes());
        assert_eq!(load(&bytes, &mine), Err(FormatError::Checksum));
        // A payload length field is covered as well (the payload then reads as truncated).
        let mut bytes = entry(&mine);
        bytes[at + 32] ^= 1;
        assert!(matches!(
            load(&bytes, &mine),
            Err(FormatError::Truncated { .. })
        ));
    }

    #[test]
    fn other_versions_are_refused_with_both_versions() {
        let key = Key([1; 32]);
        let mut bytes = entry(&key);
        bytes[8..12].copy_from_slice(&1u32.to_le_bytes());
        let e = load(&bytes, &key).unwrap_err();
        assert_eq!(e, FormatError::Version { found: 1 });
        assert_eq!(
            e.to_string(),
            "written by store format v1, this spm reads v2"
        );
        let bytes = encode_written_by(&MAGIC, "0.0.1", &key, &vec![1.0f64]);
        let e = load(&bytes, &key).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("written by spm 0.0.1, this is spm {SPM_VERSION}")
        );
    }
}
