//! Tables: named columns that carry their units, written by one function ([`Table::encode`])
//! in the [`TableFormat`] asked for. Every CSV file the commands write is a [`Table`].
//!
//! # Conventions
//!
//! - A table is a list of columns of equal length, written in the order they were pushed. A
//!   column has a name, a unit, and typed values: numbers (`f64`, each column with its own
//!   [`Number`] format), integers, booleans or text.
//! - The header of a column is `<name>_<unit>` when it has a unit (`frequency_hz`, `t_s`,
//!   `force_lbf`, `reference_g2hz`), `<name>` alone when it has none (dimensionless numbers,
//!   counts, flags, labels). The unit is the symbol the numbers are in at the boundary (SI
//!   inside): slipsim's are short lowercase symbols (`s`, `hz`, `g`, `g2hz` for g²/Hz, `deg`,
//!   `db`, `lbf`, `in`, `v`, `a`, `va`, `ohm`), a quotient written `_per_`. Headers are unique
//!   and never empty.
//! - Numbers that are not finite (NaN: no value, e.g. no control error before the first
//!   estimate; ±∞) are written as an empty field. A missing value is NaN.
//! - [`Number::Shortest`], [`Number::ShortestGeneral`] and [`Number::ShortestExp`] print the
//!   shortest decimal that reads back to the same `f64` (a write → read round trip is exact);
//!   [`Number::Exp`] and [`Number::Fixed`] round to the digits asked for.
//!
//! # CSV
//!
//! Comma-separated, UTF-8 without a byte-order mark, one header line, every line (the last
//! too) ended by `\n`. A field (header or text) is quoted as RFC 4180 says — `"…"`, a `"`
//! inside doubled — when it holds a comma, a quote, a line break, or white space at either end
//! (readers that trim fields would lose it); a text column may ask for quotes on every field
//! ([`Quote::Always`]). Numbers, integers and booleans (`true`, `false`) are never quoted. A
//! table without columns is an empty file. [`parse_csv`] reads the format back.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How a column of numbers is printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Number {
    /// Shortest round trip, plain decimal (`{}`): `1`, `0.25`, `0.0000012`.
    Shortest,
    /// Shortest round trip with a decimal point or an exponent (`{:?}`): `1.0`, `0.25`,
    /// `1.2e-6` (exponent form below 1e-4 and from 1e16 on).
    ShortestGeneral,
    /// Shortest round trip in exponent form (`{:e}`): `1e0`, `2.5e-1`.
    ShortestExp,
    /// Exponent form with this many digits after the point (`{:.Ne}`): `2.500000e-1`.
    Exp(usize),
    /// Fixed point with this many digits after the point (`{:.N}`): `0.250000`.
    Fixed(usize),
}

/// When the fields of a text column are quoted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quote {
    /// Only where the field needs it (see the module docs).
    AsNeeded,
    /// Every field, the empty ones too (`""`).
    Always,
}

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Values<'a> {
    /// Numbers, printed in `format`; a non-finite one is an empty field.
    Real {
        /// The numbers (borrowed where the caller has them already).
        values: Cow<'a, [f64]>,
        /// How they are printed.
        format: Number,
    },
    /// Integers.
    Integer(Vec<i64>),
    /// Flags, `true` or `false`.
    Bool(Vec<bool>),
    /// Text, quoted by `quote`.
    Text {
        /// The fields.
        values: Vec<String>,
        /// When they are quoted.
        quote: Quote,
    },
}

impl Values<'_> {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Values::Real { values, .. } => values.len(),
            Values::Integer(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Text { values, .. } => values.len(),
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One named column with its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Column<'a> {
    /// Name, e.g. `frequency`, `8`, `8_phase`.
    pub name: String,
    /// Unit symbol, e.g. `hz`, `deg`; empty for none.
    pub unit: String,
    /// The values.
    pub values: Values<'a>,
}

impl<'a> Column<'a> {
    /// A column of numbers in `unit` (empty: none), printed in `format`.
    pub fn real(
        name: impl Into<String>,
        unit: impl Into<String>,
        values: impl Into<Cow<'a, [f64]>>,
        format: Number,
    ) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            values: Values::Real {
                values: values.into(),
                format,
            },
        }
    }

    /// A column of integers (counts, indices) in `unit` (empty: none).
    pub fn integer(
        name: impl Into<String>,
        unit: impl Into<String>,
        values: impl IntoIterator<Item = i64>,
    ) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            values: Values::Integer(values.into_iter().collect()),
        }
    }

    /// A column of flags (no unit).
    pub fn boolean(name: impl Into<String>, values: impl IntoIterator<Item = bool>) -> Self {
        Self {
            name: name.into(),
            unit: String::new(),
            values: Values::Bool(values.into_iter().collect()),
        }
    }

    /// A column of text (labels, messages; no unit), quoted by `quote`.
    pub fn text(
        name: impl Into<String>,
        values: impl IntoIterator<Item = String>,
        quote: Quote,
    ) -> Self {
        Self {
            name: name.into(),
            unit: String::new(),
            values: Values::Text {
                values: values.into_iter().collect(),
                quote,
            },
        }
    }

    /// The column's header: `<name>_<unit>`, or `<name>` without a unit.
    pub fn header(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{}_{}", self.name, self.unit)
        }
    }
}

/// The formats a [`Table`] can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TableFormat {
    /// Comma-separated values (see the module docs).
    Csv,
}

/// What went wrong writing or reading a table. Lines are 1-based.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum TableError {
    /// The file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A column's length differs from the first column's.
    #[error("column {header:?} has {found} values, but the first column has {expected}")]
    #[diagnostic(code(slipsim::table::ragged_column))]
    RaggedColumn {
        /// The column's header.
        header: String,
        /// Values of the first column.
        expected: usize,
        /// Values of this one.
        found: usize,
    },
    /// A column has no name.
    #[error("column {column} (1-based) has no name")]
    #[diagnostic(code(slipsim::table::empty_name))]
    EmptyName {
        /// The column, 1-based.
        column: usize,
    },
    /// Two columns have the same header.
    #[error("two columns are called {header:?}")]
    #[diagnostic(code(slipsim::table::duplicate))]
    DuplicateHeader {
        /// The header.
        header: String,
    },
    /// Read: a quoted field is not closed, or text follows its closing quote.
    #[error("line {line}: {problem}")]
    #[diagnostic(code(slipsim::table::syntax))]
    Syntax {
        /// Line where the field starts.
        line: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// Read: a row has a different number of fields from the header.
    #[error("line {line}: {found} fields, but the header has {expected}")]
    #[diagnostic(code(slipsim::table::ragged_row))]
    RaggedRow {
        /// Line.
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        found: usize,
    },
    /// Read: no column has this header.
    #[error("no column {header:?}")]
    #[diagnostic(code(slipsim::table::no_column))]
    NoColumn {
        /// The header asked for.
        header: String,
    },
    /// Read: a field of a number column is neither empty nor a number.
    #[error("line {line}, column {header:?}: not a number: {text:?}")]
    #[diagnostic(code(slipsim::table::number))]
    Number {
        /// Line.
        line: usize,
        /// The column's header.
        header: String,
        /// The field.
        text: String,
    },
}

/// Named columns of equal length, written by [`Table::encode`].
///
/// ```
/// use slipsim::io::table::{Column, Number, Table, TableFormat};
///
/// let mut t = Table::new();
/// t.push(Column::real("frequency", "hz", vec![10.0, 20.0], Number::Shortest));
/// t.push(Column::real("8", "", vec![1.5, f64::NAN], Number::Exp(2)));
/// let csv = t.encode(TableFormat::Csv).unwrap();
/// assert_eq!(csv, b"frequency_hz,8\n10,1.50e0\n20,\n");
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table<'a> {
    columns: Vec<Column<'a>>,
}

impl<'a> Table<'a> {
    /// A table without columns.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append `column` (checked when the table is encoded).
    pub fn push(&mut self, column: Column<'a>) -> &mut Self {
        self.columns.push(column);
        self
    }

    /// The columns, in order.
    pub fn columns(&self) -> &[Column<'a>] {
        &self.columns
    }

    /// Number of rows: the first column's length (0 without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// Check the table: every column named, as long as the first, and every header unique.
    pub fn check(&self) -> Result<(), TableError> {
        let rows = self.rows();
        let mut seen: Vec<String> = Vec::with_capacity(self.columns.len());
        for (j, c) in self.columns.iter().enumerate() {
            if c.name.is_empty() {
                return Err(TableError::EmptyName { column: j + 1 });
            }
            let header = c.header();
            if c.values.len() != rows {
                return Err(TableError::RaggedColumn {
                    header,
                    expected: rows,
                    found: c.values.len(),
                });
            }
            if seen.contains(&header) {
                return Err(TableError::DuplicateHeader { header });
            }
            seen.push(header);
        }
        Ok(())
    }

    /// The table's bytes in `format`: the one place that picks how a table is written.
    /// Checks first ([`Table::check`]).
    pub fn encode(&self, format: TableFormat) -> Result<Vec<u8>, TableError> {
        self.check()?;
        Ok(match format {
            TableFormat::Csv => self.csv().into_bytes(),
        })
    }

    /// Write the table to `path` in `format`, atomically ([`super::atomic::write_atomic`]). Nothing is
    /// written when the table fails its check.
    pub fn write(&self, path: &Path, format: TableFormat) -> Result<(), TableError> {
        let bytes = self.encode(format)?;
        super::atomic::write_atomic(path, &bytes).map_err(|source| TableError::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// CSV text (checked by the caller).
    fn csv(&self) -> String {
        if self.columns.is_empty() {
            return String::new();
        }
        let rows = self.rows();
        let mut s = String::with_capacity((rows + 1) * self.columns.len() * 14);
        for (j, c) in self.columns.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            push_text(&mut s, &c.header(), Quote::AsNeeded);
        }
        s.push('\n');
        for i in 0..rows {
            for (j, c) in self.columns.iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                push_value(&mut s, &c.values, i);
            }
            s.push('\n');
        }
        s
    }
}

/// Append value `i` of `values` as a CSV field.
fn push_value(s: &mut String, values: &Values<'_>, i: usize) {
    // Writing to a String cannot fail.
    let _ = match values {
        Values::Real { values, format } => {
            let v = values[i];
            if !v.is_finite() {
                return;
            }
            match *format {
                Number::Shortest => write!(s, "{v}"),
                Number::ShortestGeneral => write!(s, "{v:?}"),
                Number::ShortestExp => write!(s, "{v:e}"),
                Number::Exp(n) => write!(s, "{v:.n$e}"),
                Number::Fixed(n) => write!(s, "{v:.n$}"),
            }
        }
        Values::Integer(v) => write!(s, "{}", v[i]),
        Values::Bool(v) => write!(s, "{}", v[i]),
        Values::Text { values, quote } => {
            push_text(s, &values[i], *quote);
            Ok(())
        }
    };
}

/// Whether a CSV field must be quoted to read back as itself.
fn needs_quotes(text: &str) -> bool {
    text.contains([',', '"', '\n', '\r']) || text.trim() != text
}

/// Append `text` as a CSV field, quoted by `quote`.
fn push_text(s: &mut String, text: &str, quote: Quote) {
    if quote == Quote::Always || needs_quotes(text) {
        s.push('"');
        s.push_str(&text.replace('"', "\"\""));
        s.push('"');
    } else {
        s.push_str(text);
    }
}

/// A CSV table read back by [`parse_csv`]: the header fields and every row's fields, unquoted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CsvText {
    /// The header's fields.
    pub header: Vec<String>,
    /// The rows' fields, each row as long as the header.
    pub rows: Vec<Vec<String>>,
    /// The line each row starts on (1-based), for messages.
    pub lines: Vec<usize>,
}

impl CsvText {
    /// The index of the column with header `header`.
    pub fn position(&self, header: &str) -> Result<usize, TableError> {
        self.header
            .iter()
            .position(|h| h == header)
            .ok_or_else(|| TableError::NoColumn {
                header: header.to_owned(),
            })
    }

    /// The fields of the column with header `header`.
    pub fn texts(&self, header: &str) -> Result<Vec<&str>, TableError> {
        let j = self.position(header)?;
        Ok(self.rows.iter().map(|r| r[j].as_str()).collect())
    }

    /// The column with header `header` as numbers, an empty field as NaN.
    pub fn reals(&self, header: &str) -> Result<Vec<f64>, TableError> {
        let j = self.position(header)?;
        self.rows
            .iter()
            .zip(&self.lines)
            .map(|(r, &line)| {
                let t = r[j].as_str();
                if t.is_empty() {
                    return Ok(f64::NAN);
                }
                t.parse().map_err(|_| TableError::Number {
                    line,
                    header: header.to_owned(),
                    text: t.to_owned(),
                })
            })
            .collect()
    }
}

/// Read CSV text as the module docs describe it (RFC 4180: quoted fields may hold commas,
/// doubled quotes and line breaks; `\r\n` line ends are accepted). Fields are not trimmed. An
/// empty text has no header and no rows.
pub fn parse_csv(text: &str) -> Result<CsvText, TableError> {
    let mut records: Vec<(usize, Vec<String>)> = Vec::new();
    let mut chars = text.chars().peekable();
    let mut line = 1;
    while chars.peek().is_some() {
        let start = line;
        let mut record = Vec::new();
        loop {
            let mut field = String::new();
            if chars.peek() == Some(&'"') {
                chars.next();
                loop {
                    match chars.next() {
                        None => {
                            return Err(TableError::Syntax {
                                line: start,
                                problem: "a quoted field is not closed",
                            });
                        }
                        Some('"') if chars.peek() == Some(&'"') => {
                            chars.next();
                            field.push('"');
                        }
                        Some('"') => break,
                        Some(c) => {
                            if c == '\n' {
                                line += 1;
                            }
                            field.push(c);
                        }
                    }
                }
                if !matches!(chars.peek(), None | Some(',' | '\n' | '\r')) {
                    return Err(TableError::Syntax {
                        line,
                        problem: "text after the closing quote of a field",
                    });
                }
            } else {
                while let Some(&c) = chars.peek() {
                    if matches!(c, ',' | '\n' | '\r') {
                        break;
                    }
                    field.push(c);
                    chars.next();
                }
            }
            record.push(field);
            match chars.next() {
                Some(',') => continue,
                Some('\r') => {
                    if chars.peek() == Some(&'\n') {
                        chars.next();
                    }
                    line += 1;
                    break;
                }
                Some('\n') => {
                    line += 1;
                    break;
                }
                _ => break,
            }
        }
        records.push((start, record));
    }
    let mut records = records.into_iter();
    let Some((_, header)) = records.next() else {
        return Ok(CsvText::default());
    };
    let mut out = CsvText {
        header,
        ..CsvText::default()
    };
    for (line, row) in records {
        if row.len() != out.header.len() {
            return Err(TableError::RaggedRow {
                line,
                expected: out.header.len(),
                found: row.len(),
            });
        }
        out.rows.push(row);
        out.lines.push(line);
    }
    Ok(out)
}
