//! `slipsim analyze`: spectra of measured (or simulated) accelerometer time histories.
//!
//! Reads a time-history CSV ([`slipsim::io::timecsv`]), gives each channel's one-sided Welch PSD
//! (g²/Hz) and Grms (g), and with `--reference CH` each other channel's H1 = S_xy/S_xx
//! (x = reference, y = channel: magnitude in g/g, phase in degrees, negative = lag) and
//! coherence against it. Output: a Grms table on stdout, or JSON with `--json`; a CSV of the
//! spectra with `--csv`; the H1 estimates as UFF58 with `--uff`; PSD, |H1| and coherence plots
//! (SVG + PNG) with `--plot`.
//! Validation comes first: bad input writes nothing.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::ser::SerializeMap;

use super::error::{CliResult, bad, bad_msg, failed};
use slipsim::dsp::{Detrend, TransferEstimate, Welch, WelchParams, Window};
use slipsim::io::table::{Column, Number, Table, TableFormat};
use slipsim::io::timecsv::{TimeHistory, parse_time_csv};
use slipsim::io::write_atomic;
use slipsim::report::{PlotSpec, Series};

/// Data window for `--window`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WindowArg {
    /// Periodic Hann (leakage control for random data; the analyzers' choice).
    Hann,
    /// Rectangular (no window).
    Boxcar,
    /// Flat top (accurate amplitudes of sine tones).
    Flattop,
}

impl From<WindowArg> for Window {
    fn from(w: WindowArg) -> Window {
        match w {
            WindowArg::Hann => Window::Hann,
            WindowArg::Boxcar => Window::Boxcar,
            WindowArg::Flattop => Window::FlatTop,
        }
    }
}

/// Arguments of `slipsim analyze`.
///
/// The data are taken to be accelerations in g: PSDs are reported in g²/Hz, Grms in g, H1 in g/g.
#[derive(Debug, Clone, clap::Args)]
#[command(
    about = "PSD (g²/Hz), Grms (g), H1 and coherence of accelerometer time histories",
    long_about = "Spectra of accelerometer time histories, taken to be in g: one-sided Welch PSD \
                  in g²/Hz (Hann window and 50 % overlap by default), Grms in g \
                  (√(Σ PSD·Δf), the rms of the mean-removed signal), and with --reference each \
                  other channel's H1 = S_xy/S_xx (magnitude g/g, phase in degrees, negative = \
                  output lags the reference) and coherence. The CSV has a header row of channel \
                  names; its first column is time (uniform to 1e-6 relative) unless --fs is \
                  given: named t or time (seconds) or with its unit as a suffix, _s, _ms or \
                  _us (t_s, time_ms); any other name is refused. With --fs every column is a \
                  channel except a first column named t, time, t_s, time_s, t_ms, time_ms, \
                  t_us or time_us. Columns named force_lbf and current_a \
                  (what slipsim simulate writes besides accelerations) are not analysed, and a \
                  _g unit suffix is dropped from channel names (8_g is channel 8)."
)]
pub struct AnalyzeArgs {
    /// Time-history CSV: header row of channel names, one row per sample, values in g.
    #[arg(value_name = "DATA.csv")]
    pub data: PathBuf,
    /// Sample rate in Hz; then the file has no time column (every column is a channel).
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Channel to use as the input of H1 and coherence.
    #[arg(long, value_name = "CH")]
    pub reference: Option<String>,
    /// Samples per Welch segment; the line spacing is fs/N Hz (8 Hz at 8192 Hz).
    #[arg(long, value_name = "N", default_value_t = 1024)]
    pub nperseg: usize,
    /// Fraction of a segment shared with the next, in [0, 1).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.5)]
    pub overlap: f64,
    /// Data window.
    #[arg(long, value_enum, default_value_t = WindowArg::Hann)]
    pub window: WindowArg,
    /// Print the results as JSON instead of the Grms table.
    #[arg(long)]
    pub json: bool,
    /// Also write the spectra to this CSV file (one row per frequency line).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Also write the H1 estimates as UFF dataset 58 (ASCII, one FRF record per channel other
    /// than the reference: response = the channel, reference = --reference, g/g; `slipsim
    /// correlate` and `calibrate` read it as measured data). Needs --reference. The 0 Hz line
    /// is left out (H1 of mean-removed data is undefined there); every other line is written.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    /// Also write plots (psd, and with --reference frf and coherence; .svg and .png) here.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
}

/// H1 of one channel against the reference.
#[derive(Debug, Clone, Serialize)]
struct Frf {
    magnitude: Vec<f64>,
    phase_deg: Vec<f64>,
    /// H1 itself (for `--uff`).
    #[serde(skip)]
    h1: Vec<slipsim::io::uff58::Complex64>,
}

/// A map that keeps the channels in file order.
#[derive(Debug, Clone)]
struct ByChannel<T>(Vec<(String, T)>);

impl<T: Serialize> Serialize for ByChannel<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// The results, in the JSON shape of `--json` (NaN, e.g. H1 where the reference PSD is zero,
/// is written as null).
#[derive(Debug, Clone, Serialize)]
struct Analysis {
    fs: f64,
    frequency_hz: Vec<f64>,
    psd: ByChannel<Vec<f64>>,
    grms: ByChannel<f64>,
    frf: ByChannel<Frf>,
    coherence: ByChannel<Vec<f64>>,
}

/// Run `slipsim analyze`.
pub fn run(args: &AnalyzeArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    super::common::check_table_outputs(
        args.csv.as_deref(),
        args.uff.as_deref(),
        args.plot.as_deref(),
        args.force,
    )?;
    // 1. Validate everything before computing or writing.
    if !(args.overlap.is_finite() && (0.0..1.0).contains(&args.overlap)) {
        return Err(bad_msg(format!(
            "--overlap {} must lie in [0, 1)",
            args.overlap
        )));
    }
    if args.nperseg < 2 {
        return Err(bad_msg(format!(
            "--nperseg {} must be at least 2",
            args.nperseg
        )));
    }
    if let Some(fs) = args.fs
        && !(fs.is_finite() && fs > 0.0)
    {
        return Err(bad_msg(format!(
            "--fs {fs} must be a positive number of Hz"
        )));
    }
    let text = std::fs::read_to_string(&args.data)
        .map_err(|e| bad_msg(format!("{}: {e}", args.data.display())))?;
    let data = parse_time_csv(&text, &args.data.display().to_string(), args.fs).map_err(bad)?;
    // The force and current columns are no accelerations: left out of the analysis, but with
    // `--plot` their PSDs get panels of their own (lbf²/Hz, A²/Hz), never a g²/Hz axis.
    let others: Vec<(String, Vec<f64>)> = if args.plot.is_some() {
        data.names
            .iter()
            .zip(&data.channels)
            .filter(|(n, _)| NON_ACCELERATION_COLUMNS.contains(&n.as_str()))
            .map(|(n, c)| (n.clone(), c.clone()))
            .collect()
    } else {
        vec![]
    };
    let (data, skipped) = accelerations_only(data, args.fs.is_some());
    if !skipped.is_empty() {
        crate::errln!(
            "note: not analysed (not accelerations in g): {}",
            skipped.join(", ")
        );
    }
    if data.names.is_empty() {
        return Err(bad_msg(format!(
            "{}: no acceleration channels to analyse",
            args.data.display()
        )));
    }
    let reference = match &args.reference {
        None => None,
        Some(r) => Some(
            data.channel_index(r)
                .or_else(|| r.strip_suffix("_g").and_then(|b| data.channel_index(b)))
                .ok_or_else(|| {
                    bad_msg(format!(
                        "--reference {r:?} is not a channel of {}; channels: {}",
                        args.data.display(),
                        data.names.join(", ")
                    ))
                })?,
        ),
    };
    if let Some(path) = &args.uff {
        if reference.is_none() {
            return Err(bad_msg(format!(
                "--uff {}: needs --reference CH (the input of the transfer functions)",
                path.display()
            )));
        }
        if data.names.len() < 2 {
            return Err(bad_msg(format!(
                "--uff {}: {} has no channel besides the reference",
                path.display(),
                args.data.display()
            )));
        }
        slipsim::io::frfuff::check_labels(data.names.iter().map(String::as_str))
            .map_err(|e| bad_msg(format!("--uff {}: {e}", path.display())))?;
    }
    if data.len() < args.nperseg {
        return Err(bad_msg(format!(
            "{}: {} samples are fewer than one segment (--nperseg {})",
            args.data.display(),
            data.len(),
            args.nperseg
        )));
    }
    let noverlap = (args.overlap * args.nperseg as f64).floor() as usize;
    let params = WelchParams {
        nperseg: args.nperseg,
        noverlap: Some(noverlap),
        window: args.window.into(),
        detrend: Detrend::Constant,
    };
    let mut welch = Welch::new(data.fs, &params).map_err(|e| bad_msg(e.to_string()))?;

    // 2. Compute.
    let analysis =
        analyze(&data, reference, &mut welch).map_err(|e| failed(miette::miette!("{e}")))?;
    let other_psd = others
        .iter()
        .map(|(n, x)| Ok((n.clone(), welch.psd(x)?)))
        .collect::<Result<Vec<_>, slipsim::dsp::DspError>>()
        .map_err(|e| failed(miette::miette!("{e}")))?;
    let json = serde_json::to_string(&analysis).map_err(|e| failed(miette::miette!("{e}")))?;
    let csv = match &args.csv {
        Some(_) => Some(
            spectra_table(&analysis)
                .encode(TableFormat::Csv)
                .map_err(failed)?,
        ),
        None => None,
    };
    let uff = match (&args.uff, reference) {
        (Some(_), Some(r)) => Some(uff_records(&analysis, &data.names[r]).map_err(failed)?),
        _ => None,
    };

    // 3. Write.
    if let (Some(path), Some(csv)) = (&args.csv, &csv) {
        write_atomic(path, csv).map_err(|e| failed(miette::miette!("{}: {e}", path.display())))?;
    }
    if let (Some(path), Some(records)) = (&args.uff, &uff) {
        slipsim::io::frfuff::write(path, records)
            .map_err(|e| failed(miette::miette!("writing {}: {e}", path.display())))?;
    }
    if let Some(dir) = &args.plot {
        write_plots(dir, &analysis, &other_psd).map_err(|e| failed(miette::miette!("{e}")))?;
    }
    let text = if args.json {
        json + "\n"
    } else {
        grms_table(&analysis, &welch, data.len())
    };
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        // A closed pipe (`| head`) is the reader's choice, not a failure.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(failed(miette::miette!("writing to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// Time columns, recognised by name when `--fs` is given (without it the first column is time,
/// its unit given by its name: [`slipsim::io::timecsv::time_column_scale`]).
pub const TIME_COLUMNS: [&str; 8] = [
    "t_s", "t", "time", "time_s", "t_ms", "time_ms", "t_us", "time_us",
];

/// Columns `slipsim simulate` writes that are not accelerations in g: the shaker force (lbf)
/// and the coil current (A).
pub const NON_ACCELERATION_COLUMNS: [&str; 2] = ["force_lbf", "current_a"];

/// `data` without its non-data columns ([`NON_ACCELERATION_COLUMNS`], and with `fs_given` a
/// leading column named as in [`TIME_COLUMNS`]), and the names of those left out. A `_g` unit
/// suffix (`8_g`, as `simulate` writes) is dropped from a channel's name, so the results are
/// keyed by the model's channel labels (`correlate` and `calibrate` match on them), unless two
/// columns would then share a name.
fn accelerations_only(data: TimeHistory, fs_given: bool) -> (TimeHistory, Vec<String>) {
    let mut kept = TimeHistory {
        fs: data.fs,
        names: Vec::new(),
        channels: Vec::new(),
    };
    let mut skipped = Vec::new();
    for (i, (name, ch)) in data.names.into_iter().zip(data.channels).enumerate() {
        let time = fs_given && i == 0 && TIME_COLUMNS.contains(&name.to_ascii_lowercase().as_str());
        if time || NON_ACCELERATION_COLUMNS.contains(&name.as_str()) {
            skipped.push(name);
        } else {
            kept.names.push(name);
            kept.channels.push(ch);
        }
    }
    let bare: Vec<&str> = kept
        .names
        .iter()
        .map(|n| n.strip_suffix("_g").filter(|b| !b.is_empty()).unwrap_or(n))
        .collect();
    let unique = bare.iter().enumerate().all(|(i, b)| !bare[..i].contains(b));
    if unique {
        kept.names = bare.into_iter().map(str::to_string).collect();
    }
    (kept, skipped)
}

fn analyze(
    data: &TimeHistory,
    reference: Option<usize>,
    welch: &mut Welch,
) -> Result<Analysis, slipsim::dsp::DspError> {
    let df = welch.df();
    let mut psd = Vec::new();
    let mut grms = Vec::new();
    for (name, x) in data.names.iter().zip(&data.channels) {
        let p = welch.psd(x)?;
        grms.push((name.clone(), (p.iter().sum::<f64>() * df).sqrt()));
        psd.push((name.clone(), p));
    }
    let (mut frf, mut coherence) = (Vec::new(), Vec::new());
    if let Some(r) = reference {
        let x = &data.channels[r];
        for (c, (name, y)) in data.names.iter().zip(&data.channels).enumerate() {
            if c == r {
                continue;
            }
            let t = TransferEstimate::estimate(welch, x, y)?;
            frf.push((
                name.clone(),
                Frf {
                    magnitude: t.h1_magnitude(),
                    phase_deg: t.h1_phase_deg(),
                    h1: t.h1,
                },
            ));
            coherence.push((name.clone(), t.coherence));
        }
    }
    Ok(Analysis {
        fs: data.fs,
        frequency_hz: welch.frequencies(),
        psd: ByChannel(psd),
        grms: ByChannel(grms),
        frf: ByChannel(frf),
        coherence: ByChannel(coherence),
    })
}

/// The H1 estimates of `a` against `reference` as UFF58 records (see
/// [`slipsim::io::frfuff::records`]), channels in file order, the 0 Hz line left out.
fn uff_records(
    a: &Analysis,
    reference: &str,
) -> Result<Vec<slipsim::io::uff58::Uff58>, slipsim::io::uff58::Uff58Error> {
    let first = a
        .frequency_hz
        .iter()
        .position(|&f| f > 0.0)
        .unwrap_or(a.frequency_hz.len());
    slipsim::io::frfuff::records(
        &a.frequency_hz[first..],
        reference,
        a.frf.0.iter().map(|(n, f)| (n, &f.h1[first..])),
    )
}

fn grms_table(a: &Analysis, welch: &Welch, len: usize) -> String {
    let width = a
        .grms
        .0
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(0)
        .max(7);
    let mut s = format!(
        "fs {} Hz, {} samples, {} lines of {} Hz, {} averages\n{:<width$}  Grms (g)\n",
        a.fs,
        len,
        welch.n_lines(),
        welch.df(),
        welch.n_segments(len),
        "channel"
    );
    for (name, g) in &a.grms.0 {
        s.push_str(&format!("{name:<width$}  {g:.6}\n"));
    }
    s
}

/// `--csv`: `frequency_hz`, every channel's PSD `psd_<ch>_g2hz`, then per channel other than
/// the reference `h1_magnitude_<ch>` (g/g), `h1_phase_<ch>_deg` and `coherence_<ch>`; numbers in
/// shortest round-trip form, blank where H1 is undefined (NaN: the reference's PSD is zero).
fn spectra_table(a: &Analysis) -> Table<'_> {
    fn real<'a>(name: String, unit: &str, v: &'a [f64]) -> Column<'a> {
        Column::real(name, unit, v, Number::Shortest)
    }
    let mut t = Table::new();
    t.push(real("frequency".into(), "hz", &a.frequency_hz));
    for (n, p) in &a.psd.0 {
        t.push(real(format!("psd_{n}"), "g2hz", p));
    }
    for ((n, f), (_, c)) in a.frf.0.iter().zip(&a.coherence.0) {
        t.push(real(format!("h1_magnitude_{n}"), "", &f.magnitude));
        t.push(real(format!("h1_phase_{n}"), "deg", &f.phase_deg));
        t.push(real(format!("coherence_{n}"), "", c));
    }
    t
}

/// The plots: PSDs (acceleration channels as small multiples of at most 8, then the force and
/// the coil current each in its own unit), and with a reference |H1| and coherence.
fn write_plots(
    dir: &Path,
    a: &Analysis,
    others: &[(String, Vec<f64>)],
) -> Result<(), slipsim::report::PlotError> {
    use slipsim::report::plot::{small_multiples, stacked_plot};
    let series = |m: &ByChannel<Vec<f64>>| -> Vec<Series> {
        m.0.iter()
            .map(|(n, y)| Series {
                label: format!("channel {n}"),
                x: a.frequency_hz.clone(),
                y: y.clone(),
            })
            .collect()
    };
    let freq = "Frequency (Hz)".to_string();
    let log = |title: &str, y_label: &str| PlotSpec {
        title: title.into(),
        x_label: freq.clone(),
        y_label: y_label.into(),
        log_x: true,
        log_y: true,
        size: (1000, 520),
        ..Default::default()
    };
    let mut psd = small_multiples(&log("Acceleration PSD", "PSD (g²/Hz)"), series(&a.psd));
    for (name, y) in others {
        let (title, unit, label) = match name.as_str() {
            "force_lbf" => ("Shaker force PSD", "PSD (lbf²/Hz)", "shaker force (lbf)"),
            _ => ("Coil current PSD", "PSD (A²/Hz)", "coil current (A)"),
        };
        psd.push((
            log(title, unit),
            vec![Series {
                label: label.into(),
                x: a.frequency_hz.clone(),
                y: y.clone(),
            }],
        ));
    }
    let mut plots = vec![("psd", psd)];
    if !a.frf.0.is_empty() {
        let mags = a
            .frf
            .0
            .iter()
            .map(|(n, f)| Series {
                label: format!("channel {n}"),
                x: a.frequency_hz.clone(),
                y: f.magnitude.clone(),
            })
            .collect();
        plots.push((
            "frf",
            small_multiples(
                &log("Transfer function |H1| to the reference", "|H1| (g/g)"),
                mags,
            ),
        ));
        plots.push((
            "coherence",
            small_multiples(
                &PlotSpec {
                    y_range: Some((0.0, 1.05)),
                    log_y: false,
                    ..log("Coherence with the reference", "Coherence γ² (–)")
                },
                series(&a.coherence),
            ),
        ));
    }
    for (name, panels) in &plots {
        for ext in ["svg", "png"] {
            stacked_plot(&dir.join(format!("{name}.{ext}")), panels)?;
        }
    }
    Ok(())
}
