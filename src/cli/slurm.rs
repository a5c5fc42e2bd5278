//! `pevsize slurm`: a sweep as a Slurm job array plus a dependent merge.
//!
//! Writes into the sweep's folder DIR (the folder of `sweep -o DIR`):
//! * `sweep.sbatch`: a job array `--array=0-(N-1)`; task K runs
//!   `pevsize sweep VEHICLE --shard K/N` into `DIR/shard-K-of-N/`;
//! * `merge.sbatch`: `pevsize merge DIR/shard-*-of-N -o DIR`, the merged
//!   `front.csv` and `summary.json` landing in DIR;
//! * `logs/`, for the jobs' output.
//!
//! The scripts name the running `pevsize` binary and the vehicle file by
//! absolute path (both must be on a file system the compute nodes share).
//! With `--submit` the array goes to `sbatch --parsable` and the merge to
//! `sbatch --dependency=afterok:<array job id>`.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context};

use super::output::write_atomically;
use super::sweep::{default_out, shard_folder};
use pevsize::sweep::{Shard, Sweep};

/// File name of the job-array script in the sweep's folder.
pub const SWEEP_SCRIPT: &str = "sweep.sbatch";
/// File name of the merge script in the sweep's folder.
pub const MERGE_SCRIPT: &str = "merge.sbatch";
/// Folder of the jobs' output in the sweep's folder.
const LOGS: &str = "logs";

/// Arguments of `pevsize slurm`.
#[derive(Debug, clap::Args)]
pub struct SlurmArgs {
    /// Vehicle file (TOML) with a `[sweep]` table.
    vehicle: PathBuf,
    /// Number of array tasks, one shard each.
    #[arg(long, value_name = "N")]
    tasks: u64,
    /// The sweep's folder [default: sweep-out/<file stem>/ next to the vehicle file].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    out: Option<PathBuf>,
    /// Time limit of each task and of the merge, as Slurm writes it
    /// (`30`, `2:00:00`, `1-12:00:00`) [default: the partition's].
    #[arg(long, value_name = "TIME")]
    time: Option<String>,
    /// CPUs (worker threads) of each task.
    #[arg(long, value_name = "C", default_value_t = 1)]
    cpus_per_task: u32,
    /// Partition to run in [default: the cluster's].
    #[arg(long, value_name = "P")]
    partition: Option<String>,
    /// Submit the array and the merge with sbatch.
    #[arg(long)]
    submit: bool,
}

/// What the two scripts say.
#[derive(Debug, Clone, PartialEq)]
struct Plan {
    /// The `pevsize` binary, absolute.
    pevsize: String,
    /// The vehicle file, absolute.
    vehicle: String,
    /// The sweep's folder, absolute.
    dir: String,
    /// Job name.
    name: String,
    tasks: u64,
    cpus_per_task: u32,
    time: Option<String>,
    partition: Option<String>,
}

/// Writes the scripts and, with `--submit`, submits them.
pub fn run(args: &SlurmArgs) -> anyhow::Result<String> {
    let plan = plan(args)?;
    let dir = PathBuf::from(&plan.dir);
    let (sweep, merge) = (dir.join(SWEEP_SCRIPT), dir.join(MERGE_SCRIPT));
    write_script(&sweep, &sweep_script(&plan))?;
    write_script(&merge, &merge_script(&plan))?;
    let mut text = format!(
        "wrote {} ({} tasks) and {}\n",
        sweep.display(),
        plan.tasks,
        merge.display()
    );
    if args.submit {
        let array = sbatch(&["--parsable".into(), sweep.display().to_string()])
            .context("submitting the sweep array")?;
        let merge_job = sbatch(&[
            "--parsable".into(),
            format!("--dependency=afterok:{array}"),
            merge.display().to_string(),
        ])
        .with_context(|| format!("job array {array} is submitted, but not the merge"))?;
        text.push_str(&format!(
            "submitted job array {array} ({} tasks) and merge job {merge_job} (runs once every task has succeeded)\n",
            plan.tasks
        ));
    } else {
        text.push_str(&format!(
            "submit both with\n  jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:${{jid%;*}} {}\n",
            shell_word(&sweep.display().to_string()),
            shell_word(&merge.display().to_string())
        ));
    }
    text.push_str(&format!(
        "the merged front will be {}\n",
        dir.join("front.csv").display()
    ));
    Ok(text)
}

/// Checks the arguments and the vehicle file, creates DIR and DIR/logs.
fn plan(args: &SlurmArgs) -> anyhow::Result<Plan> {
    let sweep = Sweep::from_file(&args.vehicle)?;
    let designs = sweep.grid.size();
    if args.tasks == 0 || args.tasks > designs {
        bail!(
            "--tasks {}: give 1 to {designs} (the grid has {designs} designs)",
            args.tasks
        );
    }
    if args.cpus_per_task == 0 {
        bail!("--cpus-per-task 0: give at least 1");
    }
    check_word("--time", args.time.as_deref(), |c| {
        c.is_ascii_digit() || c == ':' || c == '-'
    })?;
    check_word("--partition", args.partition.as_deref(), |c| {
        c.is_ascii_alphanumeric() || "_-.,".contains(c)
    })?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.vehicle, None));
    let full = std::path::absolute(&out).unwrap_or_else(|_| out.clone());
    if full
        .to_string_lossy()
        .chars()
        .any(|c| c.is_whitespace() || c.is_control() || c == '%')
    {
        bail!(
            "-o {}: a folder for Slurm's #SBATCH --output must have no spaces and no %",
            full.display()
        );
    }
    std::fs::create_dir_all(out.join(LOGS))
        .with_context(|| format!("cannot create {}", out.join(LOGS).display()))?;
    let dir = absolute(&out)?;
    let pevsize = std::env::current_exe().context("cannot find the running pevsize")?;
    Ok(Plan {
        pevsize: absolute(&pevsize)?,
        vehicle: absolute(&args.vehicle)?,
        dir,
        name: job_name(&args.vehicle),
        tasks: args.tasks,
        cpus_per_task: args.cpus_per_task,
        time: args.time.clone(),
        partition: args.partition.clone(),
    })
}

/// `pevsize-<file stem>`, other characters than letters, digits, `-`,
/// `_` and `.` replaced by `_`.
fn job_name(vehicle: &Path) -> String {
    let stem: String = pevsize::config::file_stem(vehicle)
        .chars()
        .map(|c| match c.is_ascii_alphanumeric() || "-_.".contains(c) {
            true => c,
            false => '_',
        })
        .collect();
    format!("pevsize-{stem}")
}

/// Refuses a value with characters outside `allowed` (it goes into a
/// `#SBATCH` line).
fn check_word(option: &str, value: Option<&str>, allowed: fn(char) -> bool) -> anyhow::Result<()> {
    match value {
        Some(v) if v.is_empty() || !v.chars().all(allowed) => {
            let shown: String = v.chars().take(40).collect();
            bail!("{option} {shown:?}: not a value Slurm takes here")
        }
        _ => Ok(()),
    }
}

/// The canonical absolute path, as UTF-8 text.
fn absolute(path: &Path) -> anyhow::Result<String> {
    let full = path
        .canonicalize()
        .with_context(|| format!("{}: cannot find it", path.display()))?;
    match full.to_str() {
        Some(text) => Ok(text.to_string()),
        None => bail!("{}: the path is not UTF-8", full.display()),
    }
}

/// The number of shards a sweep script at `path` runs (its `SHARDS=` line),
/// if it is a readable script written by `pevsize slurm`.
pub fn script_shards(path: &Path) -> Option<u64> {
    let text = pevsize::config::read_text(path).ok()?;
    text.lines()
        .find_map(|line| line.strip_prefix("SHARDS="))
        .and_then(|n| n.trim().parse().ok())
}

/// `word` quoted for a POSIX shell when it needs it.
pub fn shell_word(word: &str) -> String {
    shlex::try_quote(word).map_or_else(|_| format!("{word:?}"), |q| q.into_owned())
}

/// The `#SBATCH` lines both scripts share after the job name.
fn common_options(plan: &Plan) -> String {
    let mut lines = String::new();
    if let Some(time) = &plan.time {
        lines.push_str(&format!("#SBATCH --time={time}\n"));
    }
    if let Some(partition) = &plan.partition {
        lines.push_str(&format!("#SBATCH --partition={partition}\n"));
    }
    lines
}

/// The job-array script: task K evaluates shard K of N.
fn sweep_script(plan: &Plan) -> String {
    let script = shell_word(&format!("{}/{SWEEP_SCRIPT}", plan.dir));
    let example = shard_folder(Shard {
        index: 0,
        count: plan.tasks,
    })
    .replacen("-0-", "-K-", 1);
    format!(
        r#"#!/bin/bash
# The pevsize sweep of {vehicle} as a Slurm job array of {tasks} tasks:
# task K evaluates shard K of {tasks} (a contiguous range of design_ids)
# into {dir}/{example}/.
# Written by `pevsize slurm`; edit the #SBATCH lines to suit your cluster.
#
#   submit:            sbatch {script}
#   rerun shards 3, 5: sbatch --array=3,5 {script}
#                      (`pevsize merge` prints this line for the missing ones)
#SBATCH --job-name={name}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={cpus}
{common}#SBATCH --output={dir}/logs/sweep-%A_%a.out
set -euo pipefail

# The task ID is the shard index. The number of shards is written here, not
# taken from the array, so that a rerun of some tasks keeps it.
SHARDS={tasks}
exec {pevsize} sweep {vehicle_word} \
  --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" \
  --threads "$SLURM_CPUS_PER_TASK" \
  -o {dir_word}
"#,
        vehicle = plan.vehicle,
        tasks = plan.tasks,
        dir = plan.dir,
        name = plan.name,
        last = plan.tasks - 1,
        cpus = plan.cpus_per_task,
        common = common_options(plan),
        pevsize = shell_word(&plan.pevsize),
        vehicle_word = shell_word(&plan.vehicle),
        dir_word = shell_word(&plan.dir),
    )
}

/// The merge script: the shards' fronts into DIR/front.csv.
fn merge_script(plan: &Plan) -> String {
    let script = shell_word(&format!("{}/{MERGE_SCRIPT}", plan.dir));
    format!(
        r#"#!/bin/bash
# Merges the {tasks} shards of the pevsize sweep of {vehicle} into
# {dir}/front.csv and summary.json.
# Written by `pevsize slurm`, which submits it to start once every task of
# the sweep array has succeeded:
#   sbatch --dependency=afterok:<array job id> {script}
# When a task fails, Slurm cancels this job; run the merge line below by
# hand to see which shards are missing and the line that reruns them.
#SBATCH --job-name={name}-merge
#SBATCH --cpus-per-task=1
{common}#SBATCH --kill-on-invalid-dep=yes
#SBATCH --output={dir}/logs/merge-%j.out
set -euo pipefail

exec {pevsize} merge {dir_word}/shard-*-of-{tasks} -o {dir_word}
"#,
        tasks = plan.tasks,
        vehicle = plan.vehicle,
        dir = plan.dir,
        name = plan.name,
        common = common_options(plan),
        pevsize = shell_word(&plan.pevsize),
        dir_word = shell_word(&plan.dir),
    )
}

fn write_script(path: &Path, text: &str) -> anyhow::Result<()> {
    write_atomically(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Runs `sbatch ARGS` and returns the job id it prints (`--parsable`).
fn sbatch(args: &[String]) -> anyhow::Result<String> {
    let out = Command::new("sbatch")
        .args(args)
        .output()
        .context("cannot run sbatch (is this a Slurm login node?)")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        let reason = stderr.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        bail!("sbatch failed ({}): {}", out.status, reason.trim());
    }
    job_id(&String::from_utf8_lossy(&out.stdout))
}

/// The job id of `sbatch --parsable` output: `123` or `123;cluster`.
fn job_id(text: &str) -> anyhow::Result<String> {
    let id = text.trim().split(';').next().unwrap_or("").trim();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        let shown: String = text.trim().chars().take(40).collect();
        bail!("sbatch printed {shown:?}, not a job id");
    }
    Ok(id.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        Plan {
            pevsize: "/opt/pevsize/bin/pevsize".into(),
            vehicle: "/home/me/cars/my car.toml".into(),
            dir: "/scratch/me/run".into(),
            name: job_name(Path::new("/home/me/cars/my car.toml")),
            tasks: 8,
            cpus_per_task: 4,
            time: Some("0:30:00".into()),
            partition: None,
        }
    }

    #[test]
    fn the_sweep_script_is_an_array_of_n_shards() {
        let text = sweep_script(&plan());
        assert!(text.starts_with("#!/bin/bash\n"), "{text}");
        for line in [
            "#SBATCH --array=0-7\n",
            "#SBATCH --cpus-per-task=4\n",
            "#SBATCH --time=0:30:00\n",
            "#SBATCH --output=/scratch/me/run/logs/sweep-%A_%a.out\n",
            "SHARDS=8\n",
            "exec /opt/pevsize/bin/pevsize sweep '/home/me/cars/my car.toml' \\\n",
            "  --shard \"$SLURM_ARRAY_TASK_ID/$SHARDS\" \\\n",
            "  --threads \"$SLURM_CPUS_PER_TASK\" \\\n",
            "  -o /scratch/me/run\n",
            "# into /scratch/me/run/shard-K-of-8/.\n",
            "sbatch --array=3,5 /scratch/me/run/sweep.sbatch\n",
        ] {
            assert!(text.contains(line), "{line:?} not in\n{text}");
        }
        assert!(!text.contains("--partition"), "{text}");
    }

    #[test]
    fn the_merge_script_globs_the_shards_of_this_count() {
        let mut p = plan();
        p.partition = Some("short".into());
        let text = merge_script(&p);
        for line in [
            "#SBATCH --job-name=pevsize-my_car-merge\n",
            "#SBATCH --partition=short\n",
            "#SBATCH --kill-on-invalid-dep=yes\n",
            "exec /opt/pevsize/bin/pevsize merge /scratch/me/run/shard-*-of-8 -o /scratch/me/run\n",
        ] {
            assert!(text.contains(line), "{line:?} not in\n{text}");
        }
    }

    #[test]
    fn job_ids_are_parsed_with_or_without_a_cluster() {
        assert_eq!(job_id("123\n").unwrap(), "123");
        assert_eq!(job_id("4567;cluster-a\n").unwrap(), "4567");
        for bad in ["", "Submitted batch job 12", ";x", "12a"] {
            assert!(job_id(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn values_for_sbatch_lines_are_checked() {
        let time = |c: char| c.is_ascii_digit() || c == ':' || c == '-';
        assert!(check_word("--time", Some("1-00:00:00"), time).is_ok());
        assert!(check_word("--time", None, time).is_ok());
        for bad in ["", "1:00\n#SBATCH --x", "an hour"] {
            assert!(check_word("--time", Some(bad), time).is_err(), "{bad:?}");
        }
    }
}
