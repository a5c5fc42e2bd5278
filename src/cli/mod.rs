//! Argument parsing and dispatch. Errors, usage errors included, print as
//! one line `pevsize: <cause chain>` on stderr with exit code 2 (user text
//! in them escaped and cut to length); a closed pipe on stdout exits 0.

mod cycles;
mod fit;
mod map;
mod output;
mod plot;
mod report;
mod simulate;
mod slurm;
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
    /// The glider's "at the wheels" energy table over the 4-cycle (docs/model.md §4).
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
    /// Write (and submit) a sweep as a Slurm job array plus a dependent merge.
    Slurm(slurm::SlurmArgs),
    /// Figures as SVG: a sweep's front, an efficiency map, the tractive-force diagram, a trace.
    Plot(plot::PlotArgs),
    /// One self-contained HTML page of a sweep's output folder.
    Report(report::ReportArgs),
}

/// The help of a `--cycle` option: `what`, the standard cycles it may
/// name (the names of every [`pevsize::StandardCycle`]) and `default`.
fn cycle_help(what: &str, default: &str) -> String {
    let names: Vec<&str> = pevsize::StandardCycle::ALL
        .iter()
        .map(|c| c.name())
        .collect();
    format!(
        "{what}: a standard cycle ({}) or a cycle CSV file{default}",
        names.join(", ")
    )
}

/// Runs the CLI and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(args) => args,
        Err(e) => return parse_error(&e),
    };
    let result = match args.command {
        Command::Cycles(a) => cycles::run(&a),
        Command::Wheels(a) => wheels::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Map(a) => map::run(&a),
        Command::Fit(a) => fit::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Merge(a) => sweep::merge(&a),
        Command::Slurm(a) => slurm::run(&a),
        Command::Plot(a) => plot::run(&a),
        Command::Report(a) => report::run(&a),
    }
    .and_then(|text| write_stdout(&text));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => fail(&format!("{e:#}")),
    }
}

/// Prints `pevsize: <message>` as one line on stderr; exit code 2.
fn fail(message: &str) -> ExitCode {
    let _ = writeln!(io::stderr(), "pevsize: {}", one_line(message));
    ExitCode::from(2)
}

/// Help and version print as clap renders them; a usage error prints as
/// one line: clap's message (its first paragraph) and where to find help.
fn parse_error(error: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        error.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = error.print();
        return ExitCode::from(u8::try_from(error.exit_code()).unwrap_or(2));
    }
    let rendered = error.render().to_string();
    let message: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let message = message.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    fail(&format!("{message} (see `{} --help`)", help_command()))
}

/// `pevsize <subcommand>` when the arguments name one, else `pevsize`.
fn help_command() -> String {
    let command = <Args as clap::CommandFactory>::command();
    let names: Vec<&str> = command.get_subcommands().map(|c| c.get_name()).collect();
    std::env::args()
        .skip(1)
        .find(|a| names.contains(&a.as_str()))
        .map_or_else(|| "pevsize".into(), |name| format!("pevsize {name}"))
}

/// Longest run of characters without a space an error message shows.
const MAX_WORD_CHARS: usize = 200;
/// Longest error message shown, characters.
const MAX_MESSAGE_CHARS: usize = 1000;

/// `message` made safe for one terminal line: control characters
/// [`escaped`](pevsize::error::escaped), a run of more than
/// [`MAX_WORD_CHARS`] characters without a space and the whole message past
/// [`MAX_MESSAGE_CHARS`] cut with `…`.
fn one_line(message: &str) -> String {
    let mut line = String::new();
    let (mut chars, mut word) = (0, 0);
    for c in pevsize::error::escaped(message.to_string()).chars() {
        word = if c == ' ' { 0 } else { word + 1 };
        if word > MAX_WORD_CHARS {
            if word == MAX_WORD_CHARS + 1 {
                line.push('…');
            }
            continue;
        }
        chars += 1;
        if chars > MAX_MESSAGE_CHARS {
            line.push('…');
            break;
        }
        line.push(c);
    }
    line
}

/// Prints each of `warnings` about the vehicle file `file` on stderr, one
/// line each.
fn warn(file: &std::path::Path, warnings: &[String]) {
    for warning in warnings {
        eprintln!("pevsize: warning: {}: {warning}", file.display());
    }
}

/// The vehicle of `file`, its load notes printed as warnings.
fn load_vehicle(file: &std::path::Path) -> anyhow::Result<pevsize::Vehicle> {
    let vehicle = pevsize::Vehicle::from_file(file)?;
    warn(file, &vehicle.notes);
    Ok(vehicle)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_one_safe_line() {
        assert_eq!(
            one_line("a.toml: key: bad\nline"),
            "a.toml: key: bad\\nline"
        );
        assert_eq!(one_line("x \u{1b}[31mred"), "x \\u{1b}[31mred");
        assert_eq!(one_line("rtl \u{202e}txt"), "rtl \\u{202e}txt");
        assert_eq!(one_line("unit: 5 °C — ok"), "unit: 5 °C — ok");
        let long = format!("k: `{}` is bad", "a".repeat(5000));
        let shown = one_line(&long);
        assert_eq!(shown, format!("k: `{}… is bad", "a".repeat(199)));
        let many = "word ".repeat(1000);
        assert_eq!(one_line(&many).chars().count(), MAX_MESSAGE_CHARS + 1);
    }
}
