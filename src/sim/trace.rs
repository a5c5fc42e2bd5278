//! Per-step traces, built only when asked for (`pevsize simulate --trace`).

use serde::Serialize;

use crate::components::CycleForces;
use crate::kinematics::StepKind;
use crate::powertrain::Powertrain;
use crate::sim::PreparedCycle;
use crate::units::{MPS_PER_KPH, RADPS_PER_RPM};
use crate::vehicle::Vehicle;

/// One step of a trace; columns carry their units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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
    /// Gear (1 = first; 0 when the engine is not coupled).
    pub gear: usize,
    /// Engine speed, rpm.
    pub engine_speed_rpm: f64,
    /// Engine torque incl. accessories, N·m.
    pub engine_torque_nm: f64,
    /// Fuel power, kW.
    pub fuel_power_kw: f64,
    /// Fuel mass rate, g/s.
    pub fuel_rate_g_per_s: f64,
    /// Clutch slip loss, kW.
    pub slip_loss_kw: f64,
    /// Wheel power not delivered, kW.
    pub deficit_kw: f64,
}

fn kind_name(kind: StepKind) -> &'static str {
    match kind {
        StepKind::Propulsion => "propulsion",
        StepKind::Braking => "braking",
        StepKind::Standstill => "standstill",
    }
}

impl Vehicle {
    /// Runs `cycle` and hands every step's row to `sink`.
    pub fn trace(&self, cycle: &PreparedCycle, mut sink: impl FnMut(TraceRow)) {
        let forces = CycleForces::new(cycle.kinematics.clone(), &self.glider);
        let mass_kg = self.test_mass_kg();
        let g_per_j = 1000.0 / (self.fuel.lhv_mj_per_kg * 1e6);
        let mut time_s = 0.0;
        if let Powertrain::Conventional(c) = &self.powertrain {
            let r_w = self.glider.wheel_radius_m;
            let steps = cycle.kinematics.steps().iter().zip(forces.terms());
            for (step, terms) in steps {
                time_s += step.dt_s;
                let force_n = terms.force_n(mass_kg);
                let kind = cycle
                    .kinematics
                    .scheme()
                    .classify(step, force_n * step.speed_mps);
                let e = c.serve(kind, step, force_n, r_w);
                let coupled =
                    kind == StepKind::Propulsion || (e.fuel_w > 0.0 && kind == StepKind::Braking);
                sink(TraceRow {
                    time_s,
                    speed_kph: step.speed_mps / MPS_PER_KPH,
                    accel_mps2: step.accel_mps2,
                    kind: kind_name(kind),
                    wheel_force_n: force_n,
                    wheel_power_kw: force_n * step.speed_mps / 1000.0,
                    gear: if coupled { e.gear + 1 } else { 0 },
                    engine_speed_rpm: e.speed_radps / RADPS_PER_RPM,
                    engine_torque_nm: e.torque_nm,
                    fuel_power_kw: e.fuel_w / 1000.0,
                    fuel_rate_g_per_s: e.fuel_w * g_per_j,
                    slip_loss_kw: e.slip_w / 1000.0,
                    deficit_kw: e.deficit_w / 1000.0,
                });
            }
        }
    }
}
