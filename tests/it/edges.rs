//! Edge warnings (issue 14): `front_at_bounds` in summary.json, one warning
//! line per axis whose movable bound the front touches, declared limits,
//! shards — and the shipped sweeps, whose fronts sit on no movable bound.

use std::path::Path;

use crate::common::{pevsize, vehicle};
use crate::common::{summary, sweep_file};

/// 3 × 4 HR-V designs whose front reaches the largest engine.
const EDGY_HRV: &str = r#"axes = [
  { path = "engine.displacement_l", values = [1.4, 1.8, 2.2] },
  { path = "transmission.final_drive", values = [3.9, 4.3, 4.7, 5.1] },
]"#;

/// Runs `pevsize args` in `dir`, asserting success; returns stderr's lines.
#[track_caller]
fn warnings(dir: &Path, args: &[&str]) -> Vec<String> {
    let out = pevsize(dir, args);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(out.status.success(), "pevsize {args:?}: {stderr}");
    stderr.lines().map(String::from).collect()
}

/// The expected warning lines of a summary's `front_at_bounds`.
fn expected(summary: &serde_json::Value) -> Vec<String> {
    let mut lines = Vec::new();
    for b in summary["front_at_bounds"].as_array().unwrap() {
        let limit = b["limit"].as_str().unwrap_or("");
        let lower =
            b["at_lowest"].as_u64().unwrap() * u64::from(!matches!(limit, "lower" | "both"));
        let upper =
            b["at_highest"].as_u64().unwrap() * u64::from(!matches!(limit, "upper" | "both"));
        let (sides, counts) = match (lower, upper) {
            (0, 0) => continue,
            (l, 0) => ("lower bound".to_string(), l.to_string()),
            (0, u) => ("upper bound".to_string(), u.to_string()),
            (l, u) => ("lower and upper bounds".to_string(), format!("{l} and {u}")),
        };
        lines.push(format!(
            "pevsize: warning: front touches the {sides} of {} ({counts} of {} designs): widen the axis",
            b["axis"].as_str().unwrap(),
            summary["designs_on_front"]
        ));
    }
    lines
}

#[test]
fn a_front_at_a_movable_bound_warns_once_per_axis_touched() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path(), "edgy.toml", "hrv.toml", EDGY_HRV);
    let lines = warnings(tmp.path(), &["sweep", file.to_str().unwrap(), "-o", "out"]);
    let s = summary(&tmp.path().join("out"));
    let bounds = s["front_at_bounds"].as_array().unwrap();
    assert_eq!(bounds.len(), 2);
    let displacement = &bounds[0];
    assert_eq!(displacement["axis"], "engine.displacement_l");
    assert_eq!(
        (
            displacement["lowest"].as_f64(),
            displacement["highest"].as_f64()
        ),
        (Some(1.4), Some(2.2))
    );
    assert!(displacement["at_highest"].as_u64().unwrap() > 0, "{s}");
    assert_eq!(lines, expected(&s));
    assert!(
        lines
            .iter()
            .any(|l| l.contains("the upper bound of engine.displacement_l")),
        "{lines:?}"
    );
}

#[test]
fn a_declared_limit_is_counted_but_not_warned_about() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = EDGY_HRV.replace("2.2] }", "2.2], limit = \"upper\" }");
    let file = sweep_file(tmp.path(), "limited.toml", "hrv.toml", &sweep);
    let lines = warnings(tmp.path(), &["sweep", file.to_str().unwrap(), "-o", "out"]);
    let s = summary(&tmp.path().join("out"));
    let displacement = &s["front_at_bounds"][0];
    assert_eq!(displacement["limit"], "upper");
    assert!(displacement["at_highest"].as_u64().unwrap() > 0, "{s}");
    assert!(
        !lines.iter().any(|l| l.contains("engine.displacement_l")),
        "{lines:?}"
    );
    assert_eq!(lines, expected(&s));
}

#[test]
fn merged_shards_count_the_bounds_of_the_merged_front() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path(), "edgy.toml", "hrv.toml", EDGY_HRV);
    let file = file.to_str().unwrap();
    warnings(tmp.path(), &["sweep", file, "-o", "whole"]);
    for k in 0..2 {
        let shard = format!("{k}/2");
        warnings(
            tmp.path(),
            &["sweep", file, "--shard", &shard, "-o", &format!("s{k}")],
        );
    }
    let lines = warnings(
        tmp.path(),
        &[
            "merge",
            "s0/shard-0-of-2",
            "s1/shard-1-of-2",
            "-o",
            "merged",
        ],
    );
    let (whole, merged) = (
        summary(&tmp.path().join("whole")),
        summary(&tmp.path().join("merged")),
    );
    assert_eq!(merged["front_at_bounds"], whole["front_at_bounds"]);
    assert_eq!(lines, expected(&merged));
    assert!(merged["command"]
        .as_str()
        .unwrap()
        .starts_with("pevsize merge s0/shard-0-of-2 s1/shard-1-of-2"));
}

/// Runs a shipped sweep; asserts no warning and returns its summary.
fn shipped(file: &str) -> serde_json::Value {
    let tmp = tempfile::tempdir().unwrap();
    let path = vehicle(file);
    let lines = warnings(tmp.path(), &["sweep", path.to_str().unwrap(), "-o", "out"]);
    assert!(lines.is_empty(), "{file}: {lines:?}");
    summary(&tmp.path().join("out"))
}

/// The (axis, at_lowest, at_highest, limit) of each axis.
fn bounds(summary: &serde_json::Value) -> Vec<(String, u64, u64, String)> {
    summary["front_at_bounds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            (
                b["axis"].as_str().unwrap().to_string(),
                b["at_lowest"].as_u64().unwrap(),
                b["at_highest"].as_u64().unwrap(),
                b["limit"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect()
}

#[test]
fn the_shipped_hrv_front_reaches_only_its_declared_largest_engine() {
    let s = shipped("hrv.toml");
    let b = bounds(&s);
    assert_eq!(b[0].0, "engine.displacement_l");
    assert_eq!((b[0].1, b[0].3.as_str()), (0, "upper"));
    assert!(b[0].2 > 0, "the fast end is the largest engine: {b:?}");
    assert_eq!(
        (b[1].0.as_str(), b[1].1, b[1].2),
        ("transmission.final_drive", 0, 0)
    );
}

#[test]
fn the_shipped_phev_front_reaches_only_its_declared_smallest_engine() {
    let s = shipped("phev.toml");
    let b = bounds(&s);
    assert_eq!(
        (b[0].0.as_str(), b[0].2, b[0].3.as_str()),
        ("engine.displacement_l", 0, "lower")
    );
    for (axis, lowest, highest, limit) in &b[1..] {
        assert_eq!(
            (*lowest, *highest, limit.as_str()),
            (0, 0, ""),
            "{axis}: {b:?}"
        );
    }
}
