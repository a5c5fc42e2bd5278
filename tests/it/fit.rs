//! `pevsize fit` (issue 12): Willans coefficients back from an exported map,
//! a noisy map's fuel, a coast-down log's A, B, C, the coast-down glider.

use std::fs;
use std::path::Path;

use pevsize::fit::coastdown::simulate_coastdown;
use pevsize::units::{MPS_PER_KPH, MPS_PER_MPH};

use pevsize::components::engine::Engine;

use crate::common::{assert_rel, pevsize, pevsize_error, pevsize_json, variant, vehicle};

/// Runs `pevsize` in `dir`, asserting success; its stdout.
fn run(dir: &Path, args: &[&str]) -> String {
    let out = pevsize(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `pevsize map vehicles/hrv.toml` into `dir`/map.csv.
fn export_hrv_map(dir: &Path) {
    run(
        dir,
        &[
            "map",
            vehicle("hrv.toml").to_str().unwrap(),
            "--out",
            "map.csv",
        ],
    );
}

const R18A: [&str; 4] = [
    "--reference-displacement-l",
    "1.799",
    "--reference-stroke-mm",
    "87.3",
];

fn fit_engine_json(dir: &Path, map: &str) -> serde_json::Value {
    let args: Vec<&str> = ["fit", "engine", map]
        .into_iter()
        .chain(R18A)
        .chain(["--format", "json"])
        .collect();
    serde_json::from_str(&run(dir, &args)).unwrap()
}

fn numbers(value: &serde_json::Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn an_exported_map_fits_back_to_the_r18a_coefficients() {
    let dir = tempfile::tempdir().unwrap();
    export_hrv_map(dir.path());
    let fit = fit_engine_json(dir.path(), "map.csv");
    let engine = &fit["engine"];
    let pairs = numbers(&engine["e"])
        .into_iter()
        .zip([0.361, 0.00999, -0.00019])
        .chain(
            numbers(&engine["p_loss_bar"])
                .into_iter()
                .zip([1.0409, 0.0926, 0.0049]),
        )
        .chain([(engine["pma_max_bar"].as_f64().unwrap(), 32.8)]);
    for (got, expected) in pairs {
        assert_rel("coefficient", got, expected, 1e-6);
    }
    assert_eq!(engine["idle_rpm"], 750.0);
    assert_eq!(engine["reference"]["redline_rpm"], 6700.0);
    assert!(fit["quality"]["r_squared"].as_f64().unwrap() > 1.0 - 1e-12);
}

#[test]
fn the_printed_block_is_a_ready_engine_table() {
    let dir = tempfile::tempdir().unwrap();
    export_hrv_map(dir.path());
    let args: Vec<&str> = ["fit", "engine", "map.csv"]
        .into_iter()
        .chain(R18A)
        .collect();
    let text = run(dir.path(), &args);
    let block = text.split("\nfit quality").next().unwrap();
    assert!(
        text.contains("fit quality (fuel power): RMS error"),
        "{text}"
    );
    let mut table = pevsize::config::parse_table(block).unwrap();
    let engine = table.remove("engine").unwrap().as_table().unwrap().clone();
    let spec: pevsize::config::engine::EngineSpec = pevsize::config::from_table(engine).unwrap();
    assert_eq!(spec.willans().unwrap().mass_kg(), 101.0);
    let original = pevsize::Vehicle::from_file(&vehicle("hrv.toml")).unwrap();
    let fitted = variant("hrv.toml", block);
    assert_rel(
        "fitted block's fuel",
        weighted_fuel(&fitted),
        weighted_fuel(&original),
        1e-6,
    );
}

/// The 4-cycle weighted fuel energy of `car`, Wh/km.
fn weighted_fuel(car: &pevsize::Vehicle) -> f64 {
    let report = serde_json::to_value(pevsize::evaluate(car).unwrap()).unwrap();
    report["weighted"]["fuel_wh_per_km"].as_f64().unwrap()
}

/// A seeded standard normal sampler (xorshift64* and Box–Muller).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

#[test]
fn a_map_with_two_percent_noise_fits_to_the_same_four_cycle_fuel_within_one_percent() {
    let dir = tempfile::tempdir().unwrap();
    export_hrv_map(dir.path());
    let text = fs::read_to_string(dir.path().join("map.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let column = header
        .split(',')
        .position(|c| c == "bsfc_g_per_kwh")
        .unwrap();
    let mut noise = Normal(0x5eed_1234_abcd_0001);
    let mut noisy = format!("{header}\n");
    for line in lines {
        let mut fields: Vec<String> = line.split(',').map(String::from).collect();
        let bsfc: f64 = fields[column].parse().unwrap();
        fields[column] = (bsfc * (1.0 + 0.02 * noise.sample())).to_string();
        noisy.push_str(&fields.join(","));
        noisy.push('\n');
    }
    fs::write(dir.path().join("noisy.csv"), noisy).unwrap();
    let engine = &fit_engine_json(dir.path(), "noisy.csv")["engine"];
    let list = |v: &serde_json::Value| format!("{:?}", numbers(v));
    let overrides = format!(
        "[engine]\ne = {}\np_loss_bar = {}\npma_max_bar = {}\n",
        list(&engine["e"]),
        list(&engine["p_loss_bar"]),
        engine["pma_max_bar"]
    );
    let original = pevsize::Vehicle::from_file(&vehicle("hrv.toml")).unwrap();
    let fitted = variant("hrv.toml", &overrides);
    let (fitted, original) = (weighted_fuel(&fitted), weighted_fuel(&original));
    assert_rel("noisy fit's fuel", fitted, original, 0.01);
    assert!(
        (fitted / original - 1.0).abs() > 1e-7,
        "the noise must change something"
    );
}

#[test]
fn an_exported_motor_map_fits_back_to_the_img() {
    let dir = tempfile::tempdir().unwrap();
    let bev = vehicle("bev_6to1.toml");
    run(
        dir.path(),
        &["map", bev.to_str().unwrap(), "--out", "img.csv"],
    );
    let fit: serde_json::Value = serde_json::from_str(&run(
        dir.path(),
        &[
            "fit",
            "motor",
            "img.csv",
            "--rotor-volume-m3",
            "0.005665",
            "--rotor-radius-m",
            "0.135",
            "--format",
            "json",
        ],
    ))
    .unwrap();
    let motor = &fit["motor"];
    for (got, expected) in numbers(&motor["e"])
        .into_iter()
        .zip([0.749, 0.0036, 1.6711e-6, -4.7293e-7, 2.6756e-9])
    {
        assert_rel("e", got, expected, 1e-6);
    }
    assert_rel(
        "peak torque",
        motor["peak_torque_nm"].as_f64().unwrap(),
        337.0,
        1e-12,
    );
    assert!(fit["quality"]["max_error_w"].as_f64().unwrap() < 1e-6);
}

#[test]
fn maps_that_cannot_determine_the_coefficients_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("one_speed.csv"),
        "speed_rpm,torque_nm,fuel_g_per_s\n2000,10,0.5\n2000,50,1.2\n2000,90,2.0\n2000,120,2.6\n\
         2000,140,3.0\n2000,150,3.2\n2000,160,3.4\n",
    )
    .unwrap();
    let args: Vec<&str> = ["fit", "engine", "one_speed.csv"]
        .into_iter()
        .chain(R18A)
        .collect();
    let err = pevsize_error(dir.path(), &args);
    assert!(
        err.starts_with("pevsize: one_speed.csv: fit: the data determine only"),
        "{err}"
    );
    assert!(err.contains("rank-deficient"), "{err}");
    fs::write(
        dir.path().join("tiny.csv"),
        "speed_rpm,torque_nm,fuel_g_per_s\n2000,10,0.5\n3000,50,1.2\n",
    )
    .unwrap();
    let args: Vec<&str> = ["fit", "engine", "tiny.csv"]
        .into_iter()
        .chain(R18A)
        .collect();
    let err = pevsize_error(dir.path(), &args);
    assert!(
        err.contains("tiny.csv: fit: 2 usable points cannot determine the 6 unknowns"),
        "{err}"
    );
}

#[test]
fn motor_maps_that_cannot_determine_the_coefficients_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let machine = ["--rotor-volume-m3", "0.005665", "--rotor-radius-m", "0.135"];
    let mut one_speed = String::from("speed_rpm,torque_nm,efficiency\n");
    for torque in (-300_i32..=300).step_by(25).filter(|t| *t != 0) {
        let efficiency = 0.8 + f64::from(torque.abs()) / 3000.0;
        one_speed.push_str(&format!("3000,{torque},{efficiency}\n"));
    }
    fs::write(dir.path().join("one_speed.csv"), one_speed).unwrap();
    fs::write(
        dir.path().join("tiny.csv"),
        "speed_rpm,torque_nm,efficiency\n2000,50,0.9\n3000,80,0.91\n",
    )
    .unwrap();
    for (file, extra, expected) in [
        (
            "one_speed.csv",
            &[][..],
            "one_speed.csv: fit: the data determine only",
        ),
        (
            "tiny.csv",
            &[],
            "tiny.csv: fit: 2 usable points cannot determine the 10 unknowns",
        ),
        (
            "tiny.csv",
            &["--degrees", "9,9"],
            "degrees above 8 are not supported",
        ),
    ] {
        let args: Vec<&str> = ["fit", "motor", file]
            .into_iter()
            .chain(machine)
            .chain(extra.iter().copied())
            .collect();
        let err = pevsize_error(dir.path(), &args);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

const ROAD_LOAD: [f64; 3] = [135.0, 1.8, 0.43];

#[test]
fn a_simulated_coastdown_log_fits_back_to_its_a_b_c() {
    let dir = tempfile::tempdir().unwrap();
    let mut log = String::from("# simulated coast-down, 3 runs\nrun,time_s,speed_kph\n");
    for (run, from_mph) in [(1, 75.0), (2, 70.0), (3, 62.0)] {
        let coast = simulate_coastdown(ROAD_LOAD, 1700.0 * 1.015, from_mph * MPS_PER_MPH, 3.0, 1.0);
        for (t, v) in coast.time_s.iter().zip(&coast.speed_mps) {
            log.push_str(&format!("{run},{t},{}\n", v / MPS_PER_KPH));
        }
    }
    fs::write(dir.path().join("log.csv"), log).unwrap();
    let fit: serde_json::Value = serde_json::from_str(&run(
        dir.path(),
        &[
            "fit",
            "coastdown",
            "log.csv",
            "--mass-kg",
            "1700",
            "--rotating-mass-factor",
            "0.015",
            "--format",
            "json",
        ],
    ))
    .unwrap();
    let road = &fit["road_load"];
    for (key, expected) in ["a_n", "b_n_per_mps", "c_n_per_mps2"].iter().zip(ROAD_LOAD) {
        assert_rel(key, road[key].as_f64().unwrap(), expected, 1e-6);
    }
    assert_eq!(road["test_mass_kg"], 1700.0);
    assert_eq!(fit["fit"]["runs"].as_array().unwrap().len(), 3);
    assert!(fit["fit"]["max_residual_mps"].as_f64().unwrap() < 1e-6);
    let text = run(
        dir.path(),
        &["fit", "coastdown", "log.csv", "--mass-kg", "1700"],
    );
    assert!(text.contains("[glider]\nroad_load = { a_n = "), "{text}");
}

#[test]
fn a_coastdown_glider_equal_to_the_shipped_one_gives_its_wheels_table() {
    let dir = tempfile::tempdir().unwrap();
    let glider = fs::read_to_string(vehicle("glider.toml")).unwrap();
    let coast = glider
        .replace("cda_m2 = 0.75\n", "")
        .replace("crr = 0.009\n", "")
        .replace(
            "air_density_kg_per_m3 = 1.26  # the study's value (standard air is 1.2)\n",
            &format!(
                "road_load = {{ a_n = {}, b_n_per_mps = 0.0, c_n_per_mps2 = {} }}\n",
                0.009 * 1500.0 * 9.81,
                0.5 * 1.26 * 0.75
            ),
        );
    assert!(
        coast.contains("road_load") && !coast.contains("crr"),
        "{coast}"
    );
    fs::write(dir.path().join("coast.toml"), &coast).unwrap();
    for scheme in ["midpoint", "backward"] {
        let table = |file: &str| {
            let text = run(dir.path(), &["wheels", file, "--scheme", scheme]);
            text.lines().skip(1).collect::<Vec<_>>().join("\n")
        };
        let shipped = vehicle("glider.toml");
        assert_eq!(
            table("coast.toml"),
            table(shipped.to_str().unwrap()),
            "{scheme}"
        );
        let json =
            |file: &str| pevsize_json(&["wheels", file, "--scheme", scheme, "--format", "json"]);
        let (a, b) = (
            json(dir.path().join("coast.toml").to_str().unwrap()),
            json(shipped.to_str().unwrap()),
        );
        for cycle in ["udds505", "us06_highway"] {
            let value = |r: &serde_json::Value| {
                r["cycles"][cycle]["propulsion_wh_per_km"].as_f64().unwrap()
            };
            assert_rel(cycle, value(&a), value(&b), 1e-12);
        }
    }
    let both = coast.replace("road_load", "crr = 0.009\nroad_load");
    fs::write(dir.path().join("both.toml"), both).unwrap();
    let err = pevsize_error(dir.path(), &["wheels", "both.toml"]);
    assert!(
        err.starts_with("pevsize: both.toml: glider.crr: give either `road_load`"),
        "{err}"
    );
}
