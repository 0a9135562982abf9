//! `slipsim advise`: the placement advisor (issue 8) — where to bolt the specimen and where the
//! control accelerometer goes. Validates every flag first, then evaluates
//! ([`slipsim::study::advise`]), then prints; with `--out DIR` or `--report FILE` it also
//! writes its page ([`slipsim::report::advise_report`]).

use serde::Serialize;

use super::common::parse_band;
use super::common::{ModelArgs, to_json};
use super::error::{CliError, CliResult, bad_msg, failed_msg};
use slipsim::control::{Strategy, TestSpec};
use slipsim::model::Assembly;
use slipsim::model::file::TestDoc;
use slipsim::study::advise::{
    Advice, AdviseError, AdviseParams, Candidate, ControlSet, NEAR_TIE_DB, Verification, advise_on,
    explain, verify_on,
};
use slipsim::units::{Dimension, parse_with_unit};

/// Arguments of `slipsim advise`.
#[derive(Debug, Clone, clap::Args)]
pub struct AdviseArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    #[command(flatten)]
    /// Physical or ideal shaker.
    pub shaker: super::common::ShakerArgs,
    /// Also apply the armature-acceleration limit of the versions before the physical drive
    /// path (rated random force / total moving mass with the specimen).
    #[arg(long)]
    pub acceleration_limit: bool,
    /// Specimen mass with its unit, e.g. `56lb` or `25.4kg` (default: the file's one `[[test_mass]]`, which the
    /// advisor then moves, else 56 lb). With `--specimen`, the file's test masses stay where
    /// they are.
    #[arg(long)]
    pub specimen: Option<String>,
    /// Candidate specimen locations, e.g. `5-8,2-5` (default: every pair of adjacent table
    /// nodes).
    #[arg(long, value_delimiter = ',', value_name = "N1-N2")]
    pub at: Vec<String>,
    /// Candidate control sets, e.g. `2,5,8,7+9`: a channel alone, or channels joined by `+`,
    /// which are evaluated both averaged and as an extremal (maximum) set (default: every table
    /// channel, and every pair of table channels averaged and maximum).
    #[arg(long, value_delimiter = ',', value_name = "SET")]
    pub control_candidates: Vec<String>,
    /// Band of the notch search and the over-test, Hz, as START:STOP.
    #[arg(long, default_value = "10:2000", allow_hyphen_values = true)]
    pub band: String,
    /// Line spacing of the band, Hz.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub df: f64,
    /// Deepest first notch of the control signal still feasible, dB.
    #[arg(long, default_value_t = 40.0, allow_hyphen_values = true)]
    pub max_notch_depth: f64,
    /// Take the reference (breakpoints, slopes, bandwidth, lines) from this test file's `[test]`
    /// instead of the model file's (or Table 4.4's).
    #[arg(long, value_name = "FILE")]
    pub profile: Option<std::path::PathBuf>,
    /// Rows of the ranked table.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run the closed-loop test for the top N candidates.
    #[arg(long, value_name = "N")]
    pub verify: Option<usize>,
    /// Test time at full level of the verification runs with its unit, e.g. `10s`.
    #[arg(long, default_value = "10s")]
    pub verify_duration: String,
    /// Write the advisor's page, `DIR/report.html` (one self-contained HTML file: the
    /// recommendation and its reasons, the ranking, the infeasible candidates, the verification).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Write the page to this file instead (implies a page even without `--out`).
    #[arg(long, value_name = "FILE")]
    pub report: Option<std::path::PathBuf>,
    /// Overwrite an existing page or output directory.
    #[arg(long)]
    pub force: bool,
}

#[derive(Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    advice: &'a Advice,
    #[serde(skip_serializing_if = "Option::is_none")]
    verification: Option<&'a [Verification]>,
}

fn advise_err(e: AdviseError) -> CliError {
    // A verification run stopped by Ctrl-C is the interrupt, whatever failed after it.
    if slipsim::control::stop::requested() {
        return CliError::Interrupted(miette::miette!(
            "interrupted (exit code 130): the verification runs are incomplete"
        ));
    }
    match e {
        AdviseError::Frf(f) => match f {
            slipsim::frf::FrfError::BadBand { .. }
            | slipsim::frf::FrfError::UnknownChannel { .. } => bad_msg(f),
            other => {
                let numerical = other.is_numerical();
                super::error::computed(other, numerical)
            }
        },
        AdviseError::Verify(_) => failed_msg(e),
        // A numerical failure of a verification run exits 4, as in `run` (issue #22 item 1).
        AdviseError::VerifyRun { ref source, .. } => {
            let numerical = source.is_numerical();
            super::error::computed(e, numerical)
        }
        AdviseError::Spec(s) => CliError::BadInput(miette::Report::new(s)),
        other => bad_msg(other),
    }
}

/// Parse `--control-candidates` items into control sets.
pub fn parse_control_sets(items: &[String]) -> Result<Vec<ControlSet>, CliError> {
    let mut out = vec![];
    for it in items {
        let chans: Vec<String> = it.split('+').map(|s| s.trim().to_string()).collect();
        if chans.iter().any(|c| c.is_empty()) {
            return Err(bad_msg(format!(
                "--control-candidates `{it}`: empty channel name"
            )));
        }
        if chans.len() == 1 {
            out.push(ControlSet::single(&chans[0]));
        } else {
            for strategy in [Strategy::Average, Strategy::Maximum] {
                out.push(ControlSet {
                    channels: chans.clone(),
                    strategy,
                });
            }
        }
    }
    Ok(out)
}

/// Parse `--at` items (`5-8`) into node pairs.
pub fn parse_locations(items: &[String]) -> Result<Vec<[String; 2]>, CliError> {
    items
        .iter()
        .map(|it| {
            let (a, b) = it.split_once('-').ok_or_else(|| {
                bad_msg(format!(
                    "--at `{it}`: expected two nodes joined by `-`, e.g. 5-8"
                ))
            })?;
            Ok([a.trim().to_string(), b.trim().to_string()])
        })
        .collect()
}

/// The `[test]` part: the model file's (or Table 4.4), with `--profile`'s reference.
fn test_doc(args: &AdviseArgs, asm: &Assembly) -> Result<TestDoc, CliError> {
    let mut doc = asm.test_doc().cloned().unwrap_or_default();
    if let Some(p) = &args.profile {
        let prof = super::common::load_assembly(Some(p))?;
        let Some(t) = prof.test_doc().cloned() else {
            return Err(bad_msg(format!(
                "--profile {}: the file has no [test] part",
                p.display()
            )));
        };
        TestSpec::for_assembly(&t, asm).map_err(|e| {
            CliError::BadInput(miette::Report::new(e).with_source_code(prof.source().clone()))
        })?;
        doc.reference = t.reference;
        doc.initial_slope = t.initial_slope;
        doc.final_slope = t.final_slope;
        doc.bandwidth = t.bandwidth;
        doc.lines = t.lines;
    }
    TestSpec::for_assembly(&doc, asm).map_err(|e| {
        CliError::BadInput(miette::Report::new(e).with_source_code(asm.source().clone()))
    })?;
    Ok(doc)
}

fn row(i: usize, c: &Candidate) -> String {
    let notch = c
        .first_notch_hz
        .zip(c.first_notch_depth_db)
        .map_or("none".to_string(), |(f, d)| format!("{f:.0} Hz/{d:.0}dB"));
    let f = &c.input;
    format!(
        "{:>4}{} {:<6} {:<8} {:<7} {:>6.2} {:>5.1} {:>+6.1}@{:<4.0} {:>+5.1} {:>+6.1} {:>3} {:>13} {:>6.2} {:>7.0}  {}",
        i + 1,
        if c.near_tie { "*" } else { " " },
        c.specimen,
        c.control.join(","),
        match c.strategy {
            Strategy::Single => "single",
            Strategy::Average => "average",
            Strategy::Maximum => "maximum",
        },
        f.rms_db,
        f.outside_pct,
        f.worst_db,
        f.worst_hz,
        f.over_db,
        f.under_db,
        c.separation.map_or("-".to_string(), |d| d.to_string()),
        notch,
        c.drive_rms_g,
        c.force_rms_lbf,
        if c.feasible {
            c.closest_limit.as_ref().map_or("ok".to_string(), |(w, m)| {
                format!("ok; {w} margin {m:.0} %")
            })
        } else {
            c.reason.clone()
        }
    )
}

/// The specimen the advisor moves: its mass, kg, where it comes from (for the output) and,
/// when it is the file's `[[test_mass]]`, where the file put it.
struct Specimen {
    mass: f64,
    source: String,
    file_location: Option<String>,
}

/// The specimen: `--specimen`, else the file's one `[[test_mass]]` (taken off the model the
/// advisor starts from, so that it is not counted twice), else 56 lb. Several test masses in
/// the file without `--specimen` are refused: the advisor moves one specimen.
fn specimen_of(
    args: &AdviseArgs,
    file: &Assembly,
    asm: Assembly,
) -> Result<(Assembly, Specimen), CliError> {
    let parse = |text: &str, what: &str| -> Result<f64, CliError> {
        let mass = parse_with_unit(text, Dimension::Mass)
            .map_err(|e| bad_msg(format!("{what} {text}: {e}")))?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(bad_msg(format!("{what} {text}: the mass must be positive")));
        }
        Ok(mass)
    };
    if let Some(text) = &args.specimen {
        let mass = parse(text, "--specimen")?;
        let source = if asm.lumped().test_masses.is_empty() {
            text.clone()
        } else {
            format!(
                "{text}; the file's {} test mass(es) stay in place",
                asm.lumped().test_masses.len()
            )
        };
        return Ok((
            asm,
            Specimen {
                mass,
                source,
                file_location: None,
            },
        ));
    }
    let m = asm.lumped();
    match m.test_masses.as_slice() {
        [] => Ok((
            asm,
            Specimen {
                mass: parse("56lb", "the default specimen")?,
                source: "56lb, the default".into(),
                file_location: None,
            },
        )),
        [t] => {
            let mass = m.nodes[t.node].mass;
            let at = format!(
                "{}-{}",
                m.nodes[t.between[0]].name, m.nodes[t.between[1]].name
            );
            // The model without the file's test mass, the variants applied again.
            let mut bare = file.without_test_masses().map_err(CliError::BadInput)?;
            args.model.apply(&mut bare)?;
            Ok((
                bare,
                Specimen {
                    mass,
                    source: format!("the file's [[test_mass]] at {at}, moved by the advisor"),
                    file_location: Some(at),
                },
            ))
        }
        many => Err(bad_msg(format!(
            "the file has {} test masses: advise moves one specimen; give --specimen MASS (the \
             file's test masses then stay where they are)",
            many.len(),
        ))),
    }
}

/// Where the file's own setup (its test mass's place and its `[test]` control) ranks among
/// the candidates, with its figures; `None` when it is not among them.
fn file_setup_rank(
    advice: &Advice,
    specimen: &Specimen,
    doc: &TestDoc,
    model: &slipsim::model::Model,
) -> Option<String> {
    let spec = slipsim::control::TestSpec::from_doc(doc, model).ok()?;
    let at = specimen.file_location.as_deref()?;
    let (i, c) = advice.candidates.iter().enumerate().find(|(_, c)| {
        c.specimen == at
            && c.control == spec.control
            && (c.control.len() == 1 || c.strategy == spec.strategy)
    })?;
    Some(format!(
        "the file's setup (specimen at {at}, control {}) ranks {} of {}: input rms {:.2} dB, {:.1} % of lines outside ±{:.0} dB{}",
        slipsim::control::reference::label(&spec.control, spec.strategy),
        i + 1,
        advice.candidates.len(),
        c.input.rms_db,
        c.input.outside_pct,
        slipsim::study::advise::OUT_DB,
        if c.feasible { "" } else { "; infeasible" }
    ))
}

/// Run `slipsim advise`.
pub fn run(args: &AdviseArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    let page = match (&args.report, &args.out) {
        (Some(p), _) => {
            super::common::check_output_file(p, "--report", args.force)?;
            Some(p.clone())
        }
        (None, Some(d)) => {
            super::common::check_output_dir(d, "--out", args.force)?;
            Some(d.join("report.html"))
        }
        (None, None) => None,
    };
    let file = super::common::load_assembly(args.model.file.as_deref())?;
    let mut asm = file.clone();
    args.model.apply(&mut asm)?;
    let (asm, specimen) = specimen_of(args, &file, asm)?;
    super::common::reduce(&asm)?;
    let mass = specimen.mass;
    let band = parse_band(&args.band, args.df)?;
    if !(args.max_notch_depth.is_finite() && args.max_notch_depth > 0.0) {
        return Err(bad_msg(format!(
            "--max-notch-depth {}: must be a positive number of dB",
            args.max_notch_depth
        )));
    }
    let duration = parse_with_unit(&args.verify_duration, Dimension::Time)
        .map_err(|e| bad_msg(format!("--verify-duration {}: {e}", args.verify_duration)))?;
    if duration.is_nan() || duration <= 0.0 {
        return Err(bad_msg("--verify-duration: must be positive"));
    }
    let doc = test_doc(args, &asm)?;
    let params = AdviseParams {
        specimen_mass: mass,
        locations: parse_locations(&args.at)?,
        controls: parse_control_sets(&args.control_candidates)?,
        band,
        max_notch_depth_db: args.max_notch_depth,
        drive: args.shaker.drive(asm.lumped()),
        acceleration_limit: args.acceleration_limit,
        ..AdviseParams::default()
    };
    let advice = advise_on(&asm, &doc, &params).map_err(advise_err)?;
    let verification = match args.verify {
        None | Some(0) => None,
        Some(n) => {
            let top: Vec<&Candidate> = advice.candidates.iter().take(n).collect();
            Some(verify_on(&asm, &doc, mass, &top, duration, &params).map_err(advise_err)?)
        }
    };
    if slipsim::control::stop::requested() {
        return Err(super::error::CliError::Interrupted(miette::miette!(
            "interrupted (exit code 130): the verification runs are incomplete"
        )));
    }
    if let Some(path) = &page {
        let drive = match params.drive {
            slipsim::model::DriveKind::Voltage => "volts into the amplifier (physical drive path)",
            slipsim::model::DriveKind::Acceleration => {
                "prescribed armature acceleration (ideal shaker)"
            }
        };
        let meta = super::page::page_meta(args.model.file.as_deref(), None, drive);
        let html = slipsim::report::advise_report::advise_html(
            &meta,
            asm.title(),
            &advice,
            &explain(&advice),
            args.top,
            verification.as_deref(),
        )
        .map_err(|e| failed_msg(format!("the report: {e}")))?;
        slipsim::io::write_atomic(path, html.as_bytes())
            .map_err(|e| failed_msg(format!("writing {}: {e}", path.display())))?;
    }
    if args.json {
        crate::outln!(
            "{}",
            to_json(&Output {
                advice: &advice,
                verification: verification.as_deref(),
            })?
        );
        return Ok(());
    }
    crate::outln!(
        "{} — specimen {:.1} kg ({}), reference {:.3} Grms; {} candidates, {} feasible",
        asm.title(),
        mass,
        specimen.source,
        advice.reference_grms,
        advice.candidates.len(),
        advice.candidates.iter().filter(|c| c.feasible).count()
    );
    crate::outln!(
        "specimen input re reference over the band (* near tie: within {NEAR_TIE_DB} dB of the best feasible rms); sep. = control-specimen grid steps"
    );
    crate::outln!(
        "rank  spec.  control  strat.  rms dB out%  worst dB@Hz  over  under sep   first notch drive g force lbf  status"
    );
    for (i, c) in advice.candidates.iter().take(args.top).enumerate() {
        crate::outln!("{}", row(i, c));
    }
    let infeasible: Vec<(usize, &Candidate)> = advice
        .candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.feasible)
        .collect();
    if !infeasible.is_empty() {
        crate::outln!("\ninfeasible ({}):", infeasible.len());
        for (i, c) in infeasible.iter().take(args.top.max(10)) {
            crate::outln!("{}", row(*i, c));
        }
        if infeasible.len() > args.top.max(10) {
            crate::outln!(
                "  … and {} more (--json lists every candidate)",
                infeasible.len() - args.top.max(10)
            );
        }
    }
    if let Some(line) = file_setup_rank(&advice, &specimen, &doc, asm.lumped()) {
        crate::outln!("\n{line}");
    }
    crate::outln!("\n{}", explain(&advice));
    if let Some(v) = &verification {
        crate::outln!("closed-loop verification ({} s at full level):", duration);
        for r in v {
            crate::outln!(
                "  specimen {} control {} ({:?}): {:?} — {}; loops to tolerance {}; drive {:.2} g rms at {:+.1} dB",
                r.specimen,
                r.control.join(","),
                r.strategy,
                r.status,
                r.reason,
                r.loops_to_tolerance
                    .map_or("-".to_string(), |l| l.to_string()),
                r.drive_rms_g,
                r.final_level_db
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A verification run's numerical failure is exit 4, its setup failure exit 1.
    #[test]
    fn verification_failures_map_to_their_exit_codes() {
        let numerical = AdviseError::VerifyRun {
            specimen: "5-8".into(),
            source: slipsim::control::RunError::Sim {
                loop_index: 3,
                level_db: -6.0,
                source: slipsim::sim::SimError::Decomposition("singular".into()),
            },
        };
        let e = advise_err(numerical);
        assert!(matches!(e, CliError::Numerical(_)), "{e:?}");
        assert!(format!("{e:?}").contains("5-8"));
        let setup = AdviseError::VerifyRun {
            specimen: "5-8".into(),
            source: slipsim::control::RunError::Setup("no drive".into()),
        };
        assert!(matches!(advise_err(setup), CliError::Failed(_)));
    }
}
