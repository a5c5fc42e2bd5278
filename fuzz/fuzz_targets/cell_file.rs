//! A cell file's text through `CellSpec::from_toml` and `build`.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;
use pevsize::config::components::CellSpec;

fuzz_target!(|text: &str| {
    common::assert_one_line(CellSpec::from_toml(text).and_then(|spec| spec.build()));
});
