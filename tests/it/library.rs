//! The library as its guide shows it: powertrain constructors derive the
//! launch speed as the file loader does, and `cargo test` runs every
//! example.

use std::fs;

use pevsize::components::engine::Engine;
use pevsize::powertrain::AnyPowertrain;
use pevsize::units::RADPS_PER_RPM;

use crate::common::{root, variant, vehicle};

/// The launch speed of a file's conventional or parallel powertrain and
/// its engine's peak-torque speed, rad/s.
fn launch_and_peak_radps(car: &pevsize::Vehicle) -> (f64, f64) {
    match car.powertrain.as_ref().unwrap() {
        AnyPowertrain::Conventional(c) => {
            (c.launch_speed_radps, c.engine.peaks().torque_speed_radps)
        }
        AnyPowertrain::Parallel(p) => (p.launch_speed_radps, p.engine.peaks().torque_speed_radps),
        _ => panic!("only an engine has a launch speed"),
    }
}

#[test]
fn launch_is_the_peak_torque_speed_unless_launch_rpm_is_given() {
    for file in ["hrv.toml", "hrv_l13a.toml", "phev.toml"] {
        let car = pevsize::Vehicle::from_file(&vehicle(file)).unwrap();
        let (launch, peak) = launch_and_peak_radps(&car);
        assert_eq!(launch, peak, "{file}");
        // The R18A family peaks well above idle: the default is no idle launch.
        assert!(peak > 2000.0 * RADPS_PER_RPM, "{file}: {peak}");
        let given = variant(file, "[engine]\nlaunch_rpm = 2500.0");
        let (launch, _) = launch_and_peak_radps(&given);
        assert!(
            (launch / RADPS_PER_RPM - 2500.0).abs() < 1e-9,
            "{file}: {launch}"
        );
    }
}

#[test]
fn launch_rpm_outside_idle_to_redline_is_an_error_naming_it() {
    for rpm in ["700.0", "7000.0"] {
        let mut table = pevsize::config::load_table(&vehicle("hrv.toml")).unwrap();
        let overlay = format!("[engine]\nlaunch_rpm = {rpm}");
        pevsize::config::merge_into(&mut table, pevsize::config::parse_table(&overlay).unwrap());
        let error = pevsize::config::vehicle_from_table("hrv", table).unwrap_err();
        let message = error.to_string();
        assert!(message.contains("engine.launch_rpm"), "{message}");
        assert!(message.contains("outside idle..redline"), "{message}");
    }
}

/// Every `examples/*.rs` is an `[[example]]` with `test = true` whose
/// `#[test] fn runs()` calls its `main`: `cargo test` then runs it.
#[test]
fn cargo_test_runs_every_example() {
    let manifest: pevsize::toml::Table = fs::read_to_string(root().join("Cargo.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let declared = manifest["example"].as_array().unwrap();
    let mut files: Vec<String> = fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".rs"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "{files:?}");
    for file in &files {
        let name = file.trim_end_matches(".rs");
        let entry = declared
            .iter()
            .find(|e| e["name"].as_str() == Some(name))
            .unwrap_or_else(|| panic!("examples/{file} has no [[example]] in Cargo.toml"));
        assert_eq!(
            entry.get("test").and_then(|t| t.as_bool()),
            Some(true),
            "{name}"
        );
        let text = fs::read_to_string(root().join("examples").join(file)).unwrap();
        assert!(
            text.contains("#[test]\nfn runs() -> Result<(), Error> {\n    main()\n}"),
            "examples/{file} must end with `#[test] fn runs()` calling main"
        );
    }
}
