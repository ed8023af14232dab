//! The compressed-row matrix every sparse operator of spm is stored in, generic over what one
//! stored entry holds ([`CsrValue`]): a scalar, a 3×3 diagonal, a 3×3 block (`f64` or
//! `f32`). The pattern — row pointers, `u32` column indices strictly increasing within each
//! row — its validation, its construction from per-row lists and its iteration are here,
//! once; the products are with each value type ([`super::block`], [`super::component`]).

use crate::{Mat3, Par, Real};
use rayon::prelude::*;

/// A sparse matrix in compressed-row form whose stored entries are `V`s.
///
/// Row `a` holds the entries `row_ptr[a]..row_ptr[a + 1]` of `cols` and `values`; its columns
/// are strictly increasing and below `ncols`. Every constructor checks this (deserialisation
/// too), so the kernels may read `x` at a stored column without a bounds check.
#[derive(Clone, Debug, PartialEq)]
pub struct Csr<V> {
    pub(super) nrows: usize,
    pub(super) ncols: usize,
    pub(super) row_ptr: Vec<usize>,
    pub(super) cols: Vec<u32>,
    pub(super) values: Vec<V>,
}

/// What one stored entry of a [`Csr`] holds, and what callers read and write for it
/// ([`CsrValue::Entry`]: the value itself, or a [`Mat3`] for a block).
pub trait CsrValue: Copy + Send + Sync + PartialEq + std::fmt::Debug + 'static {
    /// The entry as row lists and row iteration carry it.
    type Entry;
    /// The type's name in messages (`"BlockCsr"`).
    const NAME: &'static str;
    fn to_entry(&self) -> Self::Entry;
    fn from_entry(e: Self::Entry) -> Self;
}

impl CsrValue for Real {
    type Entry = Real;
    const NAME: &'static str = "ScalarCsr";
    #[inline]
    fn to_entry(&self) -> Real {
        *self
    }
    #[inline]
    fn from_entry(e: Real) -> Self {
        e
    }
}

impl CsrValue for [Real; 3] {
    type Entry = [Real; 3];
    const NAME: &'static str = "DiagCsr";
    #[inline]
    fn to_entry(&self) -> [Real; 3] {
        *self
    }
    #[inline]
    fn from_entry(e: [Real; 3]) -> Self {
        e
    }
}

impl CsrValue for [Real; 9] {
    type Entry = Mat3;
    const NAME: &'static str = "BlockCsr";
    #[inline]
    fn to_entry(&self) -> Mat3 {
        from_row_major(self)
    }
    #[inline]
    fn from_entry(m: Mat3) -> Self {
        to_row_major(&m)
    }
}

impl CsrValue for [f32; 9] {
    type Entry = Mat3;
    const NAME: &'static str = "BlockCsrF32";
    #[inline]
    fn to_entry(&self) -> Mat3 {
        from_row_major(&self.map(Real::from))
    }
    #[inline]
    fn from_entry(m: Mat3) -> Self {
        to_row_major(&m).map(|v| v as f32)
    }
}

impl CsrValue for u32 {
    type Entry = u32;
    const NAME: &'static str = "Csr<u32>";
    #[inline]
    fn to_entry(&self) -> u32 {
        *self
    }
    #[inline]
    fn from_entry(e: u32) -> Self {
        e
    }
}

/// Arrays that do not form a valid [`Csr`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CsrError {
    #[error("row_ptr has length {len}, expected nrows + 1 = {expected}")]
    RowPtrLength { len: usize, expected: usize },
    #[error("row_ptr must start at 0, end at nnz = {nnz} and never decrease (row {row})")]
    RowPtr { row: usize, nnz: usize },
    #[error("{cols} column indices but {blocks} blocks")]
    Lengths { cols: usize, blocks: usize },
    #[error(
        "block row {row}: column {col} out of range (ncols = {ncols}) or not strictly increasing"
    )]
    Column { row: usize, col: u32, ncols: usize },
    #[error("dimension {dim} does not fit the u32 column indices")]
    TooLarge { dim: usize },
}

/// Checks a compressed-row pattern: `row_ptr` of length `nrows + 1`, from 0 to `cols.len()`,
/// never decreasing; columns in range and strictly increasing within each row.
pub(crate) fn validate_pattern(
    nrows: usize,
    ncols: usize,
    row_ptr: &[usize],
    cols: &[u32],
) -> Result<(), CsrError> {
    if ncols > u32::MAX as usize {
        return Err(CsrError::TooLarge { dim: ncols });
    }
    // (nrows comes from a file too: usize::MAX + 1 must not wrap to 0 and accept an empty
    // row_ptr, which a fuzzed store entry did.)
    if nrows.checked_add(1) != Some(row_ptr.len()) {
        return Err(CsrError::RowPtrLength {
            len: row_ptr.len(),
            expected: nrows.saturating_add(1),
        });
    }
    let nnz = cols.len();
    if row_ptr[0] != 0 || row_ptr[nrows] != nnz {
        return Err(CsrError::RowPtr { row: 0, nnz });
    }
    for row in 0..nrows {
        let (s, e) = (row_ptr[row], row_ptr[row + 1]);
        if e < s || e > nnz {
            return Err(CsrError::RowPtr { row, nnz });
        }
        let mut prev: Option<u32> = None;
        for &c in &cols[s..e] {
            if c as usize >= ncols || prev.is_some_and(|p| p >= c) {
                return Err(CsrError::Column { row, col: c, ncols });
            }
            prev = Some(c);
        }
    }
    Ok(())
}

impl<V: CsrValue> Csr<V> {
    /// The n × n matrix without entries.
    pub fn empty(n: usize) -> Self {
        Self {
            nrows: n,
            ncols: n,
            row_ptr: vec![0; n + 1],
            cols: Vec::new(),
            values: Vec::new(),
        }
    }

    /// Validates and wraps raw arrays (see the type's invariants).
    pub fn try_from_parts(
        nrows: usize,
        ncols: usize,
        row_ptr: Vec<usize>,
        cols: Vec<u32>,
        values: Vec<V>,
    ) -> Result<Self, CsrError> {
        if cols.len() != values.len() {
            return Err(CsrError::Lengths {
                cols: cols.len(),
                blocks: values.len(),
            });
        }
        validate_pattern(nrows, ncols, &row_ptr, &cols)?;
        Ok(Self {
            nrows,
            ncols,
            row_ptr,
            cols,
            values,
        })
    }

    /// Builds a matrix from per-row lists of `(column, entry)` with strictly increasing
    /// columns, as produced by row-by-row assembly.
    ///
    /// # Panics
    /// If a row's columns are not strictly increasing or out of range (a caller bug).
    pub fn from_rows(ncols: usize, rows: Vec<Vec<(u32, V::Entry)>>) -> Self {
        let nrows = rows.len();
        let nnz: usize = rows.iter().map(Vec::len).sum();
        let mut row_ptr = Vec::with_capacity(nrows + 1);
        let mut cols = Vec::with_capacity(nnz);
        let mut values = Vec::with_capacity(nnz);
        row_ptr.push(0);
        for row in rows {
            for (c, e) in row {
                cols.push(c);
                values.push(V::from_entry(e));
            }
            row_ptr.push(cols.len());
        }
        Self::try_from_parts(nrows, ncols, row_ptr, cols, values)
            .unwrap_or_else(|e| panic!("{}::from_rows: {e}", V::NAME))
    }

    /// Assembles a matrix row by row: `row(a)` returns the strictly increasing
    /// `(column, entry)` list of row `a`. One writer per row, so `Par::Rayon` equals
    /// `Par::Seq` bit for bit.
    pub fn from_row_fn<F>(nrows: usize, ncols: usize, par: Par, row: F) -> Self
    where
        F: Fn(usize) -> Vec<(u32, V::Entry)> + Sync + Send,
        V::Entry: Send,
    {
        let rows: Vec<_> = match par {
            Par::Seq => (0..nrows).map(row).collect(),
            Par::Rayon => (0..nrows).into_par_iter().map(row).collect(),
        };
        Self::from_rows(ncols, rows)
    }

    /// Rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Bytes held by the arrays (values, column indices, row pointers).
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<V>()
            + self.cols.len() * std::mem::size_of::<u32>()
            + self.row_ptr.len() * std::mem::size_of::<usize>()
    }
    /// Row pointers (`nrows + 1`).
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }
    /// Column indices.
    pub fn cols(&self) -> &[u32] {
        &self.cols
    }
    /// Stored values, in row order.
    pub fn values(&self) -> &[V] {
        &self.values
    }

    /// The entries of row `a` as `(column, entry)`.
    pub fn row(&self, a: usize) -> impl Iterator<Item = (usize, V::Entry)> + '_ {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        self.cols[s..e]
            .iter()
            .zip(&self.values[s..e])
            .map(|(&c, v)| (c as usize, v.to_entry()))
    }

    /// Entry `(a, b)`, or `None` when it is not stored.
    pub fn get(&self, a: usize, b: usize) -> Option<V::Entry> {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        self.cols[s..e]
            .binary_search(&(b as u32))
            .ok()
            .map(|k| self.values[s + k].to_entry())
    }

    /// The same pattern with each value mapped by `f` (a change of precision).
    pub fn map<W: CsrValue>(&self, f: impl Fn(&V) -> W) -> Csr<W> {
        Csr {
            nrows: self.nrows,
            ncols: self.ncols,
            row_ptr: self.row_ptr.clone(),
            cols: self.cols.clone(),
            values: self.values.iter().map(f).collect(),
        }
    }

    /// The transposed pattern, `ncols × nrows`, with the position in `values` of each entry:
    /// row `c` lists `(a, p)` for the stored entries `p` of column `c`, rows `a` increasing.
    pub fn transpose_positions(&self) -> Csr<u32> {
        assert!(
            self.nrows <= u32::MAX as usize && self.values.len() <= u32::MAX as usize,
            "{}: too large to transpose into u32 indices",
            V::NAME
        );
        let mut row_ptr = vec![0usize; self.ncols + 1];
        for &c in &self.cols {
            row_ptr[c as usize + 1] += 1;
        }
        for c in 0..self.ncols {
            row_ptr[c + 1] += row_ptr[c];
        }
        let mut fill = row_ptr.clone();
        let mut cols = vec![0u32; self.cols.len()];
        let mut values = vec![0u32; self.cols.len()];
        for a in 0..self.nrows {
            for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                let c = self.cols[p] as usize;
                cols[fill[c]] = a as u32;
                values[fill[c]] = p as u32;
                fill[c] += 1;
            }
        }
        Csr {
            nrows: self.ncols,
            ncols: self.nrows,
            row_ptr,
            cols,
            values,
        }
    }
}

impl<T: Copy, const N: usize> Csr<[T; N]>
where
    [T; N]: CsrValue,
{
    /// Number of stored blocks (particle pairs).
    pub fn nnz_blocks(&self) -> usize {
        self.cols.len()
    }
}

#[inline]
pub(super) fn to_row_major(m: &Mat3) -> [Real; 9] {
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ]
}

#[inline]
pub(super) fn from_row_major(b: &[Real; 9]) -> Mat3 {
    Mat3::new(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8])
}

/// Serialisation through a `Parts` struct of the raw arrays, deserialisation through
/// [`Csr::try_from_parts`], so a corrupt file can never produce an out-of-bounds access.
/// The bytes are those of the `Parts` struct (field names and blob encodings included).
macro_rules! csr_serde {
    ($value:ty, $parts:ident, $name:literal, $field:ident, $blob:literal) => {
        /// The raw arrays of a matrix, as stored on disk.
        #[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
        pub struct $parts {
            pub nrows: usize,
            pub ncols: usize,
            #[serde(with = "crate::blob::usizes")]
            pub row_ptr: Vec<usize>,
            #[serde(with = "crate::blob::u32s")]
            pub cols: Vec<u32>,
            #[serde(with = $blob)]
            pub $field: Vec<$value>,
        }

        impl TryFrom<$parts> for Csr<$value> {
            type Error = CsrError;
            fn try_from(p: $parts) -> Result<Self, CsrError> {
                Csr::try_from_parts(p.nrows, p.ncols, p.row_ptr, p.cols, p.$field)
            }
        }

        impl From<Csr<$value>> for $parts {
            fn from(m: Csr<$value>) -> Self {
                $parts {
                    nrows: m.nrows,
                    ncols: m.ncols,
                    row_ptr: m.row_ptr,
                    cols: m.cols,
                    $field: m.values,
                }
            }
        }

        impl serde::Serialize for Csr<$value> {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                /// The fields of the parts struct, borrowed (no copy of the arrays).
                #[derive(serde::Serialize)]
                #[serde(rename = $name)]
                struct Borrowed<'a> {
                    nrows: usize,
                    ncols: usize,
                    #[serde(with = "crate::blob::usizes")]
                    row_ptr: &'a [usize],
                    #[serde(with = "crate::blob::u32s")]
                    cols: &'a [u32],
                    #[serde(with = $blob)]
                    $field: &'a [$value],
                }
                Borrowed {
                    nrows: self.nrows,
                    ncols: self.ncols,
                    row_ptr: &self.row_ptr,
                    cols: &self.cols,
                    $field: &self.values,
                }
                .serialize(s)
            }
        }

        impl<'de> serde::Deserialize<'de> for Csr<$value> {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let p = <$parts as serde::Deserialize>::deserialize(d)?;
                Csr::try_from(p).map_err(serde::de::Error::custom)
            }
        }
    };
}

csr_serde!(
    Real,
    ScalarCsrParts,
    "ScalarCsrParts",
    values,
    "crate::blob::f64s"
);
csr_serde!(
    [Real; 3],
    DiagCsrParts,
    "DiagCsrParts",
    values,
    "crate::blob::f64x3s"
);
csr_serde!(
    [Real; 9],
    BlockCsrParts,
    "BlockCsrParts",
    blocks,
    "crate::blob::f64x9s"
);
