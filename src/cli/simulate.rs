//! `slipsim simulate`: time-domain simulation of the assembly under a drive.
//!
//! The drive is the controller's output in volts into the amplifier on the physical shaker (the
//! default, `[shaker] drive = "voltage"`), or the driven-node (armature) acceleration in g on the
//! ideal one (`--shaker ideal`): either a CSV file (`--drive`, two columns: time in s and the
//! drive in V or g; an optional header line), uniformly sampled, or band-limited white noise
//! (`--white LO:HI --level RMS`, seeded: equal lines at k / T over the record T, phases from the
//! seed, so the same continuous drive at every `--fs`, scaled to the exact rms; `--level` in V,
//! default 0.1 V, or in g on the ideal shaker, default 1 g). The plant runs at
//! [`SIMULATE_OVERSAMPLE`] × fs (the white drive evaluated exactly there, its lines raised by
//! the inverse of the first-order hold's droop; a drive file held through its samples) and its
//! outputs pass an 8th-order Butterworth anti-alias low-pass (causal, as an analyzer's) before
//! every second sample is kept. Writes `DIR/time.csv` (time in s, then one column per channel in
//! g, then the shaker force in lbf, and on the physical shaker the coil current in A) and
//! `DIR/summary.json`. All input is validated before anything is computed or written.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use super::common::{JointArg, ModelArgs, SIMULATE_OVERSAMPLE, ShakerArgs, to_json};
use super::error::{CliResult, bad_msg, failed_msg};
use slipsim::dsp::reduce::rms;
use slipsim::io::table::{Column, Number, Table, TableFormat};
use slipsim::sim::{
    IntegratorKind, JointKind, Plant, SimOptions, SimOutput, StepStats, assembly_plant,
    default_gap_for,
};
use slipsim::units::{Dimension, G, LBF, parse_quantity, parse_with_unit};

/// Arguments of `slipsim simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    #[command(flatten)]
    /// Physical or ideal shaker.
    pub shaker: ShakerArgs,
    /// Drive CSV: time, drive (V on the physical shaker, armature acceleration in g on the
    /// ideal one); uniform time steps. A header names the time column `t` or `time` (seconds)
    /// or with its unit as a suffix (`t_s`, `time_ms`, `t_us`); without a header the time is in
    /// seconds. The drive is the second column unless `--drive-column` names another.
    #[arg(long, value_name = "DRIVE.csv", conflicts_with = "white")]
    pub drive: Option<PathBuf>,
    /// The drive file's column to use as the drive, by its header name (e.g. `A_g` to replay a
    /// `simulate` output's armature acceleration on the ideal shaker). Default: the second
    /// column.
    #[arg(long, value_name = "NAME", requires = "drive")]
    pub drive_column: Option<String>,
    /// Band-limited white-noise drive, LO:HI in Hz (the default, 10:2000).
    #[arg(long, value_name = "LO:HI")]
    pub white: Option<String>,
    /// RMS of the white-noise drive: volts on the physical shaker (default `0.1V`), an
    /// acceleration on the ideal one (default `1g`); the unit is required (`0.1V`, `1g`,
    /// `9.8m/s^2`).
    #[arg(long, value_name = "RMS")]
    pub level: Option<String>,
    /// Duration with its unit, e.g. `5s`, `500ms` (white noise: default 5 s; drive file: default
    /// its length).
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,
    /// Sample rate of drive and output, Hz (white noise: default 8192; drive file: its own).
    #[arg(long, value_name = "HZ")]
    pub fs: Option<String>,
    /// Integrator (default: exact; piecewise exact with a slide-and-bang joint).
    #[arg(long, value_enum)]
    pub integrator: Option<super::common::IntegratorArg>,
    /// Pin-joint law.
    #[arg(long, value_enum, default_value = "linear")]
    pub joint: JointArg,
    /// Slide-and-bang slip half-width, e.g. `1e-8` (m) or `0.0004in` (default: half the peak
    /// joint deflection of the linear model under this drive).
    #[arg(long, value_name = "M")]
    pub gap: Option<String>,
    /// Relative tolerance of dp54/rk4.
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Seed of the white-noise drive.
    #[arg(long, default_value_t = slipsim::dsp::DEFAULT_SEED)]
    pub seed: u64,
    /// Output directory.
    #[arg(long, default_value = "slipsim-simulate", value_name = "DIR")]
    pub out: PathBuf,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// Run even when the estimated memory is beyond the ceiling (4 GiB; see the README's
    /// "Bounds"). Without it such a simulation is refused (exit 2) before it starts.
    #[arg(long)]
    pub allow_large: bool,
}

#[derive(Clone, Serialize)]
pub(super) struct JointJson {
    pub(super) kind: JointArg,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) gap_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) gap_source: Option<&'static str>,
}

#[derive(Serialize)]
pub(super) struct DriveJson {
    source: String,
    kind: slipsim::model::DriveKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    band_hz: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rms_g: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rms_v: Option<f64>,
    /// The white drive's rms in SI (V or m/s²), to evaluate it again at the plant's rate.
    #[serde(skip)]
    level_si: Option<f64>,
}

#[derive(Serialize)]
struct SummaryJson {
    model: String,
    integrator: IntegratorKind,
    joint: JointJson,
    drive: DriveJson,
    fs_hz: f64,
    /// The plant's rate, Hz ([`SIMULATE_OVERSAMPLE`] × fs).
    plant_fs_hz: f64,
    samples: usize,
    simulated_s: f64,
    wall_s: f64,
    realtime_factor: f64,
    steps: StepStats,
    rms_g: std::collections::BTreeMap<String, f64>,
    force_rms_lbf: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    coil_current_rms_a: Option<f64>,
}

/// Read a drive CSV: (fs, samples in SI: the drive column times `scale`), `what` naming the
/// column for messages. The drive column is the one the header calls `column`, or the second.
fn read_drive(
    path: &std::path::Path,
    scale: f64,
    what: &str,
    column: Option<&str>,
) -> Result<(f64, Vec<f64>), super::error::CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_msg(format!("cannot read {}: {e}", path.display())))?;
    let mut t = Vec::new();
    let mut a = Vec::new();
    let mut col = 1;
    let mut header_seen = false;
    // Seconds per unit of the time column, from the header's name for it.
    let mut tscale = 1.0;
    let time_unit = |cols: &[&str]| -> Result<f64, super::error::CliError> {
        let name = cols.first().copied().unwrap_or("");
        slipsim::io::timecsv::time_column_scale(name).ok_or_else(|| {
            bad_msg(format!(
                "--drive {}: the first column {name:?} is the time, but its name gives no unit: \
                 call it t or time (seconds), or end it in _s, _ms or _us (e.g. time_ms)",
                path.display()
            ))
        })
    };
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line
            .split([',', ';', '\t', ' '])
            .filter(|c| !c.is_empty())
            .collect();
        if let (Some(name), false) = (column, header_seen) {
            header_seen = true;
            tscale = time_unit(&cols)?;
            col = cols.iter().position(|c| c == &name).ok_or_else(|| {
                bad_msg(format!(
                    "--drive-column {name:?}: not in the header of {} ({})",
                    path.display(),
                    cols.join(", ")
                ))
            })?;
            if col == 0 {
                return Err(bad_msg(format!(
                    "--drive-column {name:?}: the first column of {} is time",
                    path.display()
                )));
            }
            continue;
        }
        let parsed: Option<(f64, f64)> = match (cols.first(), cols.get(col)) {
            (Some(x), Some(y)) => x.parse::<f64>().ok().zip(y.parse::<f64>().ok()),
            _ => None,
        };
        let Some((ti, ai)) = parsed else {
            if t.is_empty() && ln == 0 && column.is_none() {
                tscale = time_unit(&cols)?;
                continue; // header
            }
            return Err(bad_msg(format!(
                "{}:{}: expected two numbers (time s, {what}), got `{line}`",
                path.display(),
                ln + 1
            )));
        };
        if !ti.is_finite() || !ai.is_finite() {
            return Err(bad_msg(format!(
                "{}:{}: non-finite value in `{line}`",
                path.display(),
                ln + 1
            )));
        }
        t.push(if tscale == 1.0 { ti } else { ti * tscale });
        a.push(ai * scale);
    }
    if t.len() < 2 {
        return Err(bad_msg(format!(
            "{}: need at least two samples",
            path.display()
        )));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err(bad_msg(format!("{}: time must increase", path.display())));
    }
    for i in 1..t.len() {
        let d = t[i] - t[i - 1];
        if (d - dt).abs() > 1e-6 * dt + 1e-12 * t[i].abs() {
            return Err(bad_msg(format!(
                "{}: non-uniform time step between samples {} and {} (t = {} → {} s; the mean step is {dt} s): \
                 gaps or jitter are not allowed",
                path.display(),
                i - 1,
                i,
                t[i - 1],
                t[i]
            )));
        }
    }
    Ok((1.0 / dt, a))
}

/// Samples per Welch segment of [`drive_frf_of`] at `fs`: about half a second (2 Hz lines at the
/// default 8192 Hz).
fn drive_frf_segment(fs: f64) -> usize {
    ((fs / 2.0).round() as usize).next_power_of_two().max(256)
}

/// The first-order hold through the knots `drive` (at fs), sampled at r·fs: knot k at index
/// r·k, `(len − 1)·r + 1` samples (the same continuous drive the plant sees at fs).
fn hold_knots(drive: &[f64], r: usize) -> Vec<f64> {
    let mut d = Vec::with_capacity(r * drive.len());
    d.extend(drive.first());
    for w in drive.windows(2) {
        for j in 1..=r {
            d.push(w[0] + (w[1] - w[0]) * j as f64 / r as f64);
        }
    }
    d
}

/// The drive of `simulate`'s plant at r·fs: a white drive evaluated exactly there, each line
/// raised by the inverse of the hold's droop sinc²(f / r·fs) so that the held drive's in-band
/// part is the drive itself (its images near r·fs are left to the anti-alias filter); a drive
/// file held linearly through its samples (the continuous drive the file describes).
fn plant_drive(drive: &[f64], j: &DriveJson, fs: f64, r: usize) -> Vec<f64> {
    if let (Some([lo, hi]), Some(seed), Some(level)) = (j.band_hz, j.seed, j.level_si) {
        let fs_p = fs * r as f64;
        let held = slipsim::sim::drive::white_lines(drive.len(), fs, lo, hi, level, seed, r, |f| {
            1.0 / slipsim::sim::foh_gain(f, fs_p)
        });
        if let Some(d) = held {
            return d;
        }
    }
    hold_knots(drive, r)
}

/// Corner of `simulate`'s anti-alias filter (8th-order Butterworth at the plant rate): flat over
/// the drive's band (at least 1.2 × its top), else 0.4 fs; below the plant's Nyquist frequency.
fn simulate_aa_corner(band: Option<[f64; 2]>, fs: f64) -> f64 {
    let corner = band.map_or(0.4 * fs, |[_, hi]| (0.4 * fs).max(1.2 * hi));
    corner.min(0.45 * fs * SIMULATE_OVERSAMPLE as f64)
}

/// Oversampling of the measurement run of [`drive_frf_of`].
const FRF_OVERSAMPLE: usize = 4;

/// How [`drive_frf_of`] gets its measurement plant at the oversampled options: the plant and
/// its output buffers, every channel in `accel`.
type MakePlant<'a> =
    dyn Fn(&SimOptions) -> Result<(Box<dyn Plant>, SimOutput), slipsim::sim::SimError> + 'a;

/// Every channel's H1 per unit drive (`drive_frf.csv` and `.uff` texts, the format `slipsim
/// modalfit` reads), measured as an analyzer with anti-alias filters would.
///
/// A plant at `fs` alone would fold the response to the first-order hold's images near fs − f
/// onto f (at the default 8,192 Hz, −10.6 dB on C/D at 1,978 Hz from their 6,263 Hz mode).
/// The FRFs come from a second run of the plant
/// (`opts` at 4 × fs) on the same continuous drive (the hold through `drive`, its knots kept),
/// whose outputs and drive pass the same 8th-order Butterworth low-pass (1.2 × the band's top,
/// at most 0.45 fs) before decimation to fs. H1 over Welch segments of [`drive_frf_segment`]
/// samples (Hann, 50 % overlap), on the lines of the white drive's `band` less two at each
/// edge (the window's main lobe reaches lines the drive leaves empty), or for a drive file
/// where S_uu is above 1e-3 of its largest (0 Hz left out); the hold's sinc²(f/4fs) divided out
/// except on prescribed nodes (ideal shaker), which read the drive itself. `None` when the
/// record is shorter than two segments or the drive has no power.
///
/// `make` builds the plant (lumped or hybrid); `channels` = (label, whether it responds to the
/// hold: false only for a prescribed node), in the plant's `accel` order; `labels` names the
/// drive's reference and the driven channels in the files ([`super::common::drive_frf_files`]).
fn drive_frf_of(
    make: &MakePlant<'_>,
    channels: &[(String, bool)],
    labels: &slipsim::model::Model,
    opts: &SimOptions,
    drive: &[f64],
    band: Option<[f64; 2]>,
) -> Result<Option<(String, Vec<u8>)>, super::error::CliError> {
    let fs = opts.fs;
    let nseg = drive_frf_segment(fs);
    if drive.len() < 2 * nseg {
        return Ok(None);
    }
    let r = FRF_OVERSAMPLE;
    let o = SimOptions {
        fs: fs * r as f64,
        ..opts.clone()
    };
    let (mut pl, mut out) = make(&o).map_err(sim_err)?;
    let mut d = hold_knots(drive, r);
    for block in d.chunks(4096) {
        check_stop(pl.time(), d.len() as f64 / o.fs)?;
        pl.advance(block, &mut out).map_err(sim_err)?;
    }
    let corner = band.map_or(0.4 * fs, |[_, hi]| (1.2 * hi).min(0.45 * fs));
    let aa = slipsim::dsp::butter(8, slipsim::dsp::BandType::Lowpass(corner), o.fs)
        .map_err(failed_msg)?;
    slipsim::dsp::SosFilter::new(&aa).process_in_place(&mut d);
    let mut views: Vec<&mut [f64]> = out.accel.iter_mut().map(|x| &mut x[..]).collect();
    slipsim::dsp::SosBank::new(&aa, views.len()).process_in_place(&mut views);
    let dec = |x: &[f64]| -> Vec<f64> { x.iter().step_by(r).copied().collect() };
    let drive_dec = dec(&d);
    let acc: Vec<Vec<f64>> = out.accel.iter().map(|x| dec(x)).collect();
    let mut w = slipsim::dsp::Welch::new(
        fs,
        &slipsim::dsp::WelchParams {
            nperseg: nseg,
            noverlap: Some(nseg / 2),
            ..slipsim::dsp::WelchParams::default()
        },
    )
    .map_err(failed_msg)?;
    let outs: Vec<&[f64]> = acc.iter().map(Vec::as_slice).collect();
    let ests = slipsim::dsp::TransferEstimate::estimate_many(&mut w, &drive_dec, &outs)
        .map_err(failed_msg)?;
    let Some(first) = ests.first() else {
        return Ok(None);
    };
    let sxx = &first.spectra.sxx;
    let top = sxx.iter().skip(1).copied().fold(0.0_f64, f64::max);
    let f = &first.frequency_hz;
    let df = fs / nseg as f64;
    let lines: Vec<usize> = (1..sxx.len())
        .filter(|&k| match band {
            Some([lo, hi]) => f[k] >= lo + 2.0 * df && f[k] <= hi - 2.0 * df,
            None => top > 0.0 && sxx[k] > 1e-3 * top,
        })
        .collect();
    if lines.is_empty() {
        return Ok(None);
    }
    let freqs: Vec<f64> = lines.iter().map(|&k| f[k]).collect();
    let frfs = channels
        .iter()
        .zip(&ests)
        .map(|((name, held), e)| {
            let held = *held;
            let h = lines
                .iter()
                .map(|&k| {
                    let g = if held {
                        slipsim::sim::foh_gain(f[k], o.fs)
                    } else {
                        1.0
                    };
                    let z = e.h1[k] / g;
                    faer::c64::new(z.re, z.im)
                })
                .collect();
            (name.clone(), h)
        })
        .collect();
    let (csv, uff) = super::common::drive_frf_files(
        labels,
        super::common::drive_reference(opts.drive),
        &freqs,
        frfs,
    )?;
    Ok(Some((csv, uff)))
}

/// Ctrl-C ([`slipsim::control::stop`]) at `t` s of `total`: exit 130, nothing written.
fn check_stop(t: f64, total: f64) -> Result<(), super::error::CliError> {
    if slipsim::control::stop::requested() {
        return Err(super::error::CliError::Interrupted(miette::miette!(
            "interrupted (exit code 130) at t = {t:.3} s of {total:.3} s; nothing written"
        )));
    }
    Ok(())
}

/// A failure of the plant: numerical (exit 4) or not (exit 1), by its kind; a combination the
/// plant does not take is a refusal of the input (exit 2).
fn sim_err(e: slipsim::sim::SimError) -> super::error::CliError {
    if matches!(e, slipsim::sim::SimError::Unsupported(_)) {
        return bad_msg(e);
    }
    let numerical = e.is_numerical();
    super::error::computed(e, numerical)
}

/// The drive of `simulate` in SI (volts, or m/s² on the ideal shaker) with its sample rate and
/// its description: the drive file, or the seeded white noise at `--fs` (default `default_fs`).
/// The simulation of `channels` channels is held to the bounds ([`super::bounds`]) before the
/// drive is made.
pub(super) fn drive_of(
    args: &SimulateArgs,
    kind: slipsim::model::DriveKind,
    default_fs: f64,
    channels: usize,
) -> Result<(f64, Vec<f64>, DriveJson), super::error::CliError> {
    let fs_flag = args
        .fs
        .as_deref()
        .map(|s| parse_quantity(s, Dimension::Frequency).map_err(|e| bad_msg(format!("--fs: {e}"))))
        .transpose()?;
    if let Some(fs) = fs_flag
        && fs <= 0.0
    {
        return Err(bad_msg(format!("--fs {fs}: must be positive")));
    }
    let duration = args
        .duration
        .as_deref()
        .map(|s| {
            parse_with_unit(s, Dimension::Time).map_err(|e| bad_msg(format!("--duration {s}: {e}")))
        })
        .transpose()?;
    if let Some(d) = duration
        && d <= 0.0
    {
        return Err(bad_msg(format!("--duration {d} s: must be positive")));
    }
    let volts = kind == slipsim::model::DriveKind::Voltage;
    let (scale, what) = if volts {
        (1.0, "drive V")
    } else {
        (G, "acceleration g")
    };
    let in_unit = |a: f64| {
        if volts {
            (None, Some(a))
        } else {
            (Some(a / G), None)
        }
    };
    let (fs, drive_si, drive_json) = if let Some(path) = &args.drive {
        let (fs_file, mut a) = read_drive(path, scale, what, args.drive_column.as_deref())?;
        if let Some(fs) = fs_flag
            && (fs - fs_file).abs() > 1e-6 * fs_file
        {
            return Err(bad_msg(format!(
                "--fs {fs} Hz disagrees with the drive file's {fs_file} Hz"
            )));
        }
        if let Some(d) = duration {
            let n = (d * fs_file).round() as usize;
            if n > a.len() {
                return Err(bad_msg(format!(
                    "--duration {d} s is longer than the drive file ({} s)",
                    a.len() as f64 / fs_file
                )));
            }
            a.truncate(n.max(1));
        }
        super::bounds::check_simulate(a.len() as f64, fs_file, channels, args.allow_large)?;
        let (rms_g, rms_v) = in_unit(rms(&a));
        let j = DriveJson {
            source: path.display().to_string(),
            kind,
            band_hz: None,
            seed: None,
            rms_g,
            rms_v,
            level_si: None,
        };
        (fs_file, a, j)
    } else {
        let (lo, hi) =
            super::common::parse_lo_hi("--white", args.white.as_deref().unwrap_or("10:2000"))?;
        let level = match (&args.level, volts) {
            (None, true) => 0.1,
            (None, false) => G,
            (Some(l), false) => parse_with_unit(l, Dimension::Acceleration)
                .map_err(|e| bad_msg(format!("--level {l}: {e}")))?,
            (Some(l), true) => parse_with_unit(l, Dimension::Voltage).map_err(|e| {
                if parse_with_unit(l, Dimension::Acceleration).is_ok() {
                    bad_msg(format!(
                        "--level {l}: the physical shaker is driven in volts (e.g. --level 0.1V); an acceleration level needs --shaker ideal"
                    ))
                } else {
                    bad_msg(format!("--level {l}: {e}"))
                }
            })?,
        };
        if level <= 0.0 {
            return Err(bad_msg(format!("--level {level}: must be positive")));
        }
        // Outside physical sense (issue #22 item 4): a controller's output is ±10 V, shakers
        // reach some hundred g; 1,000 V rms or 10,000 g rms is a slip of the unit.
        let (ceiling, unit) = if volts { (1e3, "V") } else { (1e4 * G, "g") };
        if level > ceiling {
            let shown = if volts { level } else { level / G };
            return Err(bad_msg(format!(
                "--level {}: {shown:.4e} {unit} rms is outside physical sense (at most {:.0} {unit} rms)",
                args.level.as_deref().unwrap_or_default(),
                if volts { ceiling } else { ceiling / G }
            )));
        }
        let fs = fs_flag.unwrap_or(default_fs);
        if fs < 2.0 * hi {
            return Err(bad_msg(format!(
                "--fs {fs} Hz is below twice the drive band's upper edge ({hi} Hz)"
            )));
        }
        let samples = (duration.unwrap_or(5.0) * fs).round();
        super::bounds::check_simulate(samples, fs, channels, args.allow_large)?;
        let n = samples as usize;
        if n < 2 {
            return Err(bad_msg("--duration: shorter than two samples"));
        }
        // Lines at k / T (T = n / fs, the record), phases from the seed: the same continuous
        // drive at every fs ([`slipsim::sim::drive::white_lines`]), sampled here at fs.
        let a = slipsim::sim::drive::white_lines(n, fs, lo, hi, level, args.seed, 1, |_| 1.0)
            .ok_or_else(|| {
                bad_msg(format!(
                    "--white {lo}:{hi}: no frequency line of the drive (spacing 1/duration, \
                     below fs/2) falls in the band"
                ))
            })?;
        let (rms_g, rms_v) = in_unit(level);
        let j = DriveJson {
            source: "white".into(),
            kind,
            band_hz: Some([lo, hi]),
            seed: Some(args.seed),
            rms_g,
            rms_v,
            level_si: Some(level),
        };
        (fs, a, j)
    };
    Ok((fs, drive_si, drive_json))
}

/// Run `slipsim simulate`.
pub fn run(args: &SimulateArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    super::common::check_output_dir(&args.out, "--out", args.force)?;
    let asm = args.model.assembly()?;
    // 1. Validate everything.
    if !(args.rtol > 0.0 && args.rtol < 1.0) {
        return Err(bad_msg(format!("--rtol {}: must be in (0, 1)", args.rtol)));
    }
    let gap = args
        .gap
        .as_deref()
        .map(|s| parse_quantity(s, Dimension::Length).map_err(|e| bad_msg(format!("--gap: {e}"))))
        .transpose()?;
    if let Some(g) = gap {
        if g < 0.0 {
            return Err(bad_msg(format!("--gap {g} m: must be ≥ 0")));
        }
        if args.joint != JointArg::SlideBang {
            return Err(bad_msg("--gap needs --joint slide-bang"));
        }
    }
    let slide_bang = args.joint == JointArg::SlideBang;
    let kind = args.shaker.supported_drive(&asm, slide_bang)?;
    let channels = asm.channel_names();
    let (fs, drive_si, drive_json) = drive_of(args, kind, asm.default_sim_fs(), channels.len())?;
    let model = asm.lumped();
    if slide_bang && model.pin_joint.is_empty() {
        return Err(bad_msg(
            "--joint slide-bang: the file defines no [pin_joint] group",
        ));
    }
    super::common::reduce(&asm)?;

    // 2. Compute.
    let (gap_m, gap_source) = match (args.joint, gap) {
        (JointArg::Linear, _) => (None, None),
        (JointArg::SlideBang, Some(g)) => (Some(g), Some("--gap")),
        (JointArg::SlideBang, None) => (
            Some(default_gap_for(model, kind, fs, &drive_si).map_err(failed_msg)?),
            Some("half the peak joint deflection of the linear model under this drive"),
        ),
    };
    let opts = SimOptions {
        fs,
        integrator: args.integrator.map(Into::into).unwrap_or_default(),
        rtol: args.rtol,
        joint: match gap_m {
            None => JointKind::Linear,
            Some(g) => JointKind::SlideBang { gap_m: Some(g) },
        },
        drive: kind,
        ..SimOptions::default()
    };
    // On the ideal shaker a channel on a driven node reads the drive itself; on the physical
    // drive path every channel responds to the hold.
    let prescribed = kind == slipsim::model::DriveKind::Acceleration;
    let all: Vec<usize> = (0..channels.len()).collect();
    let make = |o: &SimOptions| assembly_plant(&asm, o, &all).map(|(p, out, _)| (p, out));
    let job = Job {
        title: asm.title(),
        channels: channels
            .into_iter()
            .enumerate()
            .map(|(i, name)| (name, !(prescribed && asm.channel_reads_driven(i))))
            .collect(),
        labels: model,
        make: &make,
        joint: JointJson {
            kind: args.joint,
            gap_m,
            gap_source,
        },
    };
    execute(args, &job, &opts, drive_si, drive_json)
}

/// What [`execute`] simulates and writes: a lumped model or the hybrid.
struct Job<'a> {
    /// The model's title.
    pub title: &'a str,
    /// The channels in the plant's `accel` order: label and whether it responds to the hold
    /// (see [`drive_frf_of`]).
    pub channels: Vec<(String, bool)>,
    /// The lumped model for the files' labels and the coil's force constant.
    pub labels: &'a slipsim::model::Model,
    /// The plant and its output buffers at given options.
    pub make: &'a MakePlant<'a>,
    /// The joint, for the summary.
    pub joint: JointJson,
}

/// Steps 2 and 3 of `simulate`: run `job`'s plant on `drive_si` at `opts` (validated), then
/// write `time.csv`, `summary.json` and the drive-referenced FRFs.
fn execute(
    args: &SimulateArgs,
    job: &Job<'_>,
    opts: &SimOptions,
    drive_si: Vec<f64>,
    drive_json: DriveJson,
) -> CliResult {
    let fs = opts.fs;
    let volts = opts.drive == slipsim::model::DriveKind::Voltage;
    // The plant at r·fs on the drive there; its outputs anti-alias filtered, then every r-th
    // sample kept (issue 22 item 10: at fs alone the hold's images fold onto the band).
    let r = SIMULATE_OVERSAMPLE;
    let o = SimOptions {
        fs: fs * r as f64,
        ..opts.clone()
    };
    let (mut p, mut out): (Box<dyn Plant>, SimOutput) = (job.make)(&o).map_err(sim_err)?;
    let n = drive_si.len();
    let held = plant_drive(&drive_si, &drive_json, fs, r);
    let pb = if std::io::stderr().is_terminal() && n > 8 * 8192 {
        let pb = indicatif::ProgressBar::new(held.len() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} simulating {bar:40} {percent:>3}% {elapsed_precise} eta {eta}",
            )
            .expect("valid template"),
        );
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let t0 = Instant::now();
    for block in held.chunks(4096 * r) {
        if slipsim::control::stop::requested() {
            pb.finish_and_clear();
        }
        check_stop(p.time(), n as f64 / fs)?;
        p.advance(block, &mut out).map_err(sim_err)?;
        pb.inc(block.len() as u64);
    }
    drop(held);
    let corner = simulate_aa_corner(drive_json.band_hz, fs);
    let aa = slipsim::dsp::butter(8, slipsim::dsp::BandType::Lowpass(corner), o.fs)
        .map_err(failed_msg)?;
    {
        let mut views: Vec<&mut [f64]> = out.accel.iter_mut().map(|x| &mut x[..]).collect();
        views.push(&mut out.force[..]);
        slipsim::dsp::SosBank::new(&aa, views.len()).process_in_place(&mut views);
    }
    let decimate = |x: &mut Vec<f64>| {
        *x = x.iter().step_by(r).copied().take(n).collect();
    };
    out.accel.iter_mut().for_each(decimate);
    decimate(&mut out.force);
    // A prescribed node's acceleration is the drive itself (ideal shaker).
    for (a, (_, responds)) in out.accel.iter_mut().zip(&job.channels) {
        if !responds {
            a.clone_from(&drive_si);
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let simulated = n as f64 / fs;

    let shaker = &job.labels.shaker;
    let summary = SummaryJson {
        model: job.title.to_string(),
        integrator: opts.integrator,
        joint: job.joint.clone(),
        drive: drive_json,
        fs_hz: fs,
        plant_fs_hz: o.fs,
        samples: n,
        simulated_s: simulated,
        wall_s: wall,
        realtime_factor: simulated / wall.max(1e-12),
        steps: p.stats(),
        rms_g: job
            .channels
            .iter()
            .zip(&out.accel)
            .map(|((name, _), a)| (name.clone(), rms(a) / G))
            .collect(),
        force_rms_lbf: rms(&out.force) / LBF,
        coil_current_rms_a: volts.then(|| shaker.coil_current_of(rms(&out.force))),
    };
    let frf = drive_frf_of(
        job.make,
        &job.channels,
        job.labels,
        opts,
        &drive_si,
        summary.drive.band_hz,
    )?;
    let json = to_json(&summary)?;
    // 3. Write: time.csv in the display units (the outputs scaled in place, after the summary
    // took their rms in SI).
    let current: Option<Vec<f64>> = volts.then(|| {
        out.force
            .iter()
            .map(|&f| shaker.coil_current_of(f))
            .collect()
    });
    out.accel.iter_mut().flatten().for_each(|a| *a /= G);
    out.force.iter_mut().for_each(|f| *f /= LBF);
    let mut table = Table::new();
    // Shortest round-trip form: `analyze` and `--drive` read back the exact times.
    table.push(Column::real(
        "t",
        "s",
        (0..n).map(|k| k as f64 / fs).collect::<Vec<f64>>(),
        Number::Shortest,
    ));
    for ((name, _), a) in job.channels.iter().zip(&out.accel) {
        table.push(Column::real(name.as_str(), "g", &a[..], Number::Exp(6)));
    }
    table.push(Column::real("force", "lbf", &out.force[..], Number::Exp(6)));
    if let Some(i) = current {
        table.push(Column::real("current", "a", i, Number::Exp(6)));
    }
    let csv = table
        .encode(TableFormat::Csv)
        .map_err(super::error::failed)?;
    drop(table);
    slipsim::io::write_atomic(&args.out.join("time.csv"), &csv)
        .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
    slipsim::io::write_atomic(&args.out.join("summary.json"), json.as_bytes())
        .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
    if let Some((csv, uff)) = frf {
        slipsim::io::write_atomic(&args.out.join("drive_frf.csv"), csv.as_bytes())
            .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
        slipsim::io::write_atomic(&args.out.join("drive_frf.uff"), &uff)
            .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
    }
    crate::errln!(
        "simulated {simulated:.3} s in {wall:.3} s ({:.0}× real time) → {}",
        simulated / wall.max(1e-12),
        args.out.display()
    );
    Ok(())
}
