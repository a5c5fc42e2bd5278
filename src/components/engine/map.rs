//! Engine from a measured fuel map, scaled by displacement (docs/model.md §5).
//!
//! The map belongs to a reference engine of displacement V_ref and stroke
//! S_ref: fuel power P_f,ref(ω, T) on a rectangular speed × torque grid
//! (bilinear in each cell) and a full-load curve T_max,ref(ω) (linear between
//! points). A scaled engine of displacement V and stroke S runs at the same
//! mean piston speed c_m = S·ω/π and the same brake and fuel mean effective
//! pressures p_me = 4π·T/V, p_ma = 4π·P_f/(V·ω) as the reference at
//!
//! * ω_ref = ω·S/S_ref and T_ref = T·V_ref/V, so that
//! * P_f(ω, T) = P_f,ref(ω_ref, T_ref)·(V·ω)/(V_ref·ω_ref) and
//!   T_max(ω) = T_max,ref(ω_ref)·V/V_ref on [ω_idle, ω_max], zero outside.
//!
//! For the reference geometry itself the factors are exactly 1. Below the
//! grid's lowest torque the fuel power follows the line through the two
//! lowest torques of the grid (the Willans line, extrapolated to light
//! load); within the full-load curve nothing else is ever asked for. The
//! fuel power is not affine in torque across grid cells, so the at-speed
//! type offers no [`super::EngineAtSpeed::fuel_line`] and the hybrid's ECMS
//! searches the split instead. Reading map files is the loader's job
//! (`config`): this type takes the tables in SI units.

use super::{find_peak_torque, Engine, EngineAtSpeed, PeakTorque};
use crate::error::{require_positive, Error, Result};
use crate::table::{Segment, Table1D, Table2D};
use crate::units::rpm_of as rpm;

/// The values a map engine is built from (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct MapEngineParams {
    /// Fuel power of the reference engine over (speed rad/s, brake torque
    /// N·m), W.
    pub fuel_power_w: Table2D,
    /// Full-load brake torque of the reference engine over speed (rad/s), N·m.
    pub full_load_nm: Table1D,
    /// Displacement of the reference engine V_ref, m³.
    pub reference_displacement_m3: f64,
    /// Stroke of the reference engine S_ref, m.
    pub reference_stroke_m: f64,
    /// Displacement of this engine V, m³.
    pub displacement_m3: f64,
    /// Stroke of this engine S, m.
    pub stroke_m: f64,
    /// Idle speed, rad/s.
    pub idle_speed_radps: f64,
    /// Redline, rad/s.
    pub max_speed_radps: f64,
    /// Mass, kg.
    pub mass_kg: f64,
}

/// An engine from a measured fuel map (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MapEngine {
    fuel_power_w: Table2D,
    full_load_nm: Table1D,
    idle_speed_radps: f64,
    max_speed_radps: f64,
    mass_kg: f64,
    /// ω_ref/ω = S/S_ref.
    reference_speed_per_speed: f64,
    /// T_ref/T = V_ref/V.
    reference_torque_per_torque: f64,
    /// P_f/P_f,ref = (V/V_ref)·(S_ref/S).
    power_per_reference_power: f64,
    peak_torque: PeakTorque,
}

/// A map engine at one crank speed. Kept as small as a Willans point (the
/// speed's place on the map is found per query), so that the model enum's
/// point costs the Willans path nothing in size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSpeedPoint<'a> {
    engine: &'a MapEngine,
    speed_radps: f64,
    max_torque_nm: f64,
}

impl MapEngine {
    /// Builds and validates an engine; errors name the `[engine]` keys.
    pub fn new(params: MapEngineParams) -> Result<Self> {
        require_positive("engine.displacement_l", params.displacement_m3)?;
        require_positive("engine.stroke_mm", params.stroke_m)?;
        require_positive(
            "engine.reference.displacement_l",
            params.reference_displacement_m3,
        )?;
        require_positive("engine.reference.stroke_mm", params.reference_stroke_m)?;
        require_positive("engine.idle_rpm", params.idle_speed_radps)?;
        require_positive("engine.mass_kg", params.mass_kg)?;
        if params.max_speed_radps <= params.idle_speed_radps || params.max_speed_radps.is_nan() {
            return Err(Error::invalid(
                "engine.redline_rpm",
                format!(
                    "redline {:.0} rpm must be above idle {:.0} rpm",
                    rpm(params.max_speed_radps),
                    rpm(params.idle_speed_radps)
                ),
            ));
        }
        check_full_load_inside_grid(&params.full_load_nm, &params.fuel_power_w)?;
        let mut engine = MapEngine {
            reference_speed_per_speed: params.stroke_m / params.reference_stroke_m,
            reference_torque_per_torque: params.reference_displacement_m3 / params.displacement_m3,
            power_per_reference_power: (params.displacement_m3 / params.reference_displacement_m3)
                * (params.reference_stroke_m / params.stroke_m),
            fuel_power_w: params.fuel_power_w,
            full_load_nm: params.full_load_nm,
            idle_speed_radps: params.idle_speed_radps,
            max_speed_radps: params.max_speed_radps,
            mass_kg: params.mass_kg,
            peak_torque: PeakTorque::default(),
        };
        engine.check_speed_range()?;
        engine.check_fuel()?;
        engine.peak_torque = find_peak_torque(&engine);
        if engine.peak_torque.torque_nm.is_nan() || engine.peak_torque.torque_nm <= 0.0 {
            return Err(Error::invalid(
                "engine.full_load",
                "the full-load torque is not positive anywhere between idle and redline",
            ));
        }
        Ok(engine)
    }

    /// The reference speed of `speed_radps`, rad/s.
    #[inline]
    fn reference_speed(&self, speed_radps: f64) -> f64 {
        speed_radps * self.reference_speed_per_speed
    }

    /// Fuel power at crank speed `speed_radps` and brake torque `torque_nm`, W.
    #[inline]
    pub fn fuel_power_at(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        let reference_w = self.reference_fuel_w(
            self.reference_speed(speed_radps),
            torque_nm * self.reference_torque_per_torque,
        );
        reference_w * self.power_per_reference_power
    }

    /// Idle and redline must map into the fuel map and the full-load curve.
    fn check_speed_range(&self) -> Result<()> {
        let grid = self.fuel_power_w.x();
        let curve = self.full_load_nm.x();
        let lowest = grid[0].max(curve[0]);
        let highest = grid[grid.len() - 1].min(curve[curve.len() - 1]);
        let idle = self.reference_speed(self.idle_speed_radps);
        let redline = self.reference_speed(self.max_speed_radps);
        let scaled = |speed: f64| {
            if self.reference_speed_per_speed == 1.0 {
                String::new()
            } else {
                format!(" (at the reference engine's {:.1} rpm)", rpm(speed))
            }
        };
        if idle < lowest * (1.0 - 1e-12) {
            return Err(Error::invalid(
                "engine.idle_rpm",
                format!(
                    "idle {} rpm{} is below the map's lowest speed {} rpm \
                     (fuel map and full-load curve): extend the map down to idle",
                    rpm(self.idle_speed_radps),
                    scaled(idle),
                    rpm(lowest)
                ),
            ));
        }
        if redline > highest * (1.0 + 1e-12) {
            return Err(Error::invalid(
                "engine.redline_rpm",
                format!(
                    "redline {} rpm{} is above the map's highest speed {} rpm \
                     (fuel map and full-load curve)",
                    rpm(self.max_speed_radps),
                    scaled(redline),
                    rpm(highest)
                ),
            ));
        }
        Ok(())
    }

    /// The fuel extrapolated to zero torque is not negative, and no grid point
    /// inside the full-load curve has a brake efficiency of 1 or more.
    fn check_fuel(&self) -> Result<()> {
        let map = &self.fuel_power_w;
        for &speed in map.x() {
            let zero_w = self.reference_fuel_w(speed, 0.0);
            if zero_w < 0.0 {
                return Err(Error::invalid(
                    "engine.fuel_map",
                    format!(
                        "extrapolated to zero torque along its two lowest torques, the fuel \
                         power at {} rpm is negative ({zero_w:.0} W)",
                        rpm(speed)
                    ),
                ));
            }
            let full_nm = self.full_load_nm.eval(speed);
            for &torque in map.y().iter().filter(|&&t| t > 0.0 && t <= full_nm) {
                let fuel_w = self.reference_fuel_w(speed, torque);
                if fuel_w <= torque * speed {
                    return Err(Error::invalid(
                        "engine.fuel_map",
                        format!(
                            "at {} rpm, {torque} N·m the fuel power {:.0} W does not exceed \
                             the brake power {:.0} W (check the fuel units and the heating value)",
                            rpm(speed),
                            fuel_w,
                            torque * speed
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Fuel power of the reference engine at reference speed `speed_radps`
    /// and torque `torque_nm`, W: bilinear on the grid, along the line of the
    /// two lowest torques below it.
    #[inline]
    fn reference_fuel_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        let map = &self.fuel_power_w;
        let torques = map.y();
        let torque_segment = if torque_nm < torques[0] {
            Segment {
                lower: 0,
                weight: (torque_nm - torques[0]) / (torques[1] - torques[0]),
            }
        } else {
            map.y_segment(torque_nm)
        };
        map.value_at(map.x_segment(speed_radps), torque_segment)
    }
}

/// Every full-load point must lie inside the fuel map.
fn check_full_load_inside_grid(curve: &Table1D, map: &Table2D) -> Result<()> {
    let (speeds, torques) = (map.x(), map.y());
    let (lo, hi) = (speeds[0], speeds[speeds.len() - 1]);
    let top_nm = torques[torques.len() - 1];
    for (&speed, &torque) in curve.x().iter().zip(curve.y()) {
        if speed < lo * (1.0 - 1e-12) || speed > hi * (1.0 + 1e-12) {
            return Err(Error::invalid(
                "engine.full_load",
                format!(
                    "{} rpm is outside the fuel map's speeds {}..{} rpm",
                    rpm(speed),
                    rpm(lo),
                    rpm(hi)
                ),
            ));
        }
        if !(0.0..=top_nm).contains(&torque) {
            return Err(Error::invalid(
                "engine.full_load",
                format!(
                    "{torque} N·m at {} rpm is outside the fuel map's torques {}..{top_nm} N·m",
                    rpm(speed),
                    torques[0].min(0.0)
                ),
            ));
        }
    }
    Ok(())
}

impl<'a> MapSpeedPoint<'a> {
    /// The engine this point belongs to.
    pub fn engine(&self) -> &'a MapEngine {
        self.engine
    }
}

impl EngineAtSpeed for MapSpeedPoint<'_> {
    #[inline]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    #[inline]
    fn fuel_power_w(&self, torque_nm: f64) -> f64 {
        self.engine.fuel_power_at(self.speed_radps, torque_nm)
    }
}

impl Engine for MapEngine {
    type AtSpeed<'a> = MapSpeedPoint<'a>;

    #[inline]
    fn at_speed(&self, speed_radps: f64) -> MapSpeedPoint<'_> {
        let reference_radps = self.reference_speed(speed_radps);
        let in_range = speed_radps >= self.idle_speed_radps && speed_radps <= self.max_speed_radps;
        let max_torque_nm = if in_range {
            self.full_load_nm.eval(reference_radps) / self.reference_torque_per_torque
        } else {
            0.0
        };
        MapSpeedPoint {
            engine: self,
            speed_radps,
            max_torque_nm,
        }
    }

    fn idle_speed_radps(&self) -> f64 {
        self.idle_speed_radps
    }

    fn max_speed_radps(&self) -> f64 {
        self.max_speed_radps
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    fn peak_torque(&self) -> PeakTorque {
        self.peak_torque
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::engine::willans::tests::r18a;
    use crate::units::{M3_PER_L, RADPS_PER_RPM};

    /// The R18A Willans engine sampled on a grid of `step_rpm` × `step_nm`
    /// from `from_rpm` to redline, with its full-load curve at the same speeds.
    pub(crate) fn sampled_r18a(from_rpm: f64, step_rpm: f64, step_nm: f64) -> MapEngineParams {
        let willans = r18a();
        let n_speeds = ((6700.0 - from_rpm) / step_rpm).round() as usize + 1;
        let speeds: Vec<f64> = (0..n_speeds)
            .map(|i| (from_rpm + step_rpm * i as f64) * RADPS_PER_RPM)
            .collect();
        let torques: Vec<f64> = (0..=(180.0 / step_nm).ceil() as usize)
            .map(|j| step_nm * j as f64)
            .collect();
        let fuel = speeds
            .iter()
            .flat_map(|&w| {
                let point = willans.at_speed(w);
                torques.iter().map(move |&t| point.fuel_power_w(t))
            })
            .collect();
        // The Willans full load below idle: the formula, not the clamp.
        let full: Vec<f64> = speeds.iter().map(|&w| willans_full_load_nm(w)).collect();
        MapEngineParams {
            fuel_power_w: Table2D::new(["s", "t", "f"], speeds.clone(), torques, fuel).unwrap(),
            full_load_nm: Table1D::new("s", speeds, full).unwrap(),
            reference_displacement_m3: 1.799 * M3_PER_L,
            reference_stroke_m: 0.0873,
            displacement_m3: 1.799 * M3_PER_L,
            stroke_m: 0.0873,
            idle_speed_radps: 750.0 * RADPS_PER_RPM,
            max_speed_radps: 6700.0 * RADPS_PER_RPM,
            mass_kg: 101.0,
        }
    }

    fn willans_full_load_nm(speed_radps: f64) -> f64 {
        let c = 0.0873 * speed_radps / std::f64::consts::PI;
        let e = 0.361 + 0.00999 * c - 0.00019 * c * c;
        let p_loss = (1.0409 + 0.0926 * c + 0.0049 * c * c) * 1e5;
        (e * 32.8e5 - p_loss) * 1.799e-3 / (4.0 * std::f64::consts::PI)
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn a_fine_sample_of_the_r18a_is_the_r18a() {
        let map = MapEngine::new(sampled_r18a(750.0, 50.0, 5.0)).unwrap();
        let willans = r18a();
        for (rpm, torque) in [
            (800.0, 3.0),
            (1500.0, 60.0),
            (3628.0, 170.0),
            (6650.0, 150.0),
        ] {
            let w = rpm * RADPS_PER_RPM;
            let (a, b) = (map.fuel_power_w(w, torque), willans.fuel_power_w(w, torque));
            assert!(rel(a, b) < 2e-5, "{rpm} rpm {torque} N·m: {a} vs {b}");
            assert!(rel(map.max_torque_nm(w), willans.max_torque_nm(w)) < 2e-5);
        }
        assert!(rel(map.peaks().power_w, willans.peaks().power_w) < 1e-5);
        assert!(rel(map.peaks().torque_nm, willans.peaks().torque_nm) < 1e-4);
        assert!(map.at_speed(1000.0).fuel_line().is_none());
        assert_eq!(map.max_torque_nm(700.0 * RADPS_PER_RPM), 0.0);
        assert_eq!(map.max_torque_nm(6701.0 * RADPS_PER_RPM), 0.0);
    }

    #[test]
    fn below_the_lowest_torque_the_fuel_follows_the_willans_line() {
        let mut params = sampled_r18a(750.0, 50.0, 5.0);
        let t = &params.fuel_power_w;
        let (speeds, torques) = (t.x().to_vec(), t.y()[2..].to_vec());
        let ny = t.y().len();
        let z = t.z().chunks(ny).flat_map(|row| row[2..].to_vec()).collect();
        params.fuel_power_w = Table2D::new(["s", "t", "f"], speeds, torques, z).unwrap();
        let map = MapEngine::new(params).unwrap();
        let w = 2000.0 * RADPS_PER_RPM;
        // Willans fuel is affine in torque: the extrapolation is exact.
        assert!(rel(map.fuel_power_w(w, 0.0), r18a().fuel_power_w(w, 0.0)) < 1e-12);
    }

    #[test]
    fn scaling_keeps_mean_piston_speed_and_mean_effective_pressures() {
        let scale = 1.2f64;
        let params = MapEngineParams {
            displacement_m3: 1.799 * M3_PER_L * scale,
            stroke_m: 0.0873 * scale.cbrt(),
            max_speed_radps: 6700.0 * RADPS_PER_RPM / scale.cbrt(),
            ..sampled_r18a(600.0, 50.0, 5.0)
        };
        let big = MapEngine::new(params).unwrap();
        let reference = MapEngine::new(sampled_r18a(600.0, 50.0, 5.0)).unwrap();
        let (w_ref, t_ref) = (2500.0 * RADPS_PER_RPM, 80.0);
        let (w, t) = (w_ref / scale.cbrt(), t_ref * scale);
        let expected = reference.fuel_power_w(w_ref, t_ref) * scale / scale.cbrt();
        assert!(rel(big.fuel_power_w(w, t), expected) < 1e-12);
        assert!(rel(big.max_torque_nm(w), reference.max_torque_nm(w_ref) * scale) < 1e-12);
    }

    fn error(params: MapEngineParams) -> String {
        MapEngine::new(params).unwrap_err().to_string()
    }

    #[test]
    fn speeds_outside_the_map_and_a_curve_outside_the_grid_are_named() {
        let err = error(MapEngineParams {
            idle_speed_radps: 700.0 * RADPS_PER_RPM,
            ..sampled_r18a(750.0, 50.0, 5.0)
        });
        assert!(
            err.starts_with("engine.idle_rpm: idle 700 rpm is below"),
            "{err}"
        );
        let small = 0.8f64;
        let err = error(MapEngineParams {
            displacement_m3: 1.799 * M3_PER_L * small,
            stroke_m: 0.0873 * small.cbrt(),
            max_speed_radps: 6700.0 * RADPS_PER_RPM / small.cbrt(),
            ..sampled_r18a(750.0, 50.0, 5.0)
        });
        assert!(err.contains("at the reference engine's 696.2 rpm"), "{err}");
        let err = error(MapEngineParams {
            max_speed_radps: 7000.0 * RADPS_PER_RPM,
            ..sampled_r18a(750.0, 50.0, 5.0)
        });
        assert!(
            err.starts_with("engine.redline_rpm: redline 7000 rpm is above"),
            "{err}"
        );
        let mut params = sampled_r18a(750.0, 50.0, 5.0);
        let curve = &params.full_load_nm;
        let high = curve.y().iter().map(|t| t + 20.0).collect();
        params.full_load_nm = Table1D::new("s", curve.x().to_vec(), high).unwrap();
        let err = error(params);
        assert!(err.starts_with("engine.full_load: "), "{err}");
        assert!(
            err.contains("outside the fuel map's torques 0..180 N·m"),
            "{err}"
        );
    }

    #[test]
    fn fuel_below_the_brake_power_is_an_error() {
        let mut params = sampled_r18a(750.0, 50.0, 5.0);
        let t = &params.fuel_power_w;
        let z = t.z().iter().map(|f| f * 0.2).collect();
        params.fuel_power_w =
            Table2D::new(["s", "t", "f"], t.x().to_vec(), t.y().to_vec(), z).unwrap();
        let err = error(params);
        assert!(
            err.starts_with("engine.fuel_map: at 750 rpm, 20 N·m"),
            "{err}"
        );
        assert!(err.contains("does not exceed the brake power"), "{err}");
    }
}
