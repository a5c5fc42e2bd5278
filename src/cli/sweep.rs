//! `pevsize sweep` (a vehicle file's `[sweep]` grid into a Pareto front) and
//! `pevsize merge` (shard outputs into the front of their union).
//!
//! Output folder: `-o DIR`, by default `sweep-out/<file stem>/` in the
//! vehicle file's folder (`sweep-out/<file stem>.<procedure>/` under
//! `--procedure`); a shard K of N writes into its subfolder
//! `shard-K-of-N/`, so that `merge DIR/shard-* -o DIR` finds every shard
//! and puts the merged front where the unsharded run would. The folder
//! receives `front.csv`, `all.csv` (with `--all`) and, last, `summary.json`,
//! each written to a temporary file (`.pevsize-tmp-…`) in the same folder
//! and renamed into place. A run first removes the folder's old
//! `summary.json` and the temporary files a killed run left, so a folder is
//! complete exactly when it has a `summary.json`. Ctrl-C and SIGTERM stop
//! the run and remove its temporary files.

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};

use super::output::{csv_text, json_text, remove_stray_temp_files, write_atomically, OutputFile};
use pevsize::sweep::output::{self, DesignRow, Layout, ShardFront};
use pevsize::sweep::shards::Coverage;
use pevsize::sweep::{FrontKind, Observer, Outcome, Shard, Summary, Sweep};

/// Arguments of `pevsize sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Vehicle file (TOML) with a `[sweep]` table.
    vehicle: PathBuf,
    /// Output folder [default: sweep-out/<file stem>/ next to the vehicle file].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    out: Option<PathBuf>,
    /// Evaluate every design under this test procedure (ecocar,
    /// epa_combined, wltp, nedc) instead of the file's `[procedure]`.
    #[arg(long, value_name = "NAME")]
    procedure: Option<String>,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Evaluate only shard K of N (0 <= K < N), a contiguous design_id
    /// range, into DIR/shard-K-of-N/; `auto`: K and N of this Slurm
    /// job-array task.
    #[arg(long, value_name = "K/N|auto")]
    shard: Option<ShardArg>,
    /// Also write every design's row to all.csv.
    #[arg(long)]
    all: bool,
}

/// Arguments of `pevsize merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of the N shards of one grid (`DIR/shard-*`).
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Folder for the merged front.csv and summary.json.
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    out: PathBuf,
}

/// Most worker threads `--threads` may ask for.
const MAX_THREADS: usize = 1024;

const FRONT: &str = "front.csv";
const SUMMARY: &str = "summary.json";
const ALL: &str = "all.csv";

/// The `--shard` value: `K/N`, or `auto` for a Slurm job-array task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ShardArg {
    /// K and N from the job array (`SLURM_ARRAY_TASK_ID`, …).
    Auto,
    /// K and N as given.
    Fixed(Shard),
}

impl FromStr for ShardArg {
    type Err = pevsize::Error;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "auto" => Ok(ShardArg::Auto),
            _ => text.parse().map(ShardArg::Fixed),
        }
    }
}

impl ShardArg {
    /// The shard, reading the Slurm variables for `auto`.
    fn resolve(self) -> pevsize::Result<Shard> {
        match self {
            ShardArg::Auto => Shard::from_slurm(|name| std::env::var(name).ok()),
            ShardArg::Fixed(shard) => Ok(shard),
        }
    }
}

/// The subfolder of shard K of N in a sweep's folder: `shard-K-of-N`.
pub fn shard_folder(shard: Shard) -> String {
    format!("shard-{}-of-{}", shard.index, shard.count)
}

/// Progress bar (on a terminal only) and the Ctrl-C flag.
struct Progress {
    bar: Option<ProgressBar>,
    stop: Arc<AtomicBool>,
}

impl Observer for Progress {
    fn design_done(&self) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
    }

    fn cancelled(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

impl Progress {
    fn new(designs: u64) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
            .context("cannot install the Ctrl-C handler")?;
        let bar = std::io::stderr().is_terminal().then(|| {
            let style = ProgressStyle::with_template(
                "{wide_bar} {pos}/{len} designs, {per_sec}, {eta} left",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar());
            ProgressBar::new(designs).with_style(style)
        });
        Ok(Progress { bar, stop })
    }
}

/// Runs the sweep (or one shard of it) and writes its outputs.
pub fn run(args: &SweepArgs) -> anyhow::Result<String> {
    let threads = args.threads.unwrap_or(0);
    if threads > MAX_THREADS {
        bail!("--threads {threads}: at most {MAX_THREADS} worker threads");
    }
    if let Some(name) = &args.procedure {
        super::simulate::preset(name)?;
    }
    let sweep = Sweep::from_file_under(&args.vehicle, args.procedure.as_deref())?;
    super::warn(&args.vehicle, &sweep.notes);
    let shard = args.shard.map(ShardArg::resolve).transpose()?;
    let mut out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.vehicle, args.procedure.as_deref()));
    if let Some(shard) = shard {
        out.push(shard_folder(shard));
    }
    let shard = shard.unwrap_or(Shard::WHOLE);
    prepare_out(&out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    let range = shard.range(sweep.grid.size());
    let progress = Progress::new(range.end - range.start)?;
    let header = Layout::of(&sweep).header();
    // A design whose evaluation panics is a counted failure with its message
    // in summary.json; the default hook would print each (with a backtrace).
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let outcome = if args.all {
        pool.install(|| run_with_all(&sweep, shard, &progress, &header, &out))
    } else {
        pool.install(|| {
            sweep
                .run(shard, &progress, None)
                .map_err(anyhow::Error::from)
        })
    };
    std::panic::set_hook(hook);
    let mut outcome = outcome?;
    if let Some(bar) = &progress.bar {
        bar.finish_and_clear();
    }
    finish(&out, &header, &mut outcome)
}

/// Records the command line, writes the outputs, warns about a front at
/// an axis's bound and returns the summary line.
fn finish(out: &Path, header: &[String], outcome: &mut Outcome) -> anyhow::Result<String> {
    outcome.summary.command = Some(command_line());
    write_outputs(out, header, outcome)?;
    for warning in outcome
        .summary
        .front_at_bounds
        .iter()
        .filter_map(|b| b.warning())
    {
        eprintln!("pevsize: warning: {warning}");
    }
    Ok(summary_line(&outcome.summary, out))
}

/// This process's command line, arguments quoted where a shell needs it.
fn command_line() -> String {
    let mut words = vec!["pevsize".to_string()];
    words.extend(
        std::env::args().skip(1).map(|arg| {
            shlex::try_quote(&arg).map_or_else(|_| format!("{arg:?}"), |q| q.into_owned())
        }),
    );
    words.join(" ")
}

/// `sweep-out/<stem>/` in the vehicle file's folder (`<stem>.<procedure>`
/// under a `--procedure`).
pub fn default_out(vehicle: &Path, procedure: Option<&str>) -> PathBuf {
    let mut stem = pevsize::config::file_stem(vehicle);
    if let Some(procedure) = procedure {
        stem = format!("{stem}.{procedure}");
    }
    let dir = vehicle.parent().unwrap_or(Path::new(""));
    dir.join("sweep-out").join(stem)
}

/// Creates the output folder and removes what a killed run may have left
/// in it (our temporary files) and an earlier run's `summary.json`: the
/// folder is complete again only when this run writes its own.
fn prepare_out(out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    remove_stray_temp_files(out).with_context(|| format!("cannot clean up {}", out.display()))?;
    match std::fs::remove_file(out.join(SUMMARY)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("cannot remove {}", out.join(SUMMARY).display()))
        }
        _ => Ok(()),
    }
}

/// The run with every row streamed to a temporary file, renamed to
/// `all.csv` only when the run completes.
fn run_with_all(
    sweep: &Sweep,
    shard: Shard,
    progress: &Progress,
    header: &[String],
    out: &Path,
) -> anyhow::Result<Outcome> {
    let all = out.join(ALL);
    let mut file =
        OutputFile::create(&all).with_context(|| format!("cannot write {}", all.display()))?;
    let mut writer = csv::Writer::from_writer(BufWriter::new(&mut file));
    writer.write_record(header)?;
    let mut sink = |row: &DesignRow| {
        writer
            .write_record(row.record())
            .map_err(|e| pevsize::Error::Io {
                path: all.clone(),
                source: e.into(),
            })
    };
    let outcome = sweep.run(shard, progress, Some(&mut sink))?;
    writer.into_inner().map_err(|e| e.into_error())?.flush()?;
    file.commit()
        .with_context(|| format!("cannot write {}", all.display()))?;
    Ok(outcome)
}

fn write_outputs(out: &Path, header: &[String], outcome: &Outcome) -> anyhow::Result<()> {
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let rows: Vec<Vec<String>> = outcome.front.iter().map(DesignRow::record).collect();
    let front = csv_text(&header, &rows)?;
    write_atomically(&out.join(FRONT), front.as_bytes())
        .with_context(|| format!("cannot write {}", out.join(FRONT).display()))?;
    let summary = json_text(&outcome.summary)?;
    write_atomically(&out.join(SUMMARY), summary.as_bytes())
        .with_context(|| format!("cannot write {}", out.join(SUMMARY).display()))
}

/// `N designs, F feasible, P on the front, D designs/s -> DIR/front.csv`
/// (for a merge `C CPU-s in S shards` instead of the rate), plus a plain
/// statement when no design is feasible.
fn summary_line(s: &Summary, out: &Path) -> String {
    let speed = match s.designs_per_s {
        Some(rate) => format!("{rate:.0} designs/s"),
        None => format!("{:.1} CPU-s in {} shards", s.cpu_time_s, s.merged_shards),
    };
    let mut line = format!(
        "{} designs, {} feasible, {} on the front, {speed} -> {}\n",
        s.designs_evaluated,
        s.designs_feasible,
        s.designs_on_front,
        out.join(FRONT).display()
    );
    if s.front == FrontKind::LeastViolation {
        line.push_str(&format!(
            "no design meets the constraints ({}); front.csv holds instead the designs \
             with the least total violation ({}), flagged feasible=false\n",
            s.constraints.join(", "),
            s.least_violation.unwrap_or(f64::INFINITY)
        ));
    }
    if s.designs_failed > 0 {
        line.push_str(&format!(
            "{} designs failed (reasons in summary.json)\n",
            s.designs_failed
        ));
    }
    line
}

/// Merges shard outputs into the front of their union. A folder without
/// `summary.json` is an unfinished shard; when shards are missing the
/// error names them and the command that reruns only those.
pub fn merge(args: &MergeArgs) -> anyhow::Result<String> {
    refuse_output_among_inputs(args)?;
    let mut header: Option<Vec<String>> = None;
    let (mut parts, mut unfinished) = (Vec::new(), Vec::new());
    for dir in &args.dirs {
        if !dir.is_dir() {
            bail!("{}: no such folder", dir.display());
        }
        if !dir.join(SUMMARY).is_file() {
            unfinished.push(dir.display().to_string());
            continue;
        }
        let (part_header, part) = read_shard(dir).with_context(|| format!("{}", dir.display()))?;
        match &header {
            Some(h) if *h != part_header => bail!(
                "{}: front.csv has other columns than {}",
                dir.display(),
                parts
                    .first()
                    .map_or(String::new(), |p: &ShardFront| p.source.clone())
            ),
            Some(_) => {}
            None => header = Some(part_header),
        }
        parts.push(part);
    }
    check_coverage(&parts, &unfinished, &args.dirs)?;
    let (front, summary) = output::merge(parts)?;
    let header = header.unwrap_or_default();
    prepare_out(&args.out)?;
    let mut outcome = Outcome { front, summary };
    let mut text = finish(&args.out, &header, &mut outcome)?;
    for dir in unfinished {
        text.push_str(&format!(
            "ignored {dir}: no {SUMMARY} (an unfinished run)\n"
        ));
    }
    Ok(text)
}

/// `merge s0 s1 -o s0` would overwrite a shard: refused.
fn refuse_output_among_inputs(args: &MergeArgs) -> anyhow::Result<()> {
    let Ok(out) = args.out.canonicalize() else {
        return Ok(());
    };
    match args
        .dirs
        .iter()
        .find(|d| d.canonicalize().ok() == Some(out.clone()))
    {
        Some(dir) => bail!(
            "-o {}: is the shard folder {} being merged; write the merge to another folder",
            args.out.display(),
            dir.display()
        ),
        None => Ok(()),
    }
}

/// Fails, naming every missing and duplicated shard, the unfinished
/// folders and the rerun command, unless each shard is there once.
fn check_coverage(
    parts: &[ShardFront],
    unfinished: &[String],
    dirs: &[PathBuf],
) -> anyhow::Result<()> {
    if parts.is_empty() {
        bail!(
            "no finished shard: no folder has a {SUMMARY} ({})",
            some_of(unfinished)
        );
    }
    let coverage = Coverage::of(parts)?;
    if coverage.is_complete() {
        return Ok(());
    }
    let mut message = coverage.to_string();
    if !unfinished.is_empty() {
        message.push_str(&format!(
            " ({} without {SUMMARY}: still running, or stopped before the end)",
            some_of(unfinished)
        ));
    }
    if !coverage.missing.is_empty() {
        message.push_str(&format!(
            "; {}, then merge again",
            rerun_hint(&coverage, dirs)
        ));
    }
    bail!(message)
}

/// The first few names, and how many more.
fn some_of(names: &[String]) -> String {
    const SHOWN: usize = 4;
    let mut text = names[..names.len().min(SHOWN)].join(", ");
    if names.len() > SHOWN {
        text.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    text
}

/// The command that reruns the missing shards: `sbatch --array=… DIR/sweep.sbatch`
/// when the shard folders are in one folder with that script and it was
/// written for their number of shards, else the `pevsize sweep` form.
fn rerun_hint(coverage: &Coverage, dirs: &[PathBuf]) -> String {
    let list = coverage.missing_list();
    let parents: Vec<Option<PathBuf>> = dirs
        .iter()
        .map(|d| {
            d.canonicalize()
                .ok()
                .and_then(|d| d.parent().map(Path::to_path_buf))
        })
        .collect();
    let script = match parents.first() {
        Some(Some(parent)) if parents.iter().all(|p| p.as_ref() == Some(parent)) => {
            Some(parent.join(super::slurm::SWEEP_SCRIPT))
                .filter(|s| super::slurm::script_shards(s) == Some(coverage.count))
        }
        _ => None,
    };
    match script {
        Some(script) => format!(
            "rerun with `sbatch --array={list} {}`",
            super::slurm::shell_word(&script.display().to_string())
        ),
        None => format!(
            "rerun with `pevsize sweep VEHICLE.toml --shard K/{} -o DIR` for K in {list}",
            coverage.count
        ),
    }
}

/// The header and front of a sweep output folder, with its summary.
pub(super) fn read_shard(dir: &Path) -> anyhow::Result<(Vec<String>, ShardFront)> {
    let text = pevsize::config::read_text(&dir.join(SUMMARY))
        .with_context(|| format!("cannot read {SUMMARY}"))?;
    let summary: Summary =
        serde_json::from_str(&text).with_context(|| format!("{SUMMARY} is not a sweep summary"))?;
    let file = File::open(dir.join(FRONT)).with_context(|| format!("cannot read {FRONT}"))?;
    let mut reader = csv::Reader::from_reader(file);
    let header: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    if header != summary.layout.header() {
        bail!("{FRONT}: its columns are not those {SUMMARY} describes");
    }
    // One row more than the summary says is enough to see a mismatch.
    let most = summary.designs_on_front.saturating_add(1);
    let rows = reader
        .records()
        .take(usize::try_from(most).unwrap_or(usize::MAX))
        .map(|r| Ok(summary.layout.row(&r?)?))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let source = dir.display().to_string();
    Ok((
        header,
        ShardFront {
            source,
            summary,
            rows,
        },
    ))
}
