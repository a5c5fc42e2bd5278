//! Efficiency maps of machines (engine, electric machine): η on a speed ×
//! torque grid up to the full-load curve, with the full-load points.

use serde::Serialize;

use crate::components::Mappable;
use crate::units::RADPS_PER_RPM;

/// One map point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapPoint {
    /// Shaft speed, rpm.
    pub speed_rpm: f64,
    /// Shaft torque, N·m.
    pub torque_nm: f64,
    /// Shaft power, kW.
    pub shaft_power_kw: f64,
    /// Input (fuel or electrical) power, kW.
    pub input_power_kw: f64,
    /// Shaft power over input power.
    pub efficiency: f64,
    /// Whether this is the full-load point of its speed.
    pub full_load: bool,
}

/// The map on `speeds` evenly spaced speeds (plus the key speeds) and
/// `torques` torque levels per speed, each column ending at full load.
pub fn efficiency_map(
    machine: &(impl Mappable + ?Sized),
    speeds: usize,
    torques: usize,
) -> Vec<MapPoint> {
    let (lo, hi) = machine.map_speed_range_radps();
    let mut grid: Vec<f64> = (0..speeds.max(2))
        .map(|i| lo + (hi - lo) * i as f64 / (speeds.max(2) - 1) as f64)
        .chain(machine.key_speeds_radps())
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let mut points = Vec::with_capacity(grid.len() * torques);
    for speed in grid {
        let full = machine.map_max_torque_nm(speed);
        for j in 1..=torques.max(1) {
            let torque = full * j as f64 / torques.max(1) as f64;
            let input_w = machine.map_input_power_w(speed, torque);
            points.push(MapPoint {
                speed_rpm: speed / RADPS_PER_RPM,
                torque_nm: torque,
                shaft_power_kw: speed * torque / 1000.0,
                input_power_kw: input_w / 1000.0,
                efficiency: speed * torque / input_w,
                full_load: j == torques.max(1),
            });
        }
    }
    points
}
