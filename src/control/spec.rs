//! The random test: the `[test]` part of the file validated into a [`TestSpec`], SI inside.
//! Defaults are the GenRad 2514 setup of thesis Table 4.4.
//!
//! Conventions (issue #22 item 7). The reference is log-log between its breakpoints; outside
//! them it follows the initial and final slopes where they are given (Table 4.4's meaning: an
//! initial slope of 0 dB/oct extends the first breakpoint's level flat below it) and is zero
//! where they are not; lines where the reference is zero are not controlled. Grms alarm and
//! abort levels are either relative, dB (20·log10 of the Grms ratio) above the reference's Grms
//! at the loop's level, pre-test included, or absolute, g rms at every level ([`GrmsLimit`]).

use std::ops::Range;

use serde::Serialize;

use crate::math;
use crate::model::build::{ModelError, q, sp};
use crate::model::file::{OneOrMany, Quantity, QuantityOrList, SQ, TestDoc};
use crate::model::shaker::Preset;
use crate::model::{Model, Shaker};
use crate::units::{Dimension, G};

/// How several control channels combine into one control spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// One channel.
    Single,
    /// Line-by-line average of the channels' PSDs.
    Average,
    /// Line-by-line maximum ("extremal control").
    Maximum,
}

/// The Butterworth band-pass drive filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriveFilter {
    /// Order of the low-pass prototype (the band-pass has twice as many poles).
    pub order: usize,
    /// Lower corner, Hz. Default: half the first line (2.5 Hz for Table 4.4).
    pub low_hz: f64,
    /// Upper corner, Hz. Default: 1.2 × bandwidth (2400 Hz), below Nyquist.
    pub high_hz: f64,
}

/// The rig's limits, SI: the controller's output, the amplifier's ratings, the shaker's force,
/// stroke and velocity ratings (Table 4.1 and [`crate::model::shaker`]), and the thesis-era
/// armature-acceleration limits where a file sets them. Peak ratings are compared with
/// k·σ of the quantity over the loop (k = [`Limits::crest_factor`]); sample peaks are reported
/// beside them but never abort (they grow with the record length).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Limits {
    /// Armature acceleration rms limit, m/s² (`[test.limits] drive_rms`; none by default).
    pub drive_rms: Option<f64>,
    /// Armature acceleration sample-peak limit, m/s² (`drive_peak`; none by default).
    pub drive_peak: Option<f64>,
    /// Random force rating, N rms.
    pub force_rms: f64,
    /// Sine force rating, N peak (compared with k·σ of the force).
    pub force_peak: f64,
    /// Stroke, m peak to peak (compared with 2k·σ of the armature's displacement).
    pub stroke_pp: f64,
    /// Velocity rating, m/s peak (compared with k·σ of the armature's velocity).
    pub velocity_peak: f64,
    /// The controller's largest output, V peak (compared with k·σ of the drive). Default 10 V.
    pub controller_output_peak: f64,
    /// The amplifier's rated output voltage, V rms.
    pub amplifier_voltage_rms: f64,
    /// Its voltage peak, V (compared with k·σ).
    pub amplifier_voltage_peak: f64,
    /// Its rated current, A rms.
    pub amplifier_current_rms: f64,
    /// Its current peak, A (compared with k·σ).
    pub amplifier_current_peak: f64,
    /// Its rated apparent power, VA (compared with u_rms · i_rms).
    pub amplifier_power: f64,
    /// k of the k·σ peak checks. Default 3.
    pub crest_factor: f64,
    /// Clip the drive at ±k·σ of each loop (Table 4.4: "Drive Clipping? N", the default).
    pub drive_clipping: bool,
}

impl Limits {
    /// The limits of `shaker` (its amplifier's too) with the default controller (10 V, k = 3,
    /// no clipping) and no armature-acceleration limit.
    pub fn of_shaker(shaker: &Shaker) -> Limits {
        let a = &shaker.amplifier;
        Limits {
            drive_rms: None,
            drive_peak: None,
            force_rms: shaker.random_force_rms,
            force_peak: shaker.sine_force_peak,
            stroke_pp: shaker.stroke_pp,
            velocity_peak: shaker.velocity_peak,
            controller_output_peak: crate::model::shaker::NOMINAL_CONTROLLER_PEAK,
            amplifier_voltage_rms: a.voltage_rms,
            amplifier_voltage_peak: a.voltage_peak,
            amplifier_current_rms: a.current_rms,
            amplifier_current_peak: a.current_peak,
            amplifier_power: a.power,
            crest_factor: 3.0,
            drive_clipping: false,
        }
    }

    /// The thesis-era armature-acceleration limit of earlier slipsim versions: rated random
    /// force / total moving mass, and 5 × that for the sample peak (14.7 g and 73.6 g for the
    /// default). No longer a default; for fidelity comparisons.
    pub fn with_acceleration_proxy(self, model: &Model) -> Limits {
        self.with_acceleration_proxy_for(model.total_mass())
    }

    /// [`Limits::with_acceleration_proxy`] for a structure of total moving mass `mass_kg` (the
    /// hybrid's table counted by its x translation).
    pub fn with_acceleration_proxy_for(mut self, mass_kg: f64) -> Limits {
        let a = self.force_rms / mass_kg;
        self.drive_rms = Some(a);
        self.drive_peak = Some(5.0 * a);
        self
    }
}

/// A Grms alarm or abort level. In the file `"+6.5 dB"` (relative) or `"3.0 g"` (absolute).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GrmsLimit {
    /// dB (amplitude, 20·log10) above the reference's Grms at the loop's level.
    RelativeDb(f64),
    /// Grms in m/s², at every level (Table 4.4's 3.0 and 4.0 g are absolute).
    Absolute(f64),
}

impl GrmsLimit {
    /// Default alarm: +6.5 dB, Table 4.4's 3.0 g over its 1.417 Grms profile (20·log10(3.0 /
    /// 1.417) = 6.52 dB), rounded to 0.5 dB.
    pub const DEFAULT_ALARM: GrmsLimit = GrmsLimit::RelativeDb(6.5);
    /// Default abort: +9.0 dB, Table 4.4's 4.0 g over 1.417 Grms (9.01 dB).
    pub const DEFAULT_ABORT: GrmsLimit = GrmsLimit::RelativeDb(9.0);

    /// The level in m/s² rms when the reference at the loop's level has `reference_grms`
    /// (m/s² rms).
    pub fn at(&self, reference_grms: f64) -> f64 {
        match *self {
            GrmsLimit::RelativeDb(db) => reference_grms * math::powf(10.0, db / 20.0),
            GrmsLimit::Absolute(a) => a,
        }
    }

    /// As a user reads it: `+6.5 dB re the reference` or `3.00 g`.
    pub fn describe(&self) -> String {
        match *self {
            GrmsLimit::RelativeDb(db) => format!("{db:+.1} dB re the reference"),
            GrmsLimit::Absolute(a) => format!("{:.2} g", a / G),
        }
    }
}

/// A slope as a user reads it: `0 dB/oct` or `zero (no slope given)`.
pub fn slope_words(slope_db_oct: Option<f64>) -> String {
    slope_db_oct.map_or("zero (no slope given)".to_string(), |s| {
        format!("{s} dB/oct")
    })
}

/// A slope extending the reference beyond a breakpoint onto control lines
/// ([`TestSpec::slope_extensions`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlopeExtension {
    /// Below the first breakpoint (the initial slope), else above the last (the final slope).
    pub below: bool,
    /// The slope, dB/oct.
    pub slope_db_oct: f64,
    /// The breakpoint it extends, Hz.
    pub breakpoint_hz: f64,
    /// Control lines it puts a level on.
    pub lines: usize,
    /// The lowest and highest of them, Hz.
    pub from_hz: f64,
    /// See `from_hz`.
    pub to_hz: f64,
    /// The extension's own rms over those lines, m/s² (Σ R·Δf over them, square root).
    pub rms: f64,
}

/// Highest analysis bandwidth a test may have, Hz (50 kHz). Vibration controllers' random
/// bandwidths stop at 20–50 kHz (the GenRad 2514 of Table 4.4 ran at 2 kHz; the thesis's
/// accelerometers read to 8 kHz, its shaker's armature resonance is 2.3 kHz), and above
/// ≈ 50 kHz the default model's control channel moves less than round-off against the drive
/// (`slipsim frf` fails numerically from 51.5 kHz): a test there means nothing on this model.
pub const MAX_BANDWIDTH_HZ: f64 = 50_000.0;

/// A validated random test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestSpec {
    /// Reference breakpoints (Hz, (m/s²)²/Hz).
    pub breakpoints: Vec<(f64, f64)>,
    /// Slope below the first breakpoint, dB/oct; `None`: the reference is zero below it. The
    /// default profile (no `reference` in the file) has Table 4.4's 0 dB/oct.
    pub initial_slope_db_oct: Option<f64>,
    /// Slope above the last breakpoint, dB/oct; `None`: zero above it. Default profile: −70.
    pub final_slope_db_oct: Option<f64>,
    /// Analysis bandwidth, Hz (2000).
    pub bandwidth_hz: f64,
    /// Number of lines (400); line spacing = bandwidth / lines.
    pub lines: usize,
    /// Frames per loop (4).
    pub frames_per_loop: usize,
    /// Discount exponent θ (3): P = 2^θ.
    pub discount_exponent: u32,
    /// Alarm band ±dB per breakpoint (3).
    pub alarm_db: Vec<f64>,
    /// Abort band ±dB per breakpoint (6).
    pub abort_db: Vec<f64>,
    /// Lines outside the alarm band that raise an alarm (10).
    pub alarm_lines: usize,
    /// Lines outside the abort band that abort (20).
    pub abort_lines: usize,
    /// Grms alarm level ([`GrmsLimit::DEFAULT_ALARM`], +6.5 dB).
    pub grms_alarm: GrmsLimit,
    /// Grms abort level ([`GrmsLimit::DEFAULT_ABORT`], +9.0 dB).
    pub grms_abort: GrmsLimit,
    /// Start level, dB re full (−12).
    pub start_level_db: f64,
    /// Level increment, dB (3).
    pub level_step_db: f64,
    /// Test time at full level, s (300).
    pub duration_s: f64,
    /// Control channels (["8"]).
    pub control: Vec<String>,
    /// Strategy for several channels.
    pub strategy: Strategy,
    /// Fast initial equalization (on).
    pub fast_initial_eq: bool,
    /// Step the level after this many loops even if out of tolerance (0 = never).
    pub max_loops_per_level: usize,
    /// Loops at the end of the full-level run over which transfer functions are measured (32).
    pub measure_loops: usize,
    /// Drive filter; `None` sends the drive unfiltered.
    pub drive_filter: Option<DriveFilter>,
    /// Limits.
    pub limits: Limits,
    /// The amplifier this test swaps in (`[test.limits] amplifier`), if any; [`TestSpec::rig`]
    /// applies it to the model.
    pub amplifier: Option<Preset>,
}

impl TestSpec {
    /// Sample rate: 2.56 × bandwidth (5120 Hz for Table 4.4).
    pub fn fs(&self) -> f64 {
        2.56 * self.bandwidth_hz
    }
    /// Samples per frame: 2.56 × lines (1024).
    pub fn frame_len(&self) -> usize {
        (2.56 * self.lines as f64).round() as usize
    }
    /// Line spacing, Hz (5).
    pub fn df(&self) -> f64 {
        self.bandwidth_hz / self.lines as f64
    }
    /// Frequencies of the control lines 1..=lines, Hz.
    pub fn line_freqs(&self) -> Vec<f64> {
        (1..=self.lines).map(|k| k as f64 * self.df()).collect()
    }
    /// Discount P = 2^θ.
    pub fn discount(&self) -> f64 {
        2f64.powi(self.discount_exponent as i32)
    }
    /// Duration of one loop, s.
    pub fn loop_seconds(&self) -> f64 {
        self.frames_per_loop as f64 * self.frame_len() as f64 / self.fs()
    }

    /// The reference PSD at `f` Hz, (m/s²)²/Hz: log-log between breakpoints, the initial and
    /// final slopes outside them (zero outside where a slope is not given).
    pub fn reference_at(&self, f: f64) -> f64 {
        let bp = &self.breakpoints;
        let (f0, p0) = bp[0];
        let (fl, pl) = bp[bp.len() - 1];
        let slope = |fa: f64, pa: f64, s_db: Option<f64>, f: f64| {
            s_db.map_or(0.0, |s| {
                pa * math::powf(10.0, s / 10.0 * math::log2(f / fa))
            })
        };
        if f == f0 {
            return p0;
        }
        if f == fl {
            return pl;
        }
        if f < f0 {
            return slope(f0, p0, self.initial_slope_db_oct, f);
        }
        if f > fl {
            return slope(fl, pl, self.final_slope_db_oct, f);
        }
        let i = bp.iter().position(|&(x, _)| x >= f).unwrap_or(bp.len() - 1);
        let (fa, pa) = bp[i - 1];
        let (fb, pb) = bp[i];
        let t = math::ln(f / fa) / math::ln(fb / fa);
        math::exp(math::ln(pa) + t * (math::ln(pb) - math::ln(pa)))
    }

    /// The reference on the control lines at full level.
    pub fn reference_lines(&self) -> Vec<f64> {
        self.line_freqs()
            .iter()
            .map(|&f| self.reference_at(f))
            .collect()
    }

    /// The reference on the control lines with the slopes left out: zero on the lines outside
    /// the first and last breakpoints ([`TestSpec::reference_lines`] without the extension).
    pub fn reference_lines_within(&self) -> Vec<f64> {
        let (f0, fl) = (
            self.breakpoints[0].0,
            self.breakpoints[self.breakpoints.len() - 1].0,
        );
        self.line_freqs()
            .iter()
            .map(|&f| {
                if (f0..=fl).contains(&f) {
                    self.reference_at(f)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Where a slope extends the reference beyond its breakpoints onto control lines with a
    /// level: below the first, then above the last; empty when none does.
    pub fn slope_extensions(&self) -> Vec<SlopeExtension> {
        let bp = &self.breakpoints;
        let (f0, fl) = (bp[0].0, bp[bp.len() - 1].0);
        let df = self.df();
        let side = |below: bool, slope: Option<f64>| -> Option<SlopeExtension> {
            let slope_db_oct = slope?;
            let lines: Vec<(f64, f64)> = self
                .line_freqs()
                .into_iter()
                .filter(|&f| if below { f < f0 } else { f > fl })
                .map(|f| (f, self.reference_at(f)))
                .filter(|&(_, p)| p > 0.0)
                .collect();
            let (first, last) = (lines.first()?.0, lines.last()?.0);
            Some(SlopeExtension {
                below,
                slope_db_oct,
                breakpoint_hz: if below { f0 } else { fl },
                lines: lines.len(),
                from_hz: first,
                to_hz: last,
                rms: (lines.iter().map(|&(_, p)| p).sum::<f64>() * df).sqrt(),
            })
        };
        [
            side(true, self.initial_slope_db_oct),
            side(false, self.final_slope_db_oct),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    /// Alarm or abort half-width at `f`, dB (linear in log f between breakpoints).
    pub fn band_at(&self, band: &[f64], f: f64) -> f64 {
        if band.len() == 1 {
            return band[0];
        }
        let bp = &self.breakpoints;
        if f <= bp[0].0 {
            return band[0];
        }
        for i in 1..bp.len() {
            if f <= bp[i].0 {
                let t = math::ln(f / bp[i - 1].0) / math::ln(bp[i].0 / bp[i - 1].0);
                return band[i - 1] + t * (band[i] - band[i - 1]);
            }
        }
        band[band.len() - 1]
    }

    /// Grms of the reference over the control lines, m/s².
    pub fn reference_grms(&self) -> f64 {
        (self.reference_lines().iter().sum::<f64>() * self.df()).sqrt()
    }

    /// `model` with this test's amplifier (the model itself when the test names none).
    pub fn rig(&self, model: &Model) -> Model {
        let mut m = model.clone();
        if let Some(p) = self.amplifier {
            m.shaker = m.shaker.with_amplifier(p);
        }
        m
    }

    /// This test with the amplifier `preset` swapped in on `model`'s shaker: its ratings replace
    /// the amplifier's and the shaker's force limits; the controller's settings (output limit,
    /// crest factor, clipping, acceleration limits) stay.
    pub fn with_amplifier(&self, model: &Model, preset: Preset) -> TestSpec {
        let base = Limits::of_shaker(&model.shaker.with_amplifier(preset));
        let l = self.limits;
        let mut s = self.clone();
        s.limits = Limits {
            drive_rms: l.drive_rms,
            drive_peak: l.drive_peak,
            controller_output_peak: l.controller_output_peak,
            crest_factor: l.crest_factor,
            drive_clipping: l.drive_clipping,
            ..base
        };
        s.amplifier = Some(preset);
        s
    }

    /// The test `doc` validated for `assembly` (its shaker and channels), as
    /// [`TestSpec::from_doc_for`].
    ///
    /// # Errors
    /// As [`TestSpec::from_doc_for`].
    pub fn for_assembly(
        doc: &TestDoc,
        assembly: &crate::model::Assembly,
    ) -> Result<TestSpec, ModelError> {
        let names = assembly.channel_names();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        TestSpec::from_doc_for(doc, assembly.shaker(), &names)
    }

    /// The test of `assembly`: its file's `[test]` (Table 4.4's defaults where it says
    /// nothing), validated for its shaker and channels, with the command line's `overrides`.
    ///
    /// # Errors
    /// [`SpecError::File`] for the file's `[test]` (a report pointing into it),
    /// [`SpecError::UnknownControl`] for an override naming no channel,
    /// [`SpecError::Duration`] for a duration that is not positive.
    pub fn of(
        assembly: &crate::model::Assembly,
        overrides: &SpecOverrides<'_>,
    ) -> Result<TestSpec, SpecError> {
        let names = assembly.channel_names();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let doc = assembly.test_doc().cloned().unwrap_or_default();
        let mut spec = TestSpec::for_assembly(&doc, assembly).map_err(|e| {
            SpecError::File(miette::Report::new(e).with_source_code(assembly.source().clone()))
        })?;
        if !overrides.control.is_empty() {
            if let Some(c) = overrides
                .control
                .iter()
                .find(|c| !names.contains(&c.as_str()))
            {
                return Err(SpecError::UnknownControl {
                    name: c.clone(),
                    known: names.join(", "),
                });
            }
            spec.control = overrides.control.to_vec();
            if overrides.strategy.is_none() {
                spec.strategy = if spec.control.len() > 1 {
                    Strategy::Average
                } else {
                    Strategy::Single
                };
            }
        }
        if let Some(s) = overrides.strategy {
            spec.strategy = s;
        }
        if let Some(t) = overrides.duration_s {
            if t.is_nan() || t <= 0.0 {
                return Err(SpecError::Duration(t));
            }
            spec.duration_s = t;
        }
        Ok(spec)
    }

    /// Table 4.4 with the default limits for `model`.
    pub fn table_4_4(model: &Model) -> TestSpec {
        TestSpec::from_doc(&TestDoc::default(), model).expect("Table 4.4 defaults are valid")
    }

    /// Validate a `[test]` part. Unknown control channels, a band beyond Nyquist, breakpoints
    /// not increasing, non-positive levels, an abort band inside the alarm band and frames per
    /// loop below 1 are errors that point at the value.
    pub fn from_doc(doc: &TestDoc, model: &Model) -> Result<TestSpec, ModelError> {
        let names: Vec<&str> = model.channels.iter().map(|c| c.name.as_str()).collect();
        TestSpec::from_doc_for(doc, &model.shaker, &names)
    }

    /// [`TestSpec::from_doc`] for any structure: its `shaker` and channel labels (the hybrid
    /// FE model's channels are table points as well as lumped nodes).
    pub fn from_doc_for(
        doc: &TestDoc,
        shaker: &Shaker,
        channels: &[&str],
    ) -> Result<TestSpec, ModelError> {
        let breakpoints = reference_of(doc)?;
        let (bandwidth_hz, lines, fs) = analysis_band_of(doc, &breakpoints)?;
        let (alarm_db, abort_db) = tolerance_bands_of(doc, breakpoints.len())?;
        let (control, strategy) = control_of(doc, channels)?;
        let df = bandwidth_hz / lines as f64;
        let drive_filter = drive_filter_of(doc, df, bandwidth_hz, fs)?;
        let (amplifier, limits) = limits_of(doc, shaker)?;
        let (start_level_db, level_step_db, duration_s) = level_schedule_of(doc)?;
        // Table 4.4's slopes belong to its default profile; a profile given without slopes is
        // zero outside its breakpoints.
        let (dflt_initial, dflt_final) = if doc.reference.is_none() {
            (Some(0.0), Some(-70.0))
        } else {
            (None, None)
        };
        let slope = |v: &Option<SQ>, what: &str, dflt: Option<f64>| match v {
            None => Ok(dflt),
            Some(x) => q(x, Dimension::DbPerOctave, what).map(Some),
        };
        let (grms_alarm, grms_abort) = grms_limits_of(doc)?;
        let spec = TestSpec {
            breakpoints,
            initial_slope_db_oct: slope(&doc.initial_slope, "[test] initial_slope", dflt_initial)?,
            final_slope_db_oct: slope(&doc.final_slope, "[test] final_slope", dflt_final)?,
            bandwidth_hz,
            lines,
            frames_per_loop: count(&doc.frames_per_loop, "frames per loop", 4, 1)?,
            discount_exponent: count(&doc.discount_exponent, "discount exponent", 3, 0)? as u32,
            alarm_db,
            abort_db,
            alarm_lines: count(&doc.alarm_lines, "alarm lines", 10, 1)?,
            abort_lines: count(&doc.abort_lines, "abort lines", 20, 1)?,
            grms_alarm,
            grms_abort,
            start_level_db,
            level_step_db,
            duration_s,
            control,
            strategy,
            fast_initial_eq: doc.fast_initial_eq.unwrap_or(true),
            max_loops_per_level: count(&doc.max_loops_per_level, "max loops per level", 0, 0)?,
            measure_loops: count(&doc.measure_loops, "measure loops", 32, 1)?,
            drive_filter,
            limits,
            amplifier,
        };
        if spec.reference_grms() <= 0.0 {
            return Err(inv(
                format!(
                    "the reference is zero on every control line ({} to {} Hz): give breakpoints that span a line, or slopes",
                    spec.df(),
                    spec.bandwidth_hz
                ),
                doc.reference.as_ref().map_or(0..0, |r| r.span()),
                "no control line inside",
            ));
        }
        Ok(spec)
    }
}

/// The file's error at `span` with `label` ([`ModelError::Invalid`]).
fn inv(message: String, span: Range<usize>, label: &str) -> ModelError {
    ModelError::Invalid {
        message,
        span: sp(span),
        label: label.to_string(),
    }
}

/// An optional quantity of dimension `dim`, `dflt` when absent.
fn num(v: &Option<SQ>, dim: Dimension, what: &str, dflt: f64) -> Result<f64, ModelError> {
    v.as_ref().map_or(Ok(dflt), |x| q(x, dim, what))
}

/// An optional count of at least `min`, `dflt` when absent.
fn count(
    v: &Option<serde_spanned::Spanned<i64>>,
    what: &str,
    dflt: i64,
    min: i64,
) -> Result<usize, ModelError> {
    match v {
        None => Ok(dflt as usize),
        Some(x) if *x.get_ref() >= min => Ok(*x.get_ref() as usize),
        Some(x) => Err(inv(
            format!("{what} must be at least {min}, found {}", x.get_ref()),
            x.span(),
            "too small",
        )),
    }
}

/// The reference's breakpoints (Hz, (m/s²)²/Hz), increasing, or Table 4.4's flat 0.001 g²/Hz.
fn reference_of(doc: &TestDoc) -> Result<Vec<(f64, f64)>, ModelError> {
    Ok(match &doc.reference {
        None => vec![(10.0, 0.001 * G * G), (2000.0, 0.001 * G * G)],
        Some(r) => {
            let mut out = Vec::new();
            for pt in r.get_ref() {
                if pt.get_ref().len() != 2 {
                    return Err(inv(
                        "a reference breakpoint is [frequency, PSD]".into(),
                        pt.span(),
                        "expected two values",
                    ));
                }
                let f = q(
                    &pt.get_ref()[0],
                    Dimension::Frequency,
                    "[test] reference breakpoint frequency",
                )?;
                let p = q(
                    &pt.get_ref()[1],
                    Dimension::AccelPsd,
                    "[test] reference breakpoint level",
                )?;
                if f <= 0.0 {
                    return Err(inv(
                        format!("reference breakpoint frequency must be positive, found {f} Hz"),
                        pt.get_ref()[0].span(),
                        "not positive",
                    ));
                }
                if p <= 0.0 {
                    return Err(inv(
                        format!("reference PSD level must be positive, found {p}"),
                        pt.get_ref()[1].span(),
                        "zero or negative PSD",
                    ));
                }
                if let Some(&(fp, _)) = out.last()
                    && f <= fp
                {
                    return Err(inv(
                        format!(
                            "reference breakpoints must increase in frequency: {f} Hz after {fp} Hz"
                        ),
                        pt.span(),
                        "not increasing",
                    ));
                }
                out.push((f, p));
            }
            if out.is_empty() {
                return Err(inv(
                    "the reference has no breakpoints".into(),
                    r.span(),
                    "empty",
                ));
            }
            out
        }
    })
}

/// The analysis band: bandwidth (Hz), lines and the sample rate 2.56 × bandwidth; the
/// reference must lie inside it.
fn analysis_band_of(
    doc: &TestDoc,
    breakpoints: &[(f64, f64)],
) -> Result<(f64, usize, f64), ModelError> {
    let bandwidth_hz = num(
        &doc.bandwidth,
        Dimension::Frequency,
        "[test] bandwidth",
        2000.0,
    )?;
    if bandwidth_hz <= 0.0 {
        return Err(inv(
            "bandwidth must be positive".into(),
            doc.bandwidth.as_ref().unwrap().span(),
            "not positive",
        ));
    }
    let bw_span = || doc.bandwidth.as_ref().map_or(0..0, |x| x.span());
    if bandwidth_hz > MAX_BANDWIDTH_HZ {
        return Err(inv(
            format!(
                "`bandwidth` {bandwidth_hz} Hz is above the {MAX_BANDWIDTH_HZ} Hz a random test can have here (controllers stop at 20-50 kHz, and above about 50 kHz the model's control response falls below round-off)"
            ),
            bw_span(),
            "above 50 kHz",
        ));
    }
    let lines = count(&doc.lines, "lines", 400, 2)?;
    let fs = 2.56 * bandwidth_hz;
    // The reference's own band must hold a control line: with lines Δf apart and none between
    // the first and the last breakpoint the test would control only what a slope extends.
    let df = bandwidth_hz / lines as f64;
    let (f0, fl) = (breakpoints[0].0, breakpoints.last().unwrap().0);
    let first_line = (f0 / df * (1.0 - 1e-12)).ceil().max(1.0) * df;
    if first_line > fl * (1.0 + 1e-12) {
        let span = match (&doc.bandwidth, &doc.lines, &doc.reference) {
            (Some(b), _, _) => b.span(),
            (None, Some(l), _) => l.span(),
            (None, None, Some(r)) => r.span(),
            (None, None, None) => 0..0,
        };
        return Err(inv(
            format!(
                "`bandwidth` {bandwidth_hz} Hz over `lines` {lines} puts the control lines {df} Hz apart: none falls within the reference's {f0} to {fl} Hz (the nearest is at {first_line} Hz)"
            ),
            span,
            "no control line within the reference",
        ));
    }
    if let Some(r) = &doc.reference {
        let fmax = breakpoints.last().unwrap().0;
        if fmax > bandwidth_hz {
            return Err(inv(
                format!(
                    "the reference extends to {fmax} Hz, beyond the {bandwidth_hz} Hz bandwidth (Nyquist {} Hz at fs = {fs} Hz)",
                    fs / 2.0
                ),
                r.span(),
                "beyond the analysis band",
            ));
        }
    }
    Ok((bandwidth_hz, lines, fs))
}

/// The alarm and abort bands, ±dB, one value or one per breakpoint; the abort band outside
/// the alarm band.
fn tolerance_bands_of(
    doc: &TestDoc,
    n_breakpoints: usize,
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let band = |v: &Option<OneOrMany>, what: &str, dflt: f64| -> Result<Vec<f64>, ModelError> {
        let Some(v) = v else { return Ok(vec![dflt]) };
        let items: Vec<Quantity> = match v.get_ref() {
            QuantityOrList::One(x) => vec![x.clone()],
            QuantityOrList::Many(xs) => {
                if xs.len() != n_breakpoints {
                    return Err(inv(
                        format!(
                            "{what}: one value per breakpoint ({}) expected",
                            n_breakpoints
                        ),
                        v.span(),
                        "wrong count",
                    ));
                }
                xs.clone()
            }
        };
        let mut vals = Vec::new();
        for x in items {
            let val = q(
                &serde_spanned::Spanned::new(v.span(), x),
                Dimension::Decibel,
                what,
            )?;
            if val <= 0.0 {
                return Err(inv(
                    format!("{what} must be a positive ±dB half-width, found {val}"),
                    v.span(),
                    "not positive",
                ));
            }
            vals.push(val);
        }
        Ok(vals)
    };
    let alarm_db = band(&doc.alarm, "alarm band", 3.0)?;
    let abort_db = band(&doc.abort, "abort band", 6.0)?;
    let n = alarm_db.len().max(abort_db.len());
    for i in 0..n {
        let a = alarm_db[i.min(alarm_db.len() - 1)];
        let b = abort_db[i.min(abort_db.len() - 1)];
        if b <= a {
            let span = doc
                .abort
                .as_ref()
                .or(doc.alarm.as_ref())
                .map_or(0..0, |x| x.span());
            return Err(inv(
                format!("the abort band (±{b} dB) must lie outside the alarm band (±{a} dB)"),
                span,
                "abort band inside the alarm band",
            ));
        }
    }
    Ok((alarm_db, abort_db))
}

/// The control channels (among `channels`; default 8, else the first) and their strategy.
fn control_of(doc: &TestDoc, channels: &[&str]) -> Result<(Vec<String>, Strategy), ModelError> {
    let mut control = vec!["8".to_string()];
    if let Some(c) = &doc.control {
        control.clear();
        for ch in c.get_ref() {
            if !channels.contains(&ch.get_ref().as_str()) {
                return Err(ModelError::UnknownNode {
                    name: ch.get_ref().clone(),
                    context: "the control channels (no such channel)".into(),
                    known: channels.join(", "),
                    span: sp(ch.span()),
                });
            }
            control.push(ch.get_ref().clone());
        }
        if control.is_empty() {
            return Err(inv("no control channel given".into(), c.span(), "empty"));
        }
    } else if !channels.contains(&"8") {
        control = vec![channels.first().map(|c| c.to_string()).unwrap_or_default()];
    }
    let strategy = match doc.strategy.as_ref().map(|s| s.get_ref().as_str()) {
        None => {
            if control.len() > 1 {
                Strategy::Average
            } else {
                Strategy::Single
            }
        }
        Some("single") => Strategy::Single,
        Some("average") => Strategy::Average,
        Some("maximum") | Some("extremal") => Strategy::Maximum,
        Some(o) => {
            return Err(inv(
                format!("unknown control strategy `{o}`"),
                doc.strategy.as_ref().unwrap().span(),
                "expected single, average or maximum",
            ));
        }
    };
    Ok((control, strategy))
}

/// The drive's band-pass filter (Butterworth, `order`, corners in Hz), or none.
fn drive_filter_of(
    doc: &TestDoc,
    df: f64,
    bandwidth_hz: f64,
    fs: f64,
) -> Result<Option<DriveFilter>, ModelError> {
    Ok(match &doc.drive_filter {
        Some(d) if d.enabled == Some(false) => None,
        d => {
            let order = d
                .as_ref()
                .map_or(Ok(4), |d| count(&d.order, "drive filter order", 4, 1))?;
            let low = d.as_ref().map_or(Ok(0.5 * df), |d| {
                num(
                    &d.low,
                    Dimension::Frequency,
                    "[test.drive_filter] low",
                    0.5 * df,
                )
            })?;
            let high = d.as_ref().map_or(Ok(1.2 * bandwidth_hz), |d| {
                num(
                    &d.high,
                    Dimension::Frequency,
                    "[test.drive_filter] high",
                    1.2 * bandwidth_hz,
                )
            })?;
            if !(0.0 < low && low < high && high < fs / 2.0) {
                let span = d
                    .as_ref()
                    .and_then(|d| d.high.as_ref().or(d.low.as_ref()))
                    .map_or(0..0, |x| x.span());
                return Err(inv(
                    format!(
                        "drive filter corners must satisfy 0 < low < high < Nyquist ({} Hz); found {low} and {high} Hz",
                        fs / 2.0
                    ),
                    span,
                    "bad corners",
                ));
            }
            Some(DriveFilter {
                order,
                low_hz: low,
                high_hz: high,
            })
        }
    })
}

/// The test's amplifier (if it names one) and the rig's limits on the shaker with it.
fn limits_of(doc: &TestDoc, shaker: &Shaker) -> Result<(Option<Preset>, Limits), ModelError> {
    let lim_doc = doc.limits.as_ref();
    let amplifier = match lim_doc.and_then(|l| l.amplifier.as_ref()) {
        None => None,
        Some(a) => Some(Preset::by_name(a.get_ref()).ok_or_else(|| {
            inv(
                format!("unknown amplifier `{}`", a.get_ref()),
                a.span(),
                "expected TA130 or TA360",
            )
        })?),
    };
    let shaker = match amplifier {
        None => shaker.clone(),
        Some(p) => shaker.with_amplifier(p),
    };
    let mut limits = Limits::of_shaker(&shaker);
    if let Some(l) = lim_doc {
        let opt = |v: &Option<SQ>, dim, what: &str| -> Result<Option<f64>, ModelError> {
            match v {
                None => Ok(None),
                Some(x) => {
                    let val = q(x, dim, what)?;
                    if val > 0.0 {
                        Ok(Some(val))
                    } else {
                        Err(inv(
                            format!("{what} must be positive, found {val}"),
                            x.span(),
                            "not positive",
                        ))
                    }
                }
            }
        };
        limits.drive_rms = opt(
            &l.drive_rms,
            Dimension::Acceleration,
            "[test.limits] drive_rms",
        )?;
        limits.drive_peak = opt(
            &l.drive_peak,
            Dimension::Acceleration,
            "[test.limits] drive_peak",
        )?;
        if let Some(v) = opt(
            &l.controller_output_peak,
            Dimension::Voltage,
            "controller output peak",
        )? {
            limits.controller_output_peak = v;
        }
        if let Some(v) = opt(&l.crest_factor, Dimension::Ratio, "crest factor")? {
            limits.crest_factor = v;
        }
        limits.drive_clipping = l.drive_clipping.unwrap_or(false);
    }
    Ok((amplifier, limits))
}

/// The level schedule: start level and level step (dB) and the test time at full level (s).
fn level_schedule_of(doc: &TestDoc) -> Result<(f64, f64, f64), ModelError> {
    let start_level_db = num(
        &doc.start_level,
        Dimension::Decibel,
        "[test] start_level",
        -12.0,
    )?;
    let level_step_db = num(
        &doc.level_step,
        Dimension::Decibel,
        "[test] level_step",
        3.0,
    )?;
    if start_level_db > 0.0 {
        return Err(inv(
            "the start level must be at or below full level (≤ 0 dB)".into(),
            doc.start_level.as_ref().unwrap().span(),
            "above full level",
        ));
    }
    if level_step_db <= 0.0 && start_level_db < 0.0 {
        return Err(inv(
            "the level step must be positive".into(),
            doc.level_step.as_ref().map_or(0..0, |x| x.span()),
            "not positive",
        ));
    }
    let duration_s = num(&doc.duration, Dimension::Time, "[test] duration", 300.0)?;
    if duration_s <= 0.0 {
        return Err(inv(
            "the test duration must be positive".into(),
            doc.duration.as_ref().unwrap().span(),
            "not positive",
        ));
    }
    Ok((start_level_db, level_step_db, duration_s))
}

/// The Grms alarm and abort, the abort above the alarm.
fn grms_limits_of(doc: &TestDoc) -> Result<(GrmsLimit, GrmsLimit), ModelError> {
    let grms_alarm = grms_limit(&doc.grms_alarm, "Grms alarm", GrmsLimit::DEFAULT_ALARM)?;
    let grms_abort = grms_limit(&doc.grms_abort, "Grms abort", GrmsLimit::DEFAULT_ABORT)?;
    match (grms_alarm, grms_abort) {
        (GrmsLimit::RelativeDb(a), GrmsLimit::RelativeDb(b))
        | (GrmsLimit::Absolute(a), GrmsLimit::Absolute(b))
            if b <= a =>
        {
            let span = doc
                .grms_abort
                .as_ref()
                .or(doc.grms_alarm.as_ref())
                .map_or(0..0, |x| x.span());
            return Err(inv(
                format!(
                    "the Grms abort level ({}) must lie above the Grms alarm level ({})",
                    grms_abort.describe(),
                    grms_alarm.describe()
                ),
                span,
                "abort at or below the alarm",
            ));
        }
        _ => {}
    }
    Ok((grms_alarm, grms_abort))
}

/// A Grms alarm or abort level from the file: a level in dB is relative to the reference
/// (`"+6 dB"`), anything else an acceleration (`"4.0 g"`); a bare number is refused (is it dB or
/// g?). Both must be positive.
fn grms_limit(v: &Option<SQ>, what: &str, dflt: GrmsLimit) -> Result<GrmsLimit, ModelError> {
    let Some(x) = v else { return Ok(dflt) };
    let relative = matches!(x.get_ref(), Quantity::Text(t)
        if crate::units::parse_with_unit(t, Dimension::Decibel).is_ok());
    let (limit, val) = if relative {
        let db = q(x, Dimension::Decibel, what)?;
        (GrmsLimit::RelativeDb(db), db)
    } else {
        let a = q(
            x,
            Dimension::Acceleration,
            &format!("{what} (dB re the reference, or g)"),
        )?;
        (GrmsLimit::Absolute(a), a)
    };
    if val <= 0.0 {
        return Err(ModelError::Invalid {
            message: format!(
                "{what} must be positive (dB above the reference, or g rms), found {val}"
            ),
            span: sp(x.span()),
            label: "not positive".into(),
        });
    }
    Ok(limit)
}

/// What the command line changes in a file's test ([`TestSpec::of`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct SpecOverrides<'a> {
    /// Control channels (empty: the file's); with more than one and no strategy, the average.
    pub control: &'a [String],
    /// Control strategy.
    pub strategy: Option<Strategy>,
    /// Test time at full level, s.
    pub duration_s: Option<f64>,
}

/// Why [`TestSpec::of`] refused.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The file's `[test]` (the report points into the file).
    #[error("{0:?}")]
    File(miette::Report),
    /// An override names no channel.
    #[error("unknown channel `{name}` (known: {known})")]
    UnknownControl {
        /// The name given.
        name: String,
        /// The channels there are.
        known: String,
    },
    /// A duration that is not positive.
    #[error("the test time must be positive, found {0} s")]
    Duration(f64),
}
