//! Bad cycle and vehicle files: one-line errors naming file, line or key and
//! the problem.

use std::fs;
use std::path::{Path, PathBuf};

use crate::common::pevsize_error;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    fs::write(&path, text).unwrap();
    path
}

const GLIDER: &str = "[glider]\nmass_kg = 1500.0\ngvwr_kg = 2000.0\ncda_m2 = 0.75\ncrr = 0.009\nwheel_radius_m = 0.348\n";

fn cycle_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "bad.csv", text);
    pevsize_error(dir.path(), &["cycles", "bad.csv"])
}

#[test]
fn cycle_file_errors_name_file_line_and_problem() {
    let cases = [
        (
            "time_s,speed_mps\n",
            "bad.csv: line 1: needs at least 2 data rows, found 0",
        ),
        (
            "time_s,speed_mps\n0,0\n1,2\n1,3\n",
            "bad.csv: line 4: time 1 s does not come after 1 s",
        ),
        (
            "time_s,speed_mps\n0,0\n1,-3\n",
            "bad.csv: line 3: speed -3 is negative",
        ),
        (
            "time_s,speed_mps\n0,0\n1,inf\n",
            "bad.csv: line 3: speed is inf",
        ),
        (
            "time_s,speed_mps\n0,0\n1,fast\n",
            "bad.csv: line 3: speed `fast` is not a number",
        ),
        (
            "time_s,speed_kmh\n0,0\n1,3\n",
            "bad.csv: line 1: unknown column `speed_kmh`",
        ),
        (
            "time_s,grade\n0,0\n1,0\n",
            "bad.csv: line 1: header has no speed_mps, speed_kph or speed_mph column",
        ),
        (
            "time_s,speed_mps\n0,0\n1,0\n",
            "bad.csv: cycle `bad`: the vehicle never moves",
        ),
        (
            "time_s,speed_kph\n0,0\n1,9000\n",
            "bad.csv: cycle `bad`: speed at sample 1 is 2500 m/s",
        ),
    ];
    for (text, expected) in cases {
        let err = cycle_error(text);
        assert!(
            err.starts_with(&format!("pevsize: {expected}")),
            "{err:?} should start with {expected:?}"
        );
    }
}

#[test]
fn a_10_hz_cycle_runs_with_the_shipped_vehicles() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "tenhz.csv",
        "time_s,speed_mps\n0,0\n0.1,0.5\n0.2,1.0\n0.3,1.2\n0.4,1.0\n0.5,0\n",
    );
    for file in ["hrv.toml", "bev.toml", "phev.toml"] {
        let car = crate::common::vehicle(file);
        let out = crate::common::pevsize(
            dir.path(),
            &["simulate", car.to_str().unwrap(), "--cycle", "tenhz.csv"],
        );
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn a_missing_cycle_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let err = pevsize_error(dir.path(), &["cycles", "nope.csv"]);
    assert!(err.starts_with("pevsize: nope.csv: No such file"), "{err}");
    let err = pevsize_error(dir.path(), &["cycles", "udds600"]);
    assert!(err.contains("unknown cycle `udds600`"), "{err}");
}

#[test]
fn a_user_cycle_file_in_mph_is_read() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "mine.csv",
        "# my test\ntime_s,speed_mph,grade\n0,0,0\n1,10,0.01\n2,0,0\n",
    );
    let out = crate::common::pevsize(dir.path(), &["cycles", "mine.csv", "--format", "json"]);
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    crate::common::assert_rel(
        "distance",
        json["mine"]["distance_km"].as_f64().unwrap(),
        0.0044704,
        1e-12,
    );
}

fn vehicle_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "car.toml", text);
    pevsize_error(dir.path(), &["wheels", "car.toml"])
}

#[test]
fn vehicle_file_errors_name_file_key_and_problem() {
    let cases = [
        (
            GLIDER.replace("1500.0", "-1500.0"),
            "car.toml: glider.mass_kg: must be a positive number, got -1500",
        ),
        (
            GLIDER.replace("0.009", "1.2"),
            "car.toml: glider.crr: must be at least 0 and below 1, got 1.2",
        ),
        (
            GLIDER.replace("0.75", "0.0"),
            "car.toml: glider.cda_m2: must be a positive number, got 0",
        ),
        (
            format!("{GLIDER}wheelbase_m = 2.6\n"),
            "car.toml: glider.wheelbase_m: unknown field `wheelbase_m`",
        ),
        (
            format!("{GLIDER}[simulation]\nscheme = \"forward\"\n"),
            "car.toml: simulation.scheme: unknown variant `forward`",
        ),
        (
            format!("{GLIDER}[simulation]\ndt_s = -1.0\n"),
            "car.toml: simulation.dt_s: must be a positive number, got -1",
        ),
        (
            format!("{GLIDER}[engines]\n"),
            "car.toml: engines: unknown field `engines`",
        ),
        (
            GLIDER.replace("wheel_radius_m = 0.348\n", ""),
            "car.toml: glider: missing field `wheel_radius_m`",
        ),
        (
            GLIDER.replace("= 0.009", "= \"low\""),
            "car.toml: glider.crr: invalid type: string \"low\", expected f64",
        ),
        (
            GLIDER.replace("crr = 0.009", "crr = = 0.009"),
            "car.toml: line 5, column 7:",
        ),
    ];
    for (text, expected) in cases {
        let err = vehicle_error(&text);
        assert!(
            err.starts_with(&format!("pevsize: {expected}")),
            "{err:?} should start with {expected:?}"
        );
    }
}

#[test]
fn extends_merges_key_by_key_and_rejects_cycles() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "base.toml", GLIDER);
    write(
        dir.path(),
        "heavy.toml",
        "extends = \"base.toml\"\n[glider]\nmass_kg = 1800.0\n",
    );
    let out = crate::common::pevsize(dir.path(), &["wheels", "heavy.toml", "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    write(dir.path(), "a.toml", "extends = \"b.toml\"\n");
    write(dir.path(), "b.toml", "extends = \"a.toml\"\n");
    let err = pevsize_error(dir.path(), &["wheels", "a.toml"]);
    assert!(
        err.contains("extends: files extend each other in a cycle"),
        "{err}"
    );
    write(dir.path(), "orphan.toml", "extends = \"missing.toml\"\n");
    let err = pevsize_error(dir.path(), &["wheels", "orphan.toml"]);
    assert!(
        err.starts_with("pevsize: orphan.toml: extends: cannot read base file"),
        "{err}"
    );
}

#[test]
fn simulating_a_glider_without_powertrain_is_a_clear_error() {
    let glider = crate::common::vehicle("glider.toml");
    let err = pevsize_error(
        &std::env::temp_dir(),
        &["simulate", glider.to_str().unwrap()],
    );
    assert!(
        err.contains("glider.toml: engine: the vehicle has no [engine] or [motor]"),
        "{err}"
    );
}

#[test]
fn a_table_the_powertrain_does_not_use_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let extending = |base: &str, tables: &str| {
        format!(
            "extends = {:?}\n{tables}",
            crate::common::vehicle(base).display().to_string()
        )
    };
    let cases = [
        (
            "stray.toml",
            extending(
                "hrv.toml",
                &format!(
                    "[battery]\ncell = {:?}\nseries = 105\nparallel = 2\n",
                    crate::common::vehicle("cells/a123_amp20.toml")
                        .display()
                        .to_string()
                ),
            ),
            "stray.toml: battery: a conventional powertrain does not use a [battery] table",
        ),
        (
            "missing.toml",
            extending("hrv.toml", "[powertrain]\nkind = \"parallel\"\n"),
            "missing.toml: motor: a parallel powertrain needs a [motor] table",
        ),
        (
            "electric.toml",
            extending("phev.toml", "[powertrain]\nkind = \"electric\"\n"),
            "engine: an electric powertrain does not use an [engine] table",
        ),
        (
            "checks.toml",
            extending(
                "bev.toml",
                "[requirements]\nchecks = [{ metric = \"mpg\", min = 30 }]\n",
            ),
            "requirements.checks[0].metric: unknown metric `mpg`",
        ),
    ];
    for (file, text, expected) in cases {
        write(dir.path(), file, &text);
        let err = pevsize_error(dir.path(), &["simulate", file]);
        assert!(err.contains(expected), "{err}");
    }
}

#[test]
fn a_file_without_a_powertrain_kind_is_read_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crate::common::vehicle("hrv.toml"))
        .unwrap()
        .replace("[powertrain]\nkind = \"conventional\"\n", "");
    write(dir.path(), "old.toml", &text);
    for args in [
        &["simulate", "old.toml", "--format", "json"][..],
        &["map", "old.toml", "--out", "map.csv"],
        &["sweep", "old.toml", "-o", "out"],
    ] {
        let out = crate::common::pevsize(dir.path(), args);
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(out.status.success(), "{args:?}: {stderr}");
        assert!(
            stderr.contains(
                "warning: old.toml: the file has no [powertrain] table: read as `kind = \"conventional\"`"
            ),
            "{args:?}: {stderr}"
        );
    }
}

/// Issue 9 #5, #8, #9, #14: physics inputs a car cannot have are errors
/// naming the key the user wrote (a one-line message, exit 2).
#[test]
fn implausible_physics_inputs_name_the_key_written() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "hrv.toml",
            "[transmission]\ngears = [0.8, 1.0, 3.0]\n",
            "transmission.gears[1]: gear ratios must decrease",
        ),
        (
            "hrv.toml",
            "[transmission]\nfinal_drive = 1e-300\n",
            "transmission.final_drive: must be at least 0.5, got 1e-300",
        ),
        (
            "hrv.toml",
            "[transmission]\ngears = [3.5, 2.0, 1.0, 1e-16]\n",
            "transmission.gears[3]: must be at least 0.1, got 1e-16",
        ),
        (
            "hrv.toml",
            "[engine.reference]\ndisplacement_l = 1e300\n",
            "engine.reference.displacement_l: 1e300 is beyond the plausible maximum of ",
        ),
        (
            "hrv.toml",
            "[glider]\nwheel_radius_m = 1e9\n",
            "glider.wheel_radius_m: 1000000000 is beyond the plausible maximum",
        ),
        (
            "hrv.toml",
            "[engine]\ndisplacement_l = 1e9\n",
            "engine.displacement_l: ",
        ),
        (
            "hrv.toml",
            "[engine]\np_loss_bar = [-1.0, 0.0926, 0.0049]\n",
            "engine.p_loss_bar: p_loss(c_m) must not be negative",
        ),
        (
            "bev.toml",
            "[motor]\np_loss_pa = [13.5, -2.1, 0.1, -1.0]\n",
            "motor.p_loss_pa: must not be negative",
        ),
        (
            "bev.toml",
            "[battery]\nparallel = 1000000000\n",
            "battery.parallel: must be at most 10000 cells",
        ),
        (
            "hrv.toml",
            "[requirements]\nrange_km = nan\n",
            "requirements.range_km: must be a finite number, got NaN",
        ),
        (
            "hrv.toml",
            "[requirements]\nchecks = [{ metric = \"mpg\", min = inf }]\n",
            "requirements.checks[0]: the bound must be a finite number",
        ),
        (
            "hrv.toml",
            "[requirements]\nchecks = [{ metric = \"mpg\", min = 1.0, max = 2.0 }]\n",
            "requirements.checks[0]: give exactly one of",
        ),
    ];
    for (base, overrides, expected) in cases {
        let text = format!(
            "extends = {:?}\n{overrides}",
            crate::common::vehicle(base).display().to_string()
        );
        write(dir.path(), "bad.toml", &text);
        let err = pevsize_error(dir.path(), &["simulate", "bad.toml"]);
        assert!(
            err.contains(&format!("bad.toml: {expected}")),
            "{overrides}: {err}"
        );
    }
}

#[test]
fn a_vehicle_from_text_cannot_name_a_relative_cell_file() {
    let text = std::fs::read_to_string(crate::common::vehicle("bev.toml")).unwrap();
    let err = text.parse::<pevsize::Vehicle>().unwrap_err().to_string();
    assert!(
        err.starts_with(
            "battery.cell: the relative cell path cells/a123_amp20.toml has no vehicle file"
        ),
        "{err}"
    );
}
