//! Mutated shipped files through the library's readers (issue 9): byte
//! flips, truncations, duplicated or deleted lines and numbers replaced by
//! extremes. Every reader must return, in bounded time and without a
//! panic, either a value or an error whose whole cause chain is one line.
//! The fuzz targets in `fuzz/` explore the same readers without bounds.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;

use crate::common::root;
use pevsize::config::components::CellSpec;
use pevsize::sweep::Sweep;
use pevsize::{DriveCycle, Vehicle};

/// How one case changes a file.
#[derive(Debug, Clone)]
enum Mutation {
    /// XOR the byte at this position (modulo the length) with a non-zero mask.
    FlipByte(usize, u8),
    /// Keep this many bytes (modulo the length).
    Truncate(usize),
    /// Repeat line n (modulo the line count).
    DuplicateLine(usize),
    /// Drop line n.
    DeleteLine(usize),
    /// Replace the n-th number by `EXTREMES[k]`.
    Number(usize, usize),
}

/// Numbers no sane input has, and the edges of the types.
const EXTREMES: &[&str] = &[
    "1e300",
    "-1e300",
    "1e-300",
    "-0",
    "-0.0",
    "0",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "1e20",
    "1000000000",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(at, mask)| Mutation::FlipByte(at, mask)),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        any::<usize>().prop_map(Mutation::DeleteLine),
        (any::<usize>(), 0..EXTREMES.len()).prop_map(|(n, k)| Mutation::Number(n, k)),
        (any::<usize>(), 0..EXTREMES.len()).prop_map(|(n, k)| Mutation::Number(n, k)),
    ]
}

impl Mutation {
    fn apply(&self, text: &[u8]) -> Vec<u8> {
        let len = text.len().max(1);
        match *self {
            Mutation::FlipByte(at, mask) => {
                let mut bytes = text.to_vec();
                if let Some(b) = bytes.get_mut(at % len) {
                    *b ^= mask;
                }
                bytes
            }
            Mutation::Truncate(at) => text[..at % len].to_vec(),
            Mutation::DuplicateLine(n) | Mutation::DeleteLine(n) => {
                let mut lines: Vec<&[u8]> = text.split_inclusive(|&b| b == b'\n').collect();
                let i = n % lines.len().max(1);
                if i < lines.len() {
                    if matches!(self, Mutation::DeleteLine(_)) {
                        lines.remove(i);
                    } else {
                        lines.insert(i, lines[i]);
                    }
                }
                lines.concat()
            }
            Mutation::Number(n, k) => replace_number(text, n, EXTREMES[k]),
        }
    }
}

/// `text` with its n-th number (modulo the count) replaced by `by`.
fn replace_number(text: &[u8], n: usize, by: &str) -> Vec<u8> {
    let numbers = numbers(text);
    let Some(&(start, end)) = numbers.get(n % numbers.len().max(1)) else {
        return text.to_vec();
    };
    [&text[..start], by.as_bytes(), &text[end..]].concat()
}

/// Byte ranges of the number literals in `text`.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let is_word = |b: u8| b.is_ascii_alphanumeric() || b == b'_' || b == b'.';
    let mut ranges = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit() && (i == 0 || !is_word(text[i - 1]));
        if !starts {
            i += 1;
            continue;
        }
        let start = if i > 0 && text[i - 1] == b'-' {
            i - 1
        } else {
            i
        };
        let mut end = i;
        while end < text.len() && (is_word(text[end]) || matches!(text[end], b'+' | b'-')) {
            end += 1;
        }
        ranges.push((start, end));
        i = end;
    }
    ranges
}

/// Longest a reader may take on one case: they take milliseconds; this
/// catches loops without a bound.
const TIME_LIMIT: Duration = Duration::from_secs(10);

/// Runs `read` on another thread: no panic, done within [`TIME_LIMIT`], and
/// any error's cause chain on one line.
fn check_reader(what: &str, read: impl FnOnce() -> Result<(), pevsize::Error> + Send + 'static) {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
        let _ = send.send(outcome.map(|r| r.err().map(|e| chain(&e))));
    });
    match receive.recv_timeout(TIME_LIMIT) {
        Err(_) => panic!("{what}: no answer within {TIME_LIMIT:?}"),
        Ok(Err(_)) => panic!("{what}: the reader panicked"),
        Ok(Ok(Some(message))) => {
            assert!(
                !message.contains('\n'),
                "{what}: error on several lines: {message}"
            );
        }
        Ok(Ok(None)) => {}
    }
}

/// The error and its causes as the CLI prints them (`a: b: c`).
fn chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut parts = vec![error.to_string()];
    let mut source = error.source();
    while let Some(e) = source {
        parts.push(e.to_string());
        source = e.source();
    }
    parts.join(": ")
}

/// The shipped files of a folder with an extension, sorted.
fn shipped(folder: &str, extension: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == extension))
        .collect();
    files.sort();
    files
}

/// A copy of `vehicles/` (with `cells/`) in a temporary folder.
fn copy_of_vehicles() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("cells")).unwrap();
    let all = shipped("vehicles", "toml")
        .into_iter()
        .chain(shipped("vehicles/cells", "toml"));
    for file in all {
        let relative = file.strip_prefix(root().join("vehicles")).unwrap();
        std::fs::copy(&file, dir.path().join(relative)).unwrap();
    }
    dir
}

/// Loads every vehicle file in `dir` as a vehicle and, with a `[sweep]`,
/// as a sweep.
fn load_all(dir: &Path) -> Result<(), pevsize::Error> {
    let mut result = Ok(());
    for file in std::fs::read_dir(dir).unwrap() {
        let path = file.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            check_one(&path, &mut result);
        }
    }
    result
}

/// Loads one file both ways, keeping the first error (each must be sound).
fn check_one(path: &Path, first: &mut Result<(), pevsize::Error>) {
    let vehicle = Vehicle::from_file(path).map(drop);
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let sweep = if text.contains("[sweep]") {
        Sweep::from_file(path).map(drop)
    } else {
        Ok(())
    };
    for outcome in [vehicle, sweep] {
        if let Err(e) = outcome {
            assert!(
                !chain(&e).contains('\n'),
                "{}: {}",
                path.display(),
                chain(&e)
            );
            if first.is_ok() {
                *first = Err(e);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn mutated_vehicle_and_cell_files_load_or_fail_on_one_line(
        which in any::<usize>(),
        change in mutation(),
    ) {
        let dir = copy_of_vehicles();
        let files: Vec<PathBuf> = shipped("vehicles", "toml")
            .into_iter()
            .chain(shipped("vehicles/cells", "toml"))
            .collect();
        let original = &files[which % files.len()];
        let target = dir.path().join(original.strip_prefix(root().join("vehicles")).unwrap());
        std::fs::write(&target, change.apply(&std::fs::read(original).unwrap())).unwrap();
        let folder = dir.path().to_path_buf();
        check_reader(&format!("{} {change:?}", target.display()), move || load_all(&folder));
    }

    #[test]
    fn mutated_cell_text_parses_or_fails_on_one_line(
        which in any::<usize>(),
        change in mutation(),
    ) {
        let (what, text) = mutated_text("vehicles/cells", "toml", which, &change);
        check_reader(&what, move || CellSpec::from_toml(&text)?.build().map(drop));
    }

    #[test]
    fn mutated_cycle_files_parse_or_fail_on_one_line(
        which in any::<usize>(),
        change in mutation(),
    ) {
        let (what, text) = mutated_text("cycles", "csv", which, &change);
        check_reader(&what, move || {
            let cycle = DriveCycle::from_csv_str("mutated", &text)?;
            cycle.resampled(0.5).map(drop)
        });
    }
}

/// The text of shipped file number `which` (modulo the count) of `folder`
/// after `change` (lossy UTF-8), and a label for messages.
fn mutated_text(
    folder: &str,
    extension: &str,
    which: usize,
    change: &Mutation,
) -> (String, String) {
    let files = shipped(folder, extension);
    let original = &files[which % files.len()];
    let text = change.apply(&std::fs::read(original).unwrap());
    let label = format!("{} {change:?}", original.display());
    (label, String::from_utf8_lossy(&text).into_owned())
}

#[test]
fn the_mutations_find_and_replace_numbers() {
    assert_eq!(numbers(b"a = 1.5\nb_2 = -3e4, x1\n"), [(4, 7), (14, 18)]);
    assert_eq!(replace_number(b"a = 1.5\n", 0, "nan"), b"a = nan\n");
    assert_eq!(Mutation::DuplicateLine(1).apply(b"a\nb\n"), b"a\nb\nb\n");
    assert_eq!(Mutation::DeleteLine(0).apply(b"a\nb\n"), b"b\n");
    assert_eq!(Mutation::Truncate(3).apply(b"abcdef"), b"abc");
}
