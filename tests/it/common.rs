//! Helpers shared by the integration tests.

use std::fs;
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

/// Asserts `actual` rounds to the golden value `printed` at its printed
/// digits: |actual − printed| ≤ half a unit of its last digit.
#[track_caller]
pub fn assert_printed(what: &str, actual: f64, printed: &str) {
    let expected: f64 = printed.parse().unwrap();
    let decimals = printed.split_once('.').map_or(0, |(_, f)| f.len());
    let half_unit = 0.5 * 10f64.powi(-(decimals as i32));
    assert!(
        (actual - expected).abs() <= half_unit * (1.0 + 1e-9),
        "{what}: got {actual}, printed golden {printed} (off by {:.3} units of the last digit)",
        (actual - expected).abs() / (2.0 * half_unit)
    );
}

/// Asserts each named `performance` figure of a `simulate` JSON report
/// rounds to its printed golden value.
#[track_caller]
pub fn assert_performance_printed(report: &serde_json::Value, expected: &[(&str, &str)]) {
    for (name, value) in expected {
        assert_printed(name, report["performance"][name].as_f64().unwrap(), value);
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
    pevsize::config::vehicle_from_table("variant", table).unwrap()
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

/// The vehicle's procedure prepared for its scheme and step.
pub fn cycles(car: &pevsize::Vehicle) -> Vec<pevsize::procedure::PreparedCycle> {
    car.procedure
        .prepare(car.simulation.scheme, car.simulation.dt_s)
        .unwrap()
}

/// The road-load terms of the vehicle's procedure cycles.
pub fn forces(car: &pevsize::Vehicle) -> Vec<pevsize::components::CycleForces> {
    cycles(car)
        .into_iter()
        .map(|c| pevsize::components::CycleForces::new(c.kinematics, &car.glider))
        .collect()
}

/// A whole-cycle pass of `car` from `soc_start` under `control`.
pub fn pass(
    car: &pevsize::Vehicle,
    soc_start: f64,
    control: pevsize::powertrain::Control,
) -> pevsize::powertrain::Pass {
    car.pass(soc_start, control)
}

/// A vehicle file in `dir` extending a shipped one with a `[sweep]` table.
pub fn sweep_file(dir: &Path, name: &str, base: &str, sweep: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "extends = {:?}\n\n[sweep]\n{sweep}\n",
        vehicle(base).display().to_string()
    );
    fs::write(&path, text).unwrap();
    path
}

/// Runs `pevsize` in `dir`, asserting success; returns stdout.
#[track_caller]
pub fn run_ok(dir: &Path, args: &[&str]) -> String {
    let out = pevsize(dir, args);
    assert!(
        out.status.success(),
        "pevsize {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A file's text (panics naming the file).
pub fn read(path: PathBuf) -> String {
    fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `summary.json` of a sweep folder.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(dir.join("summary.json"))).unwrap()
}
