//! `slipsim spec`: the effective random test of a file (issue #22, item 6), printed before
//! anyone runs it: the reference's breakpoints and slopes, the band and lines, its Grms and the
//! armature motion it asks for (rms and k·σ peaks of velocity and displacement, from the
//! reference PSD divided by (2πf)² and (2πf)⁴ over the control lines), the tolerances, the rig's
//! limits and the level schedule, pre-test included. The same [`super::common::spec_for`] as
//! `slipsim run`, so `--control`, `--strategy` and `--duration` mean the same.

use std::f64::consts::PI;

use serde::Serialize;

use super::CliResult;
use super::common::spec_for;
use super::common::{ModelArgs, to_json};
use slipsim::control::{RunOptions, TestSpec};
use slipsim::units::{G, INCH, LBF};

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
    let title = asm.title().to_string();
    let opts = RunOptions::default();
    let motion = reference_motion(&spec);
    let levels = schedule(&spec, &opts);
    if args.json {
        let j = SpecJson {
            spec: &spec,
            fs_hz: spec.fs(),
            df_hz: spec.df(),
            loop_s: spec.loop_seconds(),
            reference_grms: spec.reference_grms() / G,
            reference_motion: motion,
            schedule: levels,
        };
        crate::outln!("{}", to_json(&j)?);
        return Ok(());
    }
    print_text(&title, &spec, &opts, &motion, &levels);
    Ok(())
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
