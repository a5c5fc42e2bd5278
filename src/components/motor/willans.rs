//! Electric machine: Willans model (docs/model.md §12).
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
//! beyond it: c_m is clamped to [0, c_m,max] and callers check
//! [`Motor::max_speed_radps`] first (a step above it is a trace miss, §12).
//! At fixed ω the electrical power is affine in T on each branch, with a kink
//! at T = 0. Scaling by power (`power_scale`) is the loader's job (`config`):
//! T_peak, P_peak and V_r scale together, so the scaled machine's P_el at
//! (ω, k·T) is k times the reference's at (ω, T).
//!
//! Choices where §12 is silent: e must lie in (0, 1] over [0, c_m,max] (an
//! e above 1 would create energy when generating); at ω = 0 the model's
//! electrical power is zero; speeds are taken as ω ≥ 0 (forward driving).

use super::{Motor, MotorSpeedLine};
use crate::components::polynomial::Polynomial;
use crate::error::{require_positive, Error, Result};

/// The values a Willans machine is built from (SI, already scaled).
#[derive(Debug, Clone, PartialEq)]
pub struct WillansMotorParams {
    /// Peak shaft torque T_peak, N·m.
    pub peak_torque_nm: f64,
    /// Peak shaft power P_peak, W.
    pub peak_power_w: f64,
    /// Maximum speed ω_max (the fits' range), rad/s.
    pub max_speed_radps: f64,
    /// Rotor volume V_r, m³.
    pub rotor_volume_m3: f64,
    /// Rotor radius r_m, m.
    pub rotor_radius_m: f64,
    /// e(c_m), dimensionless, c_m in m/s.
    pub e: Polynomial,
    /// p_loss(c_m), Pa, c_m in m/s.
    pub p_loss_pa: Polynomial,
    /// Mass with inverter, kg.
    pub mass_kg: f64,
}

/// A Willans-model electric machine (docs/model.md §12).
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

/// Points at which e(c_m) is checked over [0, c_m,max].
const E_CHECK_POINTS: usize = 1000;

impl WillansMotor {
    /// Builds and validates a machine; errors name `motor.<key>`.
    pub fn new(params: WillansMotorParams) -> Result<Self> {
        require_positive("motor.peak_torque_nm", params.peak_torque_nm)?;
        require_positive("motor.peak_power_w", params.peak_power_w)?;
        require_positive("motor.max_rpm", params.max_speed_radps)?;
        require_positive("motor.rotor_volume_m3", params.rotor_volume_m3)?;
        require_positive("motor.rotor_radius_m", params.rotor_radius_m)?;
        require_positive("motor.mass_kg", params.mass_kg)?;
        let max_rotor_speed_mps = params.max_speed_radps * params.rotor_radius_m;
        check_e_in_unit_interval(&params.e, max_rotor_speed_mps)?;
        check_losses_not_negative(&params.p_loss_pa, max_rotor_speed_mps)?;
        Ok(WillansMotor {
            peak_torque_nm: params.peak_torque_nm,
            peak_power_w: params.peak_power_w,
            max_speed_radps: params.max_speed_radps,
            two_rotor_volume_m3: 2.0 * params.rotor_volume_m3,
            rotor_radius_m: params.rotor_radius_m,
            max_rotor_speed_mps,
            e: params.e,
            p_loss_pa: params.p_loss_pa,
            mass_kg: params.mass_kg,
        })
    }

    /// Rotor volume V_r, m³.
    pub fn rotor_volume_m3(&self) -> f64 {
        0.5 * self.two_rotor_volume_m3
    }

    /// Rotor radius r_m, m.
    pub fn rotor_radius_m(&self) -> f64 {
        self.rotor_radius_m
    }

    /// (e, p_loss in Pa) at `speed_radps`, with c_m clamped to [0, c_m,max]
    /// so the fits are never evaluated beyond ω_max.
    #[inline]
    fn coefficients_at(&self, speed_radps: f64) -> (f64, f64) {
        let c_m = (speed_radps * self.rotor_radius_m).clamp(0.0, self.max_rotor_speed_mps);
        (self.e.eval(c_m), self.p_loss_pa.eval(c_m))
    }
}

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

/// p_loss ≥ 0 over [0, c_m,max]: with e in (0, 1] the motoring efficiency
/// is then at most 1 and generating returns at most the shaft power.
fn check_losses_not_negative(p_loss_pa: &Polynomial, max_rotor_speed_mps: f64) -> Result<()> {
    for i in 0..=E_CHECK_POINTS {
        let c_m = max_rotor_speed_mps * i as f64 / E_CHECK_POINTS as f64;
        let value = p_loss_pa.eval(c_m);
        if value.is_nan() || value < 0.0 {
            return Err(Error::invalid(
                "motor.p_loss_pa",
                format!(
                    "must not be negative for rotor speeds 0 to {max_rotor_speed_mps:.3} m/s \
                     (losses would create energy); is {value} Pa at {c_m:.3} m/s"
                ),
            ));
        }
    }
    Ok(())
}

impl Motor for WillansMotor {
    type AtSpeed<'a> = MotorSpeedLine;

    #[inline(always)]
    fn at_speed(&self, speed_radps: f64) -> MotorSpeedLine {
        let (e, p_loss_pa) = self.coefficients_at(speed_radps);
        MotorSpeedLine::new(
            speed_radps,
            self.max_torque_nm(speed_radps),
            p_loss_pa * self.two_rotor_volume_m3,
            e,
        )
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

    /// Along the envelope T·ω ≤ P_peak, so P_el = (T·ω + p_loss·2V_r·ω)/e
    /// is at most (P_peak + max p_loss·2V_r·ω_max)/min e over
    /// [0, c_m,max] ([`Polynomial::bounds_on`]).
    fn full_load_electrical_bound_w(&self) -> f64 {
        let (e_min, _) = self.e.bounds_on(0.0, self.max_rotor_speed_mps);
        let (_, p_loss_max) = self.p_loss_pa.bounds_on(0.0, self.max_rotor_speed_mps);
        let loss_w = p_loss_max.max(0.0) * self.two_rotor_volume_m3 * self.max_speed_radps;
        if e_min > 0.0 {
            (self.peak_power_w + loss_w) / e_min
        } else {
            f64::INFINITY
        }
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::components::motor::MotorAtSpeed;
    use crate::units::RADPS_PER_RPM;

    /// The Bosch IMG of docs/model.md §12 (study data).
    pub(crate) fn bosch_img() -> WillansMotor {
        WillansMotor::new(WillansMotorParams {
            peak_torque_nm: 337.0,
            peak_power_w: 73_000.0,
            max_speed_radps: 7000.0 * RADPS_PER_RPM,
            rotor_volume_m3: 0.005665,
            rotor_radius_m: 0.135,
            e: Polynomial::new("e", vec![0.749, 0.0036, 1.6711e-6, -4.7293e-7, 2.6756e-9]).unwrap(),
            p_loss_pa: Polynomial::new("p", vec![13.5429, -2.1246, 0.1051, -3.6401e-4, -2.8643e-6])
                .unwrap(),
            mass_kg: 73_000.0 / 1400.0,
        })
        .unwrap()
    }

    #[test]
    fn the_full_load_bound_holds_and_a_covered_envelope_gives_the_same_torque() {
        use crate::components::motor::{covers_envelope, full_load_torque_nm};
        let motor = bosch_img();
        let bound_w = motor.full_load_electrical_bound_w();
        let speeds = (0..=7000).map(|i| motor.max_speed_radps() * i as f64 / 7000.0);
        let most_w = speeds
            .clone()
            .map(|w| motor.electrical_power_w(w, motor.max_torque_nm(w)))
            .fold(0.0, f64::max);
        // Close: the loss bound takes the highest loss at the highest speed.
        assert!(
            most_w <= bound_w && bound_w < 1.2 * most_w,
            "{most_w} W, bound {bound_w} W"
        );
        for electrical_w in [bound_w * 1.000_001, 2.0 * bound_w] {
            assert!(covers_envelope(&motor, electrical_w));
            for w in speeds
                .clone()
                .chain([0.0, 1e-9, motor.max_speed_radps() + 1.0])
            {
                let full = full_load_torque_nm(&motor, w, electrical_w, false);
                let covered = full_load_torque_nm(&motor, w, electrical_w, true);
                assert_eq!(
                    full.to_bits(),
                    covered.to_bits(),
                    "{w} rad/s, {electrical_w} W"
                );
            }
        }
        assert!(!covers_envelope(&motor, 0.99 * most_w));
    }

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
    fn torque_for_power_inverts_both_branches() {
        let motor = bosch_img();
        let line = motor.at_speed(300.0);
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
