//! Transmissions (docs/model.md §6): a stepped gearbox (ratios × final drive,
//! `ratio_scale` multiplying every gear) or a single reduction, with one
//! driveline efficiency η_dr.
//!
//! Input torque for wheel force F: T_in = F·r_w/(G·η) when driving,
//! F·r_w·η/G when the wheels drive the input; input speed ω_in = G·v̄/r_w.

use std::fmt;

use serde::Deserialize;

use crate::error::{require_at_least, require_non_negative, require_plausible, Error, Result};

/// The most gears a gearbox may have (per-gear results use fixed arrays).
pub const MAX_GEARS: usize = 12;
/// Largest plausible gear or final-drive ratio.
pub const MAX_RATIO: f64 = 50.0;
/// Largest plausible factor on every gear ratio.
pub const MAX_RATIO_SCALE: f64 = 10.0;
/// Smallest plausible overall ratio (gear × final drive × scale): below it a
/// machine would turn slower than a hundredth of the wheels.
pub const MIN_OVERALL_RATIO: f64 = 0.01;
/// Smallest plausible gear ratio (an overdrive is about 0.5).
pub const MIN_GEAR_RATIO: f64 = 0.1;
/// Smallest plausible final drive.
pub const MIN_FINAL_DRIVE: f64 = 0.5;
/// Smallest plausible factor on every gear ratio. The three minima make an
/// overall ratio of at least [`MIN_OVERALL_RATIO`].
pub const MIN_RATIO_SCALE: f64 = 0.2;

/// A driveline between a machine and the wheels.
pub trait Transmission {
    /// Number of gears (1 for a single reduction).
    fn gear_count(&self) -> usize;

    /// Overall ratio G of gear `gear` (0-based), final drive included. The
    /// ratios must fall strictly from first gear to top gear ([`Gearbox`]
    /// checks it): the gear choices stop their scans on that order.
    fn ratio(&self, gear: usize) -> f64;

    /// Driveline efficiency η_dr.
    fn efficiency(&self) -> f64;

    /// Mass, kg.
    fn mass_kg(&self) -> f64;

    /// Input speed for road speed `speed_mps` in `gear`, rad/s.
    #[inline]
    fn input_speed_radps(&self, gear: usize, speed_mps: f64, wheel_radius_m: f64) -> f64 {
        self.ratio(gear) * speed_mps / wheel_radius_m
    }

    /// 1/G of gear `gear`.
    #[inline]
    fn inverse_ratio(&self, gear: usize) -> f64 {
        1.0 / self.ratio(gear)
    }

    /// Input torque for a wheel force `force_n` in `gear`, N·m: divided by η
    /// when driving (F > 0), multiplied by η when the wheels drive (F < 0).
    #[inline]
    fn input_torque_nm(&self, gear: usize, force_n: f64, wheel_radius_m: f64) -> f64 {
        let torque = force_n * wheel_radius_m * self.inverse_ratio(gear);
        if force_n > 0.0 {
            torque / self.efficiency()
        } else {
            torque * self.efficiency()
        }
    }

    /// Wheel force from an input torque `torque_nm` (> 0 driving) in `gear`, N.
    #[inline]
    fn wheel_force_n(&self, gear: usize, torque_nm: f64, wheel_radius_m: f64) -> f64 {
        let force = torque_nm * self.ratio(gear) / wheel_radius_m;
        if torque_nm > 0.0 {
            force * self.efficiency()
        } else {
            force / self.efficiency()
        }
    }

    /// Lowest gear whose road speed at input speed `max_input_radps` is at
    /// least `speed_mps` (the EcoCAR report's shift); the top gear when none is.
    fn lowest_gear_for_speed(
        &self,
        speed_mps: f64,
        max_input_radps: f64,
        wheel_radius_m: f64,
    ) -> usize {
        (0..self.gear_count())
            .find(|&g| speed_mps <= max_input_radps * wheel_radius_m / self.ratio(g))
            .unwrap_or(self.gear_count() - 1)
    }
}

/// A borrowed driveline is the driveline.
impl<T: Transmission> Transmission for &T {
    #[inline(always)]
    fn gear_count(&self) -> usize {
        (**self).gear_count()
    }

    #[inline(always)]
    fn ratio(&self, gear: usize) -> f64 {
        (**self).ratio(gear)
    }

    #[inline(always)]
    fn efficiency(&self) -> f64 {
        (**self).efficiency()
    }

    fn mass_kg(&self) -> f64 {
        (**self).mass_kg()
    }

    #[inline(always)]
    fn input_speed_radps(&self, gear: usize, speed_mps: f64, wheel_radius_m: f64) -> f64 {
        (**self).input_speed_radps(gear, speed_mps, wheel_radius_m)
    }

    #[inline(always)]
    fn inverse_ratio(&self, gear: usize) -> f64 {
        (**self).inverse_ratio(gear)
    }

    #[inline(always)]
    fn input_torque_nm(&self, gear: usize, force_n: f64, wheel_radius_m: f64) -> f64 {
        (**self).input_torque_nm(gear, force_n, wheel_radius_m)
    }

    #[inline(always)]
    fn wheel_force_n(&self, gear: usize, torque_nm: f64, wheel_radius_m: f64) -> f64 {
        (**self).wheel_force_n(gear, torque_nm, wheel_radius_m)
    }

    #[inline(always)]
    fn lowest_gear_for_speed(
        &self,
        speed_mps: f64,
        max_input_radps: f64,
        wheel_radius_m: f64,
    ) -> usize {
        (**self).lowest_gear_for_speed(speed_mps, max_input_radps, wheel_radius_m)
    }
}

/// A gearbox of fixed overall ratios (a single reduction is one gear).
#[derive(Debug, Clone, PartialEq)]
pub struct Gearbox {
    overall_ratios: Vec<f64>,
    /// 1/G of each gear (multiplications on the hot path).
    inverse_ratios: Vec<f64>,
    efficiency: f64,
    mass_kg: f64,
}

impl Gearbox {
    /// A stepped gearbox: each of `gears` × `ratio_scale` × `final_drive`.
    pub fn stepped(
        gears: &[f64],
        final_drive: f64,
        ratio_scale: f64,
        efficiency: f64,
        mass_kg: f64,
    ) -> Result<Self> {
        if gears.is_empty() || gears.len() > MAX_GEARS {
            return Err(Error::invalid(
                "transmission.gears",
                format!("needs 1 to {MAX_GEARS} gear ratios, has {}", gears.len()),
            ));
        }
        for (i, g) in gears.iter().enumerate() {
            let field = format!("transmission.gears[{i}]");
            require_plausible(&field, *g, MAX_RATIO)?;
            require_at_least(&field, *g, MIN_GEAR_RATIO)?;
        }
        if let Some(i) = (1..gears.len()).find(|&i| gears[i] >= gears[i - 1]) {
            return Err(Error::invalid(
                format!("transmission.gears[{i}]"),
                format!(
                    "gear ratios must decrease from first gear to top gear: {} follows {}",
                    gears[i],
                    gears[i - 1]
                ),
            ));
        }
        require_plausible("transmission.final_drive", final_drive, MAX_RATIO)?;
        require_at_least("transmission.final_drive", final_drive, MIN_FINAL_DRIVE)?;
        require_plausible("transmission.ratio_scale", ratio_scale, MAX_RATIO_SCALE)?;
        require_at_least("transmission.ratio_scale", ratio_scale, MIN_RATIO_SCALE)?;
        let overall_ratios = gears
            .iter()
            .map(|g| g * ratio_scale * final_drive)
            .collect();
        Self::from_ratios(overall_ratios, efficiency, mass_kg)
    }

    /// A single reduction of `ratio`.
    pub fn single(ratio: f64, efficiency: f64, mass_kg: f64) -> Result<Self> {
        require_plausible("transmission.ratio", ratio, MAX_RATIO * MAX_RATIO_SCALE)?;
        require_at_least("transmission.ratio", ratio, MIN_OVERALL_RATIO)?;
        Self::from_ratios(vec![ratio], efficiency, mass_kg)
    }

    /// The gearbox of `overall_ratios`, each at least [`MIN_OVERALL_RATIO`]
    /// (the constructors check the ratios the user wrote).
    fn from_ratios(overall_ratios: Vec<f64>, efficiency: f64, mass_kg: f64) -> Result<Self> {
        debug_assert!(overall_ratios.iter().all(|&g| g >= MIN_OVERALL_RATIO));
        if !(efficiency > 0.0 && efficiency <= 1.0) {
            return Err(Error::invalid(
                "transmission.efficiency",
                format!("must be in (0, 1], got {efficiency}"),
            ));
        }
        require_non_negative("transmission.mass_kg", mass_kg)?;
        Ok(Gearbox {
            inverse_ratios: overall_ratios.iter().map(|g| 1.0 / g).collect(),
            overall_ratios,
            efficiency,
            mass_kg,
        })
    }
}

impl Transmission for Gearbox {
    fn gear_count(&self) -> usize {
        self.overall_ratios.len()
    }

    #[inline]
    fn ratio(&self, gear: usize) -> f64 {
        self.overall_ratios[gear]
    }

    #[inline]
    fn inverse_ratio(&self, gear: usize) -> f64 {
        self.inverse_ratios[gear]
    }

    fn efficiency(&self) -> f64 {
        self.efficiency
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
}

/// Gear choice over a cycle (`[simulation] shift`, docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shift {
    /// The feasible gear with the lowest fuel power (ties: the lower gear).
    #[default]
    Economy,
    /// The lowest gear whose road speed at redline exceeds v̄ (EcoCAR report).
    Lowest,
}

impl fmt::Display for Shift {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Shift::Economy => "economy",
            Shift::Lowest => "lowest",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn hrv_6mt() -> Gearbox {
        Gearbox::stepped(
            &[3.642, 1.885, 1.361, 1.024, 0.830, 0.686],
            4.705,
            1.0,
            0.95,
            66.3,
        )
        .unwrap()
    }

    #[test]
    fn torque_divides_by_efficiency_when_driving_and_multiplies_when_braking() {
        let g = hrv_6mt();
        let r = 3.642 * 4.705;
        assert!((g.input_torque_nm(0, 1000.0, 0.348) - 1000.0 * 0.348 / (r * 0.95)).abs() < 1e-12);
        assert!((g.input_torque_nm(0, -1000.0, 0.348) + 1000.0 * 0.348 * 0.95 / r).abs() < 1e-12);
        let t = g.input_torque_nm(2, 500.0, 0.348);
        assert!((g.wheel_force_n(2, t, 0.348) - 500.0).abs() < 1e-9);
    }

    #[test]
    fn ratio_scale_multiplies_every_gear() {
        let g = Gearbox::stepped(&[2.0, 1.0], 4.0, 1.5, 0.9, 0.0).unwrap();
        assert_eq!((g.ratio(0), g.ratio(1)), (12.0, 6.0));
    }

    #[test]
    fn lowest_gear_is_the_first_that_reaches_the_speed_below_redline() {
        let g = hrv_6mt();
        let w_max = 6700.0 * std::f64::consts::PI / 30.0;
        assert_eq!(g.lowest_gear_for_speed(10.0, w_max, 0.348), 0);
        let v1 = w_max * 0.348 / g.ratio(0);
        assert_eq!(g.lowest_gear_for_speed(v1, w_max, 0.348), 0);
        assert_eq!(g.lowest_gear_for_speed(v1 + 0.01, w_max, 0.348), 1);
    }

    #[test]
    fn bad_gearboxes_name_the_key() {
        let msg = |r: Result<Gearbox>| r.unwrap_err().to_string();
        assert!(msg(Gearbox::stepped(&[], 4.0, 1.0, 0.9, 0.0))
            .starts_with("transmission.gears: needs 1 to"));
        assert!(msg(Gearbox::stepped(&[3.0, -1.0], 4.0, 1.0, 0.9, 0.0))
            .starts_with("transmission.gears[1]:"));
        assert!(msg(Gearbox::single(9.0, 1.2, 0.0)).starts_with("transmission.efficiency:"));
    }
}
