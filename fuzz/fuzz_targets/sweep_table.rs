//! A TOML table merged over the HR-V's (a `[sweep]` table, or any key)
//! through `Sweep::from_table`.
#![no_main]

mod common;

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pevsize::config;
use pevsize::sweep::Sweep;

fn hrv() -> &'static toml::Table {
    static TABLE: OnceLock<toml::Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../vehicles/hrv.toml");
        config::load_table(path.as_ref()).expect("the shipped HR-V loads")
    })
}

fuzz_target!(|text: &str| {
    let Ok(overlay) = config::parse_table(text) else {
        return;
    };
    let mut table = hrv().clone();
    config::merge_into(&mut table, overlay);
    common::assert_one_line(Sweep::from_table("fuzz", table));
});
