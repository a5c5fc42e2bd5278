//! The repository documents itself: no text file cites a document the
//! repository does not contain, and every section of the physics reference
//! that a file cites exists there as a `## N.` heading.

use std::fs;
use std::path::{Path, PathBuf};

use crate::common::root;

/// Documents kept outside the repository, written in pieces so that this
/// file does not mention them itself.
const FOREIGN: [&str; 3] = [
    concat!("MODEL", ".md"),
    concat!("STYLE", ".md"),
    concat!("..", "/shared"),
];

/// The physics reference, relative to the repository root.
const REFERENCE: &str = "docs/model.md";

/// Folders scanned recursively, besides the files at the top level.
const FOLDERS: [&str; 8] = [
    "src", "tests", "benches", "docs", "vehicles", "cycles", ".ci", "examples",
];

/// Folders never scanned: build and sweep output.
const SKIPPED: [&str; 2] = ["target", "sweep-out"];

/// Deepest folder nesting followed.
const MAX_DEPTH: usize = 16;

/// Every text file of the repository with its contents, sorted by path: the
/// files at the top level (hidden ones excepted) and those under
/// [`FOLDERS`]. Files that are not UTF-8 are not text and are left out.
fn text_files() -> Vec<(PathBuf, String)> {
    let root = root();
    let mut paths: Vec<PathBuf> = fs::read_dir(&root)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.is_file() && !is_hidden(path))
        .collect();
    for folder in FOLDERS {
        collect(&root.join(folder), 0, &mut paths);
    }
    paths.sort();
    paths
        .into_iter()
        .filter_map(|path| {
            let text = fs::read_to_string(&path).ok()?;
            Some((path, text))
        })
        .collect()
}

fn is_hidden(path: &Path) -> bool {
    path.file_name()
        .is_some_and(|name| name.to_string_lossy().starts_with('.'))
}

/// Adds the files under `dir` (a missing folder has none), following no
/// symbolic links and skipping [`SKIPPED`] folders.
fn collect(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let entry = entry.unwrap();
        let kind = entry.file_type().unwrap();
        let path = entry.path();
        let skipped = SKIPPED.iter().any(|s| entry.file_name() == *s);
        if kind.is_dir() && !skipped && depth < MAX_DEPTH {
            collect(&path, depth + 1, out);
        } else if kind.is_file() {
            out.push(path);
        }
    }
}

/// `path` relative to the repository root, for messages.
fn shown(path: &Path) -> String {
    let root = root();
    path.strip_prefix(&root)
        .unwrap_or(path)
        .display()
        .to_string()
}

/// The section numbers cited right after each mention of the reference in
/// `line`: a run of `§N` separated by spaces, commas or dashes.
fn cited_sections(line: &str) -> Vec<u32> {
    let mut sections = Vec::new();
    for (at, _) in line.match_indices(REFERENCE) {
        let citation: String = line[at + REFERENCE.len()..]
            .chars()
            .take_while(|c| c.is_ascii_digit() || " §,–-".contains(*c))
            .collect();
        for part in citation.split('§').skip(1) {
            let digits: String = part
                .trim_start()
                .chars()
                .take_while(char::is_ascii_digit)
                .collect();
            sections.extend(digits.parse::<u32>().ok());
        }
    }
    sections
}

/// The numbers of the `## N.` headings of the reference, in order.
fn headings(text: &str) -> Vec<u32> {
    text.lines()
        .filter_map(|line| {
            let (number, _) = line.strip_prefix("## ")?.split_once('.')?;
            number.parse().ok()
        })
        .collect()
}

#[test]
fn the_scan_sees_the_code_the_docs_and_the_vehicle_files() {
    let files: Vec<String> = text_files().iter().map(|(p, _)| shown(p)).collect();
    for expected in ["README.md", "src/lib.rs", REFERENCE, "vehicles/hrv.toml"] {
        assert!(
            files.iter().any(|f| Path::new(f) == Path::new(expected)),
            "{expected} not scanned"
        );
    }
    assert!(!files.iter().any(|f| f.starts_with("target")), "{files:?}");
}

#[test]
fn a_citation_is_read_with_every_section_it_names() {
    let line = format!("(see {REFERENCE} §5–§9, §18; {REFERENCE} § 4 golden) {REFERENCE} §N");
    assert_eq!(cited_sections(&line), [5, 9, 18, 4]);
    assert!(cited_sections(&format!("[{REFERENCE}]({REFERENCE})")).is_empty());
}

#[test]
fn no_file_cites_a_document_outside_the_repository() {
    let mut offenders = Vec::new();
    for (path, text) in text_files() {
        for (i, line) in text.lines().enumerate() {
            for name in FOREIGN.iter().filter(|name| line.contains(*name)) {
                offenders.push(format!("{}:{}: {name}", shown(&path), i + 1));
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "documents cited that the repository does not contain:\n{}",
        offenders.join("\n")
    );
}

#[test]
fn every_cited_section_of_the_reference_exists() {
    let sections = headings(&fs::read_to_string(root().join(REFERENCE)).unwrap());
    let in_order: Vec<u32> = (1..).take(sections.len()).collect();
    assert_eq!(
        sections, in_order,
        "{REFERENCE}: sections numbered 1, 2, … in order"
    );
    assert!(
        sections.len() >= 19,
        "{REFERENCE} has {} sections",
        sections.len()
    );
    let mut missing = Vec::new();
    for (path, text) in text_files() {
        for (i, line) in text.lines().enumerate() {
            for n in cited_sections(line)
                .into_iter()
                .filter(|n| !sections.contains(n))
            {
                missing.push(format!("{}:{}: §{n}", shown(&path), i + 1));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "sections cited that {REFERENCE} does not have:\n{}",
        missing.join("\n")
    );
}
