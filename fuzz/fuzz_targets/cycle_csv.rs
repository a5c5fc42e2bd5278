//! A cycle file's text through `DriveCycle::from_csv_str`, then resampled
//! to a step picked by the first byte.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;
use pevsize::DriveCycle;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let cycle = DriveCycle::from_csv_str("fuzz", text);
    let dt_s = [1e-9, 0.01, 0.1, 0.5, 1.0, 1e300][usize::from(first) % 6];
    common::assert_one_line(cycle.and_then(|c| c.resampled(dt_s)));
});
