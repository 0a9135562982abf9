//! `slipsim study`: investigations made of many analyses. `slipsim study thesis` reruns the
//! thesis's chapter-6 configurations and writes `report.html`, `report.md`, its figures and
//! `study.json`.

use std::path::PathBuf;

use super::common::{load_file, to_json};
use super::run::spec_for;
use super::{CliResult, bad_msg, failed_msg};
use crate::study::{
    StudyParams, Verdict, run_study, thesis::to_json as study_json, thesis_scenarios,
};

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
    /// the thesis's labels (table 1–9, control 8, 5, 2, pin joint).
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
    #[arg(long, default_value_t = crate::control::run::DEFAULT_RUN_SEED)]
    pub seed: u64,
    /// Test time at full level of every run (overrides the file's), e.g. `20s`; default the
    /// file's (Table 4.4: 5 min).
    #[arg(long)]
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
    // 1. Validate everything.
    if let Some(p) = &args.file
        && super::frf::is_hybrid_file(p)
    {
        return Err(bad_msg(format!(
            "study thesis {}: not for the hybrid FE model: its scenarios hang masses between the lumped table nodes 1-9 and need the slide-and-bang joint, which the hybrid does not have; on a hybrid file use `advise` (control location and specimen placement), `run`/`simulate`/`frf`/`modes` with --mass M@P1-P2 (table points) and --pin-scale",
            p.display()
        )));
    }
    let loaded = load_file(args.file.as_deref())?;
    let spec = spec_for(&loaded, &[], None, args.duration.as_deref())?;
    let file_duration_s = spec_for(&loaded, &[], None, None)?.duration_s;
    let model = &loaded.model;
    for sc in thesis_scenarios() {
        sc.model(model).map_err(bad_msg)?;
    }
    let runs = thesis_scenarios().len() * crate::study::thesis::STUDY_SEEDS;
    super::bounds::check_run(&spec, model.channels.len(), runs, args.allow_large)?;
    // 2. Compute.
    let n = thesis_scenarios().len() as u64;
    let bar = if !args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(n);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} scenarios {elapsed} {msg}",
            )
            .expect("template"),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let params = StudyParams {
        seed: args.seed,
        parallel: !args.serial,
        drive: Some(args.shaker.drive(model)),
        ..StudyParams::default()
    };
    let progress = |name: &str| {
        bar.inc(1);
        bar.set_message(name.to_string());
    };
    let study = run_study(model, &spec, &params, &progress).map_err(|e| {
        let numerical = e.is_numerical();
        super::computed(e, numerical)
    })?;
    if crate::control::stop::requested() {
        return Err(super::CliError::Interrupted(miette::miette!(
            "interrupted (exit code 130): the study is incomplete; nothing written"
        )));
    }
    bar.finish_and_clear();
    // 3. Write.
    let meta = super::page::page_meta(
        args.file.as_deref(),
        Some(args.seed),
        match args.shaker.drive(model) {
            crate::model::DriveKind::Voltage => "volts into the amplifier (physical drive path)",
            crate::model::DriveKind::Acceleration => {
                "prescribed armature acceleration (ideal shaker)"
            }
        },
    );
    let mut notes = vec![];
    if let Some(d) = &args.duration {
        notes.push(format!(
            "Quick study: every run holds full level for {d} (--duration) instead of the file's {:.0} s; verdicts that rest on the run length (tolerance, limits, loops) may differ from the full study's.",
            file_duration_s
        ));
    }
    crate::report::study_report::write_report(&args.out, &study, &meta, &notes)
        .map_err(failed_msg)?;
    let json = to_json(&study_json(&study, true))? + "\n";
    let path = args.out.join("study.json");
    crate::io::write_atomic(&path, json.as_bytes())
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
