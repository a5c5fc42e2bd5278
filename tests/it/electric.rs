//! The battery-electric vehicle (docs/model.md §11–§13, §18): golden values, SOC
//! window, limits and bad inputs.

use std::fs;

use pevsize::sim::trace::TraceRow;
use pevsize::sim::PreparedCycle;
use pevsize::{DriveCycle, Scheme, Vehicle};
use proptest::prelude::*;

use crate::common::{
    assert_performance_printed, assert_printed, assert_rel, pevsize_error, pevsize_json, vehicle,
};

const CYCLES: [&str; 4] = ["udds505", "hwfet", "us06_city", "us06_highway"];

/// Compares with docs/model.md §18 to its printed digits.
fn check_bev_6to1(report: &serde_json::Value) {
    let golden: [(&str, [&str; 5]); 3] = [
        (
            "electricity_dc_wh_per_km",
            ["171.538", "163.208", "233.114", "215.011", "198.722"],
        ),
        (
            "electricity_ac_wh_per_km",
            ["190.598", "181.342", "259.015", "238.901", "220.802"],
        ),
        (
            "range_km",
            ["234.037", "246.267", "171.830", "185.971", "201.577"],
        ),
    ];
    assert_printed(
        "test mass",
        report["mass_kg"]["test"].as_f64().unwrap(),
        "2046.59",
    );
    for (row, values) in golden {
        for (cycle, expected) in CYCLES.iter().zip(values) {
            assert_printed(
                &format!("{cycle} {row}"),
                report["cycles"][cycle][row].as_f64().unwrap(),
                expected,
            );
        }
        assert_printed(
            &format!("weighted {row}"),
            report["weighted"][row].as_f64().unwrap(),
            values[4],
        );
    }
    for (cycle, misses) in CYCLES.iter().zip([0, 0, 9, 9]) {
        assert_eq!(
            report["cycles"][cycle]["trace_miss_steps"], misses,
            "{cycle}"
        );
        assert_eq!(report["cycles"][cycle]["drivable"], true, "{cycle}");
        assert_eq!(report["cycles"][cycle]["soc_start"], 0.95, "{cycle}");
    }
    let perf = [
        ("accel_0_60_mph_s", "13.7867"),
        ("accel_0_100_kph_s", "14.7232"),
        ("passing_50_70_mph_s", "8.63058"),
        ("top_speed_kph", "153.058"),
        ("gradeability_60mph_pct", "10.7584"),
    ];
    assert_performance_printed(report, &perf);
}

#[test]
fn bev_with_a_6_to_1_reduction_reproduces_model_md_18() {
    let shipped = vehicle("bev_6to1.toml");
    check_bev_6to1(&pevsize_json(&[
        "simulate",
        shipped.to_str().unwrap(),
        "--format",
        "json",
    ]));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("six.toml");
    let base = vehicle("bev.toml");
    fs::write(
        &path,
        format!(
            "extends = {:?}\n[transmission]\nratio = 6.0\n",
            base.to_str().unwrap()
        ),
    )
    .unwrap();
    check_bev_6to1(&pevsize_json(&[
        "simulate",
        path.to_str().unwrap(),
        "--format",
        "json",
    ]));
}

#[test]
fn the_study_9_to_1_bev_cannot_drive_us06() {
    let report = pevsize_json(&[
        "simulate",
        vehicle("bev.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_rel(
        "top speed",
        report["performance"]["top_speed_kph"].as_f64().unwrap(),
        102.039,
        0.005,
    );
    let expected = [
        (0, 0, true),
        (0, 0, true),
        (14, 11, false),
        (200, 197, false),
    ];
    for (cycle, (misses, over_speed, drivable)) in CYCLES.iter().zip(expected) {
        let c = &report["cycles"][cycle];
        assert_eq!(c["trace_miss_steps"], misses, "{cycle} misses");
        assert_eq!(
            c["over_speed_steps"], over_speed,
            "{cycle} above the motor's speed limit"
        );
        assert_eq!(c["drivable"], drivable, "{cycle} drivable");
    }
}

#[test]
fn the_motor_map_peak_efficiency_matches_model_md_12() {
    let out = crate::common::pevsize(
        &std::env::temp_dir(),
        &["map", vehicle("bev.toml").to_str().unwrap()],
    );
    assert!(out.status.success());
    let mut reader = csv::Reader::from_reader(out.stdout.as_slice());
    let eff = reader
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "efficiency")
        .unwrap();
    let best = reader
        .records()
        .map(|r| r.unwrap()[eff].parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!((best - 0.899).abs() < 0.001, "{best}");
}

fn variant(text: &str) -> Vehicle {
    crate::common::variant("bev_6to1.toml", text)
}

fn trace_of(car: &Vehicle, cycle: &DriveCycle) -> Vec<TraceRow> {
    let prepared = PreparedCycle::new(cycle, 0.0, Scheme::Midpoint, None).unwrap();
    let mut rows = Vec::new();
    pevsize::sim::trace::trace(car, &prepared, |r| rows.push(r)).unwrap();
    rows
}

#[test]
fn a_pack_too_small_for_the_demand_reports_limited_steps_not_nan() {
    let car = variant("[battery]\nseries = 15\nparallel = 1\nmodules = 1\n");
    let report = pevsize::evaluate(&car).unwrap();
    let us06 = &report.cycles[3].1;
    let electric = us06.electric.as_ref().unwrap();
    assert!(electric.battery_limited_steps > 0, "{electric:?}");
    // The limited steps include braking the pack cannot take back, which
    // misses nothing; the drive it cannot feed misses the trace.
    assert!(us06.trace_miss_steps > 0, "{us06:?}");
    assert!(us06.trace_miss_energy_wh > 0.0 && us06.trace_miss_energy_wh.is_finite());
    assert!(electric.electricity_dc_wh_per_km.is_finite() && us06.range_km.is_finite());
    let json = serde_json::to_string(&report).unwrap();
    assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
}

/// Random cycles with hills, so that regeneration and deep discharge happen.
fn hilly_cycle() -> impl Strategy<Value = DriveCycle> {
    prop::collection::vec((0.0f64..30.0, -0.12f64..0.12), 2..200).prop_map(|points| {
        let mut speed: Vec<f64> = points.iter().map(|p| p.0).collect();
        speed[0] = 0.0;
        let grade = points.iter().map(|p| p.1).collect();
        let time = (0..points.len()).map(|i| i as f64).collect();
        DriveCycle::new("hills", time, speed, Some(grade)).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn soc_never_leaves_its_window(cycle in hilly_cycle(), parallel in 1u32..3) {
        let car = variant(&format!("[battery]\nseries = 30\nmodules = 2\nparallel = {parallel}\nsoc_min = 0.80\n"));
        for row in trace_of(&car, &cycle) {
            let soc = row.soc.unwrap();
            prop_assert!((0.80 - 1e-12..=0.95 + 1e-12).contains(&soc), "soc {soc} at {}", row.time_s);
            prop_assert!(row.battery_power_kw.unwrap().is_finite());
        }
    }

    #[test]
    fn regeneration_never_exceeds_the_braking_demand(cycle in hilly_cycle(), share in 0.0f64..=1.0) {
        let car = variant(&format!("[electrical]\nregen_share = {share}\n"));
        for row in trace_of(&car, &cycle) {
            let motor_w = row.motor_torque_nm.unwrap() * row.motor_speed_rpm.unwrap() * std::f64::consts::PI / 30.0;
            if row.kind == "braking" {
                let braking_kw = (-row.wheel_power_kw).max(0.0);
                let regen_at_wheel_kw = (-motor_w).max(0.0) / 0.98 / 1000.0;
                prop_assert!(regen_at_wheel_kw <= share * braking_kw + 1e-9, "{row:?}");
                prop_assert!(row.friction_brake_kw.unwrap() >= -1e-12);
                prop_assert!((regen_at_wheel_kw + row.friction_brake_kw.unwrap() - braking_kw).abs() < 1e-6, "{row:?}");
            }
        }
    }
}

fn bev_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let base = vehicle("bev.toml");
    fs::write(
        dir.path().join("bad.toml"),
        format!("extends = {:?}\n{text}", base.to_str().unwrap()),
    )
    .unwrap();
    pevsize_error(dir.path(), &["simulate", "bad.toml"])
}

const CELL: &str = "[battery.cell]\ncapacity_ah = 19.0\nnominal_voltage_v = 3.3\nmass_kg = 0.496\nmax_current_a = 200.0\n\
ocv_v = [3.2, 3.4, 3.6]\nr_charge_mohm = [2.0, 2.0, 2.0]\nr_discharge_mohm = [2.0, 2.0, 2.0]\n";

#[test]
fn bad_battery_and_motor_inputs_name_file_key_and_problem() {
    let inline_cell = |extra: &str| format!("{CELL}{extra}");
    let cases = [
        (
            "[battery]\nseries = 0\n".to_string(),
            "bad.toml: battery.series: must be at least 1 cell",
        ),
        (
            "[battery]\nparallel = 0\n".to_string(),
            "bad.toml: battery.parallel: must be at least 1 cell",
        ),
        (
            inline_cell("soc = [0.1, 0.6, 0.5]\nmin_voltage_v = 2.5\nmax_voltage_v = 3.6\n"),
            "bad.toml: battery.cell.soc: values must increase strictly",
        ),
        (
            inline_cell("soc = [0.1, 0.5, 0.9]\nmin_voltage_v = 3.6\nmax_voltage_v = 3.6\n"),
            "bad.toml: battery.cell.min_voltage_v:",
        ),
        (
            "[battery]\nsoc_min = 0.95\n".to_string(),
            "bad.toml: battery.soc_max: must be above soc_min (0.95)",
        ),
        ("[motor]\ne = [-0.2]\n".to_string(), "bad.toml: motor.e:"),
        (
            "[motor]\npeak_power_w = -5.0\n".to_string(),
            "bad.toml: motor.peak_power_w:",
        ),
        (
            "[battery]\ncell = \"nowhere.toml\"\n".to_string(),
            "bad.toml: battery.cell:",
        ),
        (
            "[electrical]\ncharger_efficiency = 1.5\n".to_string(),
            "bad.toml: electrical.charger_efficiency: must be in (0, 1]",
        ),
    ];
    for (text, expected) in cases {
        let err = bev_error(&text);
        assert!(
            err.starts_with(&format!("pevsize: {expected}")),
            "{err:?} should start with {expected:?}"
        );
    }
}

#[test]
fn requirements_fail_on_cycles_the_car_cannot_follow_and_say_which() {
    // Issue 9 #4: the 9:1 BEV cannot drive US06 (its motor's 7000 rpm), so
    // its weighted consumption must not pass a requirement.
    let report = pevsize_json(&[
        "simulate",
        vehicle("bev.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    let energy = &report["requirements"]["energy_wh_per_km"];
    assert!(energy["value"].as_f64().unwrap() < energy["target"].as_f64().unwrap());
    assert_eq!(energy["pass"], false, "{energy}");
    assert_eq!(
        energy["not_followed"],
        serde_json::json!(["us06_city", "us06_highway"])
    );
    assert_eq!(report["cycles"]["us06_highway"]["drivable"], false);
    let grade = &report["requirements"]["sustained_grade_pct"];
    assert_eq!(
        grade["pass"], true,
        "performance does not depend on cycles: {grade}"
    );
    assert!(grade.get("not_followed").is_none());
}
