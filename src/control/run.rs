//! The closed-loop test: drive synthesis → drive filter → plant (time simulation) → Welch
//! control spectrum → equalization → tolerance and limit checks → level schedule.
//!
//! One loop sends `frames_per_loop` frames of the latest drive (N = 2.56 × lines samples each, at
//! fs = 2.56 × bandwidth) and measures the control spectrum C_i by Welch over that loop's frames
//! (Hann, no overlap: one frame per average, as the analyzer does). The control error of a line is
//! 10·log10(C^E/R) in dB; tolerance checks use C^E and start at the second loop of each level.
//! The drive's armature-acceleration rms and peak, the shaker force (Σ m ẍ) and the stroke
//! (6σ of the armature displacement, from the drive spectrum divided by ω⁴) are checked every loop
//! against [`super::spec::Limits`].

use std::time::Instant;

use serde::Serialize;

use super::equalize::Equalizer;
use super::spec::{Strategy, TestSpec};
use crate::dsp::reduce::{lane_max_abs, rms};
use crate::dsp::{BandType, PsdSynth, SosBank, SosFilter, Welch, WelchParams, butter};
use crate::model::Model;
use crate::sim::{IntegratorKind, JointKind, Plant, SimOptions, SimOutput, plant};
use crate::units::{G, INCH, LBF, db_power};

/// Frame-length factor of the full-level transfer-function measurement over the control loop's
/// frame (see the end of [`run_test`]).
pub const H1_ZOOM: usize = 4;

/// Seed of the drive phases when none is given.
pub const DEFAULT_RUN_SEED: u64 = 1994;

/// How the time drive is made from the drive spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Synthesis {
    /// Continuous, non-periodic stream (√Hann overlap-add of random-phase frames).
    #[default]
    Cola,
    /// The thesis code's scheme: one random-phase frame repeated for the whole loop.
    Thesis,
}

/// Options of a run beyond the test itself.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Seed of the drive phases. Default [`DEFAULT_RUN_SEED`].
    pub seed: u64,
    /// Integrator of the plant. Default exact.
    pub integrator: IntegratorKind,
    /// Pin-joint law. Default linear. A slide-and-bang joint without a gap gets the thesis's rule
    /// (half the peak joint deflection of the linear model at full level, from a linear run).
    pub joint: JointKind,
    /// Hold the drive at the reference (no equalization, no tolerance aborts), at full level.
    pub open_loop: bool,
    /// Drive synthesis. Default COLA.
    pub synthesis: Synthesis,
    /// Abort when a level has not reached tolerance after this many loops. Default 64.
    pub equalize_timeout_loops: usize,
    /// Loops of the low-level pre-test of fast initial equalization. Default 4.
    pub pretest_loops: usize,
    /// Pre-test level below the start level, dB. Default 6.
    pub pretest_below_db: f64,
    /// The plant runs at `oversample` × fs with the drive synthesized there (band-limited to the
    /// control lines) and its outputs pass an anti-alias filter (8th-order Butterworth low-pass
    /// at 1.2 × bandwidth) before decimation to fs, as the analyzer's DAC and ADC would. At 1
    /// (the plant sampled at the analyzer's 2.56 × bandwidth) the first-order-hold images at
    /// fs − f fold back onto f and bias H1 by up to ≈ 1.3 dB near 1170 Hz on channel 1 of the
    /// default; at 2 the bias is below 0.1 dB. Default 2.
    pub oversample: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            seed: DEFAULT_RUN_SEED,
            integrator: IntegratorKind::Exact,
            joint: JointKind::Linear,
            open_loop: false,
            synthesis: Synthesis::Cola,
            equalize_timeout_loops: 64,
            pretest_loops: 4,
            pretest_below_db: 6.0,
            oversample: 2,
        }
    }
}

/// Outcome of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Full level held for the test time.
    Complete,
    /// Stopped by a limit or a tolerance abort.
    Aborted,
}

/// What one loop showed (the controller's one-line display).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopRecord {
    /// Loop number, from 1 (pre-test loops are numbered 0).
    pub index: usize,
    /// Level, dB re full.
    pub level_db: f64,
    /// True for the fast-equalization pre-test.
    pub pretest: bool,
    /// Largest |10 log10(C^E/R)| over the lines, dB.
    pub error_max_db: f64,
    /// rms over the lines of 10 log10(C^E/R), dB.
    pub error_rms_db: f64,
    /// Lines outside the alarm band.
    pub lines_out_alarm: usize,
    /// Lines outside the abort band.
    pub lines_out_abort: usize,
    /// Grms of C^E, g.
    pub control_grms_g: f64,
    /// Drive (armature acceleration) rms over the loop, g.
    pub drive_rms_g: f64,
    /// Drive peak |a| over the loop, g.
    pub drive_peak_g: f64,
    /// Shaker force rms, lbf.
    pub force_rms_lbf: f64,
    /// Shaker force 3σ, lbf.
    pub force_peak_lbf: f64,
    /// Stroke, 6σ of the armature displacement, in peak to peak.
    pub stroke_pp_in: f64,
    /// Alarms raised in this loop.
    pub alarms: Vec<String>,
}

/// Transfer function of one channel relative to the control channel, measured at full level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredFrf {
    /// |H1|.
    pub magnitude: Vec<f64>,
    /// Phase of H1, degrees.
    pub phase_deg: Vec<f64>,
    /// Coherence γ².
    pub coherence: Vec<f64>,
}

/// Everything a run produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// Complete or aborted.
    pub status: Status,
    /// Why it stopped (the limit and its value, the loop and the level), or "complete".
    pub reason: String,
    /// Loop records, pre-test first.
    pub loops: Vec<LoopRecord>,
    /// Whether full level (0 dB) was reached.
    pub full_level_reached: bool,
    /// First loop at full level with every line of C^E inside the alarm band.
    pub loops_to_tolerance: Option<usize>,
    /// Control lines, Hz.
    pub frequency_hz: Vec<f64>,
    /// Reference at full level, g²/Hz.
    pub reference_g2hz: Vec<f64>,
    /// C^E of the last loop, g²/Hz.
    pub control_g2hz: Vec<f64>,
    /// Drive spectrum sent in the last loop, g²/Hz.
    pub drive_g2hz: Vec<f64>,
    /// Per-loop control C_i (raw), C^E and drive, g²/Hz (index as `loops`).
    pub history: Vec<LoopSpectra>,
    /// H1 and coherence of every channel relative to the (first) control channel, measured over
    /// the last loops at full level (empty if full level was not held long enough).
    pub frf: Vec<(String, MeasuredFrf)>,
    /// Lines of `frf`, Hz.
    pub frf_frequency_hz: Vec<f64>,
    /// Slide-and-bang gap used, m (None for a linear joint).
    pub joint_gap_m: Option<f64>,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Spectra of one loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopSpectra {
    /// Raw control spectrum C_i, g²/Hz.
    pub control: Vec<f64>,
    /// C^E, g²/Hz.
    pub control_avg: Vec<f64>,
    /// Drive sent, g²/Hz.
    pub drive: Vec<f64>,
}

/// Errors of a run (beyond aborts, which are results).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The plant failed.
    #[error("time simulation failed in loop {loop_index} at level {level_db} dB: {source}")]
    Sim {
        /// Loop.
        loop_index: usize,
        /// Level.
        level_db: f64,
        /// Cause.
        source: crate::sim::SimError,
    },
    /// Signal processing failed (a setup problem).
    #[error("signal processing setup: {0}")]
    Dsp(#[from] crate::dsp::DspError),
    /// Something about the setup is inconsistent.
    #[error("{0}")]
    Setup(String),
}

struct Chain {
    fs: f64,
    n: usize,
    lines: usize,
    /// Oversampling factor of the plant.
    r: usize,
    /// Anti-alias filters, one per plant output (accelerations, then force).
    aa: SosBank,
    /// Decimated, anti-alias-filtered outputs at fs: accelerations then force.
    dec: Vec<Vec<f64>>,
    /// Welch at the plant rate (drive spectrum).
    welch_sim: Welch,
    scratch_sim: Vec<f64>,
    synth: PsdSynth,
    synthesis: Synthesis,
    seed_counter: u64,
    seed: u64,
    filter: Option<SosFilter>,
    plant: Box<dyn Plant>,
    out: SimOutput,
    welch: Welch,
    scratch: Vec<f64>,
}

impl Chain {
    /// The FFT-grid PSD (rN/2 + 1 values at r·fs) of a drive given on the control lines.
    fn grid(&self, d: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.r * self.n / 2 + 1];
        g[1..=self.lines].copy_from_slice(d);
        g
    }

    /// Make one loop of drive from the line PSD `d` ((m/s²)²/Hz) and run the plant.
    fn run_loop(
        &mut self,
        d: &[f64],
        samples: usize,
        drive: &mut Vec<f64>,
    ) -> Result<(), crate::sim::SimError> {
        let grid = self.grid(d);
        drive.clear();
        drive.resize(samples, 0.0);
        match self.synthesis {
            Synthesis::Cola => {
                self.synth
                    .set_psd(&grid)
                    .expect("grid has the synthesizer's length");
                self.synth.fill(drive);
            }
            Synthesis::Thesis => {
                self.seed_counter += 1;
                let block = crate::dsp::from_psd_periodic(
                    self.fs,
                    &grid,
                    self.seed ^ self.seed_counter,
                    samples,
                )
                .expect("valid grid");
                drive.copy_from_slice(&block);
            }
        }
        if let Some(f) = &mut self.filter {
            f.process_in_place(drive);
        }
        self.out.clear();
        self.plant.advance(drive, &mut self.out)?;
        decimate(&mut self.aa, &mut self.out, self.r, &mut self.dec);
        Ok(())
    }

    /// Welch PSD of the drive (at the plant rate) on the control lines.
    fn drive_psd(&mut self, x: &[f64]) -> Vec<f64> {
        self.welch_sim
            .psd_into(x, &mut self.scratch_sim)
            .expect("loop holds whole frames");
        self.scratch_sim[1..=self.lines].to_vec()
    }

    /// Welch PSD of `x` on the control lines ((unit)²/Hz).
    fn lines_psd(&mut self, x: &[f64]) -> Vec<f64> {
        self.welch
            .psd_into(x, &mut self.scratch)
            .expect("loop holds whole frames");
        self.scratch[1..=self.lines].to_vec()
    }
}

/// Anti-alias filter every acceleration of `out` in place and keep every r-th sample in `dec`
/// (the force is used only at the plant rate, for its rms).
fn decimate(aa: &mut SosBank, out: &mut SimOutput, r: usize, dec: &mut Vec<Vec<f64>>) {
    let mut views: Vec<&mut [f64]> = out.accel.iter_mut().map(|x| &mut x[..]).collect();
    aa.process_in_place(&mut views);
    dec.resize(out.accel.len(), Vec::new());
    for (d, x) in dec.iter_mut().zip(&out.accel) {
        d.clear();
        d.extend(x.iter().step_by(r));
    }
}

/// Anti-alias low-pass for decimating the plant's outputs: 8th-order Butterworth at 1.2 ×
/// bandwidth (below the analyzer's Nyquist of 1.28 × bandwidth).
fn aa_filter(spec: &TestSpec, fs_sim: f64) -> Result<crate::dsp::Sos, crate::dsp::DspError> {
    butter(8, BandType::Lowpass(1.2 * spec.bandwidth_hz), fs_sim)
}

/// The second plant that records every channel over the last loops at full level, its
/// anti-alias decimation filters and the decimated accelerations accumulated so far.
///
/// It runs at twice the control plant's rate on the same continuous drive (the piecewise-linear
/// drive with its midpoints as extra knots, half a plant sample late), so that the response to
/// the first-order hold's images near fs_plant − f is sampled without folding onto f and the
/// anti-alias filter removes it. At the control plant's own rate those images fold back: about
/// −0.9 dB on channel C and −1 dB on the armature (A, B) near 1900 Hz at 2× oversampling.
///
/// The anti-alias filter acts on the drive when the plant is linear: a linear time-invariant
/// plant and the filter commute, so one filter on the drive replaces one per channel, and the
/// plant then computes its outputs only at the decimated samples. With the nonlinear joint the
/// filters act on every channel's output.
struct Measurement {
    plant: Box<dyn Plant>,
    out: SimOutput,
    /// Where the anti-alias filter acts.
    aa: MeasureAa,
    /// The plant outputs only every decimated sample.
    strided: bool,
    /// The decimated accelerations of the loops after the warm-up, one series per channel.
    acc: Vec<Vec<f64>>,
    /// Warm-up loops still to run before recording (the filters and the plant settle).
    warmup_left: usize,
    /// The last drive sample of the previous loop.
    prev: f64,
    /// The drive at the measurement rate.
    drive: Vec<f64>,
}

/// The measurement's anti-alias filtering (see [`Measurement`]).
enum MeasureAa {
    /// On the drive (linear plant).
    Drive(SosFilter),
    /// On every channel's output, run together.
    Outputs(SosBank),
}

/// Run the test `spec` on `model`. A progress callback sees every loop as it ends.
pub fn run_test(
    model: &Model,
    spec: &TestSpec,
    opts: &RunOptions,
    mut progress: impl FnMut(&LoopRecord),
) -> Result<RunResult, RunError> {
    let t0 = Instant::now();
    let control: Vec<usize> = spec
        .control
        .iter()
        .map(|c| {
            model
                .channel_index(c)
                .map(|i| model.channels[i].node)
                .ok_or_else(|| RunError::Setup(format!("unknown control channel `{c}`")))
        })
        .collect::<Result<_, _>>()?;
    let joint_gap_m = match opts.joint {
        JointKind::Linear => None,
        JointKind::SlideBang { gap_m: Some(g) } => Some(g),
        JointKind::SlideBang { gap_m: None } => Some(derive_gap(model, spec, opts)?),
    };
    let fs = spec.fs();
    let n = spec.frame_len();
    let lines = spec.lines;
    let r = opts.oversample.max(1);
    let fs_sim = fs * r as f64;
    let loop_len = n * spec.frames_per_loop * r;
    let sim_opts = SimOptions {
        fs: fs_sim,
        integrator: opts.integrator,
        joint: match joint_gap_m {
            None => JointKind::Linear,
            Some(g) => JointKind::SlideBang { gap_m: Some(g) },
        },
        outputs: control.clone(),
        ..SimOptions::default()
    };
    let plant0 = plant(model, &sim_opts).map_err(|e| RunError::Sim {
        loop_index: 0,
        level_db: spec.start_level_db,
        source: e,
    })?;
    let filter = match &spec.drive_filter {
        None => None,
        Some(f) => Some(SosFilter::new(&butter(
            f.order,
            BandType::Bandpass(f.low_hz, f.high_hz),
            // The drive is synthesized at the plant rate.
            fs_sim,
        )?)),
    };
    let welch = Welch::new(
        fs,
        &WelchParams {
            nperseg: n,
            noverlap: Some(0),
            ..WelchParams::default()
        },
    )?;
    let aa = aa_filter(spec, fs_sim)?;
    let welch_sim = Welch::new(
        fs_sim,
        &WelchParams {
            nperseg: n * r,
            noverlap: Some(0),
            ..WelchParams::default()
        },
    )?;
    let mut chain = Chain {
        fs,
        n,
        lines,
        r,
        aa: SosBank::new(&aa, control.len()),
        dec: Vec::new(),
        welch_sim,
        scratch_sim: vec![0.0; n * r / 2 + 1],
        // The drive has power on the control lines only (`Chain::grid`).
        synth: PsdSynth::band_limited(fs_sim, &vec![0.0; n * r / 2 + 1], opts.seed, lines)?,
        synthesis: opts.synthesis,
        seed_counter: 0,
        seed: opts.seed,
        filter,
        out: SimOutput::for_options(&sim_opts),
        plant: plant0,
        welch,
        scratch: vec![0.0; n / 2 + 1],
    };
    let freqs = spec.line_freqs();
    let r_full = spec.reference_lines();
    let df = spec.df();
    let level = |db: f64| 10f64.powf(db / 10.0);
    let alarm: Vec<f64> = freqs
        .iter()
        .map(|&f| spec.band_at(&spec.alarm_db, f))
        .collect();
    let abort: Vec<f64> = freqs
        .iter()
        .map(|&f| spec.band_at(&spec.abort_db, f))
        .collect();
    let lim = spec.limits;
    let total_mass = model.total_mass();
    let _ = total_mass;

    let mut records: Vec<LoopRecord> = Vec::new();
    let mut history: Vec<LoopSpectra> = Vec::new();
    let mut drive_buf = Vec::with_capacity(loop_len);
    let to_g2 = 1.0 / (G * G);

    // Control spectrum of a loop from the plant outputs.
    let control_psd = |chain: &mut Chain| -> Vec<f64> {
        let outs: Vec<Vec<f64>> = (0..control.len()).map(|i| chain.dec[i].clone()).collect();
        let mut c = chain.lines_psd(&outs[0]);
        for o in &outs[1..] {
            let ci = chain.lines_psd(o);
            for (a, b) in c.iter_mut().zip(ci) {
                match spec.strategy {
                    Strategy::Average | Strategy::Single => *a += b,
                    Strategy::Maximum => *a = a.max(b),
                }
            }
        }
        if spec.strategy != Strategy::Maximum {
            let k = outs.len() as f64;
            c.iter_mut().for_each(|v| *v /= k);
        }
        c
    };

    // Measure one loop's drive and force figures; returns (record without error fields, drive psd).
    let figures = |chain: &mut Chain, drive: &[f64]| {
        let drive_rms = rms(drive);
        let drive_peak = lane_max_abs(drive);
        let force_rms = rms(&chain.out.force);
        let dpsd = chain.drive_psd(drive);
        let var_disp: f64 = dpsd
            .iter()
            .zip(&freqs)
            .map(|(s, f)| s * df / (2.0 * std::f64::consts::PI * f).powi(4))
            .sum();
        (drive_rms, drive_peak, force_rms, 6.0 * var_disp.sqrt())
    };

    let mut sim_seconds = 0.0;
    let mut level_db = if opts.open_loop {
        0.0
    } else {
        spec.start_level_db
    };
    let p = spec.discount();

    // Fast initial equalization: a low-level pre-test with D = R estimates |H|² = C/D per line.
    let mut d0: Vec<f64> = r_full.iter().map(|r| r * level(level_db)).collect();
    if spec.fast_initial_eq && !opts.open_loop {
        let pre_db = level_db - opts.pretest_below_db;
        let dpre: Vec<f64> = r_full.iter().map(|r| r * level(pre_db)).collect();
        let mut acc = vec![0.0; lines];
        for _ in 0..opts.pretest_loops.max(1) {
            chain
                .run_loop(&dpre, loop_len, &mut drive_buf)
                .map_err(|e| RunError::Sim {
                    loop_index: 0,
                    level_db: pre_db,
                    source: e,
                })?;
            sim_seconds += loop_len as f64 / fs_sim;
            let c = control_psd(&mut chain);
            for (a, b) in acc.iter_mut().zip(&c) {
                *a += b;
            }
            let (dr, dp, fr, st) = figures(&mut chain, &drive_buf);
            let rec = LoopRecord {
                index: 0,
                level_db: pre_db,
                pretest: true,
                error_max_db: f64::NAN,
                error_rms_db: f64::NAN,
                lines_out_alarm: 0,
                lines_out_abort: 0,
                control_grms_g: (c.iter().sum::<f64>() * df).sqrt() / G,
                drive_rms_g: dr / G,
                drive_peak_g: dp / G,
                force_rms_lbf: fr / LBF,
                force_peak_lbf: 3.0 * fr / LBF,
                stroke_pp_in: st / INCH,
                alarms: vec![],
            };
            progress(&rec);
            history.push(LoopSpectra {
                control: c.iter().map(|v| v * to_g2).collect(),
                control_avg: c.iter().map(|v| v * to_g2).collect(),
                drive: dpre.iter().map(|v| v * to_g2).collect(),
            });
            records.push(rec);
        }
        let k = opts.pretest_loops.max(1) as f64;
        for i in 0..lines {
            let h2 = acc[i] / k / dpre[i];
            if h2 > 0.0 && h2.is_finite() {
                d0[i] = r_full[i] * level(level_db) / h2;
            }
        }
    }

    let mut eq = Equalizer::new(d0, p);
    let mut loops_at_level = 0usize;
    let mut full_level_loops = 0usize;
    let full_needed = (spec.duration_s / spec.loop_seconds()).ceil() as usize;
    let mut loops_to_tolerance = None;
    let mut full_level_reached = level_db >= 0.0;
    let mut status = Status::Complete;
    let mut reason = String::from("complete: full level held for the test time");
    let mut index = 0usize;
    // Second plant with every channel, fed the same drive over the last loops at full level.
    let measure = spec.measure_loops.min(full_needed);
    let warmup = 2usize;
    let mut meas: Option<Measurement> = None;
    let all_nodes: Vec<usize> = model.channels.iter().map(|c| c.node).collect();

    loop {
        index += 1;
        let r_level: Vec<f64> = r_full.iter().map(|r| r * level(level_db)).collect();
        let d_sent = eq.drive().to_vec();
        chain
            .run_loop(&d_sent, loop_len, &mut drive_buf)
            .map_err(|e| RunError::Sim {
                loop_index: index,
                level_db,
                source: e,
            })?;
        sim_seconds += loop_len as f64 / fs_sim;
        if level_db >= 0.0 && full_level_loops + measure + warmup >= full_needed && meas.is_none() {
            let o = SimOptions {
                outputs: all_nodes.clone(),
                fs: 2.0 * fs_sim,
                ..sim_opts.clone()
            };
            let aa2 = aa_filter(spec, 2.0 * fs_sim)?;
            let mut pl = plant(model, &o).map_err(|e| RunError::Sim {
                loop_index: index,
                level_db,
                source: e,
            })?;
            let (aa, strided) = match o.joint {
                JointKind::Linear => (
                    MeasureAa::Drive(SosFilter::new(&aa2)),
                    pl.set_output_stride(2 * r),
                ),
                JointKind::SlideBang { .. } => (
                    MeasureAa::Outputs(SosBank::new(&aa2, all_nodes.len())),
                    false,
                ),
            };
            meas = Some(Measurement {
                plant: pl,
                out: SimOutput::for_options(&o),
                aa,
                strided,
                acc: vec![Vec::with_capacity(measure * loop_len / r); all_nodes.len()],
                warmup_left: warmup,
                prev: 0.0,
                drive: Vec::with_capacity(2 * loop_len),
            });
        }
        if let Some(Measurement {
            plant: pl,
            out,
            aa,
            strided,
            acc,
            warmup_left,
            prev,
            drive,
        }) = &mut meas
        {
            drive.clear();
            for &u in &drive_buf {
                drive.push(0.5 * (*prev + u));
                drive.push(u);
                *prev = u;
            }
            if let MeasureAa::Drive(f) = aa {
                f.process_in_place(drive);
            }
            out.clear();
            pl.advance(drive, out).map_err(|e| RunError::Sim {
                loop_index: index,
                level_db,
                source: e,
            })?;
            let record = *warmup_left == 0;
            *warmup_left = warmup_left.saturating_sub(1);
            match aa {
                MeasureAa::Outputs(bank) => {
                    let mut dec = Vec::new();
                    decimate(bank, out, 2 * r, &mut dec);
                    if record {
                        for (a, d) in acc.iter_mut().zip(dec) {
                            a.extend(d);
                        }
                    }
                }
                MeasureAa::Drive(_) if record => {
                    for (a, x) in acc.iter_mut().zip(&out.accel) {
                        if *strided {
                            a.extend_from_slice(x);
                        } else {
                            a.extend(x.iter().step_by(2 * r));
                        }
                    }
                }
                MeasureAa::Drive(_) => {}
            }
        }
        let c = control_psd(&mut chain);
        if opts.open_loop {
            eq.observe(&c);
        } else {
            eq.update(&c, &r_level);
        }
        loops_at_level += 1;
        let ce = eq.control_avg().expect("set by update").to_vec();
        let errs: Vec<f64> = ce
            .iter()
            .zip(&r_level)
            .map(|(c, r)| db_power(c / r))
            .collect();
        let error_max_db = errs.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let error_rms_db = (errs.iter().map(|e| e * e).sum::<f64>() / lines as f64).sqrt();
        let lines_out_alarm = errs
            .iter()
            .zip(&alarm)
            .filter(|(e, a)| e.abs() > **a)
            .count();
        let lines_out_abort = errs
            .iter()
            .zip(&abort)
            .filter(|(e, a)| e.abs() > **a)
            .count();
        let control_grms = (ce.iter().sum::<f64>() * df).sqrt();
        let (drive_rms, drive_peak, force_rms, stroke) = figures(&mut chain, &drive_buf);
        let mut alarms = Vec::new();
        let checks = loops_at_level > 1 && !opts.open_loop;
        if checks && lines_out_alarm >= spec.alarm_lines {
            alarms.push(format!(
                "{lines_out_alarm} lines outside the ±{:.1} dB alarm band",
                spec.alarm_db[0]
            ));
        }
        if control_grms > spec.grms_alarm {
            alarms.push(format!(
                "control {:.3} Grms above the {:.2} Grms alarm",
                control_grms / G,
                spec.grms_alarm / G
            ));
        }
        let rec = LoopRecord {
            index,
            level_db,
            pretest: false,
            error_max_db,
            error_rms_db,
            lines_out_alarm,
            lines_out_abort,
            control_grms_g: control_grms / G,
            drive_rms_g: drive_rms / G,
            drive_peak_g: drive_peak / G,
            force_rms_lbf: force_rms / LBF,
            force_peak_lbf: 3.0 * force_rms / LBF,
            stroke_pp_in: stroke / INCH,
            alarms,
        };
        progress(&rec);
        history.push(LoopSpectra {
            control: c.iter().map(|v| v * to_g2).collect(),
            control_avg: ce.iter().map(|v| v * to_g2).collect(),
            drive: d_sent.iter().map(|v| v * to_g2).collect(),
        });
        records.push(rec);
        let at = format!("in loop {index} at {level_db:+.1} dB");
        // Limits: always.
        let limit_abort = if drive_rms > lim.drive_rms {
            Some(format!(
                "drive limit: armature acceleration {:.2} g rms exceeds the {:.2} g rms drive limit {at}",
                drive_rms / G,
                lim.drive_rms / G
            ))
        } else if drive_peak > lim.drive_peak {
            Some(format!(
                "drive limit: armature acceleration peak {:.2} g exceeds the {:.2} g peak limit {at}",
                drive_peak / G,
                lim.drive_peak / G
            ))
        } else if force_rms > lim.force_rms {
            Some(format!(
                "shaker force {:.0} lbf rms exceeds the {:.0} lbf rms random rating {at}",
                force_rms / LBF,
                lim.force_rms / LBF
            ))
        } else if 3.0 * force_rms > lim.force_peak {
            Some(format!(
                "shaker force 3σ {:.0} lbf exceeds the {:.0} lbf sine peak rating {at}",
                3.0 * force_rms / LBF,
                lim.force_peak / LBF
            ))
        } else if stroke > lim.stroke_pp {
            Some(format!(
                "stroke {:.3} in pk-pk exceeds the {:.2} in limit {at}",
                stroke / INCH,
                lim.stroke_pp / INCH
            ))
        } else if checks && lines_out_abort >= spec.abort_lines {
            Some(format!(
                "abort band: {lines_out_abort} lines outside ±{:.1} dB (limit {} lines) {at}",
                spec.abort_db[0], spec.abort_lines
            ))
        } else if control_grms > spec.grms_abort && !opts.open_loop {
            Some(format!(
                "control {:.3} Grms exceeds the {:.2} Grms abort level {at}",
                control_grms / G,
                spec.grms_abort / G
            ))
        } else {
            None
        };
        if let Some(r) = limit_abort {
            status = Status::Aborted;
            reason = format!("{r}; ramped down");
            break;
        }
        let in_tol = lines_out_alarm == 0 && (loops_at_level > 1 || opts.open_loop);
        if level_db >= 0.0 {
            full_level_reached = true;
            full_level_loops += 1;
            if in_tol && loops_to_tolerance.is_none() && !opts.open_loop {
                loops_to_tolerance = Some(index);
            }
            if full_level_loops >= full_needed {
                break;
            }
        } else if in_tol
            || (spec.max_loops_per_level > 0 && loops_at_level >= spec.max_loops_per_level)
        {
            let new = (level_db + spec.level_step_db).min(0.0);
            eq.scale_level(level(new - level_db));
            level_db = new;
            loops_at_level = 0;
        } else if loops_at_level >= opts.equalize_timeout_loops {
            status = Status::Aborted;
            reason = format!(
                "could not equalize: {lines_out_alarm} lines still outside the ±{:.1} dB alarm band after {loops_at_level} loops {at}; ramped down",
                spec.alarm_db[0]
            );
            break;
        }
    }

    // Transfer functions over the measured loops (warm-up dropped).
    let mut frf = Vec::new();
    let mut frf_frequency_hz = Vec::new();
    if status == Status::Complete
        && let Some(Measurement { acc, .. }) = &meas
    {
        // `acc` holds the loops after the warm-up only.
        // The transfer functions are measured with frames of H1_ZOOM·N (a finer resolution
        // than the control loop's, as an analyzer's zoom would) and reported on the control
        // lines (every H1_ZOOM-th bin): the Hann window's leakage from a sharp resonance of the
        // control channel then biases H1 only within a few hertz of it instead of ±25 Hz. A
        // record too short for that falls back to frames of N.
        let avail = acc[0].len();
        let zoom = if avail >= 4 * H1_ZOOM * n { H1_ZOOM } else { 1 };
        if avail > n {
            let nz = zoom * n;
            let mut w = Welch::new(
                fs,
                &WelchParams {
                    nperseg: nz,
                    noverlap: Some(nz / 2),
                    ..WelchParams::default()
                },
            )?;
            frf_frequency_hz = freqs.clone();
            let ci = model.channel_index(&spec.control[0]).expect("checked");
            let cref = acc[ci].as_slice();
            let outs: Vec<&[f64]> = acc.iter().map(Vec::as_slice).collect();
            let ests = crate::dsp::TransferEstimate::estimate_many(&mut w, cref, &outs)?;
            for (ch, est) in model.channels.iter().zip(ests) {
                let on_lines =
                    |v: Vec<f64>| -> Vec<f64> { (1..=lines).map(|l| v[l * zoom]).collect() };
                let magnitude = on_lines(est.h1_magnitude());
                frf.push((
                    ch.name.clone(),
                    MeasuredFrf {
                        magnitude,
                        phase_deg: on_lines(est.h1_phase_deg()),
                        coherence: on_lines(est.coherence.clone()),
                    },
                ));
            }
        }
    }

    let last = history.last().cloned().unwrap_or(LoopSpectra {
        control: vec![],
        control_avg: vec![],
        drive: vec![],
    });
    Ok(RunResult {
        status,
        reason,
        loops: records,
        full_level_reached,
        loops_to_tolerance,
        frequency_hz: freqs,
        reference_g2hz: r_full.iter().map(|v| v * to_g2).collect(),
        control_g2hz: last.control_avg.clone(),
        drive_g2hz: last.drive.clone(),
        history,
        frf,
        frf_frequency_hz,
        joint_gap_m,
        simulated_s: sim_seconds,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The thesis's slip-region rule (§5.4.6) for a closed-loop run: run the linear model's test,
/// take the drive it converged to at full level, and set the gap to half the peak joint
/// deflection that drive produces in the linear model.
fn derive_gap(model: &Model, spec: &TestSpec, opts: &RunOptions) -> Result<f64, RunError> {
    let mut lin_spec = spec.clone();
    lin_spec.duration_s = 4.0 * spec.loop_seconds();
    let lin_opts = RunOptions {
        joint: JointKind::Linear,
        integrator: IntegratorKind::Exact,
        ..opts.clone()
    };
    let res = run_test(model, &lin_spec, &lin_opts, |_| {})?;
    let d: Vec<f64> = res.drive_g2hz.iter().map(|v| v * G * G).collect();
    if d.is_empty() {
        return Err(RunError::Setup(
            "the linear run produced no drive to size the joint gap".into(),
        ));
    }
    let r = opts.oversample.max(1);
    let fs = spec.fs() * r as f64;
    let n = spec.frame_len() * r;
    let mut grid = vec![0.0; n / 2 + 1];
    grid[1..=spec.lines].copy_from_slice(&d);
    let mut s = PsdSynth::new(fs, &grid, opts.seed)?;
    let drive = s.next_samples(8 * n);
    crate::sim::default_gap(model, fs, &drive).map_err(|e| RunError::Sim {
        loop_index: 0,
        level_db: 0.0,
        source: e,
    })
}
