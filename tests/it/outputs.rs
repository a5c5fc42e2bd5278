//! Output files (issue 9, item 12): an output path that is a symlink has
//! its target replaced, not the link; one that is not a regular file (a
//! named pipe here; `/dev/stdout` and `/dev/null` take the same path, but a
//! regression would clobber them) is written through; new files get the
//! umask's mode, not 0600.

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{assert_ok, pevsize, pevsize_after, vehicle};

/// Runs `pevsize` in `dir` under `umask`, asserting success.
fn pevsize_with_umask(dir: &Path, umask: &str, args: &[&str]) {
    assert_ok(
        &pevsize_after(&format!("umask {umask}"), dir, args)
            .output()
            .unwrap(),
    );
}

fn hrv() -> String {
    vehicle("hrv.toml").display().to_string()
}

#[test]
fn an_output_symlink_keeps_pointing_at_its_replaced_target() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("real.csv"), "old\n").unwrap();
    std::os::unix::fs::symlink("real.csv", dir.path().join("map.csv")).unwrap();
    std::os::unix::fs::symlink("trace_real.csv", dir.path().join("trace.csv")).unwrap();
    let out = pevsize(dir.path(), &["map", &hrv(), "--out", "map.csv"]);
    assert_ok(&out);
    let out = pevsize(dir.path(), &["simulate", &hrv(), "--trace", "trace.csv"]);
    assert_ok(&out);
    for (link, target, header) in [
        ("map.csv", "real.csv", "speed_rpm,"),
        ("trace.csv", "trace_real.csv", "time_s,"),
    ] {
        let meta = std::fs::symlink_metadata(dir.path().join(link)).unwrap();
        assert!(meta.file_type().is_symlink(), "{link} is still a symlink");
        let text = std::fs::read_to_string(dir.path().join(target)).unwrap();
        assert!(text.starts_with(header), "{target}: {}", &text[..20]);
    }
}

#[test]
fn an_output_named_pipe_is_written_through() {
    let dir = tempfile::tempdir().unwrap();
    let pipe = dir.path().join("pipe.csv");
    assert!(Command::new("mkfifo")
        .arg(&pipe)
        .status()
        .unwrap()
        .success());
    let got = dir.path().join("got.csv");
    let mut reader = Command::new("cat")
        .arg(&pipe)
        .stdout(Stdio::from(std::fs::File::create(&got).unwrap()))
        .spawn()
        .unwrap();
    let out = pevsize(dir.path(), &["map", &hrv(), "--out", "pipe.csv"]);
    let start = Instant::now();
    while reader.try_wait().unwrap().is_none() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    if reader.try_wait().unwrap().is_none() {
        let _ = reader.kill();
    }
    reader.wait().unwrap();
    assert_ok(&out);
    let kind = std::fs::symlink_metadata(&pipe).unwrap().file_type();
    assert!(kind.is_fifo(), "the named pipe was replaced by a file");
    let text = std::fs::read_to_string(&got).unwrap();
    assert!(text.starts_with("speed_rpm,"), "the reader got {text:?}");
}

#[test]
fn new_outputs_honour_the_umask() {
    let dir = tempfile::tempdir().unwrap();
    let hrv = hrv();
    pevsize_with_umask(dir.path(), "027", &["map", &hrv, "--out", "map.csv"]);
    pevsize_with_umask(dir.path(), "022", &["simulate", &hrv, "--trace", "t.csv"]);
    let car = dir.path().join("car.toml");
    let sweep = "[sweep]\naxes = [{ path = \"transmission.final_drive\", values = [4.2, 4.7] }]\n";
    std::fs::write(&car, format!("extends = \"{hrv}\"\n{sweep}")).unwrap();
    pevsize_with_umask(
        dir.path(),
        "002",
        &["sweep", "car.toml", "-o", "s", "--all"],
    );
    for (file, mode) in [
        ("map.csv", 0o640),
        ("t.csv", 0o644),
        ("s/front.csv", 0o664),
        ("s/summary.json", 0o664),
        ("s/all.csv", 0o664),
    ] {
        let meta = std::fs::metadata(dir.path().join(file)).unwrap();
        assert_eq!(meta.permissions().mode() & 0o777, mode, "{file}");
    }
}
