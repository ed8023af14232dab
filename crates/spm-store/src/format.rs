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
//! rewritten fails it like a flipped payload byte. The large arrays of the payload are
//! sequences of byte strings of at most 1 MiB (`spm_core::blob`), so that [`write_file_as`]
//! and [`read_file_as`] stream an entry without a second copy of it in memory. (Format
//! version 2 had each array as one byte string, version 1 a checksum of the payload alone;
//! their files are refused by their version.)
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
/// The current format version: 3 (2: arrays as one byte string each; 1: the checksum
/// covered the payload only).
pub const FORMAT_VERSION: u32 = 3;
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
    let mut out = header_bytes(magic, spm_version, key, payload.len() as u64);
    out.reserve(payload.len() + 32);
    let sum = checksum(&out, &payload);
    out.extend_from_slice(sum.as_bytes());
    out.extend_from_slice(&payload);
    out
}

/// The header's bytes up to the checksum.
fn header_bytes(magic: &[u8; 8], spm_version: &str, key: &Key, payload_len: u64) -> Vec<u8> {
    let spm = spm_version.as_bytes();
    let spm_len = u16::try_from(spm.len()).expect("an spm version of at most 65535 bytes");
    let mut out = Vec::with_capacity(128);
    out.extend_from_slice(magic);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&spm_len.to_le_bytes());
    out.extend_from_slice(spm);
    out.extend_from_slice(&key.0);
    out.extend_from_slice(&payload_len.to_le_bytes());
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
    let (header, at, checksum) = parse_header(expected, bytes, limit, bytes.len() as u64)?;
    let rest = &bytes[at..];
    if self::checksum(&bytes[..at - 32], rest).as_bytes() != &checksum {
        return Err(FormatError::Checksum);
    }
    Ok((header, rest))
}

/// The header at the start of `bytes` (a whole file, or its first bytes: at least
/// [`MAX_HEADER`] of them when the file is longer) of a file of `file_len` bytes, checked up
/// to the checksum (magic, versions, the payload length against `limit` and `file_len`):
/// the header, where its payload starts, and the checksum it records.
fn parse_header(
    expected: &[u8; 8],
    bytes: &[u8],
    limit: u64,
    file_len: u64,
) -> Result<(Header, usize, [u8; 32]), FormatError> {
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
    let checksum: [u8; 32] = r.take(32)?.try_into().expect("32 bytes");
    let limit = limit.min(MAX_PAYLOAD);
    if payload_len > limit {
        return Err(FormatError::TooLarge {
            len: payload_len,
            limit,
        });
    }
    let found = file_len - r.at as u64;
    if found != payload_len {
        return Err(FormatError::Truncated {
            expected: payload_len,
            found,
        });
    }
    let header = Header {
        version,
        spm_version,
        key,
        payload_len,
    };
    Ok((header, r.at, checksum))
}

/// The longest header: magic, format version, a 65535-byte spm version, key, payload length
/// and checksum.
pub const MAX_HEADER: usize = 8 + 4 + 2 + 65535 + 32 + 8 + 32;

/// A file's load error: reading it, or its content.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Format(#[from] FormatError),
}

/// [`decode_as`] from a file, without holding its bytes: the header is checked as there, the
/// checksum computed over the file in 8 MiB pieces, the key compared, and only then the
/// payload decoded straight from the file (one chunk of each stored array in memory at a
/// time, `spm_core::blob`), to its last byte.
pub fn read_file_as<T: DeserializeOwned>(
    magic: &[u8; 8],
    file: &mut std::fs::File,
    expected: &Key,
    limit: u64,
) -> Result<(Header, T), ReadError> {
    use std::io::{Read, Seek, SeekFrom};
    let file_len = file.metadata()?.len();
    let mut head = Vec::with_capacity(MAX_HEADER);
    (&mut *file)
        .take(MAX_HEADER as u64)
        .read_to_end(&mut head)?;
    let (header, at, sum) = parse_header(magic, &head, limit, file_len)?;
    let mut h = blake3::Hasher::new();
    h.update(&head[..at - 32]);
    file.seek(SeekFrom::Start(at as u64))?;
    let mut piece = vec![0u8; 8 << 20];
    loop {
        let got = file.read(&mut piece)?;
        if got == 0 {
            break;
        }
        h.update_rayon(&piece[..got]);
    }
    drop(piece);
    if h.finalize().as_bytes() != &sum {
        return Err(FormatError::Checksum.into());
    }
    if header.key != *expected {
        return Err(FormatError::KeyMismatch {
            found: header.key.hex(),
            expected: expected.hex(),
        }
        .into());
    }
    file.seek(SeekFrom::Start(at as u64))?;
    let mut payload =
        std::io::BufReader::with_capacity(1 << 20, (&mut *file).take(header.payload_len));
    let value = bincode::serde::decode_from_std_read(&mut payload, config())
        .map_err(|e| FormatError::Decode(e.to_string()))?;
    let trailing = payload.read_to_end(&mut Vec::new())?;
    if trailing != 0 {
        return Err(
            FormatError::Decode(format!("{trailing} trailing bytes after the payload")).into(),
        );
    }
    Ok((header, value))
}

/// Writes `value` as a file of this format to `out` without holding its encoding: the
/// payload's length is counted by a first encoding pass, the header written with a
/// placeholder checksum, the payload streamed to the file through the checksum, and the
/// checksum written last. The bytes equal [`encode_as`]'s.
pub fn write_file_as<T: Serialize>(
    magic: &[u8; 8],
    out: &mut std::fs::File,
    key: &Key,
    value: &T,
) -> std::io::Result<u64> {
    use std::io::{Seek, SeekFrom, Write};
    let mut size = bincode::enc::write::SizeWriter::default();
    bincode::serde::encode_into_writer(value, &mut size, config())
        .map_err(std::io::Error::other)?;
    let payload_len = size.bytes_written as u64;
    let head = header_bytes(magic, SPM_VERSION, key, payload_len);
    out.write_all(&head)?;
    out.write_all(&[0u8; 32])?;
    let mut h = blake3::Hasher::new();
    h.update(&head);
    {
        let mut tee = Tee {
            out: std::io::BufWriter::with_capacity(1 << 20, &mut *out),
            hash: &mut h,
        };
        bincode::serde::encode_into_std_write(value, &mut tee, config())
            .map_err(std::io::Error::other)?;
        tee.out.flush()?;
    }
    out.seek(SeekFrom::Start(head.len() as u64))?;
    out.write_all(h.finalize().as_bytes())?;
    Ok(head.len() as u64 + 32 + payload_len)
}

/// Writes to a file and hashes what it writes.
struct Tee<'a, W: std::io::Write> {
    out: W,
    hash: &'a mut blake3::Hasher,
}

impl<W: std::io::Write> std::io::Write for Tee<'_, W> {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let n = self.out.write(b)?;
        self.hash.update(&b[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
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
            (FORMAT_VERSION, SPM_VERSION)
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
            "written by store format v1, this spm reads v3"
        );
        let bytes = encode_written_by(&MAGIC, "0.0.1", &key, &vec![1.0f64]);
        let e = load(&bytes, &key).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("written by spm 0.0.1, this is spm {SPM_VERSION}")
        );
    }
}
