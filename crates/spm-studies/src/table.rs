//! The Markdown tables of the doc pages: a header, one alignment per column and rows of
//! cells, rendered as `| a | b |` lines under a `|---|---:|` separator.
//!
//! These few lines stand in for a table crate (such as `tabled`), which would cost CI more
//! compile time than they do.

use std::fmt;

/// A column's alignment: `---` (the renderer's default, left) or `---:` (right).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Align {
    Left,
    Right,
}

/// A Markdown table. A cell is plain text: the table escapes its `|` as `\|` and turns a
/// line break into a space, so that every row stays one line of the table.
#[derive(Clone, Debug)]
pub(crate) struct Table {
    header: Vec<String>,
    align: Vec<Align>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headers, every column left-aligned.
    pub(crate) fn new<S: ToString>(header: impl IntoIterator<Item = S>) -> Self {
        let header: Vec<String> = header.into_iter().map(|h| h.to_string()).collect();
        let align = vec![Align::Left; header.len()];
        Table {
            header,
            align,
            rows: Vec::new(),
        }
    }

    /// Right-aligns the columns `cols` (0-based).
    pub(crate) fn right(mut self, cols: impl IntoIterator<Item = usize>) -> Self {
        for c in cols {
            self.align[c] = Align::Right;
        }
        self
    }

    /// Appends a row; debug builds check that it has one cell per column.
    pub(crate) fn row<S: ToString>(&mut self, cells: impl IntoIterator<Item = S>) {
        let cells: Vec<String> = cells.into_iter().map(|c| c.to_string()).collect();
        debug_assert_eq!(cells.len(), self.header.len(), "cells of row {cells:?}");
        self.rows.push(cells);
    }

    /// The last row appended as its line of the table (empty before the first row), for
    /// progress reports.
    pub(crate) fn last_row(&self) -> String {
        self.rows.last().map_or_else(String::new, |r| line(r))
    }

    /// The table: header, separator and rows, each line ending in `\n`.
    pub(crate) fn render(&self) -> String {
        self.to_string()
    }
}

/// One line of cells: `| a | b |\n`.
fn line(cells: &[String]) -> String {
    let cells: Vec<String> = cells
        .iter()
        .map(|c| c.replace('|', "\\|").replace('\n', " "))
        .collect();
    format!("| {} |\n", cells.join(" | "))
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&line(&self.header))?;
        f.write_str("|")?;
        for a in &self.align {
            f.write_str(match a {
                Align::Left => "---|",
                Align::Right => "---:|",
            })?;
        }
        f.write_str("\n")?;
        self.rows.iter().try_for_each(|r| f.write_str(&line(r)))
    }
}

#[cfg(test)]
mod tests {
    use super::Table;

    #[test]
    fn header_separator_and_rows() {
        let mut t = Table::new(["a", "b"]);
        t.row([1, 2]);
        t.row(["x".to_string(), format!("{:.3}", 0.5)]);
        assert_eq!(
            t.render(),
            "| a | b |\n|---|---|\n| 1 | 2 |\n| x | 0.500 |\n"
        );
        assert_eq!(t.last_row(), "| x | 0.500 |\n");
        assert_eq!(t.to_string(), t.render());
    }

    #[test]
    fn right_alignment() {
        let t = Table::new(["class", "rows", "error"]).right(1..3);
        assert_eq!(t.render(), "| class | rows | error |\n|---|---:|---:|\n");
    }

    #[test]
    fn pipes_escaped_and_line_breaks_joined() {
        let mut t = Table::new(["max|λ|"]);
        t.row(["failed:\nmax |v| = 1"]);
        assert_eq!(
            t.render(),
            "| max\\|λ\\| |\n|---|\n| failed: max \\|v\\| = 1 |\n"
        );
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "cells of row")]
    fn wrong_cell_count() {
        Table::new(["a", "b"]).row(["1"]);
    }
}
