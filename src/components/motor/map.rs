//! Electric machine from a measured map, scaled by power (docs/model.md §12).
//!
//! The map belongs to a reference machine: electrical (DC) power
//! P_el,ref(ω, T) on a rectangular speed × torque grid spanning motoring
//! (T > 0) and generating (T < 0), bilinear in each cell, and a torque
//! envelope T_env,ref(ω) (linear between points, the same magnitude for both
//! directions) from 0 rpm to ω_max, its last speed. Scaling by
//! `power_scale` k (torque and power together, as for the Willans machine):
//!
//! * P_el(ω, T) = k·P_el,ref(ω, T/k), T_env(ω) = k·T_env,ref(ω); ω_max is kept.
//!
//! At a fixed speed P_el is piecewise linear in T (linear between the grid's
//! torques), and it must increase strictly with torque at every speed of
//! the grid above zero, so [`MotorAtSpeed::torque_for_power_nm`] inverts it
//! exactly; beyond the grid's torques the inverse follows the end segments.
//! The map has no affine branches, so the at-speed type offers no
//! [`MotorAtSpeed::lines`] and the hybrid's ECMS searches the split instead.
//! Reading map files is the loader's job (`config`).

use super::{Motor, MotorAtSpeed};
use crate::components::engine::argmax;
use crate::error::{require_positive, Error, Result};
use crate::table::{Segment, Table1D, Table2D};
use crate::units::rpm_of as rpm;

/// The values a map machine is built from (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct MapMotorParams {
    /// Electrical power of the reference machine over (speed rad/s, torque
    /// N·m), W (< 0 generating).
    pub electrical_power_w: Table2D,
    /// Torque envelope of the reference machine over speed (rad/s), N·m,
    /// from 0 to ω_max.
    pub max_torque_nm: Table1D,
    /// Factor k on torque and power (`power_scale`).
    pub power_scale: f64,
    /// Mass with inverter, kg.
    pub mass_kg: f64,
}

/// An electric machine from a measured map (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MapMotor {
    electrical_power_w: Table2D,
    max_torque_nm: Table1D,
    power_scale: f64,
    max_speed_radps: f64,
    peak_torque_nm: f64,
    peak_power_w: f64,
    mass_kg: f64,
}

/// A map machine at one shaft speed. Kept as small as a Willans speed line
/// (the speed's place on the map is found per query), so that the model
/// enum's point costs the Willans path nothing in size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapMotorPoint<'a> {
    motor: &'a MapMotor,
    speed_radps: f64,
    max_torque_nm: f64,
}

impl MapMotor {
    /// Builds and validates a machine; errors name `motor.<key>`.
    pub fn new(params: MapMotorParams) -> Result<Self> {
        require_positive("motor.power_scale", params.power_scale)?;
        require_positive("motor.mass_kg", params.mass_kg)?;
        check_envelope(&params.max_torque_nm, &params.electrical_power_w)?;
        check_power(&params.electrical_power_w, &params.max_torque_nm)?;
        let envelope = &params.max_torque_nm;
        let speeds = envelope.x();
        let max_speed_radps = speeds[speeds.len() - 1];
        let k = params.power_scale;
        let peak_torque_nm = k * envelope.y().iter().copied().fold(0.0, f64::max);
        let peak_power_w = k * envelope_peak_power_w(envelope);
        Ok(MapMotor {
            electrical_power_w: params.electrical_power_w,
            max_torque_nm: params.max_torque_nm,
            power_scale: k,
            max_speed_radps,
            peak_torque_nm,
            peak_power_w,
            mass_kg: params.mass_kg,
        })
    }
}

/// The largest shaft power T_env(ω)·ω along a torque envelope over speed
/// (rad/s, N·m), W.
pub fn envelope_peak_power_w(envelope: &Table1D) -> f64 {
    let speeds = envelope.x();
    let power = |w: f64| w * envelope.eval(w);
    power(argmax(power, speeds[0], speeds[speeds.len() - 1]))
}

/// The envelope starts at standstill, is positive somewhere, and lies
/// inside the map's speeds and torques (both directions).
fn check_envelope(envelope: &Table1D, map: &Table2D) -> Result<()> {
    let (speeds, torques) = (envelope.x(), envelope.y());
    if speeds[0] != 0.0 {
        return Err(Error::invalid(
            "motor.max_torque",
            format!(
                "must start at 0 rpm (the machine launches the car), starts at {} rpm",
                rpm(speeds[0])
            ),
        ));
    }
    if !torques.iter().any(|&t| t > 0.0) {
        return Err(Error::invalid(
            "motor.max_torque",
            "the torque envelope is zero everywhere",
        ));
    }
    let (map_speeds, map_torques) = (map.x(), map.y());
    let top_radps = map_speeds[map_speeds.len() - 1];
    if map_speeds[0] > 0.0 || speeds[speeds.len() - 1] > top_radps * (1.0 + 1e-12) {
        return Err(Error::invalid(
            "motor.max_torque",
            format!(
                "its speeds 0..{} rpm are outside the map's speeds {}..{} rpm",
                rpm(speeds[speeds.len() - 1]),
                rpm(map_speeds[0]),
                rpm(top_radps)
            ),
        ));
    }
    let (lo, hi) = (map_torques[0], map_torques[map_torques.len() - 1]);
    for (&speed, &torque) in speeds.iter().zip(torques) {
        if torque < 0.0 || -torque < lo || torque > hi {
            return Err(Error::invalid(
                "motor.max_torque",
                format!(
                    "±{torque} N·m at {} rpm is outside the map's torques {lo}..{hi} N·m \
                     (the map must cover generating and motoring)",
                    rpm(speed)
                ),
            ));
        }
    }
    Ok(())
}

/// At every map speed above zero, electrical power increases strictly with
/// torque, and within the envelope the machine creates no energy.
fn check_power(map: &Table2D, envelope: &Table1D) -> Result<()> {
    let ny = map.y().len();
    for (row, &speed) in map.z().chunks(ny).zip(map.x()) {
        if speed <= 0.0 {
            continue;
        }
        let limit_nm = envelope.eval(speed);
        for (j, (&torque, &power_w)) in map.y().iter().zip(row).enumerate() {
            if j > 0 && power_w <= row[j - 1] {
                return Err(Error::invalid(
                    "motor.efficiency_map",
                    format!(
                        "the electrical power must increase with torque: at {} rpm it is \
                         {:.1} W at {} N·m and {power_w:.1} W at {torque} N·m",
                        rpm(speed),
                        row[j - 1],
                        map.y()[j - 1]
                    ),
                ));
            }
            if torque.abs() <= limit_nm && power_w < torque * speed {
                return Err(Error::invalid(
                    "motor.efficiency_map",
                    format!(
                        "at {} rpm, {torque} N·m the electrical power {power_w:.1} W is \
                         below the shaft power {:.1} W (the machine would create energy)",
                        rpm(speed),
                        torque * speed
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Reference electrical power at grid torque index `j` at the speed of
/// segment `speed`, W.
#[inline]
fn node_w(map: &Table2D, speed: Segment, j: usize) -> f64 {
    let ny = map.y().len();
    let (i, w) = (speed.lower, speed.weight);
    let z = map.z();
    z[i * ny + j] + (z[(i + 1) * ny + j] - z[i * ny + j]) * w
}

impl<'a> MapMotorPoint<'a> {
    /// The machine this point belongs to.
    pub fn motor(&self) -> &'a MapMotor {
        self.motor
    }
}

impl MapMotor {
    /// Electrical power at shaft speed `speed_radps` and torque `torque_nm`, W.
    #[inline]
    pub fn electrical_power_at(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        let map = &self.electrical_power_w;
        let reference_nm = torque_nm / self.power_scale;
        let speed = map.x_segment(speed_radps);
        self.power_scale * map.value_at(speed, map.y_segment(reference_nm))
    }

    /// The shaft torque whose electrical power at `speed_radps` is `power_w`,
    /// N·m: the inverse of the piecewise-linear power over torque, by
    /// bisection on the grid's torques (the end segments extended beyond
    /// them); 0 at standstill.
    #[inline]
    pub fn torque_for_power_at(&self, speed_radps: f64, power_w: f64) -> f64 {
        if speed_radps <= 0.0 {
            return 0.0;
        }
        let map = &self.electrical_power_w;
        let speed = map.x_segment(speed_radps);
        let torques = map.y();
        let target_w = power_w / self.power_scale;
        let (mut lo, mut hi) = (0, torques.len() - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if node_w(map, speed, mid) <= target_w {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (p0, p1) = (node_w(map, speed, lo), node_w(map, speed, hi));
        let reference_nm = torques[lo] + (target_w - p0) / (p1 - p0) * (torques[hi] - torques[lo]);
        reference_nm * self.power_scale
    }
}

impl MotorAtSpeed for MapMotorPoint<'_> {
    #[inline]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    #[inline]
    fn electrical_power_w(&self, torque_nm: f64) -> f64 {
        self.motor.electrical_power_at(self.speed_radps, torque_nm)
    }

    #[inline]
    fn torque_for_power_nm(&self, power_w: f64) -> f64 {
        self.motor.torque_for_power_at(self.speed_radps, power_w)
    }
}

impl Motor for MapMotor {
    type AtSpeed<'a> = MapMotorPoint<'a>;

    #[inline]
    fn at_speed(&self, speed_radps: f64) -> MapMotorPoint<'_> {
        MapMotorPoint {
            motor: self,
            speed_radps,
            max_torque_nm: self.max_torque_nm(speed_radps),
        }
    }

    #[inline]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        let speed_radps = speed_radps.abs();
        if speed_radps > self.max_speed_radps || speed_radps.is_nan() {
            0.0
        } else {
            self.power_scale * self.max_torque_nm.eval(speed_radps)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::motor::willans::tests::bosch_img;
    use crate::units::RADPS_PER_RPM;

    /// The Bosch IMG sampled every `step_rpm` × `step_nm` over its envelope.
    fn sampled_img(step_rpm: f64, step_nm: f64, power_scale: f64) -> MapMotorParams {
        let willans = bosch_img();
        let speeds: Vec<f64> = (0..=(7000.0 / step_rpm).round() as usize)
            .map(|i| step_rpm * i as f64 * RADPS_PER_RPM)
            .collect();
        let n = (340.0 / step_nm).ceil() as i64;
        let torques: Vec<f64> = (-n..=n).map(|j| step_nm * j as f64).collect();
        let power = speeds
            .iter()
            .flat_map(|&w| {
                let line = willans.at_speed(w);
                torques.iter().map(move |&t| line.electrical_power_w(t))
            })
            .collect();
        let envelope = speeds.iter().map(|&w| willans.max_torque_nm(w)).collect();
        MapMotorParams {
            electrical_power_w: Table2D::new(["s", "t", "p"], speeds.clone(), torques, power)
                .unwrap(),
            max_torque_nm: Table1D::new("s", speeds, envelope).unwrap(),
            power_scale,
            mass_kg: 52.0,
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn a_sampled_img_is_the_img_and_inverts_its_power() {
        let map = MapMotor::new(sampled_img(100.0, 5.0, 1.0)).unwrap();
        let willans = bosch_img();
        for (rpm, torque) in [(1000.0, 200.0), (3000.0, -150.0), (6500.0, 90.0)] {
            let w = rpm * RADPS_PER_RPM;
            let (a, b) = (
                map.electrical_power_w(w, torque),
                willans.electrical_power_w(w, torque),
            );
            assert!(rel(a, b) < 1e-3, "{rpm} rpm {torque} N·m: {a} vs {b}");
            let line = map.at_speed(w);
            assert!((line.torque_for_power_nm(a) - torque).abs() < 1e-9);
        }
        assert!(rel(map.peak_torque_nm(), 337.0) < 1e-12);
        assert!(
            rel(map.peak_power_w(), 73_000.0) < 2e-3,
            "{}",
            map.peak_power_w()
        );
        assert_eq!(map.max_torque_nm(7001.0 * RADPS_PER_RPM), 0.0);
        assert!(map.at_speed(100.0).lines().is_none());
        let line = map.at_speed(300.0);
        let beyond = line.electrical_power_w(340.0) * 1.5;
        assert!(line.torque_for_power_nm(beyond) > 340.0);
    }

    #[test]
    fn power_scale_scales_torque_and_power_together() {
        let base = MapMotor::new(sampled_img(100.0, 5.0, 1.0)).unwrap();
        let big = MapMotor::new(sampled_img(100.0, 5.0, 1.5)).unwrap();
        let w = 2000.0 * RADPS_PER_RPM;
        let scaled = big.electrical_power_w(w, 1.5 * 120.0);
        assert!(rel(scaled, 1.5 * base.electrical_power_w(w, 120.0)) < 1e-12);
        assert!(rel(big.peak_power_w(), 1.5 * base.peak_power_w()) < 1e-12);
        assert_eq!(big.max_speed_radps(), base.max_speed_radps());
    }

    fn error(params: MapMotorParams) -> String {
        MapMotor::new(params).unwrap_err().to_string()
    }

    #[test]
    fn bad_maps_and_envelopes_are_named() {
        let mut params = sampled_img(100.0, 5.0, 1.0);
        let env = &params.max_torque_nm;
        let above = env.y().iter().map(|t| t + 10.0).collect();
        params.max_torque_nm = Table1D::new("s", env.x().to_vec(), above).unwrap();
        let err = error(params);
        assert!(
            err.starts_with("motor.max_torque: ±347 N·m at 0 rpm"),
            "{err}"
        );
        let mut params = sampled_img(100.0, 5.0, 1.0);
        let env = &params.max_torque_nm;
        let late: Vec<f64> = env.x().iter().map(|w| w + 10.0).collect();
        params.max_torque_nm = Table1D::new("s", late, env.y().to_vec()).unwrap();
        assert!(error(params).contains("must start at 0 rpm"));
        let mut params = sampled_img(100.0, 5.0, 1.0);
        let map = &params.electrical_power_w;
        let mut z = map.z().to_vec();
        let ny = map.y().len();
        z[10 * ny + 5] = z[10 * ny + 4];
        params.electrical_power_w =
            Table2D::new(["s", "t", "p"], map.x().to_vec(), map.y().to_vec(), z).unwrap();
        let err = error(params);
        assert!(err.starts_with("motor.efficiency_map: the electrical power must increase"));
        assert!(err.contains("at 1000 rpm"), "{err}");
        let mut params = sampled_img(100.0, 5.0, 1.0);
        let map = &params.electrical_power_w;
        let z = map.z().iter().map(|p| p * 0.5).collect();
        params.electrical_power_w =
            Table2D::new(["s", "t", "p"], map.x().to_vec(), map.y().to_vec(), z).unwrap();
        assert!(error(params).contains("would create energy"));
    }
}
