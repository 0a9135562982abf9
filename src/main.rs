//! The `slipsim` command: a thin clap front end over the `slipsim` library; every subcommand
//! is a runner in [`cli`] (this binary's own modules, so the library exports no command line).

use std::process::ExitCode;

use clap::parser::ValueSource;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
mod cli;

/// The exit codes of every command (the README's "Exit codes").
const EXIT_CODES: &str = "\
Exit codes (every command):
  0    done; for `run`: the test completed (full level held for the test time)
  1    another failure (I/O: a write that failed, ...)
  2    bad input (file, flag or value, with where it is), an output that exists (give --force)
       or work beyond the bounds (give --allow-large); nothing written
  3    `run`: the test aborted or stopped on a limit, at any stage including the pre-test;
       its outputs are written and summary.json says why. `spec`: the test exceeds a rating
       of the rig at full level (its verdict line names each and by how much)
  4    numerical failure (step-size underflow, a singular system, divergence, non-finite
       results)
  130  interrupted (Ctrl-C): `run` first writes what it measured (summary.json status
       \"interrupted\"); `simulate`, `study` and `advise` write nothing
`study` and `advise` exit 0 when they finish, whatever their scenarios or candidates did.";

/// `run`'s own exit codes.
const RUN_EXIT_CODES: &str = "\
Exit codes: 0 the test completed; 3 it aborted or stopped on a limit (pre-test included;
outputs written, summary.json says why); 130 interrupted by Ctrl-C (what was measured is
written, summary.json status \"interrupted\"); 2 bad input, an existing output or a run beyond
the bounds (nothing written); 4 numerical failure; 1 another failure.";

/// `spec`'s own exit codes.
const SPEC_EXIT_CODES: &str = "\
Exit codes: 0 the test is feasible (every rating holds at full level); 3 it exceeds a rating
(the verdict line names each and by how much; everything is still printed); 2 bad input (a
bandwidth above 50 kHz or with no control line within the reference, naming `bandwidth`);
4 numerical failure; 1 another failure.";

/// The exit codes of `study` and `advise`.
const FINDINGS_EXIT_CODES: &str = "\
Exit codes: 0 when it finishes, whatever the runs did (an abort is a finding, in the output);
130 interrupted by Ctrl-C (nothing written); 2 bad input; 4 numerical failure; 1 another
failure.";

/// Virtual random-vibration testing of shaker–slip-table assemblies (after Smith, MIT 1994).
#[derive(Parser)]
#[command(name = "slipsim", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write the embedded default test description (Los Alamos T-1000 + 48" table).
    Init(cli::init::InitArgs),
    /// Show the assembled model: nodes, masses, connections, driven nodes and channels.
    Model(cli::model::ModelCmdArgs),
    /// Undamped natural frequencies and mass-normalized mode shapes (the FE plate for a file
    /// with only a `[table]`).
    Modes(cli::modes::ModesArgs),
    /// The finite-element mesh of a file's `[table]`: nodes, elements, DOF, mass check, plan view.
    Mesh(cli::mesh::MeshArgs),
    /// Transfer functions relative to the control channel, their notches, CSV and plots.
    Frf(cli::frf::FrfArgs),
    /// Time-domain simulation under a drive (exact, dp54 or the thesis's rk4; slide-and-bang joint).
    #[command(
        after_help = "Exit codes: 0 done; 2 bad input, an existing output or a simulation beyond the bounds (nothing written); 4 numerical failure; 130 interrupted by Ctrl-C (nothing written); 1 another failure."
    )]
    Simulate(cli::simulate::SimulateArgs),
    /// The closed-loop random vibration test (the main job).
    #[command(after_help = RUN_EXIT_CODES)]
    Run(cli::run::RunArgs),
    /// PSD (g²/Hz), Grms (g), H1 and coherence of accelerometer time histories.
    Analyze(cli::analyze::AnalyzeArgs),
    /// Studies made of many runs: `study thesis` reruns the thesis's chapter-6 investigation.
    #[command(after_help = FINDINGS_EXIT_CODES)]
    Study(cli::study::StudyArgs),
    /// The effective test of a file: reference, band, Grms, the reference's velocity and
    /// displacement, tolerances, limits and level schedule (what `run` would do), and whether
    /// the shaker can run it: the equalized drive's force, stroke, velocity, amplifier voltage
    /// and current against every rating, with a verdict.
    #[command(after_help = SPEC_EXIT_CODES)]
    Spec(cli::spec::SpecArgs),
    /// Placement advisor: where to put the specimen and the control accelerometer(s).
    #[command(after_help = FINDINGS_EXIT_CODES)]
    Advise(cli::advise::AdviseArgs),
    /// Measured vs model transfer functions: overlays, notch table, FRAC per channel.
    Correlate(cli::correlate::CorrelateArgs),
    /// Calibrate the pin joint (Eq. 5.12) and dampers (Eqs 5.13-5.14) to measured data.
    Calibrate(cli::calibrate::CalibrateArgs),
    /// Modes from measured drive-referenced FRFs: LSCF stabilization, LSFD shapes, circle fit.
    Modalfit(cli::modalfit::ModalfitArgs),
}

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let mut args = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // `run`, `simulate` and `study` without `--out` (or `--force`) write to a fresh default
    // directory: the first of `slipsim-run`, `slipsim-run-2`, … that is absent or empty, so the
    // README's `cargo run --release -- run` works twice in a row. A directory given with
    // `--out` is never replaced: an existing non-empty one is refused (exit 2).
    let defaulted = |path: &[&str]| {
        path.iter()
            .try_fold(&matches, |m, name| m.subcommand_matches(name))
            .and_then(|m| m.value_source("out"))
            == Some(ValueSource::DefaultValue)
    };
    match &mut args.command {
        Command::Run(a) if defaulted(&["run"]) && !a.force => {
            a.out = cli::common::fresh_dir(&a.out)
        }
        Command::Simulate(a) if defaulted(&["simulate"]) && !a.force => {
            a.out = cli::common::fresh_dir(&a.out)
        }
        Command::Study(cli::study::StudyArgs {
            command: cli::study::StudyCommand::Thesis(a),
        }) if defaulted(&["study", "thesis"]) && !a.force => a.out = cli::common::fresh_dir(&a.out),
        _ => {}
    }
    // A SIMD level the CPU lacks, or one misspelt, is bad input (results never depend on it).
    if let Err(e) = slipsim::simd::from_env() {
        errln!("error: {e}");
        return ExitCode::from(2);
    }
    // The commands whose long loops read the stop flag take Ctrl-C as "stop and keep what was
    // measured" (exit 130); a second Ctrl-C, or any other command, ends the process at once.
    if matches!(
        args.command,
        Command::Run(_) | Command::Simulate(_) | Command::Study(_) | Command::Advise(_)
    ) {
        let installed = ctrlc::set_handler(|| {
            if slipsim::control::stop::requested() {
                std::process::exit(130);
            }
            slipsim::control::stop::request();
        });
        if let Err(e) = installed {
            errln!("warning: Ctrl-C will not stop cleanly: {e}");
        }
    }
    let result = match &args.command {
        Command::Init(a) => cli::init::run(a),
        Command::Model(a) => cli::model::run(a),
        Command::Modes(a) => cli::modes::run(a),
        Command::Mesh(a) => cli::mesh::run(a),
        Command::Frf(a) => cli::frf::run(a),
        Command::Simulate(a) => cli::simulate::run(a),
        Command::Run(a) => cli::run::run(a),
        Command::Analyze(a) => cli::analyze::run(a),
        Command::Study(a) => cli::study::run(a),
        Command::Spec(a) => cli::spec::run(a),
        Command::Advise(a) => cli::advise::run(a),
        Command::Correlate(a) => cli::correlate::run(a),
        Command::Calibrate(a) => cli::calibrate::run(a),
        Command::Modalfit(a) => cli::modalfit::run(a),
    };
    let code = match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            errln!("{:?}", e.report());
            e.exit_code()
        }
    };
    // A write error other than a closed pipe (see `cli::out`) is a failure of its own.
    match cli::out::take_error() {
        Some(msg) if code == ExitCode::SUCCESS => {
            errln!("error: {msg}");
            ExitCode::from(1)
        }
        _ => code,
    }
}
