//! `slipsim spec`: the effective random test of a file (issue #22, item 6), printed before
//! anyone runs it: the reference's breakpoints and slopes, the band and lines, its Grms and the
//! armature motion it asks for (rms and k·σ peaks of velocity and displacement, from the
//! reference PSD divided by (2πf)² and (2πf)⁴ over the control lines), the tolerances, the rig's
//! limits and the level schedule, pre-test included. The same [`super::common::spec_for`] as
//! `slipsim run`, so `--control`, `--strategy`, `--duration` and `--shaker` mean the same.
//!
//! Then the shaker performance check (issue 32, item 4): the equalized drive in closed form on
//! the model ([`slipsim::control::demand::feasibility`], the advisor's computation) against
//! every rating the run's supervisor checks, the rigid-body force M·a beside the force, what a
//! slope beyond the breakpoints adds, and a verdict line; exit 3 when a rating is exceeded.

use std::f64::consts::PI;

use serde::Serialize;

use super::common::spec_for;
use super::common::{ModelArgs, ShakerArgs, to_json};
use super::error::{CliError, CliResult};
use slipsim::control::demand::{self, Check, Feasibility};
use slipsim::control::{RunOptions, SlopeExtension, TestSpec};
use slipsim::model::DriveKind;
use slipsim::units::{G, INCH, LB, LBF};

/// Arguments of `slipsim spec`.
#[derive(Debug, Clone, clap::Args)]
pub struct SpecArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    /// Control channel(s), e.g. `8` or `7,9` (overrides the file, as in `run`).
    #[arg(long, value_delimiter = ',')]
    pub control: Vec<String>,
    /// How several control channels combine (as in `run`).
    #[arg(long, value_enum)]
    pub strategy: Option<super::common::StrategyArg>,
    /// Test time at full level (overrides the file) with its unit, e.g. `30s` or `4h`.
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,
    #[command(flatten)]
    /// Physical or ideal shaker (as in `run`).
    pub shaker: ShakerArgs,
    /// Print the effective test as JSON (the spec itself in SI, and the derived values).
    #[arg(long)]
    pub json: bool,
}

/// The motion the reference asks of the control point, over the control lines.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReferenceMotion {
    /// Acceleration rms, m/s².
    pub acceleration_rms: f64,
    /// Velocity rms, m/s.
    pub velocity_rms: f64,
    /// Displacement rms, m.
    pub displacement_rms: f64,
    /// k of the peaks (the limits' crest factor).
    pub crest_factor: f64,
}

/// Σ S(f)·Δf of the reference, of it over (2πf)² and over (2πf)⁴, on the control lines.
pub fn reference_motion(spec: &TestSpec) -> ReferenceMotion {
    let df = spec.df();
    let (mut a, mut v, mut d) = (0.0, 0.0, 0.0);
    for f in spec.line_freqs() {
        let s = spec.reference_at(f) * df;
        let w2 = (2.0 * PI * f).powi(2);
        a += s;
        v += s / w2;
        d += s / (w2 * w2);
    }
    ReferenceMotion {
        acceleration_rms: a.sqrt(),
        velocity_rms: v.sqrt(),
        displacement_rms: d.sqrt(),
        crest_factor: spec.limits.crest_factor,
    }
}

#[derive(Serialize)]
struct SpecJson<'a> {
    spec: &'a TestSpec,
    fs_hz: f64,
    df_hz: f64,
    loop_s: f64,
    reference_grms: f64,
    reference_motion: ReferenceMotion,
    schedule: Vec<Level>,
    feasibility: FeasibilityJson<'a>,
}

/// The shaker performance check in `--json`: the checks in the run's display units (each with
/// its unit), masses in kg.
#[derive(Serialize)]
struct FeasibilityJson<'a> {
    /// `voltage` (physical drive path) or `acceleration` (ideal shaker).
    drive: DriveKind,
    feasible: bool,
    /// The verdict line.
    verdict: String,
    checks: &'a [Check],
    /// Limits a closed form cannot check (sample peaks).
    unchecked: &'a [&'static str],
    moving_mass_kg: f64,
    reference_grms: f64,
    /// M · a_rms, lbf rms.
    rigid_force_rms_lbf: f64,
    /// Largest drive lift over the reference, 10·log10(D/R), dB, and its line.
    peak_line_db: f64,
    peak_line_hz: f64,
    /// Where a slope extends the reference (SI: Hz, m/s² rms).
    slope_extensions: Vec<SlopeExtension>,
    /// The checks with the reference zero outside its breakpoints, when a slope extends it.
    within_breakpoints_checks: Option<&'a [Check]>,
}

/// One step of the level schedule.
#[derive(Serialize)]
struct Level {
    /// dB re full level.
    level_db: f64,
    /// What it is.
    stage: &'static str,
}

fn schedule(spec: &TestSpec, opts: &RunOptions) -> Vec<Level> {
    let mut v = Vec::new();
    if spec.fast_initial_eq {
        v.push(Level {
            level_db: spec.start_level_db - opts.pretest_below_db,
            stage: "pre-test",
        });
    }
    let mut l = spec.start_level_db;
    while l < -1e-9 && spec.level_step_db > 0.0 {
        v.push(Level {
            level_db: l,
            stage: "step",
        });
        l += spec.level_step_db;
    }
    v.push(Level {
        level_db: 0.0,
        stage: "full",
    });
    v
}

/// Run `slipsim spec`.
pub fn run(args: &SpecArgs) -> CliResult {
    let asm = args.model.assembly()?;
    let flags = super::common::SpecFlags {
        control: &args.control,
        strategy: args.strategy,
        duration: args.duration.as_deref(),
    };
    let spec = spec_for(&asm, &flags)?;
    let kind = args.shaker.supported_drive(&asm, false)?;
    let title = asm.title().to_string();
    let opts = RunOptions::default();
    let motion = reference_motion(&spec);
    let levels = schedule(&spec, &opts);
    super::common::reduce(&asm)?;
    let feas = demand::feasibility(&asm, &spec, kind).map_err(|e| {
        let numerical = match &e {
            slipsim::frf::responder::ResponderError::Frf(f) => f.is_numerical(),
            slipsim::frf::responder::ResponderError::Probe(p) => match p {
                slipsim::model::ProbeError::Eigen(e) => e.is_numerical(),
                _ => false,
            },
        };
        super::error::computed(format!("the drive demand: {e}"), numerical)
    })?;
    let extensions = spec.slope_extensions();
    let verdict = verdict(&feas);
    if args.json {
        let j = SpecJson {
            spec: &spec,
            fs_hz: spec.fs(),
            df_hz: spec.df(),
            loop_s: spec.loop_seconds(),
            reference_grms: spec.reference_grms() / G,
            reference_motion: motion,
            schedule: levels,
            feasibility: FeasibilityJson {
                drive: feas.drive,
                feasible: feas.feasible(),
                verdict: verdict.clone(),
                checks: &feas.checks,
                unchecked: &feas.unchecked,
                moving_mass_kg: feas.moving_mass_kg,
                reference_grms: feas.reference_rms / G,
                rigid_force_rms_lbf: feas.rigid_force_rms / LBF,
                peak_line_db: demand::peak_line_db(&feas.demand),
                peak_line_hz: feas.demand.peak_line_hz,
                slope_extensions: extensions.clone(),
                within_breakpoints_checks: feas.within_breakpoints.as_ref().map(|w| &w.1[..]),
            },
        };
        crate::outln!("{}", to_json(&j)?);
    } else {
        print_text(&title, &spec, &opts, &motion, &levels);
        print_feasibility(&spec, &feas, &motion, &extensions, &verdict);
    }
    if feas.feasible() {
        Ok(())
    } else {
        let over: Vec<String> = feas
            .exceeded()
            .map(|c| {
                format!(
                    "{} by {:.1} % ({} against {} {})",
                    c.what,
                    c.excess_pct(),
                    sig(c.required),
                    sig(c.rating),
                    c.unit
                )
            })
            .collect();
        Err(CliError::Stopped(miette::miette!(
            "the test exceeds the rig's ratings at full level: {}",
            over.join("; ")
        )))
    }
}

/// `x` to 4 significant digits, plain (no exponent) as a user reads a rating.
fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = slipsim::math::log10(x.abs()).floor() as i32;
    if !(-4..9).contains(&e) {
        return format!("{x:.3e}");
    }
    let d = (3 - e).max(0) as usize;
    format!("{x:.d$}")
}

/// The verdict line: `feasible: …` with the closest rating, or `exceeds <rating> by N % …` for
/// every rating exceeded, each with the numbers it rests on.
fn verdict(f: &Feasibility) -> String {
    if f.feasible() {
        match f.closest() {
            Some(c) => format!(
                "feasible: every rating holds at full level; the closest is {}, {} of {} {} ({:.1} % margin)",
                c.what,
                sig(c.required),
                sig(c.rating),
                c.unit,
                c.margin_pct
            ),
            None => "feasible: no rating to check".to_string(),
        }
    } else {
        f.exceeded()
            .map(|c| {
                format!(
                    "exceeds {} by {:.1} % ({} {} required, {} rated)",
                    c.what,
                    c.excess_pct(),
                    sig(c.required),
                    c.unit,
                    sig(c.rating)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// The shaker performance check after the spec (module doc).
fn print_feasibility(
    spec: &TestSpec,
    f: &Feasibility,
    m: &ReferenceMotion,
    extensions: &[SlopeExtension],
    verdict: &str,
) {
    let control = spec.control.join(",");
    match f.drive {
        DriveKind::Voltage => crate::outln!(
            "feasibility at full level, physical drive path: the equalized drive (control {control} following the reference, D = R/G per line from the model's response) through the amplifier and coil; every rating the run checks:"
        ),
        DriveKind::Acceleration => crate::outln!(
            "feasibility at full level, ideal shaker: the equalized armature acceleration (control {control} following the reference, D = R/G per line from the model's response) prescribed; no controller volts or amplifier in the loop, so checked are the shaker force (Σ m·ẍ), the armature's stroke and velocity{}:",
            if f.checks
                .iter()
                .any(|c| c.name == "armature_acceleration_rms")
            {
                " and the armature acceleration limit"
            } else {
                ""
            }
        ),
    }
    crate::outln!(
        "  {:<28} {:>12} {:>12}  {:<10} {:>9}",
        "rating",
        "required",
        "rated",
        "unit",
        "margin"
    );
    for c in &f.checks {
        crate::outln!(
            "  {:<28} {:>12} {:>12}  {:<10} {:>7.1} %{}",
            c.what,
            sig(c.required),
            sig(c.rating),
            c.unit,
            c.margin_pct,
            if c.exceeded { "  EXCEEDED" } else { "" }
        );
        if c.name == "force_rms" {
            crate::outln!(
                "  {:<28} {:>12} {:>12}  {:<10} (M = {} lb moving × {} g rms, the force if the assembly moved as one body; the model's is {:.2} × it)",
                "  rigid body M·a",
                sig(f.rigid_force_rms / LBF),
                "",
                "lbf rms",
                sig(f.moving_mass_kg / LB),
                sig(f.reference_rms / G),
                f.demand.figures.force_rms / f.rigid_force_rms
            );
        }
    }
    for u in &f.unchecked {
        crate::outln!(
            "  {u}: not checked (a sample-peak limit; the closed form has no sample peaks)"
        );
    }
    crate::outln!(
        "  the worst line needs the drive {:.1} dB above the reference at {} Hz (largest D/R)",
        demand::peak_line_db(&f.demand),
        f.demand.peak_line_hz
    );
    for e in extensions {
        let at = if e.lines == 1 {
            format!("1 line ({} Hz)", e.from_hz)
        } else {
            format!("{} lines ({}–{} Hz)", e.lines, e.from_hz, e.to_hz)
        };
        crate::outln!(
            "slope: the {} dB/oct {} slope extends the reference {} {} Hz onto {at}: {} g rms on its own",
            e.slope_db_oct,
            if e.below { "initial" } else { "final" },
            if e.below { "below" } else { "above" },
            e.breakpoint_hz,
            sig(e.rms / G)
        );
    }
    if let Some((_, within)) = &f.within_breakpoints {
        let inside = (spec.reference_lines_within().iter().sum::<f64>() * spec.df()).sqrt();
        let mut parts = vec![format!(
            "Grms {} with the slopes, {} within the breakpoints (+{} g)",
            sig(m.acceleration_rms / G),
            sig(inside / G),
            sig((m.acceleration_rms - inside) / G)
        )];
        for c in &f.checks {
            if let Some(w) = within.iter().find(|w| w.name == c.name)
                && matches!(c.name, "stroke_pp" | "velocity_peak" | "force_rms")
            {
                parts.push(format!(
                    "{} {} {} with them, {} without",
                    c.what,
                    sig(c.required),
                    c.unit,
                    sig(w.required)
                ));
            }
        }
        crate::outln!("  what the slopes add: {}", parts.join("; "));
    }
    crate::outln!("verdict: {verdict}");
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn print_text(
    title: &str,
    spec: &TestSpec,
    opts: &RunOptions,
    m: &ReferenceMotion,
    levels: &[Level],
) {
    let g2 = G * G;
    crate::outln!("{title}");
    crate::outln!("reference (g²/Hz, log-log between breakpoints):");
    for &(f, p) in &spec.breakpoints {
        crate::outln!("  {f:>8.1} Hz  {:.6}", p / g2);
    }
    crate::outln!(
        "  slopes: {} below the first breakpoint, {} above the last",
        slipsim::control::spec::slope_words(spec.initial_slope_db_oct),
        slipsim::control::spec::slope_words(spec.final_slope_db_oct)
    );
    crate::outln!(
        "band: {} Hz in {} lines of {} Hz; fs {} Hz, frames of {} samples, {} frames/loop ({:.2} s), P = {}",
        spec.bandwidth_hz,
        spec.lines,
        spec.df(),
        spec.fs(),
        spec.frame_len(),
        spec.frames_per_loop,
        spec.loop_seconds(),
        spec.discount()
    );
    crate::outln!("control: {} ({:?})", spec.control.join(","), spec.strategy);
    let k = m.crest_factor;
    crate::outln!(
        "reference: {:.3} Grms; velocity {:.3} in/s rms ({:.2} in/s at {k}σ); displacement {:.5} in rms ({:.4} in pk-pk at 2·{k}σ)",
        m.acceleration_rms / G,
        m.velocity_rms / INCH,
        k * m.velocity_rms / INCH,
        m.displacement_rms / INCH,
        2.0 * k * m.displacement_rms / INCH
    );
    crate::outln!(
        "tolerances: alarm ±{} dB on {} lines, abort ±{} dB on {} lines (per breakpoint); Grms alarm {} ({:.3} g at full level), abort {} ({:.3} g)",
        list(&spec.alarm_db),
        spec.alarm_lines,
        list(&spec.abort_db),
        spec.abort_lines,
        spec.grms_alarm.describe(),
        spec.grms_alarm.at(spec.reference_grms()) / G,
        spec.grms_abort.describe(),
        spec.grms_abort.at(spec.reference_grms()) / G
    );
    let l = &spec.limits;
    crate::outln!(
        "limits (peaks as {k}σ): force {:.0} lbf rms, {:.0} lbf peak; stroke {:.3} in pk-pk; velocity {:.1} in/s peak; controller {} V peak",
        l.force_rms / LBF,
        l.force_peak / LBF,
        l.stroke_pp / INCH,
        l.velocity_peak / INCH,
        l.controller_output_peak
    );
    crate::outln!(
        "amplifier: {} V rms, {} V peak, {} A rms, {} A peak, {} VA{}",
        l.amplifier_voltage_rms,
        l.amplifier_voltage_peak,
        l.amplifier_current_rms,
        l.amplifier_current_peak,
        l.amplifier_power,
        if l.drive_clipping {
            "; drive clipped at kσ"
        } else {
            ""
        }
    );
    let steps: Vec<String> = levels
        .iter()
        .map(|s| match s.stage {
            "pre-test" => format!("pre-test {} dB ({} loops)", s.level_db, opts.pretest_loops),
            "full" => format!("full level for {} s", spec.duration_s),
            _ => format!("{} dB", s.level_db),
        })
        .collect();
    crate::outln!(
        "schedule: {}{}",
        steps.join(" → "),
        if spec.max_loops_per_level > 0 {
            format!(
                " (a level is held until in tolerance, at most {} loops)",
                spec.max_loops_per_level
            )
        } else {
            " (a level is held until in tolerance)".to_string()
        }
    );
}
