//! `slipsim run`: the closed-loop random test, the main job.
//!
//! Display (issue #22 item 8). On a terminal (stdout and stderr both) one live status line on
//! stderr, updated in place: level, test time elapsed and still to hold at full level, control
//! Grms, error rms, lines out, the tightest limit margin. Events (pre-test, level steps, full
//! level, alarms raised and cleared, the end) are lines of their own on stdout, stamped with
//! the test time (simulated s, pre-test included) at which they happen. `--verbose` prints
//! every loop's line; `loops.csv` always has them, with `elapsed_s`, the test time at the end
//! of each loop. Where there is no control error yet (the pre-test) the error is blank.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::common::{
    IntegratorArg, JointArg, ModelArgs, ShakerArgs, SpecFlags, StrategyArg, SynthesisArg, spec_for,
    to_json,
};
use super::error::{CliError, CliResult, bad_msg, failed_msg};
use slipsim::control::run::{LoopRecord, RunResult};
use slipsim::control::summary::{RunProgress, Summary, summarize};
use slipsim::control::{RunOptions, Status, TestSpec, run_assembly};
use slipsim::io::table::{Column, Number, Quote, Table, TableFormat};
use slipsim::math;
use slipsim::model::{DriveKind, Model};
use slipsim::report::plot::{small_multiples, stacked_plot};
use slipsim::units::{Dimension, G, parse_quantity};

/// Arguments of `slipsim run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    #[command(flatten)]
    /// Physical or ideal shaker.
    pub shaker: ShakerArgs,
    /// Control channel(s), e.g. `8` or `7,9` (overrides the file).
    #[arg(long, value_delimiter = ',')]
    pub control: Vec<String>,
    /// How several control channels combine (default: average for several, else single).
    #[arg(long, value_enum)]
    pub strategy: Option<StrategyArg>,
    /// Pin-joint law.
    #[arg(long, value_enum, default_value = "linear")]
    pub joint: JointArg,
    /// Slide-and-bang slip half-width, e.g. `1e-6` (a bare number is m) or `0.001 in`; default:
    /// the thesis's rule.
    #[arg(long, value_name = "M")]
    pub gap: Option<String>,
    /// Integrator of the plant (default: exact; piecewise exact with a slide-and-bang joint).
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorArg>,
    /// Seed of the drive phases.
    #[arg(long, default_value_t = slipsim::control::run::DEFAULT_RUN_SEED)]
    pub seed: u64,
    /// Hold the drive at the reference (no control) at full level.
    #[arg(long)]
    pub open_loop: bool,
    /// Drive synthesis: continuous COLA stream, or the thesis code's repeated block.
    #[arg(long, value_enum, default_value = "cola")]
    pub drive_synthesis: SynthesisArg,
    /// Test time at full level (overrides the file) with its unit, e.g. `30s`, `5min` or `4h`.
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,
    /// Run even when the estimated test time or memory is beyond the ceilings (24 h at full
    /// level, 4 GiB; see the README's "Bounds"). Without it such a run is refused (exit 2)
    /// before it starts.
    #[arg(long)]
    pub allow_large: bool,
    /// Output directory.
    #[arg(long, default_value = "slipsim-run")]
    pub out: PathBuf,
    /// Also write the measured H1 of every channel relative to the (first) control channel as
    /// UFF dataset 58 (ASCII, one FRF record per channel, g/g; `slipsim correlate` and
    /// `calibrate` read it as measured data). If the run measured no transfer functions (it
    /// aborted, or full level was not held long enough), nothing is written, a warning on
    /// stderr says why, and the exit status is the run's.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    /// Where to write the HTML report (one self-contained page: verdict, specification, setup,
    /// plots, event log, limits). Default `DIR/report.html`.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// Print the summary as JSON on stdout (instead of the loop lines and the text summary).
    #[arg(long)]
    pub json: bool,
    /// No events, no status line and no text summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also print every loop's line (level, error, alarm/abort lines out, Grms, drive, force,
    /// stroke, every limit's margin), as in `loops.csv`.
    #[arg(long, short)]
    pub verbose: bool,
}

/// Build the run options from the flags (`model` for the file's drive kind).
pub fn options_for(args: &RunArgs, model: &Model) -> Result<RunOptions, CliError> {
    let gap = match &args.gap {
        None => None,
        Some(g) => {
            let v = parse_quantity(g, Dimension::Length)
                .map_err(|e| bad_msg(format!("--gap {g}: {e}")))?;
            if v < 0.0 {
                return Err(bad_msg(format!("--gap {g}: must be zero or positive")));
            }
            Some(v)
        }
    };
    let joint = args.joint.kind(gap);
    let integrator = args.integrator.map(Into::into).unwrap_or_default();
    Ok(RunOptions {
        seed: args.seed,
        integrator,
        joint,
        open_loop: args.open_loop,
        synthesis: args.drive_synthesis.into(),
        drive: Some(args.shaker.drive(model)),
        ..RunOptions::default()
    })
}

/// A figure for the text output: blank (of `width`) where there is none (NaN: no error yet).
fn num_or_blank(v: f64, width: usize, prec: usize) -> String {
    if v.is_finite() {
        format!("{v:>width$.prec$}")
    } else {
        " ".repeat(width)
    }
}

/// The live status line of a loop.
fn status_line(l: &LoopRecord, p: &RunProgress) -> String {
    let tightest = l
        .limits
        .iter()
        .min_by(|a, b| a.margin_pct().total_cmp(&b.margin_pct()))
        .map_or(String::new(), |r| {
            format!("  tightest {} {:.0}%", short_limit(r.name), r.margin_pct())
        });
    let err = if l.error_rms_db.is_finite() {
        format!(
            "err rms {:.2} dB  out {}/{}",
            l.error_rms_db, l.lines_out_alarm, l.lines_out_abort
        )
    } else {
        "pre-test".to_string()
    };
    format!(
        "{:+.1} dB  t {:.1} s ({:.0} s left at full level)  {:.3} Grms  {err}{tightest}",
        l.level_db,
        p.elapsed_s,
        p.remaining_s(),
        l.control_grms_g
    )
}

/// The events a loop brings, given the loop before it: the pre-test, a level step, full level,
/// alarms raised or cleared. Each is stamped with the test time it happens at.
fn loop_events(prev: Option<&LoopRecord>, l: &LoopRecord, spec: &TestSpec) -> Vec<String> {
    let t0 = prev.map_or(0.0, |p| p.elapsed_s);
    let stamp = |t: f64, what: String| format!("[{t:>8.1} s] {what}");
    let mut out = Vec::new();
    let new_stage = prev.is_none_or(|p| p.level_db != l.level_db || p.pretest != l.pretest);
    if new_stage {
        let what = if l.pretest {
            format!("pre-test at {:+.1} dB", l.level_db)
        } else if l.level_db >= 0.0 {
            format!(
                "full level ({:+.1} dB): holding it for {} s",
                l.level_db, spec.duration_s
            )
        } else {
            format!("level {:+.1} dB", l.level_db)
        };
        out.push(stamp(t0, what));
    }
    let had = prev.is_some_and(|p| !p.alarms.is_empty());
    if !l.alarms.is_empty() && (!had || new_stage) {
        out.push(stamp(
            l.elapsed_s,
            format!("alarm: {}", l.alarms.join("; ")),
        ));
    } else if l.alarms.is_empty() && had && !new_stage {
        out.push(stamp(l.elapsed_s, "alarms cleared".to_string()));
    }
    out
}

fn loop_line(l: &LoopRecord) -> String {
    let tag = if l.pretest {
        "pre ".to_string()
    } else {
        format!("{:>4}", l.index)
    };
    let drive = match l.drive_rms_v {
        Some(v) => format!("drive {v:>6.3} V ({:>6.3} g)", l.drive_rms_g),
        None => format!("drive {:>6.3} g", l.drive_rms_g),
    };
    // Every limit's margin to its rating, %, by short name (the legend is printed above the
    // loop lines; the values themselves are in loops.csv and summary.json).
    let closest = if l.limits.is_empty() {
        String::new()
    } else {
        let m: Vec<String> = l
            .limits
            .iter()
            .map(|r| format!("{} {:.0}", short_limit(r.name), r.margin_pct()))
            .collect();
        format!("  margin % {}", m.join(" "))
    };
    format!(
        "{tag} {:>8.1} s {:>+6.1} dB  err max {} rms {} dB  out {:>3}/{:>3}  {:>6.3} Grms  {drive}  force {:>7.1} lbf  stroke {:.4} in{closest}{}",
        l.elapsed_s,
        l.level_db,
        num_or_blank(l.error_max_db, 5, 2),
        num_or_blank(l.error_rms_db, 5, 2),
        l.lines_out_alarm,
        l.lines_out_abort,
        l.control_grms_g,
        l.force_rms_lbf,
        l.stroke_pp_in,
        if l.alarms.is_empty() {
            String::new()
        } else {
            format!("  ALARM: {}", l.alarms.join("; "))
        }
    )
}

/// A limit's short name on the loop line.
fn short_limit(key: &str) -> &'static str {
    match key {
        "armature_acceleration_rms" => "a",
        "armature_acceleration_peak" => "apk",
        "controller_output_peak" => "out",
        "amplifier_voltage_rms" => "V",
        "amplifier_voltage_peak" => "Vpk",
        "amplifier_current_rms" => "I",
        "amplifier_current_peak" => "Ipk",
        "amplifier_power" => "VA",
        "force_rms" => "F",
        "force_peak" => "Fpk",
        "stroke_pp" => "x",
        "velocity_peak" => "v",
        _ => "?",
    }
}

/// The legend of the loop lines' margins.
const MARGIN_LEGEND: &str = "margins to the ratings, %: a/apk armature acceleration rms/peak, out controller output, V/Vpk amplifier voltage rms/peak, I/Ipk current rms/peak, VA apparent power, F/Fpk force rms/peak, x stroke, v velocity (peaks as k·σ)";

/// A table's CSV bytes ([`slipsim::io::table`]); a table that fails its check is slipsim's fault.
fn csv(table: &Table<'_>) -> Result<Vec<u8>, CliError> {
    table.encode(TableFormat::Csv).map_err(super::error::failed)
}

/// `spectra.csv`: one row per loop and line: the loop, its level, the reference at that level,
/// the control (the loop's estimate C_i and C^E), g²/Hz, and the drive sent (`drive_g2hz` on the
/// ideal shaker, `drive_v2hz` on the physical drive path).
fn spectra_table(res: &RunResult) -> Table<'static> {
    let lines = res.frequency_hz.len();
    let each = |f: &dyn Fn(&LoopRecord, &slipsim::control::run::LoopSpectra, usize) -> f64| {
        res.loops
            .iter()
            .zip(&res.history)
            .flat_map(|(l, h)| (0..lines).map(move |k| f(l, h, k)))
            .collect::<Vec<f64>>()
    };
    let per_loop = |f: &dyn Fn(&LoopRecord) -> f64| each(&|l, _, _| f(l));
    let mut t = Table::new();
    t.push(Column::integer(
        "loop",
        "",
        res.loops
            .iter()
            .flat_map(|l| std::iter::repeat_n(l.index as i64, lines)),
    ));
    t.push(Column::real(
        "level",
        "db",
        per_loop(&|l| l.level_db),
        Number::Shortest,
    ));
    t.push(Column::boolean(
        "pretest",
        res.loops
            .iter()
            .flat_map(|l| std::iter::repeat_n(l.pretest, lines)),
    ));
    t.push(Column::real(
        "frequency",
        "hz",
        each(&|_, _, k| res.frequency_hz[k]),
        Number::Shortest,
    ));
    t.push(Column::real(
        "reference",
        "g2hz",
        each(&|l, _, k| res.reference_g2hz[k] * math::powf(10.0, l.level_db / 10.0)),
        Number::Exp(6),
    ));
    t.push(Column::real(
        "control",
        "g2hz",
        each(&|_, h, k| h.control[k]),
        Number::Exp(6),
    ));
    t.push(Column::real(
        "control_avg",
        "g2hz",
        each(&|_, h, k| h.control_avg[k]),
        Number::Exp(6),
    ));
    // The drive sent: g²/Hz on the ideal shaker, V²/Hz on the physical drive path.
    let drive_unit = match res.drive {
        DriveKind::Acceleration => "g2hz",
        DriveKind::Voltage => "v2hz",
    };
    t.push(Column::real(
        "drive",
        drive_unit,
        each(&|_, h, k| h.drive[k]),
        Number::Exp(6),
    ));
    t
}

/// A limit's unit as a header's unit: its symbol without the qualifier (`lbf rms` → `lbf`,
/// `in pk-pk` → `in`), lowercase, a quotient as `_per_` (`in/s` → `in_per_s`).
fn limit_unit(unit: &str) -> String {
    let symbol = unit.split_whitespace().next().unwrap_or("");
    symbol.to_lowercase().replace('/', "_per_")
}

/// `loops.csv`: one row per loop (pre-test included): its figures (blank where there are none:
/// no control error in the pre-test, no drive-path figures on the ideal shaker), then one
/// column per rig limit in check order, `limit_<key>_<unit>` (the value compared with the
/// rating), then the loop's alarms.
fn loops_table(res: &RunResult) -> Table<'static> {
    let loops = &res.loops;
    let real = |name: &str, unit: &str, f: &dyn Fn(&LoopRecord) -> f64| {
        Column::real(
            name,
            unit,
            loops.iter().map(f).collect::<Vec<f64>>(),
            Number::Shortest,
        )
    };
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let count = |name: &str, f: &dyn Fn(&LoopRecord) -> usize| {
        Column::integer(name, "", loops.iter().map(|l| f(l) as i64))
    };
    let mut t = Table::new();
    t.push(count("loop", &|l| l.index));
    t.push(real("level", "db", &|l| l.level_db));
    t.push(Column::boolean("pretest", loops.iter().map(|l| l.pretest)));
    t.push(real("elapsed", "s", &|l| l.elapsed_s));
    t.push(real("error_max", "db", &|l| l.error_max_db));
    t.push(real("error_rms", "db", &|l| l.error_rms_db));
    t.push(count("lines_out_alarm", &|l| l.lines_out_alarm));
    t.push(count("lines_out_abort", &|l| l.lines_out_abort));
    t.push(real("control_grms", "g", &|l| l.control_grms_g));
    t.push(real("drive_rms", "g", &|l| l.drive_rms_g));
    t.push(real("drive_peak", "g", &|l| l.drive_peak_g));
    t.push(real("force_rms", "lbf", &|l| l.force_rms_lbf));
    t.push(real("force_peak", "lbf", &|l| l.force_peak_lbf));
    t.push(real("stroke_pp", "in", &|l| l.stroke_pp_in));
    t.push(real("drive_rms", "v", &|l| opt(l.drive_rms_v)));
    t.push(real("amplifier_voltage_rms", "v", &|l| {
        opt(l.amplifier_voltage_rms_v)
    }));
    t.push(real("amplifier_current_rms", "a", &|l| {
        opt(l.amplifier_current_rms_a)
    }));
    t.push(real(
        "amplifier_power",
        "va",
        &|l| opt(l.amplifier_power_va),
    ));
    // One column per limit, in check order (every loop checks the same limits).
    if let Some(first) = loops.first() {
        for (j, r) in first.limits.iter().enumerate() {
            t.push(real(
                &format!("limit_{}", r.name),
                &limit_unit(r.unit),
                &|l| l.limits.get(j).map_or(f64::NAN, |r| r.value),
            ));
        }
    }
    t.push(Column::text(
        "alarms",
        loops.iter().map(|l| l.alarms.join("; ")),
        Quote::Always,
    ));
    t
}

/// `transfer_functions.csv`: `frequency_hz`, then per channel |H1| re the control, its phase
/// and its coherence.
fn transfer_table(res: &RunResult) -> Table<'_> {
    let mut t = Table::new();
    t.push(Column::real(
        "frequency",
        "hz",
        &res.frf_frequency_hz[..],
        Number::Shortest,
    ));
    for (ch, f) in &res.frf {
        t.push(Column::real(
            ch.as_str(),
            "",
            &f.magnitude[..],
            Number::Exp(8),
        ));
        t.push(Column::real(
            format!("{ch}_phase"),
            "deg",
            &f.phase_deg[..],
            Number::Fixed(4),
        ));
        t.push(Column::real(
            format!("{ch}_coherence"),
            "",
            &f.coherence[..],
            Number::Fixed(6),
        ));
    }
    t
}

/// Write every output of a run into `dir` (spectra, transfer functions, summary, plots).
pub fn write_outputs(
    dir: &Path,
    res: &RunResult,
    spec: &TestSpec,
    summary: &Summary,
    model: &Model,
) -> Result<(), CliError> {
    let w = |name: &str, bytes: &[u8]| {
        slipsim::io::write_atomic(&dir.join(name), bytes)
            .map_err(|e| failed_msg(format!("writing {}: {e}", dir.join(name).display())))
    };
    w("summary.json", (to_json(summary)? + "\n").as_bytes())?;
    w("spectra.csv", &csv(&spectra_table(res))?)?;
    w("loops.csv", &csv(&loops_table(res))?)?;
    if !res.frf.is_empty() {
        w("transfer_functions.csv", &csv(&transfer_table(res))?)?;
    }
    if !res.drive_frf.is_empty() {
        let frfs = res
            .drive_frf
            .iter()
            .map(|(ch, f)| {
                (
                    ch.clone(),
                    slipsim::io::frfuff::from_magnitude_phase(&f.magnitude, &f.phase_deg)
                        .into_iter()
                        .map(|z| faer::c64::new(z.re, z.im))
                        .collect(),
                )
            })
            .collect();
        let (csv, uff) = super::common::drive_frf_files(
            model,
            super::common::drive_reference(res.drive),
            &res.frf_frequency_hz,
            frfs,
        )?;
        w("drive_frf.csv", csv.as_bytes())?;
        w("drive_frf.uff", &uff)?;
    }
    // Plots.
    // Past MAX_CURVES curves a plot is drawn as small multiples (panels one under the other).
    for p in slipsim::report::run_report::run_plots(res, spec) {
        let panels = small_multiples(&p.spec, p.series);
        for ext in ["svg", "png"] {
            stacked_plot(&dir.join(format!("{}.{ext}", p.stem)), &panels)
                .map_err(|e| failed_msg(e.to_string()))?;
        }
    }
    Ok(())
}

/// The report's header facts: the time (`SOURCE_DATE_EPOCH` if set, for reproducible pages),
/// the version, the input file and its SHA-256, the command line.
fn report_meta(args: &RunArgs, shaker: &str) -> slipsim::report::run_report::ReportMeta {
    super::page::page_meta(args.model.file.as_deref(), Some(args.seed), shaker)
}

/// Write `--uff` (`records` from [`slipsim::io::frfuff::run_records`]), or warn on stderr that the run measured no
/// transfer functions.
fn write_uff(
    path: &Path,
    records: Option<&[slipsim::io::uff58::Uff58]>,
    res: &RunResult,
) -> Result<(), CliError> {
    match records {
        Some(records) => slipsim::io::frfuff::write(path, records)
            .map_err(|e| failed_msg(format!("writing {}: {e}", path.display()))),
        None => {
            let why = match res.status {
                Status::Aborted => format!("the run aborted ({})", res.reason),
                Status::Interrupted => format!("the run was interrupted ({})", res.reason),
                Status::Complete => {
                    "full level was not held long enough to measure them (give a longer --duration)"
                        .to_string()
                }
            };
            crate::errln!(
                "warning: --uff {}: not written: no transfer functions were measured: {why}",
                path.display()
            );
            Ok(())
        }
    }
}

/// Run `slipsim run`.
pub fn run(args: &RunArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    super::common::check_output_dir(&args.out, "--out", args.force)?;
    if let Some(p) = &args.uff {
        super::common::check_output_file(p, "--uff", args.force)?;
    }
    if let Some(p) = &args.report {
        super::common::check_output_file(p, "--report", args.force)?;
    }
    let asm = args.model.assembly()?;
    args.shaker
        .supported_drive(&asm, args.joint == JointArg::SlideBang)?;
    let spec = spec_for(
        &asm,
        &SpecFlags {
            control: &args.control,
            strategy: args.strategy,
            duration: args.duration.as_deref(),
        },
    )?;
    let names = asm.channel_names();
    super::bounds::check_run(&spec, names.len(), 1, args.allow_large)?;
    let opts = options_for(args, asm.lumped())?;
    super::common::reduce(&asm)?;
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    execute(
        args,
        asm.title(),
        &names,
        asm.lumped(),
        &spec,
        &opts,
        |progress| run_assembly(&asm, &spec, &opts, progress),
    )
}

/// The common part of `run` once the input is read: check `--uff`'s labels, run (`runner`,
/// which sees every loop record), show and write everything. `labels` names the driven
/// channels and the armature in the drive-referenced files.
fn execute(
    args: &RunArgs,
    title: &str,
    names: &[&str],
    labels: &Model,
    spec: &TestSpec,
    opts: &RunOptions,
    runner: impl FnOnce(&mut dyn FnMut(&LoopRecord)) -> Result<RunResult, slipsim::control::RunError>,
) -> CliResult {
    let model = labels;
    if let Some(path) = &args.uff {
        slipsim::io::frfuff::check_labels(names.iter().copied())
            .map_err(|e| bad_msg(format!("--uff {}: {e}", path.display())))?;
    }
    let show = !args.quiet && !args.json;
    let verbose = show && args.verbose;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr())
        && std::io::IsTerminal::is_terminal(&std::io::stdout());
    let mut progress = RunProgress::new(spec);
    let bar = if show && terminal {
        let b = indicatif::ProgressBar::new(progress.total);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:12} {pos}/{len} full-level loops  {msg}")
                .expect("template"),
        );
        Some(b)
    } else {
        None
    };
    // Lines above the live status line.
    let say = |line: &str| match &bar {
        Some(b) => b.suspend(|| crate::outln!("{line}")),
        None => crate::outln!("{line}"),
    };
    if show {
        say(&format!(
            "{} — control {} ({:?}), reference {:.3} Grms, {} lines of {} Hz, {} frames/loop, P = {}",
            title,
            spec.control.join(","),
            spec.strategy,
            spec.reference_grms() / G,
            spec.lines,
            spec.df(),
            spec.frames_per_loop,
            spec.discount()
        ));
        if verbose {
            say(MARGIN_LEGEND);
            say(
                "loop    time    level     control error          alarm/abort  control      drive      shaker force  stroke",
            );
        }
    }
    let mut prev: Option<LoopRecord> = None;
    let res = runner(&mut |l: &LoopRecord| {
        progress.observe(l);
        if show {
            if verbose {
                say(&loop_line(l));
            } else {
                for e in loop_events(prev.as_ref(), l, spec) {
                    say(&e);
                }
            }
            if let Some(b) = &bar {
                b.set_position(progress.position());
                b.set_message(status_line(l, &progress));
            }
            prev = Some(l.clone());
        }
    })
    .map_err(|e| {
        let numerical = e.is_numerical();
        super::error::computed(e, numerical)
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if show {
        let t = res.loops.last().map_or(0.0, |l| l.elapsed_s);
        match res.status {
            Status::Complete => crate::outln!("[{t:>8.1} s] {}", res.reason),
            Status::Aborted => crate::outln!("[{t:>8.1} s] ABORTED: {}", res.reason),
            Status::Interrupted => crate::outln!("[{t:>8.1} s] INTERRUPTED: {}", res.reason),
        }
    }
    let summary = summarize(&res, spec, opts, &spec.rig(model).shaker.name);
    // Built before anything is written, so a record that cannot be built writes nothing.
    let uff = match &args.uff {
        Some(_) => slipsim::io::frfuff::run_records(&res, spec).map_err(failed_msg)?,
        None => None,
    };
    let html = slipsim::report::run_report::run_report_html(
        &report_meta(args, &summary.shaker_name),
        &res,
        spec,
        model,
    )
    .map_err(|e| failed_msg(format!("the report: {e}")))?;
    write_outputs(&args.out, &res, spec, &summary, model)?;
    let report = args
        .report
        .clone()
        .unwrap_or_else(|| args.out.join("report.html"));
    slipsim::io::write_atomic(&report, html.as_bytes())
        .map_err(|e| failed_msg(format!("writing {}: {e}", report.display())))?;
    if let Some(path) = &args.uff {
        write_uff(path, uff.as_deref(), &res)?;
    }
    if args.json {
        crate::outln!("{}", to_json(&summary)?);
    } else if !args.quiet {
        crate::outln!("\n{}", summary_text(&summary, &args.out));
        crate::outln!("{}", limits_table(&summary));
    }
    match summary.status {
        Status::Complete => Ok(()),
        Status::Aborted => Err(super::error::CliError::Stopped(miette::miette!(
            "the test aborted (exit code 3): {}; outputs in {}",
            summary.reason,
            args.out.display()
        ))),
        Status::Interrupted => Err(super::error::CliError::Interrupted(miette::miette!(
            "interrupted (exit code 130): {}; what was measured is in {}",
            summary.reason,
            args.out.display()
        ))),
    }
}

/// The text summary: the verdict, the loops, and the last loop's figures beside their maxima
/// over the run (pre-test excluded, as in `summary.json`); `-` where there is none.
pub fn summary_text(summary: &Summary, out: &Path) -> String {
    let f = |v: f64, prec: usize| {
        if v.is_finite() {
            format!("{v:.prec$}")
        } else {
            "-".to_string()
        }
    };
    let mut s = format!(
        "{}: {}\nloops {} (+{} pre-test), full level {}, loops to tolerance {}\n",
        match summary.status {
            Status::Complete => "COMPLETE",
            Status::Aborted => "ABORTED",
            Status::Interrupted => "INTERRUPTED",
        },
        summary.reason,
        summary.loops,
        summary.pretest_loops,
        if summary.full_level_reached {
            "reached"
        } else {
            "not reached"
        },
        summary
            .loops_to_tolerance
            .map_or("-".to_string(), |v| v.to_string()),
    );
    let _ = writeln!(
        s,
        "control error of the last loop: max {} dB, rms {} dB; reference {:.3} Grms",
        f(summary.control_error_db.max, 2),
        f(summary.control_error_db.rms, 2),
        summary.grms.reference
    );
    let _ = writeln!(s, "{:<28} {:>12} {:>14}", "", "last loop", "max over run");
    let m = &summary.max_over_run;
    let k = summary.crest_factor;
    let rows = [
        ("control (Grms)", summary.grms.control, m.control_grms_g, 3),
        ("drive rms (g)", summary.drive.rms_g, m.drive_rms_g, 3),
        ("drive peak (g)", summary.drive.peak_g, m.drive_peak_g, 2),
        (
            "shaker force rms (lbf)",
            summary.shaker.force_rms_lbf,
            m.force_rms_lbf,
            0,
        ),
        (
            "stroke (in pk-pk)",
            summary.shaker.stroke_pp_in,
            m.stroke_pp_in,
            4,
        ),
    ];
    for (what, last, max, prec) in rows {
        let _ = writeln!(s, "{what:<28} {:>12} {:>14}", f(last, prec), f(max, prec));
    }
    let _ = write!(
        s,
        "shaker force {k}σ of the last loop {} lbf\nsimulated {:.1} s in {:.2} s wall; outputs in {}",
        f(summary.shaker.force_peak_lbf, 0),
        summary.simulated_s,
        summary.wall_s,
        out.display()
    );
    s
}

/// The limits over the run as a table: maximum, rating, margin (and the sample peak beside k·σ).
pub fn limits_table(summary: &Summary) -> String {
    let mut s = format!(
        "{} — limits over the run (peaks as {}σ; sample peaks reported only):\n{:<28} {:>12} {:>12} {:>9} {:>10}  {}\n",
        summary.shaker_name,
        summary.crest_factor,
        "limit",
        "max",
        "rating",
        "margin",
        "at loop",
        "sample peak"
    );
    let mut rows: Vec<_> = summary.limits.iter().collect();
    rows.sort_by(|a, b| a.1.margin_pct.total_cmp(&b.1.margin_pct));
    for (k, m) in rows {
        let _ = writeln!(
            s,
            "{:<28} {:>12.4} {:>12.4} {:>8.1}% {:>10}  {} {}",
            k,
            m.max,
            m.rating,
            m.margin_pct,
            if m.at_loop == 0 {
                "pre-test".to_string()
            } else {
                m.at_loop.to_string()
            },
            m.sample_peak_max
                .map_or(String::new(), |p| format!("{p:.4}")),
            m.unit
        );
    }
    s
}
