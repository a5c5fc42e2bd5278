//! The README's sample sessions are what the tool prints: every
//! `$ pevsize …` line in a fenced block of the README is run, and the lines
//! after it (up to the next `$` line or the end of the block) must be its
//! output — exactly, or, where the README elides lines with `…`, as the
//! lines shown in the order shown.

use std::fs;

use crate::common::{assert_ok, pevsize, root};

/// The prompt that starts a command line in a sample session.
const PROMPT: &str = "$ pevsize ";
/// The line that stands for lines of output the README leaves out.
const ELISION: &str = "…";

/// One sample command with the output the README shows for it.
#[derive(Debug)]
struct Sample {
    /// Line number of the command in the README, 1-based.
    line: usize,
    /// The arguments after `pevsize`.
    args: Vec<String>,
    /// The output lines shown.
    shown: Vec<String>,
}

/// Every sample command of the fenced blocks of `text`.
fn samples(text: &str) -> Vec<Sample> {
    let mut found: Vec<Sample> = Vec::new();
    let mut in_block = false;
    let mut current: Option<Sample> = None;
    for (index, line) in text.lines().enumerate() {
        if line.starts_with("```") {
            in_block = !in_block;
            found.extend(current.take());
        } else if !in_block {
            continue;
        } else if let Some(args) = line.strip_prefix(PROMPT) {
            found.extend(current.take());
            current = Some(Sample {
                line: index + 1,
                args: args.split_whitespace().map(str::to_owned).collect(),
                shown: Vec::new(),
            });
        } else if let Some(sample) = current.as_mut() {
            sample.shown.push(line.to_owned());
        }
    }
    found
}

/// Whether `shown` is what was `printed`: the same lines, or, when
/// [`ELISION`] lines leave some out, the other lines shown among the
/// printed ones in the order shown.
fn matches(shown: &[String], printed: &[&str]) -> bool {
    if !shown.iter().any(|line| line.trim() == ELISION) {
        return shown == printed;
    }
    let mut rest = printed.iter();
    shown
        .iter()
        .filter(|line| line.trim() != ELISION)
        .all(|line| rest.any(|printed| printed == line))
}

#[test]
fn the_readme_shows_sample_sessions() {
    let text = fs::read_to_string(root().join("README.md")).unwrap();
    let found = samples(&text);
    assert!(found.len() >= 6, "only {} samples found", found.len());
    assert!(found
        .iter()
        .any(|s| s.args == ["simulate", "vehicles/hrv.toml"]));
}

#[test]
fn every_readme_sample_prints_what_the_readme_shows() {
    let text = fs::read_to_string(root().join("README.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root().join("vehicles"), dir.path().join("vehicles")).unwrap();
    std::os::unix::fs::symlink(root().join("cycles"), dir.path().join("cycles")).unwrap();
    let mut stale = Vec::new();
    for sample in samples(&text) {
        let args: Vec<&str> = sample.args.iter().map(String::as_str).collect();
        let out = pevsize(dir.path(), &args);
        assert_ok(&out);
        let printed = String::from_utf8(out.stdout).unwrap();
        if !matches(&sample.shown, &printed.lines().collect::<Vec<_>>()) {
            stale.push(format!(
                "README.md:{}: `pevsize {}` prints\n{printed}",
                sample.line,
                args.join(" ")
            ));
        }
    }
    assert!(stale.is_empty(), "{}", stale.join("\n"));
}

#[test]
fn an_elided_sample_must_still_show_printed_lines_in_order() {
    let shown: Vec<String> = ["a", "…", "c"].map(String::from).to_vec();
    assert!(matches(&shown, &["a", "b", "c"]));
    assert!(!matches(&shown, &["c", "b", "a"]));
    assert!(!matches(&shown[..1], &["a", "b"]));
    assert!(!matches(
        &["a", "…", "x"].map(String::from),
        &["a", "b", "c"]
    ));
}
