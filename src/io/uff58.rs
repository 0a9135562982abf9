//! Universal File Format dataset 58 ("function at nodal DOF"), ASCII and the 58b binary variant:
//! the exchange format for measured transfer functions, spectra and time histories (pyuff,
//! SDynPy, ME'scope, Simcenter). One [`Uff58`] holds one dataset: records 1–11 as typed fields
//! and record 12 (the data) as real or complex values.
//!
//! # Conventions
//!
//! - **Units.** Values are written and read exactly as given; slipsim writes frequency in Hz
//!   (abscissa specific data type 18) and FRFs as the complex ratio H = response / reference
//!   (e.g. acceleration over acceleration for a transmissibility-like FRF), with the units in the
//!   record 8–11 labels. No unit conversion happens in this module.
//! - **Nodes and directions.** slipsim's labels travel in the entity-name fields of record 6
//!   (`"C"`, `"8"`; at most 10 characters); the node field holds the numeric node id (0 when the
//!   label is not a number). The model is x-only, so slipsim writes direction 1 (+X translation).
//!   Directions follow the UFF codes: 0 scalar, ±1..±3 translation, ±4..±6 rotation.
//! - **Records written.** Records 1–11 always (empty ID lines and labels as `NONE`, as the format
//!   requires), then record 12 in the format of its case: 6E13.5 for single precision, 4E20.12
//!   for double, 2(E13.5,E20.12) and E13.5,2E20.12 for double with uneven abscissa. ASCII double
//!   keeps 13 significant digits; 58b binary is little-endian IEEE 754 and bit-exact. Abscissa
//!   minimum, increment and uneven ASCII abscissa values are E13.5 (6 significant digits) —
//!   a limit of the format, not of slipsim; 58b uneven abscissa values are stored at the
//!   ordinate's precision.
//! - **Reading.** Fixed Fortran columns as the dataset-58 description gives them; a blank
//!   numeric header field reads as 0 (Fortran's rule), but a blank or malformed data field is an
//!   error. Numbers may use `E` or `D` exponents. In 58b the byte count on the header line is
//!   not trusted (pyuff 2.5 writes `num_pts × 8` even for complex data): the size comes from
//!   record 7 and the closing `-1` must follow the data. Only datasets 58 and 58b are accepted.
//!   The reader never panics; every error names the line (1-based) and, where it applies, the
//!   record and columns.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use rustfft::num_complex::Complex64;

/// Function type (record 6 field 1). A newtype so codes outside the table survive a round trip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FunctionType(pub i32);

impl FunctionType {
    /// 0: general or unknown.
    pub const GENERAL: Self = Self(0);
    /// 1: time response.
    pub const TIME_RESPONSE: Self = Self(1);
    /// 2: auto spectrum.
    pub const AUTO_SPECTRUM: Self = Self(2);
    /// 3: cross spectrum.
    pub const CROSS_SPECTRUM: Self = Self(3);
    /// 4: frequency response function.
    pub const FRF: Self = Self(4);
    /// 5: transmissibility.
    pub const TRANSMISSIBILITY: Self = Self(5);
    /// 6: coherence.
    pub const COHERENCE: Self = Self(6);
    /// 7: auto correlation.
    pub const AUTO_CORRELATION: Self = Self(7);
    /// 8: cross correlation.
    pub const CROSS_CORRELATION: Self = Self(8);
    /// 9: power spectral density.
    pub const PSD: Self = Self(9);
    /// 10: energy spectral density.
    pub const ESD: Self = Self(10);

    /// The name the dataset-58 description gives the code, if it is one of 0–27.
    pub fn name(self) -> Option<&'static str> {
        const NAMES: [&str; 28] = [
            "general or unknown",
            "time response",
            "auto spectrum",
            "cross spectrum",
            "frequency response function",
            "transmissibility",
            "coherence",
            "auto correlation",
            "cross correlation",
            "power spectral density",
            "energy spectral density",
            "probability density function",
            "spectrum",
            "cumulative frequency distribution",
            "peaks valley",
            "stress/cycles",
            "strain/cycles",
            "orbit",
            "mode indicator function",
            "force pattern",
            "partial power",
            "partial coherence",
            "eigenvalue",
            "eigenvector",
            "shock response spectrum",
            "finite impulse response filter",
            "multiple coherence",
            "order function",
        ];
        usize::try_from(self.0)
            .ok()
            .and_then(|i| NAMES.get(i).copied())
    }
}

/// Specific data type codes (records 8–11 field 1) that slipsim uses.
pub mod data_type {
    /// 0: unknown (also "record unused" for records 10 and 11).
    pub const UNKNOWN: i32 = 0;
    /// 1: general (units given by the exponents).
    pub const GENERAL: i32 = 1;
    /// 8: displacement.
    pub const DISPLACEMENT: i32 = 8;
    /// 11: velocity.
    pub const VELOCITY: i32 = 11;
    /// 12: acceleration.
    pub const ACCELERATION: i32 = 12;
    /// 13: excitation force.
    pub const EXCITATION_FORCE: i32 = 13;
    /// 17: time.
    pub const TIME: i32 = 17;
    /// 18: frequency.
    pub const FREQUENCY: i32 = 18;
}

/// One degree of freedom of record 6: entity name, node and direction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dof {
    /// Entity name (10 characters at most; `NONE` when unused). slipsim puts its label here.
    pub entity: String,
    /// Node number (I10).
    pub node: i64,
    /// Direction code: 0 scalar, ±1..±3 translation X/Y/Z, ±4..±6 rotation.
    pub direction: i32,
}

impl Default for Dof {
    /// `NONE`, node 0, direction 0 (scalar).
    fn default() -> Self {
        Self {
            entity: "NONE".into(),
            node: 0,
            direction: 0,
        }
    }
}

impl Dof {
    /// A +X translation DOF with slipsim's label as the entity name; the node number is the
    /// label's value when the label is an integer, else 0.
    pub fn x(label: &str) -> Self {
        Self {
            entity: label.to_owned(),
            node: label.trim().parse().unwrap_or(0),
            direction: 1,
        }
    }

    /// The label this DOF stands for: the entity name unless it is empty or `NONE`, else the
    /// node number.
    pub fn label(&self) -> String {
        let e = self.entity.trim();
        if e.is_empty() || e.eq_ignore_ascii_case("NONE") {
            self.node.to_string()
        } else {
            e.to_owned()
        }
    }
}

/// Axis data characteristics (records 8–11).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Axis {
    /// Specific data type (see [`data_type`]); default 0.
    pub specific_data_type: i32,
    /// Length units exponent; default 0.
    pub length_exp: i32,
    /// Force units exponent; default 0.
    pub force_exp: i32,
    /// Temperature units exponent; default 0.
    pub temperature_exp: i32,
    /// Axis label (20 characters at most); default `NONE`.
    pub label: String,
    /// Axis units label (20 characters at most); default `NONE`.
    pub units: String,
}

impl Default for Axis {
    fn default() -> Self {
        Self {
            specific_data_type: 0,
            length_exp: 0,
            force_exp: 0,
            temperature_exp: 0,
            label: "NONE".into(),
            units: "NONE".into(),
        }
    }
}

/// Precision of the ordinate (and, in 58b, of uneven abscissa values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// Single precision: 6E13.5 in ASCII, `f32` in 58b.
    Single,
    /// Double precision: E20.12 in ASCII, `f64` in 58b. The default.
    #[default]
    Double,
}

/// Abscissa of record 7 / record 12.
#[derive(Debug, Clone, PartialEq)]
pub enum Abscissa {
    /// Even spacing: x_i = min + i · increment.
    Even {
        /// First abscissa value (e.g. Hz).
        min: f64,
        /// Spacing (e.g. Hz).
        increment: f64,
    },
    /// Uneven spacing: one x value per point, stored with the data.
    Uneven(Vec<f64>),
}

/// Ordinate values of record 12.
#[derive(Debug, Clone, PartialEq)]
pub enum Ordinate {
    /// Real values (ordinate data type 2 or 4).
    Real(Vec<f64>),
    /// Complex values (ordinate data type 5 or 6).
    Complex(Vec<Complex64>),
}

impl Ordinate {
    /// Number of points.
    pub fn len(&self) -> usize {
        match self {
            Ordinate::Real(v) => v.len(),
            Ordinate::Complex(v) => v.len(),
        }
    }
    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One dataset 58: records 1–11 and the data. The ordinate data type and number of points of
/// record 7 follow from [`Uff58::precision`] and [`Uff58::data`].
#[derive(Debug, Clone, PartialEq)]
pub struct Uff58 {
    /// ID lines 1–5 (records 1–5; 80 characters at most; `NONE` when unused).
    pub ids: [String; 5],
    /// Function type (record 6 field 1).
    pub function_type: FunctionType,
    /// Function identification number (record 6 field 2).
    pub function_id: i64,
    /// Version or sequence number (record 6 field 3).
    pub version: i64,
    /// Load case identification number (record 6 field 4); 0 = single-point excitation.
    pub load_case: i64,
    /// Response DOF (record 6 fields 5–7).
    pub response: Dof,
    /// Reference DOF (record 6 fields 8–10).
    pub reference: Dof,
    /// Ordinate precision (record 7 field 1 together with the data kind).
    pub precision: Precision,
    /// Abscissa spacing, minimum and increment, or the uneven values (record 7 fields 3–5).
    pub abscissa: Abscissa,
    /// Z-axis value (record 7 field 6); 0 when unused.
    pub z_axis_value: f64,
    /// Abscissa characteristics (record 8).
    pub abscissa_axis: Axis,
    /// Ordinate (numerator) characteristics (record 9).
    pub ordinate_axis: Axis,
    /// Ordinate denominator characteristics (record 10).
    pub denominator_axis: Axis,
    /// Z-axis characteristics (record 11).
    pub z_axis: Axis,
    /// The data (record 12).
    pub data: Ordinate,
}

impl Default for Uff58 {
    /// An empty general function: `NONE` everywhere, double precision, even abscissa 0 + i·1.
    fn default() -> Self {
        Self {
            ids: std::array::from_fn(|_| "NONE".to_owned()),
            function_type: FunctionType::GENERAL,
            function_id: 0,
            version: 0,
            load_case: 0,
            response: Dof::default(),
            reference: Dof::default(),
            precision: Precision::Double,
            abscissa: Abscissa::Even {
                min: 0.0,
                increment: 1.0,
            },
            z_axis_value: 0.0,
            abscissa_axis: Axis::default(),
            ordinate_axis: Axis::default(),
            denominator_axis: Axis::default(),
            z_axis: Axis::default(),
            data: Ordinate::Real(Vec::new()),
        }
    }
}

impl Uff58 {
    /// Number of points (record 7 field 2).
    pub fn num_points(&self) -> usize {
        self.data.len()
    }

    /// Ordinate data type code (record 7 field 1): 2 real single, 4 real double, 5 complex
    /// single, 6 complex double.
    pub fn ordinate_data_type(&self) -> i32 {
        match (&self.data, self.precision) {
            (Ordinate::Real(_), Precision::Single) => 2,
            (Ordinate::Real(_), Precision::Double) => 4,
            (Ordinate::Complex(_), Precision::Single) => 5,
            (Ordinate::Complex(_), Precision::Double) => 6,
        }
    }

    /// The abscissa value of every point (min + i · increment when even).
    pub fn abscissa_values(&self) -> Vec<f64> {
        match &self.abscissa {
            Abscissa::Even { min, increment } => (0..self.num_points())
                .map(|i| min + i as f64 * increment)
                .collect(),
            Abscissa::Uneven(x) => x.clone(),
        }
    }
}

/// How to write record 12.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Dataset 58, ASCII fixed-width records. The default.
    #[default]
    Ascii,
    /// Dataset 58b: ASCII records 1–11, then little-endian IEEE 754 data.
    Binary,
}

/// What went wrong reading or writing UFF58. Lines are 1-based; columns are 1-based and
/// inclusive.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum Uff58Error {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A fixed-width field does not hold what its format says (unparsable number, text beyond
    /// the format's fields, a blank data field): usually wrong field widths.
    #[error("line {line}, record {record}, columns {first}-{last} ({field}): {problem}: {text:?}")]
    #[diagnostic(code(slipsim::uff58::field))]
    Field {
        /// Line of the file.
        line: usize,
        /// Record number (0 for the dataset-number line).
        record: u8,
        /// Which field.
        field: &'static str,
        /// First column.
        first: usize,
        /// Last column.
        last: usize,
        /// The field's text.
        text: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// A dataset other than 58 / 58b.
    #[error("line {line}: dataset {number} is not supported (only 58 and 58b are)")]
    #[diagnostic(code(slipsim::uff58::unknown_dataset))]
    UnknownDataset {
        /// Line of the dataset-number record.
        line: usize,
        /// The dataset number found.
        number: String,
    },
    /// The file ends (or the closing `-1` comes) before record `record` of the header.
    #[error("line {line}: dataset truncated: record {record} is missing")]
    #[diagnostic(code(slipsim::uff58::truncated))]
    TruncatedHeader {
        /// Line where the record was expected.
        line: usize,
        /// The missing record.
        record: u8,
    },
    /// Record 12 ends before the number of values record 7 declares.
    #[error(
        "line {line}, record 12: data truncated: record 7 (line {record7_line}) declares {declared} points, i.e. {expected} {unit}, but only {found} are present"
    )]
    #[diagnostic(code(slipsim::uff58::truncated))]
    TruncatedData {
        /// Line where more data was expected.
        line: usize,
        /// Line of record 7.
        record7_line: usize,
        /// Points declared in record 7.
        declared: usize,
        /// Values (ASCII) or bytes (58b) expected.
        expected: usize,
        /// Values or bytes found.
        found: usize,
        /// `"values"` or `"bytes"`.
        unit: &'static str,
    },
    /// Record 12 holds more data than record 7 declares (the closing `-1` does not follow).
    #[error(
        "line {line}, record 12: record 7 (line {record7_line}) declares {declared} points but more data follows ({detail})"
    )]
    #[diagnostic(code(slipsim::uff58::point_count))]
    PointCount {
        /// Line of the extra data.
        line: usize,
        /// Line of record 7.
        record7_line: usize,
        /// Points declared in record 7.
        declared: usize,
        /// What was found.
        detail: String,
    },
    /// A `-1` delimiter line was expected.
    #[error("line {line}: expected the dataset delimiter \"    -1\", found {found:?}")]
    #[diagnostic(code(slipsim::uff58::delimiter))]
    Delimiter {
        /// Line.
        line: usize,
        /// What is there instead.
        found: String,
    },
    /// A code this reader does not handle (ordinate data type, byte order, floating-point
    /// format, number of ASCII lines, spacing code).
    #[error("line {line}, record {record}: unsupported {what} {value}")]
    #[diagnostic(code(slipsim::uff58::unsupported))]
    Unsupported {
        /// Line.
        line: usize,
        /// Record number (0 for the dataset-number line).
        record: u8,
        /// Which field.
        what: &'static str,
        /// The value found.
        value: i64,
    },
    /// A record cannot be written: a value does not fit its field, or the record is
    /// inconsistent.
    #[error("cannot write dataset {dataset} ({field}): {problem}")]
    #[diagnostic(code(slipsim::uff58::unwritable))]
    Unwritable {
        /// Index of the record in the list (0-based).
        dataset: usize,
        /// Which field.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
}

// ---------------------------------------------------------------------------------------------
// Reading

/// Read every dataset 58 / 58b in `path`.
pub fn read(path: &Path) -> Result<Vec<Uff58>, Uff58Error> {
    let bytes = std::fs::read(path).map_err(|source| Uff58Error::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&bytes)
}

/// Parse every dataset 58 / 58b in `bytes`. Blank lines between datasets are skipped; an empty
/// input gives an empty list.
pub fn parse(bytes: &[u8]) -> Result<Vec<Uff58>, Uff58Error> {
    let mut cur = Cursor {
        buf: bytes,
        pos: 0,
        line: 1,
    };
    let mut out = Vec::new();
    loop {
        // Skip blank lines, then expect "-1".
        let (line_no, line) = loop {
            match cur.next_line() {
                None => return Ok(out),
                Some((_, l)) if is_blank(l) => continue,
                Some(x) => break x,
            }
        };
        if !is_delimiter(line) {
            return Err(Uff58Error::Delimiter {
                line: line_no,
                found: text(line),
            });
        }
        out.push(parse_dataset(&mut cur)?);
    }
}

struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Number of the next line.
    line: usize,
}

impl<'a> Cursor<'a> {
    /// The next line without its `\n` / `\r\n`, with its number.
    fn next_line(&mut self) -> Option<(usize, &'a [u8])> {
        if self.pos >= self.buf.len() {
            return None;
        }
        let rest = &self.buf[self.pos..];
        let (line, advance) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let no = self.line;
        self.pos += advance;
        self.line += 1;
        Some((no, line))
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], usize> {
        let rest = &self.buf[self.pos..];
        if rest.len() < n {
            return Err(rest.len());
        }
        let out = &rest[..n];
        self.pos += n;
        self.line += out.iter().filter(|&&b| b == b'\n').count();
        Ok(out)
    }
}

fn is_blank(line: &[u8]) -> bool {
    line.iter().all(|b| b.is_ascii_whitespace())
}

fn is_delimiter(line: &[u8]) -> bool {
    line.trim_ascii() == b"-1"
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Columns `[first, last]` (1-based, inclusive) of `line`, clipped to its length.
fn cols(line: &[u8], first: usize, last: usize) -> &[u8] {
    let a = (first - 1).min(line.len());
    let b = last.min(line.len());
    &line[a..b]
}

/// A fixed-width field being read: where it is, for errors.
struct FieldAt<'a> {
    line_no: usize,
    record: u8,
    field: &'static str,
    first: usize,
    last: usize,
    raw: &'a [u8],
}

impl<'a> FieldAt<'a> {
    fn new(
        line: &'a [u8],
        line_no: usize,
        record: u8,
        field: &'static str,
        first: usize,
        last: usize,
    ) -> Self {
        Self {
            line_no,
            record,
            field,
            first,
            last,
            raw: cols(line, first, last),
        }
    }

    fn err(&self, problem: &'static str) -> Uff58Error {
        Uff58Error::Field {
            line: self.line_no,
            record: self.record,
            field: self.field,
            first: self.first,
            last: self.last,
            text: text(self.raw),
            problem,
        }
    }

    /// Fortran I format: blank reads as 0.
    fn int(&self) -> Result<i64, Uff58Error> {
        let t = self.raw.trim_ascii();
        if t.is_empty() {
            return Ok(0);
        }
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<i64>().ok())
            .ok_or_else(|| self.err("not an integer"))
    }

    fn int32(&self) -> Result<i32, Uff58Error> {
        i32::try_from(self.int()?).map_err(|_| self.err("integer out of range"))
    }

    /// Fortran E format in a header: blank reads as 0.
    fn real_or_zero(&self) -> Result<f64, Uff58Error> {
        if self.raw.trim_ascii().is_empty() {
            return Ok(0.0);
        }
        self.real()
    }

    /// Fortran E format in the data: a blank field is an error.
    fn real(&self) -> Result<f64, Uff58Error> {
        let t = self.raw.trim_ascii();
        if t.is_empty() {
            return Err(self.err("blank where a number is expected (short line or wrong widths)"));
        }
        parse_fortran_real(t).ok_or_else(|| self.err("not a number"))
    }

    fn string(&self) -> String {
        text(self.raw).trim().to_owned()
    }
}

/// Parse a Fortran real: `1.5E+03`, `1.5D+03`, `0.15+004` (exponent letter dropped), `inf`, `nan`.
fn parse_fortran_real(t: &[u8]) -> Option<f64> {
    let s = std::str::from_utf8(t).ok()?;
    if s.bytes().any(|b| b.is_ascii_whitespace()) {
        return None;
    }
    let s = s.replace(['D', 'd'], "e");
    if let Ok(v) = s.parse::<f64>() {
        return Some(v);
    }
    // Fortran drops the exponent letter for three-digit exponents: 0.12345+100.
    let b = s.as_bytes();
    let i = (1..b.len()).rev().find(|&i| {
        (b[i] == b'+' || b[i] == b'-') && (b[i - 1].is_ascii_digit() || b[i - 1] == b'.')
    })?;
    format!("{}e{}", &s[..i], &s[i..]).parse().ok()
}

fn header_line<'a>(cur: &mut Cursor<'a>, record: u8) -> Result<(usize, &'a [u8]), Uff58Error> {
    match cur.next_line() {
        Some((no, l)) if !is_delimiter(l) => Ok((no, l)),
        Some((no, _)) => Err(Uff58Error::TruncatedHeader { line: no, record }),
        None => Err(Uff58Error::TruncatedHeader {
            line: cur.line,
            record,
        }),
    }
}

fn parse_axis(cur: &mut Cursor<'_>, record: u8) -> Result<Axis, Uff58Error> {
    // Format(I10,3I5,2(1X,20A1))
    let (no, l) = header_line(cur, record)?;
    let f = |name, a, b| FieldAt::new(l, no, record, name, a, b);
    Ok(Axis {
        specific_data_type: f("specific data type", 1, 10).int32()?,
        length_exp: f("length units exponent", 11, 15).int32()?,
        force_exp: f("force units exponent", 16, 20).int32()?,
        temperature_exp: f("temperature units exponent", 21, 25).int32()?,
        label: f("axis label", 27, 46).string(),
        units: f("axis units label", 48, 67).string(),
    })
}

struct Binary {
    big_endian: bool,
}

fn parse_dataset(cur: &mut Cursor<'_>) -> Result<Uff58, Uff58Error> {
    // Dataset-number line: "    58" or Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12) for 58b.
    let (no, l) = header_line(cur, 0)?;
    let number = FieldAt::new(l, no, 0, "dataset number", 1, 6);
    let unknown = || Uff58Error::UnknownDataset {
        line: no,
        number: text(l.trim_ascii()),
    };
    if number.int().map_err(|_| unknown())? != 58 {
        return Err(unknown());
    }
    let binary = match l.get(6) {
        Some(b'b' | b'B') => {
            let f = |name, a, b| FieldAt::new(l, no, 0, name, a, b);
            let unsupported = |what, value| Uff58Error::Unsupported {
                line: no,
                record: 0,
                what,
                value,
            };
            let order = f("byte ordering", 8, 13).int()?;
            let fp = f("floating-point format", 14, 19).int()?;
            let n_ascii = f("number of ASCII lines", 20, 31).int()?;
            f("number of bytes", 32, 43).int()?; // Not trusted; see the module docs.
            let big_endian = match order {
                1 => false,
                2 => true,
                v => return Err(unsupported("byte ordering (1 little, 2 big endian)", v)),
            };
            if fp != 2 {
                return Err(unsupported("floating-point format (only 2, IEEE 754)", fp));
            }
            if n_ascii != 11 {
                return Err(unsupported("number of ASCII lines (58b has 11)", n_ascii));
            }
            Some(Binary { big_endian })
        }
        Some(c) if !c.is_ascii_whitespace() => return Err(unknown()),
        _ => None,
    };

    let mut rec = Uff58::default();
    for (i, id) in rec.ids.iter_mut().enumerate() {
        let (_, l) = header_line(cur, i as u8 + 1)?;
        *id = text(cols(l, 1, 80)).trim_end().to_owned();
    }

    // Record 6: Format(2(I5,I10),2(1X,10A1,I10,I4))
    let (no, l) = header_line(cur, 6)?;
    let f = |name, a, b| FieldAt::new(l, no, 6, name, a, b);
    rec.function_type = FunctionType(f("function type", 1, 5).int32()?);
    rec.function_id = f("function identification number", 6, 15).int()?;
    rec.version = f("version number", 16, 20).int()?;
    rec.load_case = f("load case", 21, 30).int()?;
    rec.response = Dof {
        entity: f("response entity name", 32, 41).string(),
        node: f("response node", 42, 51).int()?,
        direction: f("response direction", 52, 55).int32()?,
    };
    rec.reference = Dof {
        entity: f("reference entity name", 57, 66).string(),
        node: f("reference node", 67, 76).int()?,
        direction: f("reference direction", 77, 80).int32()?,
    };

    // Record 7: Format(3I10,3E13.5)
    let (r7, l) = header_line(cur, 7)?;
    let f = |name, a, b| FieldAt::new(l, r7, 7, name, a, b);
    let unsupported = |what, value| Uff58Error::Unsupported {
        line: r7,
        record: 7,
        what,
        value,
    };
    let ord_type = f("ordinate data type", 1, 10).int()?;
    let npts_field = f("number of points", 11, 20);
    let npts = usize::try_from(npts_field.int()?)
        .map_err(|_| npts_field.err("negative number of points"))?;
    let spacing = f("abscissa spacing", 21, 30).int()?;
    let min = f("abscissa minimum", 31, 43).real_or_zero()?;
    let inc = f("abscissa increment", 44, 56).real_or_zero()?;
    rec.z_axis_value = f("z-axis value", 57, 69).real_or_zero()?;
    let (complex, precision) = match ord_type {
        2 => (false, Precision::Single),
        4 => (false, Precision::Double),
        5 => (true, Precision::Single),
        6 => (true, Precision::Double),
        v => return Err(unsupported("ordinate data type (2, 4, 5 or 6)", v)),
    };
    let even = match spacing {
        0 => false,
        1 => true,
        v => return Err(unsupported("abscissa spacing (0 uneven, 1 even)", v)),
    };
    rec.precision = precision;

    rec.abscissa_axis = parse_axis(cur, 8)?;
    rec.ordinate_axis = parse_axis(cur, 9)?;
    rec.denominator_axis = parse_axis(cur, 10)?;
    rec.z_axis = parse_axis(cur, 11)?;

    // Record 12.
    let per_point = usize::from(!even) + if complex { 2 } else { 1 };
    let total = npts
        .checked_mul(per_point)
        .ok_or_else(|| npts_field.err("number of points too large"))?;
    let values = match &binary {
        Some(b) => read_binary(cur, b, precision, total, npts, r7)?,
        None => read_ascii(cur, precision, even, complex, total, npts, r7)?,
    };
    let stride = per_point;
    let off = usize::from(!even);
    rec.abscissa = if even {
        Abscissa::Even {
            min,
            increment: inc,
        }
    } else {
        Abscissa::Uneven(values.iter().step_by(stride).copied().collect())
    };
    rec.data = if complex {
        Ordinate::Complex(
            values
                .chunks_exact(stride)
                .map(|c| Complex64::new(c[off], c[off + 1]))
                .collect(),
        )
    } else {
        Ordinate::Real(values.chunks_exact(stride).map(|c| c[off]).collect())
    };
    Ok(rec)
}

/// Field widths of one line of record 12 (Addendum B of the dataset-58 description).
fn line_pattern(precision: Precision, even: bool, complex: bool) -> &'static [usize] {
    match (precision, even, complex) {
        (Precision::Single, _, _) => &[13; 6],
        (Precision::Double, true, _) => &[20; 4],
        (Precision::Double, false, false) => &[13, 20, 13, 20],
        (Precision::Double, false, true) => &[13, 20, 20],
    }
}

fn line_pattern_name(precision: Precision, even: bool, complex: bool) -> &'static str {
    match (precision, even, complex) {
        (Precision::Single, _, _) => "6E13.5 data value",
        (Precision::Double, true, _) => "4E20.12 data value",
        (Precision::Double, false, false) => "2(E13.5,E20.12) data value",
        (Precision::Double, false, true) => "E13.5,2E20.12 data value",
    }
}

fn read_ascii(
    cur: &mut Cursor<'_>,
    precision: Precision,
    even: bool,
    complex: bool,
    total: usize,
    npts: usize,
    r7: usize,
) -> Result<Vec<f64>, Uff58Error> {
    let pattern = line_pattern(precision, even, complex);
    let name = line_pattern_name(precision, even, complex);
    // Never trust the declared count for the allocation: at least 2 bytes per value on a line.
    let mut values = Vec::with_capacity(total.min(cur.buf.len() / 2 + 1));
    while values.len() < total {
        let truncated = |line, found| Uff58Error::TruncatedData {
            line,
            record7_line: r7,
            declared: npts,
            expected: total,
            found,
            unit: "values",
        };
        let (no, l) = match cur.next_line() {
            None => return Err(truncated(cur.line, values.len())),
            Some((no, l)) if is_delimiter(l) => return Err(truncated(no, values.len())),
            Some(x) => x,
        };
        let need = (total - values.len()).min(pattern.len());
        let mut col = 1;
        for &w in &pattern[..need] {
            // A line that stops early, just before the closing -1 or the end of the file: the
            // data are shorter than record 7 says. Elsewhere it is a format error.
            if is_blank(cols(l, col, l.len().max(col))) {
                let rest = &cur.buf[cur.pos..];
                if rest.is_empty() || rest.split(|&b| b == b'\n').next().is_some_and(is_delimiter) {
                    return Err(truncated(no, values.len()));
                }
            }
            values.push(FieldAt::new(l, no, 12, name, col, col + w - 1).real()?);
            col += w;
        }
        let rest = cols(l, col, l.len().max(col));
        if !is_blank(rest) {
            if need < pattern.len() {
                return Err(Uff58Error::PointCount {
                    line: no,
                    record7_line: r7,
                    declared: npts,
                    detail: format!("more values on the last data line, from column {col}"),
                });
            }
            return Err(Uff58Error::Field {
                line: no,
                record: 12,
                field: name,
                first: col,
                last: l.len(),
                text: text(rest),
                problem: "text beyond the last field of the format (wrong field widths?)",
            });
        }
    }
    close_dataset(cur, npts, r7, "a data line")?;
    Ok(values)
}

fn read_binary(
    cur: &mut Cursor<'_>,
    b: &Binary,
    precision: Precision,
    total: usize,
    npts: usize,
    r7: usize,
) -> Result<Vec<f64>, Uff58Error> {
    let size = match precision {
        Precision::Single => 4,
        Precision::Double => 8,
    };
    let start_line = cur.line;
    let expected = total.saturating_mul(size);
    let bytes = cur
        .take(expected)
        .map_err(|found| Uff58Error::TruncatedData {
            line: start_line,
            record7_line: r7,
            declared: npts,
            expected,
            found,
            unit: "bytes",
        })?;
    let values = match precision {
        Precision::Single => bytes
            .chunks_exact(4)
            .map(|c| {
                let a = [c[0], c[1], c[2], c[3]];
                f64::from(if b.big_endian {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                })
            })
            .collect(),
        Precision::Double => bytes
            .chunks_exact(8)
            .map(|c| {
                let a = [c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]];
                if b.big_endian {
                    f64::from_be_bytes(a)
                } else {
                    f64::from_le_bytes(a)
                }
            })
            .collect(),
    };
    // The closing "-1" follows immediately, or after one line end (some writers add one).
    let rest = &cur.buf[cur.pos..];
    if rest.starts_with(b"\r\n") {
        cur.pos += 2;
        cur.line += 1;
    } else if rest.starts_with(b"\n") {
        cur.pos += 1;
        cur.line += 1;
    }
    close_dataset(cur, npts, r7, "binary data")?;
    Ok(values)
}

fn close_dataset(
    cur: &mut Cursor<'_>,
    npts: usize,
    r7: usize,
    what: &str,
) -> Result<(), Uff58Error> {
    loop {
        match cur.next_line() {
            None => {
                return Err(Uff58Error::Delimiter {
                    line: cur.line,
                    found: "end of file".into(),
                });
            }
            Some((_, l)) if is_delimiter(l) => return Ok(()),
            Some((_, l)) if is_blank(l) => continue,
            Some((no, _)) => {
                return Err(Uff58Error::PointCount {
                    line: no,
                    record7_line: r7,
                    declared: npts,
                    detail: format!("{what} where the closing \"    -1\" should be"),
                });
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Writing

/// Write `records` to `path` atomically as ASCII (58) or binary (58b). Validates every record
/// before anything is written.
pub fn write(path: &Path, records: &[Uff58], encoding: Encoding) -> Result<(), Uff58Error> {
    let bytes = to_bytes(records, encoding)?;
    super::atomic::write_atomic(path, &bytes).map_err(|source| Uff58Error::Io {
        path: path.to_owned(),
        source,
    })
}

/// Write `records` (typically from [`frf_record`]) to `path` as ASCII dataset 58.
pub fn write_frfs(path: &Path, records: &[Uff58]) -> Result<(), Uff58Error> {
    write(path, records, Encoding::Ascii)
}

/// Encode `records` as ASCII (58) or binary (58b) datasets, one after another.
pub fn to_bytes(records: &[Uff58], encoding: Encoding) -> Result<Vec<u8>, Uff58Error> {
    let mut out = Vec::new();
    for (i, r) in records.iter().enumerate() {
        encode(&mut out, i, r, encoding)?;
    }
    Ok(out)
}

/// Fortran-style E format: `-1.23450e+00` with `decimals` after the point, right-justified in
/// `width`. Non-finite values are written as `nan`, `inf`, `-inf` (which readers accept).
pub(crate) fn fmt_e(v: f64, decimals: usize, width: usize) -> String {
    let s = if v.is_finite() {
        let raw = format!("{v:.decimals$e}");
        let (mant, exp) = raw.split_once('e').unwrap_or((&raw, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{mant}e{sign}{:02}", exp.unsigned_abs())
    } else if v.is_nan() {
        "nan".into()
    } else if v > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    };
    format!("{s:>width$}")
}

fn encode(
    out: &mut Vec<u8>,
    index: usize,
    r: &Uff58,
    encoding: Encoding,
) -> Result<(), Uff58Error> {
    let bad = |field, problem: String| Uff58Error::Unwritable {
        dataset: index,
        field,
        problem,
    };
    let string = |field, s: &str, width: usize| -> Result<String, Uff58Error> {
        let s = s.trim();
        let s = if s.is_empty() { "NONE" } else { s };
        if !s.bytes().all(|b| (b' '..=b'~').contains(&b)) {
            return Err(bad(
                field,
                format!("{s:?} has characters other than printable ASCII"),
            ));
        }
        if s.len() > width {
            return Err(bad(
                field,
                format!("{s:?} is longer than {width} characters"),
            ));
        }
        Ok(s.to_owned())
    };
    let int = |field, v: i64, width: usize| -> Result<String, Uff58Error> {
        let s = format!("{v:>width$}");
        if s.len() > width {
            return Err(bad(field, format!("{v} does not fit in I{width}")));
        }
        Ok(s)
    };
    let n = r.num_points();
    if let Abscissa::Uneven(x) = &r.abscissa
        && x.len() != n
    {
        return Err(bad(
            "abscissa",
            format!("{} uneven abscissa values for {n} data points", x.len()),
        ));
    }
    let even = matches!(r.abscissa, Abscissa::Even { .. });
    let complex = matches!(r.data, Ordinate::Complex(_));
    let per_point = usize::from(!even) + if complex { 2 } else { 1 };
    let mut values = Vec::with_capacity(n * per_point);
    let x = match &r.abscissa {
        Abscissa::Uneven(x) => Some(x),
        Abscissa::Even { .. } => None,
    };
    for i in 0..n {
        if let Some(x) = x {
            values.push(x[i]);
        }
        match &r.data {
            Ordinate::Real(v) => values.push(v[i]),
            Ordinate::Complex(v) => {
                values.push(v[i].re);
                values.push(v[i].im);
            }
        }
    }
    let size = match r.precision {
        Precision::Single => 4,
        Precision::Double => 8,
    };

    let mut h = String::new();
    h.push_str("    -1\n");
    match encoding {
        Encoding::Ascii => h.push_str("    58\n"),
        Encoding::Binary => {
            let _ = writeln!(
                h,
                "    58b{:>6}{:>6}{:>12}{:>12}{:>6}{:>6}{:>12}{:>12}",
                1,
                2,
                11,
                values.len() * size,
                0,
                0,
                0,
                0
            );
        }
    }
    for (i, id) in r.ids.iter().enumerate() {
        const NAMES: [&str; 5] = [
            "ID line 1",
            "ID line 2",
            "ID line 3",
            "ID line 4",
            "ID line 5",
        ];
        h.push_str(&string(NAMES[i], id, 80)?);
        h.push('\n');
    }
    let _ = writeln!(
        h,
        "{}{}{}{} {:<10}{}{} {:<10}{}{}",
        int("function type", r.function_type.0.into(), 5)?,
        int("function identification number", r.function_id, 10)?,
        int("version number", r.version, 5)?,
        int("load case", r.load_case, 10)?,
        string("response entity name", &r.response.entity, 10)?,
        int("response node", r.response.node, 10)?,
        int("response direction", r.response.direction.into(), 4)?,
        string("reference entity name", &r.reference.entity, 10)?,
        int("reference node", r.reference.node, 10)?,
        int("reference direction", r.reference.direction.into(), 4)?,
    );
    let (min, inc) = match r.abscissa {
        Abscissa::Even { min, increment } => (min, increment),
        Abscissa::Uneven(_) => (0.0, 0.0),
    };
    let _ = writeln!(
        h,
        "{:>10}{:>10}{:>10}{}{}{}",
        r.ordinate_data_type(),
        n,
        u8::from(even),
        fmt_e(min, 5, 13),
        fmt_e(inc, 5, 13),
        fmt_e(r.z_axis_value, 5, 13)
    );
    for (rec, a) in [
        ("record 8 (abscissa)", &r.abscissa_axis),
        ("record 9 (ordinate)", &r.ordinate_axis),
        ("record 10 (ordinate denominator)", &r.denominator_axis),
        ("record 11 (z axis)", &r.z_axis),
    ] {
        let _ = writeln!(
            h,
            "{}{}{}{} {:<20} {:<20}",
            int(rec, a.specific_data_type.into(), 10)?,
            int(rec, a.length_exp.into(), 5)?,
            int(rec, a.force_exp.into(), 5)?,
            int(rec, a.temperature_exp.into(), 5)?,
            string(rec, &a.label, 20)?,
            string(rec, &a.units, 20)?,
        );
    }
    out.extend_from_slice(h.as_bytes());

    match encoding {
        Encoding::Binary => {
            for v in &values {
                match r.precision {
                    Precision::Single => out.extend_from_slice(&(*v as f32).to_le_bytes()),
                    Precision::Double => out.extend_from_slice(&v.to_le_bytes()),
                }
            }
        }
        Encoding::Ascii => {
            let pattern = line_pattern(r.precision, even, complex);
            let mut s = String::with_capacity(values.len() * 20);
            for chunk in values.chunks(pattern.len()) {
                for (v, &w) in chunk.iter().zip(pattern) {
                    let decimals = if w == 13 { 5 } else { 12 };
                    s.push_str(&fmt_e(*v, decimals, w));
                }
                s.push('\n');
            }
            out.extend_from_slice(s.as_bytes());
        }
    }
    out.extend_from_slice(b"    -1\n");
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// slipsim's FRF convenience layer

/// An FRF record for slipsim: frequency in Hz (abscissa type 18), H as the complex ratio
/// response / reference, double precision, function type 4. The abscissa is written as even
/// when the frequencies are evenly spaced (within 1e-9 of the span), else uneven. ID line 1
/// reads `H <response>/<reference>`. Records 9 and 10 are left general with `NONE` labels; set
/// [`Uff58::ordinate_axis`] / [`Uff58::denominator_axis`] to state units.
///
/// Errors if the lengths differ or there are no points.
pub fn frf_record(
    frequency_hz: &[f64],
    h: &[Complex64],
    response: Dof,
    reference: Dof,
) -> Result<Uff58, Uff58Error> {
    if frequency_hz.len() != h.len() || h.is_empty() {
        return Err(Uff58Error::Unwritable {
            dataset: 0,
            field: "data",
            problem: format!(
                "{} frequencies for {} FRF values (need the same number, at least one)",
                frequency_hz.len(),
                h.len()
            ),
        });
    }
    let n = frequency_hz.len();
    let f0 = frequency_hz[0];
    let df = if n > 1 {
        (frequency_hz[n - 1] - f0) / (n - 1) as f64
    } else {
        0.0
    };
    let span = frequency_hz.iter().fold(0.0_f64, |m, f| m.max(f.abs()));
    let even = frequency_hz
        .iter()
        .enumerate()
        .all(|(i, f)| (f - (f0 + i as f64 * df)).abs() <= 1e-9 * span);
    let abscissa = if even && (n == 1 || df > 0.0) {
        Abscissa::Even {
            min: f0,
            increment: df,
        }
    } else {
        Abscissa::Uneven(frequency_hz.to_vec())
    };
    let id1 = format!("H {}/{}", response.label(), reference.label());
    Ok(Uff58 {
        ids: [
            id1,
            "NONE".into(),
            "NONE".into(),
            "NONE".into(),
            "NONE".into(),
        ],
        function_type: FunctionType::FRF,
        response,
        reference,
        abscissa,
        abscissa_axis: Axis {
            specific_data_type: data_type::FREQUENCY,
            label: "Frequency".into(),
            units: "Hz".into(),
            ..Axis::default()
        },
        data: Ordinate::Complex(h.to_vec()),
        ..Uff58::default()
    })
}

/// [`frf_record`] from separate real and imaginary parts.
pub fn frf_record_re_im(
    frequency_hz: &[f64],
    re: &[f64],
    im: &[f64],
    response: Dof,
    reference: Dof,
) -> Result<Uff58, Uff58Error> {
    if re.len() != im.len() {
        return Err(Uff58Error::Unwritable {
            dataset: 0,
            field: "data",
            problem: format!("{} real parts for {} imaginary parts", re.len(), im.len()),
        });
    }
    let h: Vec<Complex64> = re
        .iter()
        .zip(im)
        .map(|(&r, &i)| Complex64::new(r, i))
        .collect();
    frf_record(frequency_hz, &h, response, reference)
}

/// A transfer function as slipsim uses it: frequencies in Hz, complex H, and the labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// H = response / reference at each frequency.
    pub h: Vec<Complex64>,
    /// Response DOF (its [`Dof::label`] is the channel).
    pub response: Dof,
    /// Reference DOF.
    pub reference: Dof,
    /// ID line 1 (the function description).
    pub description: String,
}

impl Frf {
    /// The FRF in `record`, if its function type is FRF (4) or transmissibility (5). Real data
    /// becomes complex with zero imaginary part.
    pub fn from_record(record: &Uff58) -> Option<Self> {
        if record.function_type != FunctionType::FRF
            && record.function_type != FunctionType::TRANSMISSIBILITY
        {
            return None;
        }
        let h = match &record.data {
            Ordinate::Complex(v) => v.clone(),
            Ordinate::Real(v) => v.iter().map(|&r| Complex64::new(r, 0.0)).collect(),
        };
        Some(Self {
            frequency_hz: record.abscissa_values(),
            h,
            response: record.response.clone(),
            reference: record.reference.clone(),
            description: record.ids[0].clone(),
        })
    }
}

/// Read the FRF and transmissibility records of `path` (see [`Frf::from_record`]), in file
/// order; records of other function types are skipped.
pub fn read_frfs(path: &Path) -> Result<Vec<Frf>, Uff58Error> {
    Ok(read(path)?.iter().filter_map(Frf::from_record).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fortran_reals() {
        assert_eq!(parse_fortran_real(b"1.5E+03"), Some(1500.0));
        assert_eq!(parse_fortran_real(b"1.5D+03"), Some(1500.0));
        assert_eq!(parse_fortran_real(b"0.15+004"), Some(1500.0));
        assert_eq!(parse_fortran_real(b"-0.15-001"), Some(-0.015));
        assert_eq!(parse_fortran_real(b"1.0 2"), None);
        assert_eq!(parse_fortran_real(b"-"), None);
        assert_eq!(parse_fortran_real(b"+"), None);
    }

    #[test]
    fn e_format_widths() {
        assert_eq!(fmt_e(1.0, 5, 13), "  1.00000e+00");
        assert_eq!(fmt_e(-1.5e-300, 5, 13), "-1.50000e-300");
        assert_eq!(fmt_e(1.234567890123456, 12, 20), "  1.234567890123e+00");
        assert_eq!(fmt_e(-1e300, 12, 20).len(), 20);
    }
}
