//! The built binary: output formats, errors and pipes.

use std::io::Read;
use std::process::{Command, Stdio};

use crate::common::{assert_rel, pevsize, pevsize_error, pevsize_json};

#[test]
fn cycles_json_lists_the_sub_cycles_and_full_cycles() {
    let json = pevsize_json(&["cycles", "--format", "json"]);
    let names: Vec<&String> = json.as_object().unwrap().keys().collect();
    assert_eq!(
        names,
        [
            "udds505",
            "hwfet",
            "us06_city",
            "us06_highway",
            "udds",
            "us06",
            "ftp75",
            "wltc3b",
            "wltc3b_low",
            "wltc3b_medium",
            "wltc3b_high",
            "wltc3b_extra_high",
            "nedc",
            "nedc_ece",
            "nedc_eudc"
        ]
    );
    assert_rel(
        "udds distance",
        json["udds"]["distance_km"].as_f64().unwrap(),
        11.9902,
        1e-5,
    );
    assert_eq!(json["us06_city"]["samples"], 236);
    assert_rel(
        "hwfet idle",
        json["hwfet"]["idle_pct"].as_f64().unwrap(),
        0.78329,
        1e-4,
    );
}

#[test]
fn wheels_csv_is_tidy_and_parses() {
    let out = pevsize(&std::env::temp_dir(), &["wheels", "--format", "csv"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("cycle,quantity,value"));
    let row = lines
        .find(|l| l.starts_with("hwfet,peak_power_kw,"))
        .unwrap();
    let value: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
    assert_rel("hwfet peak", value, 26.52825, 1e-4);
}

#[test]
fn errors_are_one_line_without_backtrace() {
    let err = pevsize_error(&std::env::temp_dir(), &["wheels", "/nonexistent/car.toml"]);
    assert!(err.contains("/nonexistent/car.toml"), "{err}");
}

#[test]
fn a_closed_pipe_exits_zero() {
    // More output than a pipe buffers, so that the write must hit the closed pipe.
    let many = vec!["udds"; 3000];
    let mut child = Command::new(env!("CARGO_BIN_EXE_pevsize"))
        .arg("cycles")
        .args(&many)
        .args(["--format", "csv"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(status.success(), "exit {status:?}, stderr {stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}
