//! The `[engine]` table as written, and the engine model it builds.
//!
//! `model = "willans"` (the default) takes the Willans coefficients (`e`,
//! `p_loss_bar`, `pma_max_bar`, optional `peak_torque_nm`); `model = "map"`
//! takes a measured fuel map (`fuel_map`), its full-load curve (`full_load`)
//! and optionally the heating value the map's fuel flow refers to
//! (`lhv_mj_per_kg`, default: the `[fuel]` table's). A key of the other
//! model is an error. Both models belong to the reference geometry of
//! `[engine.reference]` and scale with `displacement_l` by the rules of
//! docs/model.md §5: stroke by the cube root of the displacement ratio, redline at
//! the reference's maximum mean piston speed, mass per litre — each unless
//! given. Idle speed, launch speed and the accessory load are the vehicle's.

use std::path::Path;

use serde::Deserialize;

use super::measured::{
    check_model_keys, read_curve, read_grid, required, CurveSpec, GridSpec, ModelKind, Source,
    ENGINE_QUANTITIES,
};
use crate::components::engine::{
    Engine, EngineModel, MapEngine, MapEngineParams, WillansEngine, WillansParams,
};
use crate::components::polynomial::Polynomial;
use crate::error::{require_plausible, Error, Result};
use crate::units::{M3_PER_L, PA_PER_BAR, RADPS_PER_RPM};

/// The engine the coefficients or the map belong to (`[engine.reference]`).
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
    /// The model: `willans` (default) or `map`.
    #[serde(default)]
    pub model: ModelKind,
    /// The geometry the coefficients or the map belong to.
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
    /// Clutch launch speed, rpm (default: the speed of peak torque).
    pub launch_rpm: Option<f64>,
    /// Mechanical accessory load on the engine, W.
    #[serde(default)]
    pub accessory_w: f64,
    /// Willans: maximum fuel mean effective pressure p_ma,max, bar.
    pub pma_max_bar: Option<f64>,
    /// Willans: declared peak-torque cap, N·m.
    pub peak_torque_nm: Option<f64>,
    /// Willans: e(c_m) coefficients, constant term first (c_m in m/s).
    pub e: Option<Vec<f64>>,
    /// Willans: p_loss(c_m) coefficients in bar, constant term first.
    pub p_loss_bar: Option<Vec<f64>>,
    /// Map: the reference engine's fuel map (file or inline).
    pub fuel_map: Option<Source<GridSpec>>,
    /// Map: the reference engine's full-load curve (file or inline).
    pub full_load: Option<Source<CurveSpec>>,
    /// Map: lower heating value the fuel flow refers to, MJ/kg (default:
    /// the vehicle's fuel's).
    pub lhv_mj_per_kg: Option<f64>,
}

/// The scaled engine's geometry in file units (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Geometry {
    displacement_l: f64,
    stroke_mm: f64,
    redline_rpm: f64,
    mass_kg: f64,
}

impl EngineSpec {
    /// Builds the (possibly scaled) engine of this table (docs/model.md §5); a
    /// map engine's files are read relative to `base_dir` and its fuel flow
    /// taken at `fuel_lhv_mj_per_kg` unless the table gives its own.
    pub fn build(&self, fuel_lhv_mj_per_kg: f64, base_dir: Option<&Path>) -> Result<EngineModel> {
        check_model_keys(
            "engine",
            self.model,
            &[
                ("e", self.e.is_some()),
                ("p_loss_bar", self.p_loss_bar.is_some()),
                ("pma_max_bar", self.pma_max_bar.is_some()),
                ("peak_torque_nm", self.peak_torque_nm.is_some()),
            ],
            &[
                ("fuel_map", self.fuel_map.is_some()),
                ("full_load", self.full_load.is_some()),
                ("lhv_mj_per_kg", self.lhv_mj_per_kg.is_some()),
            ],
        )?;
        Ok(match self.model {
            ModelKind::Willans => EngineModel::Willans(self.willans()?),
            ModelKind::Map => EngineModel::Map(self.map(fuel_lhv_mj_per_kg, base_dir)?),
        })
    }

    /// The scaled geometry: the given values, else the §5 rules.
    fn geometry(&self) -> Result<Geometry> {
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
        let stroke_mm = self
            .stroke_mm
            .unwrap_or_else(|| r.stroke_mm * (displacement_l / r.displacement_l).cbrt());
        Ok(Geometry {
            displacement_l,
            stroke_mm,
            redline_rpm: self
                .redline_rpm
                .unwrap_or_else(|| r.redline_rpm * r.stroke_mm / stroke_mm),
            mass_kg: self
                .mass_kg
                .unwrap_or_else(|| displacement_l * r.mass_kg / r.displacement_l),
        })
    }

    /// The Willans engine of this table (its model must be `willans`).
    pub fn willans(&self) -> Result<WillansEngine> {
        let g = self.geometry()?;
        let p_loss_bar = required("engine", &self.p_loss_bar, "p_loss_bar")?;
        let e = required("engine", &self.e, "e")?;
        let pma_max_bar = required("engine", &self.pma_max_bar, "pma_max_bar")?;
        require_plausible("engine.pma_max_bar", pma_max_bar, 200.0)?;
        let bar_to_pa: Vec<f64> = p_loss_bar.iter().map(|c| c * PA_PER_BAR).collect();
        WillansEngine::new(WillansParams {
            displacement_m3: g.displacement_l * M3_PER_L,
            stroke_m: g.stroke_mm / 1000.0,
            idle_speed_radps: self.idle_rpm * RADPS_PER_RPM,
            max_speed_radps: g.redline_rpm * RADPS_PER_RPM,
            pma_max_pa: pma_max_bar * PA_PER_BAR,
            torque_cap_nm: self.peak_torque_nm.unwrap_or(f64::INFINITY),
            e: Polynomial::new("engine.e", e)?,
            p_loss_pa: Polynomial::new("engine.p_loss_bar", bar_to_pa)?,
            mass_kg: g.mass_kg,
        })
    }

    /// The map engine of this table.
    fn map(&self, fuel_lhv_mj_per_kg: f64, base_dir: Option<&Path>) -> Result<MapEngine> {
        let g = self.geometry()?;
        let lhv_mj_per_kg = self.lhv_mj_per_kg.unwrap_or(fuel_lhv_mj_per_kg);
        require_plausible("engine.lhv_mj_per_kg", lhv_mj_per_kg, 1000.0)?;
        let fuel_map = required("engine", &self.fuel_map, "fuel_map")?;
        let fuel_power_w = fuel_map.build(
            "engine.fuel_map",
            base_dir,
            |path| read_grid(path, &ENGINE_QUANTITIES),
            |grid| grid.power_table("engine.fuel_map", &ENGINE_QUANTITIES, lhv_mj_per_kg * 1e6),
        )?;
        let full_load = required("engine", &self.full_load, "full_load")?;
        let full_load_nm = full_load.build("engine.full_load", base_dir, read_curve, |curve| {
            curve.torque_table("engine.full_load")
        })?;
        let r = &self.reference;
        MapEngine::new(MapEngineParams {
            fuel_power_w,
            full_load_nm,
            reference_displacement_m3: r.displacement_l * M3_PER_L,
            reference_stroke_m: r.stroke_mm / 1000.0,
            displacement_m3: g.displacement_l * M3_PER_L,
            stroke_m: g.stroke_mm / 1000.0,
            idle_speed_radps: self.idle_rpm * RADPS_PER_RPM,
            max_speed_radps: g.redline_rpm * RADPS_PER_RPM,
            mass_kg: g.mass_kg,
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The Honda R18A on the §5 reference coefficients.
    pub(crate) fn r18a_spec() -> EngineSpec {
        EngineSpec {
            model: ModelKind::Willans,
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
            launch_rpm: None,
            accessory_w: 8000.0,
            pma_max_bar: Some(32.8),
            peak_torque_nm: None,
            e: Some(vec![0.361, 0.00999, -0.00019]),
            p_loss_bar: Some(vec![1.0409, 0.0926, 0.0049]),
            fuel_map: None,
            full_load: None,
            lhv_mj_per_kg: None,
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
        let engine = spec.willans().unwrap();
        assert!(
            rel(engine.stroke_m() * 1000.0, 83.867) < 1e-4,
            "{}",
            engine.stroke_m()
        );
        assert!(rel(engine.max_speed_radps() / RADPS_PER_RPM, 6974.3) < 1e-5);
        assert!(rel(engine.mass_kg(), 89.547) < 1e-5);
    }

    fn error(spec: EngineSpec) -> String {
        spec.build(41.184, None).unwrap_err().to_string()
    }

    #[test]
    fn bad_engine_inputs_name_the_key() {
        let redline = EngineSpec {
            redline_rpm: Some(700.0),
            ..r18a_spec()
        };
        assert!(error(redline)
            .starts_with("engine.redline_rpm: redline 700 rpm must be above idle 750 rpm"),);
        let e = EngineSpec {
            e: Some(vec![0.0]),
            ..r18a_spec()
        };
        assert!(error(e).starts_with("engine.e: e(c_m) must lie in (0, 1)"));
        let empty = EngineSpec {
            e: Some(vec![]),
            ..r18a_spec()
        };
        assert!(error(empty).starts_with("engine.e:"));
        let missing = EngineSpec {
            pma_max_bar: None,
            ..r18a_spec()
        };
        assert_eq!(error(missing), "engine: missing field `pma_max_bar`");
    }

    #[test]
    fn a_key_of_the_other_model_is_an_error() {
        let willans_with_map = EngineSpec {
            lhv_mj_per_kg: Some(43.0),
            ..r18a_spec()
        };
        assert_eq!(
            error(willans_with_map),
            "engine.lhv_mj_per_kg: is a key of `model = \"map\"`; this [engine] is \
             `model = \"willans\"` (the default)"
        );
        let map_with_willans = EngineSpec {
            model: ModelKind::Map,
            ..r18a_spec()
        };
        assert_eq!(
            error(map_with_willans),
            "engine.e: is a key of `model = \"willans\"`; this [engine] is `model = \"map\"`"
        );
        let bare_map = EngineSpec {
            model: ModelKind::Map,
            e: None,
            p_loss_bar: None,
            pma_max_bar: None,
            ..r18a_spec()
        };
        assert_eq!(error(bare_map), "engine: missing field `fuel_map`");
    }
}
