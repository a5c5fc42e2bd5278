//! Vehicle files (TOML): loading with `extends`, strict keys, validation,
//! and the file schema types that build the runtime types.
//!
//! A vehicle file is a set of tables (`[glider]`, `[simulation]`, the
//! component tables, `[procedure]`, `[requirements]`, `[sweep]`). Unknown
//! keys are rejected; every value is validated with a message naming the file
//! and the dotted key. A file may say `extends = "base.toml"` (relative to
//! the file, or absolute): its tables are merged key by key over the base
//! file's, recursively; chains work (up to [`MAX_EXTENDS_DEPTH`] files) and
//! cycles are an error. Every input file is read by [`read_text`]: a regular
//! file of at most [`MAX_FILE_BYTES`].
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

use std::collections::HashSet;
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

/// Builds a vehicle from TOML text that is no file: `extends` is not
/// followed, and a file it names (a cell) must have an absolute path.
pub fn vehicle_from_text(text: &str) -> Result<Vehicle> {
    let spec: VehicleSpec = from_table(parse_table(text)?)?;
    spec.build("vehicle", None)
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

/// Largest input file read, bytes (16 MiB): far above any vehicle, cell or
/// cycle file, far below what would exhaust memory.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Longest `extends` chain, files: real chains are a handful deep.
pub const MAX_EXTENDS_DEPTH: usize = 64;

/// Reads an input file as UTF-8 text: a regular file (following symlinks)
/// of at most [`MAX_FILE_BYTES`]. Every input file is read through here.
pub fn read_text(path: &Path) -> Result<String> {
    let io_error = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let kind = std::fs::metadata(path).map_err(io_error)?.file_type();
    if !kind.is_file() {
        return Err(io_error(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("is not a regular file (it is {})", file_kind(kind)),
        )));
    }
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(
            std::fs::File::open(path).map_err(io_error)?,
            MAX_FILE_BYTES + 1,
        ),
        &mut bytes,
    )
    .map_err(io_error)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(io_error(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("is larger than {} MiB", MAX_FILE_BYTES >> 20),
        )));
    }
    String::from_utf8(bytes).map_err(|_| {
        io_error(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "is not UTF-8 text",
        ))
    })
}

/// [`read_text`] for the file `path` named by `key` of another file, a
/// `what` (`cell file`): errors name the key and say why the file cannot be
/// read.
pub fn read_text_for(key: &str, what: &str, path: &Path) -> Result<String> {
    read_text(path).map_err(|e| match e {
        Error::Io { path, source } => Error::invalid(
            key,
            format!("cannot read {what} {}: {source}", path.display()),
        ),
        other => other,
    })
}

fn file_kind(kind: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_fifo() {
            return "a named pipe";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a folder"
    } else {
        "not a file"
    }
}

/// Reads a vehicle file and every file it extends into one merged table.
///
/// The chain is followed in a loop (no recursion), at most
/// [`MAX_EXTENDS_DEPTH`] files deep; a file met twice is a cycle.
pub fn load_table(path: &Path) -> Result<toml::Table> {
    let mut chain = Vec::new(); // the file first, then its bases
    let mut seen = HashSet::new();
    let mut current = path.to_path_buf();
    let mut table = read_table(path, &read_text(path)?)?;
    loop {
        let shown = current.display().to_string();
        let canonical = current.canonicalize().map_err(|source| Error::Io {
            path: current.clone(),
            source,
        })?;
        if !seen.insert(canonical) {
            return Err(
                Error::invalid(EXTENDS_KEY, "files extend each other in a cycle").in_file(shown),
            );
        }
        let base = base_path(&current, &mut table).map_err(|e| e.in_file(shown.clone()))?;
        chain.push(table);
        let Some(base) = base else {
            break;
        };
        if chain.len() == MAX_EXTENDS_DEPTH {
            return Err(Error::invalid(
                EXTENDS_KEY,
                format!("the chain of base files is more than {MAX_EXTENDS_DEPTH} files deep"),
            )
            .in_file(shown));
        }
        let text = read_text_for(EXTENDS_KEY, "base file", &base).map_err(|e| e.in_file(shown))?;
        table = read_table(&base, &text)?;
        current = base;
    }
    let mut merged = toml::Table::new();
    for overlay in chain.into_iter().rev() {
        merge_into(&mut merged, overlay);
    }
    Ok(merged)
}

/// Parses the file `path` (read as `text`), its relative paths resolved.
fn read_table(path: &Path, text: &str) -> Result<toml::Table> {
    let mut table = parse_table(text).map_err(|e| e.in_file(path.display().to_string()))?;
    resolve_paths(&mut table, path.parent().unwrap_or(Path::new(".")));
    Ok(table)
}

/// Takes the `extends` key out of the table of file `path`: the base file's
/// path, relative to `path`'s folder.
fn base_path(path: &Path, table: &mut toml::Table) -> Result<Option<PathBuf>> {
    let Some(base) = table.remove(EXTENDS_KEY) else {
        return Ok(None);
    };
    let base = base
        .as_str()
        .ok_or_else(|| Error::invalid(EXTENDS_KEY, "must be a file path string"))?;
    Ok(Some(path.parent().unwrap_or(Path::new(".")).join(base)))
}

/// Dotted keys whose string values are file paths relative to the file that
/// gives them.
pub(crate) const PATH_KEYS: [&[&str]; 5] = [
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
        let text = read_text_for("battery.cell", "cell file", path)?;
        parse_table(&text).map_err(|e| {
            Error::invalid("battery.cell", format!("cell file {}: {e}", path.display()))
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
        message: crate::error::escaped(error.message().trim().to_string()),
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

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn only_regular_files_of_bounded_size_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let message = |path: &Path| {
            let Err(Error::Io { source, .. }) = read_text(path) else {
                panic!("{} should not be read", path.display())
            };
            source.to_string()
        };
        assert_eq!(
            message(Path::new("/dev/zero")),
            "is not a regular file (it is a character device)"
        );
        assert_eq!(
            message(dir.path()),
            "is not a regular file (it is a folder)"
        );
        let big = dir.path().join("big.toml");
        std::fs::File::create(&big)
            .unwrap()
            .set_len(MAX_FILE_BYTES + 1)
            .unwrap();
        assert_eq!(message(&big), "is larger than 16 MiB");
        std::fs::write(&big, b"a = \"\xff\"").unwrap();
        assert_eq!(message(&big), "is not UTF-8 text");
        let fine = write(dir.path(), "fine.toml", "a = 1\n");
        assert_eq!(read_text(&fine).unwrap(), "a = 1\n");
    }

    #[test]
    fn a_base_file_that_is_a_device_is_named_under_extends() {
        let dir = tempfile::tempdir().unwrap();
        let car = write(dir.path(), "car.toml", "extends = \"/dev/zero\"\n");
        let err = load_table(&car).unwrap_err().to_string();
        assert!(err.ends_with("car.toml"), "{err}");
        let Err(Error::InFile { source, .. }) = load_table(&car) else {
            panic!()
        };
        assert_eq!(
            source.to_string(),
            "extends: cannot read base file /dev/zero: is not a regular file (it is a character device)"
        );
    }

    #[test]
    fn extends_chains_are_merged_in_order_and_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let depth = MAX_EXTENDS_DEPTH;
        for i in 0..depth {
            let base = if i + 1 < depth {
                format!("extends = \"f{}.toml\"\n", i + 1)
            } else {
                String::new()
            };
            write(
                dir.path(),
                &format!("f{i}.toml"),
                &format!("{base}[a]\nx{i} = {i}\ny = {i}\n"),
            );
        }
        let table = load_table(&dir.path().join("f0.toml")).unwrap();
        assert_eq!(
            table["a"]["y"].as_integer(),
            Some(0),
            "the nearest file wins"
        );
        assert_eq!(table["a"]["x63"].as_integer(), Some(63));
        write(dir.path(), "deeper.toml", "extends = \"f0.toml\"\n");
        let Err(Error::InFile { file, source }) = load_table(&dir.path().join("deeper.toml"))
        else {
            panic!()
        };
        assert!(file.ends_with("f62.toml"), "{file}");
        assert_eq!(
            source.to_string(),
            "extends: the chain of base files is more than 64 files deep"
        );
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
