//! Up to three vehicle files, `a.toml` to `c.toml` (the input split at
//! lines `%%`), through `Vehicle::from_file("a.toml")`: `extends` chains,
//! cycles and missing bases included.
#![no_main]

mod common;

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pevsize::Vehicle;

fn folder() -> &'static tempfile::TempDir {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().expect("a temporary folder"))
}

fuzz_target!(|text: &str| {
    let dir = folder().path();
    let mut parts = text.split("\n%%\n");
    for name in ["a.toml", "b.toml", "c.toml"] {
        let path = dir.join(name);
        match parts.next() {
            Some(part) => std::fs::write(&path, part).expect("writable"),
            None => {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    common::assert_one_line(Vehicle::from_file(&dir.join("a.toml")));
});
