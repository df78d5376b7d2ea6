//! Column declarations, a leaf of the crate: a table's columns written once.
//!
//! This module owns [`Column`], one column of a table: its name and its
//! typed value ([`Get`]). A table is a `const` array of them, in file order
//! (`table::COLUMNS` for `runs.csv` and `runs.parquet`, `cells::COLUMNS`
//! for `cells.csv`), and everything else is
//! derived from that array: the CSV header ([`header_len`] and
//! [`header_bytes`], at compile time), the CSV lines ([`csv_record`]), the
//! Parquet schema and columns, and the tests that hold the docs' lists and
//! the row structs' field names (read back by serde) to it.
//!
//! Values are written as they always were: integers in decimal, floats as
//! Rust's `Display` text (shortest round trip: `100`, `0.5`, `NaN`), text
//! as is (quoted by the `csv` crate where needed).

use std::borrow::Cow;

/// The typed value of a column in a row of type `T`.
pub enum Get<T: 'static> {
    /// An unsigned integer (Parquet INT64).
    Int(fn(&T) -> u64),
    /// A float (Parquet DOUBLE).
    Float(fn(&T) -> f64),
    /// Text (Parquet UTF8).
    Text(fn(&T) -> &str),
}

impl<T> Clone for Get<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Get<T> {}

/// One column of a table of rows of type `T`.
pub struct Column<T: 'static> {
    /// The name, in the header.
    pub name: &'static str,
    /// The value in a row.
    pub get: Get<T>,
}

impl<T> Clone for Column<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Column<T> {}

impl<T> std::fmt::Debug for Column<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.get {
            Get::Int(_) => "int",
            Get::Float(_) => "float",
            Get::Text(_) => "text",
        };
        f.debug_struct("Column").field("name", &self.name).field("kind", &kind).finish()
    }
}

impl<T> Column<T> {
    /// The CSV text of the column in `row`.
    pub fn text<'a>(&self, row: &'a T) -> Cow<'a, str> {
        match self.get {
            Get::Int(f) => Cow::Owned(f(row).to_string()),
            Get::Float(f) => Cow::Owned(f(row).to_string()),
            Get::Text(f) => Cow::Borrowed(f(row)),
        }
    }
}

/// The length of the header of `columns`: their names joined by `,`.
pub const fn header_len<T>(columns: &[Column<T>]) -> usize {
    let mut len = 0;
    let mut i = 0;
    while i < columns.len() {
        if i > 0 {
            len += 1;
        }
        len += columns[i].name.len();
        i += 1;
    }
    len
}

/// The header of `columns`, their names joined by `,`, as bytes (`N` is
/// [`header_len`]); a table's `HEADER` is this, evaluated at compile time.
pub const fn header_bytes<T, const N: usize>(columns: &[Column<T>]) -> [u8; N] {
    let mut out = [0u8; N];
    let mut at = 0;
    let mut i = 0;
    while i < columns.len() {
        if i > 0 {
            out[at] = b',';
            at += 1;
        }
        let name = columns[i].name.as_bytes();
        let mut j = 0;
        while j < name.len() {
            out[at] = name[j];
            at += 1;
            j += 1;
        }
        i += 1;
    }
    out
}

/// Writes `row` as one CSV record of `columns`.
///
/// # Errors
/// The `csv` crate's error.
pub fn csv_record<T, W: std::io::Write>(
    w: &mut csv::Writer<W>,
    columns: &[Column<T>],
    row: &T,
) -> csv::Result<()> {
    for c in columns {
        w.write_field(c.text(row).as_bytes())?;
    }
    // An empty record ends the one written field by field.
    w.write_record(None::<&[u8]>)
}

/// The CSV text of `rows`: the header of `columns` first when `header`,
/// then one record per row.
///
/// # Errors
/// The `csv` crate's error.
pub fn csv_bytes<T>(columns: &[Column<T>], rows: &[T], header: bool) -> csv::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    if header {
        w.write_record(columns.iter().map(|c| c.name))?;
    }
    for r in rows {
        csv_record(&mut w, columns, r)?;
    }
    w.flush()?;
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

#[cfg(test)]
pub(crate) mod tests;
