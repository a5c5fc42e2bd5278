//! Per-step traces, built only when asked for (`pevsize simulate --trace`).
//! Columns carry their units; a powertrain's rows carry only its columns.

use serde::Serialize;

use crate::components::CycleForces;
use crate::kinematics::{Step, StepKind};
use crate::powertrain::parallel::{HybridStep, Mode};
use crate::powertrain::{ElectricStep, EngineStep, Powertrain};
use crate::sim::PreparedCycle;
use crate::units::{MPS_PER_KPH, RADPS_PER_RPM};
use crate::vehicle::Vehicle;

/// One step of a trace.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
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
    fn base(time_s: f64, step: &Step, kind: StepKind, force_n: f64, deficit_w: f64) -> Self {
        TraceRow {
            time_s,
            speed_kph: step.speed_mps / MPS_PER_KPH,
            accel_mps2: step.accel_mps2,
            kind: kind_name(kind),
            wheel_force_n: force_n,
            wheel_power_kw: force_n * step.speed_mps / 1000.0,
            deficit_kw: deficit_w / 1000.0,
            ..TraceRow::default()
        }
    }

    fn with_engine(mut self, kind: StepKind, e: &EngineStep, g_per_j: f64) -> Self {
        let coupled = kind == StepKind::Propulsion || (e.fuel_w > 0.0 && kind == StepKind::Braking);
        self.gear = Some(if coupled { e.gear + 1 } else { 0 });
        self.engine_speed_rpm = Some(e.speed_radps / RADPS_PER_RPM);
        self.engine_torque_nm = Some(e.torque_nm);
        self.fuel_power_kw = Some(e.fuel_w / 1000.0);
        self.fuel_rate_g_per_s = Some(e.fuel_w * g_per_j);
        self.slip_loss_kw = Some(e.slip_w / 1000.0);
        self
    }

    fn with_hybrid(mut self, h: &HybridStep, g_per_j: f64) -> Self {
        self.mode = Some(match h.mode {
            Mode::Electric => "electric",
            Mode::Hybrid => "hybrid",
            Mode::Regen => "regen",
            Mode::Standstill => "standstill",
        });
        self.gear = Some(if h.mode == Mode::Standstill {
            0
        } else {
            h.gear + 1
        });
        self.engine_speed_rpm = Some(h.engine_speed_radps / RADPS_PER_RPM);
        self.engine_torque_nm = Some(h.engine_torque_nm);
        self.fuel_power_kw = Some(h.fuel_w / 1000.0);
        self.fuel_rate_g_per_s = Some(h.fuel_w * g_per_j);
        self.motor_speed_rpm = Some(h.input_speed_radps / RADPS_PER_RPM);
        self.motor_torque_nm = Some(h.motor_torque_nm);
        self.motor_electrical_kw = Some(h.motor_electrical_w / 1000.0);
        self.friction_brake_kw = Some(h.friction_w / 1000.0);
        self.battery_power_kw = Some(h.battery.terminal_power_w / 1000.0);
        self.battery_current_a = Some(h.battery.current_a);
        self.battery_voltage_v = Some(h.battery.terminal_voltage_v);
        self.soc = Some(h.battery.soc_after);
        self.equivalence_factor = Some(h.equivalence_factor);
        self
    }

    fn with_electric(mut self, e: &ElectricStep) -> Self {
        self.motor_speed_rpm = Some(e.motor_speed_radps / RADPS_PER_RPM);
        self.motor_torque_nm = Some(e.motor_torque_nm);
        self.motor_electrical_kw = Some(e.motor_electrical_w / 1000.0);
        self.friction_brake_kw = Some(e.friction_w / 1000.0);
        self.battery_power_kw = Some(e.battery.terminal_power_w / 1000.0);
        self.battery_current_a = Some(e.battery.current_a);
        self.battery_voltage_v = Some(e.battery.terminal_voltage_v);
        self.soc = Some(e.battery.soc_after);
        self
    }
}

impl Vehicle {
    /// Runs `cycle` (one pass, from the top of the SOC window for a battery)
    /// and hands every step's row to `sink`.
    pub fn trace(&self, cycle: &PreparedCycle, mut sink: impl FnMut(TraceRow)) {
        let forces = CycleForces::new(cycle.kinematics.clone(), &self.glider);
        let (mass, r_w) = (self.test_mass_kg(), self.glider.wheel_radius_m);
        let mut time_s = 0.0;
        let mut clock = |step: &Step| {
            time_s += step.dt_s;
            time_s
        };
        match &self.powertrain {
            Powertrain::Conventional(c) => {
                let g_per_j = 1000.0 / (self.fuel.lhv_mj_per_kg * 1e6);
                c.run_cycle(&forces, mass, r_w, |step, kind, force_n, e| {
                    let row = TraceRow::base(clock(step), step, kind, force_n, e.deficit_w);
                    sink(row.with_engine(kind, e, g_per_j));
                });
            }
            Powertrain::Electric(el) => {
                el.run_cycle(
                    &forces,
                    mass,
                    r_w,
                    el.window.max,
                    |step, kind, force_n, e| {
                        let row = TraceRow::base(clock(step), step, kind, force_n, e.deficit_w);
                        sink(row.with_electric(e));
                    },
                );
            }
            Powertrain::Parallel(p) => {
                let run = crate::powertrain::parallel::CycleRun {
                    mass_kg: mass,
                    wheel_radius_m: r_w,
                    soc_start: p.hybrid.cs_soc_target,
                    stop_soc: None,
                    engine_on: false,
                };
                let minimiser = crate::powertrain::control::Minimiser::FewCandidates;
                let mut controller = p.cs_controller(p.control.equivalence_factor, minimiser);
                let g_per_j = 1000.0 / (self.fuel.lhv_mj_per_kg * 1e6);
                p.run_cycle(&forces, &run, &mut controller, |step, kind, force_n, h| {
                    let row = TraceRow::base(clock(step), step, kind, force_n, h.deficit_w);
                    sink(row.with_hybrid(h, g_per_j));
                });
            }
            Powertrain::Glider => {}
        }
    }
}
