//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Asserts `actual` is within `rel` relative tolerance of `expected`.
#[track_caller]
pub fn assert_rel(what: &str, actual: f64, expected: f64, rel: f64) {
    let err = ((actual - expected) / expected).abs();
    assert!(
        err <= rel || (expected == 0.0 && actual.abs() <= rel),
        "{what}: got {actual}, expected {expected} (relative error {err:.2e} > {rel:.0e})"
    );
}

/// Asserts each named `performance` figure of a `simulate` JSON report.
#[track_caller]
pub fn assert_performance(report: &serde_json::Value, expected: &[(&str, f64)], rel: f64) {
    for (name, value) in expected {
        assert_rel(
            name,
            report["performance"][name].as_f64().unwrap(),
            *value,
            rel,
        );
    }
}

/// The repository root (where `vehicles/` and `cycles/` live).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped vehicle file.
pub fn vehicle(name: &str) -> PathBuf {
    root().join("vehicles").join(name)
}

/// A shipped vehicle file with the TOML `overrides` merged over it.
pub fn variant(base: &str, overrides: &str) -> pevsize::Vehicle {
    let mut table = pevsize::config::load_table(&vehicle(base)).unwrap();
    pevsize::config::merge_into(&mut table, pevsize::config::parse_table(overrides).unwrap());
    pevsize::Vehicle::from_table("variant", table).unwrap()
}

/// Runs the built `pevsize` binary with `args` in `dir`.
pub fn pevsize(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pevsize"))
        .args(args)
        .current_dir(dir)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("pevsize runs")
}

/// A command running the built `pevsize` with `args` in `dir` after the
/// shell commands `setup` (`umask 027`, `ulimit -v …`).
pub fn pevsize_after(setup: &str, dir: &Path, args: &[&str]) -> Command {
    let mut command = Command::new("sh");
    command
        .arg("-c")
        .arg(format!("{setup}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_pevsize"))
        .args(args)
        .current_dir(dir)
        .env("RUST_BACKTRACE", "1");
    command
}

/// Asserts that a run succeeded, showing its stderr when not.
#[track_caller]
pub fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `pevsize` and parses its stdout as JSON, asserting success.
pub fn pevsize_json(args: &[&str]) -> serde_json::Value {
    let out = pevsize(&std::env::temp_dir(), args);
    assert!(
        out.status.success(),
        "pevsize {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Runs `pevsize` expecting failure; returns stderr and asserts the one-line
/// error format and exit code 2.
pub fn pevsize_error(dir: &Path, args: &[&str]) -> String {
    let out = pevsize(dir, args);
    assert_eq!(out.status.code(), Some(2), "pevsize {args:?} should exit 2");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.starts_with("pevsize: "), "{stderr}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "one line, no backtrace: {stderr}"
    );
    stderr
}
