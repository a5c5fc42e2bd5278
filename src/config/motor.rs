//! The `[motor]` table as written, and the machine model it builds.
//!
//! `model = "willans"` (the default) takes the reference machine's
//! envelope (`peak_torque_nm`, `peak_power_w`, `max_rpm`), rotor geometry
//! and Willans coefficients (`e`, `p_loss_pa`); `model = "map"` takes a
//! measured map (`efficiency_map`: `efficiency` or `electrical_power_w` over
//! speed × torque, motoring and generating) and its torque envelope
//! (`max_torque`, a curve from 0 rpm to the maximum speed). A key of the
//! other model is an error. Both scale by `power_scale` (torque and power
//! together, docs/model.md §12); the mass is `mass_kg`, or the scaled peak power
//! over `specific_power_w_per_kg` (default 1400 W/kg).

use std::path::Path;

use serde::Deserialize;

use super::measured::{
    check_model_keys, read_curve, read_grid, required, CurveSpec, GridSpec, ModelKind, Source,
    MOTOR_QUANTITIES,
};
use crate::components::motor::{
    envelope_peak_power_w, MapMotor, MapMotorParams, MotorModel, WillansMotor, WillansMotorParams,
};
use crate::components::polynomial::Polynomial;
use crate::error::{require_plausible, require_positive, Result};
use crate::units::RADPS_PER_RPM;

/// The `[motor]` table of a vehicle file, as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// The model: `willans` (default) or `map`.
    #[serde(default)]
    pub model: ModelKind,
    /// Willans: peak torque of the reference machine, N·m.
    pub peak_torque_nm: Option<f64>,
    /// Willans: peak power of the reference machine, W.
    pub peak_power_w: Option<f64>,
    /// Willans: maximum speed, rpm (the fits' range; kept when scaling).
    pub max_rpm: Option<f64>,
    /// Willans: rotor volume V_r of the reference machine, m³.
    pub rotor_volume_m3: Option<f64>,
    /// Willans: rotor radius r_m, m (kept when scaling).
    pub rotor_radius_m: Option<f64>,
    /// Willans: e(c_m) coefficients, constant term first (c_m in m/s).
    pub e: Option<Vec<f64>>,
    /// Willans: p_loss(c_m) coefficients in Pa, constant term first.
    pub p_loss_pa: Option<Vec<f64>>,
    /// Map: the reference machine's map (file or inline).
    pub efficiency_map: Option<Source<GridSpec>>,
    /// Map: the reference machine's torque envelope (file or inline).
    pub max_torque: Option<Source<CurveSpec>>,
    /// Factor on torque and power (and the Willans V_r), default 1.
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
    /// Default specific power incl. inverter, W/kg (docs/model.md §12).
    pub const DEFAULT_SPECIFIC_POWER_W_PER_KG: f64 = 1400.0;

    /// Validates the table and builds the (scaled) machine; a map's files
    /// are read relative to `base_dir`. Errors name `motor.<key>`.
    pub fn build(&self, base_dir: Option<&Path>) -> Result<MotorModel> {
        check_model_keys(
            "motor",
            self.model,
            &[
                ("peak_torque_nm", self.peak_torque_nm.is_some()),
                ("peak_power_w", self.peak_power_w.is_some()),
                ("max_rpm", self.max_rpm.is_some()),
                ("rotor_volume_m3", self.rotor_volume_m3.is_some()),
                ("rotor_radius_m", self.rotor_radius_m.is_some()),
                ("e", self.e.is_some()),
                ("p_loss_pa", self.p_loss_pa.is_some()),
            ],
            &[
                ("efficiency_map", self.efficiency_map.is_some()),
                ("max_torque", self.max_torque.is_some()),
            ],
        )?;
        require_plausible("motor.power_scale", self.power_scale, 100.0)?;
        Ok(match self.model {
            ModelKind::Willans => MotorModel::Willans(self.willans()?),
            ModelKind::Map => MotorModel::Map(self.map(base_dir)?),
        })
    }

    /// The Willans machine of this table (its model must be `willans`).
    pub fn willans(&self) -> Result<WillansMotor> {
        let value = |v: &Option<f64>, key: &str, max: f64| -> Result<f64> {
            let v = required("motor", v, key)?;
            require_plausible(&format!("motor.{key}"), v, max)?;
            Ok(v)
        };
        let peak_torque_nm = value(&self.peak_torque_nm, "peak_torque_nm", 100_000.0)?;
        let peak_power_w = value(&self.peak_power_w, "peak_power_w", 10.0e6)?;
        let max_rpm = value(&self.max_rpm, "max_rpm", 100_000.0)?;
        let rotor_volume_m3 = value(&self.rotor_volume_m3, "rotor_volume_m3", 10.0)?;
        let rotor_radius_m = value(&self.rotor_radius_m, "rotor_radius_m", 5.0)?;
        require_plausible("motor.power_scale", self.power_scale, 100.0)?;
        let e = Polynomial::new("motor.e", required("motor", &self.e, "e")?)?;
        let p_loss_pa = Polynomial::new(
            "motor.p_loss_pa",
            required("motor", &self.p_loss_pa, "p_loss_pa")?,
        )?;
        let peak_power_w = peak_power_w * self.power_scale;
        WillansMotor::new(WillansMotorParams {
            peak_torque_nm: peak_torque_nm * self.power_scale,
            peak_power_w,
            max_speed_radps: max_rpm * RADPS_PER_RPM,
            rotor_volume_m3: rotor_volume_m3 * self.power_scale,
            rotor_radius_m,
            e,
            p_loss_pa,
            mass_kg: self.mass_kg(peak_power_w)?,
        })
    }

    /// The map machine of this table.
    fn map(&self, base_dir: Option<&Path>) -> Result<MapMotor> {
        let map = required("motor", &self.efficiency_map, "efficiency_map")?;
        let electrical_power_w = map.build(
            "motor.efficiency_map",
            base_dir,
            |path| read_grid(path, &MOTOR_QUANTITIES),
            |grid| grid.power_table("motor.efficiency_map", &MOTOR_QUANTITIES, 0.0),
        )?;
        let envelope = required("motor", &self.max_torque, "max_torque")?;
        let max_torque_nm = envelope.build("motor.max_torque", base_dir, read_curve, |curve| {
            curve.torque_table("motor.max_torque")
        })?;
        let peak_power_w = envelope_peak_power_w(&max_torque_nm) * self.power_scale;
        MapMotor::new(MapMotorParams {
            electrical_power_w,
            max_torque_nm,
            power_scale: self.power_scale,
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::components::motor::Motor;

    /// The Bosch IMG of docs/model.md §12 (study data), for tests.
    pub(crate) fn bosch_img_spec() -> MotorSpec {
        MotorSpec {
            model: ModelKind::Willans,
            peak_torque_nm: Some(337.0),
            peak_power_w: Some(73_000.0),
            max_rpm: Some(7000.0),
            rotor_volume_m3: Some(0.005665),
            rotor_radius_m: Some(0.135),
            e: Some(vec![0.749, 0.0036, 1.6711e-6, -4.7293e-7, 2.6756e-9]),
            p_loss_pa: Some(vec![13.5429, -2.1246, 0.1051, -3.6401e-4, -2.8643e-6]),
            efficiency_map: None,
            max_torque: None,
            power_scale: 1.0,
            mass_kg: None,
            specific_power_w_per_kg: None,
        }
    }

    fn bosch_img() -> WillansMotor {
        bosch_img_spec().willans().unwrap()
    }

    #[test]
    fn scaling_doubles_torque_power_rotor_volume_and_mass() {
        let base = bosch_img();
        let doubled = MotorSpec {
            power_scale: 2.0,
            ..bosch_img_spec()
        }
        .willans()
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
        assert_eq!(given.willans().unwrap().mass_kg(), 40.0);
        let specific = MotorSpec {
            specific_power_w_per_kg: Some(2000.0),
            ..bosch_img_spec()
        };
        assert!((specific.willans().unwrap().mass_kg() - 36.5).abs() < 1e-12);
    }

    #[test]
    fn bad_motor_inputs_name_the_key() {
        let bad = |f: fn(&mut MotorSpec)| {
            let mut spec = bosch_img_spec();
            f(&mut spec);
            let err = spec.build(None).unwrap_err().to_string();
            err.split(':').next().unwrap().to_string()
        };
        assert_eq!(
            bad(|s| s.peak_torque_nm = Some(0.0)),
            "motor.peak_torque_nm"
        );
        assert_eq!(bad(|s| s.max_rpm = Some(f64::NAN)), "motor.max_rpm");
        assert_eq!(bad(|s| s.power_scale = -1.0), "motor.power_scale");
        assert_eq!(bad(|s| s.mass_kg = Some(0.0)), "motor.mass_kg");
        assert_eq!(bad(|s| s.p_loss_pa = Some(vec![])), "motor.p_loss_pa");
        // e = 0.5 − 0.01·c_m turns negative below c_m,max ≈ 99 m/s.
        assert_eq!(bad(|s| s.e = Some(vec![0.5, -0.01])), "motor.e");
        assert_eq!(bad(|s| s.e = Some(vec![1.05])), "motor.e");
        assert_eq!(bad(|s| s.rotor_radius_m = None), "motor");
        assert_eq!(bad(|s| s.model = ModelKind::Map), "motor.peak_torque_nm");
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
}
