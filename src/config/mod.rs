//! Vehicle files (TOML): loading with `extends`, strict keys, validation,
//! and the file schema types that build the runtime types.
//!
//! A vehicle file is a set of tables (`[glider]`, `[simulation]`, the
//! component tables, `[procedure]`, `[requirements]`, `[sweep]`). Unknown
//! keys are rejected; every value is validated with a message naming the file
//! and the dotted key. A file may say `extends = "base.toml"` (relative to
//! the file, or absolute): its tables are merged key by key over the base
//! file's, recursively; chains work and cycles are an error.
//!
//! [`vehicle::VehicleSpec`] is the whole file as written;
//! [`components`] holds the component tables; [`parameters`] resolves the
//! dotted paths a sweep varies to typed setters on the spec.

pub mod components;
pub mod engine;
pub mod glider;
pub mod measured;
pub mod motor;
pub mod parameters;
pub mod vehicle;

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::{Error, Result};
use crate::vehicle::Vehicle;
use vehicle::VehicleSpec;

/// Loads and validates a vehicle file (following `extends`).
pub fn load_vehicle(path: &Path) -> Result<Vehicle> {
    let table = load_table(path)?;
    vehicle_from_table(&file_stem(path), table).map_err(|e| e.in_file(path.display().to_string()))
}

/// Builds a vehicle from an already merged table (file paths in it, such as
/// `battery.cell`, resolved as [`load_table`] does); `default_name` is used
/// when the table has no `name`.
pub fn vehicle_from_table(default_name: &str, table: toml::Table) -> Result<Vehicle> {
    let spec: VehicleSpec = from_table(table)?;
    spec.build(default_name, Some(Path::new(".")))
}

/// Key naming the base file of a vehicle file.
pub const EXTENDS_KEY: &str = "extends";

/// A file's default display name: its name without extension (`vehicle`
/// when it has none).
pub fn file_stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "vehicle".into(), |s| s.to_string_lossy().into_owned())
}

/// Reads a vehicle file and every file it extends into one merged table.
pub fn load_table(path: &Path) -> Result<toml::Table> {
    load_chain(path, &mut Vec::new())
}

fn load_chain(path: &Path, visiting: &mut Vec<PathBuf>) -> Result<toml::Table> {
    let shown = path.display().to_string();
    let canonical = path.canonicalize().map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if visiting.contains(&canonical) {
        return Err(
            Error::invalid(EXTENDS_KEY, "files extend each other in a cycle").in_file(shown),
        );
    }
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut table = parse_table(&text).map_err(|e| e.in_file(shown.clone()))?;
    resolve_paths(&mut table, path.parent().unwrap_or(Path::new(".")));
    let Some(base) = table.remove(EXTENDS_KEY) else {
        return Ok(table);
    };
    let base = base.as_str().ok_or_else(|| {
        Error::invalid(EXTENDS_KEY, "must be a file path string").in_file(shown.clone())
    })?;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    visiting.push(canonical);
    let mut merged = load_chain(&base_path, visiting).map_err(|e| match e {
        Error::Io { .. } => {
            Error::invalid(EXTENDS_KEY, format!("cannot read base file: {e}")).in_file(shown)
        }
        other => other,
    })?;
    visiting.pop();
    merge_into(&mut merged, table);
    Ok(merged)
}

/// Dotted keys whose string values are file paths relative to the file that
/// gives them.
pub const PATH_KEYS: [&[&str]; 5] = [
    &["battery", "cell"],
    &["engine", "fuel_map"],
    &["engine", "full_load"],
    &["motor", "efficiency_map"],
    &["motor", "max_torque"],
];

/// Replaces the paths of a merged table's data files (cell, maps, curves;
/// already resolved, as by [`load_table`]) by the files' contents, so that
/// building the vehicle reads no file — a sweep builds one per design — and
/// a hash of the table covers the data, not their paths.
pub fn inline_files(table: &mut toml::Table) -> Result<()> {
    use measured::{read_curve, read_grid, ENGINE_QUANTITIES, MOTOR_QUANTITIES};
    inline_file(table, ["battery", "cell"], |path| {
        load_table(path).map_err(|e| {
            Error::invalid(
                "battery.cell",
                format!("cannot read cell file {}: {e}", path.display()),
            )
        })
    })?;
    inline_file(table, ["engine", "fuel_map"], |path| {
        to_table(&read_grid(path, &ENGINE_QUANTITIES)?)
    })?;
    inline_file(table, ["engine", "full_load"], |path| {
        to_table(&read_curve(path)?)
    })?;
    inline_file(table, ["motor", "efficiency_map"], |path| {
        to_table(&read_grid(path, &MOTOR_QUANTITIES)?)
    })?;
    inline_file(table, ["motor", "max_torque"], |path| {
        to_table(&read_curve(path)?)
    })
}

/// Replaces the string at `[table_key, key]` by `read` of that path.
fn inline_file(
    table: &mut toml::Table,
    [table_key, key]: [&str; 2],
    read: impl FnOnce(&Path) -> Result<toml::Table>,
) -> Result<()> {
    let Some(toml::Value::Table(component)) = table.get_mut(table_key) else {
        return Ok(());
    };
    let Some(toml::Value::String(path)) = component.get(key) else {
        return Ok(());
    };
    let data = read(Path::new(path))?;
    component.insert(key.into(), toml::Value::Table(data));
    Ok(())
}

fn to_table(data: &impl serde::Serialize) -> Result<toml::Table> {
    toml::Table::try_from(data)
        .map_err(|e| Error::invalid("file", format!("cannot inline the data: {e}")))
}

/// Makes the relative paths under [`PATH_KEYS`] and the cycle files of
/// `procedure.cycles` relative to `dir` instead, so that they survive merging
/// tables from files in other folders.
fn resolve_paths(table: &mut toml::Table, dir: &Path) {
    resolve_key_paths(table, dir);
    let cycles = table
        .get_mut("procedure")
        .and_then(|p| p.get_mut("cycles"))
        .and_then(|c| c.as_array_mut());
    for entry in cycles.into_iter().flatten() {
        if let Some(toml::Value::String(cycle)) = entry.get_mut("cycle") {
            let is_file = cycle.parse::<crate::cycle::StandardCycle>().is_err();
            if is_file && Path::new(cycle.as_str()).is_relative() {
                *cycle = dir.join(cycle.as_str()).display().to_string();
            }
        }
    }
}

fn resolve_key_paths(table: &mut toml::Table, dir: &Path) {
    for key in PATH_KEYS {
        let Some((last, parents)) = key.split_last() else {
            continue;
        };
        let mut node = Some(&mut *table);
        for part in parents {
            node = node
                .and_then(|t| t.get_mut(*part))
                .and_then(|v| v.as_table_mut());
        }
        if let Some(toml::Value::String(value)) = node.and_then(|t| t.get_mut(*last)) {
            if Path::new(value.as_str()).is_relative() {
                *value = dir.join(value.as_str()).display().to_string();
            }
        }
    }
}

/// Parses TOML text into a table, with a 1-based line and column on errors.
pub fn parse_table(text: &str) -> Result<toml::Table> {
    text.parse::<toml::Table>()
        .map_err(|e| toml_error(text, &e))
}

fn toml_error(text: &str, error: &toml::de::Error) -> Error {
    let offset = error.span().map_or(0, |s| s.start).min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    Error::Toml {
        line,
        column,
        message: error.message().trim().to_string(),
    }
}

/// Merges `overlay` over `base` key by key: tables recursively, any other
/// value (arrays included) replaced. A table whose `model` differs from the
/// base table's (`willans` when absent) replaces it whole: the keys of one
/// component model mean nothing to another.
pub fn merge_into(base: &mut toml::Table, overlay: toml::Table) {
    for (key, value) in overlay {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(base_table)), toml::Value::Table(overlay_table))
                if same_model(base_table, &overlay_table) =>
            {
                merge_into(base_table, overlay_table)
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// Whether `overlay` keeps the component model of `base` (it names none,
/// or the same).
fn same_model(base: &toml::Table, overlay: &toml::Table) -> bool {
    const KEY: &str = "model";
    let default = toml::Value::String(measured::ModelKind::default().name().into());
    overlay
        .get(KEY)
        .is_none_or(|model| model == base.get(KEY).unwrap_or(&default))
}

/// Deserialises a merged table into `T`, naming the dotted key on errors.
pub fn from_table<T: DeserializeOwned>(table: toml::Table) -> Result<T> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let field = e.path().to_string();
        let message = e.into_inner().message().trim().to_string();
        if field == "." {
            Error::invalid("file", message)
        } else {
            Error::invalid(field, message)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_replaces_leaves_and_keeps_the_rest() {
        let mut base = parse_table("[a]\nx = 1\ny = [1, 2]\n[b]\nz = 3\n").unwrap();
        merge_into(&mut base, parse_table("[a]\ny = [5]\n").unwrap());
        assert_eq!(base["a"]["x"].as_integer(), Some(1));
        assert_eq!(base["a"]["y"].as_array().unwrap().len(), 1);
        assert_eq!(base["b"]["z"].as_integer(), Some(3));
    }

    #[test]
    fn a_table_of_another_model_replaces_the_base_table() {
        let mut base = parse_table("[engine]\ne = [1.0]\nidle_rpm = 750.0\n").unwrap();
        merge_into(
            &mut base,
            parse_table("[engine]\nidle_rpm = 800.0\n").unwrap(),
        );
        assert!(base["engine"].get("e").is_some());
        let map = "[engine]\nmodel = \"map\"\nidle_rpm = 700.0\n";
        merge_into(&mut base, parse_table(map).unwrap());
        assert!(base["engine"].get("e").is_none());
        assert_eq!(base["engine"]["idle_rpm"].as_float(), Some(700.0));
        let again = "[engine]\nmodel = \"map\"\nfuel_map = \"m.csv\"\n";
        merge_into(&mut base, parse_table(again).unwrap());
        assert_eq!(base["engine"]["idle_rpm"].as_float(), Some(700.0));
    }

    #[test]
    fn syntax_errors_carry_line_and_column() {
        let err = parse_table("[glider]\nmass_kg = = 3\n")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("line 2, column"), "{err}");
    }
}
