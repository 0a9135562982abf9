//! `slipsim study`: investigations made of many analyses. `slipsim study thesis` reruns the
//! thesis's chapter-6 configurations and writes `report.html`, `report.md`, its figures and
//! `study.json`.

use std::path::PathBuf;

use super::common::to_json;
use super::common::{SpecFlags, spec_for};
use super::error::{CliError, CliResult, bad_msg, failed_msg};
use slipsim::model::{Assembly, DriveKind};
use slipsim::study::thesis::{run_study_on, scenarios_for};
use slipsim::study::{Study, StudyParams, Verdict, thesis::to_json as study_json};

/// Arguments of `slipsim study`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// Which study.
    #[command(subcommand)]
    pub command: StudyCommand,
}

/// The studies.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum StudyCommand {
    /// The thesis's chapter-6 investigation (control location, masses, pin joint, slide-and-bang)
    /// with a verdict on each finding of §6 and §7.1.
    Thesis(StudyThesisArgs),
}

/// Arguments of `slipsim study thesis`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyThesisArgs {
    /// Test description (TOML). Without it, the embedded Los Alamos default. The scenarios use
    /// the thesis's labels (table 1–9, control 8, 5, 2, pin joint). A hybrid file (an FE
    /// `[table]`) runs every scenario but the slide-and-bang joint, its masses between the
    /// table's named points 2, 5, 8, on the physical drive path.
    pub file: Option<PathBuf>,
    /// Output directory (report.md, figures, study.json).
    #[arg(long, default_value = "slipsim-study")]
    pub out: PathBuf,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// Seed of the drive phases, the same for every scenario (so that scenarios differ only by
    /// their configuration).
    #[arg(long, default_value_t = slipsim::control::run::DEFAULT_RUN_SEED)]
    pub seed: u64,
    /// Drive seeds of every closed-loop run: the primary (`--seed`) and the next ones
    /// (`seed + 1`, …), whose runs give the seed-to-seed scatter; a finding whose verdict
    /// changes with the seed is inconclusive. At least 1.
    #[arg(long, default_value_t = slipsim::study::thesis::STUDY_SEEDS)]
    pub seeds: usize,
    /// Test time at full level of every run (overrides the file's) with its unit, e.g. `20s`;
    /// default the file's (Table 4.4: 5 min).
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,
    /// Run even when the runs' estimated memory or test time is beyond the ceilings (4 GiB over
    /// all runs, 24 h per run; see the README's "Bounds"). Without it the study is refused
    /// (exit 2) before it starts.
    #[arg(long)]
    pub allow_large: bool,
    /// Run the scenarios one after another instead of in parallel (same results).
    #[arg(long)]
    pub serial: bool,
    #[command(flatten)]
    /// Physical or ideal shaker.
    pub shaker: super::common::ShakerArgs,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Run `slipsim study`.
pub fn run(args: &StudyArgs) -> CliResult {
    match &args.command {
        StudyCommand::Thesis(a) => thesis(a),
    }
}

fn thesis(args: &StudyThesisArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    super::common::check_output_dir(&args.out, "--out", args.force)?;
    if args.seeds == 0 {
        return Err(bad_msg("--seeds 0: at least one seed"));
    }
    // 1. Validate everything.
    let asm = super::common::load_assembly(args.file.as_deref())?;
    let drive = args.shaker.supported_drive(&asm, false)?;
    let flags = SpecFlags {
        duration: args.duration.as_deref(),
        ..SpecFlags::default()
    };
    let spec = spec_for(&asm, &flags)?;
    let file_duration_s = spec_for(&asm, &SpecFlags::default())?.duration_s;
    super::common::reduce(&asm)?;
    // The thesis's scenarios that the assembly takes (all but the slide-and-bang joint on the
    // hybrid, which the study lists as omitted), each checked against its nodes and channels.
    let (list, _) = scenarios_for(&asm);
    for sc in &list {
        sc.structure(&asm)
            .map_err(|e| bad_msg(format!("{}: {e}", asm.source().name())))?;
    }
    let runs = list.len() * args.seeds;
    super::bounds::check_run(&spec, asm.channel_names().len(), runs, args.allow_large)?;
    // 2. Compute.
    let study = compute(args, &asm, &spec, drive, list.len())?;
    write(args, &study, file_duration_s, drive)
}

/// The progress bar of a study of `n` scenarios (hidden with `-q` or off a terminal).
fn progress_bar(quiet: bool, n: usize) -> indicatif::ProgressBar {
    if !quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(n as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} scenarios {elapsed} {msg}",
            )
            .expect("template"),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// Run the study's `n` scenarios on `base` with the flags' seed, seeds, parallelism and
/// `drive`, behind the progress bar.
fn compute(
    args: &StudyThesisArgs,
    base: &Assembly,
    spec: &slipsim::control::TestSpec,
    drive: DriveKind,
    n: usize,
) -> Result<Study, CliError> {
    let bar = progress_bar(args.quiet, n);
    let params = StudyParams {
        seed: args.seed,
        parallel: !args.serial,
        drive: Some(drive),
        seeds: args.seeds,
        ..StudyParams::default()
    };
    let progress = |name: &str| {
        bar.inc(1);
        bar.set_message(name.to_string());
    };
    let study = run_study_on(base, spec, &params, &progress).map_err(|e| {
        // A run stopped by Ctrl-C can fail a later step (a slide-and-bang joint with no drive
        // to size its gap): the interrupt is what happened.
        if slipsim::control::stop::requested() {
            return interrupted();
        }
        let numerical = e.is_numerical();
        super::error::computed(e, numerical)
    })?;
    bar.finish_and_clear();
    Ok(study)
}

/// The study stopped by Ctrl-C (exit 130): nothing is written.
fn interrupted() -> CliError {
    super::error::CliError::Interrupted(miette::miette!(
        "interrupted (exit code 130): the study is incomplete; nothing written"
    ))
}

/// Write the study's report and `study.json`, and print its summary.
fn write(
    args: &StudyThesisArgs,
    study: &Study,
    file_duration_s: f64,
    drive: DriveKind,
) -> CliResult {
    if slipsim::control::stop::requested() {
        return Err(interrupted());
    }
    // 3. Write.
    let meta = super::page::page_meta(
        args.file.as_deref(),
        Some(args.seed),
        match drive {
            slipsim::model::DriveKind::Voltage => "volts into the amplifier (physical drive path)",
            slipsim::model::DriveKind::Acceleration => {
                "prescribed armature acceleration (ideal shaker)"
            }
        },
    );
    let mut notes = vec![];
    if let Some(h) = &study.hybrid {
        notes.push(format!("The study ran on {}.", h.describe()));
    }
    for o in &study.omitted {
        notes.push(format!("Scenario `{}` not run: {}.", o.scenario, o.reason));
    }
    if let Some(d) = &args.duration {
        notes.push(format!(
            "Quick study: every run holds full level for {d} (--duration) instead of the file's {:.0} s; verdicts that rest on the run length (tolerance, limits, loops) may differ from the full study's.",
            file_duration_s
        ));
    }
    slipsim::report::study_report::write_report(&args.out, study, &meta, &notes)
        .map_err(failed_msg)?;
    let json = to_json(&study_json(study, true))? + "\n";
    let path = args.out.join("study.json");
    slipsim::io::write_atomic(&path, json.as_bytes())
        .map_err(|e| failed_msg(format!("writing {}: {e}", path.display())))?;
    if !args.quiet {
        crate::outln!(
            "{}: {} scenarios, {:.0} s test each, in {:.1} s wall ({})",
            study.model_title,
            study.scenarios.len(),
            study.duration_s,
            study.wall_s,
            if args.serial { "serial" } else { "parallel" }
        );
        if let Some(h) = &study.hybrid {
            crate::outln!("  on {}", h.describe());
        }
        for o in &study.omitted {
            crate::outln!("  scenario {} not run: {}", o.scenario, o.reason);
        }
        for f in &study.findings {
            let mark = match f.verdict {
                Verdict::Holds => "holds",
                Verdict::DoesNotHold => "DOES NOT HOLD",
                Verdict::NotCheckable => "not checkable",
                Verdict::Inconclusive => "inconclusive",
            };
            crate::outln!("  {:<34} {mark}", f.id);
        }
        crate::outln!(
            "report: {} ({})",
            args.out.join("report.html").display(),
            args.out.join("report.md").display()
        );
    }
    Ok(())
}
