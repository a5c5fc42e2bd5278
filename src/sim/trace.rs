//! Per-step traces, built only when asked for (`pevsize simulate --trace`):
//! one writer for every powertrain, from the common step outcome. Columns
//! carry their units; a powertrain's rows carry only the columns it fills.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::StepKind;
use crate::powertrain::{Powertrain, StepRecord, TraceColumns};
use crate::procedure::PreparedCycle;
use crate::sim::evaluate::default_pass;
use crate::units::{MPS_PER_KPH, RADPS_PER_RPM};
use crate::vehicle::Vehicle;

/// One step of a trace.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[non_exhaustive]
pub struct TraceRow {
    /// End of the step, s.
    pub time_s: f64,
    /// Evaluation speed v̄, km/h.
    pub speed_kph: f64,
    /// Acceleration, m/s².
    pub accel_mps2: f64,
    /// Step kind.
    pub kind: &'static str,
    /// Wheel force, N.
    pub wheel_force_n: f64,
    /// Wheel power, kW.
    pub wheel_power_kw: f64,
    /// Wheel power not delivered, kW.
    pub deficit_kw: f64,
    /// Gear (1 = first; 0 when the engine is not coupled).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gear: Option<usize>,
    /// Engine speed, rpm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub engine_speed_rpm: Option<f64>,
    /// Engine torque incl. accessories, N·m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub engine_torque_nm: Option<f64>,
    /// Fuel power, kW.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_power_kw: Option<f64>,
    /// Fuel mass rate, g/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_rate_g_per_s: Option<f64>,
    /// Clutch slip loss, kW.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slip_loss_kw: Option<f64>,
    /// Motor speed, rpm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_speed_rpm: Option<f64>,
    /// Motor torque, N·m (< 0 generating).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_torque_nm: Option<f64>,
    /// Motor electrical power, kW.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_electrical_kw: Option<f64>,
    /// Friction-brake power, kW.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_brake_kw: Option<f64>,
    /// Battery terminal power, kW (> 0 discharge).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery_power_kw: Option<f64>,
    /// Battery current, A (> 0 discharge).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery_current_a: Option<f64>,
    /// Battery terminal voltage, V.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery_voltage_v: Option<f64>,
    /// SOC at the end of the step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub soc: Option<f64>,
    /// Hybrid mode (electric, hybrid, regen, standstill).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mode: Option<&'static str>,
    /// ECMS equivalence factor s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equivalence_factor: Option<f64>,
}

fn kind_name(kind: StepKind) -> &'static str {
    match kind {
        StepKind::Propulsion => "propulsion",
        StepKind::Braking => "braking",
        StepKind::Standstill => "standstill",
    }
}

impl TraceRow {
    /// The row of one served step at end time `time_s`, with the columns
    /// `columns` says the powertrain fills; `g_per_j` converts fuel power to
    /// a mass rate.
    fn of(time_s: f64, record: &StepRecord<'_>, columns: TraceColumns, g_per_j: f64) -> Self {
        let (step, o) = (record.step, record.outcome);
        let mut row = TraceRow {
            time_s,
            speed_kph: step.speed_mps / MPS_PER_KPH,
            accel_mps2: step.accel_mps2,
            kind: kind_name(record.kind),
            wheel_force_n: record.force_n,
            wheel_power_kw: record.force_n * step.speed_mps / 1000.0,
            deficit_kw: o.deficit_w / 1000.0,
            ..TraceRow::default()
        };
        if columns.engine {
            row.gear = Some(o.gear.map_or(0, |g| g + 1));
            row.engine_speed_rpm = Some(o.engine_speed_radps / RADPS_PER_RPM);
            row.engine_torque_nm = Some(o.engine_torque_nm);
            row.fuel_power_kw = Some(o.fuel_w / 1000.0);
            row.fuel_rate_g_per_s = Some(o.fuel_w * g_per_j);
        }
        if columns.slip {
            row.slip_loss_kw = Some(o.losses.slip_w / 1000.0);
        }
        if columns.motor {
            row.motor_speed_rpm = Some(o.motor_speed_radps / RADPS_PER_RPM);
            row.motor_torque_nm = Some(o.motor_torque_nm);
            row.motor_electrical_kw = Some(o.motor_electrical_w / 1000.0);
            row.friction_brake_kw = Some(o.losses.friction_w / 1000.0);
        }
        if columns.battery {
            row.battery_power_kw = Some(o.battery.terminal_power_w / 1000.0);
            row.battery_current_a = Some(o.battery.current_a);
            row.battery_voltage_v = Some(o.battery.terminal_voltage_v);
            row.soc = Some(o.battery.soc_after);
        }
        if columns.hybrid {
            row.mode = Some(o.mode.name());
            row.equivalence_factor = Some(o.equivalence_factor);
        }
        row
    }
}

/// Runs one pass of `cycle` (from the top of a pack's window; a hybrid's
/// charge-sustaining run from its target) and hands every step's row to
/// `sink`.
pub fn trace<P: Powertrain>(
    vehicle: &Vehicle<P>,
    cycle: &PreparedCycle,
    mut sink: impl FnMut(TraceRow),
) -> Result<()> {
    let Some(pt) = &vehicle.powertrain else {
        return Err(Error::invalid(
            "powertrain",
            "a glider has no powertrain to trace",
        ));
    };
    let forces = cycle.forces(&vehicle.glider);
    let columns = pt.trace_columns();
    let g_per_j = 1000.0 / (vehicle.fuel.lhv_mj_per_kg * 1e6);
    let mut time_s = 0.0;
    pt.run_pass(&forces, &default_pass(vehicle, pt), |record| {
        time_s += record.step.dt_s;
        sink(TraceRow::of(time_s, record, columns, g_per_j));
    });
    Ok(())
}
