//! Time-history CSV files: a header row of channel names, then one row per sample.
//!
//! Without a given sample rate the first column is time (strictly increasing and uniform: each
//! step within 1e-6 relative of the median step) and the other columns are channels; its name
//! gives its unit ([`time_column_scale`]): `t` or `time` are seconds, else the suffix `_s`, `_ms`
//! or `_us` (`t_s`, `time_ms`), and any other name is refused ([`TimeCsvProblem::TimeUnit`]), so
//! that milliseconds are never read as seconds. With a sample rate every column is a channel. Errors name the line and column
//! (both 1-based) and carry the file for a miette snippet.
//!
//! Conventions of the parser (issue 22 item 11's speed, same results as before):
//! - The body is cut at line ends into one chunk per rayon thread (files above 1 MiB). A first
//!   parallel pass counts each chunk's lines; every column is then allocated once, as long as
//!   all lines together, and each chunk writes its rows straight into its own stretch of every
//!   column (no per-chunk buffers, no copy at the join; blank lines only shift later stretches
//!   down). Errors are those of the first bad row in file order.
//! - The fast path reads a row in one pass over its bytes: each field is scanned as a number
//!   (`[+-]digits[.digits][(e|E)[+-]digits]`, no white space) up to its comma or line end
//!   (`\n`, `\r\n`, or the end of the text), with the eight bytes `d.dddddd` of `simulate`'s
//!   `{:.6e}` read as one word (the digits of a number are otherwise read one at a time: the
//!   branches predict well, where a data-dependent word length would chain one field's
//!   position to the last one's arithmetic). A number of at most 19 digits whose value is
//!   `m * 10^e` with `m <= 2^53` and `|e| <= 22` is computed as one correctly rounded IEEE
//!   multiplication or division of two exact doubles (Clinger's fast path), which is the
//!   correctly rounded value `str::parse::<f64>` gives; any other number in that syntax is
//!   handed to `str::parse::<f64>` itself. Values are therefore bit-identical to std's.
//! - Any row the fast path does not take whole (white space around fields, `inf`/`nan`,
//!   anything std would refuse, a ragged row, a blank line) is read again from its start by the
//!   slow twin, the parser as it was: `split` at commas, `str::trim`, `str::parse::<f64>`, a
//!   non-finite value is [`TimeCsvProblem::NotNumeric`], a row with the wrong comma count is
//!   [`TimeCsvProblem::Ragged`] before any bad field in it. tests/csv_parse.rs holds the two to
//!   the bit and to the same errors.
//! - Times are a column like the others; the place of a row named by a time error (or by
//!   [`TimeCsvProblem::TooFewRows`]) is found by reading the text again, on error only.

use miette::{Diagnostic, NamedSource, SourceSpan};

/// Relative tolerance on the uniformity of the time steps.
pub const TIME_STEP_TOL: f64 = 1e-6;

/// Channels sampled at a common, uniform rate.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeHistory {
    /// Sample rate, Hz (given, or `1 / mean step` of the time column).
    pub fs: f64,
    /// Channel names, in column order.
    pub names: Vec<String>,
    /// Samples per channel, `channels[c][i]`, in the file's units.
    pub channels: Vec<Vec<f64>>,
}

impl TimeHistory {
    /// Samples per channel.
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, Vec::len)
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Index of the channel called `name`.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// What is wrong with a time-history file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimeCsvProblem {
    /// The file has no header line.
    #[error("the file is empty (expected a header row of channel names)")]
    Empty,
    /// A header name is empty or repeated.
    #[error("channel name {0:?} is empty or repeated")]
    BadName(String),
    /// The header has no channel columns.
    #[error("no channel columns (with a time column, at least two columns are needed)")]
    NoChannels,
    /// A row with the wrong number of fields.
    #[error("row has {found} fields, the header has {expected}")]
    Ragged {
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        found: usize,
    },
    /// A field that is not a finite number.
    #[error("{0:?} is not a finite number")]
    NotNumeric(String),
    /// A time not greater than the one before.
    #[error("time {time} s is not greater than the previous time {previous} s")]
    TimeNotIncreasing {
        /// This row's time, s.
        time: f64,
        /// Previous row's time, s.
        previous: f64,
    },
    /// A time step that differs from the median step by more than [`TIME_STEP_TOL`] relative.
    #[error(
        "time step {step} s differs from the median step {median} s by more than 1e-6 relative \
         (times must be uniform; write them with more digits, or give --fs and no time column)"
    )]
    TimeNotUniform {
        /// This step, s.
        step: f64,
        /// Median step, s.
        median: f64,
    },
    /// Fewer than two rows of data (no time step).
    #[error("fewer than two data rows")]
    TooFewRows,
    /// The first column (the time) has a name that gives no unit.
    #[error(
        "the first column {0:?} is the time, but its name gives no unit: call it `t` or `time` \
         (seconds), or end it in `_s`, `_ms` or `_us` (e.g. `time_ms`); a file without a time \
         column needs the sample rate (--fs)"
    )]
    TimeUnit(String),
}

/// The factor to seconds of a time column called `name` (ASCII case ignored): `t` and `time`
/// are seconds, a name ending in `_s`, `_ms` or `_us` (`_µs`) is in that unit; `None` for any
/// other name.
///
/// ```
/// use slipsim::io::timecsv::time_column_scale;
/// assert_eq!(time_column_scale("t"), Some(1.0));
/// assert_eq!(time_column_scale("time_ms"), Some(1e-3));
/// assert_eq!(time_column_scale("A"), None);
/// ```
pub fn time_column_scale(name: &str) -> Option<f64> {
    let n = name.trim().to_lowercase();
    if n == "t" || n == "time" {
        return Some(1.0);
    }
    [("_s", 1.0), ("_ms", 1e-3), ("_us", 1e-6), ("_µs", 1e-6)]
        .iter()
        .find(|(suffix, _)| n.len() > suffix.len() && n.ends_with(suffix))
        .map(|&(_, f)| f)
}

/// An error reading a time-history file, located by line and column (1-based).
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{file}: line {line}, column {column}: {problem}")]
#[diagnostic(code(slipsim::io::timecsv))]
pub struct TimeCsvError {
    /// File name as given.
    pub file: String,
    /// Line, 1-based.
    pub line: usize,
    /// Column (field), 1-based.
    pub column: usize,
    /// What is wrong.
    pub problem: TimeCsvProblem,
    #[source_code]
    src: NamedSource<String>,
    #[label("here")]
    span: SourceSpan,
}

struct Field<'a> {
    text: &'a str,
    offset: usize,
}

/// Split one line (without its end) into trimmed fields with their byte offsets in the file.
fn fields(line: &str, line_offset: usize) -> Vec<Field<'_>> {
    let mut out = Vec::new();
    let mut start = 0;
    for part in line.split(',') {
        let lead = part.len() - part.trim_start().len();
        out.push(Field {
            text: part.trim(),
            offset: line_offset + start + lead,
        });
        start += part.len() + 1;
    }
    out
}

/// A field trimmed as `str::trim` does, with its byte offset in the file; the common case (no
/// white space at either end) costs two byte tests.
fn trimmed(part: &str, offset: usize) -> (&str, usize) {
    let b = part.as_bytes();
    let plain = |c: u8| c > b' ' && c < 0x80;
    match (b.first(), b.last()) {
        (Some(&f), Some(&l)) if plain(f) && plain(l) => (part, offset),
        _ => {
            let lead = part.len() - part.trim_start().len();
            (part.trim(), offset + lead)
        }
    }
}

/// Parse time-history CSV text. `file` names the source in messages; `fs`: the sample rate
/// (Hz) when the file has no time column (then every column is a channel). Blank lines are
/// skipped.
#[allow(clippy::result_large_err)] // the error carries the file for miette; it is built once per run
pub fn parse_time_csv(
    text: &str,
    file: &str,
    fs: Option<f64>,
) -> Result<TimeHistory, TimeCsvError> {
    let err = |line: usize, column: usize, offset: usize, len: usize, problem| TimeCsvError {
        file: file.to_string(),
        line,
        column,
        problem,
        src: NamedSource::new(file, text.to_string()),
        span: SourceSpan::new(offset.into(), len),
    };
    // The header: the first line that is not blank.
    let mut offset = 0;
    let mut header_at = None;
    for (i, raw) in text.split('\n').enumerate() {
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        if !line.trim().is_empty() {
            header_at = Some((i + 1, offset, line, offset + raw.len() + 1));
            break;
        }
        offset += raw.len() + 1;
    }
    let Some((hline, hoff, header, body_start)) = header_at else {
        return Err(err(1, 1, 0, 0, TimeCsvProblem::Empty));
    };
    let head = fields(header, hoff);
    let first_channel = usize::from(fs.is_none());
    // The time column's unit, from its name.
    let time_scale = match (fs, head.first()) {
        (None, Some(f)) => Some(time_column_scale(f.text).ok_or_else(|| {
            err(
                hline,
                1,
                f.offset,
                f.text.len(),
                TimeCsvProblem::TimeUnit(f.text.to_string()),
            )
        })?),
        _ => None,
    };
    let mut names: Vec<String> = Vec::new();
    for (c, f) in head.iter().enumerate().skip(first_channel) {
        if f.text.is_empty() || names.iter().any(|n| n == f.text) {
            return Err(err(
                hline,
                c + 1,
                f.offset,
                f.text.len(),
                TimeCsvProblem::BadName(f.text.to_string()),
            ));
        }
        names.push(f.text.to_string());
    }
    if names.is_empty() {
        return Err(err(
            hline,
            1,
            hoff,
            header.len(),
            TimeCsvProblem::NoChannels,
        ));
    }
    let ncol = head.len();
    let body_start = body_start.min(text.len());
    let body = &text[body_start..];
    let chunks = if body.len() < 1 << 20 {
        1
    } else {
        rayon::current_num_threads().clamp(1, 8)
    };
    let mut cuts = vec![0];
    for k in 1..chunks {
        let at = (body.len() * k / chunks).max(*cuts.last().expect("one"));
        let end = memchr::memchr(b'\n', &body.as_bytes()[at..]).map_or(body.len(), |p| at + p + 1);
        cuts.push(end);
    }
    cuts.push(body.len());
    // Pass 1: the lines of each chunk, an upper bound on its rows.
    let lines: Vec<usize> = {
        use rayon::prelude::*;
        cuts.par_windows(2)
            .map(|w| line_count(&body.as_bytes()[w[0]..w[1]]))
            .collect()
    };
    let total: usize = lines.iter().sum();
    // Every column (the time column first, when there is one) at its full length once; each
    // chunk gets its stretch of each.
    let mut columns: Vec<Vec<f64>> = (0..ncol).map(|_| vec![0.0; total]).collect();
    let mut stretches: Vec<Vec<&mut [f64]>> =
        (0..lines.len()).map(|_| Vec::with_capacity(ncol)).collect();
    for column in &mut columns {
        let mut rest: &mut [f64] = column;
        for (k, &n) in lines.iter().enumerate() {
            let (mine, after) = std::mem::take(&mut rest).split_at_mut(n);
            stretches[k].push(mine);
            rest = after;
        }
    }
    // Pass 2: the rows, in parallel.
    let parts: Vec<Result<usize, RowError>> = {
        use rayon::prelude::*;
        cuts.par_windows(2)
            .zip(stretches.into_par_iter())
            .map(|(w, mut out)| parse_rows(&body[w[0]..w[1]], body_start + w[0], &mut out))
            .collect()
    };
    let mut base = hline; // line number of the last line before the chunk
    let mut counts = Vec::with_capacity(parts.len());
    for (part, &n) in parts.into_iter().zip(&lines) {
        match part {
            Ok(rows) => counts.push(rows),
            Err((lno, col, off, len, problem)) => {
                return Err(err(base + lno, col, off, len, problem));
            }
        }
        base += n;
    }
    let nrows: usize = counts.iter().sum();
    if nrows < total {
        // Blank lines: close the gaps at the ends of the stretches.
        for column in &mut columns {
            let (mut from, mut to) = (0, 0);
            for (&rows, &n) in counts.iter().zip(&lines) {
                column.copy_within(from..from + rows, to);
                from += n;
                to += rows;
            }
            column.truncate(nrows);
        }
    }
    if nrows < 2 {
        let (l, o, len) = if nrows == 1 {
            let (l, o, line) = row_place(text, body_start, hline, 0);
            (l, o, line.len())
        } else {
            (hline, hoff, header.len())
        };
        return Err(err(l, 1, o, len, TimeCsvProblem::TooFewRows));
    }
    let times = if first_channel == 1 {
        let mut t = columns.remove(0);
        // Seconds stay as read (no multiplication by 1).
        if let Some(scale) = time_scale.filter(|&s| s != 1.0) {
            t.iter_mut().for_each(|x| *x *= scale);
        }
        Some(t)
    } else {
        None
    };
    let fs = match (fs, times) {
        (Some(fs), _) => fs,
        (None, None) => unreachable!("no sample rate and no time column"),
        (None, Some(times)) => {
            // The time field of data row `i`, for a message.
            let time_err = |i: usize, problem| {
                let (l, o, line) = row_place(text, body_start, hline, i);
                let end = memchr::memchr(b',', line.as_bytes()).unwrap_or(line.len());
                let (t, o) = trimmed(&line[..end], o);
                err(l, 1, o, t.len(), problem)
            };
            if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
                return Err(time_err(
                    i + 1,
                    TimeCsvProblem::TimeNotIncreasing {
                        time: times[i + 1],
                        previous: times[i],
                    },
                ));
            }
            // Steps are compared with the median step, so the message points at the odd one.
            // The median is the element at len / 2 of the sorted steps (O(n) selection).
            let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
            let median = {
                let mut s = steps.clone();
                let mid = s.len() / 2;
                *s.select_nth_unstable_by(mid, f64::total_cmp).1
            };
            if let Some(i) = steps
                .iter()
                .position(|&step| (step - median).abs() > TIME_STEP_TOL * median)
            {
                return Err(time_err(
                    i + 1,
                    TimeCsvProblem::TimeNotUniform {
                        step: steps[i],
                        median,
                    },
                ));
            }
            (nrows - 1) as f64 / (times[nrows - 1] - times[0])
        }
    };
    Ok(TimeHistory {
        fs,
        names,
        channels: columns,
    })
}

/// Lines in a chunk of whole lines: its line ends, and one more for a last line without one.
fn line_count(chunk: &[u8]) -> usize {
    memchr::memchr_iter(b'\n', chunk).count()
        + usize::from(chunk.last().is_some_and(|&b| b != b'\n'))
}

/// The place of data row `i` (0-based, blank lines skipped) of the body at byte `body_start`
/// of `text`, the header being on line `hline`: its line number, byte offset and text (without
/// its line end). Used on errors only.
fn row_place(text: &str, body_start: usize, hline: usize, i: usize) -> (usize, usize, &str) {
    let body = &text[body_start..];
    let body = body.strip_suffix('\n').unwrap_or(body);
    let mut offset = body_start;
    let mut k = 0;
    for (n, raw) in body.split('\n').enumerate() {
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        if !line.trim().is_empty() {
            if k == i {
                return (hline + 1 + n, offset, line);
            }
            k += 1;
        }
        offset += raw.len() + 1;
    }
    unreachable!("data row {i} was parsed")
}

/// A bad field: (line, column, offset, length, problem).
type RowError = (usize, usize, usize, usize, TimeCsvProblem);

/// Parse a chunk of data rows (`chunk`, whole lines, at byte `chunk_offset` of the file) into
/// `out`, one slice per column, as long as the chunk's lines; returns the rows read. Line
/// numbers in errors are relative to the chunk (1 = its first line); blank lines are skipped.
fn parse_rows(chunk: &str, chunk_offset: usize, out: &mut [&mut [f64]]) -> Result<usize, RowError> {
    let b = chunk.as_bytes();
    let (mut pos, mut lno, mut row) = (0, 0, 0);
    while pos < b.len() {
        lno += 1;
        if let Some(next) = fast_row(chunk, pos, out, row) {
            pos = next;
            row += 1;
            continue;
        }
        let end = memchr::memchr(b'\n', &b[pos..]).map_or(b.len(), |p| pos + p);
        let raw = &chunk[pos..end];
        let here = chunk_offset + pos;
        pos = end + 1;
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        if line.trim().is_empty() {
            continue;
        }
        slow_row(line, here, lno, out, row)?;
        row += 1;
    }
    Ok(row)
}

/// The fast path: the row at byte `pos` of `chunk` read in one pass, each value written to
/// `out[c][row]`; the position after its line end, or `None` when the row is not plain numbers
/// and commas (then the slow twin reads it again, and rewrites whatever was written here).
#[inline]
fn fast_row(chunk: &str, mut pos: usize, out: &mut [&mut [f64]], row: usize) -> Option<usize> {
    let b = chunk.as_bytes();
    let last = out.len() - 1;
    for (c, column) in out.iter_mut().enumerate() {
        let (v, end) = fast_number(chunk, pos)?;
        column[row] = v;
        pos = end + 1;
        match b.get(end) {
            Some(b',') if c < last => {}
            _ if c < last => return None,
            None | Some(b'\n') => {}
            Some(b'\r') if matches!(b.get(end + 1), None | Some(b'\n')) => pos += 1,
            _ => return None,
        }
    }
    Some(pos)
}

/// Exact powers of ten as doubles (10^22 is the largest with an exact double).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Eight bytes of the form `d.dddddd`: the seven digits' value.
#[inline(always)]
fn one_dot_six(w: &[u8]) -> Option<u64> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let x = u64::from_le_bytes(w.try_into().ok()?);
    // The dot (byte 1) made a '0', then all eight must be digits: each byte's high nibble 3
    // and, with 6 added, still 3 (no byte above '9').
    let y = x ^ (u64::from(b'.' ^ b'0') << 8);
    let hi = 0xF0 * ONES;
    if (y & hi) | (((y.wrapping_add(0x06 * ONES)) & hi) >> 4) != 0x33 * ONES {
        return None;
    }
    let z = y - 0x30 * ONES; // digit values, byte 1 zero
    let z = ((z & 0xFF) << 8) | (z & !0xFFFF); // 0, d0, d2..d7: eight digits, a leading zero
    let z = (z & 0x0F0F_0F0F_0F0F_0F0F).wrapping_mul(10 * 256 + 1) >> 8;
    let z = (z & 0x00FF_00FF_00FF_00FF).wrapping_mul(100 * 65_536 + 1) >> 16;
    Some((z & 0x0000_FFFF_0000_FFFF).wrapping_mul(10_000 * (1 << 32) + 1) >> 32)
}

/// A number in the syntax `[+-]digits[.digits][(e|E)[+-]digits]` (at least one digit before
/// the exponent) at byte `pos` of `text`: its value, bit-identical to `str::parse::<f64>` of
/// the same bytes, and the position after it; `None` when there is no such number there or it
/// is not finite.
#[inline]
fn fast_number(text: &str, pos: usize) -> Option<(f64, usize)> {
    let b = text.as_bytes();
    let byte = |i: usize| b.get(i).copied().unwrap_or(0);
    let digit = |i: usize| byte(i).wrapping_sub(b'0');
    // Signs without branches: they are as random as the data.
    let s = byte(pos);
    let neg = s == b'-';
    let mut i = pos + usize::from(neg || s == b'+');
    let (mut m, mut digits, mut frac);
    if let Some(m7) = b.get(i..i + 8).and_then(one_dot_six) {
        // `d.dddddd` (`{:.6e}`'s mantissa) in one go; any further digits below.
        (m, digits, frac) = (m7, 7, 6);
        i += 8;
        while let d @ 0..=9 = digit(i) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
            digits += 1;
            frac += 1;
        }
    } else {
        (m, digits, frac) = (0u64, 0usize, 0i64);
        while let d @ 0..=9 = digit(i) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            digits += 1;
            i += 1;
        }
        if byte(i) == b'.' {
            i += 1;
            let at = i;
            while let d @ 0..=9 = digit(i) {
                m = m.wrapping_mul(10).wrapping_add(u64::from(d));
                i += 1;
            }
            frac = (i - at) as i64;
            digits += i - at;
        }
    }
    if digits == 0 {
        return None;
    }
    let mut exp = 0i64;
    if byte(i) | 0x20 == b'e' {
        let s = byte(i + 1);
        let eneg = s == b'-';
        i += 1 + usize::from(eneg || s == b'+');
        let d0 = digit(i);
        if d0 > 9 {
            return None;
        }
        // One to three digits without branches, more in a loop.
        exp = i64::from(d0);
        i += 1;
        let d1 = digit(i);
        let more = d1 <= 9;
        exp = if more { exp * 10 + i64::from(d1) } else { exp };
        i += usize::from(more);
        let d2 = digit(i);
        let more = more && d2 <= 9;
        exp = if more { exp * 10 + i64::from(d2) } else { exp };
        i += usize::from(more);
        if more {
            while let d @ 0..=9 = digit(i) {
                if exp < 1 << 40 {
                    exp = exp * 10 + i64::from(d);
                }
                i += 1;
            }
        }
        exp = if eneg { -exp } else { exp };
    }
    let e = exp - frac;
    let v = if digits <= 19 && m <= 1 << 53 && (-22..=22).contains(&e) {
        // Clinger's fast path: both operands exact, one correctly rounded operation (m == 0
        // gives zero whatever the exponent, as it should).
        let x = m as f64;
        if e >= 0 {
            x * POW10[e as usize]
        } else {
            x / POW10[(-e) as usize]
        }
    } else if digits <= 19 && m == 0 {
        0.0
    } else {
        // Outside the fast path std decides (the sign is part of the text it reads).
        let v: f64 = text[pos..i].parse().ok()?;
        return v.is_finite().then_some((v, i));
    };
    // The sign as a bit: v is zero or positive here.
    Some((f64::from_bits(v.to_bits() | u64::from(neg) << 63), i))
}

/// The slow twin: one row (`line`, without its line end, at byte `line_offset`, line `lno` of
/// the chunk) read as the parser did before the fast path, into `out[c][row]`.
fn slow_row(
    line: &str,
    line_offset: usize,
    lno: usize,
    out: &mut [&mut [f64]],
    row: usize,
) -> Result<(), RowError> {
    let ncol = out.len();
    // Commas are counted first so that a ragged row is reported as such.
    let found = 1 + memchr::memchr_iter(b',', line.as_bytes()).count();
    if found != ncol {
        return Err((
            lno,
            found.min(ncol) + 1,
            line_offset,
            line.len(),
            TimeCsvProblem::Ragged {
                expected: ncol,
                found,
            },
        ));
    }
    let mut start = 0;
    for (c, (part, column)) in line.split(',').zip(out.iter_mut()).enumerate() {
        let (text, offset) = trimmed(part, line_offset + start);
        start += part.len() + 1;
        column[row] = match text.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            _ => {
                return Err((
                    lno,
                    c + 1,
                    offset,
                    text.len(),
                    TimeCsvProblem::NotNumeric(text.to_string()),
                ));
            }
        };
    }
    Ok(())
}
