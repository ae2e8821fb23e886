//! The `roomtour` command-line tool: a thin dispatcher; each subcommand lives in `cli/`.
//!
//! Exit status: 0 the command (or mission) succeeded, 1 the mission ended in failure (or an
//! output could not be written), 2 invalid input (bad mission file, map, world or option).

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

// Made once per process: the size of the largest variant (`run`'s options) does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
enum Commands {
    /// Load a mission file and report every problem, without running it.
    Check(cli::check::Args),
    /// Share one map's rooms among robots running `roomtour serve` (ROS 2), re-dispatching a
    /// lost robot's rooms.
    Fleet(cli::fleet::Args),
    /// Print a mission's structure as a DOT or Mermaid graph.
    Graph(cli::graph::Args),
    /// Segment a map and plan the closed tour through its rooms.
    Plan(cli::plan::Args),
    /// Run a mission (default: in the simulator on the built-in building).
    Run(cli::run::Args),
    /// Print the JSON Schema of mission files.
    Schema(cli::schema::Args),
    /// Split a map into rooms and write labels, a picture and room facts.
    Segment(cli::segment::Args),
    /// Serve missions as a ROS 2 action (roomtour_interfaces/action/RunMission), one at a time.
    Serve(cli::serve::Args),
    /// Run test files (missions against scripted mock scenarios) and report transition coverage.
    Test(cli::test::Args),
    /// Replay a recorded trace in the viewer's page, with a time slider.
    View(cli::view::Args),
}

fn main() -> ExitCode {
    // Before anything allocates: freed map-sized buffers go back to the system (glibc).
    roomtour_missions::malloc::fix_mmap_threshold();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            // clap's own exit codes: 0 for --help/--version, 2 for bad arguments.
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match cli.command {
        Commands::Check(args) => cli::check::run(&args),
        Commands::Fleet(args) => cli::fleet::run(&args),
        Commands::Graph(args) => cli::graph::run(&args),
        Commands::Plan(args) => cli::plan::run(&args),
        // Several robots (`--robots`, a world's `robots:`) run as a fleet.
        Commands::Run(args) => match cli::run_fleet::wanted(&args) {
            Ok(true) => cli::run_fleet::run(&args),
            Ok(false) => cli::run::run(&args),
            Err(e) => Err(e),
        },
        Commands::Schema(args) => cli::schema::run(&args),
        Commands::Segment(args) => cli::segment::run(&args),
        Commands::Serve(args) => cli::serve::run(&args),
        Commands::Test(args) => cli::test::run(&args),
        Commands::View(args) => cli::view::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("roomtour: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
