//! Measured maps (issue 12): map engines and motors in vehicle files, their
//! scaling, and the errors of bad maps.

use std::fs;
use std::path::Path;

use crate::common::{assert_rel, pevsize, pevsize_error, variant, vehicle};

/// The simulate report of a vehicle as JSON.
fn report(car: &pevsize::Vehicle) -> serde_json::Value {
    serde_json::to_value(pevsize::evaluate(car).unwrap()).unwrap()
}

const CYCLES: [&str; 4] = ["udds505", "hwfet", "us06_city", "us06_highway"];
const WOT: [&str; 5] = [
    "accel_0_60_mph_s",
    "accel_0_100_kph_s",
    "passing_50_70_mph_s",
    "top_speed_kph",
    "gradeability_60mph_pct",
];
const STUDY: &str = "[simulation]\nscheme = \"backward\"\nshift = \"lowest\"\nidle_fuel = false\n";

#[test]
fn the_shipped_r18a_map_is_the_willans_hrv_within_half_a_percent_in_both_settings() {
    for settings in ["", STUDY] {
        let (willans, map) = (
            report(&variant("hrv.toml", settings)),
            report(&variant("hrv_map.toml", settings)),
        );
        for cycle in CYCLES {
            let (w, m) = (&willans["cycles"][cycle], &map["cycles"][cycle]);
            let fuel = |r: &serde_json::Value| r["fuel_wh_per_km"].as_f64().unwrap();
            assert_rel(&format!("{settings}{cycle} fuel"), fuel(m), fuel(w), 0.005);
            assert_eq!(m["trace_miss_steps"], w["trace_miss_steps"], "{cycle}");
        }
        let weighted = |r: &serde_json::Value| r["weighted"]["fuel_wh_per_km"].as_f64().unwrap();
        assert_rel("weighted fuel", weighted(&map), weighted(&willans), 0.005);
        for name in WOT {
            let value = |r: &serde_json::Value| r["performance"][name].as_f64().unwrap();
            assert_rel(name, value(&map), value(&willans), 0.005);
        }
    }
}

#[test]
fn the_map_engine_scales_with_displacement_like_the_willans_family() {
    for tenths in (10..=24).step_by(2) {
        let overrides = format!("[engine]\ndisplacement_l = {:.1}\n", tenths as f64 / 10.0);
        let (willans, map) = (
            report(&variant("hrv.toml", &overrides)),
            report(&variant("hrv_map.toml", &overrides)),
        );
        for (table, name) in [
            ("weighted", "fuel_wh_per_km"),
            ("performance", "accel_0_60_mph_s"),
            ("performance", "top_speed_kph"),
            ("mass_kg", "test"),
        ] {
            let value = |r: &serde_json::Value| r[table][name].as_f64().unwrap();
            assert_rel(
                &format!("{overrides}{name}"),
                value(&map),
                value(&willans),
                0.01,
            );
        }
    }
}

/// Writes `text` to `dir/name`.
fn write(dir: &Path, name: &str, text: &str) {
    fs::write(dir.join(name), text).unwrap();
}

/// Samples the motor of a shipped vehicle into `dir`/img.csv and img_env.csv.
pub fn sample_motor(dir: &Path) {
    let bev = vehicle("bev_6to1.toml");
    let out = pevsize(
        dir,
        &[
            "map",
            bev.to_str().unwrap(),
            "--grid",
            "--speed-step-rpm",
            "100",
            "--torque-step-nm",
            "5",
            "--full-load",
            "img_env.csv",
            "--out",
            "img.csv",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A `[motor]` table of the map machine [`sample_motor`] writes.
pub const MAP_MOTOR: &str = "[motor]\nmodel = \"map\"\nefficiency_map = \"img.csv\"\n\
                         max_torque = \"img_env.csv\"\nspecific_power_w_per_kg = 1400.0\n";

#[test]
fn a_map_motor_sampled_from_the_img_drives_the_bev_and_the_phev_like_it() {
    let dir = tempfile::tempdir().unwrap();
    sample_motor(dir.path());
    for (base, rows) in [
        ("bev_6to1.toml", ["electricity_dc_wh_per_km", "range_km"]),
        ("phev.toml", ["uf_total_wh_per_km", "cs_fuel_wh_per_km"]),
    ] {
        let text = format!(
            "extends = {:?}\n{MAP_MOTOR}",
            vehicle(base).to_str().unwrap()
        );
        write(dir.path(), "car.toml", &text);
        let map = report(&pevsize::Vehicle::from_file(&dir.path().join("car.toml")).unwrap());
        let willans = report(&pevsize::Vehicle::from_file(&vehicle(base)).unwrap());
        for name in rows {
            let value = |r: &serde_json::Value| r["weighted"][name].as_f64().unwrap();
            assert_rel(
                &format!("{base} {name}"),
                value(&map),
                value(&willans),
                0.002,
            );
        }
        let accel = |r: &serde_json::Value| r["performance"]["accel_0_60_mph_s"].as_f64().unwrap();
        assert_rel(&format!("{base} 0-60"), accel(&map), accel(&willans), 0.002);
    }
}

/// Writes `dir/phev_map.toml`: the shipped PHEV with its engine as the
/// shipped R18A fuel map scaled to the PHEV's 1.595 L, plus `extra` TOML;
/// returns its path.
pub fn map_engine_phev(dir: &Path, extra: &str) -> std::path::PathBuf {
    let maps = vehicle("maps");
    let text = format!(
        "extends = {:?}\n[engine]\nmodel = \"map\"\nfuel_map = {:?}\nfull_load = {:?}\n\
         displacement_l = 1.595\nidle_rpm = 750.0\n[engine.reference]\ndisplacement_l = 1.799\n\
         stroke_mm = 87.3\nredline_rpm = 6700.0\nmass_kg = 101.0\n{extra}",
        vehicle("phev.toml").to_str().unwrap(),
        maps.join("r18a_fuel.csv").to_str().unwrap(),
        maps.join("r18a_full_load.csv").to_str().unwrap(),
    );
    let path = dir.join("phev_map.toml");
    fs::write(&path, text).unwrap();
    path
}

/// The hybrid controllers work unchanged on a map engine (ECMS searches
/// without the Willans line): the PHEV with its engine as the R18A map
/// gives the Willans PHEV's figures, under ECMS and the thermostat.
#[test]
fn a_phev_with_a_map_engine_is_the_willans_phev_under_both_strategies() {
    let dir = tempfile::tempdir().unwrap();
    for strategy in ["ecms", "thermostat"] {
        let control = format!("[hybrid]\nstrategy = \"{strategy}\"\n");
        let map =
            report(&pevsize::Vehicle::from_file(&map_engine_phev(dir.path(), &control)).unwrap());
        let willans = report(&variant("phev.toml", &control));
        for name in [
            "uf_total_wh_per_km",
            "uf_fuel_wh_per_km",
            "cs_fuel_wh_per_km",
        ] {
            let value = |r: &serde_json::Value| r["weighted"][name].as_f64().unwrap();
            assert_rel(
                &format!("{strategy} {name}"),
                value(&map),
                value(&willans),
                0.002,
            );
        }
    }
}

/// A car extending hrv_map.toml with `engine` overrides, in `dir`.
fn map_car(dir: &Path, engine: &str) {
    let text = format!(
        "extends = {:?}\n[engine]\n{engine}",
        vehicle("hrv_map.toml").to_str().unwrap()
    );
    write(dir, "car.toml", &text);
}

const GRID: &str = "speed_rpm,torque_nm,fuel_g_per_s\n\
                    1000,0,0.2\n1000,100,1.6\n\
                    4000,0,0.9\n4000,100,5.5\n";

#[test]
fn bad_fuel_maps_are_one_line_errors_naming_the_file_and_the_line_or_key() {
    let cases: [(&str, &str); 7] = [
        (
            "speed_rpm,torque_nm,fuel_g_per_s\n1000,0,0.2\n1000,100,1.6\n4000,0,0.9\n",
            "map.csv: grid: no row for 4000 rpm, 100 N·m: a map must be a rectangular grid",
        ),
        (
            &format!("{GRID}1000,100,1.7\n"),
            "map.csv: line 6: a second row for 1000 rpm, 100 N·m (the first is on line 3)",
        ),
        (
            &GRID.replace("1.6", "-1.6"),
            "map.csv: line 3: fuel_g_per_s must be zero or positive, got -1.6",
        ),
        (
            &GRID.replace("fuel_g_per_s", "bsfc_g_per_kwh"),
            "map.csv: line 2: bsfc_g_per_kwh needs a positive speed and torque",
        ),
        (
            &GRID.replace("0.9", "lots"),
            "map.csv: line 4: fuel_g_per_s `lots` is not a finite number",
        ),
        (
            &GRID.replace("fuel_g_per_s", "fuel_kg_per_h"),
            "map.csv: line 1: the header needs exactly one of `fuel_g_per_s` or `bsfc_g_per_kwh`",
        ),
        (
            "speed_rpm,torque_nm,fuel_g_per_s\n1000,0,0.2,9\n",
            "map.csv: line 2: has 4 fields, the header has 3",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    map_car(dir.path(), "fuel_map = \"map.csv\"\n");
    for (map, expected) in cases {
        write(dir.path(), "map.csv", map);
        let err = pevsize_error(dir.path(), &["simulate", "car.toml"]);
        assert!(err.starts_with("pevsize: car.toml: "), "{err}");
        assert!(
            err.contains(expected),
            "{err:?}\nshould contain\n{expected:?}"
        );
    }
}

#[test]
fn axes_curves_and_models_that_do_not_fit_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let inline = "fuel_map = { speed_rpm = [1000.0, 900.0], torque_nm = [0.0, 100.0], \
                  fuel_g_per_s = [[0.2, 1.6], [0.9, 5.5]] }\n";
    let short_row = "fuel_map = { speed_rpm = [1000.0, 4000.0], torque_nm = [0.0, 100.0], \
                     fuel_g_per_s = [[0.2, 1.6], [0.9]] }\n";
    let both = "fuel_map = { speed_rpm = [1000.0, 4000.0], torque_nm = [0.0, 100.0], \
                fuel_g_per_s = [[0.2, 1.6], [0.9, 5.5]], efficiency = [[0.1, 0.1], [0.1, 0.1]] }\n";
    write(
        dir.path(),
        "high.csv",
        "speed_rpm,max_torque_nm\n500,100\n3000,400\n6700,120\n",
    );
    write(
        dir.path(),
        "back.csv",
        "speed_rpm,max_torque_nm\n500,100\n3000,140\n2000,120\n",
    );
    let cases = [
        (
            inline,
            "car.toml: engine.fuel_map.speed_rpm: values must increase strictly: 900 follows 1000",
        ),
        (
            short_row,
            "car.toml: engine.fuel_map.fuel_g_per_s: row 2 has 1 values, the torque axis has 2",
        ),
        (
            both,
            "car.toml: engine.fuel_map: give exactly one value column: `fuel_g_per_s` or `bsfc_g_per_kwh`",
        ),
        (
            "full_load = \"high.csv\"\n",
            "car.toml: engine.full_load: 400 N·m at 3000 rpm is outside the fuel map's torques 0..180 N·m",
        ),
        (
            "full_load = \"back.csv\"\n",
            "back.csv: line 4: speed_rpm 2000 does not come after 3000",
        ),
        (
            "idle_rpm = 450.0\n",
            "car.toml: engine.idle_rpm: idle 450 rpm is below the map's lowest speed 500 rpm",
        ),
        (
            "pma_max_bar = 32.8\n",
            "car.toml: engine.pma_max_bar: is a key of `model = \"willans\"`; this [engine] is `model = \"map\"`",
        ),
        (
            "displacement_l = 0.5\n",
            "car.toml: engine.idle_rpm: idle 750 rpm (at the reference engine's 489.4 rpm) is below",
        ),
    ];
    for (engine, expected) in cases {
        map_car(dir.path(), engine);
        let err = pevsize_error(dir.path(), &["simulate", "car.toml"]);
        assert!(
            err.contains(expected),
            "{err:?}\nshould contain\n{expected:?}"
        );
    }
}

#[test]
fn bad_motor_maps_are_named() {
    let dir = tempfile::tempdir().unwrap();
    sample_motor(dir.path());
    let text = format!(
        "extends = {:?}\n{MAP_MOTOR}",
        vehicle("bev_6to1.toml").to_str().unwrap()
    );
    write(dir.path(), "car.toml", &text);
    write(
        dir.path(),
        "img_env.csv",
        "speed_rpm,max_torque_nm\n100,337\n7000,100\n",
    );
    let err = pevsize_error(dir.path(), &["simulate", "car.toml"]);
    assert!(
        err.contains("motor.max_torque: must start at 0 rpm"),
        "{err}"
    );
    write(
        dir.path(),
        "img_env.csv",
        "speed_rpm,max_torque_nm\n0,400\n7000,100\n",
    );
    let err = pevsize_error(dir.path(), &["simulate", "car.toml"]);
    assert!(
        err.contains("motor.max_torque: ±400 N·m at 0 rpm is outside"),
        "{err}"
    );
    write(
        dir.path(),
        "img.csv",
        "speed_rpm,torque_nm,efficiency\n0,-10,0.9\n0,10,0.9\n7000,-10,0.9\n7000,10,1.2\n",
    );
    let err = pevsize_error(dir.path(), &["simulate", "car.toml"]);
    assert!(
        err.contains("img.csv: line 5: efficiency must lie in (0, 1], got 1.2"),
        "{err}"
    );
}

#[test]
fn a_map_sweep_reads_its_files_once_and_hashes_their_contents() {
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps");
    fs::create_dir(&maps).unwrap();
    for file in ["r18a_fuel.csv", "r18a_full_load.csv"] {
        fs::copy(vehicle("maps").join(file), maps.join(file)).unwrap();
    }
    let text = fs::read_to_string(vehicle("hrv_map.toml"))
        .unwrap()
        .replace("extends = \"hrv.toml\"", &format!("extends = {:?}", vehicle("hrv.toml").to_str().unwrap()))
        .replace(
            "[engine]\n",
            "[sweep]\naxes = [{ path = \"engine.displacement_l\", values = [1.2, 1.8] }]\n[engine]\n",
        );
    write(dir.path(), "car.toml", &text);
    let run = |out: &str| {
        let result = pevsize(dir.path(), &["sweep", "car.toml", "-o", out]);
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        let summary: serde_json::Value = serde_json::from_str(
            &fs::read_to_string(dir.path().join(out).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["designs_evaluated"], 2);
        summary["grid_hash"].as_str().unwrap().to_string()
    };
    let first = run("a");
    let edited = fs::read_to_string(maps.join("r18a_fuel.csv"))
        .unwrap()
        .replacen(",0.0575", ",0.0576", 1);
    fs::write(maps.join("r18a_fuel.csv"), edited).unwrap();
    assert_ne!(run("b"), first, "the hash covers the map's contents");
}
