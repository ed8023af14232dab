//! SAC binary seismograms (the Seismic Analysis Code's format, header version NVHDR = 6):
//! one evenly sampled trace per file, read by SAC (`read`), ObsPy
//! (`obspy.read(path, format="SAC")`) and most seismology tools.
//!
//! A file is a header of 158 32-bit words — 70 floats (words 0–69), 40 integers and
//! logicals (words 70–109) and 192 bytes of text (bytes 440–631: 8-character fields, the
//! event name 16) — followed by NPTS 32-bit float samples. spm writes little-endian files
//! (SAC reads either byte order). Every header field spm does not set holds the format's
//! undefined value: −12345.0, −12345, or the text `-12345  `.
//!
//! What spm sets ([`SacHeader`]):
//!
//! | field | value |
//! |---|---|
//! | DELTA, B, E, NPTS | the sampling interval, the first sample's time, B + (NPTS − 1)·DELTA, the samples |
//! | DEPMIN, DEPMAX, DEPMEN | of the samples as written (32-bit) |
//! | NVHDR, IFTYPE, LEVEN | 6, ITIME (1), true |
//! | IDEP | IDISP (6) or IVEL (7), [`Quantity`] |
//! | KSTNM, KNETWK, KCMPNM | station (≤ 8 characters), network (or undefined), component |
//! | USER0–USER2, KUSER0–KUSER2 | the station's Cartesian position x, y, z, labelled `x`, `y`, `z` |
//! | STEL, STDP | 0 and the depth below the free surface, when the caller gives one |
//! | LPSPOL, LOVROK, LCALDA | false, true, false |
//!
//! Times are the run's own clock (t = 0 when it starts): the reference date (NZYEAR …
//! NZMSEC) and IZTYPE stay undefined, and B is the first sample's t (ObsPy then starts the
//! trace at 1970-01-01T00:00:00 + B). STLA, STLO, EVLA, EVLO stay undefined because spm's
//! coordinates are Cartesian, not geographic, and LCALDA is false so that no reader
//! computes DIST, AZ, BAZ or GCARC from them; CMPAZ and CMPINC stay undefined because a
//! scene's axes have no compass direction.

use std::path::{Path, PathBuf};

/// The header version spm writes.
pub const NVHDR: i32 = 6;
/// Words of the header (70 floats, 40 integers, 192 bytes of text as 48 words).
pub const HEADER_WORDS: usize = 158;
/// Bytes of the header.
pub const HEADER_BYTES: usize = 4 * HEADER_WORDS;
/// The undefined value of a float field.
pub const FNULL: f32 = -12345.0;
/// The undefined value of an integer field.
pub const INULL: i32 = -12345;
/// The undefined value of an 8-character text field.
pub const KNULL: &[u8; 8] = b"-12345  ";
/// The longest text an 8-character field holds (KSTNM, KNETWK, KCMPNM, KUSERn).
pub const TEXT_LEN: usize = 8;

/// Word indices (from 0, over the whole header) of the fields spm writes: floats in words
/// 0–69, integers and logicals in words 70–109, as the SAC manual's header table numbers
/// them.
pub mod word {
    pub const DELTA: usize = 0;
    pub const DEPMIN: usize = 1;
    pub const DEPMAX: usize = 2;
    pub const B: usize = 5;
    pub const E: usize = 6;
    pub const STEL: usize = 33;
    pub const STDP: usize = 34;
    pub const USER0: usize = 40;
    pub const USER1: usize = 41;
    pub const USER2: usize = 42;
    pub const DEPMEN: usize = 56;
    pub const NVHDR: usize = 76;
    pub const NPTS: usize = 79;
    pub const IFTYPE: usize = 85;
    pub const IDEP: usize = 86;
    pub const LEVEN: usize = 105;
    pub const LPSPOL: usize = 106;
    pub const LOVROK: usize = 107;
    pub const LCALDA: usize = 108;
    /// The first integer word (NZYEAR).
    pub const FIRST_INT: usize = 70;
    /// The first text word (KSTNM, byte 440).
    pub const FIRST_TEXT: usize = 110;
}

/// Byte offsets of the text fields spm writes (8 bytes each).
pub mod byte {
    pub const KSTNM: usize = 440;
    pub const KUSER0: usize = 576;
    pub const KUSER1: usize = 584;
    pub const KUSER2: usize = 592;
    pub const KCMPNM: usize = 600;
    pub const KNETWK: usize = 608;
}

/// Enumerated values of the header (the SAC manual's table of enumerated fields).
pub mod enumerated {
    /// IFTYPE: a time series.
    pub const ITIME: i32 = 1;
    /// IDEP: displacement.
    pub const IDISP: i32 = 6;
    /// IDEP: velocity.
    pub const IVEL: i32 = 7;
}

/// What a trace's samples are (IDEP). SAC names nm, nm/s as the units of IDISP and IVEL;
/// spm's samples are in the scene's own units, unscaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// IDEP = IDISP.
    Displacement,
    /// IDEP = IVEL.
    Velocity,
}

impl Quantity {
    /// The IDEP value.
    pub fn idep(self) -> i32 {
        match self {
            Quantity::Displacement => enumerated::IDISP,
            Quantity::Velocity => enumerated::IVEL,
        }
    }
}

/// The header fields of one trace that spm sets; every other field is undefined.
#[derive(Clone, Debug, PartialEq)]
pub struct SacHeader<'a> {
    /// DELTA: the sampling interval (> 0).
    pub delta: f64,
    /// B: the time of the first sample.
    pub b: f64,
    /// IDEP.
    pub quantity: Quantity,
    /// KSTNM: at most 8 ASCII characters ([`station_name`] shortens a longer name).
    pub station: &'a str,
    /// KNETWK (undefined when `None`): at most 8 ASCII characters.
    pub network: Option<&'a str>,
    /// KCMPNM: at most 8 ASCII characters.
    pub component: &'a str,
    /// USER0, USER1, USER2: the station's x, y, z (KUSER0–2 `x`, `y`, `z`).
    pub position: [f64; 3],
    /// STDP, the depth below the free surface, with STEL = 0 (both undefined when `None`).
    pub depth: Option<f64>,
}

/// Why a trace cannot be written as SAC.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SacError {
    /// The samples' times are not B + k·DELTA.
    #[error(
        "the samples are not evenly spaced: sample {index} is at t = {t}, expected {expected} \
         (B + {index}·DELTA, DELTA = {delta}); SAC holds evenly sampled traces only"
    )]
    Uneven {
        index: usize,
        t: f64,
        expected: f64,
        delta: f64,
    },
    /// A value a 32-bit float of the format cannot hold.
    #[error(
        "{what} = {value:e}: not representable in SAC's 32-bit floats (finite, at most \
         {max:e} in magnitude{positive})",
        max = f32::MAX,
        positive = if what == "DELTA" { ", and DELTA > 1.2e-38" } else { "" }
    )]
    Float32 { what: String, value: f64 },
    /// A text field too long for its 8 bytes, or not printable ASCII.
    #[error("{field} = {value:?}: expected at most 8 printable ASCII characters without spaces")]
    Text { field: &'static str, value: String },
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

/// A name as KSTNM holds it: its first 8 characters (the whole name when shorter).
pub fn station_name(name: &str) -> &str {
    match name.char_indices().nth(TEXT_LEN) {
        Some((i, _)) => &name[..i],
        None => name,
    }
}

/// Checks that the sample times `t` are B + k·DELTA with B = `t[0]` (to 1e-6 of DELTA, far
/// below what DELTA's 32 bits hold) and returns B (0 without samples).
pub fn check_even(t: &[f64], delta: f64) -> Result<f64, SacError> {
    if !(delta.is_finite() && delta > 0.0) {
        return Err(SacError::Float32 {
            what: "DELTA".into(),
            value: delta,
        });
    }
    let b = t.first().copied().unwrap_or(0.0);
    for (index, &ti) in t.iter().enumerate() {
        let expected = b + index as f64 * delta;
        if !((ti - expected).abs() <= 1e-6 * delta) {
            return Err(SacError::Uneven {
                index,
                t: ti,
                expected,
                delta,
            });
        }
    }
    Ok(b)
}

fn f32_of(what: impl Fn() -> String, value: f64) -> Result<f32, SacError> {
    if value.is_finite() && value.abs() <= f32::MAX as f64 {
        Ok(value as f32)
    } else {
        Err(SacError::Float32 {
            what: what(),
            value,
        })
    }
}

fn text(field: &'static str, value: &str) -> Result<[u8; 8], SacError> {
    let ok = value.len() <= TEXT_LEN && value.bytes().all(|c| c.is_ascii_graphic());
    if !ok || value.is_empty() {
        return Err(SacError::Text {
            field,
            value: value.to_string(),
        });
    }
    let mut out = [b' '; 8];
    out[..value.len()].copy_from_slice(value.as_bytes());
    Ok(out)
}

/// The SAC file of one evenly sampled trace: `samples` (written as 32-bit floats) with the
/// header fields of `h` and every other field undefined. Refuses a DELTA, a sample or a
/// header value that 32-bit floats cannot hold, and text that does not fit its field.
pub fn sac_bytes(h: &SacHeader, samples: &[f64]) -> Result<Vec<u8>, SacError> {
    let named = |name: &'static str| move || name.to_string();
    let delta = f32_of(named("DELTA"), h.delta)?;
    if !(delta >= f32::MIN_POSITIVE) {
        return Err(SacError::Float32 {
            what: "DELTA".into(),
            value: h.delta,
        });
    }
    let data = samples
        .iter()
        .enumerate()
        .map(|(i, &v)| f32_of(|| format!("sample {i}"), v))
        .collect::<Result<Vec<f32>, SacError>>()?;
    let npts = i32::try_from(data.len()).map_err(|_| SacError::Float32 {
        what: "NPTS".into(),
        value: data.len() as f64,
    })?;
    let mut floats = [FNULL; 70];
    let mut ints = [INULL; 40];
    let mut texts = [*KNULL; 24];
    floats[word::DELTA] = delta;
    floats[word::B] = f32_of(named("B"), h.b)?;
    let e = h.b + data.len().saturating_sub(1) as f64 * h.delta;
    floats[word::E] = f32_of(named("E"), e)?;
    if !data.is_empty() {
        let (lo, hi) = data
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, u), &v| {
                (l.min(v), u.max(v))
            });
        let mean = data.iter().map(|&v| v as f64).sum::<f64>() / data.len() as f64;
        floats[word::DEPMIN] = lo;
        floats[word::DEPMAX] = hi;
        floats[word::DEPMEN] = mean as f32;
    }
    for (k, name) in ["USER0", "USER1", "USER2"].into_iter().enumerate() {
        floats[word::USER0 + k] = f32_of(named(name), h.position[k])?;
    }
    if let Some(d) = h.depth {
        floats[word::STEL] = 0.0;
        floats[word::STDP] = f32_of(named("STDP"), d)?;
    }
    let int = |w: usize| w - word::FIRST_INT;
    ints[int(word::NVHDR)] = NVHDR;
    ints[int(word::NPTS)] = npts;
    ints[int(word::IFTYPE)] = enumerated::ITIME;
    ints[int(word::IDEP)] = h.quantity.idep();
    ints[int(word::LEVEN)] = 1;
    ints[int(word::LPSPOL)] = 0;
    ints[int(word::LOVROK)] = 1;
    ints[int(word::LCALDA)] = 0;
    let field = |b: usize| (b - 4 * word::FIRST_TEXT) / TEXT_LEN;
    texts[field(byte::KSTNM)] = text("KSTNM", h.station)?;
    if let Some(n) = h.network {
        texts[field(byte::KNETWK)] = text("KNETWK", n)?;
    }
    texts[field(byte::KCMPNM)] = text("KCMPNM", h.component)?;
    for (b, label) in [
        (byte::KUSER0, "x"),
        (byte::KUSER1, "y"),
        (byte::KUSER2, "z"),
    ] {
        texts[field(b)] = text("KUSERn", label)?;
    }
    let mut out = Vec::with_capacity(HEADER_BYTES + 4 * data.len());
    out.extend(floats.iter().flat_map(|v| v.to_le_bytes()));
    out.extend(ints.iter().flat_map(|v| v.to_le_bytes()));
    out.extend(texts.iter().flatten());
    debug_assert_eq!(out.len(), HEADER_BYTES);
    out.extend(data.iter().flat_map(|v| v.to_le_bytes()));
    Ok(out)
}

/// Writes the SAC file of one trace ([`sac_bytes`]) to `path`.
pub fn write_sac(path: &Path, h: &SacHeader, samples: &[f64]) -> Result<(), SacError> {
    let bytes = sac_bytes(h, samples)?;
    std::fs::write(path, bytes).map_err(|error| SacError::Io {
        path: path.to_path_buf(),
        error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header's fields in file order, as the SAC manual's header table lists them
    /// (IRIS, "SAC Data File Format"; ObsPy's `obspy.io.sac.header` has the same order):
    /// 70 floats, then 40 integers and logicals, then the text fields (KEVNM 16 bytes).
    const FLOATS: [&str; 70] = [
        "DELTA", "DEPMIN", "DEPMAX", "SCALE", "ODELTA", "B", "E", "O", "A", "INTERNAL", "T0", "T1",
        "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9", "F", "RESP0", "RESP1", "RESP2", "RESP3",
        "RESP4", "RESP5", "RESP6", "RESP7", "RESP8", "RESP9", "STLA", "STLO", "STEL", "STDP",
        "EVLA", "EVLO", "EVEL", "EVDP", "MAG", "USER0", "USER1", "USER2", "USER3", "USER4",
        "USER5", "USER6", "USER7", "USER8", "USER9", "DIST", "AZ", "BAZ", "GCARC", "INTERNAL",
        "INTERNAL", "DEPMEN", "CMPAZ", "CMPINC", "XMINIMUM", "XMAXIMUM", "YMINIMUM", "YMAXIMUM",
        "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED",
    ];
    const INTS: [&str; 40] = [
        "NZYEAR", "NZJDAY", "NZHOUR", "NZMIN", "NZSEC", "NZMSEC", "NVHDR", "NORID", "NEVID",
        "NPTS", "INTERNAL", "NWFID", "NXSIZE", "NYSIZE", "UNUSED", "IFTYPE", "IDEP", "IZTYPE",
        "UNUSED", "IINST", "ISTREG", "IEVREG", "IEVTYP", "IQUAL", "ISYNTH", "IMAGTYP", "IMAGSRC",
        "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED", "UNUSED", "LEVEN",
        "LPSPOL", "LOVROK", "LCALDA", "UNUSED",
    ];
    const TEXTS: [(&str, usize); 23] = [
        ("KSTNM", 8),
        ("KEVNM", 16),
        ("KHOLE", 8),
        ("KO", 8),
        ("KA", 8),
        ("KT0", 8),
        ("KT1", 8),
        ("KT2", 8),
        ("KT3", 8),
        ("KT4", 8),
        ("KT5", 8),
        ("KT6", 8),
        ("KT7", 8),
        ("KT8", 8),
        ("KT9", 8),
        ("KF", 8),
        ("KUSER0", 8),
        ("KUSER1", 8),
        ("KUSER2", 8),
        ("KCMPNM", 8),
        ("KNETWK", 8),
        ("KDATRD", 8),
        ("KINST", 8),
    ];

    fn float_word(name: &str) -> usize {
        FLOATS.iter().position(|f| *f == name).unwrap()
    }
    fn int_word(name: &str) -> usize {
        70 + INTS.iter().position(|f| *f == name).unwrap()
    }
    fn text_byte(name: &str) -> usize {
        let mut at = 440;
        for (n, len) in TEXTS {
            if n == name {
                return at;
            }
            at += len;
        }
        panic!("{name}")
    }

    #[test]
    fn the_header_offsets_are_the_sac_manual_s() {
        // The table itself: 158 words.
        let text_bytes: usize = TEXTS.iter().map(|t| t.1).sum();
        assert_eq!(4 * (FLOATS.len() + INTS.len()) + text_bytes, HEADER_BYTES);
        assert_eq!(HEADER_BYTES, 632);
        // The offsets the format is usually quoted by.
        assert_eq!((float_word("DELTA"), float_word("B")), (0, 5));
        assert_eq!((int_word("NVHDR"), int_word("NPTS")), (76, 79));
        assert_eq!(int_word("LEVEN"), 105);
        assert_eq!((text_byte("KSTNM"), text_byte("KCMPNM")), (440, 600));
        // Every constant of this module.
        for (name, w) in [
            ("DELTA", word::DELTA),
            ("DEPMIN", word::DEPMIN),
            ("DEPMAX", word::DEPMAX),
            ("B", word::B),
            ("E", word::E),
            ("STEL", word::STEL),
            ("STDP", word::STDP),
            ("USER0", word::USER0),
            ("USER1", word::USER1),
            ("USER2", word::USER2),
            ("DEPMEN", word::DEPMEN),
        ] {
            assert_eq!(float_word(name), w, "{name}");
        }
        for (name, w) in [
            ("NZYEAR", word::FIRST_INT),
            ("NVHDR", word::NVHDR),
            ("NPTS", word::NPTS),
            ("IFTYPE", word::IFTYPE),
            ("IDEP", word::IDEP),
            ("LEVEN", word::LEVEN),
            ("LPSPOL", word::LPSPOL),
            ("LOVROK", word::LOVROK),
            ("LCALDA", word::LCALDA),
        ] {
            assert_eq!(int_word(name), w, "{name}");
        }
        assert_eq!(4 * word::FIRST_TEXT, text_byte("KSTNM"));
        for (name, b) in [
            ("KSTNM", byte::KSTNM),
            ("KUSER0", byte::KUSER0),
            ("KUSER1", byte::KUSER1),
            ("KUSER2", byte::KUSER2),
            ("KCMPNM", byte::KCMPNM),
            ("KNETWK", byte::KNETWK),
        ] {
            assert_eq!(text_byte(name), b, "{name}");
        }
    }

    fn f(bytes: &[u8], w: usize) -> f32 {
        f32::from_le_bytes(bytes[4 * w..4 * w + 4].try_into().unwrap())
    }
    fn i(bytes: &[u8], w: usize) -> i32 {
        i32::from_le_bytes(bytes[4 * w..4 * w + 4].try_into().unwrap())
    }
    fn k(bytes: &[u8], b: usize) -> &str {
        std::str::from_utf8(&bytes[b..b + 8]).unwrap()
    }

    fn header() -> SacHeader<'static> {
        SacHeader {
            delta: 0.25,
            b: 0.5,
            quantity: Quantity::Velocity,
            station: "centre",
            network: Some("XX"),
            component: "vz",
            position: [3.5, 2.0, 1.25],
            depth: Some(1.25),
        }
    }

    #[test]
    fn a_trace_is_written_where_the_manual_puts_each_field() {
        let samples = [1.0, -2.5, 4.0, 0.1];
        let b = sac_bytes(&header(), &samples).unwrap();
        assert_eq!(b.len(), HEADER_BYTES + 4 * samples.len());
        assert_eq!(f(&b, float_word("DELTA")), 0.25);
        assert_eq!(f(&b, float_word("B")), 0.5);
        assert_eq!(f(&b, float_word("E")), 0.5 + 3.0 * 0.25);
        assert_eq!(f(&b, float_word("DEPMIN")), -2.5);
        assert_eq!(f(&b, float_word("DEPMAX")), 4.0);
        assert_eq!(f(&b, float_word("DEPMEN")), (2.6f64 / 4.0) as f32);
        assert_eq!(
            [0, 1, 2].map(|n| f(&b, float_word(&format!("USER{n}")))),
            [3.5, 2.0, 1.25]
        );
        assert_eq!(
            (f(&b, float_word("STEL")), f(&b, float_word("STDP"))),
            (0.0, 1.25)
        );
        assert_eq!(i(&b, int_word("NVHDR")), 6);
        assert_eq!(i(&b, int_word("NPTS")), 4);
        assert_eq!(i(&b, int_word("IFTYPE")), 1);
        assert_eq!(i(&b, int_word("IDEP")), 7);
        assert_eq!(i(&b, int_word("LEVEN")), 1);
        assert_eq!(i(&b, int_word("LCALDA")), 0);
        assert_eq!(k(&b, text_byte("KSTNM")), "centre  ");
        assert_eq!(k(&b, text_byte("KNETWK")), "XX      ");
        assert_eq!(k(&b, text_byte("KCMPNM")), "vz      ");
        assert_eq!(k(&b, text_byte("KUSER0")), "x       ");
        assert_eq!(k(&b, text_byte("KUSER2")), "z       ");
        // Undefined fields hold the format's null values.
        assert_eq!(f(&b, float_word("STLA")), -12345.0);
        assert_eq!(f(&b, float_word("CMPAZ")), -12345.0);
        assert_eq!(i(&b, int_word("NZYEAR")), -12345);
        assert_eq!(i(&b, int_word("IZTYPE")), -12345);
        assert_eq!(
            &b[text_byte("KEVNM")..text_byte("KEVNM") + 16],
            b"-12345  -12345  "
        );
        assert_eq!(k(&b, text_byte("KINST")), "-12345  ");
        // The samples follow the header, in order.
        let data: Vec<f32> = (0..4).map(|n| f(&b, HEADER_WORDS + n)).collect();
        assert_eq!(data, [1.0, -2.5, 4.0, 0.1f32]);
        // Displacement, no network, no depth.
        let h = SacHeader {
            quantity: Quantity::Displacement,
            network: None,
            depth: None,
            ..header()
        };
        let b = sac_bytes(&h, &[]).unwrap();
        assert_eq!(b.len(), HEADER_BYTES);
        assert_eq!(i(&b, int_word("IDEP")), 6);
        assert_eq!(i(&b, int_word("NPTS")), 0);
        assert_eq!(f(&b, float_word("E")), 0.5);
        assert_eq!(k(&b, text_byte("KNETWK")), "-12345  ");
        assert_eq!(f(&b, float_word("STDP")), -12345.0);
        assert_eq!(f(&b, float_word("DEPMAX")), -12345.0);
    }

    #[test]
    fn what_sac_cannot_hold_is_refused() {
        assert!(matches!(
            sac_bytes(&header(), &[1.0, 1e39]),
            Err(SacError::Float32 { ref what, .. }) if what == "sample 1"
        ));
        assert!(matches!(
            sac_bytes(&header(), &[f64::NAN]),
            Err(SacError::Float32 { .. })
        ));
        for delta in [0.0, -1.0, 1e-300, f64::INFINITY] {
            let h = SacHeader { delta, ..header() };
            let e = sac_bytes(&h, &[1.0]).unwrap_err();
            assert!(e.to_string().starts_with("DELTA = "), "{e}");
        }
        let h = SacHeader {
            station: "ninechars",
            ..header()
        };
        let e = sac_bytes(&h, &[]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "KSTNM = \"ninechars\": expected at most 8 printable ASCII characters without spaces"
        );
        let h = SacHeader {
            component: "v z",
            ..header()
        };
        assert!(matches!(
            sac_bytes(&h, &[]),
            Err(SacError::Text {
                field: "KCMPNM",
                ..
            })
        ));
    }

    #[test]
    fn station_names_are_cut_to_8_characters_and_times_must_be_even() {
        assert_eq!(station_name("x5"), "x5");
        assert_eq!(station_name("abcdefgh"), "abcdefgh");
        assert_eq!(station_name("abcdefghij"), "abcdefgh");
        let t: Vec<f64> = (0..100).map(|k| (3 * k) as f64 * 0.01).collect();
        assert_eq!(check_even(&t, 0.03).unwrap(), 0.0);
        assert_eq!(check_even(&[], 0.03).unwrap(), 0.0);
        assert_eq!(check_even(&[2.0], 0.03).unwrap(), 2.0);
        let mut bad = t.clone();
        bad[7] += 0.001;
        let e = check_even(&bad, 0.03).unwrap_err();
        assert!(matches!(e, SacError::Uneven { index: 7, .. }), "{e}");
        assert!(matches!(
            check_even(&t, 0.02),
            Err(SacError::Uneven { index: 1, .. })
        ));
        assert!(check_even(&t, 0.0).is_err());
    }
}
