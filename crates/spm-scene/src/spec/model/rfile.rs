//! SW4's `rfile` (Petersson & Sjögreen, *User's guide to SW4*, the rfile section; the
//! layout below as SW4's own reader, `src/MaterialRfile.C` of geodynamics/sw4, reads it): a
//! binary header, block headers, then the blocks' values.
//!
//! ```text
//! header   i32 magic (1), i32 precision (4 or 8: float or double), i32 attenuation (0/1),
//!          f64 azimuth, f64 lon0, f64 lat0, i32 len, len bytes: the projection string,
//!          i32 nb (the number of blocks)
//! nb ×     f64 hh, f64 hv, f64 z0, i32 nc, i32 ni, i32 nj, i32 nk
//! nb ×     ni·nj·nk·nc values of the precision: the component fastest, then k, then j,
//!          i slowest; components ρ, c_p, c_s (and Q_p, Q_s when attenuation = 1)
//! ```
//!
//! Block 0 is the topography (nc = 1, nk = 1: the elevation, read and not used: spm's box
//! has a flat top); blocks 1 … nb − 1 hold the material, ordered from the top down, node
//! (i, j, k) of a block at x = (i − 1)·hh, y = (j − 1)·hh, z = z0 + (k − 1)·hv (i, j, k from
//! 1), z the depth, positive down. A point belongs to the last block whose z0 lies at or
//! above it, as in SW4.
//!
//! What spm supports: the Cartesian case, the grid placed with its first node at x = y = 0
//! and its depth z as the scene's z (spm's scenes have z increasing into the medium from the
//! free surface, z = 0 in the embedded ones). The azimuth, lon0, lat0 and the projection
//! string are recorded ([`super::ModelFormat::Rfile`]) and not used; Q_p and Q_s are read
//! and not used (spm is elastic). Both precisions are read; the file must be little-endian
//! (magic 1 read in that order): a big-endian file is refused, as is any block with fewer
//! than two nodes along an axis, overlapping or gapped blocks, or a size other than the
//! header's.

use super::{Block, ModelFormat, ModelProblem};

/// The magic number's bytes in a file written big-endian.
const BIG_ENDIAN_MAGIC: [u8; 4] = [0, 0, 0, 1];

/// A little-endian cursor over the file's bytes.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ModelProblem> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(ModelProblem::new(
                format!(
                    "the file ends at byte {} in the {what} (SW4 rfile header)",
                    self.bytes.len()
                ),
                "a complete SW4 rfile",
            ));
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn i32(&mut self, what: &str) -> Result<i32, ModelProblem> {
        Ok(i32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn f64(&mut self, what: &str) -> Result<f64, ModelProblem> {
        Ok(f64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
}

/// One block's header.
struct BlockHeader {
    hh: f64,
    hv: f64,
    z0: f64,
    nc: usize,
    dims: [usize; 3],
}

/// The file header: the format's recorded values, the number of blocks, the precision (4
/// or 8 bytes) and whether the blocks hold Q_p, Q_s.
fn header(c: &mut Cursor) -> Result<(ModelFormat, usize, usize, bool), ModelProblem> {
    let magic = c.take(4, "magic number")?;
    if magic == BIG_ENDIAN_MAGIC {
        return Err(ModelProblem::new(
            "a big-endian SW4 rfile (magic number 1 in big-endian byte order)",
            "a little-endian rfile (written on x86 or ARM; swap the bytes of every header \
             number and value)",
        ));
    }
    if magic != 1i32.to_le_bytes() {
        return Err(ModelProblem::new(
            format!("magic number bytes {magic:02x?}"),
            "an SW4 rfile (magic number 1, little-endian)",
        ));
    }
    let precision = c.i32("precision")?;
    if precision != 4 && precision != 8 {
        return Err(ModelProblem::new(
            format!("precision {precision}"),
            "precision 4 (float) or 8 (double)",
        ));
    }
    let attenuation = c.i32("attenuation flag")?;
    if attenuation != 0 && attenuation != 1 {
        return Err(ModelProblem::new(
            format!("attenuation flag {attenuation}"),
            "attenuation 0 (ρ, c_p, c_s) or 1 (and Q_p, Q_s)",
        ));
    }
    let azimuth = c.f64("azimuth")?;
    let lon0 = c.f64("lon0")?;
    let lat0 = c.f64("lat0")?;
    let len = c.i32("projection string's length")?;
    let len = usize::try_from(len).map_err(|_| {
        ModelProblem::new(
            format!("projection string of length {len}"),
            "a length >= 0",
        )
    })?;
    let projection = String::from_utf8_lossy(c.take(len, "projection string")?).into_owned();
    let nb = c.i32("number of blocks")?;
    if nb < 2 {
        return Err(ModelProblem::new(
            format!("{nb} blocks"),
            "at least two blocks: the topography, then the material blocks from the top down",
        ));
    }
    let format = ModelFormat::Rfile {
        precision: precision as u32,
        attenuation: attenuation == 1,
        azimuth,
        lon0,
        lat0,
        projection,
    };
    Ok((format, nb as usize, precision as usize, attenuation == 1))
}

/// The header of block `b`, with `components` values per node in a material block.
fn block_header(c: &mut Cursor, b: usize, attenuation: bool) -> Result<BlockHeader, ModelProblem> {
    let what = format!("header of block {b}");
    let (hh, hv, z0) = (c.f64(&what)?, c.f64(&what)?, c.f64(&what)?);
    let mut n = [0usize; 4];
    for v in n.iter_mut() {
        let x = c.i32(&what)?;
        *v = usize::try_from(x).ok().filter(|&x| x > 0).ok_or_else(|| {
            ModelProblem::new(
                format!("block {b}: nc, ni, nj, nk with {x}"),
                "positive counts",
            )
        })?;
    }
    let [nc, ni, nj, nk] = n;
    if !(hh.is_finite() && hh > 0.0 && hv.is_finite() && hv > 0.0 && z0.is_finite()) {
        return Err(ModelProblem::new(
            format!("block {b}: hh = {hh}, hv = {hv}, z0 = {z0}"),
            "finite spacings hh, hv > 0 and a finite z0",
        ));
    }
    let expected_nc = match (b, attenuation) {
        (0, _) => 1,
        (_, true) => 5,
        (_, false) => 3,
    };
    if nc != expected_nc {
        return Err(ModelProblem::new(
            format!("block {b} has {nc} components"),
            format!(
                "{expected_nc} ({})",
                match (b, attenuation) {
                    (0, _) => "block 0 is the topography: the elevation",
                    (_, true) => "ρ, c_p, c_s, Q_p, Q_s",
                    (_, false) => "ρ, c_p, c_s",
                }
            ),
        ));
    }
    if b > 0 && (ni < 2 || nj < 2 || nk < 2) {
        return Err(ModelProblem::new(
            format!("block {b} has {ni}×{nj}×{nk} nodes"),
            "at least two nodes along each axis of a material block",
        ));
    }
    Ok(BlockHeader {
        hh,
        hv,
        z0,
        nc,
        dims: [ni, nj, nk],
    })
}

/// The format and material blocks of an rfile's bytes (the node values are checked by the
/// caller).
pub fn read(bytes: &[u8]) -> Result<(ModelFormat, Vec<Block>), ModelProblem> {
    let mut c = Cursor { bytes, at: 0 };
    let (format, nb, size, attenuation) = header(&mut c)?;
    let headers = (0..nb)
        .map(|b| block_header(&mut c, b, attenuation))
        .collect::<Result<Vec<_>, _>>()?;
    check_stacking(&headers[1..])?;
    let data: usize = headers
        .iter()
        .try_fold(0usize, |s, h| {
            h.dims
                .iter()
                .try_fold(h.nc * size, |a, &n| a.checked_mul(n))
                .and_then(|n| s.checked_add(n))
        })
        .unwrap_or(usize::MAX);
    if Some(bytes.len()) != c.at.checked_add(data) {
        return Err(ModelProblem::new(
            format!(
                "{} bytes, the header gives {} ({} of header and {data} of values)",
                bytes.len(),
                c.at.saturating_add(data),
                c.at
            ),
            "a file of the size its header gives",
        ));
    }
    let value = |s: &[u8]| match size {
        8 => f64::from_le_bytes(s.try_into().expect("8 bytes")),
        _ => f32::from_le_bytes(s.try_into().expect("4 bytes")) as f64,
    };
    let mut blocks = Vec::with_capacity(headers.len() - 1);
    c.take(
        headers[0].dims.iter().product::<usize>() * size,
        "topography",
    )?;
    for h in &headers[1..] {
        let count: usize = h.dims.iter().product();
        let raw = c.take(count * h.nc * size, "values")?;
        let mut comp = [
            Vec::with_capacity(count),
            Vec::with_capacity(count),
            Vec::with_capacity(count),
        ];
        for node in raw.chunks_exact(h.nc * size) {
            for (q, v) in comp.iter_mut().enumerate() {
                v.push(value(&node[q * size..(q + 1) * size]));
            }
        }
        let [ni, nj, nk] = h.dims;
        let axis = |n: usize, h0: f64, d: f64| (0..n).map(|i| h0 + i as f64 * d).collect();
        let [rho, c_p, c_s] = comp;
        blocks.push(Block {
            axes: [
                axis(ni, 0.0, h.hh),
                axis(nj, 0.0, h.hh),
                axis(nk, h.z0, h.hv),
            ],
            rho,
            c_p,
            c_s,
        });
    }
    Ok((format, blocks))
}

/// The material blocks ordered from the top down (z0 increasing), each reaching the next
/// one's z0 (no gap in depth between them).
fn check_stacking(blocks: &[BlockHeader]) -> Result<(), ModelProblem> {
    for (i, w) in blocks.windows(2).enumerate() {
        let (b, upper, lower) = (i + 1, &w[0], &w[1]);
        let bottom = upper.z0 + (upper.dims[2] - 1) as f64 * upper.hv;
        if lower.z0 <= upper.z0 {
            return Err(ModelProblem::new(
                format!(
                    "block {} starts at depth z0 = {}, block {b} at {}",
                    b + 1,
                    lower.z0,
                    upper.z0
                ),
                "material blocks ordered from the top down (z0 increasing)",
            ));
        }
        if bottom < lower.z0 - 1e-12 * lower.z0.abs().max(upper.hv) {
            return Err(ModelProblem::new(
                format!(
                    "block {b} ends at depth {bottom}, {} above block {}'s z0 = {}",
                    lower.z0 - bottom,
                    b + 1,
                    lower.z0
                ),
                "blocks without a gap in depth (each reaching the next one's z0)",
            ));
        }
    }
    Ok(())
}
