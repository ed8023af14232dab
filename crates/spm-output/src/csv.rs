//! Reading back the numeric CSV tables spm writes (a header line, then numbers), with the
//! `csv` crate.

use std::path::{Path, PathBuf};

/// A table that could not be read: which file, and where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CsvError {
    #[error("{}: {error}", path.display())]
    Read { path: PathBuf, error: ::csv::Error },
    #[error("{} line {line}: field {field} ({text:?}) is not a number", path.display())]
    NotANumber {
        path: PathBuf,
        line: u64,
        field: usize,
        text: String,
    },
    #[error("{} line {line}: {found} fields, expected {expected}", path.display())]
    Width {
        path: PathBuf,
        line: u64,
        found: usize,
        expected: usize,
    },
}

/// The rows of a numeric CSV file after its header line; every field must parse as an
/// f64 (`NaN` and `inf` do).
pub fn read_rows(path: &Path) -> Result<Vec<Vec<f64>>, CsvError> {
    let read = |error| CsvError::Read {
        path: path.to_path_buf(),
        error,
    };
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(read)?;
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(read)?;
        let line = record.position().map_or(0, |p| p.line());
        let row = record
            .iter()
            .enumerate()
            .map(|(field, text)| {
                text.trim()
                    .parse::<f64>()
                    .map_err(|_| CsvError::NotANumber {
                        path: path.to_path_buf(),
                        line,
                        field: field + 1,
                        text: text.to_string(),
                    })
            })
            .collect::<Result<Vec<f64>, CsvError>>()?;
        rows.push(row);
    }
    Ok(rows)
}

/// [`read_rows`] with exactly `N` fields per row.
pub fn read_rows_of<const N: usize>(path: &Path) -> Result<Vec<[f64; N]>, CsvError> {
    read_rows(path)?
        .into_iter()
        .enumerate()
        .map(|(i, row)| {
            let found = row.len();
            row.try_into().map_err(|_| CsvError::Width {
                path: path.to_path_buf(),
                line: i as u64 + 2,
                found,
                expected: N,
            })
        })
        .collect()
}

/// Column `c` of `rows`.
pub fn column(rows: &[Vec<f64>], c: usize) -> Vec<f64> {
    rows.iter().map(|r| r[c]).collect()
}
