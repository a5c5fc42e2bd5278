//! docs/model.md §4 golden tables, both schemes, to their printed digits.

use crate::common::{assert_printed, pevsize_json};

const CYCLES: [&str; 4] = ["udds505", "hwfet", "us06_city", "us06_highway"];
const ROWS: [&str; 7] = [
    "propulsion_wh_per_km",
    "braking_wh_per_km",
    "net_wh_per_km",
    "avg_positive_power_kw",
    "peak_power_kw",
    "peak_tractive_force_kn",
    "idle_pct",
];

/// Rows in `ROWS` order; columns udds505, hwfet, us06_city, us06_highway, weighted.
const BACKWARD: [[&str; 5]; 7] = [
    [
        "122.72704",
        "93.94029",
        "262.21320",
        "148.61742",
        "150.45136",
    ],
    ["54.27789", "32.73606", "144.80377", "45.80429", "60.55337"],
    ["68.44915", "61.20423", "117.40943", "102.81313", "89.89799"],
    ["5.06617", "7.29708", "11.45661", "14.75056", "10.58652"],
    ["33.69692", "27.48996", "81.49530", "85.03878", "62.74769"],
    ["2.41109", "2.29808", "5.77313", "4.78378", "3.93592"],
    ["19.60396", "0.78329", "15.67797", "2.19178", "8.96036"],
];

const MIDPOINT: [[&str; 5]; 7] = [
    [
        "128.08271",
        "115.51238",
        "247.89053",
        "171.57546",
        "162.91910",
    ],
    ["47.72720", "10.82466", "152.98574", "21.54312", "46.25225"],
    [
        "80.35550",
        "104.68772",
        "94.90479",
        "150.03234",
        "116.66685",
    ],
    ["5.28725", "8.97276", "10.83083", "17.02919", "11.78948"],
    ["32.05653", "26.52825", "77.01630", "82.80467", "60.52417"],
    ["2.40313", "2.29394", "5.76750", "4.77441", "3.92811"],
    ["19.60396", "0.78329", "15.67797", "2.19178", "8.96036"],
];

const DISTANCE_KM: [&str; 4] = ["5.77920", "16.50655", "2.85212", "10.03547"];

/// accel 0-60 mph, accel 0-100 km/h, grade at 60 mph, grade at 100 km/h (kW).
const BACKWARD_POWERS: [&str; 4] = ["62.75610", "67.36918", "32.25897", "34.09264"];
const MIDPOINT_POWERS: [&str; 4] = ["55.02968", "59.07159", "32.25897", "34.09264"];

fn check(scheme: &str, golden: &[[&str; 5]; 7], powers: &[&str; 4]) {
    check_report(
        &pevsize_json(&["wheels", "--scheme", scheme, "--format", "json"]),
        scheme,
        golden,
        powers,
    );
}

fn check_report(
    report: &serde_json::Value,
    scheme: &str,
    golden: &[[&str; 5]; 7],
    powers: &[&str; 4],
) {
    assert_eq!(report["scheme"], scheme);
    for (r, row) in ROWS.iter().enumerate() {
        for (c, cycle) in CYCLES.iter().enumerate() {
            let value = report["cycles"][cycle][row].as_f64().unwrap();
            assert_printed(&format!("{scheme} {cycle} {row}"), value, golden[r][c]);
        }
        let weighted = report["weighted"][row].as_f64().unwrap();
        assert_printed(&format!("{scheme} weighted {row}"), weighted, golden[r][4]);
        let max = report["max"][row].as_f64().unwrap();
        let expected_max = golden[r][..4]
            .iter()
            .copied()
            .max_by(|a, b| a.parse::<f64>().unwrap().total_cmp(&b.parse().unwrap()))
            .unwrap();
        assert_printed(&format!("{scheme} max {row}"), max, expected_max);
    }
    for (cycle, km) in CYCLES.iter().zip(DISTANCE_KM) {
        assert_printed(
            cycle,
            report["cycles"][cycle]["distance_km"].as_f64().unwrap(),
            km,
        );
    }
    let p = &report["requirement_power_kw"];
    let names = [
        "accel_0_60_mph_11s",
        "accel_0_100_kph_11s",
        "grade_3_5pct_60mph_gvwr",
        "grade_3_5pct_100kph_gvwr",
    ];
    for (name, kw) in names.iter().zip(powers) {
        assert_printed(&format!("{scheme} {name}"), p[name].as_f64().unwrap(), kw);
    }
}

#[test]
fn backward_scheme_reproduces_the_model_md_table() {
    check("backward", &BACKWARD, &BACKWARD_POWERS);
}

#[test]
fn midpoint_scheme_reproduces_the_model_md_table() {
    check("midpoint", &MIDPOINT, &MIDPOINT_POWERS);
}

#[test]
fn the_shipped_glider_file_reproduces_the_model_md_table() {
    let path = crate::common::vehicle("glider.toml");
    let from_file = pevsize_json(&["wheels", path.to_str().unwrap(), "--format", "json"]);
    check_report(&from_file, "midpoint", &MIDPOINT, &MIDPOINT_POWERS);
}
