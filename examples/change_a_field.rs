//! Load a vehicle file, change one field, simulate both and compare.
//!
//! The HR-V file carries the EcoCAR study's 8 kW mechanical accessory load
//! (`[engine] accessory_w = 8000.0`). This example removes it in the two
//! ways the library offers — merging a TOML overlay over the file's table,
//! and setting the field of the typed spec — and compares the weighted fuel
//! figures of the 4-cycle.
//!
//!     cargo run --release --example change_a_field

use std::path::Path;

use pevsize::config::{self, vehicle::VehicleSpec};
use pevsize::sim::evaluate::VehicleReport;
use pevsize::Error;

const HRV: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/hrv.toml");

fn main() -> Result<(), Error> {
    // The file and every file it `extends`, merged into one table (paths in
    // it resolved), and the vehicle as shipped.
    let table = config::load_table(Path::new(HRV))?;
    let shipped = config::vehicle_from_table("hrv", table.clone())?;

    // 1. A TOML overlay merged key by key over the file's table.
    let overlay: pevsize::toml::Table = config::parse_table("[engine]\naccessory_w = 0.0")?;
    let mut merged = table.clone();
    config::merge_into(&mut merged, overlay);
    let overlaid = config::vehicle_from_table("hrv", merged)?;

    // 2. The typed spec: the whole file as written, as Rust values.
    let mut spec: VehicleSpec = config::from_table(table)?;
    if let Some(engine) = spec.engine.as_mut() {
        engine.accessory_w = 0.0;
    }
    let typed = spec.build("hrv", Some(Path::new(".")))?;

    let with_load = pevsize::evaluate(&shipped)?;
    let without_load = pevsize::evaluate(&overlaid)?;
    println!("HR-V, weighted over the EcoCAR 4-cycle:");
    for (label, report) in [
        ("8 kW accessories (shipped)", &with_load),
        ("no accessories", &without_load),
    ] {
        let (wh_per_km, l_per_100km, mpg) = fuel(report);
        println!("  {label:27} {wh_per_km:6.1} Wh/km {l_per_100km:6.2} L/100 km {mpg:5.1} mpg");
    }
    let extra = fuel(&with_load).0 / fuel(&without_load).0 - 1.0;
    println!(
        "  the accessory load adds {:.0} % to the fuel",
        100.0 * extra
    );

    // Both ways give the same car, and the lighter load uses less fuel.
    assert_eq!(overlaid, typed);
    assert!(extra > 0.0);
    Ok(())
}

/// Weighted fuel energy (Wh/km), L/100 km and mpg.
fn fuel(report: &VehicleReport) -> (f64, f64, f64) {
    let weighted = report.weighted.as_ref().expect("the 4-cycle is weighted");
    let fuel = weighted
        .fuel
        .as_ref()
        .expect("a conventional car burns fuel");
    (fuel.fuel_wh_per_km, fuel.fuel_l_per_100km, fuel.mpg)
}

#[test]
fn runs() -> Result<(), Error> {
    main()
}
