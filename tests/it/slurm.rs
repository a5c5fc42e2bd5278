//! `pevsize slurm` and `--shard auto` under a real Slurm (on CI the
//! single node of `ci/slurm-single-node.sh`): the HR-V sweep as an 8-task
//! job array plus the dependent merge gives the unsharded front byte for
//! byte; a cancelled task is named by `merge` with the line that reruns it.
//!
//! Where `sinfo` shows no responding node the tests print why and return,
//! unless `PEVSIZE_SLURM_TESTS=required` (set by `.ci/run` once the node is
//! up): then that is a failure.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::common::{pevsize_error, read, run_ok, summary, sweep_file, vehicle};
use crate::sweep::SMALL_HRV;

/// Longest wait for the jobs of one test.
const JOB_TIMEOUT: Duration = Duration::from_secs(300);

/// Whether a Slurm node answers (asked once: `sinfo` takes seconds to
/// give up); prints the reason when it does not.
fn slurm_is_up() -> bool {
    static UP: OnceLock<bool> = OnceLock::new();
    *UP.get_or_init(ask_sinfo)
}

fn ask_sinfo() -> bool {
    let states = Command::new("sinfo")
        .args(["-h", "-N", "-o", "%t"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    let responding = ["idle", "mix", "alloc", "comp"];
    let up = states
        .as_deref()
        .is_some_and(|s| s.lines().any(|l| responding.contains(&l.trim())));
    let required = std::env::var("PEVSIZE_SLURM_TESTS").as_deref() == Ok("required");
    let reason = match &states {
        None => "sinfo does not answer".to_string(),
        Some(s) => format!("sinfo shows no responding node ({:?})", s.trim()),
    };
    assert!(
        up || !required,
        "PEVSIZE_SLURM_TESTS=required, but {reason}"
    );
    if !up {
        eprintln!("skipping the Slurm tests: {reason} (run ci/slurm-single-node.sh up)");
    }
    up
}

/// Slurm jobs a test submitted, cancelled when it ends (a no-op for jobs
/// that are done).
struct Jobs(Vec<String>);

impl Drop for Jobs {
    fn drop(&mut self) {
        if !self.0.is_empty() {
            let _ = Command::new("scancel").args(&self.0).output();
        }
    }
}

#[track_caller]
fn ok(out: Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The number after `label` in `text` (a job id).
fn number_after(text: &str, label: &str) -> String {
    let rest = &text[text
        .find(label)
        .unwrap_or_else(|| panic!("{label:?} in {text}"))
        + label.len()..];
    rest.chars().take_while(char::is_ascii_digit).collect()
}

/// Waits until every file exists; on time-out fails with the jobs' logs.
#[track_caller]
fn wait_for(files: &[PathBuf], logs: &Path) {
    let start = Instant::now();
    while !files.iter().all(|f| f.is_file()) {
        if start.elapsed() > JOB_TIMEOUT {
            let missing: Vec<_> = files.iter().filter(|f| !f.is_file()).collect();
            panic!(
                "{missing:?} not there after {JOB_TIMEOUT:?}; logs:\n{}",
                logs_text(logs)
            );
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn logs_text(dir: &Path) -> String {
    let mut text = String::new();
    for entry in fs::read_dir(dir).into_iter().flatten().flatten() {
        let body = fs::read_to_string(entry.path()).unwrap_or_default();
        text.push_str(&format!("== {}\n{body}", entry.path().display()));
    }
    text
}

fn summaries(run: &Path, shards: impl IntoIterator<Item = u64>) -> Vec<PathBuf> {
    shards
        .into_iter()
        .map(|k| run.join(format!("shard-{k}-of-8/summary.json")))
        .collect()
}

/// The unsharded HR-V front, written into `dir/whole/`.
fn unsharded_front(dir: &Path) -> String {
    run_ok(
        dir,
        &[
            "sweep",
            vehicle("hrv.toml").to_str().unwrap(),
            "-o",
            "whole",
        ],
    );
    read(dir.join("whole/front.csv"))
}

/// `pevsize slurm vehicles/hrv.toml --tasks 8 -o run EXTRA…` in `dir`: its
/// output and the absolute `run` folder.
fn hrv_in_8_tasks(dir: &Path, extra: &[&str]) -> (String, PathBuf) {
    let hrv = vehicle("hrv.toml");
    let args = ["slurm", hrv.to_str().unwrap(), "--tasks", "8", "-o", "run"];
    let text = run_ok(dir, &[&args[..], extra].concat());
    (text, dir.canonicalize().unwrap().join("run"))
}

#[test]
fn an_8_task_array_and_its_dependent_merge_give_the_unsharded_front() {
    if !slurm_is_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let whole = unsharded_front(tmp.path());
    let (text, run) = hrv_in_8_tasks(tmp.path(), &["--submit"]);
    let _jobs = Jobs(vec![
        number_after(&text, "job array "),
        number_after(&text, "merge job "),
    ]);
    assert!(
        text.contains(&format!(
            "the merged front will be {}/front.csv",
            run.display()
        )),
        "{text}"
    );
    wait_for(&[run.join("summary.json")], &run.join("logs"));
    assert_eq!(read(run.join("front.csv")), whole);
    let merged = summary(&run);
    assert_eq!(merged["merged_shards"], 8);
    assert_eq!(merged["designs_evaluated"], merged["grid_designs"]);
}

#[test]
fn a_cancelled_task_is_named_by_merge_and_its_rerun_completes_the_front() {
    if !slurm_is_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let whole = unsharded_front(tmp.path());
    let (_, run) = hrv_in_8_tasks(tmp.path(), &[]);
    let script = run.join("sweep.sbatch");
    // Held, so that task 5 is cancelled before it can run.
    let submit = Command::new("sbatch")
        .arg("--parsable")
        .arg("--hold")
        .arg(&script)
        .output();
    let array = ok(submit.unwrap(), "sbatch").trim().to_string();
    let mut jobs = Jobs(vec![array.clone()]);
    ok(
        Command::new("scancel")
            .arg(format!("{array}_5"))
            .output()
            .unwrap(),
        "scancel",
    );
    ok(
        Command::new("scontrol")
            .args(["release", &array])
            .output()
            .unwrap(),
        "release",
    );
    wait_for(&summaries(&run, [0, 1, 2, 3, 4, 6, 7]), &run.join("logs"));

    // `pevsize merge run/shard-* -o run`, as a shell would expand it.
    let mut merge = vec!["merge".to_string()];
    merge.extend(
        fs::read_dir(&run)
            .unwrap()
            .map(|e| e.unwrap().path().display().to_string())
            .filter(|p| p.contains("/shard-")),
    );
    merge.extend(["-o".to_string(), run.display().to_string()]);
    let merge: Vec<&str> = merge.iter().map(String::as_str).collect();
    let err = pevsize_error(tmp.path(), &merge);
    assert!(err.contains("shard 5/8 is missing"), "{err}");
    let rerun = format!("sbatch --array=5 {}", script.display());
    assert!(err.contains(&format!("rerun with `{rerun}`")), "{err}");

    let text = ok(
        Command::new("sh").args(["-c", &rerun]).output().unwrap(),
        &rerun,
    );
    jobs.0.push(number_after(&text, "Submitted batch job "));
    wait_for(&summaries(&run, [5]), &run.join("logs"));
    let mut merge = merge;
    let shard_5 = run.join("shard-5-of-8").display().to_string();
    merge.insert(1, &shard_5);
    let line = run_ok(tmp.path(), &merge);
    assert!(line.contains(" CPU-s in 8 shards"), "{line}");
    assert_eq!(read(run.join("front.csv")), whole);
}

#[test]
fn shard_auto_takes_k_and_n_from_a_job_array_offset_by_its_first_id() {
    if !slurm_is_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().canonicalize().unwrap();
    let file = sweep_file(&dir, "small.toml", "hrv.toml", SMALL_HRV);
    let command = format!(
        "{} sweep {} --shard auto -o {}",
        env!("CARGO_BIN_EXE_pevsize"),
        file.display(),
        dir.join("auto").display()
    );
    let submit = Command::new("sbatch")
        .args(["--parsable", "--array=1-2", "--wrap", &command])
        .arg(format!("--output={}/auto-%a.out", dir.display()))
        .output();
    let _jobs = Jobs(vec![ok(submit.unwrap(), "sbatch").trim().to_string()]);
    let folders = ["shard-0-of-2", "shard-1-of-2"].map(|f| dir.join("auto").join(f));
    wait_for(&folders.clone().map(|f| f.join("summary.json")), &dir);
    for (k, folder) in folders.iter().enumerate() {
        let s = summary(folder);
        assert_eq!(s["shard"]["index"], k as u64, "{s}");
        assert_eq!(s["shard"]["count"], 2, "{s}");
        assert_eq!(s["designs_evaluated"], 6, "{s}");
    }
}
