//! Measured data files: engine and motor maps, full-load and torque-envelope
//! curves, coast-down logs; and [`Source`], a file path or the same data
//! inline in the vehicle file.
//!
//! * A map is CSV with `speed_rpm`, `torque_nm` and one value column — an
//!   engine's `fuel_g_per_s` or `bsfc_g_per_kwh`, a motor's `efficiency` or
//!   `electrical_power_w` ([`GridQuantity`]). For a map model the rows must
//!   form a rectangular grid (every speed with every torque, in any order);
//!   for a fit they may be scattered. Other columns are ignored, so a
//!   `pevsize map` export reads as is. Inline, a grid is
//!   `{ speed_rpm = [..], torque_nm = [..], fuel_g_per_s = [[..], ..] }`
//!   with one row of values per speed.
//! * A curve is CSV `speed_rpm,max_torque_nm` with increasing speeds, or
//!   inline `{ speed_rpm = [..], max_torque_nm = [..] }`.
//! * A coast-down log is CSV with `time_s`, one of `speed_mps`, `speed_kph`,
//!   `speed_mph`, and optionally `run` (rows of a run are consecutive).
//!
//! Lines starting with `#` are comments. Errors name the file and the line,
//! or the key and the grid point.

use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::de::{self, DeserializeOwned, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Error, Result};
use crate::fit::coastdown::CoastdownRun;
use crate::fit::MapSample;
use crate::table::{Table1D, Table2D};
use crate::units::{MPS_PER_KPH, MPS_PER_MPH, RADPS_PER_RPM};

/// Data given as a file path (relative to the vehicle file) or inline.
#[derive(Debug, Clone, PartialEq)]
pub enum Source<T> {
    /// A file.
    File(PathBuf),
    /// The data, inline.
    Inline(T),
}

/// Data a [`Source`] can hold: how error messages call it.
pub trait SourceData: DeserializeOwned {
    /// What the data is, for messages (`cell`, `map`, `curve`).
    const WHAT: &'static str;
}

impl<'de, T: SourceData> Deserialize<'de> for Source<T> {
    // Hand-written rather than `#[serde(untagged)]`: an untagged enum reports
    // only "did not match any variant", losing the bad key of an inline table.
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct SourceVisitor<T>(PhantomData<T>);

        impl<'de, T: SourceData> Visitor<'de> for SourceVisitor<T> {
            type Value = Source<T>;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a {0} file path or an inline {0} table", T::WHAT)
            }

            fn visit_str<E: de::Error>(self, path: &str) -> Result<Source<T>, E> {
                Ok(Source::File(PathBuf::from(path)))
            }

            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Source<T>, A::Error> {
                let deserializer = de::value::MapAccessDeserializer::new(map);
                T::deserialize(deserializer).map(Source::Inline)
            }
        }

        deserializer.deserialize_any(SourceVisitor(PhantomData))
    }
}

impl<T: SourceData> Source<T> {
    /// Builds the runtime value with `convert`: from the inline data, or from
    /// the file (relative to `base_dir`; `None`: only an absolute path is
    /// allowed) as `read` reads it, its errors reported in that file.
    /// `field` names the key.
    pub fn build<U>(
        &self,
        field: &str,
        base_dir: Option<&Path>,
        read: impl FnOnce(&Path) -> Result<T>,
        convert: impl FnOnce(&T) -> Result<U>,
    ) -> Result<U> {
        let path = match (self, base_dir) {
            (Source::Inline(data), _) => return convert(data),
            (Source::File(path), Some(dir)) => dir.join(path),
            (Source::File(path), None) if path.is_absolute() => path.clone(),
            (Source::File(path), None) => {
                return Err(Error::invalid(
                    field,
                    format!(
                        "the relative {what} path {} has no vehicle file to be relative to: \
                         give an absolute path or the {what}'s table inline",
                        path.display(),
                        what = T::WHAT
                    ),
                ))
            }
        };
        let data = read(&path)?;
        convert(&data).map_err(|e| e.in_file(path.display().to_string()))
    }
}

/// Which model a component table describes (`model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// The Willans model (the default).
    #[default]
    Willans,
    /// A measured map.
    Map,
}

impl ModelKind {
    /// The name a file gives.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Willans => "willans",
            ModelKind::Map => "map",
        }
    }
}

/// Rejects a key of the other model in table `table`: `willans` and `map`
/// list each model's own keys with whether the table gives them.
pub fn check_model_keys(
    table: &str,
    model: ModelKind,
    willans: &[(&str, bool)],
    map: &[(&str, bool)],
) -> Result<()> {
    let (foreign, other, default) = match model {
        ModelKind::Willans => (map, ModelKind::Map, " (the default)"),
        ModelKind::Map => (willans, ModelKind::Willans, ""),
    };
    match foreign.iter().find(|(_, given)| *given) {
        Some((key, _)) => Err(Error::invalid(
            format!("{table}.{key}"),
            format!(
                "is a key of `model = \"{}\"`; this [{table}] is `model = \"{}\"`{default}",
                other.name(),
                model.name()
            ),
        )),
        None => Ok(()),
    }
}

/// The value of a model's required key of table `table`, or serde's
/// message for a missing field.
pub fn required<T: Clone>(table: &str, value: &Option<T>, key: &str) -> Result<T> {
    value
        .clone()
        .ok_or_else(|| Error::invalid(table, format!("missing field `{key}`")))
}

/// The value column of a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridQuantity {
    /// Fuel mass flow, g/s (engine).
    FuelGPerS,
    /// Brake-specific fuel consumption, g/kWh (engine; torque and speed > 0).
    BsfcGPerKwh,
    /// Shaft over electrical power motoring, electrical over shaft power
    /// generating (motor; in (0, 1]).
    Efficiency,
    /// Electrical (DC) power, W, < 0 generating (motor).
    ElectricalPowerW,
}

/// The value columns of an engine map.
pub const ENGINE_QUANTITIES: [GridQuantity; 2] =
    [GridQuantity::FuelGPerS, GridQuantity::BsfcGPerKwh];
/// The value columns of a motor map.
pub const MOTOR_QUANTITIES: [GridQuantity; 2] =
    [GridQuantity::Efficiency, GridQuantity::ElectricalPowerW];

impl GridQuantity {
    /// The column name.
    pub fn column(self) -> &'static str {
        match self {
            GridQuantity::FuelGPerS => "fuel_g_per_s",
            GridQuantity::BsfcGPerKwh => "bsfc_g_per_kwh",
            GridQuantity::Efficiency => "efficiency",
            GridQuantity::ElectricalPowerW => "electrical_power_w",
        }
    }

    /// The input power (fuel power with heating value `lhv_j_per_kg`, or
    /// electrical power) of `value` at (`speed_radps`, `torque_nm`), W, or
    /// what is wrong with the value.
    pub fn power_w(
        self,
        value: f64,
        speed_radps: f64,
        torque_nm: f64,
        lhv_j_per_kg: f64,
    ) -> std::result::Result<f64, String> {
        let name = self.column();
        if !value.is_finite() {
            return Err(format!("{name} must be a finite number, got {value}"));
        }
        let shaft_w = speed_radps * torque_nm;
        match self {
            GridQuantity::FuelGPerS if value < 0.0 => {
                Err(format!("{name} must be zero or positive, got {value}"))
            }
            GridQuantity::FuelGPerS => Ok(value * 1e-3 * lhv_j_per_kg),
            GridQuantity::BsfcGPerKwh if shaft_w <= 0.0 => Err(format!(
                "{name} needs a positive speed and torque (give fuel_g_per_s for idle and \
                 zero torque)"
            )),
            GridQuantity::BsfcGPerKwh if value <= 0.0 => {
                Err(format!("{name} must be a positive number, got {value}"))
            }
            GridQuantity::BsfcGPerKwh => Ok(value * shaft_w / 3.6e9 * lhv_j_per_kg),
            GridQuantity::Efficiency if shaft_w == 0.0 => Ok(0.0),
            GridQuantity::Efficiency if !(value > 0.0 && value <= 1.0) => {
                Err(format!("{name} must lie in (0, 1], got {value}"))
            }
            GridQuantity::Efficiency if torque_nm > 0.0 => Ok(shaft_w / value),
            GridQuantity::Efficiency => Ok(shaft_w * value),
            GridQuantity::ElectricalPowerW => Ok(value),
        }
    }
}

/// A map on a rectangular grid, as written (rpm, N·m, the file's unit).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Speeds, rpm, strictly increasing.
    pub speed_rpm: Vec<f64>,
    /// Torques, N·m, strictly increasing.
    pub torque_nm: Vec<f64>,
    /// Fuel flow, g/s, one row per speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_g_per_s: Option<Vec<Vec<f64>>>,
    /// BSFC, g/kWh, one row per speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bsfc_g_per_kwh: Option<Vec<Vec<f64>>>,
    /// Efficiency, one row per speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<Vec<Vec<f64>>>,
    /// Electrical power, W, one row per speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub electrical_power_w: Option<Vec<Vec<f64>>>,
}

impl SourceData for GridSpec {
    const WHAT: &'static str = "map";
}

/// A torque curve over speed, as written.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CurveSpec {
    /// Speeds, rpm, strictly increasing.
    pub speed_rpm: Vec<f64>,
    /// Torque at each speed, N·m.
    pub max_torque_nm: Vec<f64>,
}

impl SourceData for CurveSpec {
    const WHAT: &'static str = "curve";
}

impl GridSpec {
    /// The value column among `allowed` that the grid gives (exactly one).
    fn values(&self, field: &str, allowed: &[GridQuantity]) -> Result<(GridQuantity, &[Vec<f64>])> {
        let given = [
            (GridQuantity::FuelGPerS, &self.fuel_g_per_s),
            (GridQuantity::BsfcGPerKwh, &self.bsfc_g_per_kwh),
            (GridQuantity::Efficiency, &self.efficiency),
            (GridQuantity::ElectricalPowerW, &self.electrical_power_w),
        ];
        let mut present = given
            .iter()
            .filter_map(|(q, v)| v.as_ref().map(|v| (*q, v)));
        match (present.next(), present.next()) {
            (Some((quantity, rows)), None) if allowed.contains(&quantity) => {
                Ok((quantity, rows.as_slice()))
            }
            _ => Err(Error::invalid(
                field,
                format!("give exactly one value column: {}", columns_of(allowed)),
            )),
        }
    }

    /// The map as a table of input power over (rad/s, N·m), W; fuel power
    /// with heating value `lhv_j_per_kg`. Errors name `field`.
    pub fn power_table(
        &self,
        field: &str,
        allowed: &[GridQuantity],
        lhv_j_per_kg: f64,
    ) -> Result<Table2D> {
        let (quantity, rows) = self.values(field, allowed)?;
        let value_field = format!("{field}.{}", quantity.column());
        if let Some((i, row)) = rows
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != self.torque_nm.len())
        {
            return Err(Error::invalid(
                value_field,
                format!(
                    "row {} has {} values, the torque axis has {}",
                    i + 1,
                    row.len(),
                    self.torque_nm.len()
                ),
            ));
        }
        // Axes and shape are checked in the file's units, for the messages.
        let written = Table2D::new(
            [
                &format!("{field}.speed_rpm"),
                &format!("{field}.torque_nm"),
                &value_field,
            ],
            self.speed_rpm.clone(),
            self.torque_nm.clone(),
            rows.concat(),
        )?;
        let speeds_radps: Vec<f64> = self.speed_rpm.iter().map(|r| r * RADPS_PER_RPM).collect();
        let mut power_w = Vec::with_capacity(written.z().len());
        for (row, &speed_rpm) in rows.iter().zip(&self.speed_rpm) {
            for (&value, &torque_nm) in row.iter().zip(&self.torque_nm) {
                let power = quantity
                    .power_w(value, speed_rpm * RADPS_PER_RPM, torque_nm, lhv_j_per_kg)
                    .map_err(|m| {
                        Error::invalid(field, format!("{m} at {speed_rpm} rpm, {torque_nm} N·m"))
                    })?;
                power_w.push(power);
            }
        }
        Table2D::new(
            [field, field, field],
            speeds_radps,
            self.torque_nm.clone(),
            power_w,
        )
    }
}

impl CurveSpec {
    /// The curve as a table of torque (N·m, ≥ 0) over speed (rad/s).
    pub fn torque_table(&self, field: &str) -> Result<Table1D> {
        let speed_field = format!("{field}.speed_rpm");
        let written = Table1D::new(
            &speed_field,
            self.speed_rpm.clone(),
            self.max_torque_nm.clone(),
        )?;
        if let Some((speed, torque)) = written.x().iter().zip(written.y()).find(|(_, &t)| t < 0.0) {
            return Err(Error::invalid(
                format!("{field}.max_torque_nm"),
                format!("must be zero or positive, got {torque} at {speed} rpm"),
            ));
        }
        let speeds = written.x().iter().map(|r| r * RADPS_PER_RPM).collect();
        Table1D::new(&speed_field, speeds, written.y().to_vec())
    }
}

fn columns_of(allowed: &[GridQuantity]) -> String {
    let names: Vec<String> = allowed
        .iter()
        .map(|q| format!("`{}`", q.column()))
        .collect();
    names.join(" or ")
}

/// A CSV file's header and rows with their 1-based line numbers.
struct Csv {
    header: csv::StringRecord,
    rows: Vec<(u64, csv::StringRecord)>,
}

impl Csv {
    /// Reads `path` (comments `#`, fields trimmed).
    fn read(path: &Path) -> Result<Csv> {
        let text = super::read_text(path)?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let header = reader.headers().map_err(csv_error)?.clone();
        let rows = reader
            .records()
            .map(|r| {
                let record = r.map_err(csv_error)?;
                Ok((record.position().map_or(0, |p| p.line()), record))
            })
            .collect::<Result<_>>()?;
        Ok(Csv { header, rows })
    }

    /// The index of column `name` in the header.
    fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of column `name`, or an error naming the header line.
    fn require(&self, name: &str) -> Result<usize> {
        self.column(name).ok_or_else(|| Error::Line {
            line: 1,
            message: format!("the header has no `{name}` column"),
        })
    }
}

/// The finite number in column `index` of `record` (named `name`).
fn number(record: &csv::StringRecord, index: usize, name: &str, line: u64) -> Result<f64> {
    let text = record.get(index).unwrap_or("");
    match f64::from_str(text) {
        Ok(value) if value.is_finite() => Ok(value),
        _ => Err(Error::Line {
            line,
            message: format!("{name} `{text}` is not a finite number"),
        }),
    }
}

fn csv_error(e: csv::Error) -> Error {
    let line = e.position().map_or(0, |p| p.line());
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("has {len} fields, the header has {expected_len}"),
        _ => e.to_string(),
    };
    Error::Line { line, message }
}

/// The rows of a map file, scattered or on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPoints {
    /// The value column.
    pub quantity: GridQuantity,
    /// Speed of each row, rpm.
    pub speed_rpm: Vec<f64>,
    /// Torque of each row, N·m.
    pub torque_nm: Vec<f64>,
    /// Value of each row, in the column's unit.
    pub values: Vec<f64>,
    /// Line of each row in the file.
    pub lines: Vec<u64>,
}

/// Reads a map file whose value column is one of `allowed`.
pub fn read_map_points(path: &Path, allowed: &[GridQuantity]) -> Result<MapPoints> {
    read_map_csv(path, allowed).map_err(|e| e.in_file(path.display().to_string()))
}

fn read_map_csv(path: &Path, allowed: &[GridQuantity]) -> Result<MapPoints> {
    let csv = Csv::read(path)?;
    let speed = csv.require("speed_rpm")?;
    let torque = csv.require("torque_nm")?;
    let found: Vec<(usize, GridQuantity)> = allowed
        .iter()
        .filter_map(|&q| csv.column(q.column()).map(|index| (index, q)))
        .collect();
    let [(value, quantity)] = found[..] else {
        return Err(Error::Line {
            line: 1,
            message: format!("the header needs exactly one of {}", columns_of(allowed)),
        });
    };
    let mut points = MapPoints {
        quantity,
        speed_rpm: Vec::with_capacity(csv.rows.len()),
        torque_nm: Vec::with_capacity(csv.rows.len()),
        values: Vec::with_capacity(csv.rows.len()),
        lines: Vec::with_capacity(csv.rows.len()),
    };
    for (line, record) in &csv.rows {
        let speed_rpm = number(record, speed, "speed_rpm", *line)?;
        let torque_nm = number(record, torque, "torque_nm", *line)?;
        let v = number(record, value, quantity.column(), *line)?;
        if speed_rpm < 0.0 {
            return Err(Error::Line {
                line: *line,
                message: format!("speed_rpm {speed_rpm} is negative"),
            });
        }
        quantity
            .power_w(v, speed_rpm * RADPS_PER_RPM, torque_nm, 1.0)
            .map_err(|message| Error::Line {
                line: *line,
                message,
            })?;
        points.speed_rpm.push(speed_rpm);
        points.torque_nm.push(torque_nm);
        points.values.push(v);
        points.lines.push(*line);
    }
    if points.values.is_empty() {
        return Err(Error::Line {
            line: 1,
            message: "the file has no rows".into(),
        });
    }
    Ok(points)
}

impl MapPoints {
    /// The rows as a rectangular grid: every speed with every torque, each
    /// once (rows in any order).
    pub(crate) fn into_grid(self) -> Result<GridSpec> {
        let axis = |values: &[f64]| {
            let mut axis = values.to_vec();
            axis.sort_by(f64::total_cmp);
            axis.dedup();
            axis
        };
        let (speeds, torques) = (axis(&self.speed_rpm), axis(&self.torque_nm));
        let mut order: Vec<usize> = (0..self.values.len()).collect();
        order.sort_by(|&a, &b| {
            self.speed_rpm[a]
                .total_cmp(&self.speed_rpm[b])
                .then(self.torque_nm[a].total_cmp(&self.torque_nm[b]))
        });
        for pair in order.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if self.speed_rpm[a] == self.speed_rpm[b] && self.torque_nm[a] == self.torque_nm[b] {
                let (first, second) = (
                    self.lines[a].min(self.lines[b]),
                    self.lines[a].max(self.lines[b]),
                );
                return Err(Error::Line {
                    line: second,
                    message: format!(
                        "a second row for {} rpm, {} N·m (the first is on line {first})",
                        self.speed_rpm[a], self.torque_nm[a]
                    ),
                });
            }
        }
        // Without duplicates, the sorted rows are the grid exactly when each
        // is the grid point of its position and none is left over.
        let n_torques = torques.len();
        let hole = |k: usize| {
            let (speed, torque) = (speeds[k / n_torques], torques[k % n_torques]);
            Error::invalid(
                "grid",
                format!(
                    "no row for {speed} rpm, {torque} N·m: a map must be a rectangular grid \
                     (every speed with every torque; {} speeds × {n_torques} torques, {} rows)",
                    speeds.len(),
                    order.len()
                ),
            )
        };
        let mut flat = Vec::with_capacity(order.len());
        for (k, &row) in order.iter().enumerate() {
            let at_grid_point = self.speed_rpm[row] == speeds[k / n_torques]
                && self.torque_nm[row] == torques[k % n_torques];
            if !at_grid_point {
                return Err(hole(k));
            }
            flat.push(self.values[row]);
        }
        if order.len() < speeds.len() * n_torques {
            return Err(hole(order.len()));
        }
        let values = flat.chunks(n_torques).map(<[f64]>::to_vec).collect();
        let mut grid = GridSpec {
            speed_rpm: speeds,
            torque_nm: torques,
            fuel_g_per_s: None,
            bsfc_g_per_kwh: None,
            efficiency: None,
            electrical_power_w: None,
        };
        *match self.quantity {
            GridQuantity::FuelGPerS => &mut grid.fuel_g_per_s,
            GridQuantity::BsfcGPerKwh => &mut grid.bsfc_g_per_kwh,
            GridQuantity::Efficiency => &mut grid.efficiency,
            GridQuantity::ElectricalPowerW => &mut grid.electrical_power_w,
        } = Some(values);
        Ok(grid)
    }

    /// The rows as samples of input power (fuel power with heating value
    /// `lhv_j_per_kg`, or electrical power) in SI units.
    pub fn samples(&self, lhv_j_per_kg: f64) -> Result<Vec<MapSample>> {
        (0..self.values.len())
            .map(|i| {
                let speed_radps = self.speed_rpm[i] * RADPS_PER_RPM;
                let torque_nm = self.torque_nm[i];
                let power_w = self
                    .quantity
                    .power_w(self.values[i], speed_radps, torque_nm, lhv_j_per_kg)
                    .map_err(|message| Error::Line {
                        line: self.lines[i],
                        message,
                    })?;
                Ok(MapSample {
                    speed_radps,
                    torque_nm,
                    power_w,
                })
            })
            .collect()
    }
}

/// Reads a map file whose rows form a rectangular grid.
pub fn read_grid(path: &Path, allowed: &[GridQuantity]) -> Result<GridSpec> {
    read_map_points(path, allowed)?
        .into_grid()
        .map_err(|e| e.in_file(path.display().to_string()))
}

/// Reads a curve file `speed_rpm,max_torque_nm` (speeds increasing).
pub fn read_curve(path: &Path) -> Result<CurveSpec> {
    read_curve_csv(path).map_err(|e| e.in_file(path.display().to_string()))
}

fn read_curve_csv(path: &Path) -> Result<CurveSpec> {
    let csv = Csv::read(path)?;
    let (speed, torque) = (csv.require("speed_rpm")?, csv.require("max_torque_nm")?);
    let mut curve = CurveSpec {
        speed_rpm: Vec::with_capacity(csv.rows.len()),
        max_torque_nm: Vec::with_capacity(csv.rows.len()),
    };
    for (line, record) in &csv.rows {
        let speed_rpm = number(record, speed, "speed_rpm", *line)?;
        let torque_nm = number(record, torque, "max_torque_nm", *line)?;
        if let Some(&last) = curve.speed_rpm.last() {
            if speed_rpm <= last {
                return Err(Error::Line {
                    line: *line,
                    message: format!("speed_rpm {speed_rpm} does not come after {last}"),
                });
            }
        }
        if torque_nm < 0.0 {
            return Err(Error::Line {
                line: *line,
                message: format!("max_torque_nm {torque_nm} is negative"),
            });
        }
        curve.speed_rpm.push(speed_rpm);
        curve.max_torque_nm.push(torque_nm);
    }
    if curve.speed_rpm.len() < 2 {
        return Err(Error::Line {
            line: 1,
            message: "a curve needs at least 2 rows".into(),
        });
    }
    Ok(curve)
}

/// Speed columns a coast-down log may have, with their unit in m/s.
const SPEED_COLUMNS: [(&str, f64); 3] = [
    ("speed_mps", 1.0),
    ("speed_kph", MPS_PER_KPH),
    ("speed_mph", MPS_PER_MPH),
];

/// Reads a coast-down log into its runs (consecutive rows with the same
/// `run`; one run without that column), each with increasing time.
pub fn read_coastdown_log(path: &Path) -> Result<Vec<CoastdownRun>> {
    read_log_csv(path).map_err(|e| e.in_file(path.display().to_string()))
}

fn read_log_csv(path: &Path) -> Result<Vec<CoastdownRun>> {
    let csv = Csv::read(path)?;
    let time = csv.require("time_s")?;
    let speeds: Vec<(usize, f64)> = SPEED_COLUMNS
        .iter()
        .filter_map(|(name, unit)| csv.column(name).map(|i| (i, *unit)))
        .collect();
    let [(speed, mps_per_unit)] = speeds[..] else {
        return Err(Error::Line {
            line: 1,
            message: "the header needs exactly one of speed_mps, speed_kph, speed_mph".into(),
        });
    };
    let run_column = csv.column("run");
    let mut runs: Vec<CoastdownRun> = Vec::new();
    let mut current_run: Option<&str> = None;
    for (line, record) in &csv.rows {
        let run = run_column.map(|i| record.get(i).unwrap_or(""));
        let time_s = number(record, time, "time_s", *line)?;
        let speed_mps = number(record, speed, "speed", *line)? * mps_per_unit;
        if speed_mps < 0.0 {
            return Err(Error::Line {
                line: *line,
                message: format!("speed {speed_mps} m/s is negative"),
            });
        }
        if runs.is_empty() || run != current_run {
            runs.push(CoastdownRun::default());
            current_run = run;
        }
        let last = runs.last_mut().expect("a run was pushed");
        if let Some(&previous) = last.time_s.last() {
            if time_s <= previous {
                return Err(Error::Line {
                    line: *line,
                    message: format!("time {time_s} s does not come after {previous} s"),
                });
            }
        }
        last.time_s.push(time_s);
        last.speed_mps.push(speed_mps);
    }
    Ok(runs)
}
