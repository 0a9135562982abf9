//! Time-history CSV parsing (issue 22 item 11): the byte-loop parser of `io::timecsv` against a
//! slow, obviously correct twin (split on ',', `str::trim`, `str::parse::<f64>`, the parser
//! as it was before the fast path), to the bit, on text in `simulate`'s own format, in odd
//! but valid forms and in random files (proptest); every odd float syntax gives std's value or
//! the same error; bad fields and bad times keep their line, column and span.

use miette::Diagnostic;
use proptest::prelude::*;
use slipsim::io::timecsv::{TimeCsvError, TimeCsvProblem, parse_time_csv};

/// The old parser's reading of the data rows: every field trimmed and parsed by the standard
/// library, blank lines skipped, the header row dropped.
fn slow_twin(text: &str) -> Vec<Vec<f64>> {
    let rows: Vec<Vec<f64>> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .filter(|l| !l.trim().is_empty())
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|f| f.trim().parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    let ncol = rows[0].len();
    (0..ncol)
        .map(|c| rows.iter().map(|r| r[c]).collect())
        .collect()
}

/// A deterministic value stream (xorshift; the seed is a named constant).
const SEED: u64 = 0x9E37_79B9_7F4A_7C15;
fn next(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    // Spread over many decades and both signs.
    let u = (*state >> 11) as f64 / (1u64 << 53) as f64;
    let e = ((*state & 0x3f) as i32) - 40;
    (u - 0.5) * 10f64.powi(e)
}

fn check_bits(case: &str, text: &str, fs: Option<f64>) {
    let h = parse_time_csv(text, case, fs).unwrap();
    let twin = slow_twin(text);
    let skip = usize::from(fs.is_none());
    assert_eq!(h.channels.len(), twin.len() - skip, "{case}: channel count");
    for (c, (found, expected)) in h.channels.iter().zip(&twin[skip..]).enumerate() {
        assert_eq!(found.len(), expected.len(), "{case}: column {c} length");
        for (i, (a, b)) in found.iter().zip(expected).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{case}: column {c}, row {i}: found {a:e}, expected {b:e}"
            );
        }
    }
}

#[test]
fn simulate_format_parses_to_the_bit() {
    // simulate's time.csv: times in shortest round-trip form, values `{:.6e}`.
    let fs = 8192.0;
    let mut s = SEED;
    let mut text = String::from("t_s,A_g,B_g,8_g,force_lbf\n");
    for k in 0..5000 {
        text.push_str(&format!("{}", k as f64 / fs));
        for _ in 0..4 {
            text.push_str(&format!(",{:.6e}", next(&mut s)));
        }
        text.push('\n');
    }
    check_bits("simulate format", &text, None);
    assert_eq!(parse_time_csv(&text, "x", None).unwrap().fs, fs);
}

#[test]
fn odd_but_valid_fields_parse_to_the_bit() {
    // Full-precision, signs, exponents in every case, spaces and tabs, CRLF, blank lines,
    // integers, leading dots, subnormals, 20+ digits (the slow path of any float parser).
    let mut s = SEED ^ 1;
    let mut text = String::from(" a , b ,c\r\n");
    let odd = [
        "+1",
        "-0",
        ".5",
        "5.",
        "1E3",
        "1e-3",
        "-2.5E+07",
        "4.9e-324",
        "2.2250738585072014e-308",
        "0.10000000000000000555111512312578270211815834",
        "123456789012345678901234567890",
        "\t7\t",
        "  -.125 ",
        "1.7976931348623157e308",
    ];
    for (k, o) in odd.iter().enumerate() {
        let r = next(&mut s);
        text.push_str(&format!("{o},{r:?}, {:.17e}\r\n", r * 3.0));
        if k % 5 == 0 {
            text.push_str("\r\n");
        }
    }
    check_bits("odd fields", &text, Some(100.0));
}

#[test]
fn bad_fields_keep_line_and_column() {
    // Line 4 (after a blank line), column 3: the first bad field of the row.
    let e = parse_time_csv("t,A,B\n0,1,2\n\n1,2,x1\n", "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (4, 3), "{e}");
    assert_eq!(e.problem, TimeCsvProblem::NotNumeric("x1".into()));
    // An empty field.
    let e = parse_time_csv("t,A,B\n0,1,2\n1,,3\n", "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (3, 2), "{e}");
    // Infinite values are refused, as NaN is.
    let e = parse_time_csv("A,B\n1,2\n1e999,3\n", "x.csv", Some(1.0)).unwrap_err();
    assert_eq!((e.line, e.column), (3, 1), "{e}");
    // A short row is ragged, found 2 of 3; a bad field in a ragged row reports the raggedness.
    let e = parse_time_csv("t,A,B\n0,1,2\n1,zz\n", "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (3, 3), "{e}");
    assert_eq!(
        e.problem,
        TimeCsvProblem::Ragged {
            expected: 3,
            found: 2
        }
    );
    // The span points at the trimmed field: " 1x " on line 3 starts at byte 6 + 4 + 1.
    let text = "t,A,B\n0,1,2\n1,2, 1x \n";
    let e = parse_time_csv(text, "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (3, 3), "{e}");
    assert!(e.to_string().contains("\"1x\""), "{e}");
}

#[test]
fn long_files_parse_to_the_bit_and_report_the_first_error() {
    // A file of simulate's size class: the same values, and of several bad fields the first in
    // the file is reported.
    let fs = 8192.0;
    let mut s = SEED ^ 2;
    let mut rows = vec![String::from("t_s,A_g,B_g")];
    for k in 0..40_000 {
        rows.push(format!(
            "{},{:.6e},{:.6e}",
            k as f64 / fs,
            next(&mut s),
            next(&mut s)
        ));
    }
    let text = rows.join("\n") + "\n";
    check_bits("40,000 rows", &text, None);
    // Bad fields at data rows 30,000 (column 2) and 12,000 (column 3): line = row + 2.
    let mut bad = rows.clone();
    bad[30_001] = format!("{},oops,1", 30_000.0 / fs);
    bad[12_001] = format!("{},1,2,3", 12_000.0 / fs);
    let e = parse_time_csv(&(bad.join("\n") + "\n"), "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (12_002, 4), "{e}");
    bad[12_001] = rows[12_001].clone();
    let e = parse_time_csv(&(bad.join("\n") + "\n"), "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (30_002, 2), "{e}");
    assert_eq!(e.problem, TimeCsvProblem::NotNumeric("oops".into()));
    // Blank lines on either side of the middle (the parser cuts a file above 1 MiB into chunks
    // at line ends and numbers lines per chunk): the same values, and the line numbers count
    // the blank lines.
    let mut blank = rows.clone();
    blank.insert(25_001, "  \r".into());
    blank.insert(5_001, String::new());
    check_bits("40,000 rows with blank lines", &blank.join("\n"), None);
    blank[30_003] = format!("{},oops,1", 30_000.0 / fs);
    let e = parse_time_csv(&blank.join("\n"), "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (30_004, 2), "{e}");
}

/// The span (offset, length) an error's label points at.
fn span(e: &TimeCsvError) -> (usize, usize) {
    let l = e.labels().expect("a label").next().expect("one label");
    (l.offset(), l.len())
}

#[test]
fn every_float_syntax_is_read_as_std_reads_it() {
    // Each field in each column, ended by LF, CRLF or the end of the file, with and without
    // white space around it: std's value to the bit when std gives a finite one, otherwise
    // NotNumeric of the trimmed field at its line, column and span.
    let odd = [
        "1",
        "-0",
        "+2.5",
        ".5",
        "5.",
        "1e300",
        "1e-320",
        "1E5",
        "inf",
        "NaN",
        "1e",
        "e5",
        "1.2.3",
        "",
        " ",
        "0x10",
        "1_000",
        "-inf",
        "+Infinity",
        "nan",
        "-.0",
        "+.5e-3",
        "1e+5",
        "1e+",
        "1.e5",
        ".e5",
        ".",
        "-",
        "+",
        "--1",
        "+-1",
        "1 2",
        "0012",
        "1e400",
        "1e-400",
        "0e999999999999",
        "4.9e-324",
        "2.4703282292062328e-324",
        "1e22",
        "1e23",
        "9007199254740992",
        "9007199254740993",
        "9007199254740993e-3",
        "12345678901234567890",
        "1234567890123456789",
        "0.0000000000000000000000000000001",
        "1.7976931348623157e308",
        "1.7976931348623159e308",
        "١",
        "1\u{a0}",
    ];
    for s in odd {
        for col in 0..3 {
            for end in ["\n", "\r\n", ""] {
                for pad in ["", " ", "\t "] {
                    let mut fields = ["7", "8", "9"];
                    let padded = format!("{pad}{s}{pad}");
                    fields[col] = &padded;
                    let row = fields.join(",");
                    let prefix = if end.is_empty() {
                        "A,B,C\n1,2,3\n4,5,6\n"
                    } else {
                        "A,B,C\n1,2,3\n"
                    };
                    let text = format!(
                        "{prefix}{row}{end}{}",
                        if end.is_empty() { "" } else { "4,5,6\n" }
                    );
                    let line = if end.is_empty() { 4 } else { 3 };
                    let r = parse_time_csv(&text, "odd.csv", Some(10.0));
                    let case = format!("{s:?} in column {} ended {end:?} padded {pad:?}", col + 1);
                    match s.trim().parse::<f64>() {
                        Ok(v) if v.is_finite() => {
                            let h = r.unwrap_or_else(|e| panic!("{case}: {e}"));
                            let i = if end.is_empty() { 2 } else { 1 };
                            assert_eq!(h.channels[col][i].to_bits(), v.to_bits(), "{case}");
                            assert_eq!(h.len(), 3, "{case}");
                        }
                        _ => {
                            let e = r.expect_err(&case);
                            assert_eq!((e.line, e.column), (line, col + 1), "{case}: {e}");
                            assert_eq!(
                                e.problem,
                                TimeCsvProblem::NotNumeric(s.trim().into()),
                                "{case}"
                            );
                            let start = prefix.len()
                                + fields[..col].iter().map(|f| f.len() + 1).sum::<usize>();
                            let lead = padded.len() - padded.trim_start().len();
                            assert_eq!(span(&e), (start + lead, s.trim().len()), "{case}");
                        }
                    }
                }
            }
        }
    }
    // What std accepts and refuses, written out (so that the list above tests what it says).
    let ok = |s: &str| {
        parse_time_csv(&format!("A,B\n1,2\n{s},0\n"), "x", Some(1.0))
            .map(|h| h.channels[0][1].to_bits())
            .map_err(|e| (e.problem, e.line, e.column))
    };
    for (s, v) in [
        ("1", 1.0f64),
        ("-0", -0.0),
        ("+2.5", 2.5),
        (".5", 0.5),
        ("5.", 5.0),
        ("1e300", 1e300),
        ("1e-320", 1e-320),
        ("1E5", 1e5),
        ("1e-400", 0.0),
        ("9007199254740993", 9007199254740992.0),
    ] {
        assert_eq!(ok(s).unwrap(), v.to_bits(), "{s}");
    }
    assert!(f64::from_bits(ok("1e-320").unwrap()).is_subnormal());
    for s in [
        "inf", "NaN", "1e", "e5", "1.2.3", "", " ", "0x10", "1_000", "1e400",
    ] {
        let e = ok(s).unwrap_err();
        assert_eq!(
            e,
            (TimeCsvProblem::NotNumeric(s.trim().into()), 3, 1),
            "{s}"
        );
    }
}

#[test]
fn bad_times_keep_line_column_and_span() {
    // Not increasing: line 4, the time field after its space.
    let text = "t,A\n0,1\n0.1,2\n 0.1 ,3\n0.3,4\n";
    let e = parse_time_csv(text, "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (4, 1), "{e}");
    assert_eq!(
        e.problem,
        TimeCsvProblem::TimeNotIncreasing {
            time: 0.1,
            previous: 0.1
        }
    );
    assert_eq!(span(&e), (text.find(" 0.1 ").unwrap() + 1, 3));
    // Not uniform: steps 1, 1, 1.5, 1; the median is 1; line 6 (after a blank line) is the odd one.
    let text = "t,A\r\n0,1\r\n1,1\r\n\r\n2,1\r\n3.5,1\r\n4.5,1\r\n";
    let e = parse_time_csv(text, "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (6, 1), "{e}");
    assert_eq!(
        e.problem,
        TimeCsvProblem::TimeNotUniform {
            step: 1.5,
            median: 1.0
        }
    );
    assert_eq!(span(&e), (text.find("3.5").unwrap(), 3));
    // An even number of steps, 1, 1, 2, 2: the median is the upper middle one of the sorted
    // steps (2), so the first step is the odd one.
    let e = parse_time_csv("t,A\n0,1\n1,1\n2,1\n4,1\n6,1\n", "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (3, 1), "{e}");
    assert_eq!(
        e.problem,
        TimeCsvProblem::TimeNotUniform {
            step: 1.0,
            median: 2.0
        }
    );
    // Too few rows: the last data row, or the header when there is none.
    let text = "t,A\n\n0,1\n\n";
    let e = parse_time_csv(text, "x.csv", None).unwrap_err();
    assert_eq!(
        (e.line, e.column, &e.problem),
        (3, 1, &TimeCsvProblem::TooFewRows),
        "{e}"
    );
    assert_eq!(span(&e), (5, 3));
    let e = parse_time_csv("\n t,A \n\n", "x.csv", None).unwrap_err();
    assert_eq!(
        (e.line, e.column, &e.problem),
        (2, 1, &TimeCsvProblem::TooFewRows),
        "{e}"
    );
    assert_eq!(span(&e), (1, 5));
    // The sample rate is 1 / mean step.
    let h = parse_time_csv("t,A\n0,1\n0.5,1\n1,1\n", "x.csv", None).unwrap();
    assert_eq!(h.fs, 2.0);
    // In a long file (cut into chunks): the place of a bad time past the middle.
    let fs = 8192.0;
    let mut rows = vec![String::from("t_s,A_g,B_g")];
    for k in 0..40_000 {
        rows.push(format!("{},{:.6e},{:.6e}", k as f64 / fs, 0.5, -0.25));
    }
    rows.insert(100, String::new());
    let mut bad = rows.clone();
    bad[30_001] = format!("  {},1,2", 29_998.0 / fs);
    let text = bad.join("\n");
    let e = parse_time_csv(&text, "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (30_002, 1), "{e}");
    assert!(
        matches!(e.problem, TimeCsvProblem::TimeNotIncreasing { .. }),
        "{e}"
    );
    let at = text.find(&bad[30_001]).unwrap() + 2;
    assert_eq!(span(&e), (at, bad[30_001].len() - 6));
    let mut bad = rows.clone();
    bad[35_001] = format!("{},1,2", 34_999.5 / fs);
    let e = parse_time_csv(&bad.join("\n"), "x.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (35_002, 1), "{e}");
    assert!(
        matches!(e.problem, TimeCsvProblem::TimeNotUniform { .. }),
        "{e}"
    );
}

#[test]
fn long_file_of_mixed_forms_parses_to_the_bit() {
    // Above 1 MiB (cut into chunks), with rows the fast path takes and rows it hands to the
    // slow twin (padding, CRLF, blank lines, long digit strings) interleaved.
    let mut s = SEED ^ 3;
    let mut text = String::from("A,B,C,D\n");
    let mut k = 0u64;
    while text.len() < 3 << 20 {
        k += 1;
        let v = [next(&mut s), next(&mut s), next(&mut s), next(&mut s)];
        let row = match k % 7 {
            0 => format!("{:e}, {:.6e} ,{},{:.3}\r\n", v[0], v[1], v[2], v[3]),
            1 => format!("{:.6e},{:.6e},{:.6e},{:.6e}\n\n", v[0], v[1], v[2], v[3]),
            2 => format!("{:?},{:.17e},{:.3},{:.20}\n", v[0], v[1], v[2], v[3]),
            3 => format!(
                "{:.6e},{:.6e},{:.6e},{:.6e}\r\n \r\n",
                v[0], v[1], v[2], v[3]
            ),
            _ => format!("{:.6e},{:.6e},{:.6e},{:.6e}\n", v[0], v[1], v[2], v[3]),
        };
        text.push_str(&row);
    }
    check_bits("mixed 3 MiB", &text, Some(100.0));
}

/// A random finite double, as bits (every class: normal, subnormal, zero, either sign), or a
/// short decimal (the fast path's usual case).
fn finite_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<u64>()
            .prop_map(f64::from_bits)
            .prop_filter("finite", |v| v.is_finite()),
        (any::<i32>(), -30i32..30).prop_map(|(m, e)| f64::from(m) * 10f64.powi(e)),
        (-1_000_000i64..1_000_000).prop_map(|m| m as f64 / 8192.0),
    ]
}

/// One field written in one of several forms.
fn write_field(v: f64, form: u8) -> String {
    match form % 5 {
        0 => format!("{v:e}"),
        1 => format!("{v:.6e}"),
        2 => format!("{v}"),
        3 => format!("{v:.3}"),
        _ => format!("{v:E}"),
    }
}

/// Seed of the parser properties (proptest's own RNG, fixed for reproducible failures).
const PROPERTY_SEED: u64 = 0x0022_0011;

fn property_config() -> ProptestConfig {
    ProptestConfig {
        cases: 512,
        rng_seed: proptest::test_runner::RngSeed::Fixed(PROPERTY_SEED),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(property_config())]

    /// Random files: finite values in several forms, optional spaces and tabs around fields,
    /// LF or CRLF per row, optional blank lines, with or without a final line end; with a time
    /// column (uniform times, written shortest or in exponent form) or a given sample rate.
    #[test]
    fn random_files_parse_as_the_twin_does(
        nchan in 1usize..5,
        with_time in any::<bool>(),
        cells in proptest::collection::vec(
            (finite_f64(), any::<u8>(), 0u8..8, 0u8..8),
            2..200,
        ),
        rows_end in proptest::collection::vec((any::<bool>(), 0u8..6), 200),
        final_end in any::<bool>(),
    ) {
        let nrows = cells.len() / nchan;
        prop_assume!(nrows >= 2);
        let mut text = String::new();
        if with_time {
            text.push_str("t_s,");
        }
        let names: Vec<String> = (0..nchan).map(|c| format!("c{c}")).collect();
        text.push_str(&names.join(","));
        text.push('\n');
        for r in 0..nrows {
            let mut fields = Vec::new();
            if with_time {
                let t = r as f64 / 8192.0;
                fields.push(if r % 2 == 0 { format!("{t}") } else { format!("{t:e}") });
            }
            for &(v, form, lead, trail) in &cells[r * nchan..(r + 1) * nchan] {
                let pad = |n: u8| match n {
                    0 => " ",
                    1 => "\t",
                    2 => "  ",
                    _ => "",
                };
                fields.push(format!("{}{}{}", pad(lead), write_field(v, form), pad(trail)));
            }
            text.push_str(&fields.join(","));
            let (crlf, blank) = rows_end[r];
            if r + 1 < nrows || final_end {
                text.push_str(if crlf { "\r\n" } else { "\n" });
                match blank {
                    0 => text.push('\n'),
                    1 => text.push_str(" \r\n"),
                    2 => text.push_str("\t\n"),
                    _ => {}
                }
            }
        }
        let fs = if with_time { None } else { Some(50.0) };
        check_bits("random file", &text, fs);
        if with_time {
            prop_assert_eq!(parse_time_csv(&text, "x", None).unwrap().fs, 8192.0);
        }
    }
}
