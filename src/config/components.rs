//! The component tables of a vehicle file, as written (`[engine]`,
//! `[motor]`, `[transmission]`, `[battery]` with its cell), and how each
//! builds its runtime model: unit conversions from the file's units (L, mm,
//! rpm, bar, mΩ), the engine family's displacement scaling (MODEL.md §5),
//! the machine's power scaling (§12), the pack layout (§11). Cell files are
//! read here.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

use crate::components::battery::{Cell, CellPack, CellParams, PackMassModel};
use crate::components::engine::{Engine, WillansEngine, WillansParams};
use crate::components::motor::{WillansMotor, WillansMotorParams};
use crate::components::polynomial::Polynomial;
use crate::components::transmission::Gearbox;
use crate::error::{require_plausible, require_positive, Error, Result};
use crate::units::{M3_PER_L, PA_PER_BAR, RADPS_PER_RPM};

/// The shipped A123 AMP20-class cell file (`vehicles/cells/a123_amp20.toml`).
pub const A123_AMP20_TOML: &str = include_str!("../../vehicles/cells/a123_amp20.toml");

/// The engine the coefficients belong to (`[engine.reference]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceEngineSpec {
    /// Reference displacement, L.
    pub displacement_l: f64,
    /// Reference stroke, mm.
    pub stroke_mm: f64,
    /// Reference redline, rpm.
    pub redline_rpm: f64,
    /// Reference mass, kg.
    pub mass_kg: f64,
}

/// The `[engine]` table of a vehicle file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// The geometry the coefficients belong to.
    pub reference: ReferenceEngineSpec,
    /// Displacement of this engine, L (default: the reference's).
    pub displacement_l: Option<f64>,
    /// Stroke, mm (default: scaled from the reference by the cube root).
    pub stroke_mm: Option<f64>,
    /// Redline, rpm (default: the reference's maximum mean piston speed).
    pub redline_rpm: Option<f64>,
    /// Mass, kg (default: the reference's mass per displacement).
    pub mass_kg: Option<f64>,
    /// Idle speed, rpm.
    pub idle_rpm: f64,
    /// Maximum fuel mean effective pressure p_ma,max, bar.
    pub pma_max_bar: f64,
    /// Declared peak-torque cap, N·m.
    pub peak_torque_nm: Option<f64>,
    /// Clutch launch speed, rpm (default: the speed of peak torque).
    pub launch_rpm: Option<f64>,
    /// e(c_m) coefficients, constant term first (c_m in m/s).
    pub e: Vec<f64>,
    /// p_loss(c_m) coefficients in bar, constant term first (c_m in m/s).
    pub p_loss_bar: Vec<f64>,
    /// Mechanical accessory load on the engine, W.
    #[serde(default)]
    pub accessory_w: f64,
}

impl EngineSpec {
    /// Builds the (possibly scaled) engine of this table (MODEL.md §5).
    pub fn build(&self) -> Result<WillansEngine> {
        let r = &self.reference;
        require_plausible("engine.reference.displacement_l", r.displacement_l, 50.0)?;
        require_plausible("engine.reference.stroke_mm", r.stroke_mm, 2000.0)?;
        require_plausible("engine.reference.redline_rpm", r.redline_rpm, 30_000.0)?;
        require_plausible("engine.reference.mass_kg", r.mass_kg, 100_000.0)?;
        let displacement_l = self.displacement_l.unwrap_or(r.displacement_l);
        require_plausible("engine.displacement_l", displacement_l, 50.0)?;
        for (field, value, max) in [
            ("engine.stroke_mm", self.stroke_mm, 2000.0),
            ("engine.redline_rpm", self.redline_rpm, 30_000.0),
            ("engine.mass_kg", self.mass_kg, 100_000.0),
            ("engine.peak_torque_nm", self.peak_torque_nm, 100_000.0),
        ] {
            if let Some(value) = value {
                require_plausible(field, value, max)?;
            }
        }
        require_plausible("engine.idle_rpm", self.idle_rpm, 30_000.0)?;
        require_plausible("engine.pma_max_bar", self.pma_max_bar, 200.0)?;
        let stroke_mm = self
            .stroke_mm
            .unwrap_or_else(|| r.stroke_mm * (displacement_l / r.displacement_l).cbrt());
        let redline_rpm = self
            .redline_rpm
            .unwrap_or_else(|| r.redline_rpm * r.stroke_mm / stroke_mm);
        let mass_kg = self
            .mass_kg
            .unwrap_or_else(|| displacement_l * r.mass_kg / r.displacement_l);
        let bar_to_pa: Vec<f64> = self.p_loss_bar.iter().map(|c| c * PA_PER_BAR).collect();
        WillansEngine::new(WillansParams {
            displacement_m3: displacement_l * M3_PER_L,
            stroke_m: stroke_mm / 1000.0,
            idle_speed_radps: self.idle_rpm * RADPS_PER_RPM,
            max_speed_radps: redline_rpm * RADPS_PER_RPM,
            pma_max_pa: self.pma_max_bar * PA_PER_BAR,
            torque_cap_nm: self.peak_torque_nm.unwrap_or(f64::INFINITY),
            e: Polynomial::new("engine.e", self.e.clone())?,
            p_loss_pa: Polynomial::new("engine.p_loss_bar", bar_to_pa)?,
            mass_kg,
        })
    }

    /// The launch speed ω_launch the table gives (`launch_rpm`), checked to
    /// lie between `engine`'s idle and redline, rad/s; `None`: the
    /// powertrain's default (the peak-torque speed).
    pub fn given_launch_speed_radps(&self, engine: &impl Engine) -> Result<Option<f64>> {
        match self.launch_rpm {
            None => Ok(None),
            Some(rpm) => {
                let w = rpm * RADPS_PER_RPM;
                if w >= engine.idle_speed_radps() && w <= engine.max_speed_radps() {
                    Ok(Some(w))
                } else {
                    Err(Error::invalid(
                        "engine.launch_rpm",
                        format!("{rpm} rpm is outside idle..redline"),
                    ))
                }
            }
        }
    }
}

/// The `[motor]` table of a vehicle file, as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// Peak torque of the reference machine, N·m.
    pub peak_torque_nm: f64,
    /// Peak power of the reference machine, W.
    pub peak_power_w: f64,
    /// Maximum speed, rpm (the fits' range; kept when scaling).
    pub max_rpm: f64,
    /// Rotor volume V_r of the reference machine, m³.
    pub rotor_volume_m3: f64,
    /// Rotor radius r_m, m (kept when scaling).
    pub rotor_radius_m: f64,
    /// e(c_m) coefficients, constant term first (c_m in m/s).
    pub e: Vec<f64>,
    /// p_loss(c_m) coefficients in Pa, constant term first (c_m in m/s).
    pub p_loss_pa: Vec<f64>,
    /// Factor on T_peak, P_peak and V_r (default 1).
    #[serde(default = "default_power_scale")]
    pub power_scale: f64,
    /// Mass of the (scaled) machine incl. inverter, kg; default from the
    /// specific power.
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Specific power incl. inverter, W/kg (default 1400).
    #[serde(default)]
    pub specific_power_w_per_kg: Option<f64>,
}

fn default_power_scale() -> f64 {
    1.0
}

impl MotorSpec {
    /// Default specific power incl. inverter, W/kg (MODEL.md §12).
    pub const DEFAULT_SPECIFIC_POWER_W_PER_KG: f64 = 1400.0;

    /// Validates the table and builds the (scaled) machine; errors name
    /// `motor.<key>`.
    pub fn build(&self) -> Result<WillansMotor> {
        require_plausible("motor.peak_torque_nm", self.peak_torque_nm, 100_000.0)?;
        require_plausible("motor.peak_power_w", self.peak_power_w, 10.0e6)?;
        require_plausible("motor.max_rpm", self.max_rpm, 100_000.0)?;
        require_plausible("motor.rotor_volume_m3", self.rotor_volume_m3, 10.0)?;
        require_plausible("motor.rotor_radius_m", self.rotor_radius_m, 5.0)?;
        require_plausible("motor.power_scale", self.power_scale, 100.0)?;
        let e = Polynomial::new("motor.e", self.e.clone())?;
        let p_loss_pa = Polynomial::new("motor.p_loss_pa", self.p_loss_pa.clone())?;
        let peak_power_w = self.peak_power_w * self.power_scale;
        WillansMotor::new(WillansMotorParams {
            peak_torque_nm: self.peak_torque_nm * self.power_scale,
            peak_power_w,
            max_speed_radps: self.max_rpm * RADPS_PER_RPM,
            rotor_volume_m3: self.rotor_volume_m3 * self.power_scale,
            rotor_radius_m: self.rotor_radius_m,
            e,
            p_loss_pa,
            mass_kg: self.mass_kg(peak_power_w)?,
        })
    }

    fn mass_kg(&self, peak_power_w: f64) -> Result<f64> {
        if let Some(mass_kg) = self.mass_kg {
            require_positive("motor.mass_kg", mass_kg)?;
            return Ok(mass_kg);
        }
        let specific = self
            .specific_power_w_per_kg
            .unwrap_or(Self::DEFAULT_SPECIFIC_POWER_W_PER_KG);
        require_positive("motor.specific_power_w_per_kg", specific)?;
        Ok(peak_power_w / specific)
    }
}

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
    /// Default bottom of the usable SOC window (MODEL.md §11).
    pub const DEFAULT_SOC_MIN: f64 = 0.10;
    /// Default top of the usable SOC window (MODEL.md §11).
    pub const DEFAULT_SOC_MAX: f64 = 0.95;

    /// Validates the table and builds the pack; a cell file is read relative
    /// to `base_dir` (the vehicle file's directory). Errors name
    /// `battery.<key>` or `battery.cell.<key>`.
    pub fn build(&self, base_dir: Option<&Path>) -> Result<CellPack> {
        self.check_soc_window()?;
        let cell = self.cell.build(base_dir)?;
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

    /// The shipped A123 AMP20-class cell (MODEL.md §11, study data).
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
    /// The validated cell; a file is read relative to `base_dir` (`None`:
    /// only an absolute path is allowed) and its errors are reported in
    /// that file.
    pub fn build(&self, base_dir: Option<&Path>) -> Result<Cell> {
        let path = match (self, base_dir) {
            (CellSource::Inline(spec), _) => return spec.build(),
            (CellSource::File(path), Some(dir)) => dir.join(path),
            (CellSource::File(path), None) if path.is_absolute() => path.clone(),
            (CellSource::File(path), None) => {
                return Err(Error::invalid(
                    "battery.cell",
                    format!(
                        "the relative cell path {} has no vehicle file to be relative to: \
                         give an absolute path or the cell's table inline",
                        path.display()
                    ),
                ))
            }
        };
        let shown = path.display().to_string();
        let text = super::read_text_for("battery.cell", "cell file", &path)?;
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
pub(crate) mod tests {
    use super::*;
    use crate::components::engine::Engine;
    use crate::components::motor::Motor;

    /// The Honda R18A on the §5 reference coefficients.
    pub(crate) fn r18a_spec() -> EngineSpec {
        EngineSpec {
            reference: ReferenceEngineSpec {
                displacement_l: 1.799,
                stroke_mm: 87.3,
                redline_rpm: 6700.0,
                mass_kg: 101.0,
            },
            displacement_l: None,
            stroke_mm: None,
            redline_rpm: None,
            mass_kg: None,
            idle_rpm: 750.0,
            pma_max_bar: 32.8,
            peak_torque_nm: None,
            launch_rpm: None,
            e: vec![0.361, 0.00999, -0.00019],
            p_loss_bar: vec![1.0409, 0.0926, 0.0049],
            accessory_w: 8000.0,
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn scaling_follows_the_family_rules() {
        let spec = EngineSpec {
            displacement_l: Some(1.595),
            ..r18a_spec()
        };
        let engine = spec.build().unwrap();
        assert!(
            rel(engine.stroke_m() * 1000.0, 83.867) < 1e-4,
            "{}",
            engine.stroke_m()
        );
        assert!(rel(engine.max_speed_radps() / RADPS_PER_RPM, 6974.3) < 1e-5);
        assert!(rel(engine.mass_kg(), 89.547) < 1e-5);
    }

    #[test]
    fn bad_engine_inputs_name_the_key() {
        let redline = EngineSpec {
            redline_rpm: Some(700.0),
            ..r18a_spec()
        };
        let err = redline.build().unwrap_err().to_string();
        assert!(
            err.starts_with("engine.redline_rpm: redline 700 rpm must be above idle 750 rpm"),
            "{err}"
        );
        let e = EngineSpec {
            e: vec![0.0],
            ..r18a_spec()
        };
        assert!(e
            .build()
            .unwrap_err()
            .to_string()
            .starts_with("engine.e: e(c_m) must lie in (0, 1)"));
        let empty = EngineSpec {
            e: vec![],
            ..r18a_spec()
        };
        assert!(empty
            .build()
            .unwrap_err()
            .to_string()
            .starts_with("engine.e:"));
    }

    /// The Bosch IMG of MODEL.md §12 (study data), for tests.
    pub(crate) fn bosch_img_spec() -> MotorSpec {
        MotorSpec {
            peak_torque_nm: 337.0,
            peak_power_w: 73_000.0,
            max_rpm: 7000.0,
            rotor_volume_m3: 0.005665,
            rotor_radius_m: 0.135,
            e: vec![0.749, 0.0036, 1.6711e-6, -4.7293e-7, 2.6756e-9],
            p_loss_pa: vec![13.5429, -2.1246, 0.1051, -3.6401e-4, -2.8643e-6],
            power_scale: 1.0,
            mass_kg: None,
            specific_power_w_per_kg: None,
        }
    }

    fn bosch_img() -> WillansMotor {
        bosch_img_spec().build().unwrap()
    }
    #[test]
    fn scaling_doubles_torque_power_rotor_volume_and_mass() {
        let base = bosch_img();
        let doubled = MotorSpec {
            power_scale: 2.0,
            ..bosch_img_spec()
        }
        .build()
        .unwrap();
        assert!((base.mass_kg() - 73_000.0 / 1400.0).abs() < 1e-12);
        assert!((base.mass_kg() - 52.143).abs() < 1e-3);
        assert!((doubled.peak_torque_nm() - 2.0 * base.peak_torque_nm()).abs() < 1e-9);
        assert!((doubled.peak_power_w() - 2.0 * base.peak_power_w()).abs() < 1e-9);
        assert!((doubled.rotor_volume_m3() - 2.0 * base.rotor_volume_m3()).abs() < 1e-15);
        assert!((doubled.mass_kg() - 2.0 * base.mass_kg()).abs() < 1e-9);
        assert_eq!(doubled.max_speed_radps(), base.max_speed_radps());
        let (p1, p2) = (
            base.electrical_power_w(400.0, 120.0),
            doubled.electrical_power_w(400.0, 240.0),
        );
        assert!((p2 - 2.0 * p1).abs() < 1e-9 * p1);
        assert!(
            (doubled.peak_efficiency().efficiency - base.peak_efficiency().efficiency).abs()
                < 1e-12
        );
    }

    #[test]
    fn a_given_mass_wins_and_specific_power_sets_the_default() {
        let given = MotorSpec {
            mass_kg: Some(40.0),
            specific_power_w_per_kg: Some(2000.0),
            ..bosch_img_spec()
        };
        assert_eq!(given.build().unwrap().mass_kg(), 40.0);
        let specific = MotorSpec {
            specific_power_w_per_kg: Some(2000.0),
            ..bosch_img_spec()
        };
        assert!((specific.build().unwrap().mass_kg() - 36.5).abs() < 1e-12);
    }

    #[test]
    fn bad_motor_inputs_name_the_key() {
        let field_of = |spec: MotorSpec| {
            let err = spec.build().unwrap_err().to_string();
            err.split(':').next().unwrap().to_string()
        };
        let bad = |f: fn(&mut MotorSpec)| {
            let mut spec = bosch_img_spec();
            f(&mut spec);
            field_of(spec)
        };
        assert_eq!(bad(|s| s.peak_torque_nm = 0.0), "motor.peak_torque_nm");
        assert_eq!(bad(|s| s.max_rpm = f64::NAN), "motor.max_rpm");
        assert_eq!(bad(|s| s.power_scale = -1.0), "motor.power_scale");
        assert_eq!(bad(|s| s.mass_kg = Some(0.0)), "motor.mass_kg");
        assert_eq!(bad(|s| s.p_loss_pa = vec![]), "motor.p_loss_pa");
        // e = 0.5 − 0.01·c_m turns negative below c_m,max ≈ 99 m/s.
        assert_eq!(bad(|s| s.e = vec![0.5, -0.01]), "motor.e");
        assert_eq!(bad(|s| s.e = vec![1.05]), "motor.e");
    }

    #[test]
    fn spec_parses_with_defaults_and_rejects_unknown_keys() {
        let text = "peak_torque_nm = 337.0\npeak_power_w = 73000.0\nmax_rpm = 7000.0\n\
                    rotor_volume_m3 = 0.005665\nrotor_radius_m = 0.135\n\
                    e = [0.749, 0.0036, 1.6711e-6, -4.7293e-7, 2.6756e-9]\n\
                    p_loss_pa = [13.5429, -2.1246, 0.1051, -3.6401e-4, -2.8643e-6]\n";
        let spec: MotorSpec = toml::from_str(text).unwrap();
        assert_eq!(spec, bosch_img_spec());
        let unknown = format!("{text}torque_nm = 1.0\n");
        assert!(toml::from_str::<MotorSpec>(&unknown).is_err());
    }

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
        let missing = source.build(Some(dir.path())).unwrap_err();
        assert_eq!(field_of(missing), "battery.cell");
        let broken = A123_AMP20_TOML.replace("max_voltage_v = 3.6", "max_voltage_v = 2.0");
        std::fs::write(dir.path().join("cell.toml"), broken).unwrap();
        let err = source.build(Some(dir.path())).unwrap_err();
        assert!(err.to_string().ends_with("cell.toml"), "{err}");
        assert_eq!(field_of(err), "battery.cell.min_voltage_v");
        let extra = format!("{A123_AMP20_TOML}\ncolour = \"blue\"\n");
        std::fs::write(dir.path().join("cell.toml"), extra).unwrap();
        assert_eq!(
            field_of(source.build(Some(dir.path())).unwrap_err()),
            "battery.cell.colour"
        );
    }
}
