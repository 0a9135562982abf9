//! Bounds on long work (issue #22 item 4): before `simulate`, `run`, `study` and `frf` start
//! computing, estimate what they will hold in memory (and for `run`, how many loops and how
//! much test time) and refuse beyond a ceiling with exit 2, the estimate and the flag that
//! lifts it (`--allow-large`), unless it is given.
//!
//! Conventions: estimates are in bytes (reported in GiB) and counted from the buffers the
//! command keeps to its end: samples × channels × 8 bytes for the f64 records, about 14 bytes
//! per value of CSV text; they are lower bounds of the peak, not its measure. Ceilings:
//! - [`MEMORY_CEILING_BYTES`], 4 GiB: a sixth of the 24 GiB machine the project's work is
//!   sized for, which several jobs share; a command past it would also write files of the
//!   same order (`time.csv`, `spectra.csv`).
//! - [`TEST_TIME_CEILING_S`], 24 h of full-level test time for `run`: a random test runs
//!   minutes to an hour per axis; a day covers every real schedule, and a longer `--duration`
//!   is a typo (`1e300s` would otherwise never return).
//! - [`FRF_MAX_LINES`], 10⁶ frequency lines, and [`FRF_MAX_HZ`], 100 kHz for `frf`: the lumped
//!   model's highest mode is 21.4 kHz on the default, analyzers stop at 20–50 kHz, and above
//!   ≈ 50 kHz the control channel's response falls below round-off against the drive (the
//!   default's stops at 51.5 kHz: a numerical failure, exit 4).

use super::error::{CliError, bad_msg};
use slipsim::math;

/// Memory ceiling, bytes (4 GiB).
pub const MEMORY_CEILING_BYTES: f64 = 4.0 * GIB;

/// Test-time ceiling of `run` at full level, s (24 h).
pub const TEST_TIME_CEILING_S: f64 = 24.0 * 3600.0;

/// Most frequency lines of `frf` without `--allow-large`.
pub const FRF_MAX_LINES: f64 = 1e6;

/// Highest frequency of `frf`'s band without `--allow-large`, Hz.
pub const FRF_MAX_HZ: f64 = 1e5;

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// Bytes of CSV text per value written (`-1.234567e-3,`).
const CSV_BYTES_PER_VALUE: f64 = 14.0;

/// The flag that lifts the ceilings.
pub const FLAG: &str = "--allow-large";

/// `x` as written by a person: plain in 10⁻³…10⁶, else in e-notation.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:.3e}")
    }
}

fn refuse(what: &str, estimate: String, ceiling: String) -> CliError {
    bad_msg(format!(
        "{what}: {estimate}, beyond the ceiling of {ceiling}; pass {FLAG} to run it anyway"
    ))
}

/// Refuse `bytes` of memory beyond [`MEMORY_CEILING_BYTES`] for `what` (the flags that set
/// the size, for the message), unless `allow`.
pub fn check_memory(what: &str, bytes: f64, allow: bool) -> Result<(), CliError> {
    if allow || bytes <= MEMORY_CEILING_BYTES {
        return Ok(());
    }
    Err(refuse(
        what,
        format!("an estimated {:.3e} GiB of memory", bytes / GIB),
        format!("{} GiB", MEMORY_CEILING_BYTES / GIB),
    ))
}

/// The memory `simulate` holds for `samples` output samples at `fs` Hz of `channels` channels:
/// the drive, the outputs (each channel, the force), the CSV text, the drive-referenced FRF's
/// second run at 4× the rate (drive and outputs, then decimated copies) and the white drive's
/// synthesis frame (≈ fs samples, real and complex buffers).
pub fn simulate_bytes(samples: f64, fs: f64, channels: usize) -> f64 {
    let c = channels as f64;
    let r = super::common::SIMULATE_OVERSAMPLE as f64;
    let per_sample = 8.0 // drive
        + r * 8.0 // the drive held at the plant's rate r·fs
        + r * 8.0 * (c + 1.0) // outputs at r·fs, before decimation
        + CSV_BYTES_PER_VALUE * (c + 3.0) // time.csv
        + 4.0 * 8.0 * (c + 2.0) // the 4× measurement run
        + 8.0 * (c + 1.0); // its decimated copies
    let frame = math::exp2(math::log2(fs.max(1.0)).ceil()).max(1024.0);
    samples * per_sample + frame * (8.0 + 16.0 + 8.0)
}

/// Check `simulate` before its drive is made: `samples` at `fs` Hz of `channels` channels.
pub fn check_simulate(samples: f64, fs: f64, channels: usize, allow: bool) -> Result<(), CliError> {
    let what = format!(
        "--fs {} Hz × --duration {} s = {samples:.3e} samples of {channels} channels",
        num(fs),
        num(samples / fs)
    );
    check_memory(&what, simulate_bytes(samples, fs, channels), allow)
}

/// What a run of `spec` holds at least: per loop its record and spectra (control, C^E and
/// drive per line, ≈ 64 bytes per line of `spectra.csv` text, about 1.5 kB of record and
/// `loops.csv`), and the full-level measurement of every one of `channels` channels.
/// Returns (loops at least, bytes at least).
pub fn run_estimate(spec: &slipsim::control::TestSpec, channels: usize) -> (f64, f64) {
    let full = (spec.duration_s / spec.loop_seconds()).ceil();
    let loops = full + 4.0;
    let lines = spec.lines as f64;
    let per_loop = lines * (3.0 * 8.0 + 64.0) + 1536.0;
    let measured = spec.measure_loops.min(full.min(1e18) as usize) as f64
        * spec.frames_per_loop as f64
        * spec.frame_len() as f64
        * (channels as f64 + 1.0)
        * 8.0;
    (loops, loops * per_loop + measured)
}

/// Check a run of `spec` on `channels` channels, repeated `runs` times at once (`study`): its
/// test time against [`TEST_TIME_CEILING_S`], its memory against [`MEMORY_CEILING_BYTES`].
pub fn check_run(
    spec: &slipsim::control::TestSpec,
    channels: usize,
    runs: usize,
    allow: bool,
) -> Result<(), CliError> {
    if allow {
        return Ok(());
    }
    let (loops, bytes) = run_estimate(spec, channels);
    let what = format!(
        "--duration {} s ({} loops of {} s at least{})",
        num(spec.duration_s),
        num(loops),
        num(spec.loop_seconds()),
        if runs > 1 {
            format!(", {runs} runs")
        } else {
            String::new()
        }
    );
    if spec.duration_s > TEST_TIME_CEILING_S {
        return Err(refuse(
            &what,
            format!("{:.3e} h of test time", spec.duration_s / 3600.0),
            format!("{} h", TEST_TIME_CEILING_S / 3600.0),
        ));
    }
    check_memory(&what, bytes * runs as f64, false)
}

/// Check `frf`'s band `start:stop` at `df` Hz on `channels` channels: its top against
/// [`FRF_MAX_HZ`], its lines against [`FRF_MAX_LINES`].
pub fn check_frf(
    band: &slipsim::frf::Band,
    text: &str,
    channels: usize,
    allow: bool,
) -> Result<(), CliError> {
    if allow {
        return Ok(());
    }
    if band.stop_hz > FRF_MAX_HZ {
        return Err(refuse(
            &format!("--band {text}"),
            format!("it reaches {:e} Hz", band.stop_hz),
            format!(
                "{FRF_MAX_HZ:e} Hz (the lumped model means nothing there, and the control channel's response falls below round-off)"
            ),
        ));
    }
    let lines = ((band.stop_hz - band.start_hz) / band.df_hz).floor() + 1.0;
    if lines > FRF_MAX_LINES {
        return Err(refuse(
            &format!("--band {text} --df {}", band.df_hz),
            format!(
                "{lines:.3e} lines of {channels} channels (≈ {:.3e} GiB)",
                lines * channels as f64 * (16.0 + 2.0 * CSV_BYTES_PER_VALUE) / GIB
            ),
            format!("{FRF_MAX_LINES:e} lines"),
        ));
    }
    Ok(())
}
