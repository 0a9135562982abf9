//! Transfer functions as CSV: a first column `frequency_hz` (Hz, strictly increasing), then per
//! channel a column named after the channel holding |H|, optionally followed directly by
//! `<channel>_phase_deg` (phase of H in degrees). Channels keep file order.
//!
//! # Conventions
//!
//! - Comma-separated, one header line, no quoting (channel names may not contain `,`, `"` or
//!   line breaks); fields are trimmed; blank lines are skipped; `\r\n` and a UTF-8 byte-order
//!   mark are accepted.
//! - |H| is the magnitude of the complex ratio H = response / reference, non-negative and
//!   finite; the phase is arg H in degrees (any finite value; the writer gives (−180°, 180°]).
//! - The writer checks the data, then writes [`FrfCsv::table`] with the one table writer
//!   ([`super::table`]): the shortest decimal that reads back to the same `f64`, so a
//!   write → read round trip is exact.
//! - Errors name the line (1-based) and the column (1-based field index).

use std::path::{Path, PathBuf};

use rustfft::num_complex::Complex64;

use super::table::{Column, Number, Table, TableFormat};
use crate::math;

/// One channel: its name, |H| and optionally the phase in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvChannel {
    /// Channel label (the column name).
    pub name: String,
    /// |H| at each frequency.
    pub magnitude: Vec<f64>,
    /// Phase of H in degrees at each frequency, when the file has `<name>_phase_deg`.
    pub phase_deg: Option<Vec<f64>>,
}

impl CsvChannel {
    /// A channel from complex H: |H| and the phase in degrees.
    pub fn from_complex(name: &str, h: &[Complex64]) -> Self {
        Self {
            name: name.to_owned(),
            magnitude: h.iter().map(|z| math::norm(*z)).collect(),
            phase_deg: Some(h.iter().map(|z| math::arg(*z).to_degrees()).collect()),
        }
    }

    /// H as complex values: |H| e^{i·phase}, or |H| as a real number when there is no phase.
    pub fn to_complex(&self) -> Vec<Complex64> {
        match &self.phase_deg {
            Some(p) => self
                .magnitude
                .iter()
                .zip(p)
                .map(|(&m, &d)| math::from_polar(m, d.to_radians()))
                .collect(),
            None => self
                .magnitude
                .iter()
                .map(|&m| Complex64::new(m, 0.0))
                .collect(),
        }
    }
}

/// Transfer functions read from or written to CSV.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrfCsv {
    /// Frequencies, Hz, strictly increasing.
    pub frequency_hz: Vec<f64>,
    /// Channels in file order.
    pub channels: Vec<CsvChannel>,
}

impl FrfCsv {
    /// The channel called `name`, if any.
    pub fn channel(&self, name: &str) -> Option<&CsvChannel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The file as a [`Table`]: `frequency_hz`, then per channel `<name>` (|H|, no unit) and
    /// `<name>_phase_deg`, every number in shortest round-trip form. Unchecked: [`to_string`]
    /// checks the data first.
    pub fn table(&self) -> Table<'_> {
        let mut t = Table::new();
        t.push(Column::real(
            "frequency",
            "hz",
            &self.frequency_hz[..],
            Number::Shortest,
        ));
        for c in &self.channels {
            t.push(Column::real(
                c.name.as_str(),
                "",
                &c.magnitude[..],
                Number::Shortest,
            ));
            if let Some(p) = &c.phase_deg {
                t.push(Column::real(
                    format!("{}_phase", c.name),
                    "deg",
                    &p[..],
                    Number::Shortest,
                ));
            }
        }
        t
    }
}

/// What went wrong with a transfer-function CSV. Lines and columns are 1-based.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum FrfCsvError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The first column of the header is not `frequency_hz` (or there is no header).
    #[error("line {line}, column 1: the first column must be `frequency_hz`, found {found:?}")]
    #[diagnostic(code(slipsim::frfcsv::missing_frequency))]
    MissingFrequency {
        /// Line of the header.
        line: usize,
        /// What the first header field is.
        found: String,
    },
    /// A header field is unusable: empty, a duplicate, or a phase column that does not follow
    /// its magnitude column.
    #[error("line {line}, column {column}: bad column name {name:?}: {problem}")]
    #[diagnostic(code(slipsim::frfcsv::header))]
    Header {
        /// Line of the header.
        line: usize,
        /// Column.
        column: usize,
        /// The name.
        name: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// A row has a different number of fields from the header.
    #[error("line {line}: {found} fields, but the header has {expected}")]
    #[diagnostic(code(slipsim::frfcsv::ragged))]
    Ragged {
        /// Line.
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        found: usize,
    },
    /// A field is not a finite number (or a magnitude is negative).
    #[error("line {line}, column {column} ({name}): {problem}: {text:?}")]
    #[diagnostic(code(slipsim::frfcsv::number))]
    Number {
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// Column name.
        name: String,
        /// The field's text.
        text: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// A frequency is not greater than the one before.
    #[error(
        "line {line}, column 1: frequency {found} Hz is not greater than {previous} Hz on the line before"
    )]
    #[diagnostic(code(slipsim::frfcsv::non_increasing))]
    NonIncreasing {
        /// Line.
        line: usize,
        /// Frequency on the previous data line, Hz.
        previous: f64,
        /// Frequency on this line, Hz.
        found: f64,
    },
    /// The file has a header but no data rows.
    #[error("line {line}: no data rows after the header")]
    #[diagnostic(code(slipsim::frfcsv::no_data))]
    NoData {
        /// Line of the header.
        line: usize,
    },
    /// The data cannot be written (lengths differ, bad channel name).
    #[error("cannot write CSV: {problem}")]
    #[diagnostic(code(slipsim::frfcsv::unwritable))]
    Unwritable {
        /// What is wrong.
        problem: String,
    },
}

const PHASE_SUFFIX: &str = "_phase_deg";

/// What one column holds.
enum Col {
    Frequency,
    Magnitude(usize),
    Phase(usize),
}

/// Read a transfer-function CSV file.
pub fn read(path: &Path) -> Result<FrfCsv, FrfCsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| FrfCsvError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&text)
}

/// Parse transfer-function CSV text.
pub fn parse(text: &str) -> Result<FrfCsv, FrfCsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty());

    let Some((header_line, header)) = lines.next() else {
        return Err(FrfCsvError::MissingFrequency {
            line: 1,
            found: String::new(),
        });
    };
    let names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    if names[0] != "frequency_hz" {
        return Err(FrfCsvError::MissingFrequency {
            line: header_line,
            found: names[0].to_owned(),
        });
    }
    let mut out = FrfCsv::default();
    let mut cols = vec![Col::Frequency];
    for (i, &name) in names.iter().enumerate().skip(1) {
        let bad = |problem| FrfCsvError::Header {
            line: header_line,
            column: i + 1,
            name: name.to_owned(),
            problem,
        };
        if name.is_empty() {
            return Err(bad("empty column name"));
        }
        if name == "frequency_hz" || names[..i].contains(&name) {
            return Err(bad("duplicate column"));
        }
        if let Some(channel) = name.strip_suffix(PHASE_SUFFIX) {
            match (cols.last(), out.channels.last_mut()) {
                (Some(Col::Magnitude(k)), Some(c)) if c.name == channel => {
                    c.phase_deg = Some(Vec::new());
                    cols.push(Col::Phase(*k));
                    continue;
                }
                _ => {
                    return Err(bad(
                        "a phase column must directly follow the magnitude column of its channel",
                    ));
                }
            }
        }
        cols.push(Col::Magnitude(out.channels.len()));
        out.channels.push(CsvChannel {
            name: name.to_owned(),
            magnitude: Vec::new(),
            phase_deg: None,
        });
    }

    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(|s| s.trim()).collect();
        if fields.len() != names.len() {
            return Err(FrfCsvError::Ragged {
                line,
                expected: names.len(),
                found: fields.len(),
            });
        }
        for (j, (&field, col)) in fields.iter().zip(&cols).enumerate() {
            let bad = |problem| FrfCsvError::Number {
                line,
                column: j + 1,
                name: names[j].to_owned(),
                text: field.to_owned(),
                problem,
            };
            let v: f64 = field.parse().map_err(|_| bad("not a number"))?;
            if !v.is_finite() {
                return Err(bad("not a finite number"));
            }
            match *col {
                Col::Frequency => {
                    if let Some(&previous) = out.frequency_hz.last()
                        && v <= previous
                    {
                        return Err(FrfCsvError::NonIncreasing {
                            line,
                            previous,
                            found: v,
                        });
                    }
                    out.frequency_hz.push(v);
                }
                Col::Magnitude(k) => {
                    if v < 0.0 {
                        return Err(bad("a magnitude |H| cannot be negative"));
                    }
                    out.channels[k].magnitude.push(v);
                }
                Col::Phase(k) => {
                    if let Some(p) = out.channels[k].phase_deg.as_mut() {
                        p.push(v);
                    }
                }
            }
        }
    }
    if out.frequency_hz.is_empty() {
        return Err(FrfCsvError::NoData { line: header_line });
    }
    Ok(out)
}

/// Write `data` to `path` atomically. Validates first: nothing is written on error.
pub fn write(path: &Path, data: &FrfCsv) -> Result<(), FrfCsvError> {
    let text = to_string(data)?;
    super::atomic::write_atomic(path, text.as_bytes()).map_err(|source| FrfCsvError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Format `data` as CSV text (see the module docs).
pub fn to_string(data: &FrfCsv) -> Result<String, FrfCsvError> {
    let bad = |problem: String| FrfCsvError::Unwritable { problem };
    let n = data.frequency_hz.len();
    if n == 0 {
        return Err(bad("no frequencies".into()));
    }
    if let Some(w) = data
        .frequency_hz
        .windows(2)
        .find(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(bad(format!(
            "frequencies must increase strictly ({} Hz then {} Hz)",
            w[0], w[1]
        )));
    }
    let mut seen: Vec<&str> = vec!["frequency_hz"];
    for c in &data.channels {
        let name = c.name.as_str();
        if name.is_empty()
            || name != name.trim()
            || name.contains([',', '"', '\n', '\r'])
            || name.ends_with(PHASE_SUFFIX)
        {
            return Err(bad(format!("unusable channel name {name:?}")));
        }
        if seen.contains(&name) {
            return Err(bad(format!("duplicate channel name {name:?}")));
        }
        seen.push(name);
        let phase_len = c.phase_deg.as_ref().map_or(n, Vec::len);
        if c.magnitude.len() != n || phase_len != n {
            return Err(bad(format!(
                "channel {name:?} has {} magnitudes and {phase_len} phases for {n} frequencies",
                c.magnitude.len()
            )));
        }
        if c.magnitude.iter().any(|m| !m.is_finite() || *m < 0.0) {
            return Err(bad(format!(
                "channel {name:?} has a magnitude that is negative or not finite"
            )));
        }
        if c.phase_deg.iter().flatten().any(|p| !p.is_finite()) {
            return Err(bad(format!(
                "channel {name:?} has a phase that is not finite"
            )));
        }
    }
    if data.frequency_hz.iter().any(|f| !f.is_finite()) {
        return Err(bad("a frequency is not finite".into()));
    }
    let bytes = data
        .table()
        .encode(TableFormat::Csv)
        .map_err(|e| bad(e.to_string()))?;
    Ok(String::from_utf8(bytes).expect("CSV text is UTF-8"))
}
