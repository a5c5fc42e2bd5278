//! `pevsize sweep` and `pevsize merge` on small grids (docs/model.md §17):
//! determinism across threads and shards, failures by reason, the
//! least-violation front, and one-line errors for bad sweeps.

use std::fs;

use pevsize::sweep::{AxisValues, Sweep};

use crate::common::{pevsize_error, read, run_ok, summary, sweep_file, vehicle};

/// 3 × 2 × 2 = 12 HR-V designs.
pub const SMALL_HRV: &str = r#"objectives = ["energy_wh_per_km", "accel_0_60_mph_s"]
constraints = ["top_speed_kph", "accel_0_60_mph_s", "sustained_grade_pct"]
axes = [
  { path = "engine.displacement_l", values = [1.2, 1.6, 2.0] },
  { path = "transmission.final_drive", from = 4.0, to = 4.7, step = 0.7 },
  { path = "transmission.ratio_scale", values = [0.9, 1.1] },
]"#;

#[test]
fn the_front_is_byte_identical_for_1_and_2_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path(), "small.toml", "hrv.toml", SMALL_HRV);
    let file = file.to_str().unwrap();
    let line = run_ok(tmp.path(), &["sweep", file, "-o", "one", "--threads", "1"]);
    assert!(line.starts_with("12 designs, "), "{line}");
    assert!(line.contains(" on the front, "), "{line}");
    assert!(line.contains(" designs/s -> one/front.csv"), "{line}");
    run_ok(
        tmp.path(),
        &["sweep", file, "-o", "two", "--threads", "2", "--all"],
    );
    let front = read(tmp.path().join("one/front.csv"));
    assert_eq!(front, read(tmp.path().join("two/front.csv")));
    let header = front.lines().next().unwrap();
    assert!(header.starts_with(
        "design_id,engine.displacement_l,transmission.final_drive,transmission.ratio_scale,energy_wh_per_km,"
    ));
    assert!(header.ends_with(",req_sustained_grade_pct,total_violation,feasible,failure"));
    let all = read(tmp.path().join("two/all.csv"));
    let ids: Vec<&str> = all
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(ids, (0..12).map(|i| i.to_string()).collect::<Vec<_>>());
    assert!(
        all.lines().nth(2).unwrap().starts_with("1,1.2,4,1.1,"),
        "{all}"
    );
    let s = summary(&tmp.path().join("one"));
    assert_eq!(s["designs_evaluated"], 12);
    assert_eq!(s["front"], "feasible");
    assert_eq!(
        s["grid_hash"],
        summary(&tmp.path().join("two"))["grid_hash"]
    );
}

#[test]
fn three_shards_merged_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path(), "small.toml", "hrv.toml", SMALL_HRV);
    let file = file.to_str().unwrap();
    run_ok(tmp.path(), &["sweep", file, "-o", "whole"]);
    for k in 0..3 {
        let shard = format!("{k}/3");
        let line = run_ok(tmp.path(), &["sweep", file, "--shard", &shard, "-o", "s"]);
        let folder = format!("s/shard-{k}-of-3");
        assert!(line.contains(&format!("-> {folder}/front.csv")), "{line}");
        assert_eq!(summary(&tmp.path().join(&folder))["designs_evaluated"], 4);
    }
    let shards = ["s/shard-2-of-3", "s/shard-0-of-3", "s/shard-1-of-3"];
    let line = run_ok(
        tmp.path(),
        &[&["merge"], &shards[..], &["-o", "s"]].concat(),
    );
    assert!(line.starts_with("12 designs, "), "{line}");
    assert!(line.contains(" CPU-s in 3 shards -> s/front.csv"), "{line}");
    assert_eq!(
        read(tmp.path().join("s/front.csv")),
        read(tmp.path().join("whole/front.csv"))
    );
    let merged = summary(&tmp.path().join("s"));
    assert_eq!(merged["merged_shards"], 3);
    assert_eq!(
        merged["designs_feasible"],
        summary(&tmp.path().join("whole"))["designs_feasible"]
    );

    let (s0, s1, s2) = (shards[1], shards[2], shards[0]);
    let err = pevsize_error(tmp.path(), &["merge", s0, s2, "-o", "bad"]);
    assert!(err.contains("shard 1/3 is missing"), "{err}");
    let err = pevsize_error(tmp.path(), &["merge", s0, s1, s1, "-o", "bad"]);
    assert!(err.contains("shard 1/3 is given twice"), "{err}");
    let other = SMALL_HRV.replace("[0.9, 1.1]", "[0.9, 1.2]");
    let other = sweep_file(tmp.path(), "other.toml", "hrv.toml", &other);
    let other = other.to_str().unwrap();
    run_ok(tmp.path(), &["sweep", other, "--shard", "1/3", "-o", "o"]);
    let err = pevsize_error(
        tmp.path(),
        &["merge", s0, "o/shard-1-of-3", s2, "-o", "bad"],
    );
    assert!(
        err.contains("o/shard-1-of-3 is a shard of another grid"),
        "{err}"
    );
}

#[test]
fn the_default_output_folder_is_next_to_the_vehicle_file() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = SMALL_HRV.replace("[1.2, 1.6, 2.0]", "[1.6]");
    let file = sweep_file(tmp.path(), "tiny.toml", "hrv.toml", &sweep);
    let elsewhere = tempfile::tempdir().unwrap();
    run_ok(
        elsewhere.path(),
        &["sweep", file.to_str().unwrap(), "--shard", "0/2"],
    );
    let folder = tmp.path().join("sweep-out/tiny/shard-0-of-2");
    assert!(folder.join("front.csv").is_file());
    let leftovers: Vec<_> = fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 2, "{leftovers:?}");
}

#[test]
fn with_no_feasible_design_the_least_violating_front_is_written_and_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    // Every requirement, energy and GHG included: no conventional car passes.
    let sweep = SMALL_HRV.replace("constraints = [", "constraints = [\"energy_wh_per_km\", ");
    let file = sweep_file(tmp.path(), "strict.toml", "hrv.toml", &sweep);
    let line = run_ok(tmp.path(), &["sweep", file.to_str().unwrap(), "-o", "out"]);
    assert!(line.contains("no design meets the constraints"), "{line}");
    let s = summary(&tmp.path().join("out"));
    assert_eq!(s["front"], "least_violation");
    assert_eq!(s["designs_feasible"], 0);
    assert!(s["least_violation"].as_f64().unwrap() > 0.0);
    let front = read(tmp.path().join("out/front.csv"));
    assert!(front.lines().count() >= 2, "{front}");
    assert!(
        front.lines().skip(1).all(|l| l.ends_with(",false,")),
        "{front}"
    );
}

#[test]
fn pack_and_motor_axes_on_the_bev_count_failures_by_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = r#"objectives = ["electricity_ac_wh_per_km", "test_mass_kg"]
constraints = ["top_speed_kph"]
axes = [
  { path = "battery.series", values = [100, 105] },
  { path = "battery.parallel", from = 6, to = 7, step = 1 },
  { path = "motor.power_scale", values = [1.0, 1.2] },
  { path = "transmission.ratio", values = [6.0, 9.0] },
]"#;
    let file = sweep_file(tmp.path(), "bev_sweep.toml", "bev.toml", sweep);
    let line = run_ok(tmp.path(), &["sweep", file.to_str().unwrap(), "-o", "out"]);
    assert!(line.starts_with("16 designs, "), "{line}");
    let s = summary(&tmp.path().join("out"));
    let failures = s["failures"].as_object().unwrap();
    // 100 cells are not a multiple of the 7 modules; 9:1 cannot drive US06.
    assert_eq!(failures["invalid battery.modules"]["designs"], 8);
    assert!(
        failures.keys().any(|k| k.starts_with("not drivable: us06")),
        "{failures:?}"
    );
    assert_eq!(s["designs_failed"], 12);
    let front = read(tmp.path().join("out/front.csv"));
    assert!(front
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(1) == Some("105")));
}

#[test]
fn bad_sweeps_are_one_line_errors_naming_the_axis() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "hrv.toml",
            "engine.displacment_l",
            "values = [1.5]",
            "unknown field",
        ),
        (
            "hrv.toml",
            "motor.power_scale",
            "values = [1.5]",
            "unknown path",
        ),
        (
            "hrv.toml",
            "engine.displacement_l",
            "values = []",
            "no values",
        ),
        (
            "hrv.toml",
            "transmission.final_drive",
            "from = 3.0, to = 4.0, step = 0",
            "step must be positive",
        ),
        ("hrv.toml", "name", "values = [1]", "not a numeric field"),
        (
            "bev.toml",
            "battery.series",
            "values = [100.5]",
            "non-integer value 100.5",
        ),
    ];
    for (base, path, values, expected) in cases {
        let sweep = format!(
            "objectives = [\"energy_wh_per_km\"]\naxes = [{{ path = \"{path}\", {values} }}]"
        );
        let file = sweep_file(tmp.path(), "bad.toml", base, &sweep);
        let err = pevsize_error(tmp.path(), &["sweep", file.to_str().unwrap()]);
        assert!(
            err.contains(&format!("bad.toml: sweep.axes.{path}: ")),
            "{err}"
        );
        assert!(err.contains(expected), "{err}");
    }
    let sweep =
        "objectives = [\"fuel_economy\"]\naxes = [{ path = \"glider.crr\", values = [0.009] }]";
    let file = sweep_file(tmp.path(), "bad.toml", "hrv.toml", sweep);
    let err = pevsize_error(tmp.path(), &["sweep", file.to_str().unwrap()]);
    assert!(
        err.contains("sweep.objectives: unknown metric `fuel_economy`"),
        "{err}"
    );
    assert!(err.contains("accel_0_60_mph_s"), "{err}");
    let err = pevsize_error(
        tmp.path(),
        &["sweep", vehicle("bev.toml").to_str().unwrap()],
    );
    assert!(err.contains("no [sweep] table"), "{err}");
    let sweep = "objectives = [\"range_km\"]\naxes = []";
    let file = sweep_file(tmp.path(), "bad.toml", "bev.toml", sweep);
    let err = pevsize_error(tmp.path(), &["sweep", file.to_str().unwrap()]);
    assert!(err.contains("sweep.axes: name at least one axis"), "{err}");
}

#[test]
fn the_shipped_hrv_sweep_covers_displacement_without_drift() {
    let sweep = Sweep::from_file(&vehicle("hrv.toml")).unwrap();
    let displacement = &sweep.grid.axes[0];
    assert_eq!(displacement.path, "engine.displacement_l");
    let AxisValues::Float(litres) = &displacement.values else {
        panic!("{displacement:?}")
    };
    assert_eq!(litres.len(), 15);
    assert_eq!((litres[0], litres[14]), (1.0, 2.4));
    assert!(
        (1000..=5000).contains(&sweep.grid.size()),
        "{}",
        sweep.grid.size()
    );
    let last = sweep.design(sweep.grid.size() - 1).unwrap();
    assert!(last.test_mass_kg() > sweep.design(0).unwrap().test_mass_kg());
}

#[test]
fn a_phev_sweep_over_engine_motor_and_pack_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let small = r#"axes = [
  { path = "engine.displacement_l", values = [1.2, 1.6] },
  { path = "motor.power_scale", values = [0.8, 1.2] },
  { path = "battery.parallel", values = [1, 3] },
]"#;
    let file = sweep_file(tmp.path(), "phev_small.toml", "phev.toml", small);
    let line = run_ok(tmp.path(), &["sweep", file.to_str().unwrap(), "-o", "out"]);
    assert!(line.starts_with("8 designs, "), "{line}");
    let s = summary(&tmp.path().join("out"));
    assert_eq!(
        s["objectives"][0], "energy_wh_per_km",
        "inherits the shipped objectives"
    );
    assert!(s["designs_feasible"].as_u64().unwrap() > 0, "{s}");
    let front = read(tmp.path().join("out").join("front.csv"));
    let header = front.lines().next().unwrap();
    for column in [
        "battery.parallel",
        "uf_fuel_wh_per_km",
        "cs_fuel_wh_per_km",
        "electric_range_udds505_km",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "{column} missing from {header}"
        );
    }
    let rows: Vec<&str> = front.lines().skip(1).collect();
    assert!(
        !rows.is_empty() && rows.iter().all(|r| !r.contains(",,,")),
        "{front}"
    );
}

#[test]
fn a_design_that_misses_much_of_the_trace_is_a_counted_failure_not_a_front_member() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = r#"objectives = ["energy_wh_per_km"]
constraints = []
axes = [
  { path = "battery.series", values = [15, 105] },
  { path = "battery.parallel", values = [1] },
  { path = "battery.modules", values = [1] },
]"#;
    let file = sweep_file(tmp.path(), "packs.toml", "bev_6to1.toml", grid);
    run_ok(tmp.path(), &["sweep", file.to_str().unwrap(), "-o", "out"]);
    let s = summary(&tmp.path().join("out"));
    let reasons: Vec<&String> = s["failures"].as_object().unwrap().keys().collect();
    assert!(
        reasons
            .iter()
            .any(|r| r.starts_with("misses over 5 % of the wheel energy")),
        "{reasons:?}"
    );
    let front = read(tmp.path().join("out").join("front.csv"));
    assert_eq!(front.lines().count(), 2, "only the 105s pack: {front}");
    assert!(
        front.lines().nth(1).unwrap().starts_with("1,105,"),
        "{front}"
    );
}

#[test]
fn a_sweep_under_a_custom_procedure_constrains_any_metric() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("city_highway.toml");
    let text = format!(
        "extends = {:?}\n\n[procedure]\ncycles = [{{ cycle = \"udds\", weight = 0.55 }}, {{ cycle = \"hwfet\", weight = 0.45 }}]\n\n\
         [requirements]\nchecks = [{{ metric = \"mpg\", min = 22.5 }}]\n\n[sweep]\n\
         objectives = [\"fuel_wh_per_km\", \"accel_0_60_mph_s\"]\n\
         constraints = [\"mpg\", {{ metric = \"mpg_hwfet\", min = 25.0 }}]\n\
         axes = [{{ path = \"engine.displacement_l\", values = [1.0, 1.4, 1.8, 2.4] }}, {{ path = \"transmission.final_drive\", values = [3.5, 4.7] }}]\n",
        vehicle("hrv.toml").display().to_string()
    );
    fs::write(&path, text).unwrap();
    run_ok(
        tmp.path(),
        &["sweep", path.to_str().unwrap(), "-o", "out", "--all"],
    );
    let all = read(tmp.path().join("out/all.csv"));
    let header: Vec<&str> = all.lines().next().unwrap().split(',').collect();
    assert!(
        header.contains(&"req_mpg") && header.contains(&"req_mpg_hwfet"),
        "{header:?}"
    );
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (mpg, feasible, req) = (col("mpg"), col("feasible"), col("req_mpg"));
    let mut feasible_count = 0;
    for line in all.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let value: f64 = f[mpg].parse().unwrap();
        assert_eq!(f[req] == "pass", value >= 22.5, "{line}");
        if f[feasible] == "true" {
            feasible_count += 1;
            assert!(value >= 22.5, "{line}");
        }
    }
    assert!(feasible_count > 0 && feasible_count < 8, "{all}");
    // The weighted figures are the 55/45 weighting of the two cycles.
    let car = pevsize::Vehicle::from_file(&path).unwrap();
    let report = pevsize::evaluate(&car).unwrap();
    let (udds, hwfet) = (&report.cycles[0].1, &report.cycles[1].1);
    let weighted = report.weighted.as_ref().unwrap();
    let by_hand = 0.55 * udds.energy_wh_per_km + 0.45 * hwfet.energy_wh_per_km;
    assert!((weighted.energy_wh_per_km - by_hand).abs() < 1e-9 * by_hand);
}
