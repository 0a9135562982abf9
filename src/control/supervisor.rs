//! The supervisor: the controller's safety and schedule logic (thesis §4.2.3, Table 4.4). Each
//! loop it measures the control error against the tolerance bands, checks every rig limit,
//! raises alarms, and decides: continue, step the level up, complete, or abort (and ramp down).
//!
//! Contract. Tolerance checks use C^E and start at the second loop of each level (the first
//! loop's C^E is one raw estimate); open loop has none. The rig's limits are checked every loop,
//! the pre-test's included, in this order, and the first exceeded aborts: the armature
//! acceleration (only where `[test.limits]` sets it), then on the physical drive path the
//! controller's output, the amplifier's voltage (rms, k·σ), current (rms, k·σ) and apparent
//! power, then the shaker's force (rms, k·σ), stroke (2k·σ) and velocity (k·σ). After them come
//! the abort band (lines outside it) and the Grms abort. Each check is a [`LimitReading`] in the
//! display units of a test engineer (V, A, VA, lbf, in, in/s, g).
//!
//! The Grms alarm and abort compare the control's Grms with [`GrmsLimit::at`] the reference's
//! Grms at the loop's level (relative levels follow the level; absolute ones do not). The
//! pre-test is checked the same way against its own level ([`Supervisor::pretest_grms`]).
//! Lines where the reference is zero (a profile without slopes) carry no control error.

use serde::Serialize;

use super::analyzer::LoopFigures;
use super::spec::{GrmsLimit, Limits, TestSpec};
use crate::math;
use crate::model::DriveKind;
use crate::units::{G, INCH, LBF, db_power};

/// One limit's value in one loop, display units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitReading {
    /// Key, e.g. `amplifier_current_rms`.
    pub name: &'static str,
    /// What it is, in words (for messages).
    #[serde(skip)]
    pub what: String,
    /// The value compared with the rating.
    pub value: f64,
    /// The rating.
    pub rating: f64,
    /// Unit of both.
    pub unit: &'static str,
    /// The loop's sample peak beside a k·σ value (reported, never compared).
    pub sample_peak: Option<f64>,
}

impl LimitReading {
    /// Margin to the rating, % of the rating (negative: exceeded).
    pub fn margin_pct(&self) -> f64 {
        100.0 * (self.rating - self.value) / self.rating
    }
}

/// The control error of one loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Largest |10 log10(C^E/R)|, dB.
    pub error_max_db: f64,
    /// rms over the lines, dB.
    pub error_rms_db: f64,
    /// Lines outside the alarm band.
    pub lines_out_alarm: usize,
    /// Lines outside the abort band.
    pub lines_out_abort: usize,
    /// Grms of C^E, m/s².
    pub control_grms: f64,
}

/// What the run does next.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Another loop at this level.
    Continue,
    /// Step the level to `to_db`: the drive scales by the power ratio `gain`.
    StepLevel {
        /// New level, dB.
        to_db: f64,
        /// Power ratio new/old.
        gain: f64,
    },
    /// Full level held for the test time.
    Complete,
    /// Stop: the reason (ramped down).
    Abort(String),
}

/// The supervisor's state.
pub struct Supervisor {
    lim: Limits,
    kind: DriveKind,
    open_loop: bool,
    alarm: Vec<f64>,
    abort: Vec<f64>,
    alarm_lines: usize,
    abort_lines: usize,
    alarm_db: f64,
    abort_db: f64,
    grms_alarm: GrmsLimit,
    grms_abort: GrmsLimit,
    /// The reference's Grms at full level, m/s².
    reference_grms: f64,
    level_step_db: f64,
    max_loops_per_level: usize,
    timeout: usize,
    /// Level of the coming loop, dB re full.
    pub level_db: f64,
    /// Loops run at this level.
    pub loops_at_level: usize,
    /// Loops run at full level.
    pub full_level_loops: usize,
    /// Loops at full level the test time needs.
    pub full_needed: usize,
    /// First loop at full level with every line inside the alarm band.
    pub loops_to_tolerance: Option<usize>,
    /// Whether full level was reached.
    pub full_level_reached: bool,
}

/// Power ratio of a level in dB.
pub fn level(db: f64) -> f64 {
    math::powf(10.0, db / 10.0)
}

impl Supervisor {
    /// Start at `start_db` for `spec` on a rig driven by `kind`; `timeout` loops to equalize a
    /// level.
    pub fn new(
        spec: &TestSpec,
        kind: DriveKind,
        open_loop: bool,
        start_db: f64,
        timeout: usize,
    ) -> Supervisor {
        let freqs = spec.line_freqs();
        Supervisor {
            lim: spec.limits,
            kind,
            open_loop,
            alarm: freqs
                .iter()
                .map(|&f| spec.band_at(&spec.alarm_db, f))
                .collect(),
            abort: freqs
                .iter()
                .map(|&f| spec.band_at(&spec.abort_db, f))
                .collect(),
            alarm_lines: spec.alarm_lines,
            abort_lines: spec.abort_lines,
            alarm_db: spec.alarm_db[0],
            abort_db: spec.abort_db[0],
            grms_alarm: spec.grms_alarm,
            grms_abort: spec.grms_abort,
            reference_grms: spec.reference_grms(),
            level_step_db: spec.level_step_db,
            max_loops_per_level: spec.max_loops_per_level,
            timeout,
            level_db: start_db,
            loops_at_level: 0,
            full_level_loops: 0,
            full_needed: (spec.duration_s / spec.loop_seconds()).ceil() as usize,
            loops_to_tolerance: None,
            full_level_reached: start_db >= 0.0,
        }
    }

    /// Whether this loop's tolerance checks apply (the second loop of a level on, closed loop).
    pub fn checks(&self) -> bool {
        self.loops_at_level > 1 && !self.open_loop
    }

    /// The control error of C^E `ce` against the reference at the level `r_level`, per line
    /// 10·log10(C^E/R), and the lines outside the bands; `df` the line spacing. Lines where the
    /// reference is zero are left out (no error there).
    pub fn tolerance(&self, ce: &[f64], r_level: &[f64], df: f64) -> Tolerance {
        // (error dB, alarm half-width, abort half-width) of every controlled line.
        let errs: Vec<(f64, f64, f64)> = ce
            .iter()
            .zip(r_level)
            .zip(self.alarm.iter().zip(&self.abort))
            .filter(|((_, r), _)| **r > 0.0)
            .map(|((c, r), (a, b))| (db_power(c / r), *a, *b))
            .collect();
        let lines = errs.len().max(1);
        Tolerance {
            error_max_db: errs.iter().fold(0.0f64, |m, e| m.max(e.0.abs())),
            error_rms_db: (errs.iter().map(|e| e.0 * e.0).sum::<f64>() / lines as f64).sqrt(),
            lines_out_alarm: errs.iter().filter(|e| e.0.abs() > e.1).count(),
            lines_out_abort: errs.iter().filter(|e| e.0.abs() > e.2).count(),
            control_grms: (ce.iter().sum::<f64>() * df).sqrt(),
        }
    }

    /// The reference's Grms at `level_db`, m/s².
    pub fn reference_grms_at(&self, level_db: f64) -> f64 {
        self.reference_grms * math::powf(10.0, level_db / 20.0)
    }

    /// The Grms alarm and abort levels at `level_db`, m/s².
    pub fn grms_levels(&self, level_db: f64) -> (f64, f64) {
        let r = self.reference_grms_at(level_db);
        (self.grms_alarm.at(r), self.grms_abort.at(r))
    }

    /// What a Grms level says: `2.99 Grms (+6.5 dB re the reference's 1.414 Grms)`.
    fn grms_words(&self, limit: &GrmsLimit, value: f64, level_db: f64) -> String {
        match limit {
            GrmsLimit::RelativeDb(db) => format!(
                "{:.3} Grms ({db:+.1} dB re the reference's {:.3} Grms at {level_db:+.1} dB)",
                value / G,
                self.reference_grms_at(level_db) / G
            ),
            GrmsLimit::Absolute(_) => format!("{:.2} Grms", value / G),
        }
    }

    /// The pre-test's Grms check: the control's Grms `grms` (m/s², the loop's raw estimate) of
    /// a pre-test loop at `level_db` against the alarm and abort levels at that level. Returns
    /// the alarms and, if the abort level is exceeded, the abort message.
    pub fn pretest_grms(&self, grms: f64, level_db: f64) -> (Vec<String>, Option<String>) {
        let (alarm, abort) = self.grms_levels(level_db);
        let mut alarms = Vec::new();
        if grms > alarm {
            alarms.push(format!(
                "pre-test control {:.3} Grms above the {} alarm",
                grms / G,
                self.grms_words(&self.grms_alarm, alarm, level_db)
            ));
        }
        let stop = (grms > abort).then(|| {
            format!(
                "pre-test control {:.3} Grms exceeds the {} abort level in the pre-test at {level_db:+.1} dB (expected {:.3} Grms)",
                grms / G,
                self.grms_words(&self.grms_abort, abort, level_db),
                self.reference_grms_at(level_db) / G
            )
        });
        (alarms, stop)
    }

    /// The alarms this loop raises.
    pub fn alarms(&self, t: &Tolerance) -> Vec<String> {
        let mut alarms = Vec::new();
        if self.checks() && t.lines_out_alarm >= self.alarm_lines {
            alarms.push(format!(
                "{} lines outside the ±{:.1} dB alarm band",
                t.lines_out_alarm, self.alarm_db
            ));
        }
        let (grms_alarm, _) = self.grms_levels(self.level_db);
        if t.control_grms > grms_alarm {
            alarms.push(format!(
                "control {:.3} Grms above the {} alarm",
                t.control_grms / G,
                self.grms_words(&self.grms_alarm, grms_alarm, self.level_db)
            ));
        }
        alarms
    }

    /// Every rig limit's reading for the loop's figures, in check order (see the module doc).
    pub fn readings(&self, f: &LoopFigures) -> Vec<LimitReading> {
        let l = &self.lim;
        let k = l.crest_factor;
        let mut out = Vec::new();
        let mut push = |name, what: String, value, rating, unit, sample_peak| {
            out.push(LimitReading {
                name,
                what,
                value,
                rating,
                unit,
                sample_peak,
            })
        };
        if let Some(r) = l.drive_rms {
            push(
                "armature_acceleration_rms",
                "armature acceleration".into(),
                f.armature_rms / G,
                r / G,
                "g rms",
                None,
            );
        }
        if let Some(p) = l.drive_peak {
            push(
                "armature_acceleration_peak",
                "armature acceleration peak".into(),
                f.armature_peak / G,
                p / G,
                "g",
                None,
            );
        }
        if self.kind == DriveKind::Voltage {
            push(
                "controller_output_peak",
                format!("controller output {k}σ"),
                k * f.drive_rms,
                l.controller_output_peak,
                "V",
                Some(f.drive_peak),
            );
            push(
                "amplifier_voltage_rms",
                "amplifier voltage".into(),
                f.amp_voltage_rms,
                l.amplifier_voltage_rms,
                "V rms",
                None,
            );
            push(
                "amplifier_voltage_peak",
                format!("amplifier voltage {k}σ"),
                k * f.amp_voltage_rms,
                l.amplifier_voltage_peak,
                "V",
                Some(f.amp_voltage_sample_peak),
            );
            push(
                "amplifier_current_rms",
                "amplifier current".into(),
                f.current_rms,
                l.amplifier_current_rms,
                "A rms",
                None,
            );
            push(
                "amplifier_current_peak",
                format!("amplifier current {k}σ"),
                k * f.current_rms,
                l.amplifier_current_peak,
                "A",
                Some(f.current_sample_peak),
            );
            push(
                "amplifier_power",
                "amplifier apparent power".into(),
                f.power(),
                l.amplifier_power,
                "VA",
                None,
            );
        }
        push(
            "force_rms",
            "shaker force".into(),
            f.force_rms / LBF,
            l.force_rms / LBF,
            "lbf rms",
            None,
        );
        push(
            "force_peak",
            format!("shaker force {k}σ"),
            k * f.force_rms / LBF,
            l.force_peak / LBF,
            "lbf",
            (self.kind == DriveKind::Voltage).then_some(f.force_sample_peak / LBF),
        );
        push(
            "stroke_pp",
            "stroke".into(),
            f.stroke_pp / INCH,
            l.stroke_pp / INCH,
            "in pk-pk",
            (self.kind == DriveKind::Voltage).then_some(f.stroke_sample_pp / INCH),
        );
        push(
            "velocity_peak",
            format!("armature velocity {k}σ"),
            k * f.velocity_rms / INCH,
            l.velocity_peak / INCH,
            "in/s",
            (self.kind == DriveKind::Voltage).then_some(f.velocity_sample_peak / INCH),
        );
        out
    }

    /// The abort message of the first exceeded rig limit, if any; `at` says where.
    pub fn limit_exceeded(&self, readings: &[LimitReading], at: &str) -> Option<String> {
        readings
            .iter()
            .find(|r| r.value > r.rating)
            .map(|r| Self::message(r, at))
    }

    /// The message of every exceeded rig limit, in check order.
    pub fn all_exceeded(&self, readings: &[LimitReading], at: &str) -> Vec<String> {
        readings
            .iter()
            .filter(|r| r.value > r.rating)
            .map(|r| Self::message(r, at))
            .collect()
    }

    /// What an exceeded limit says.
    fn message(r: &LimitReading, at: &str) -> String {
        // The messages of the thesis-era checks are kept word for word.
        match r.name {
            "armature_acceleration_rms" => format!(
                "drive limit: armature acceleration {:.2} g rms exceeds the {:.2} g rms drive limit {at}",
                r.value, r.rating
            ),
            "armature_acceleration_peak" => format!(
                "drive limit: armature acceleration peak {:.2} g exceeds the {:.2} g peak limit {at}",
                r.value, r.rating
            ),
            "force_rms" => format!(
                "shaker force {:.0} lbf rms exceeds the {:.0} lbf rms random rating {at}",
                r.value, r.rating
            ),
            "force_peak" => format!(
                "{} {:.0} lbf exceeds the {:.0} lbf sine peak rating {at}",
                r.what, r.value, r.rating
            ),
            "stroke_pp" => format!(
                "stroke {:.3} in pk-pk exceeds the {:.2} in limit {at}",
                r.value, r.rating
            ),
            _ => format!(
                "{} {:.4} {} exceeds the {:.4} {} rating {at}",
                r.what, r.value, r.unit, r.rating, r.unit
            ),
        }
    }

    /// The decision after loop `index` (its tolerance `t` and limit readings).
    pub fn decide(&mut self, index: usize, t: &Tolerance, readings: &[LimitReading]) -> Decision {
        let at = format!("in loop {index} at {:+.1} dB", self.level_db);
        let checks = self.checks();
        let (_, grms_abort) = self.grms_levels(self.level_db);
        let abort = self.limit_exceeded(readings, &at).or_else(|| {
            if checks && t.lines_out_abort >= self.abort_lines {
                Some(format!(
                    "abort band: {} lines outside ±{:.1} dB (limit {} lines) {at}",
                    t.lines_out_abort, self.abort_db, self.abort_lines
                ))
            } else if t.control_grms > grms_abort && !self.open_loop {
                Some(format!(
                    "control {:.3} Grms exceeds the {} abort level {at}",
                    t.control_grms / G,
                    self.grms_words(&self.grms_abort, grms_abort, self.level_db)
                ))
            } else {
                None
            }
        });
        if let Some(r) = abort {
            return Decision::Abort(format!("{r}; ramped down"));
        }
        let in_tol = t.lines_out_alarm == 0 && (self.loops_at_level > 1 || self.open_loop);
        if self.level_db >= 0.0 {
            self.full_level_reached = true;
            self.full_level_loops += 1;
            if in_tol && self.loops_to_tolerance.is_none() && !self.open_loop {
                self.loops_to_tolerance = Some(index);
            }
            if self.full_level_loops >= self.full_needed {
                return Decision::Complete;
            }
        } else if in_tol
            || (self.max_loops_per_level > 0 && self.loops_at_level >= self.max_loops_per_level)
        {
            let new = (self.level_db + self.level_step_db).min(0.0);
            let gain = level(new - self.level_db);
            self.level_db = new;
            self.loops_at_level = 0;
            return Decision::StepLevel { to_db: new, gain };
        } else if self.loops_at_level >= self.timeout {
            return Decision::Abort(format!(
                "could not equalize: {} lines still outside the ±{:.1} dB alarm band after {} loops {at}; ramped down",
                t.lines_out_alarm, self.alarm_db, self.loops_at_level
            ));
        }
        Decision::Continue
    }
}
