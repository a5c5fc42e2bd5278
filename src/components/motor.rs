//! Electric machine: Willans model (MODEL.md §12).
//!
//! At shaft torque T (N·m) and speed ω (rad/s), with rotor volume V_r (m³) and
//! rotor radius r_m (m): p_me = T/(2·V_r) (Pa), c_m = ω·r_m (m/s), and e(c_m),
//! p_loss(c_m) polynomials (p_loss in Pa).
//!
//! * motoring (T ≥ 0, T = 0 included): P_el = ((p_me + p_loss)/e)·2V_r·ω
//! * generating (T < 0): P_el = (e·p_me + p_loss)·2V_r·ω (negative = charging)
//! * envelope: |T| ≤ min(T_peak, P_peak/ω) for 0 ≤ ω ≤ ω_max, zero above ω_max
//!
//! The polynomial fits hold only up to ω_max, so they are never evaluated
//! beyond it: c_m is clamped to [0, c_m,max] inside [`Motor::electrical_power_w`]
//! and callers check [`Motor::max_speed_radps`] first (a step above it is a
//! trace miss, §12). At fixed ω the electrical power is affine in T on each
//! branch, with a kink at T = 0.
//!
//! Scaling by `power_scale` k: T_peak, P_peak and V_r are multiplied by k; r_m,
//! ω_max and the coefficients are kept, so the scaled machine's P_el at (ω, k·T)
//! is k times the reference's at (ω, T). Mass = P_peak / specific power
//! (default 1.4 kW/kg, inverter included) unless `mass_kg` is given; a given
//! `mass_kg` is the mass of the machine as built (after scaling) and takes
//! precedence over `specific_power_w_per_kg`.
//!
//! Choices where §12 is silent: e must lie in (0, 1] over [0, c_m,max] (an
//! e above 1 would create energy when generating); at ω = 0 the model's
//! electrical power is zero; speeds are taken as ω ≥ 0 (forward driving).

use serde::Deserialize;

use crate::components::polynomial::Polynomial;
use crate::error::{require_positive, Error, Result};
use crate::units::RADPS_PER_RPM;

/// An electric machine (motor/generator) seen from its shaft and its DC bus.
pub trait Motor {
    /// Electrical (DC) power at shaft speed `speed_radps` ≥ 0 and torque
    /// `torque_nm` (> 0 motoring, < 0 generating), W; negative = the machine
    /// charges. Callers keep the point within the envelope; the model is never
    /// evaluated above [`Motor::max_speed_radps`]. Does not allocate or fail.
    fn electrical_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64;

    /// Largest torque magnitude at `speed_radps`, motoring and generating
    /// alike, N·m; zero above [`Motor::max_speed_radps`].
    fn max_torque_nm(&self, speed_radps: f64) -> f64;

    /// Highest allowed shaft speed (inclusive), rad/s.
    fn max_speed_radps(&self) -> f64;

    /// Peak shaft torque, N·m.
    fn peak_torque_nm(&self) -> f64;

    /// Peak shaft power, W.
    fn peak_power_w(&self) -> f64;

    /// Mass of the machine with its inverter, kg.
    fn mass_kg(&self) -> f64;

    /// The machine's affine power lines at `speed_radps` (≤ ω_max).
    fn speed_line(&self, speed_radps: f64) -> MotorSpeedLine;

    /// Efficiency at a point: P_mech/P_el motoring, P_el/P_mech generating;
    /// `None` at zero speed or torque and outside the envelope. At small
    /// generating torques it can be ≤ 0 (the losses exceed the shaft power).
    fn efficiency(&self, speed_radps: f64, torque_nm: f64) -> Option<f64> {
        let in_envelope = speed_radps > 0.0
            && speed_radps <= self.max_speed_radps()
            && torque_nm != 0.0
            && torque_nm.abs() <= self.max_torque_nm(speed_radps);
        if !in_envelope {
            return None;
        }
        let mechanical_w = speed_radps * torque_nm;
        let electrical_w = self.electrical_power_w(speed_radps, torque_nm);
        Some(if torque_nm > 0.0 {
            mechanical_w / electrical_w
        } else {
            electrical_w / mechanical_w
        })
    }

    /// The best motoring efficiency over the envelope, by a grid search of
    /// [`PEAK_EFFICIENCY_SPEEDS`] speeds up to ω_max (inclusive) and
    /// [`PEAK_EFFICIENCY_TORQUES`] torques up to the envelope (inclusive).
    fn peak_efficiency(&self) -> EfficiencyPoint {
        let mut best = EfficiencyPoint::default();
        for i in 1..=PEAK_EFFICIENCY_SPEEDS {
            let speed_radps = self.max_speed_radps() * i as f64 / PEAK_EFFICIENCY_SPEEDS as f64;
            let limit_nm = self.max_torque_nm(speed_radps);
            for j in 1..=PEAK_EFFICIENCY_TORQUES {
                let torque_nm = limit_nm * j as f64 / PEAK_EFFICIENCY_TORQUES as f64;
                match self.efficiency(speed_radps, torque_nm) {
                    Some(efficiency) if efficiency > best.efficiency => {
                        best = EfficiencyPoint {
                            efficiency,
                            speed_radps,
                            torque_nm,
                        }
                    }
                    _ => {}
                }
            }
        }
        best
    }
}

/// A machine at one speed: electrical power is affine in torque on each
/// branch, P_el = (T + T_loss)·ω/e motoring (T ≥ 0) and (e·T + T_loss)·ω
/// generating (T < 0), with T_loss = 2V_r·p_loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorSpeedLine {
    /// Shaft speed, rad/s.
    pub speed_radps: f64,
    /// Torque envelope magnitude, N·m.
    pub max_torque_nm: f64,
    /// Loss torque T_loss = 2V_r·p_loss, N·m.
    pub loss_torque_nm: f64,
    /// Internal efficiency e.
    pub e: f64,
}

impl MotorSpeedLine {
    /// Electrical power at shaft torque `torque_nm`, W (< 0 charging).
    #[inline]
    pub fn electrical_power_w(&self, torque_nm: f64) -> f64 {
        if torque_nm >= 0.0 {
            (torque_nm + self.loss_torque_nm) * self.speed_radps / self.e
        } else {
            (self.e * torque_nm + self.loss_torque_nm) * self.speed_radps
        }
    }

    /// The shaft torque whose electrical power is `power_w`, N·m: the
    /// motoring branch down to T = 0, the generating branch below; powers in
    /// the gap at the kink map to T = 0. Not clamped to the envelope.
    #[inline]
    pub fn torque_for_power_nm(&self, power_w: f64) -> f64 {
        if self.speed_radps <= 0.0 {
            return 0.0;
        }
        let per_speed = power_w / self.speed_radps;
        let motoring = per_speed * self.e - self.loss_torque_nm;
        if motoring >= 0.0 {
            return motoring;
        }
        ((per_speed - self.loss_torque_nm) / self.e).min(0.0)
    }
}

/// Speeds of the [`Motor::peak_efficiency`] grid.
pub const PEAK_EFFICIENCY_SPEEDS: usize = 400;
/// Torques per speed of the [`Motor::peak_efficiency`] grid.
pub const PEAK_EFFICIENCY_TORQUES: usize = 100;

/// An operating point and its efficiency.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EfficiencyPoint {
    /// Efficiency, fraction.
    pub efficiency: f64,
    /// Shaft speed, rad/s.
    pub speed_radps: f64,
    /// Shaft torque, N·m.
    pub torque_nm: f64,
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
        require_positive("motor.peak_torque_nm", self.peak_torque_nm)?;
        require_positive("motor.peak_power_w", self.peak_power_w)?;
        require_positive("motor.max_rpm", self.max_rpm)?;
        require_positive("motor.rotor_volume_m3", self.rotor_volume_m3)?;
        require_positive("motor.rotor_radius_m", self.rotor_radius_m)?;
        require_positive("motor.power_scale", self.power_scale)?;
        let e = Polynomial::new("motor.e", self.e.clone())?;
        let p_loss_pa = Polynomial::new("motor.p_loss_pa", self.p_loss_pa.clone())?;
        let max_speed_radps = self.max_rpm * RADPS_PER_RPM;
        check_e_in_unit_interval(&e, max_speed_radps * self.rotor_radius_m)?;
        let peak_power_w = self.peak_power_w * self.power_scale;
        Ok(WillansMotor {
            peak_torque_nm: self.peak_torque_nm * self.power_scale,
            peak_power_w,
            max_speed_radps,
            two_rotor_volume_m3: 2.0 * self.rotor_volume_m3 * self.power_scale,
            rotor_radius_m: self.rotor_radius_m,
            max_rotor_speed_mps: max_speed_radps * self.rotor_radius_m,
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

/// Points at which e(c_m) is checked over [0, c_m,max].
const E_CHECK_POINTS: usize = 1000;

fn check_e_in_unit_interval(e: &Polynomial, max_rotor_speed_mps: f64) -> Result<()> {
    for i in 0..=E_CHECK_POINTS {
        let c_m = max_rotor_speed_mps * i as f64 / E_CHECK_POINTS as f64;
        let value = e.eval(c_m);
        if !(value > 0.0 && value <= 1.0) {
            return Err(Error::invalid(
                "motor.e",
                format!(
                    "must lie in (0, 1] for rotor speeds 0 to {max_rotor_speed_mps:.3} m/s; \
                     is {value} at {c_m:.3} m/s"
                ),
            ));
        }
    }
    Ok(())
}

/// A Willans-model electric machine (MODEL.md §12), already scaled.
#[derive(Debug, Clone, PartialEq)]
pub struct WillansMotor {
    peak_torque_nm: f64,
    peak_power_w: f64,
    max_speed_radps: f64,
    two_rotor_volume_m3: f64,
    rotor_radius_m: f64,
    max_rotor_speed_mps: f64,
    e: Polynomial,
    p_loss_pa: Polynomial,
    mass_kg: f64,
}

impl WillansMotor {
    /// Rotor volume V_r (after scaling), m³.
    pub fn rotor_volume_m3(&self) -> f64 {
        0.5 * self.two_rotor_volume_m3
    }

    /// Rotor radius r_m, m.
    pub fn rotor_radius_m(&self) -> f64 {
        self.rotor_radius_m
    }

    /// Base speed P_peak/T_peak, where the power limit takes over, rad/s.
    pub fn base_speed_radps(&self) -> f64 {
        self.peak_power_w / self.peak_torque_nm
    }

    /// (e, p_loss in Pa) at `speed_radps`, with c_m clamped to [0, c_m,max]
    /// so the fits are never evaluated beyond ω_max.
    #[inline]
    fn coefficients_at(&self, speed_radps: f64) -> (f64, f64) {
        let c_m = (speed_radps * self.rotor_radius_m).clamp(0.0, self.max_rotor_speed_mps);
        (self.e.eval(c_m), self.p_loss_pa.eval(c_m))
    }
}

impl Motor for WillansMotor {
    #[inline]
    fn electrical_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        self.speed_line(speed_radps).electrical_power_w(torque_nm)
    }

    #[inline]
    fn speed_line(&self, speed_radps: f64) -> MotorSpeedLine {
        let (e, p_loss_pa) = self.coefficients_at(speed_radps);
        MotorSpeedLine {
            speed_radps,
            max_torque_nm: self.max_torque_nm(speed_radps),
            loss_torque_nm: p_loss_pa * self.two_rotor_volume_m3,
            e,
        }
    }

    #[inline]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        let speed_radps = speed_radps.abs();
        if speed_radps > self.max_speed_radps || speed_radps.is_nan() {
            0.0
        } else if speed_radps * self.peak_torque_nm <= self.peak_power_w {
            self.peak_torque_nm
        } else {
            self.peak_power_w / speed_radps
        }
    }

    fn max_speed_radps(&self) -> f64 {
        self.max_speed_radps
    }

    fn peak_torque_nm(&self) -> f64 {
        self.peak_torque_nm
    }

    fn peak_power_w(&self) -> f64 {
        self.peak_power_w
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
}

/// The Bosch IMG of MODEL.md §12 (study data), for tests.
#[cfg(test)]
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

/// The built Bosch IMG of MODEL.md §12, for tests.
#[cfg(test)]
pub(crate) fn bosch_img() -> WillansMotor {
    bosch_img_spec().build().unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bosch_img_peak_efficiency_is_89_9_percent() {
        let peak = bosch_img().peak_efficiency();
        assert!((peak.efficiency - 0.899).abs() < 0.002, "{peak:?}");
        assert!(peak.speed_radps <= bosch_img().max_speed_radps());
        let limit = bosch_img().max_torque_nm(peak.speed_radps);
        assert!(peak.torque_nm <= limit + 1e-9);
    }

    #[test]
    fn motoring_power_follows_the_willans_formula() {
        let m = bosch_img();
        let (speed, torque) = (300.0, 150.0);
        let c_m: f64 = speed * 0.135;
        let e = 0.749 + 0.0036 * c_m + 1.6711e-6 * c_m.powi(2) - 4.7293e-7 * c_m.powi(3)
            + 2.6756e-9 * c_m.powi(4);
        let p_loss = 13.5429 - 2.1246 * c_m + 0.1051 * c_m.powi(2)
            - 3.6401e-4 * c_m.powi(3)
            - 2.8643e-6 * c_m.powi(4);
        let p_me = torque / (2.0 * 0.005665);
        let expected = (p_me + p_loss) / e * 2.0 * 0.005665 * speed;
        assert!((m.electrical_power_w(speed, torque) - expected).abs() < 1e-6);
        assert!(m.electrical_power_w(speed, torque) > speed * torque);
    }

    #[test]
    fn generating_power_is_negative_and_smaller_than_the_shaft_power() {
        let m = bosch_img();
        for &(speed, torque) in &[(100.0, -300.0), (400.0, -150.0), (700.0, -100.0)] {
            let electrical = m.electrical_power_w(speed, torque);
            let mechanical = speed * torque;
            assert!(electrical < 0.0, "{speed} {torque}: {electrical}");
            assert!(electrical.abs() < mechanical.abs());
            let eta = m.efficiency(speed, torque).unwrap();
            assert!(eta > 0.0 && eta < 1.0);
        }
    }

    #[test]
    fn zero_torque_uses_the_motoring_branch() {
        let m = bosch_img();
        let spinning = m.electrical_power_w(500.0, 0.0);
        assert!(spinning > 0.0, "{spinning}");
        assert!(m.efficiency(500.0, 0.0).is_none());
        assert_eq!(m.electrical_power_w(0.0, 100.0), 0.0);
    }

    #[test]
    fn envelope_is_torque_then_power_then_nothing() {
        let m = bosch_img();
        let base = 73_000.0 / 337.0;
        assert!((m.base_speed_radps() - base).abs() < 1e-12);
        assert_eq!(m.max_torque_nm(0.0), 337.0);
        assert_eq!(m.max_torque_nm(0.5 * base), 337.0);
        assert!((m.max_torque_nm(2.0 * base) - 73_000.0 / (2.0 * base)).abs() < 1e-9);
        let max = 7000.0 * RADPS_PER_RPM;
        assert!((m.max_speed_radps() - max).abs() < 1e-12);
        assert!((m.max_torque_nm(max) - 73_000.0 / max).abs() < 1e-9);
        assert_eq!(m.max_torque_nm(max * 1.0001), 0.0);
        assert!(m.efficiency(max * 1.0001, 10.0).is_none());
        assert!(m.efficiency(2.0 * base, 337.0).is_none());
    }

    #[test]
    fn power_is_never_extrapolated_above_the_maximum_speed() {
        let m = bosch_img();
        let max = m.max_speed_radps();
        let at_max = m.electrical_power_w(max, 50.0);
        let above = m.electrical_power_w(2.0 * max, 50.0);
        // Coefficients held at c_m,max: only the explicit ω factor changes.
        assert!((above - 2.0 * at_max).abs() < 1e-6 * at_max.abs());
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
    fn bad_inputs_name_the_key() {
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

    #[test]
    fn torque_for_power_inverts_both_branches() {
        let motor = bosch_img();
        let line = motor.speed_line(300.0);
        for torque in [150.0, 20.0, 0.0, -30.0, -200.0] {
            let power = line.electrical_power_w(torque);
            assert!(
                (line.torque_for_power_nm(power) - torque).abs() < 1e-9,
                "{torque}"
            );
            assert!((motor.electrical_power_w(300.0, torque) - power).abs() < 1e-9);
        }
    }
}
