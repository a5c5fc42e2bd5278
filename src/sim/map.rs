//! Efficiency maps of machines (engine, electric machine): η on a speed ×
//! torque grid up to the full-load curve, with the full-load points and, for
//! an engine, the brake-specific fuel consumption; and the rectangular grid
//! of input power and the full-load curve that a map model reads back.
//!
//! Speeds are chosen in rpm and rounded to 1e-6 rpm, so that a map prints
//! 750 rather than 750.0000000000001; the machine is evaluated at the
//! printed speed (held inside its speed range).

use serde::Serialize;

use crate::components::Mappable;
use crate::units::{round_rpm, RADPS_PER_RPM};

/// One map point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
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
    /// Brake-specific fuel consumption, g/kWh (engines only).
    pub bsfc_g_per_kwh: Option<f64>,
    /// Whether this is the full-load point of its speed.
    pub full_load: bool,
}

/// The speed to evaluate a printed `speed_rpm` at: held inside `range`.
fn evaluated_radps(speed_rpm: f64, (lo, hi): (f64, f64)) -> f64 {
    (speed_rpm * RADPS_PER_RPM).clamp(lo, hi)
}

/// The map on `speeds` evenly spaced speeds (plus the key speeds) and
/// `torques` torque levels per speed, each column ending at full load;
/// `lhv_j_per_kg` (for an engine) adds the BSFC of each point.
pub fn efficiency_map(
    machine: &(impl Mappable + ?Sized),
    speeds: usize,
    torques: usize,
    lhv_j_per_kg: Option<f64>,
) -> Vec<MapPoint> {
    let range = machine.map_speed_range_radps();
    let (lo_rpm, hi_rpm) = (range.0 / RADPS_PER_RPM, range.1 / RADPS_PER_RPM);
    let n = speeds.max(2);
    let mut grid: Vec<f64> = (0..n)
        .map(|i| lo_rpm + (hi_rpm - lo_rpm) * i as f64 / (n - 1) as f64)
        .chain(machine.key_speeds_radps().iter().map(|w| w / RADPS_PER_RPM))
        .map(round_rpm)
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    let levels = torques.max(1);
    let mut points = Vec::with_capacity(grid.len() * levels);
    for speed_rpm in grid {
        let speed = evaluated_radps(speed_rpm, range);
        let full = machine.map_max_torque_nm(speed);
        for j in 1..=levels {
            let torque = full * j as f64 / levels as f64;
            let input_w = machine.map_input_power_w(speed, torque);
            let shaft_w = speed * torque;
            points.push(MapPoint {
                speed_rpm,
                torque_nm: torque,
                shaft_power_kw: shaft_w / 1000.0,
                input_power_kw: input_w / 1000.0,
                efficiency: shaft_w / input_w,
                bsfc_g_per_kwh: lhv_j_per_kg.map(|lhv| input_w / lhv * 1000.0 / (shaft_w / 3.6e6)),
                full_load: j == levels,
            });
        }
    }
    points
}

/// Speeds from `from_rpm` to `to_rpm` every `step_rpm` (the last one `to_rpm`
/// itself when the step does not reach it exactly), rounded to 1e-6 rpm;
/// at most `max_speeds`.
pub fn speed_axis_rpm(from_rpm: f64, to_rpm: f64, step_rpm: f64, max_speeds: usize) -> Vec<f64> {
    let mut axis: Vec<f64> = (0..max_speeds)
        .map(|i| round_rpm(from_rpm + step_rpm * i as f64))
        .take_while(|&s| s < to_rpm - 1e-6)
        .collect();
    axis.push(round_rpm(to_rpm));
    axis
}

/// The input power (fuel or electrical) of `machine` on the rectangular
/// grid `speeds_rpm` × `torques_nm`, W, row by row (one row per speed):
/// what a map model reads. Points above the full-load curve are the model's
/// formula, as a map must be rectangular. Speeds are held at or below the
/// machine's highest.
pub fn power_grid(
    machine: &(impl Mappable + ?Sized),
    speeds_rpm: &[f64],
    torques_nm: &[f64],
) -> Vec<Vec<f64>> {
    let top = machine.map_speed_range_radps().1;
    speeds_rpm
        .iter()
        .map(|&rpm| {
            let speed = (rpm * RADPS_PER_RPM).min(top);
            torques_nm
                .iter()
                .map(|&t| machine.map_input_power_w(speed, t))
                .collect()
        })
        .collect()
}

/// The full-load torque of `machine` at each of `speeds_rpm`, N·m.
pub fn full_load_curve(machine: &(impl Mappable + ?Sized), speeds_rpm: &[f64]) -> Vec<f64> {
    let top = machine.map_speed_range_radps().1;
    speeds_rpm
        .iter()
        .map(|&rpm| machine.map_max_torque_nm((rpm * RADPS_PER_RPM).min(top)))
        .collect()
}
