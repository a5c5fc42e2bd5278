//! The one cycle runner: every powertrain's pass goes through [`run_steps`].
//!
//! Per step (from the pass's first step): the wheel force at test mass, the
//! step's kind, the powertrain's [`StepServer`] serving it from the SOC at
//! the step's start, the stop rule of the pass, and the sums of
//! [`CycleTotals`]. A charge-depleting pass stops where the SOC reaches its
//! stop value, interpolated within the step; a range pass stops at the
//! first step the battery cannot deliver, counted by its delivered share.
//! Nothing here allocates.

use super::{CycleTotals, Pass, Powertrain, StepOutcome, StepServer, Stop, WheelDemand};
use crate::components::CycleForces;
use crate::kinematics::{Step, StepKind};

/// One served step, as observers (traces) see it.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// The step's kinematics.
    pub step: &'a Step,
    /// Its kind.
    pub kind: StepKind,
    /// Wheel force demanded, N.
    pub force_n: f64,
    /// How it was served.
    pub outcome: &'a StepOutcome,
    /// The pass's sums with this step.
    pub totals: &'a CycleTotals,
}

/// Runs `server` over `forces` as `pass` says, calling `observe` on every
/// step, with the fuel of each engine start `start_fuel_j` (J) added.
pub fn run_steps(
    server: &mut impl StepServer,
    forces: &CycleForces,
    pass: &Pass,
    start_fuel_j: f64,
    mut observe: impl FnMut(&StepRecord<'_>),
) -> CycleTotals {
    let mut totals = CycleTotals {
        soc_end: pass.soc_start,
        ..CycleTotals::default()
    };
    let mut engine_was_on = pass.engine_on;
    for (step, kind, force_n) in forces.steps_from(pass.mass_kg, pass.first_step) {
        let demand = WheelDemand {
            force_n,
            speed_mps: step.speed_mps,
            wheel_radius_m: pass.wheel_radius_m,
        };
        let soc_before = totals.soc_end;
        let outcome = server.serve(step, kind, &demand, soc_before);
        let share = stop_share(&pass.stop, soc_before, &outcome);
        let started = outcome.engine_on && !engine_was_on;
        let start_j = started.then_some(start_fuel_j);
        totals.add(step, kind, force_n, &outcome, share.unwrap_or(1.0), start_j);
        engine_was_on = outcome.engine_on;
        if share.is_some() {
            if let Stop::AtSoc(stop) | Stop::Range { soc_min: stop } = pass.stop {
                totals.soc_end = stop.min(soc_before).max(totals.soc_end);
            }
            totals.stopped = true;
        }
        observe(&StepRecord {
            step,
            kind,
            force_n,
            outcome: &outcome,
            totals: &totals,
        });
        if totals.stopped {
            break;
        }
    }
    totals.engine_on_at_end = engine_was_on;
    totals
}

/// Runs passes of one cycle one after another (a SOC balancing's runs, a
/// depletion's passes), sharing what its powertrain computes once per cycle
/// ([`Powertrain::visit_passes`]).
pub trait PassRunner {
    /// Runs `pass` over the runner's cycle, calling `observe` on every step:
    /// what [`Powertrain::run_pass`] gives, to the bit.
    fn run<O: FnMut(&StepRecord<'_>)>(&mut self, pass: &Pass, observe: O) -> CycleTotals;
}

/// Work that runs passes of one cycle with a [`PassRunner`].
pub trait PassesVisitor {
    /// What the work gives.
    type Output;

    /// Does the work with `runner`.
    fn visit<R: PassRunner>(self, runner: &mut R) -> Self::Output;
}

/// Each pass of `pt` over `forces` run on its own, sharing nothing.
#[derive(Debug, Clone, Copy)]
pub struct EachPass<'a, P: ?Sized> {
    /// The powertrain.
    pub pt: &'a P,
    /// The cycle's forces.
    pub forces: &'a CycleForces,
}

impl<P: Powertrain + ?Sized> PassRunner for EachPass<'_, P> {
    fn run<O: FnMut(&StepRecord<'_>)>(&mut self, pass: &Pass, observe: O) -> CycleTotals {
        self.pt.run_pass(self.forces, pass, observe)
    }
}

/// The share of the step run before the pass stops, or `None` when it goes on.
#[inline]
fn stop_share(stop: &Stop, soc_before: f64, outcome: &StepOutcome) -> Option<f64> {
    match *stop {
        Stop::Never => None,
        Stop::AtSoc(stop) => {
            let after = outcome.battery.soc_after;
            (after <= stop).then(|| crossing_share(soc_before, after, stop))
        }
        Stop::Range { soc_min } => {
            let after = outcome.battery.soc_after;
            if outcome.battery_limited && outcome.battery.terminal_power_w >= 0.0 {
                Some(outcome.battery_share)
            } else {
                (after <= soc_min).then(|| crossing_share(soc_before, after, soc_min))
            }
        }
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

impl CycleTotals {
    /// Adds a `share` of `step` of `kind` at wheel force `force_n` (N),
    /// served as `s`; `start_j`: the fuel energy of an engine start in it
    /// (J), if the engine started.
    #[inline(always)]
    pub(crate) fn add(
        &mut self,
        step: &Step,
        kind: StepKind,
        force_n: f64,
        s: &StepOutcome,
        share: f64,
        start_j: Option<f64>,
    ) {
        let dt = step.dt_s * share;
        if let Some(start_fuel_j) = start_j {
            self.engine_starts += 1;
            self.fuel_j += start_fuel_j;
        }
        // Only propulsion steps carry a deficit.
        if start_j.is_some() || s.deficit_w > 0.0 {
            self.electric_until_m.get_or_insert(self.distance_m);
        }
        self.distance_m += step.speed_mps * dt;
        self.fuel_j += s.fuel_w * dt;
        self.shaft_j += s.engine_shaft_w * dt;
        self.chemical_j += s.battery.chemical_power_w * dt;
        self.terminal_j += s.battery.terminal_power_w * dt;
        self.battery_loss_j += s.battery.loss_w * dt;
        self.wheel_j += s.wheel_w * dt;
        self.friction_j += s.losses.friction_w * dt;
        self.driveline_loss_j += s.losses.driveline_w * dt;
        self.slip_j += s.losses.slip_w * dt;
        self.motor_loss_j += s.losses.motor_w * dt;
        self.motor_electrical_j += s.motor_electrical_w * dt;
        self.accessory_j += s.losses.accessory_w * dt;
        self.soc_end = s.battery.soc_after;
        if s.is_miss() {
            self.misses.record(s.deficit_w, dt);
        }
        self.over_speed_steps += usize::from(s.over_speed);
        self.battery_limited_steps += usize::from(s.battery_limited);
        if kind == StepKind::Propulsion {
            self.demand_j += force_n * step.speed_mps * dt;
            if let Some(gear) = s.gear {
                self.gear_time_s[gear] += dt;
            }
            if s.equivalence_factor > 0.0 {
                self.equivalence_factor_s += s.equivalence_factor * dt;
                self.equivalence_time_s += dt;
            }
        }
    }
}
