//! The `roomtour` command-line tool: a thin dispatcher; each subcommand lives in `cli/`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use roomtour_missions::cli;

/// Room-by-room robot missions: segment maps into rooms, plan tours, run missions.
#[derive(Debug, Parser)]
#[command(name = "roomtour", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Commands,
}

#[derive(Debug, Subcommand)]
enum Commands {
    /// Split a map into rooms and write labels, a picture and room facts.
    Segment(cli::segment::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Commands::Segment(args) => cli::segment::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("roomtour: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
