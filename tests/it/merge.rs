//! `pevsize merge` on broken and unfinished shards: bad numbers, fronts
//! that disagree with their summary, an output folder among the inputs,
//! unfinished shards and the line that reruns them, CPU-seconds instead of
//! a rate.

use std::fs;
use std::path::Path;

use crate::common::{pevsize_error, read, run_ok, summary, sweep_file};
use crate::sweep::SMALL_HRV;

/// Runs the 12-design HR-V grid as 2 shards into `dir/s/`.
fn two_shards(dir: &Path) -> String {
    let file = sweep_file(dir, "small.toml", "hrv.toml", SMALL_HRV);
    let file = file.to_str().unwrap().to_string();
    for k in 0..2 {
        let shard = format!("{k}/2");
        run_ok(
            dir,
            &[
                "sweep",
                &file,
                "--shard",
                &shard,
                "--threads",
                "1",
                "-o",
                "s",
            ],
        );
    }
    file
}

const SHARDS: [&str; 2] = ["s/shard-0-of-2", "s/shard-1-of-2"];

/// `front` with `column` of its first design set to `value`.
fn with_cell(front: &str, column: &str, value: &str) -> String {
    let mut lines: Vec<String> = front.lines().map(String::from).collect();
    let at = lines[0].split(',').position(|c| c == column).unwrap();
    let mut cells: Vec<&str> = lines[1].split(',').collect();
    cells[at] = value;
    lines[1] = cells.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn a_shard_front_with_nan_or_garbage_is_refused_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    two_shards(tmp.path());
    let path = tmp.path().join(SHARDS[0]).join("front.csv");
    let original = read(path.clone());
    let cases = [
        (
            "energy_wh_per_km",
            "NaN",
            "energy_wh_per_km: \"NaN\" is not a finite number",
        ),
        (
            "accel_0_60_mph_s",
            "-inf",
            "accel_0_60_mph_s: \"-inf\" is not a finite number",
        ),
        (
            "test_mass_kg",
            "12kg",
            "test_mass_kg: \"12kg\" is not a number",
        ),
        (
            "engine.displacement_l",
            "nan",
            "engine.displacement_l: \"nan\" is not a finite",
        ),
        (
            "total_violation",
            "NaN",
            "total_violation: \"NaN\" is not a finite number",
        ),
        (
            "feasible",
            "yes",
            "feasible: \"yes\" is neither true nor false",
        ),
        (
            "design_id",
            "7",
            "design 7 is not in shard 0/2 (designs 0..6)",
        ),
    ];
    for (column, value, expected) in cases {
        fs::write(&path, with_cell(&original, column, value)).unwrap();
        let err = pevsize_error(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "m"]);
        assert!(err.contains(expected), "{column} = {value}: {err}");
        assert!(err.contains("s/shard-0-of-2"), "{err}");
    }
    let short: String = original.lines().take(1).map(|l| format!("{l}\n")).collect();
    fs::write(&path, short).unwrap();
    let err = pevsize_error(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "m"]);
    assert!(
        err.contains("has 0 designs, its summary.json says"),
        "{err}"
    );
    assert!(!tmp.path().join("m/front.csv").exists());
}

#[test]
fn merge_refuses_to_write_over_one_of_its_shards() {
    let tmp = tempfile::tempdir().unwrap();
    two_shards(tmp.path());
    let before = read(tmp.path().join(SHARDS[0]).join("front.csv"));
    let err = pevsize_error(
        tmp.path(),
        &["merge", SHARDS[0], SHARDS[1], "-o", "s/../s/shard-0-of-2"],
    );
    assert!(
        err.contains("is the shard folder s/shard-0-of-2 being merged"),
        "{err}"
    );
    assert_eq!(read(tmp.path().join(SHARDS[0]).join("front.csv")), before);
}

#[test]
fn the_merged_summary_reports_cpu_seconds_not_a_rate() {
    let tmp = tempfile::tempdir().unwrap();
    two_shards(tmp.path());
    run_ok(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "s"]);
    let shards: Vec<serde_json::Value> = SHARDS
        .iter()
        .map(|s| summary(&tmp.path().join(s)))
        .collect();
    for s in &shards {
        // One worker thread: CPU time = wall time.
        assert_eq!(s["cpu_time_s"], s["wall_time_s"], "{s}");
        assert!(s["designs_per_s"].as_f64().unwrap() > 0.0, "{s}");
    }
    let merged = summary(&tmp.path().join("s"));
    assert!(merged["wall_time_s"].is_null(), "{merged}");
    assert!(merged["designs_per_s"].is_null(), "{merged}");
    let sum: f64 = shards
        .iter()
        .map(|s| s["cpu_time_s"].as_f64().unwrap())
        .sum();
    let cpu = merged["cpu_time_s"].as_f64().unwrap();
    assert!((cpu - sum).abs() <= 1e-12 * sum, "{cpu} vs {sum}");
}

#[test]
fn an_unfinished_shard_is_named_with_the_line_that_reruns_it() {
    let tmp = tempfile::tempdir().unwrap();
    let file = two_shards(tmp.path());
    fs::remove_file(tmp.path().join(SHARDS[1]).join("summary.json")).unwrap();
    let err = pevsize_error(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "s"]);
    assert!(
        err.contains("shard 1/2 is missing (s/shard-1-of-2 without summary.json"),
        "{err}"
    );
    assert!(
        err.contains("rerun with `pevsize sweep VEHICLE.toml --shard K/2 -o DIR` for K in 1"),
        "{err}"
    );
    // With the scripts of `pevsize slurm` beside the shards: the sbatch line.
    run_ok(tmp.path(), &["slurm", &file, "--tasks", "2", "-o", "s"]);
    let err = pevsize_error(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "s"]);
    let script = tmp.path().canonicalize().unwrap().join("s/sweep.sbatch");
    let line = format!(
        "rerun with `sbatch --array=1 {}`, then merge again",
        script.display()
    );
    assert!(err.contains(&line), "{err}");
    // A script written for another number of shards would rerun the wrong
    // ones: the pevsize form then.
    run_ok(tmp.path(), &["slurm", &file, "--tasks", "3", "-o", "s"]);
    let err = pevsize_error(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "s"]);
    assert!(
        err.contains("rerun with `pevsize sweep VEHICLE.toml --shard K/2 -o DIR` for K in 1"),
        "{err}"
    );
    let err = pevsize_error(tmp.path(), &["merge", SHARDS[1], "-o", "s"]);
    assert!(err.contains("no finished shard"), "{err}");
    let err = pevsize_error(tmp.path(), &["merge", "s/shard-9-of-2", "-o", "s"]);
    assert!(err.contains("s/shard-9-of-2: no such folder"), "{err}");

    run_ok(tmp.path(), &["sweep", &file, "--shard", "1/2", "-o", "s"]);
    let line = run_ok(tmp.path(), &["merge", SHARDS[0], SHARDS[1], "-o", "s"]);
    assert!(line.starts_with("12 designs, "), "{line}");
}
