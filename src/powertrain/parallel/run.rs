//! Running the parallel hybrid over a cycle: serving each step with a
//! controller, the battery update, the engine-start count and the sums an
//! energy balance needs; a charge-depleting run stops where the SOC reaches
//! its target, interpolated within the step.

use super::{Demand, HybridStep, Parallel};
use crate::components::CycleForces;
use crate::kinematics::{Step, StepKind};
use crate::powertrain::control::Controller;
use crate::powertrain::TraceMisses;

impl Parallel {
    /// Serves one step from `soc` with `controller` for propulsion.
    #[inline]
    pub fn serve(
        &self,
        kind: StepKind,
        step: &Step,
        demand: &Demand,
        soc: f64,
        controller: &mut impl Controller,
    ) -> HybridStep {
        let pack = self.pack_state(soc, step.dt_s);
        let mut served = match kind {
            StepKind::Standstill => self.standstill(),
            StepKind::Braking => self.regen(demand, &pack, demand.force_n * demand.speed_mps),
            StepKind::Propulsion => controller
                .propulsion(self, demand, &pack, soc)
                .unwrap_or_else(|| self.full_assist(demand, &pack)),
        };
        served.battery =
            self.battery
                .step_with(&pack.electrical(), soc, served.terminal_w, step.dt_s);
        served
    }

    /// Runs a cycle from `soc_start`; with `stop_soc`, stops where the SOC
    /// falls to it (interpolated within the step). `observe` sees every step.
    pub fn run_cycle(
        &self,
        forces: &CycleForces,
        run: &CycleRun,
        controller: &mut impl Controller,
        mut observe: impl FnMut(&Step, StepKind, f64, &HybridStep),
    ) -> HybridTotals {
        let mut totals = HybridTotals {
            soc_end: run.soc_start,
            ..HybridTotals::default()
        };
        let mut engine_was_on = run.engine_on;
        for (step, kind, force_n) in forces.steps_at(run.mass_kg) {
            let demand = Demand {
                force_n,
                speed_mps: step.speed_mps,
                wheel_radius_m: run.wheel_radius_m,
            };
            let soc_before = totals.soc_end;
            let served = self.serve(kind, step, &demand, soc_before, controller);
            let stop = run
                .stop_soc
                .filter(|&stop| served.battery.soc_after <= stop);
            let share = stop.map_or(1.0, |stop| {
                crossing_share(soc_before, served.battery.soc_after, stop)
            });
            let started = served.engine_on() && !engine_was_on;
            let wheel_w = match kind {
                StepKind::Standstill => 0.0,
                _ => force_n * step.speed_mps - served.deficit_w,
            };
            totals.add(self, step, wheel_w, &served, share, started);
            engine_was_on = served.engine_on();
            observe(step, kind, force_n, &served);
            if let Some(stop) = stop {
                totals.soc_end = stop.min(soc_before);
                totals.stopped = true;
                break;
            }
        }
        totals.engine_on_at_end = engine_was_on;
        totals
    }
}

/// Share of a step run before the SOC falls from `before` to `stop` (the
/// step ends at or below `stop`).
fn crossing_share(before: f64, after: f64, stop: f64) -> f64 {
    if before - after > 0.0 {
        ((before - stop) / (before - after)).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// How a cycle is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRun {
    /// Test mass, kg.
    pub mass_kg: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
    /// SOC at the start.
    pub soc_start: f64,
    /// Stop where the SOC falls to this value (charge-depleting runs).
    pub stop_soc: Option<f64>,
    /// Whether the engine was running before the first step.
    pub engine_on: bool,
}

/// Sums of a hybrid over (part of) a cycle (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HybridTotals {
    /// Distance driven, m.
    pub distance_m: f64,
    /// Fuel energy incl. start penalties, J.
    pub fuel_j: f64,
    /// Net chemical energy drawn from the cells, J.
    pub chemical_j: f64,
    /// Engine brake work, J.
    pub engine_work_j: f64,
    /// Net wheel work by the powertrain (propulsion delivered, braking < 0), J.
    pub wheel_j: f64,
    /// Friction-brake energy, J.
    pub friction_j: f64,
    /// Driveline loss, J.
    pub driveline_loss_j: f64,
    /// Motor loss (electrical minus mechanical), J.
    pub motor_loss_j: f64,
    /// Battery resistive loss, J.
    pub battery_loss_j: f64,
    /// Electrical accessory energy, J.
    pub accessory_j: f64,
    /// SOC at the end.
    pub soc_end: f64,
    /// Engine starts.
    pub engine_starts: usize,
    /// Distance driven electrically before the first step that was not
    /// (an engine start or a propulsion deficit), m (`None`: all electric).
    pub electric_until_m: Option<f64>,
    /// Trace misses.
    pub misses: TraceMisses,
    /// Whether a `stop_soc` ended the run early.
    pub stopped: bool,
    /// Whether the engine was on after the last step.
    pub engine_on_at_end: bool,
}

impl HybridTotals {
    /// Fuel energy in the engine's losses: fuel − brake work, J.
    pub fn engine_loss_j(&self) -> f64 {
        self.fuel_j - self.engine_work_j
    }

    /// Adds a step (a `share` of it) whose wheels took `wheel_w`: the
    /// delivered wheel power (< 0 braking, 0 at rest), W.
    #[inline]
    fn add(
        &mut self,
        pt: &Parallel,
        step: &Step,
        wheel_w: f64,
        s: &HybridStep,
        share: f64,
        started: bool,
    ) {
        let dt = step.dt_s * share;
        if started {
            self.engine_starts += 1;
            self.fuel_j += pt.hybrid.start_fuel_j;
        }
        // Only propulsion steps carry a deficit.
        if started || s.deficit_w > 0.0 {
            self.electric_until_m.get_or_insert(self.distance_m);
        }
        let input_w = (s.engine_torque_nm + s.motor_torque_nm) * s.input_speed_radps;
        self.distance_m += step.speed_mps * dt;
        self.fuel_j += s.fuel_w * dt;
        self.engine_work_j += s.engine_torque_nm * s.engine_speed_radps * dt;
        self.wheel_j += wheel_w * dt;
        self.friction_j += s.friction_w * dt;
        self.driveline_loss_j += (input_w - (wheel_w + s.friction_w)) * dt;
        self.motor_loss_j += (s.motor_electrical_w - s.motor_torque_nm * s.input_speed_radps) * dt;
        self.battery_loss_j += s.battery.loss_w * dt;
        self.accessory_j += pt.electrical.accessory_w * dt;
        self.chemical_j += s.battery.chemical_power_w * dt;
        self.soc_end = s.battery.soc_after;
        if s.deficit_w > 0.0 {
            self.misses.record(s.deficit_w, dt);
        }
    }
}
