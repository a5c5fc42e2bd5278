//! Standard test procedures (issue 13): the WLTC 3b and NEDC cycles against
//! their sources' figures, the EPA combined weighting by hand, WLTP and
//! NEDC phases adding up to the whole cycle, BEV range and MPGe under the
//! EPA procedure, sweeps under a preset, and the EcoCAR default unchanged.

use serde_json::Value;

use crate::common::{
    assert_rel, pevsize, pevsize_error, pevsize_json, read, run_ok, summary, sweep_file, variant,
    vehicle,
};

/// `pevsize simulate VEHICLE --format json` with `extra` arguments.
fn simulate(file: &str, extra: &[&str]) -> Value {
    let path = vehicle(file);
    let mut args = vec!["simulate", path.to_str().unwrap(), "--format", "json"];
    args.extend_from_slice(extra);
    pevsize_json(&args)
}

fn number(value: &Value, what: &str) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {value}"))
}

#[test]
fn the_cycles_command_gives_the_wltc_and_nedc_figures_of_their_sources() {
    let json = pevsize_json(&["cycles", "wltc3b", "nedc", "--format", "json"]);
    // (cycle, samples, duration s, distance km to 3 decimals, max km/h)
    for (cycle, samples, duration_s, distance_km, max_kph) in [
        ("wltc3b", 1801, 1800.0, 23.266, 131.3),
        ("nedc", 1180, 1179.0, 11.013, 120.0),
    ] {
        let row = &json[cycle];
        assert_eq!(row["samples"], samples, "{cycle}");
        assert_eq!(
            number(&row["duration_s"], "duration"),
            duration_s,
            "{cycle}"
        );
        let km = number(&row["distance_km"], "distance");
        assert!((km - distance_km).abs() < 5e-4, "{cycle}: {km} km");
        assert_rel(cycle, number(&row["max_speed_kph"], "max"), max_kph, 1e-12);
    }
}

#[test]
fn the_cycles_table_lists_the_new_cycles() {
    let out = pevsize(&std::env::temp_dir(), &["cycles"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let row = |name: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} row in\n{text}"))
            .split_whitespace()
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(row("wltc3b")[1..5], ["1801", "1800", "23.2663", "131.30"]);
    assert_eq!(row("nedc")[1..5], ["1180", "1179", "11.0132", "120.00"]);
    assert_eq!(row("ftp75")[1..3], ["1876", "1875"]);
    for sub in ["wltc3b_low", "wltc3b_extra_high", "nedc_ece", "nedc_eudc"] {
        row(sub);
    }
}

#[test]
fn epa_combined_prints_city_highway_and_combined() {
    let path = vehicle("hrv.toml");
    let args = [
        "simulate",
        path.to_str().unwrap(),
        "--procedure",
        "epa_combined",
    ];
    let out = pevsize(&std::env::temp_dir(), &args);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let header = text
        .lines()
        .find(|l| l.contains("epa_combined label"))
        .unwrap_or_else(|| panic!("no label table in\n{text}"));
    let columns: Vec<&str> = header.split_whitespace().skip(2).collect();
    assert_eq!(columns, ["city", "highway", "combined"]);
    assert!(
        text.lines().any(|l| l.starts_with(" mpg_unadjusted ")),
        "{text}"
    );
}

#[test]
fn epa_combined_is_the_55_45_weighting_computed_by_hand() {
    let report = simulate("hrv.toml", &["--procedure", "epa_combined"]);
    let cycle = |name: &str, key: &str| number(&report["cycles"][name][key], key);
    // mpg by hand from the fuel volume and the distance of each cycle.
    let mpg = |name: &str| {
        let miles = cycle(name, "distance_km") / 1.609344;
        miles / (cycle(name, "fuel_l") / 3.785411784)
    };
    let (city, highway) = (mpg("udds"), mpg("hwfet"));
    let combined = 1.0 / (0.55 / city + 0.45 / highway);
    let label = &report["label"]["columns"];
    let stated = |column: &str| number(&label[column]["mpg_unadjusted"], column);
    assert_rel("city", stated("city"), city, 1e-12);
    assert_rel("highway", stated("highway"), highway, 1e-12);
    assert_rel("combined", stated("combined"), combined, 1e-12);
    assert_rel(
        "weighted mpg",
        number(&report["weighted"]["mpg"], "mpg"),
        combined,
        1e-12,
    );
    let fuel = |name: &str| cycle(name, "fuel_wh_per_km");
    assert_rel(
        "weighted fuel",
        number(&report["weighted"]["fuel_wh_per_km"], "fuel"),
        0.55 * fuel("udds") + 0.45 * fuel("hwfet"),
        1e-12,
    );
    assert!(combined > city && combined < highway);
}

#[test]
fn the_file_key_selects_a_preset_as_the_option_does() {
    let car = variant("hrv.toml", "[procedure]\npreset = \"epa_combined\"\n");
    let report = pevsize::evaluate(&car).unwrap();
    let from_file = serde_json::to_value(&report).unwrap();
    let from_option = simulate("hrv.toml", &["--procedure", "epa_combined"]);
    assert_eq!(from_file["label"], from_option["label"]);
    assert_eq!(from_file["label"]["procedure"], "epa_combined");
    let caps = pevsize::metrics::Capabilities::of(car.powertrain.as_ref().unwrap());
    let metric = pevsize::metrics::resolve("mpg_unadjusted_combined", caps, &car.procedure);
    assert_eq!(
        metric.unwrap().value(&report),
        from_option["label"]["columns"]["combined"]["mpg_unadjusted"].as_f64()
    );
}

/// Asserts that the phases of `report`'s label add up, distance-weighted,
/// to its `combined` column for each of `figures`.
#[track_caller]
fn assert_phases_add_up(report: &Value, phases: &[&str], figures: &[&str]) {
    let columns = &report["label"]["columns"];
    let distance = |c: &str| number(&columns[c]["distance_km"], c);
    let total_km: f64 = phases.iter().map(|p| distance(p)).sum();
    assert_rel("distance", total_km, distance("combined"), 1e-12);
    for figure in figures {
        let weighted: f64 = phases
            .iter()
            .map(|p| distance(p) * number(&columns[p][figure], figure))
            .sum::<f64>()
            / total_km;
        let whole = number(&columns["combined"][figure], figure);
        assert_rel(figure, weighted, whole, 1e-12);
    }
}

const WLTC_PHASES: [&str; 4] = ["low", "medium", "high", "extra_high"];

#[test]
fn wltp_phases_of_the_hrv_add_up_to_the_whole_cycle() {
    let report = simulate("hrv.toml", &["--procedure", "wltp"]);
    assert_phases_add_up(&report, &WLTC_PHASES, &["fuel_l_per_100km", "co2_g_per_km"]);
    let whole = &report["cycles"]["wltc3b"];
    let combined = &report["label"]["columns"]["combined"];
    assert_rel(
        "combined is the whole cycle",
        number(&combined["fuel_l_per_100km"], "fuel"),
        number(&whole["fuel_l_per_100km"], "fuel"),
        1e-12,
    );
    // Tailpipe CO2 from the fuel's carbon: E10 at 3038.4 g/kg.
    let kg_per_km = number(&whole["fuel_kg"], "fuel") / number(&whole["distance_km"], "km");
    assert_rel(
        "co2",
        number(&combined["co2_g_per_km"], "co2"),
        kg_per_km * 3038.4,
        1e-12,
    );
    let phases = whole["phases"].as_object().unwrap();
    let names: Vec<&String> = phases.keys().collect();
    assert_eq!(names, WLTC_PHASES);
}

#[test]
fn wltp_phases_of_the_bevs_add_up_to_the_whole_cycle() {
    for file in ["bev.toml", "bev_6to1.toml"] {
        let report = simulate(file, &["--procedure", "wltp"]);
        assert_phases_add_up(&report, &WLTC_PHASES, &["electricity_ac_kwh_per_100km"]);
        let whole = &report["cycles"]["wltc3b"];
        assert_rel(
            file,
            number(
                &report["label"]["columns"]["combined"]["electricity_ac_kwh_per_100km"],
                "kWh",
            ),
            number(&whole["electricity_ac_wh_per_km"], "Wh") / 10.0,
            1e-12,
        );
    }
}

#[test]
fn a_label_says_whether_its_cycle_was_followed() {
    // The study BEV tops out at 102 km/h: it cannot follow the WLTC's
    // extra-high phase (131 km/h), so no column of its WLTC label is the
    // label's; the 6:1 variant follows the whole cycle.
    for (file, followed) in [("bev.toml", false), ("bev_6to1.toml", true)] {
        let report = simulate(file, &["--procedure", "wltp"]);
        let columns = report["label"]["columns"].as_object().unwrap();
        assert_eq!(columns.len(), WLTC_PHASES.len() + 1, "{file}");
        for (name, figures) in columns {
            assert_eq!(figures["drivable"], Value::Bool(followed), "{file} {name}");
        }
    }
    let out = pevsize(
        &std::env::temp_dir(),
        &[
            "simulate",
            vehicle("bev.toml").to_str().unwrap(),
            "--procedure",
            "wltp",
        ],
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let label = text.split("wltp label").nth(1).expect("a label table");
    let row = label
        .lines()
        .find(|l| l.trim_start().starts_with("drivable"));
    assert_eq!(row.map(|r| r.matches("NO").count()), Some(5), "{label}");
}

#[test]
fn nedc_splits_into_ece_and_eudc() {
    let report = simulate("hrv.toml", &["--procedure", "nedc"]);
    assert_phases_add_up(
        &report,
        &["ece", "eudc"],
        &["fuel_l_per_100km", "co2_g_per_km"],
    );
    let columns = &report["label"]["columns"];
    let fuel = |c: &str| number(&columns[c]["fuel_l_per_100km"], c);
    assert!(
        fuel("ece") > fuel("eudc"),
        "urban driving costs more per km"
    );
}

#[test]
fn a_bev_under_epa_combined_repeats_each_cycle_for_its_range_and_states_mpge() {
    let report = simulate("bev_6to1.toml", &["--procedure", "epa_combined"]);
    let range = |cycle: &str| number(&report["cycles"][cycle]["range_km"], cycle);
    for cycle in ["udds", "hwfet"] {
        let alone = simulate("bev_6to1.toml", &["--cycle", cycle]);
        let own = number(&alone["cycles"][cycle]["range_km"], cycle);
        assert_eq!(range(cycle), own, "{cycle}: the range test repeats it");
    }
    assert_rel(
        "combined range",
        number(&report["weighted"]["range_km"], "range"),
        1.0 / (0.55 / range("udds") + 0.45 / range("hwfet")),
        1e-12,
    );
    let columns = &report["label"]["columns"];
    for (column, cycle) in [("city", "udds"), ("highway", "hwfet")] {
        let ac_wh_per_km = number(&report["cycles"][cycle]["electricity_ac_wh_per_km"], cycle);
        let by_hand = 33_705.0 / (ac_wh_per_km * 1.609344);
        assert_rel(
            column,
            number(&columns[column]["mpge_unadjusted"], column),
            by_hand,
            1e-12,
        );
    }
}

#[test]
fn a_phev_under_epa_combined_states_mpge_and_cs_mpg() {
    let report = simulate("phev.toml", &["--procedure", "epa_combined"]);
    let combined = &report["label"]["columns"]["combined"];
    assert_rel(
        "cs mpg",
        number(&combined["cs_mpg_unadjusted"], "cs mpg"),
        number(&report["weighted"]["cs_mpg"], "cs mpg"),
        1e-12,
    );
    let mpge = number(&combined["mpge_unadjusted"], "mpge");
    assert!(
        mpge > number(&combined["cs_mpg_unadjusted"], "cs"),
        "{mpge}"
    );
    assert!(combined.get("mpg_unadjusted").is_none());
}

#[test]
fn the_ecocar_default_is_the_ecocar_preset() {
    let default = simulate("hrv.toml", &[]);
    assert_eq!(default, simulate("hrv.toml", &["--procedure", "ecocar"]));
    assert!(default.get("label").is_none());
    assert!(default["cycles"]["udds505"].get("phases").is_none());
}

/// 2 × 2 = 4 HR-V designs.
const SMALL_SWEEP: &str = r#"objectives = ["energy_wh_per_km", "accel_0_60_mph_s"]
constraints = ["top_speed_kph", "accel_0_60_mph_s"]
axes = [
  { path = "engine.displacement_l", values = [1.4, 1.8] },
  { path = "transmission.final_drive", values = [4.2, 4.7] },
]
"#;

#[test]
fn a_sweep_under_epa_combined_writes_the_procedures_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let plain = sweep_file(dir, "plain.toml", "hrv.toml", SMALL_SWEEP);
    let keyed_sweep = format!("{SMALL_SWEEP}\n[procedure]\npreset = \"epa_combined\"\n");
    let keyed = sweep_file(dir, "keyed.toml", "hrv.toml", &keyed_sweep);
    let (plain, keyed) = (plain.to_str().unwrap(), keyed.to_str().unwrap());
    run_ok(dir, &["sweep", plain, "--procedure", "epa_combined"]);
    run_ok(dir, &["sweep", keyed, "-o", "keyed-out"]);
    let front = read(dir.join("sweep-out/plain.epa_combined/front.csv"));
    let header: Vec<&str> = front.lines().next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name);
    let city = at("mpg_unadjusted_city").expect("city column");
    assert_eq!(at("mpg_unadjusted_highway"), Some(city + 1));
    assert_eq!(at("mpg_unadjusted_combined"), Some(city + 2));
    assert_eq!(at("req_energy_wh_per_km"), Some(city + 3));
    assert_eq!(
        front,
        read(dir.join("keyed-out/front.csv")),
        "option and file key agree"
    );
    let option_summary = summary(&dir.join("sweep-out/plain.epa_combined"));
    let keyed_summary = summary(&dir.join("keyed-out"));
    assert_eq!(option_summary["grid_hash"], keyed_summary["grid_hash"]);
    assert_eq!(option_summary["procedure"], "epa_combined");
    assert_eq!(keyed_summary["procedure"], "epa_combined");
}

#[test]
fn sweeps_under_wltp_and_nedc_write_their_phase_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let file = sweep_file(dir, "plain.toml", "hrv.toml", SMALL_SWEEP);
    for (preset, columns) in [
        (
            "wltp",
            &["low", "medium", "high", "extra_high", "combined"][..],
        ),
        ("nedc", &["ece", "eudc", "combined"]),
    ] {
        run_ok(
            dir,
            &["sweep", file.to_str().unwrap(), "--procedure", preset],
        );
        let out = dir.join(format!("sweep-out/plain.{preset}"));
        let front = read(out.join("front.csv"));
        let header: Vec<&str> = front.lines().next().unwrap().split(',').collect();
        for column in columns {
            for name in [
                format!("fuel_{column}_l_per_100km"),
                format!("co2_{column}_g_per_km"),
            ] {
                assert!(
                    header.contains(&name.as_str()),
                    "{preset}: {name} in {header:?}"
                );
            }
        }
        assert_eq!(summary(&out)["procedure"], preset);
    }
}

#[test]
fn an_unknown_procedure_is_a_one_line_error() {
    let path = vehicle("hrv.toml");
    let file = path.to_str().unwrap();
    let tmp = std::env::temp_dir();
    let err = pevsize_error(&tmp, &["simulate", file, "--procedure", "wltp9"]);
    assert!(
        err.contains("unknown preset `wltp9` (presets: ecocar, epa_combined, wltp, nedc)"),
        "{err}"
    );
    let err = pevsize_error(&tmp, &["sweep", file, "--procedure", "wltp9"]);
    assert!(err.contains("unknown preset `wltp9`"), "{err}");
}
