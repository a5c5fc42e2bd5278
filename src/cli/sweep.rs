//! `pevsize sweep` (a vehicle file's `[sweep]` grid into a Pareto front) and
//! `pevsize merge` (shard outputs into the front of their union).
//!
//! Output folder: `-o DIR`, by default `sweep-out/<file stem>/` in the
//! vehicle file's folder (`sweep-out/<file stem>.<procedure>/` under
//! `--procedure`, with `.shard-K-of-N` appended for a shard). It receives `front.csv`, `summary.json` and, with `--all`,
//! `all.csv`, each written to a temporary file in the same folder and renamed
//! into place, so that an interrupted run (Ctrl-C) leaves no half-written
//! file.

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};

use super::output::{csv_text, json_text, write_atomically};
use pevsize::sweep::output::{self, DesignRow, Layout, ShardFront};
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
    /// Evaluate only shard K of N (0 <= K < N): a contiguous design_id range.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Also write every design's row to all.csv.
    #[arg(long)]
    all: bool,
}

/// Arguments of `pevsize merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of the N shards of one grid.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Folder for the merged front.csv and summary.json.
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    out: PathBuf,
}

const FRONT: &str = "front.csv";
const SUMMARY: &str = "summary.json";
const ALL: &str = "all.csv";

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
    if let Some(name) = &args.procedure {
        super::simulate::preset(name)?;
    }
    let sweep = Sweep::from_file_under(&args.vehicle, args.procedure.as_deref())?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.vehicle, args.procedure.as_deref(), shard));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let range = shard.range(sweep.grid.size());
    let progress = Progress::new(range.end - range.start)?;
    let header = Layout::of(&sweep).header();
    let outcome = if args.all {
        pool.install(|| run_with_all(&sweep, shard, &progress, &header, &out))?
    } else {
        pool.install(|| sweep.run(shard, &progress, None))?
    };
    if let Some(bar) = &progress.bar {
        bar.finish_and_clear();
    }
    write_outputs(&out, &header, &outcome)?;
    Ok(summary_line(&outcome.summary, &out))
}

/// `sweep-out/<stem>/` in the vehicle file's folder, `<stem>.<procedure>`
/// under a `--procedure`, `.shard-K-of-N` appended for a shard.
fn default_out(vehicle: &Path, procedure: Option<&str>, shard: Shard) -> PathBuf {
    let mut name = pevsize::config::file_stem(vehicle);
    if let Some(procedure) = procedure {
        name = format!("{name}.{procedure}");
    }
    if shard != Shard::WHOLE {
        name = format!("{name}.shard-{}-of-{}", shard.index, shard.count);
    }
    let dir = vehicle.parent().unwrap_or(Path::new(""));
    dir.join("sweep-out").join(name)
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
    let temp = tempfile::NamedTempFile::new_in(out)
        .with_context(|| format!("cannot write in {}", out.display()))?;
    let mut writer = csv::Writer::from_writer(BufWriter::new(temp.as_file()));
    writer.write_record(header)?;
    let mut sink = |row: &DesignRow| {
        writer
            .write_record(row.record())
            .map_err(|e| pevsize::Error::Io {
                path: out.join(ALL),
                source: e.into(),
            })
    };
    let outcome = sweep.run(shard, progress, Some(&mut sink))?;
    writer.into_inner().map_err(|e| e.into_error())?.flush()?;
    temp.persist(out.join(ALL))
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", out.join(ALL).display()))?;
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

/// `N designs, F feasible, P on the front, D designs/s -> DIR/front.csv`,
/// plus a plain statement when no design is feasible.
fn summary_line(s: &Summary, out: &Path) -> String {
    let mut line = format!(
        "{} designs, {} feasible, {} on the front, {:.0} designs/s -> {}\n",
        s.designs_evaluated,
        s.designs_feasible,
        s.designs_on_front,
        s.designs_per_s,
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

/// Merges shard outputs into the front of their union.
pub fn merge(args: &MergeArgs) -> anyhow::Result<String> {
    let mut header: Option<Vec<String>> = None;
    let mut parts = Vec::new();
    for dir in &args.dirs {
        let (part_header, part) = read_shard(dir).with_context(|| format!("{}", dir.display()))?;
        match &header {
            Some(h) if *h != part_header => bail!(
                "{}: front.csv has other columns than {}",
                dir.display(),
                args.dirs[0].display()
            ),
            Some(_) => {}
            None => header = Some(part_header),
        }
        parts.push(part);
    }
    let (front, summary) = output::merge(parts)?;
    let header = header.unwrap_or_default();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let outcome = Outcome { front, summary };
    write_outputs(&args.out, &header, &outcome)?;
    Ok(summary_line(&outcome.summary, &args.out))
}

fn read_shard(dir: &Path) -> anyhow::Result<(Vec<String>, ShardFront)> {
    let text = std::fs::read_to_string(dir.join(SUMMARY))
        .with_context(|| format!("cannot read {SUMMARY}"))?;
    let summary: Summary =
        serde_json::from_str(&text).with_context(|| format!("{SUMMARY} is not a sweep summary"))?;
    let file = File::open(dir.join(FRONT)).with_context(|| format!("cannot read {FRONT}"))?;
    let mut reader = csv::Reader::from_reader(file);
    let header: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    if header != summary.layout.header() {
        bail!("{FRONT}: its columns are not those {SUMMARY} describes");
    }
    let rows = reader
        .records()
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
