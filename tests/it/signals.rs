//! Signals: SIGTERM (what `kill`, docker and Slurm send) stops a sweep like
//! Ctrl-C and removes its temporary files; the temporary file a `kill -9`
//! leaves is removed by the next run into the same folder.

use std::fs;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::common::{run_ok, sweep_file, vehicle};
use crate::sweep::SMALL_HRV;

/// Our temporary files in `dir`.
fn temp_files(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .map(|entries| {
            entries
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(".pevsize-tmp-"))
                .collect()
        })
        .unwrap_or_default()
}

/// A single-threaded PHEV sweep (many seconds) into `dir/out`, once it is
/// writing `all.csv` to a temporary file.
fn long_sweep(dir: &Path) -> Child {
    let child = Command::new(env!("CARGO_BIN_EXE_pevsize"))
        .args(["sweep", vehicle("phev.toml").to_str().unwrap()])
        .args(["--threads", "1", "--all", "-o", "out"])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while temp_files(&dir.join("out")).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary file"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

fn wait(child: &mut Child) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "still running");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigterm_stops_a_sweep_and_removes_its_temporary_files() {
    let tmp = tempfile::tempdir().unwrap();
    let small = sweep_file(tmp.path(), "small.toml", "hrv.toml", SMALL_HRV);
    run_ok(tmp.path(), &["sweep", small.to_str().unwrap(), "-o", "out"]);
    assert!(tmp.path().join("out/summary.json").is_file());
    let mut child = long_sweep(tmp.path());
    let term = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(term.success());
    let status = wait(&mut child);
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(2), "{status:?}: {stderr}");
    assert_eq!(stderr, "pevsize: interrupted before the end\n");
    assert_eq!(temp_files(&tmp.path().join("out")), Vec::<String>::new());
    // The earlier run's summary went at the start: the folder is unfinished.
    assert!(!tmp.path().join("out/summary.json").exists());
}

#[test]
fn the_temporary_file_a_kill_9_leaves_goes_with_the_next_run() {
    let tmp = tempfile::tempdir().unwrap();
    let mut child = long_sweep(tmp.path());
    child.kill().unwrap();
    wait(&mut child);
    assert_eq!(temp_files(&tmp.path().join("out")).len(), 1);
    let small = sweep_file(tmp.path(), "small.toml", "hrv.toml", SMALL_HRV);
    run_ok(tmp.path(), &["sweep", small.to_str().unwrap(), "-o", "out"]);
    assert_eq!(temp_files(&tmp.path().join("out")), Vec::<String>::new());
    assert!(tmp.path().join("out/summary.json").is_file());
}
