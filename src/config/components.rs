//! The component tables of a vehicle file, as written (`[engine]` and
//! `[motor]` in their own modules, re-exported here; `[transmission]`,
//! `[battery]` with its cell), and how each builds its runtime model: unit
//! conversions from the file's units (L, mm, rpm, bar, mΩ), the engine
//! family's displacement scaling (docs/model.md §5), the machine's power scaling
//! (§12), the pack layout (§11). Cell files are read here.

use std::path::Path;

use serde::Deserialize;

pub use super::engine::{EngineSpec, ReferenceEngineSpec};
use super::measured::{Source, SourceData};
pub use super::motor::MotorSpec;
use crate::components::battery::{Cell, CellPack, CellParams, PackMassModel};
use crate::components::transmission::Gearbox;
use crate::error::{Error, Result};

/// The shipped A123 AMP20-class cell file (`vehicles/cells/a123_amp20.toml`).
pub const A123_AMP20_TOML: &str = include_str!("../../vehicles/cells/a123_amp20.toml");

/// The `[transmission]` table: `gears` + `final_drive` for a stepped gearbox,
/// or `ratio` for a single reduction.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransmissionSpec {
    /// Gearbox ratios, first gear first.
    pub gears: Option<Vec<f64>>,
    /// Final-drive ratio (stepped gearbox).
    pub final_drive: Option<f64>,
    /// Factor on every gear ratio (default 1).
    #[serde(default = "one")]
    pub ratio_scale: f64,
    /// Single-reduction ratio.
    pub ratio: Option<f64>,
    /// Driveline efficiency η_dr (gearbox + final drive + rest).
    pub efficiency: f64,
    /// Mass, kg (default 0).
    #[serde(default)]
    pub mass_kg: f64,
}

fn one() -> f64 {
    1.0
}

impl TransmissionSpec {
    /// Builds the gearbox this table describes.
    pub fn build(&self) -> Result<Gearbox> {
        match (&self.gears, self.ratio) {
            (Some(gears), None) => {
                let final_drive = self.final_drive.ok_or_else(|| {
                    Error::invalid(
                        "transmission.final_drive",
                        "a stepped gearbox needs a final_drive",
                    )
                })?;
                Gearbox::stepped(
                    gears,
                    final_drive,
                    self.ratio_scale,
                    self.efficiency,
                    self.mass_kg,
                )
            }
            (None, Some(ratio)) => {
                if self.final_drive.is_some() {
                    return Err(Error::invalid(
                        "transmission.final_drive",
                        "a single reduction has only `ratio`",
                    ));
                }
                Gearbox::single(ratio * self.ratio_scale, self.efficiency, self.mass_kg)
            }
            (Some(_), Some(_)) => Err(Error::invalid(
                "transmission",
                "give either `gears` (stepped gearbox) or `ratio` (single reduction), not both",
            )),
            (None, None) => Err(Error::invalid(
                "transmission",
                "needs `gears` and `final_drive` (stepped gearbox) or `ratio` (single reduction)",
            )),
        }
    }
}

/// The `[battery]` table of a vehicle file, as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatterySpec {
    /// The cell: a file path (relative to the vehicle file) or inline table.
    pub cell: CellSource,
    /// Cells in series, n_s.
    pub series: u32,
    /// Cells in parallel, n_p.
    pub parallel: u32,
    /// Modules the series string is grouped in (default 1; divides `series`).
    #[serde(default = "default_modules")]
    pub modules: u32,
    /// Bottom of the usable SOC window, fraction (default 0.10).
    #[serde(default = "default_soc_min")]
    pub soc_min: f64,
    /// Top of the usable SOC window, fraction (default 0.95).
    #[serde(default = "default_soc_max")]
    pub soc_max: f64,
    /// Module packaging mass per cell, kg (default 5.2/45).
    #[serde(default)]
    pub module_mass_per_cell_kg: Option<f64>,
    /// Pack overhead, fraction (default 0.10).
    #[serde(default)]
    pub pack_overhead: Option<f64>,
}

fn default_modules() -> u32 {
    1
}

fn default_soc_min() -> f64 {
    BatterySpec::DEFAULT_SOC_MIN
}

fn default_soc_max() -> f64 {
    BatterySpec::DEFAULT_SOC_MAX
}

impl BatterySpec {
    /// Default bottom of the usable SOC window (docs/model.md §11).
    pub const DEFAULT_SOC_MIN: f64 = 0.10;
    /// Default top of the usable SOC window (docs/model.md §11).
    pub const DEFAULT_SOC_MAX: f64 = 0.95;

    /// Validates the table and builds the pack; a cell file is read relative
    /// to `base_dir` (the vehicle file's directory). Errors name
    /// `battery.<key>` or `battery.cell.<key>`.
    pub fn build(&self, base_dir: Option<&Path>) -> Result<CellPack> {
        self.check_soc_window()?;
        let cell = self.cell.cell(base_dir)?;
        let defaults = PackMassModel::default();
        let mass_model = PackMassModel {
            module_mass_per_cell_kg: self
                .module_mass_per_cell_kg
                .unwrap_or(defaults.module_mass_per_cell_kg),
            pack_overhead: self.pack_overhead.unwrap_or(defaults.pack_overhead),
        };
        CellPack::new(cell, self.series, self.parallel, self.modules, mass_model)
    }

    fn check_soc_window(&self) -> Result<()> {
        if !(0.0..1.0).contains(&self.soc_min) {
            return Err(Error::invalid(
                "battery.soc_min",
                format!("must be at least 0 and below 1, got {}", self.soc_min),
            ));
        }
        if !(self.soc_max > self.soc_min && self.soc_max <= 1.0) {
            return Err(Error::invalid(
                "battery.soc_max",
                format!(
                    "must be above soc_min ({}) and at most 1, got {}",
                    self.soc_min, self.soc_max
                ),
            ));
        }
        Ok(())
    }
}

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
        super::from_table(super::parse_table(text)?)
    }

    /// The shipped A123 AMP20-class cell (docs/model.md §11, study data).
    pub fn a123_amp20() -> Result<Self> {
        Self::from_toml(A123_AMP20_TOML)
    }

    /// Validates the cell; errors name `battery.cell.<key>`.
    pub fn build(&self) -> Result<Cell> {
        let ohm = |mohm: &[f64]| mohm.iter().map(|v| v * 1e-3).collect();
        Cell::new(CellParams {
            capacity_ah: self.capacity_ah,
            nominal_voltage_v: self.nominal_voltage_v,
            mass_kg: self.mass_kg,
            min_voltage_v: self.min_voltage_v,
            max_voltage_v: self.max_voltage_v,
            max_current_a: self.max_current_a,
            soc: self.soc.clone(),
            ocv_v: self.ocv_v.clone(),
            r_charge_ohm: ohm(&self.r_charge_mohm),
            r_discharge_ohm: ohm(&self.r_discharge_mohm),
        })
    }
}

impl SourceData for CellSpec {
    const WHAT: &'static str = "cell";
}

/// Where a pack's cell comes from: a cell file (a path string, relative to
/// the vehicle file's directory) or an inline table.
pub type CellSource = Source<CellSpec>;

impl CellSource {
    /// The validated cell; a file is read relative to `base_dir` (`None`:
    /// only an absolute path is allowed) and its errors are reported in
    /// that file.
    pub fn cell(&self, base_dir: Option<&Path>) -> Result<Cell> {
        self.build("battery.cell", base_dir, read_cell_file, CellSpec::build)
    }
}

/// Reads and parses a cell file; errors name the file.
fn read_cell_file(path: &Path) -> Result<CellSpec> {
    let shown = path.display().to_string();
    let text = super::read_text_for("battery.cell", "cell file", path)?;
    CellSpec::from_toml(&text).map_err(|e| in_cell_table(e).in_file(shown))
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
pub(crate) mod tests {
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
        let inline = super::super::parse_table(A123_AMP20_TOML).unwrap();
        let mut file = toml::Table::new();
        file.insert("cell".into(), toml::Value::Table(inline.clone()));
        let holder: Holder = super::super::from_table(file.clone()).unwrap();
        assert_eq!(
            holder.cell,
            CellSource::Inline(CellSpec::a123_amp20().unwrap())
        );
        let mut bad = inline;
        bad.insert("bogus".into(), toml::Value::Integer(1));
        file.insert("cell".into(), toml::Value::Table(bad));
        let err = super::super::from_table::<Holder>(file)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("cell"), "{err}");
        assert!(err.contains("bogus"), "{err}");
        let path: Holder =
            super::super::from_table(super::super::parse_table("cell = \"a.toml\"").unwrap())
                .unwrap();
        assert_eq!(path.cell, CellSource::File("a.toml".into()));
        let number =
            super::super::from_table::<Holder>(super::super::parse_table("cell = 3").unwrap());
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
        let missing = source.cell(Some(dir.path())).unwrap_err();
        assert_eq!(field_of(missing), "battery.cell");
        let broken = A123_AMP20_TOML.replace("max_voltage_v = 3.6", "max_voltage_v = 2.0");
        std::fs::write(dir.path().join("cell.toml"), broken).unwrap();
        let err = source.cell(Some(dir.path())).unwrap_err();
        assert!(err.to_string().ends_with("cell.toml"), "{err}");
        assert_eq!(field_of(err), "battery.cell.min_voltage_v");
        let extra = format!("{A123_AMP20_TOML}\ncolour = \"blue\"\n");
        std::fs::write(dir.path().join("cell.toml"), extra).unwrap();
        assert_eq!(
            field_of(source.cell(Some(dir.path())).unwrap_err()),
            "battery.cell.colour"
        );
    }
}
