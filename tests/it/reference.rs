//! docs/vehicle-file.md and the loader cannot drift apart: every key the
//! reference lists is accepted by the loader with the type the reference
//! gives it; every key the loader accepts (asked of the loader itself, by
//! a key it does not know) and every settable numeric parameter is listed;
//! so are the procedure presets and the standard cycles.

use std::fs;

use pevsize::config::parameters::{ValueKind, PARAMETERS};
use pevsize::config::{self, load_table};
use pevsize::toml::{Table, Value};

use crate::common::{root, vehicle};

/// The reference, relative to the repository root.
const REFERENCE: &str = "docs/vehicle-file.md";

/// The header of the reference's key tables.
const HEADER: &str = "| key | type | unit | default | meaning |";

/// A key the reference lists: its dotted path (`a[].b` for the keys of
/// the tables in array `a`) and its type as written.
#[derive(Debug)]
struct Key {
    path: String,
    kind: String,
}

fn reference() -> String {
    fs::read_to_string(root().join(REFERENCE)).unwrap()
}

/// Every row of every key table of the reference.
fn keys() -> Vec<Key> {
    let text = reference();
    let mut keys = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line != HEADER {
            continue;
        }
        lines.next(); // |---|…
        for row in lines.by_ref().take_while(|l| l.starts_with('|')) {
            let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(cells.len(), 5, "{REFERENCE}: a row has 5 cells: {row}");
            let path = cells[0].split('`').nth(1).expect("the key in backticks");
            keys.push(Key {
                path: path.to_string(),
                kind: cells[1].replace('`', ""),
            });
        }
    }
    assert!(keys.len() > 100, "{REFERENCE}: {} keys", keys.len());
    keys
}

/// An entry of each array of tables, complete enough that only the key
/// set in it decides whether it is accepted.
fn array_entry(array: &str) -> Value {
    let entry = match array {
        "procedure.cycles" => r#"{ cycle = "udds", weight = 1.0 }"#,
        "requirements.checks" | "sweep.constraints" => r#"{ metric = "mpg", max = 1.0 }"#,
        "sweep.axes" => r#"{ path = "engine.displacement_l", values = [1.8] }"#,
        other => panic!("no entry for the array `{other}`"),
    };
    config::parse_table(&format!("entry = {entry}")).unwrap()["entry"].clone()
}

/// Sets `path` (`a.b`, `a[].b`: `b` in the one entry of array `a`) in
/// `table` to `value`, making the tables and entries on the way.
fn set(table: &mut Table, path: &str, value: Value) {
    let (parents, last) = path.rsplit_once('.').map_or(("", path), |(p, l)| (p, l));
    let mut node = table;
    let mut walked = String::new();
    for part in parents.split('.').filter(|p| !p.is_empty()) {
        let name = part.trim_end_matches("[]");
        walked = if walked.is_empty() {
            name.to_string()
        } else {
            format!("{walked}.{name}")
        };
        let slot = if part.ends_with("[]") {
            node.insert(name.into(), Value::Array(vec![array_entry(&walked)]));
            &mut node.get_mut(name).unwrap().as_array_mut().unwrap()[0]
        } else {
            if !node.get(name).is_some_and(Value::is_table) {
                node.insert(name.into(), Value::Table(Table::new()));
            }
            node.get_mut(name).unwrap()
        };
        node = slot.as_table_mut().unwrap();
    }
    node.insert(last.into(), value);
}

/// The value the entry of [`array_entry`] gives the key `path` (`a[].b`).
fn entry_value(path: &str) -> Option<Value> {
    let (array, key) = path.split_once("[].")?;
    array_entry(array).get(key).cloned()
}

/// Values of the type `kind` as the reference writes it.
fn samples(path: &str, kind: &str) -> Vec<Value> {
    if kind.starts_with('"') {
        return kind
            .split(" or ")
            .map(|choice| Value::String(choice.trim_matches('"').to_string()))
            .collect();
    }
    let array = |items: Vec<Value>| Value::Array(items);
    match kind {
        "float" => vec![Value::Float(1.5)],
        "integer" => vec![Value::Integer(2)],
        "bool" => vec![Value::Boolean(true)],
        "string" => vec![entry_value(path).unwrap_or_else(|| Value::String("x".into()))],
        "[float]" => vec![array(vec![Value::Float(1.0), Value::Float(2.0)])],
        "[[float]]" => vec![array(vec![array(vec![
            Value::Float(1.0),
            Value::Float(2.0),
        ])])],
        "[string]" => vec![array(vec![Value::String("x".into())])],
        "[table]" => vec![array(vec![array_entry(path)])],
        "table" => vec![Value::Table(Table::new())],
        "string or table" => vec![Value::String("x".into()), Value::Table(Table::new())],
        "[string or table]" => vec![array(vec![Value::String("x".into()), array_entry(path)])],
        other => panic!("{REFERENCE}: `{path}` has the type `{other}`, not one of its legend"),
    }
}

/// The shipped file whose tables a key belongs with.
fn base_file(path: &str) -> &'static str {
    let electrified = ["motor.", "battery.", "electrical.", "hybrid."];
    if electrified.iter().any(|t| path.starts_with(t)) {
        "phev.toml"
    } else {
        "hrv.toml"
    }
}

/// Loads `table` as the vehicle, or as the sweep for `sweep.` keys: the
/// error message, if any.
fn load(path: &str, table: Table) -> Option<String> {
    let result = if path.split('.').next() == Some("sweep") {
        pevsize::sweep::Sweep::from_table("t", table).map(|_| ())
    } else {
        config::vehicle_from_table("t", table).map(|_| ())
    };
    result.err().map(|e| e.to_string())
}

/// Messages of the readers that say a key or its type is wrong (other
/// errors — a value out of range, a missing sibling — are not the
/// reference's business).
const REJECTIONS: [&str; 4] = [
    "unknown field",
    "invalid type",
    "unknown variant",
    "did not match any variant",
];

#[test]
fn every_key_in_the_reference_is_accepted_with_its_type() {
    let mut rejected = Vec::new();
    for key in keys() {
        if key.path == config::EXTENDS_KEY {
            continue; // read before the tables: the next test
        }
        for value in samples(&key.path, &key.kind) {
            let mut table = load_table(&vehicle(base_file(&key.path))).unwrap();
            set(&mut table, &key.path, value.clone());
            if let Some(message) = load(&key.path, table) {
                if REJECTIONS.iter().any(|r| message.contains(r)) {
                    rejected.push(format!("{} = {value}: {message}", key.path));
                }
            }
        }
    }
    assert!(
        rejected.is_empty(),
        "{REFERENCE} lists keys the loader rejects:\n{}",
        rejected.join("\n")
    );
}

/// Names quoted in backticks after "expected" in a reader's message.
fn expected_names(message: &str) -> Vec<String> {
    let (_, expected) = message.split_once("expected").expect("what it expects");
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(String::from)
        .collect()
}

#[test]
fn every_choice_the_loader_accepts_is_in_the_reference() {
    let mut checked = 0;
    for key in keys().iter().filter(|k| k.kind.starts_with('"')) {
        let mut table = load_table(&vehicle(base_file(&key.path))).unwrap();
        set(&mut table, &key.path, Value::String("__probe__".into()));
        let message = load(&key.path, table).expect("an unknown choice is an error");
        assert!(message.contains("unknown variant `__probe__`"), "{message}");
        let listed: Vec<String> = samples(&key.path, &key.kind)
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        assert_eq!(listed, expected_names(&message), "{}", key.path);
        checked += 1;
    }
    assert!(checked >= 5, "{checked} choice keys");
}

#[test]
fn extends_is_a_key_of_the_reference_that_the_loader_follows() {
    assert!(keys()
        .iter()
        .any(|k| k.path == config::EXTENDS_KEY && k.kind == "string"));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("lighter.toml");
    let base = vehicle("hrv.toml").display().to_string();
    fs::write(
        &file,
        format!("extends = {base:?}\n[glider]\nmass_kg = 1400.0\n"),
    )
    .unwrap();
    let car = config::load_vehicle(&file).unwrap();
    assert_eq!(car.glider.mass_kg, 1400.0);
    assert_eq!(car.name, "HR-V R18A 6MT");
}

/// The field names the reader of the table at `path` (in the shipped
/// `file`) expects, from its message about a key it does not know.
fn fields_of(file: &str, path: &str) -> Vec<String> {
    let probe = "__probe__";
    let mut table = load_table(&vehicle(file)).unwrap();
    let key = if path.is_empty() {
        probe.to_string()
    } else {
        format!("{path}.{probe}")
    };
    set(&mut table, &key, Value::Integer(1));
    let message = load(path, table).unwrap_or_else(|| panic!("{key} accepted"));
    assert!(
        message.contains(&format!("unknown field `{probe}`")),
        "{key}: {message}"
    );
    expected_names(&message)
}

/// Value columns the one map reader parses for engines and motors alike,
/// refused for the other machine (the next test): not keys of its table.
const OTHER_MACHINES_COLUMNS: [&str; 4] = [
    "engine.fuel_map.efficiency",
    "engine.fuel_map.electrical_power_w",
    "motor.efficiency_map.fuel_g_per_s",
    "motor.efficiency_map.bsfc_g_per_kwh",
];

#[test]
fn a_map_with_the_other_machines_column_is_refused() {
    let grid = |column: &str| {
        format!(
            "{{ speed_rpm = [0.0, 7000.0], torque_nm = [-100.0, 100.0], {column} = [[1.0, 1.0], [1.0, 1.0]] }}"
        )
    };
    for path in OTHER_MACHINES_COLUMNS {
        let (table, column) = path.rsplit_once('.').unwrap();
        let (machine, map) = table.split_once('.').unwrap();
        let (file, overlay) = if machine == "engine" {
            (
                "hrv_map.toml",
                format!("[engine]\n{map} = {}", grid(column)),
            )
        } else {
            let curve = "{ speed_rpm = [0.0, 7000.0], max_torque_nm = [100.0, 100.0] }";
            let motor = format!(
                "model = \"map\"\n{map} = {}\nmax_torque = {curve}",
                grid(column)
            );
            ("phev.toml", format!("[motor]\n{motor}"))
        };
        let mut base = load_table(&vehicle(file)).unwrap();
        if machine == "motor" {
            base.remove("motor");
        }
        config::merge_into(&mut base, config::parse_table(&overlay).unwrap());
        let message = load(path, base).expect("refused");
        assert!(
            message.contains(table) && message.contains("value column"),
            "{path}: {message}"
        );
    }
}

#[test]
fn every_key_the_loader_accepts_is_in_the_reference() {
    let listed: Vec<String> = keys().into_iter().map(|k| k.path).collect();
    let documented = |path: &str| {
        OTHER_MACHINES_COLUMNS.contains(&path)
            || listed.iter().any(|k| {
                k == path
                    || k.starts_with(&format!("{path}."))
                    || k.starts_with(&format!("{path}[]"))
            })
    };
    let tables = [
        ("hrv.toml", ""),
        ("hrv.toml", "powertrain"),
        ("hrv.toml", "glider"),
        ("hrv.toml", "glider.road_load"),
        ("hrv.toml", "simulation"),
        ("hrv.toml", "engine"),
        ("hrv.toml", "engine.reference"),
        ("hrv.toml", "engine.fuel_map"),
        ("hrv.toml", "engine.full_load"),
        ("hrv.toml", "transmission"),
        ("hrv.toml", "fuel"),
        ("hrv.toml", "procedure"),
        ("hrv.toml", "procedure.cycles[]"),
        ("hrv.toml", "requirements"),
        ("hrv.toml", "requirements.checks[]"),
        ("phev.toml", "motor"),
        ("phev.toml", "motor.efficiency_map"),
        ("phev.toml", "motor.max_torque"),
        ("phev.toml", "battery"),
        ("phev.toml", "battery.cell"),
        ("phev.toml", "electrical"),
        ("phev.toml", "hybrid"),
        ("hrv.toml", "sweep"),
        ("hrv.toml", "sweep.axes[]"),
    ];
    let mut missing = Vec::new();
    for (file, table) in tables {
        let fields = fields_of(file, table);
        assert!(!fields.is_empty(), "{table}: no fields read");
        for field in fields {
            let path = if table.is_empty() {
                field
            } else {
                format!("{table}.{field}")
            };
            if !documented(&path) {
                missing.push(path);
            }
        }
    }
    assert!(
        missing.is_empty(),
        "{REFERENCE} does not list: {}",
        missing.join(", ")
    );
}

#[test]
fn every_parameter_a_sweep_can_set_is_in_the_reference_with_its_type() {
    let listed = keys();
    for parameter in PARAMETERS {
        let key = listed
            .iter()
            .find(|k| k.path == parameter.path)
            .unwrap_or_else(|| panic!("{REFERENCE} does not list `{}`", parameter.path));
        let kind = match parameter.kind {
            ValueKind::Real => "float",
            ValueKind::Integer => "integer",
        };
        assert_eq!(key.kind, kind, "{}", parameter.path);
    }
}

#[test]
fn the_reference_names_every_preset_and_standard_cycle() {
    let text = reference();
    let names = pevsize::procedure::PRESETS
        .iter()
        .copied()
        .chain(pevsize::StandardCycle::ALL.iter().map(|c| c.name()));
    for name in names {
        assert!(
            text.contains(&format!("`{name}`")),
            "{REFERENCE} does not name `{name}`"
        );
    }
}

/// The car written from the reference alone: its engine meets the torque
/// its full-load pressure was calibrated to by the reference's formula,
/// and it drives the whole procedure.
#[test]
fn the_car_written_from_the_reference_meets_its_calibration() {
    use pevsize::components::engine::Engine;
    let car = pevsize::Vehicle::from_file(&vehicle("example_compact.toml")).unwrap();
    let Some(pevsize::powertrain::AnyPowertrain::Conventional(pt)) = &car.powertrain else {
        panic!("a conventional car");
    };
    let peaks = pt.engine.peaks();
    crate::common::assert_rel("peak torque, N·m", peaks.torque_nm, 145.0, 2e-3);
    // Near c_m = 10.6 m/s with the 89.4 mm stroke, as the reference says.
    let c_m = 0.0894 * peaks.torque_speed_radps / std::f64::consts::PI;
    assert!((c_m - 10.6).abs() < 0.1, "{c_m}");
    let report = pevsize::evaluate(&car).unwrap();
    assert!(report
        .cycles
        .iter()
        .all(|(_, c)| c.drivable && c.trace_miss_steps == 0));
    assert!(car.warnings().is_empty(), "{:?}", car.warnings());
}
