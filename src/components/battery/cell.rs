//! Battery cells (MODEL.md §11): the cell table as written, its validation,
//! and where it comes from (a cell file or an inline `battery.cell` table).
//!
//! A cell has a capacity Q (Ah), a nominal voltage, a mass, terminal-voltage
//! limits [V_min, V_max], a current limit I_max, and tables over SOC of the
//! open-circuit voltage OCV and the charge and discharge resistances R_chg,
//! R_dis (linear between points, held at the ends; mΩ in files, Ω inside).

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

use crate::config;
use crate::error::{require_positive, Error, Result};
use crate::table::Table1D;

/// The shipped A123 AMP20-class cell file (`vehicles/cells/a123_amp20.toml`).
pub const A123_AMP20_TOML: &str = include_str!("../../../vehicles/cells/a123_amp20.toml");

/// A cell file, or the `battery.cell` inline table, as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// Capacity Q, Ah.
    pub capacity_ah: f64,
    /// Nominal voltage, V.
    pub nominal_voltage_v: f64,
    /// Cell mass, kg.
    pub mass_kg: f64,
    /// Lowest terminal voltage, V.
    pub min_voltage_v: f64,
    /// Highest terminal voltage, V.
    pub max_voltage_v: f64,
    /// Largest current magnitude, A.
    pub max_current_a: f64,
    /// SOC axis of the tables, fractions strictly increasing in [0, 1].
    pub soc: Vec<f64>,
    /// Open-circuit voltage at each SOC, V.
    pub ocv_v: Vec<f64>,
    /// Charge resistance at each SOC, mΩ.
    pub r_charge_mohm: Vec<f64>,
    /// Discharge resistance at each SOC, mΩ.
    pub r_discharge_mohm: Vec<f64>,
}

impl CellSpec {
    /// Parses a cell file's text; errors name the key as written in the file.
    pub fn from_toml(text: &str) -> Result<Self> {
        config::from_table(config::parse_table(text)?)
    }

    /// The shipped A123 AMP20-class cell (MODEL.md §11, study data).
    pub fn a123_amp20() -> Result<Self> {
        Self::from_toml(A123_AMP20_TOML)
    }

    /// Validates the cell; errors name `battery.cell.<key>`.
    pub fn build(&self) -> Result<Cell> {
        require_positive("battery.cell.capacity_ah", self.capacity_ah)?;
        require_positive("battery.cell.nominal_voltage_v", self.nominal_voltage_v)?;
        require_positive("battery.cell.mass_kg", self.mass_kg)?;
        require_positive("battery.cell.min_voltage_v", self.min_voltage_v)?;
        require_positive("battery.cell.max_voltage_v", self.max_voltage_v)?;
        require_positive("battery.cell.max_current_a", self.max_current_a)?;
        self.check_voltages()?;
        self.check_soc_axis()?;
        Ok(Cell {
            capacity_ah: self.capacity_ah,
            nominal_voltage_v: self.nominal_voltage_v,
            mass_kg: self.mass_kg,
            min_voltage_v: self.min_voltage_v,
            max_voltage_v: self.max_voltage_v,
            max_current_a: self.max_current_a,
            ocv_v: self.table("battery.cell.ocv_v", &self.ocv_v, 1.0)?,
            r_charge_ohm: self.table("battery.cell.r_charge_mohm", &self.r_charge_mohm, 1e-3)?,
            r_discharge_ohm: self.table(
                "battery.cell.r_discharge_mohm",
                &self.r_discharge_mohm,
                1e-3,
            )?,
        })
    }

    fn check_voltages(&self) -> Result<()> {
        if self.min_voltage_v >= self.max_voltage_v {
            return Err(Error::invalid(
                "battery.cell.min_voltage_v",
                format!(
                    "must be below max_voltage_v ({} V), got {} V",
                    self.max_voltage_v, self.min_voltage_v
                ),
            ));
        }
        let nominal = self.nominal_voltage_v;
        if nominal < self.min_voltage_v || nominal > self.max_voltage_v {
            return Err(Error::invalid(
                "battery.cell.nominal_voltage_v",
                format!(
                    "must lie within min_voltage_v and max_voltage_v ({} to {} V), got {nominal} V",
                    self.min_voltage_v, self.max_voltage_v
                ),
            ));
        }
        Ok(())
    }

    fn check_soc_axis(&self) -> Result<()> {
        // Table1D checks the count and the strict increase.
        Table1D::new("battery.cell.soc", self.soc.clone(), self.soc.clone())?;
        if let Some(bad) = self.soc.iter().find(|s| !(0.0..=1.0).contains(*s)) {
            return Err(Error::invalid(
                "battery.cell.soc",
                format!("values must lie within 0 and 1, got {bad}"),
            ));
        }
        Ok(())
    }

    /// A table over SOC from `values` (positive, one per SOC) times `scale`.
    fn table(&self, field: &str, values: &[f64], scale: f64) -> Result<Table1D> {
        if values.len() != self.soc.len() {
            return Err(Error::invalid(
                field,
                format!("has {} values but soc has {}", values.len(), self.soc.len()),
            ));
        }
        if let Some(bad) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(Error::invalid(
                field,
                format!("values must be positive numbers, got {bad}"),
            ));
        }
        let y = values.iter().map(|v| v * scale).collect();
        Table1D::new("battery.cell.soc", self.soc.clone(), y)
    }
}

/// A validated cell (SI inside: V, A, Ah, Ω, kg).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    capacity_ah: f64,
    nominal_voltage_v: f64,
    mass_kg: f64,
    min_voltage_v: f64,
    max_voltage_v: f64,
    max_current_a: f64,
    ocv_v: Table1D,
    r_charge_ohm: Table1D,
    r_discharge_ohm: Table1D,
}

impl Cell {
    /// Capacity Q, Ah.
    pub fn capacity_ah(&self) -> f64 {
        self.capacity_ah
    }

    /// Nominal voltage, V.
    pub fn nominal_voltage_v(&self) -> f64 {
        self.nominal_voltage_v
    }

    /// Cell mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Lowest and highest terminal voltage, V.
    pub fn voltage_limits_v(&self) -> (f64, f64) {
        (self.min_voltage_v, self.max_voltage_v)
    }

    /// Largest current magnitude, A.
    pub fn max_current_a(&self) -> f64 {
        self.max_current_a
    }

    /// OCV and both resistances at `soc` with one table search (the three
    /// tables share the SOC axis).
    #[inline]
    pub fn state(&self, soc: f64) -> CellState {
        let at = self.ocv_v.segment(soc);
        CellState {
            ocv_v: self.ocv_v.value_at(at),
            r_charge_ohm: self.r_charge_ohm.value_at(at),
            r_discharge_ohm: self.r_discharge_ohm.value_at(at),
        }
    }

    /// Open-circuit voltage at `soc`, V.
    #[inline]
    pub fn ocv_v(&self, soc: f64) -> f64 {
        self.ocv_v.eval(soc)
    }

    /// Charge resistance at `soc`, Ω.
    #[inline]
    pub fn charge_resistance_ohm(&self, soc: f64) -> f64 {
        self.r_charge_ohm.eval(soc)
    }

    /// Discharge resistance at `soc`, Ω.
    #[inline]
    pub fn discharge_resistance_ohm(&self, soc: f64) -> f64 {
        self.r_discharge_ohm.eval(soc)
    }
}

/// A cell's electrical state at one SOC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellState {
    /// Open-circuit voltage, V.
    pub ocv_v: f64,
    /// Charge resistance, Ω.
    pub r_charge_ohm: f64,
    /// Discharge resistance, Ω.
    pub r_discharge_ohm: f64,
}

/// Where a pack's cell comes from: a cell file (a path string, relative to
/// the vehicle file's directory) or an inline table.
#[derive(Debug, Clone, PartialEq)]
pub enum CellSource {
    /// A cell TOML file.
    File(PathBuf),
    /// The cell's keys given inline.
    Inline(CellSpec),
}

impl<'de> Deserialize<'de> for CellSource {
    // Hand-written rather than `#[serde(untagged)]`: an untagged enum reports
    // only "did not match any variant", losing the bad key of an inline table.
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct SourceVisitor;

        impl<'de> Visitor<'de> for SourceVisitor {
            type Value = CellSource;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a cell file path or an inline cell table")
            }

            fn visit_str<E: de::Error>(self, path: &str) -> Result<CellSource, E> {
                Ok(CellSource::File(PathBuf::from(path)))
            }

            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<CellSource, A::Error> {
                let deserializer = de::value::MapAccessDeserializer::new(map);
                CellSpec::deserialize(deserializer).map(CellSource::Inline)
            }
        }

        deserializer.deserialize_any(SourceVisitor)
    }
}

impl CellSource {
    /// The validated cell; a file is read relative to `base_dir` and its
    /// errors are reported in that file.
    pub fn build(&self, base_dir: &Path) -> Result<Cell> {
        let path = match self {
            CellSource::Inline(spec) => return spec.build(),
            CellSource::File(path) => base_dir.join(path),
        };
        let shown = path.display().to_string();
        let text = config::read_text_for("battery.cell", "cell file", &path)?;
        let spec = CellSpec::from_toml(&text).map_err(|e| in_cell_table(e).in_file(&shown))?;
        spec.build().map_err(|e| e.in_file(shown))
    }
}

/// Names a cell file's key as `battery.cell.<key>`.
fn in_cell_table(error: Error) -> Error {
    match error {
        Error::Invalid { field, message } if field == "file" => {
            Error::invalid("battery.cell", message)
        }
        Error::Invalid { field, message } => {
            Error::invalid(format!("battery.cell.{field}"), message)
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(error: Error) -> String {
        match error {
            Error::Invalid { field, .. } => field,
            Error::InFile { source, .. } => field_of(*source),
            other => panic!("not a field error: {other}"),
        }
    }

    #[derive(Debug, Deserialize)]
    struct Holder {
        cell: CellSource,
    }

    #[test]
    fn the_shipped_cell_is_the_study_cell() {
        let cell = CellSpec::a123_amp20().unwrap().build().unwrap();
        assert_eq!(cell.capacity_ah(), 19.0);
        assert_eq!(cell.voltage_limits_v(), (2.5, 3.6));
        assert_eq!((cell.max_current_a(), cell.mass_kg()), (200.0, 0.496));
        assert!((cell.ocv_v(0.35) - 3.385).abs() < 1e-12);
        assert_eq!(cell.ocv_v(0.0), cell.ocv_v(0.05));
        assert_eq!(cell.ocv_v(0.05), CellSpec::a123_amp20().unwrap().ocv_v[0]);
        assert!((cell.discharge_resistance_ohm(0.95) - 1.75e-3).abs() < 1e-15);
        assert!((cell.charge_resistance_ohm(1.5) - 2.07e-3).abs() < 1e-15);
    }

    #[test]
    fn an_inline_cell_parses_and_its_bad_keys_are_named() {
        let inline = config::parse_table(A123_AMP20_TOML).unwrap();
        let mut file = toml::Table::new();
        file.insert("cell".into(), toml::Value::Table(inline.clone()));
        let holder: Holder = config::from_table(file.clone()).unwrap();
        assert_eq!(
            holder.cell,
            CellSource::Inline(CellSpec::a123_amp20().unwrap())
        );
        let mut bad = inline;
        bad.insert("bogus".into(), toml::Value::Integer(1));
        file.insert("cell".into(), toml::Value::Table(bad));
        let err = config::from_table::<Holder>(file).unwrap_err().to_string();
        assert!(err.starts_with("cell"), "{err}");
        assert!(err.contains("bogus"), "{err}");
        let path: Holder =
            config::from_table(config::parse_table("cell = \"a.toml\"").unwrap()).unwrap();
        assert_eq!(path.cell, CellSource::File("a.toml".into()));
        let number = config::from_table::<Holder>(config::parse_table("cell = 3").unwrap());
        assert!(number
            .unwrap_err()
            .to_string()
            .contains("cell file path or"));
    }

    #[test]
    fn bad_cells_name_the_field() {
        let good = CellSpec::a123_amp20().unwrap();
        let bad = |f: fn(&mut CellSpec)| {
            let mut spec = good.clone();
            f(&mut spec);
            field_of(spec.build().unwrap_err())
        };
        assert_eq!(bad(|c| c.min_voltage_v = 3.6), "battery.cell.min_voltage_v");
        assert_eq!(bad(|c| c.min_voltage_v = 4.0), "battery.cell.min_voltage_v");
        assert_eq!(
            bad(|c| c.nominal_voltage_v = 3.7),
            "battery.cell.nominal_voltage_v"
        );
        assert_eq!(bad(|c| c.soc.swap(5, 6)), "battery.cell.soc");
        assert_eq!(bad(|c| c.soc[13] = 1.2), "battery.cell.soc");
        assert_eq!(bad(|c| c.soc.truncate(1)), "battery.cell.soc");
        assert_eq!(bad(|c| c.ocv_v.truncate(13)), "battery.cell.ocv_v");
        assert_eq!(
            bad(|c| c.r_charge_mohm[0] = 0.0),
            "battery.cell.r_charge_mohm"
        );
        assert_eq!(
            bad(|c| c.r_discharge_mohm[3] = f64::NAN),
            "battery.cell.r_discharge_mohm"
        );
        assert_eq!(bad(|c| c.capacity_ah = -19.0), "battery.cell.capacity_ah");
        let mut swapped = good.clone();
        swapped.soc.swap(5, 6);
        assert_eq!(
            swapped.build().unwrap_err().to_string(),
            "battery.cell.soc: values must increase strictly: 0.3 follows 0.4"
        );
    }

    #[test]
    fn errors_in_a_cell_file_name_the_file_and_the_key() {
        let dir = tempfile::tempdir().unwrap();
        let source = CellSource::File("cell.toml".into());
        let missing = source.build(dir.path()).unwrap_err();
        assert_eq!(field_of(missing), "battery.cell");
        let broken = A123_AMP20_TOML.replace("max_voltage_v = 3.6", "max_voltage_v = 2.0");
        std::fs::write(dir.path().join("cell.toml"), broken).unwrap();
        let err = source.build(dir.path()).unwrap_err();
        assert!(err.to_string().ends_with("cell.toml"), "{err}");
        assert_eq!(field_of(err), "battery.cell.min_voltage_v");
        let extra = format!("{A123_AMP20_TOML}\ncolour = \"blue\"\n");
        std::fs::write(dir.path().join("cell.toml"), extra).unwrap();
        assert_eq!(
            field_of(source.build(dir.path()).unwrap_err()),
            "battery.cell.colour"
        );
    }
}
