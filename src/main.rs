//! The `slipsim` command: parses arguments and hands them to a runner in [`slipsim::cli`].

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Virtual random-vibration testing of shaker–slip-table assemblies.
#[derive(Debug, Parser)]
#[command(name = "slipsim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// PSD (g²/Hz), Grms (g), H1 and coherence of accelerometer time histories.
    Analyze(slipsim::cli::analyze::AnalyzeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Analyze(args) => slipsim::cli::analyze::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("{:?}", err.report());
            err.exit_code()
        }
    }
}
