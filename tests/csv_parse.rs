//! Time-history CSV parsing (issue 22 item 11): the byte-loop parser of `io::timecsv` against a
//! slow, obviously correct twin (split on ',', `str::trim`, `str::parse::<f64>`, the parser
//! as it was before the fast path), to the bit, on text in `simulate`'s own format and in odd
//! but valid forms; bad fields keep their line and column.

use slipsim::io::timecsv::{TimeCsvProblem, parse_time_csv};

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
