//! The conventional HR-V (docs/model.md §5–§9, §18): golden values, closed-form
//! and energy-balance checks, scaling and bad inputs.

use pevsize::components::engine::{Engine, EngineModel, PeakTorque, WillansEngine};
use pevsize::powertrain::{AnyPowertrain, Control, Conventional, Powertrain, Traction};
use pevsize::sim::performance::acceleration_times;
use pevsize::sim::PreparedCycle;
use pevsize::{DriveCycle, Scheme, Vehicle};
use std::fs;

use crate::common::{
    assert_performance_printed, assert_printed, assert_rel, pass, pevsize_error, pevsize_json,
    vehicle,
};

const CYCLES: [&str; 4] = ["udds505", "hwfet", "us06_city", "us06_highway"];

/// fuel Wh/km, L/100 km, mpg, GHG g/km, mean engine efficiency, range km;
/// columns udds505, hwfet, us06_city, us06_highway, weighted.
type Golden = [[&'static str; 5]; 6];
const ROWS: [&str; 6] = [
    "fuel_wh_per_km",
    "fuel_l_per_100km",
    "mpg",
    "ghg_g_per_km",
    "engine_mean_efficiency",
    "range_km",
];

const PHYSICAL: Golden = [
    ["951.270", "699.406", "1228.58", "790.344", "887.453"],
    ["11.1465", "8.19529", "14.3959", "9.26086", "10.3987"],
    ["21.1021", "28.7012", "16.3390", "25.3988", "22.6195"],
    ["317.724", "233.602", "410.346", "263.975", "296.409"],
    ["0.325083", "0.321128", "0.338538", "0.331578", "0.329919"],
    ["339.568", "461.850", "262.922", "408.709", "363.986"],
];
const PHYSICAL_MISSES: [u64; 4] = [0, 0, 2, 2];

const STUDY: Golden = [
    ["1102.25", "868.937", "1286.12", "829.951", "977.459"],
    ["12.9156", "10.1818", "15.0701", "9.72495", "11.4534"],
    ["18.2116", "23.1015", "15.6080", "24.1867", "20.5367"],
    ["368.151", "290.225", "429.564", "277.204", "326.471"],
    ["0.209977", "0.193977", "0.296771", "0.257393", "0.242375"],
    ["293.056", "371.743", "251.160", "389.205", "330.470"],
];
const STUDY_MISSES: [u64; 4] = [0, 0, 3, 3];

/// 0-60 mph s, 0-100 km/h s, 50-70 mph s, top speed km/h, gradeability %.
const WOT: [(&str, &str); 5] = [
    ("accel_0_60_mph_s", "9.85220"),
    ("accel_0_100_kph_s", "10.4298"),
    ("passing_50_70_mph_s", "5.70734"),
    ("top_speed_kph", "200.944"),
    ("gradeability_60mph_pct", "19.1504"),
];

/// Compares with docs/model.md §18 to its printed digits.
fn check_golden(report: &serde_json::Value, golden: &Golden, misses: &[u64; 4]) {
    assert_printed(
        "test mass",
        report["mass_kg"]["test"].as_f64().unwrap(),
        "1695.54",
    );
    for (r, row) in ROWS.iter().enumerate() {
        for (c, cycle) in CYCLES.iter().enumerate() {
            let value = report["cycles"][cycle][row].as_f64().unwrap();
            assert_printed(&format!("{cycle} {row}"), value, golden[r][c]);
        }
        let weighted = report["weighted"][row].as_f64().unwrap();
        assert_printed(&format!("weighted {row}"), weighted, golden[r][4]);
    }
    for (cycle, expected) in CYCLES.iter().zip(misses) {
        assert_eq!(
            report["cycles"][cycle]["trace_miss_steps"], *expected,
            "{cycle} trace misses"
        );
    }
    assert_performance_printed(report, &WOT);
}

#[test]
fn hrv_physical_settings_reproduce_model_md_18() {
    let path = vehicle("hrv.toml");
    check_golden(
        &pevsize_json(&["simulate", path.to_str().unwrap(), "--format", "json"]),
        &PHYSICAL,
        &PHYSICAL_MISSES,
    );
}

#[test]
fn a_file_extending_hrv_with_study_settings_reproduces_model_md_18() {
    let dir = tempfile::tempdir().unwrap();
    let base = vehicle("hrv.toml");
    let text = format!(
        "extends = {:?}\n[simulation]\nscheme = \"backward\"\nshift = \"lowest\"\nidle_fuel = false\n",
        base.to_str().unwrap()
    );
    let path = dir.path().join("study.toml");
    fs::write(&path, text).unwrap();
    check_golden(
        &pevsize_json(&["simulate", path.to_str().unwrap(), "--format", "json"]),
        &STUDY,
        &STUDY_MISSES,
    );
    let shipped = vehicle("hrv_study.toml");
    check_golden(
        &pevsize_json(&["simulate", shipped.to_str().unwrap(), "--format", "json"]),
        &STUDY,
        &STUDY_MISSES,
    );
}

#[test]
fn the_three_hrv_engines_run_and_rank_as_expected() {
    let fuel_and_time = |file: &str| {
        let r = pevsize_json(&[
            "simulate",
            vehicle(file).to_str().unwrap(),
            "--format",
            "json",
        ]);
        (
            r["weighted"]["fuel_wh_per_km"].as_f64().unwrap(),
            r["performance"]["accel_0_60_mph_s"].as_f64().unwrap(),
        )
    };
    let (r18, r16, l13) = (
        fuel_and_time("hrv.toml"),
        fuel_and_time("hrv_r16a.toml"),
        fuel_and_time("hrv_l13a.toml"),
    );
    assert!(
        r18.0 > r16.0 && r16.0 > l13.0,
        "fuel {r18:?} {r16:?} {l13:?}"
    );
    assert!(
        r18.1 < r16.1 && r16.1 < l13.1,
        "0-60 {r18:?} {r16:?} {l13:?}"
    );
}

fn hrv() -> Vehicle {
    Vehicle::from_file(&vehicle("hrv.toml")).unwrap()
}

fn with_table(text: &str) -> Vehicle {
    crate::common::variant("hrv.toml", text)
}

/// Fuel power of the §5 formula by hand for the R18A at (ω, T), W, and its
/// full-load torque, N·m.
fn r18a_by_hand(w: f64, t: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let (vd, s) = (1.799e-3, 0.0873);
    let c = s * w / PI;
    let e = 0.361 + 0.00999 * c - 0.00019 * c * c;
    let p_loss = (1.0409 + 0.0926 * c + 0.0049 * c * c) * 1e5;
    let p_me = 4.0 * PI * t / vd;
    (
        (p_me + p_loss) / e * vd * w / (4.0 * PI),
        (e * 32.8e5 - p_loss) * vd / (4.0 * PI),
    )
}

#[test]
fn constant_speed_fuel_is_the_willans_formula_by_hand() {
    let v = 22.0;
    let cycle = DriveCycle::new(
        "cruise",
        (0..=100).map(f64::from).collect(),
        vec![v; 101],
        None,
    )
    .unwrap();
    let car = hrv();
    let report = pevsize::evaluate_on(
        &car,
        &[PreparedCycle::new(&cycle, 0.0, Scheme::Midpoint, None).unwrap()],
    )
    .unwrap();
    let fuel_wh_per_km = report.cycles[0].1.fuel.as_ref().unwrap().fuel_wh_per_km;
    let m = car.test_mass_kg();
    let force = m * 9.81 * 0.009 + 0.5 * 1.26 * 0.75 * v * v;
    let gears = [3.642, 1.885, 1.361, 1.024, 0.830, 0.686];
    let best_w = gears
        .iter()
        .filter_map(|g| {
            let ratio = g * 4.705;
            let w = ratio * v / 0.348;
            let t = force * 0.348 / (ratio * 0.95) + 8000.0 / w;
            let (fuel_w, t_max) = r18a_by_hand(w, t);
            let rpm = w * 30.0 / std::f64::consts::PI;
            let in_window = (1200.0..=6700.0).contains(&rpm);
            (in_window && t <= t_max).then_some(fuel_w)
        })
        .fold(f64::INFINITY, f64::min);
    let expected_wh_per_km = best_w * 100.0 / 3600.0 / (v * 100.0 / 1000.0);
    assert_rel("cruise fuel", fuel_wh_per_km, expected_wh_per_km, 1e-12);
}

#[test]
fn energy_balances_on_every_cycle_and_setting() {
    for study in [false, true] {
        let car = if study {
            with_table(
                "[simulation]\nscheme = \"backward\"\nshift = \"lowest\"\nidle_fuel = false\n",
            )
        } else {
            hrv()
        };
        let Some(AnyPowertrain::Conventional(c)) = &car.powertrain else {
            panic!("conventional")
        };
        for (cycle, forces) in crate::common::cycles(&car)
            .into_iter()
            .zip(crate::common::forces(&car))
        {
            let t = c.run_pass(&forces, &pass(&car, 0.0, Control::Default), |_| {});
            let parts = t.wheel_j + t.driveline_loss_j + t.slip_j + t.accessory_j;
            assert_rel(
                &format!("{} balance (study {study})", cycle.name),
                t.shaft_j,
                parts,
                1e-9,
            );
            assert!(t.fuel_j > t.shaft_j, "fuel exceeds shaft work");
        }
    }
}

#[test]
fn a_tiny_engine_misses_the_us06_trace_but_still_reports() {
    let car = with_table("[engine]\ndisplacement_l = 0.6\n");
    let report = pevsize::evaluate(&car).unwrap();
    let highway = &report.cycles[3].1;
    assert!(
        highway.trace_miss_steps > 20,
        "{}",
        highway.trace_miss_steps
    );
    assert!(highway.trace_miss_energy_wh > 0.0);
    assert!(highway.fuel.as_ref().unwrap().fuel_wh_per_km.is_finite());
}

#[test]
fn displacement_scaling_is_monotonic() {
    let mut last: Option<(f64, f64)> = None;
    for litres in [1.0, 1.3, 1.6, 1.9, 2.2, 2.5] {
        let car = with_table(&format!("[engine]\ndisplacement_l = {litres}\n"));
        let report = pevsize::evaluate(&car).unwrap();
        let udds = report.cycles[0].1.fuel.as_ref().unwrap().fuel_wh_per_km;
        let accel = report.performance.accel_0_60_mph_s.unwrap_or(f64::INFINITY);
        if let Some((last_udds, last_accel)) = last {
            assert!(
                udds > last_udds,
                "{litres} L: UDDS fuel {udds} not above {last_udds}"
            );
            assert!(
                accel < last_accel,
                "{litres} L: 0-60 {accel} not below {last_accel}"
            );
        }
        last = Some((udds, accel));
    }
}

fn variant_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let base = vehicle("hrv.toml");
    let body = format!("extends = {:?}\n{text}", base.to_str().unwrap());
    fs::write(dir.path().join("bad.toml"), body).unwrap();
    pevsize_error(dir.path(), &["simulate", "bad.toml"])
}

#[test]
fn bad_engine_and_gearbox_inputs_name_file_key_and_problem() {
    let cases = [
        (
            "[transmission]\ngears = []\n",
            "bad.toml: transmission.gears: needs 1 to 12 gear ratios, has 0",
        ),
        (
            "[transmission]\ngears = [3.6, -1.9]\n",
            "bad.toml: transmission.gears[1]: must be a positive number, got -1.9",
        ),
        (
            "[transmission]\nfinal_drive = -4.7\n",
            "bad.toml: transmission.final_drive: must be a positive number",
        ),
        (
            "[engine]\ne = [0.0]\n",
            "bad.toml: engine.e: e(c_m) must lie in (0, 1)",
        ),
        (
            "[engine]\ne = [-0.3, 0.01]\n",
            "bad.toml: engine.e: e(c_m) must lie in (0, 1)",
        ),
        (
            "[engine]\nredline_rpm = 700.0\n",
            "bad.toml: engine.redline_rpm: redline 700 rpm must be above idle 750 rpm",
        ),
        (
            "[engine]\ndisplacement_l = 0.0\n",
            "bad.toml: engine.displacement_l: must be a positive number, got 0",
        ),
        (
            "[engine]\ncylinders = 4\n",
            "bad.toml: engine.cylinders: unknown field `cylinders`",
        ),
        (
            "[simulation]\nshift = \"sport\"\n",
            "bad.toml: simulation.shift: unknown variant `sport`",
        ),
        (
            "[fuel]\ntank_l = -1.0\n",
            "bad.toml: fuel.tank_l: must be a positive number",
        ),
    ];
    for (text, expected) in cases {
        let err = variant_error(text);
        assert!(
            err.starts_with(&format!("pevsize: {expected}")),
            "{err:?} should start with {expected:?}"
        );
    }
}

#[test]
fn the_engine_map_peak_efficiency_matches_model_md_5() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.csv");
    let status = crate::common::pevsize(
        dir.path(),
        &[
            "map",
            vehicle("hrv.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(status.status.success());
    let mut reader = csv::Reader::from_path(&out).unwrap();
    let header = reader.headers().unwrap().clone();
    let eff = header.iter().position(|h| h == "efficiency").unwrap();
    let rpm = header.iter().position(|h| h == "speed_rpm").unwrap();
    let best = reader
        .records()
        .map(|r| r.unwrap())
        .max_by(|a, b| {
            a[eff]
                .parse::<f64>()
                .unwrap()
                .total_cmp(&b[eff].parse::<f64>().unwrap())
        })
        .unwrap();
    assert_rel(
        "peak efficiency",
        best[eff].parse().unwrap(),
        0.367100,
        1e-5,
    );
    assert_rel("its speed", best[rpm].parse().unwrap(), 3628.31, 1e-5);
}

#[test]
fn map_motor_of_a_car_without_a_motor_is_an_error_not_the_engine_map() {
    let dir = tempfile::tempdir().unwrap();
    let hrv = vehicle("hrv.toml");
    let err = crate::common::pevsize_error(dir.path(), &["map", hrv.to_str().unwrap(), "--motor"]);
    assert!(
        err.contains("hrv.toml: --motor: the vehicle has no motor"),
        "{err}"
    );
}

#[test]
fn a_trace_has_one_row_per_step_with_units_in_the_header() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("trace.csv");
    let result = crate::common::pevsize(
        dir.path(),
        &[
            "simulate",
            vehicle("hrv.toml").to_str().unwrap(),
            "--cycle",
            "us06_city",
            "--trace",
            out.to_str().unwrap(),
        ],
    );
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let text = fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("time_s,speed_kph,accel_mps2,kind,"),
        "{header}"
    );
    assert!(header.contains("engine_speed_rpm") && header.contains("fuel_rate_g_per_s"));
    assert_eq!(lines.count(), 235);
}

#[test]
fn gradeability_stays_at_60_mph_whatever_the_sustained_grade_speed() {
    let slow = with_table("[requirements]\nsustained_grade_speed_mph = 30.0\n");
    let p = pevsize::sim::evaluate::performance(&slow, slow.powertrain.as_ref().unwrap());
    assert_rel(
        "gradeability at 60 mph",
        p.gradeability_60mph_pct.unwrap(),
        19.1504,
        0.005,
    );
    assert!(p.sustained_grade_gvwr_pct.unwrap() > 19.1504, "{p:?}");
}

#[test]
fn a_high_drivability_floor_yields_to_the_demand_instead_of_missing_the_trace() {
    let car = with_table("[simulation]\nmin_rpm_in_gear_rpm = 4000.0\n");
    let report = pevsize::evaluate(&car).unwrap();
    let udds = &report.cycles[0].1;
    assert_eq!(udds.trace_miss_steps, 0, "{udds:?}");
    let baseline = pevsize::evaluate(&hrv()).unwrap().cycles[0]
        .1
        .energy_wh_per_km;
    assert!(
        udds.energy_wh_per_km > baseline && udds.energy_wh_per_km < 2.0 * baseline,
        "{udds:?}"
    );
}

#[test]
fn backward_scheme_charges_an_uphill_deceleration_as_propulsion() {
    let n = 60;
    let speed: Vec<f64> = (0..=n)
        .map(|i| {
            if i < 20 {
                i as f64
            } else {
                20.0 - 0.1 * (i - 20) as f64
            }
        })
        .collect();
    let cycle = DriveCycle::new(
        "uphill",
        (0..=n).map(|i| i as f64).collect(),
        speed,
        Some(vec![0.06; n as usize + 1]),
    )
    .unwrap();
    let fuel = |scheme: &str| {
        let car = with_table(&format!("[simulation]\nscheme = \"{scheme}\"\n"));
        let prepared = PreparedCycle::new(&cycle, 0.0, car.simulation.scheme, None).unwrap();
        pevsize::evaluate_on(&car, &[prepared]).unwrap().cycles[0]
            .1
            .energy_wh_per_km
    };
    let (midpoint, backward) = (fuel("midpoint"), fuel("backward"));
    assert_rel("backward vs midpoint uphill", backward, midpoint, 0.10);
}

/// Whether any gear of `c` can deliver wheel force `force_n` at `speed_mps`
/// with its accessory load, by brute force (first gear over its launch
/// window, the drivability floor ignored), with a margin of `tol_nm`.
fn some_gear_delivers(
    c: &Conventional,
    force_n: f64,
    speed_mps: f64,
    r_w: f64,
    tol_nm: f64,
) -> bool {
    use pevsize::components::engine::{Engine, EngineAtSpeed};
    use pevsize::components::transmission::Transmission;
    let (idle, max) = (c.engine.idle_speed_radps(), c.engine.max_speed_radps());
    let surplus = |w: f64, clutch_nm: f64| {
        let p = c.engine.at_speed(w);
        p.max_torque_nm() - clutch_nm - c.accessory_w / w
    };
    (0..c.gearbox.gear_count()).any(|g| {
        let lock = c.gearbox.input_speed_radps(g, speed_mps, r_w);
        let clutch_nm = c.gearbox.input_torque_nm(g, force_n, r_w);
        if g > 0 {
            return lock >= idle && lock <= max && surplus(lock, clutch_nm) > tol_nm;
        }
        let (lo, hi) = (idle.max(lock), c.launch_speed_radps.max(lock));
        (0..=200).any(|i| {
            let w = lo + (hi - lo) * f64::from(i) / 200.0;
            w <= max && surplus(w, clutch_nm) > tol_nm
        })
    })
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Issue 9 #1: the full-load fallback serves a step only when no gear
    /// can deliver it (it used to take over on a 1-ulp disagreement between
    /// the launch solver and the gear choice).
    #[test]
    fn the_full_load_fallback_is_used_only_when_no_gear_can_deliver(
        displacement_l in 0.8f64..2.5,
        accessory_w in 0.0f64..8000.0,
        pma_max_bar in 24.0f64..34.0,
    ) {
        let car = with_table(&format!(
            "[engine]\ndisplacement_l = {displacement_l}\naccessory_w = {accessory_w}\npma_max_bar = {pma_max_bar}\n"
        ));
        let Some(AnyPowertrain::Conventional(c)) = &car.powertrain else { panic!() };
        let r_w = car.glider.wheel_radius_m;
        let forces = crate::common::forces(&car);
        let mut wrong = Vec::new();
        for f in &forces {
            c.run_pass(f, &pass(&car, 0.0, Control::Default), |r| {
                if r.outcome.full_load
                    && some_gear_delivers(c, r.force_n, r.step.speed_mps, r_w, 1e-9)
                {
                    wrong.push((r.force_n, r.step.speed_mps));
                }
            });
        }
        proptest::prop_assert!(wrong.is_empty(), "{wrong:?}");
    }
}

#[test]
fn the_downsized_l13a_launches_at_the_lowest_delivering_speed_not_full_load() {
    let car = Vehicle::from_file(&vehicle("hrv_l13a.toml")).unwrap();
    let Some(AnyPowertrain::Conventional(c)) = &car.powertrain else {
        panic!()
    };
    let forces = crate::common::forces(&car);
    let mut fallbacks = 0;
    c.run_pass(&forces[0], &pass(&car, 0.0, Control::Default), |r| {
        fallbacks += usize::from(r.outcome.full_load);
    });
    assert_eq!(fallbacks, 0, "udds505 needs no full-load fallback");
}

#[test]
fn a_speed_the_car_cannot_reach_has_no_gradeability_and_fails_the_grade_requirement() {
    // Issue 9 #7: with C_d·A = 60 m² the car tops out near 48 km/h; the
    // gradeability at 60 mph used to wrap around to 11 111 %.
    let car = with_table("[glider]\ncda_m2 = 60.0\n");
    let report = pevsize::evaluate(&car).unwrap();
    let p = &report.performance;
    assert!(p.top_speed_kph < 60.0 * 1.609344, "{p:?}");
    assert_eq!(p.gradeability_60mph_pct, None, "{p:?}");
    assert_eq!(p.sustained_grade_gvwr_pct, None, "{p:?}");
    let checks = report.requirements.unwrap();
    let grade = &checks
        .iter()
        .find(|(n, _)| n == "sustained_grade_pct")
        .unwrap()
        .1;
    assert!(!grade.pass && grade.value.is_none(), "{grade:?}");
}

/// A Willans engine without its fuel test: the gear choice prices every
/// gear in the speed window (the oracle of the skip and the stop).
struct EveryGear(WillansEngine);

impl Engine for EveryGear {
    type AtSpeed<'a> = <WillansEngine as Engine>::AtSpeed<'a>;

    fn at_speed(&self, speed_radps: f64) -> Self::AtSpeed<'_> {
        self.0.at_speed(speed_radps)
    }
    fn idle_speed_radps(&self) -> f64 {
        self.0.idle_speed_radps()
    }
    fn max_speed_radps(&self) -> f64 {
        self.0.max_speed_radps()
    }
    fn mass_kg(&self) -> f64 {
        self.0.mass_kg()
    }
    fn peak_torque(&self) -> PeakTorque {
        self.0.peak_torque()
    }
}

/// Asserts every cycle of `car` sums to the bit as with every gear priced;
/// whether its engine lets the pricing stop at the first dearer gear.
fn prices_as_every_gear(what: &str, car: &Vehicle) -> bool {
    let Some(AnyPowertrain::Conventional(c)) = &car.powertrain else {
        panic!("{what}: conventional")
    };
    let EngineModel::Willans(engine) = &c.engine else {
        panic!("{what}: a Willans engine")
    };
    let every_gear = Conventional::new(
        EveryGear(engine.clone()),
        c.gearbox.clone(),
        c.accessory_w,
        c.control,
    )
    .with_launch_speed_radps(c.launch_speed_radps);
    for (cycle, forces) in crate::common::cycles(car)
        .into_iter()
        .zip(crate::common::forces(car))
    {
        let pass = pass(car, 0.0, Control::Default);
        assert_eq!(
            c.run_pass(&forces, &pass, |_| {}),
            every_gear.run_pass(&forces, &pass, |_| {}),
            "{what} {}",
            cycle.name
        );
    }
    engine.fuel_quasiconvex_in_speed()
}

#[test]
fn the_gear_choice_prices_like_every_gear_on_the_shipped_cars() {
    for file in [
        "hrv.toml",
        "hrv_r16a.toml",
        "hrv_l13a.toml",
        "hrv_study.toml",
        "example_compact.toml",
    ] {
        let car = Vehicle::from_file(&vehicle(file)).unwrap();
        let stops = prices_as_every_gear(file, &car);
        if file == "hrv.toml" {
            assert!(stops, "the R18A's fuel is quasi-convex in speed");
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]

    /// Engines whose e(c) or loss curvature has either sign: the ones
    /// certified stop early, the others skip only, and all choose as
    /// pricing every gear would.
    #[test]
    fn random_engines_price_like_every_gear(
        e2 in -4e-4f64..2e-4,
        p_loss2 in -0.007f64..0.02,
        final_drive in 3.0f64..5.0,
    ) {
        let car = crate::common::variant(
            "hrv.toml",
            &format!(
                "[engine]\ne = [0.361, 0.00999, {e2}]\np_loss_bar = [1.0409, 0.0926, {p_loss2}]\n\
                 [transmission]\nfinal_drive = {final_drive}\n"
            ),
        );
        prices_as_every_gear("variant", &car);
    }
}

/// A powertrain's full-load force without its envelope.
struct WithoutEnvelope<'a, T>(&'a T);

impl<T: Traction> Traction for WithoutEnvelope<'_, T> {
    fn max_tractive_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        self.0.max_tractive_force_n(speed_mps, r_w)
    }

    fn speed_limit_mps(&self, r_w: f64) -> f64 {
        self.0.speed_limit_mps(r_w)
    }
}

/// The best gear's full-load force is the strongest gear's at every speed,
/// and so is the envelope's (scaled by 3, unscaled here); the acceleration
/// times on the envelope are those on the force (the rounding of 1300
/// Euler steps apart).
fn best_gear_at_full_load_is_the_strongest(what: &str, car: &Vehicle) {
    let pt = car.powertrain.as_ref().unwrap();
    let r_w = car.glider.wheel_radius_m;
    let envelope = pt
        .full_load_envelope(r_w, 3.0)
        .expect("a Willans car has one");
    let limit_mps = pt.speed_limit_mps(r_w);
    let mut v = 0.05;
    while v < limit_mps {
        let strongest = (0..pt.gear_count())
            .filter_map(|gear| pt.max_tractive_force_in_gear_n(gear, v, r_w))
            .fold(0.0, f64::max);
        let best = pt.max_tractive_force_n(v, r_w);
        let enveloped = envelope.force(v) / 3.0;
        for (name, force) in [("best", best), ("envelope", enveloped)] {
            assert!(
                (force - strongest).abs() <= 1e-12 * strongest.max(1.0),
                "{what} at {v} m/s: {name} {force} N, strongest gear {strongest} N"
            );
        }
        v += 0.1;
    }
    let targets = [26.8224, 27.7778, 22.352, 31.2928];
    let (m, test) = (car.test_mass_kg(), &car.performance_test);
    let times = acceleration_times(pt, &car.glider, m, test, targets);
    let forced = acceleration_times(&WithoutEnvelope(pt), &car.glider, m, test, targets);
    for (t, f) in times.iter().zip(&forced) {
        let (t, f) = (t.unwrap(), f.unwrap());
        assert!(
            (t - f).abs() <= 1e-8 * f,
            "{what}: {t} s on the envelope, {f} s"
        );
    }
}

#[test]
fn the_full_load_force_is_the_strongest_gears_on_the_shipped_cars() {
    for file in [
        "hrv.toml",
        "hrv_r16a.toml",
        "hrv_l13a.toml",
        "example_compact.toml",
    ] {
        let car = Vehicle::from_file(&vehicle(file)).unwrap();
        best_gear_at_full_load_is_the_strongest(file, &car);
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(16))]

    #[test]
    fn random_gearing_and_engines_take_the_strongest_gear_at_full_load(
        e2 in -4e-4f64..2e-4,
        p_loss2 in 0.0f64..0.02,
        redline_rpm in 6000.0f64..9000.0,
        final_drive in 2.5f64..6.0,
        accessory_w in 0.0f64..20_000.0,
    ) {
        // Up to 9000 rpm and with steep losses the full-load power peaks
        // below redline, where the fastest gear is not the strongest.
        let car = crate::common::variant(
            "hrv.toml",
            &format!(
                "[engine]\ne = [0.361, 0.00999, {e2}]\np_loss_bar = [1.0409, 0.0926, {p_loss2}]\n\
                 redline_rpm = {redline_rpm}\naccessory_w = {accessory_w}\n\
                 [transmission]\nfinal_drive = {final_drive}\n"
            ),
        );
        best_gear_at_full_load_is_the_strongest("variant", &car);
    }
}
