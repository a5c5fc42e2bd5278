//! Argument parsing and dispatch. Errors print as one line
//! `pevsize: <cause chain>` on stderr with exit code 2; a closed pipe on
//! stdout exits 0.

mod cycles;
mod fit;
mod map;
mod output;
mod simulate;
mod sweep;
mod wheels;

use std::io::{self, Write};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Command-line arguments.
#[derive(Debug, Parser)]
#[command(
    name = "pevsize",
    version,
    about = "Size vehicle powertrains by drive-cycle simulation"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Properties of the standard cycles and the EcoCAR 4-cycle sub-cycles.
    Cycles(cycles::CyclesArgs),
    /// The glider's "at the wheels" energy table over the 4-cycle (MODEL.md §4).
    Wheels(wheels::WheelsArgs),
    /// A vehicle's masses, performance, cycle energy and requirements.
    Simulate(simulate::SimulateArgs),
    /// A machine's efficiency map and full-load curve as CSV (or, with
    /// `--grid`, the map a `model = "map"` engine or motor reads).
    Map(map::MapArgs),
    /// Model coefficients from measured data: Willans engine or motor
    /// coefficients from a map, road-load A, B, C from a coast-down log.
    Fit(fit::FitArgs),
    /// Sweep the vehicle file's `[sweep]` grid into a Pareto front (the main job).
    Sweep(sweep::SweepArgs),
    /// Merge the outputs of `sweep --shard K/N` into the front of their union.
    Merge(sweep::MergeArgs),
}

/// Runs the CLI and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Command::Cycles(a) => cycles::run(&a),
        Command::Wheels(a) => wheels::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Map(a) => map::run(&a),
        Command::Fit(a) => fit::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Merge(a) => sweep::merge(&a),
    }
    .and_then(|text| write_stdout(&text));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(io::stderr(), "pevsize: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn write_stdout(text: &str) -> anyhow::Result<()> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error
        .chain()
        .filter_map(|e| e.downcast_ref::<io::Error>())
        .any(|e| e.kind() == io::ErrorKind::BrokenPipe)
}
