//! Time-history CSV files: a header row of channel names, then one row per sample.
//!
//! Without a given sample rate the first column is time in seconds (strictly increasing and
//! uniform: each step within 1e-6 relative of the median step) and the other columns are
//! channels; with a sample rate every column is a channel. Errors name the line and column
//! (both 1-based) and carry the file for a miette snippet.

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
    // The body in byte chunks cut at line ends, one per rayon thread, parsed in parallel and
    // joined in file order: the same values and the same first error as one pass (issue 22
    // item 11's speed). Line numbers inside a chunk are relative until joined.
    let body = text.get(body_start.min(text.len())..).unwrap_or("");
    let chunks = if body.len() < 1 << 20 {
        1
    } else {
        rayon::current_num_threads().clamp(1, 8)
    };
    let mut cuts = vec![0];
    for k in 1..chunks {
        let at = (body.len() * k / chunks).max(*cuts.last().expect("one"));
        let end = body.as_bytes()[at..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(body.len(), |p| at + p + 1);
        cuts.push(end);
    }
    cuts.push(body.len());
    let parts: Vec<Result<Rows, RowError>> = {
        use rayon::prelude::*;
        cuts.par_windows(2)
            .map(|w| {
                parse_rows(
                    &body[w[0]..w[1]],
                    body_start + w[0],
                    ncol,
                    first_channel,
                    names.len(),
                )
            })
            .collect()
    };
    let mut channels: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut times: Vec<(f64, usize, usize, usize)> = Vec::new(); // (t, line, offset, len)
    let mut base = hline; // line number of the last line before the chunk
    let mut last = (hline, hoff, header.len());
    let mut nrows = 0;
    for part in parts {
        match part {
            Ok(r) => {
                for (all, mut c) in channels.iter_mut().zip(r.channels) {
                    all.append(&mut c);
                }
                times.extend(r.times.into_iter().map(|(t, l, o, n)| (t, base + l, o, n)));
                if let Some((l, o, n)) = r.last {
                    last = (base + l, o, n);
                }
                nrows += r.rows;
                base += r.lines;
            }
            Err((lno, col, off, len, problem)) => {
                return Err(err(base + lno, col, off, len, problem));
            }
        }
    }
    if nrows < 2 {
        let (l, o, len) = last;
        return Err(err(l, 1, o, len, TimeCsvProblem::TooFewRows));
    }
    let fs = match fs {
        Some(fs) => fs,
        None => {
            for w in times.windows(2) {
                let ((prev, ..), (t, l, o, len)) = (w[0], w[1]);
                if t <= prev {
                    return Err(err(
                        l,
                        1,
                        o,
                        len,
                        TimeCsvProblem::TimeNotIncreasing {
                            time: t,
                            previous: prev,
                        },
                    ));
                }
            }
            // Steps are compared with the median step, so the message points at the odd one.
            let mut steps: Vec<f64> = times.windows(2).map(|w| w[1].0 - w[0].0).collect();
            steps.sort_by(f64::total_cmp);
            let median = steps[steps.len() / 2];
            for w in times.windows(2) {
                let ((prev, ..), (t, l, o, len)) = (w[0], w[1]);
                let step = t - prev;
                if (step - median).abs() > TIME_STEP_TOL * median {
                    return Err(err(
                        l,
                        1,
                        o,
                        len,
                        TimeCsvProblem::TimeNotUniform { step, median },
                    ));
                }
            }
            (nrows - 1) as f64 / (times[nrows - 1].0 - times[0].0)
        }
    };
    Ok(TimeHistory {
        fs,
        names,
        channels,
    })
}

/// Parsed rows of a chunk: the channels' values, the times with their places (line numbers
/// relative to the chunk), the lines and data rows it had, and its last data row's place.
struct Rows {
    channels: Vec<Vec<f64>>,
    times: Vec<(f64, usize, usize, usize)>,
    lines: usize,
    rows: usize,
    last: Option<(usize, usize, usize)>,
}

/// A bad field: (line, column, offset, length, problem).
type RowError = (usize, usize, usize, usize, TimeCsvProblem);

/// Parse a chunk of data rows (`chunk`, whole lines, at byte `chunk_offset` of the file) of
/// `ncol` fields each, the first `first_channel` of them times, into `nchan` channels; line
/// numbers are relative to the chunk (1 = its first line); blank lines are skipped.
fn parse_rows(
    chunk: &str,
    chunk_offset: usize,
    ncol: usize,
    first_channel: usize,
    nchan: usize,
) -> Result<Rows, RowError> {
    let guess = chunk.len() / (ncol * 14).max(1) + 1;
    let mut channels = vec![Vec::with_capacity(guess); nchan];
    let mut times: Vec<(f64, usize, usize, usize)> = Vec::new();
    let (mut lines, mut rows, mut last) = (0, 0, None);
    let mut loff = chunk_offset;
    let body = chunk.strip_suffix('\n').unwrap_or(chunk);
    for raw in body.split('\n') {
        lines += 1;
        let lno = lines;
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        let here = loff;
        loff += raw.len() + 1;
        if line.trim().is_empty() {
            continue;
        }
        rows += 1;
        last = Some((lno, here, line.len()));
        let loff = here;
        // Hot loop (issue 22 item 11): one pass over the row's bytes, no allocation per row.
        // Commas are counted first so that a ragged row is reported as such, as before.
        let bytes = line.as_bytes();
        let found = 1 + bytes.iter().filter(|&&b| b == b',').count();
        if found != ncol {
            return Err((
                lno,
                found.min(ncol) + 1,
                loff,
                line.len(),
                TimeCsvProblem::Ragged {
                    expected: ncol,
                    found,
                },
            ));
        }
        let mut start = 0;
        for c in 0..ncol {
            let end = bytes[start..]
                .iter()
                .position(|&b| b == b',')
                .map_or(bytes.len(), |p| start + p);
            let (text, offset) = trimmed(&line[start..end], loff + start);
            let v: f64 = match text.parse::<f64>() {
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
            if c < first_channel {
                times.push((v, lno, offset, text.len()));
            } else {
                channels[c - first_channel].push(v);
            }
            start = end + 1;
        }
    }
    Ok(Rows {
        channels,
        times,
        lines: if chunk.is_empty() { 0 } else { lines },
        rows,
        last,
    })
}
