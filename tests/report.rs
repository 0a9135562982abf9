//! The run's HTML report (issue #23): one self-contained page, rendered in a real browser.
//!
//! The page is checked as text (sections, no external resource, non-empty plots) and, in
//! headless Chromium, as a screenshot at desktop width (pixel statistics), as print-to-PDF, and
//! for console errors. Chromium is Debian's `chromium`, which `.ci/run` installs; outside CI a
//! machine without it skips the browser test with a note (under `CI` it fails).

mod common;

use common::{slipsim, temp_dir};
use std::path::PathBuf;
use std::process::Command;

/// Run `slipsim run` with `extra` arguments into a fresh directory; its report's text.
fn report_of(case: &str, extra: &[&str], code: i32) -> (PathBuf, String) {
    let dir = temp_dir(case);
    let out = dir.join("run");
    let mut args = vec!["run", "-q", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = slipsim(&args);
    assert_eq!(
        o.status.code(),
        Some(code),
        "{case}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let path = out.join("report.html");
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// What a self-contained page must not hold.
fn assert_self_contained(case: &str, html: &str) {
    for needle in [
        "http:",
        "https:",
        "url(",
        "@import",
        "src=\"//",
        "href=\"//",
        "<script src",
    ] {
        assert!(!html.contains(needle), "{case}: the page holds `{needle}`");
    }
}

/// Every inline SVG has drawn content: at least `min` path/polyline elements.
fn assert_plots(case: &str, html: &str, plots: usize, min: usize) {
    let svgs: Vec<&str> = html.split("<svg").skip(1).collect();
    assert_eq!(svgs.len(), plots, "{case}: {} plots", svgs.len());
    for (i, s) in svgs.iter().enumerate() {
        let body = s.split("</svg>").next().unwrap();
        let n = body.matches("<path").count() + body.matches("<polyline").count();
        assert!(n >= min, "{case}: plot {} has {n} drawn elements", i + 1);
    }
}

#[test]
fn completed_run_report() {
    let (_, html) = report_of("report_complete", &["--duration", "40s"], 0);
    assert_self_contained("complete", &html);
    for section in [
        "<h2>Verdict</h2>",
        "<h2>Specification</h2>",
        "<h2>Setup</h2>",
        "<h2>Spectra</h2>",
        "<h2>History</h2>",
        "<h2>Event log</h2>",
        "<h2>Limits over the run</h2>",
        "<b>COMPLETE</b>",
        "slipsim</td><td>0.",
        "input SHA-256",
        "force_peak",
        "none: no test mass on the table",
    ] {
        assert!(html.contains(section), "complete: missing `{section}`");
    }
    // control, drive, transfer functions; level/error, Grms, limit margins.
    assert_plots("complete", &html, 6, 2);
}

#[test]
fn aborted_run_report_says_why_and_where_a_file_came_from() {
    let dir = temp_dir("report_abort_input");
    let file = dir.join("rig.toml");
    std::fs::write(&file, slipsim::model::DEFAULT_TOML).unwrap();
    let report = dir.join("elsewhere.html");
    let o = slipsim(&[
        "run",
        file.to_str().unwrap(),
        "--open-loop",
        "--shaker",
        "ideal",
        "-q",
        "--out",
        dir.join("run").to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(&report).unwrap();
    assert_self_contained("aborted", &html);
    assert!(html.contains("<b>ABORTED</b>") && html.contains("sine peak rating"));
    // The SHA-256 of the file's bytes, as coreutils' `sha256sum` prints it.
    let hex = sha256_hex(&std::fs::read(&file).unwrap());
    assert!(
        html.contains(&hex),
        "the page does not carry the input's SHA-256 {hex}"
    );
    // No transfer functions on an abort: the section says so in one line.
    assert!(html.contains("No transfer functions"));
    assert_plots("aborted", &html, 5, 2);
}

fn sha256_hex(bytes: &[u8]) -> String {
    let o = Command::new("sha256sum")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut c| {
            use std::io::Write;
            c.stdin.take().unwrap().write_all(bytes)?;
            c.wait_with_output()
        })
        .expect("sha256sum (coreutils)");
    String::from_utf8_lossy(&o.stdout)
        .split_whitespace()
        .next()
        .unwrap()
        .to_string()
}

/// Debian's chromium, if installed.
fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            let o = Command::new("which").arg(name).output().ok()?;
            o.status
                .success()
                .then(|| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
        })
}

#[test]
fn report_renders_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have chromium (.ci/run installs it)"
        );
        eprintln!("skipped: no chromium on this machine (apt-get install chromium)");
        return;
    };
    let (path, _) = report_of("report_browser", &["--duration", "40s"], 0);
    let dir = path.parent().unwrap();
    let url = format!("file://{}", path.display());
    let shot = dir.join("shot.png");
    let o = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,4000",
            &format!("--screenshot={}", shot.display()),
            &url,
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Console messages appear as `CONSOLE(line)` in Chromium's log.
    let log = String::from_utf8_lossy(&o.stderr);
    let console: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    // Pixel statistics: the page is mostly white with dark text and coloured curves; a blank or
    // broken page is uniform.
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let n = px.len() / ch;
    let (mut ink, mut colour) = (0usize, 0usize);
    for p in px.chunks(ch) {
        let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
        if r + g + b < 600 {
            ink += 1;
        }
        if (r - g).abs() > 60 || (g - b).abs() > 60 || (r - b).abs() > 60 {
            colour += 1;
        }
    }
    let (ink_frac, colour_frac) = (ink as f64 / n as f64, colour as f64 / n as f64);
    eprintln!(
        "screenshot {}×{}: ink {ink_frac:.4}, colour {colour_frac:.4}",
        info.width, info.height
    );
    assert!(ink_frac > 0.01 && ink_frac < 0.5, "ink fraction {ink_frac}");
    assert!(
        colour_frac > 0.001,
        "colour fraction {colour_frac} (no curves drawn?)"
    );
    // Print to PDF.
    let pdf = dir.join("report.pdf");
    let o = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-pdf-header-footer",
            &format!("--print-to-pdf={}", pdf.display()),
            &url,
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&pdf).unwrap();
    assert!(
        bytes.starts_with(b"%PDF") && bytes.len() > 20_000,
        "{} bytes",
        bytes.len()
    );
    let pages = String::from_utf8_lossy(&bytes)
        .matches("/Type /Page")
        .count()
        + String::from_utf8_lossy(&bytes)
            .matches("/Type/Page")
            .count();
    eprintln!("pdf: {} bytes, ~{pages} page objects", bytes.len());
}
