//! Battery-electric powertrain (MODEL.md §13): motor → single reduction →
//! wheels, electrical accessory load on the battery at every step.
//!
//! * Propulsion: motor torque F·r_w/(G·η) within the machine's envelope and
//!   the battery's discharge limit (accessories first); what is not delivered
//!   is a trace miss.
//! * Braking: regeneration of `regen_share` of the braking force, within the
//!   generating envelope and the battery's charge limit; friction brakes take
//!   the rest.
//! * A step needing the machine above ω_max gets no traction and no
//!   regeneration: a trace miss, and the cycle is not drivable (§12).
//!
//! The battery never leaves its SOC window: charge is limited at the top,
//! discharge at the bottom (a battery-limited step). Nothing here allocates
//! or builds errors per step.

use crate::components::battery::{Battery, BatteryStep, CellPack, PackElectrical};
use crate::components::motor::{Motor, WillansMotor};
use crate::components::transmission::{Gearbox, Transmission};
use crate::components::CycleForces;
use crate::kinematics::{Step, StepKind};
use crate::powertrain::TraceMisses;
use crate::sim::performance::Traction;

/// The electrical side shared by electrified powertrains (`[electrical]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElectricalSettings {
    /// Electrical accessory load, W.
    pub accessory_w: f64,
    /// Share of the braking force offered to regeneration, fraction.
    pub regen_share: f64,
    /// Wall-to-battery charger efficiency, fraction.
    pub charger_efficiency: f64,
}

/// The usable SOC window of a pack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocWindow {
    /// Bottom of the window, fraction.
    pub min: f64,
    /// Top of the window, fraction.
    pub max: f64,
}

impl SocWindow {
    /// Terminal power `battery` can hold for `duration_s` within this window:
    /// its discharge limit at the bottom, or its usable energy over the
    /// duration, whichever is smaller, W.
    pub fn sustained_power_w(&self, battery: &CellPack, duration_s: f64) -> f64 {
        let usable_j = battery.nominal_energy_j() * (self.max - self.min);
        battery
            .max_discharge_power_w(self.min)
            .min(usable_j / duration_s)
    }
}

/// Motor, single reduction, battery pack.
#[derive(Debug, Clone, PartialEq)]
pub struct Electric {
    /// The traction machine.
    pub motor: WillansMotor,
    /// The single reduction (one gear).
    pub reduction: Gearbox,
    /// The pack.
    pub battery: CellPack,
    /// Usable SOC window.
    pub window: SocWindow,
    /// Accessories, regeneration, charger.
    pub electrical: ElectricalSettings,
}

/// How the powertrain serves one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElectricStep {
    /// Motor speed, rad/s.
    pub motor_speed_radps: f64,
    /// Motor shaft torque, N·m (< 0 generating).
    pub motor_torque_nm: f64,
    /// Motor electrical power, W (< 0 charging).
    pub motor_electrical_w: f64,
    /// The battery's step.
    pub battery: BatteryStep,
    /// Power dissipated in the friction brakes, W.
    pub friction_w: f64,
    /// Wheel power demanded but not delivered, W.
    pub deficit_w: f64,
    /// The step needed the machine above ω_max.
    pub over_speed: bool,
    /// The battery (power or SOC window) limited the step.
    pub battery_limited: bool,
    /// Delivered share of the battery power the step asked for (1 unless
    /// battery-limited).
    pub battery_share: f64,
}

impl ElectricStep {
    /// Whether this step is a trace miss.
    pub fn is_miss(&self) -> bool {
        self.over_speed || self.deficit_w > 0.0
    }
}

impl Electric {
    /// Serves one step from state of charge `soc`.
    #[inline]
    pub fn serve(
        &self,
        kind: StepKind,
        step: &Step,
        force_n: f64,
        soc: f64,
        r_w: f64,
    ) -> ElectricStep {
        let speed = self.reduction.input_speed_radps(0, step.speed_mps, r_w);
        let state = self.battery.electrical_state(soc);
        let (max_dis_w, max_chg_w) = self.battery.window_limits_with(
            &state,
            soc,
            self.window.min,
            self.window.max,
            step.dt_s,
        );
        let over_speed = speed > self.motor.max_speed_radps();
        let wheel_w = force_n * step.speed_mps;
        let torque_nm = match kind {
            StepKind::Standstill => 0.0,
            _ if over_speed => 0.0,
            StepKind::Propulsion => self.reduction.input_torque_nm(0, force_n, r_w),
            StepKind::Braking if wheel_w < 0.0 => {
                self.reduction
                    .input_torque_nm(0, force_n * self.electrical.regen_share, r_w)
            }
            StepKind::Braking => 0.0,
        };
        let mut served = self.electric_point(
            speed,
            torque_nm,
            &BatteryLimits {
                state,
                max_discharge_w: max_dis_w,
                max_charge_w: max_chg_w,
            },
            soc,
            step.dt_s,
        );
        served.over_speed = over_speed && kind != StepKind::Standstill;
        let delivered_w =
            self.reduction.wheel_force_n(0, served.motor_torque_nm, r_w) * step.speed_mps;
        let torque_reduced = over_speed || served.motor_torque_nm != torque_nm;
        match kind {
            StepKind::Propulsion if torque_reduced => {
                served.deficit_w = (wheel_w - delivered_w).max(0.0)
            }
            StepKind::Propulsion => {}
            StepKind::Braking => served.friction_w = (delivered_w - wheel_w).max(0.0),
            StepKind::Standstill => {}
        }
        served
    }

    /// The motor at `speed` asked for `torque_nm`, clamped to its envelope and
    /// to the battery's limits after the accessory load.
    #[inline]
    fn electric_point(
        &self,
        speed: f64,
        torque_nm: f64,
        limits: &BatteryLimits,
        soc: f64,
        dt_s: f64,
    ) -> ElectricStep {
        let (max_dis_w, max_chg_w) = (limits.max_discharge_w, limits.max_charge_w);
        let acc_w = self.electrical.accessory_w;
        let (mut torque, mut motor_w) = (0.0, 0.0);
        if speed > 0.0 && speed <= self.motor.max_speed_radps() {
            let line = self.motor.speed_line(speed);
            torque = torque_nm.clamp(-line.max_torque_nm, line.max_torque_nm);
            motor_w = line.electrical_power_w(torque);
            if motor_w + acc_w > max_dis_w {
                torque = line
                    .torque_for_power_nm(max_dis_w - acc_w)
                    .max(0.0)
                    .min(torque);
                motor_w = line.electrical_power_w(torque);
            } else if motor_w + acc_w < -max_chg_w {
                torque = line
                    .torque_for_power_nm(-max_chg_w - acc_w)
                    .min(0.0)
                    .max(torque);
                motor_w = line.electrical_power_w(torque);
            }
        }
        let asked_w = motor_w + acc_w;
        let terminal_w = asked_w.min(max_dis_w).max(-max_chg_w);
        let battery = self.battery.step_with(&limits.state, soc, terminal_w, dt_s);
        ElectricStep {
            motor_speed_radps: speed,
            motor_torque_nm: torque,
            motor_electrical_w: motor_w,
            battery_limited: battery.limited || terminal_w < asked_w,
            battery_share: if asked_w > 0.0 {
                terminal_w / asked_w
            } else {
                1.0
            },
            battery,
            ..ElectricStep::default()
        }
    }

    /// Runs one pass of a cycle from `soc_start`, calling `observe` on every step.
    pub fn run_cycle(
        &self,
        forces: &CycleForces,
        mass_kg: f64,
        r_w: f64,
        soc_start: f64,
        mut observe: impl FnMut(&Step, StepKind, f64, &ElectricStep),
    ) -> ElectricTotals {
        let mut totals = ElectricTotals {
            soc_end: soc_start,
            ..ElectricTotals::default()
        };
        for (step, kind, force_n) in forces.steps_at(mass_kg) {
            let served = self.serve(kind, step, force_n, totals.soc_end, r_w);
            totals.add(step, &served);
            observe(step, kind, force_n, &served);
        }
        totals
    }

    /// Range from the top of the SOC window repeating the cycle until the
    /// SOC reaches the bottom or the battery cannot deliver the demand
    /// (interpolated within the last step), m; infinite when a pass does not
    /// lower the SOC. Gives up after `max_passes`.
    pub fn range_m(&self, forces: &CycleForces, mass_kg: f64, r_w: f64, max_passes: usize) -> f64 {
        let (mut soc, mut distance_m) = (self.window.max, 0.0);
        for _ in 0..max_passes {
            let soc_at_start = soc;
            for (step, kind, force_n) in forces.steps_at(mass_kg) {
                let served = self.serve(kind, step, force_n, soc, r_w);
                if served.battery_limited && served.battery.terminal_power_w >= 0.0 {
                    return distance_m + served.battery_share * step.speed_mps * step.dt_s;
                }
                distance_m += step.speed_mps * step.dt_s;
                soc = served.battery.soc_after;
            }
            if soc >= soc_at_start {
                // A pass that does not deplete the pack (downhill, or regen
                // exceeding use) can be repeated without end.
                return f64::INFINITY;
            }
        }
        distance_m
    }
}

/// The battery at the start of a step: its state and window limits.
struct BatteryLimits {
    state: PackElectrical,
    max_discharge_w: f64,
    max_charge_w: f64,
}

/// Sums of an electric powertrain over one cycle (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElectricTotals {
    /// Net chemical energy drawn from the cells (V_oc·I·Δt), J.
    pub chemical_j: f64,
    /// Net terminal energy, J.
    pub terminal_j: f64,
    /// Resistive loss in the pack, J.
    pub battery_loss_j: f64,
    /// Energy dissipated in the friction brakes, J.
    pub friction_j: f64,
    /// Motor electrical energy (net), J.
    pub motor_electrical_j: f64,
    /// SOC at the end, fraction.
    pub soc_end: f64,
    /// Trace misses (all causes).
    pub misses: TraceMisses,
    /// Steps needing the machine above ω_max.
    pub over_speed_steps: usize,
    /// Steps the battery limited.
    pub battery_limited_steps: usize,
}

impl ElectricTotals {
    #[inline]
    fn add(&mut self, step: &Step, served: &ElectricStep) {
        let dt = step.dt_s;
        self.chemical_j += served.battery.chemical_power_w * dt;
        self.terminal_j += served.battery.terminal_power_w * dt;
        self.battery_loss_j += served.battery.loss_w * dt;
        self.friction_j += served.friction_w * dt;
        self.motor_electrical_j += served.motor_electrical_w * dt;
        self.soc_end = served.battery.soc_after;
        if served.is_miss() {
            self.misses.record(served.deficit_w, dt);
        }
        self.over_speed_steps += usize::from(served.over_speed);
        self.battery_limited_steps += usize::from(served.battery_limited);
    }
}

impl Traction for Electric {
    /// Motor envelope within the battery's discharge limit at the top of the
    /// window (after the accessory load), through the reduction.
    fn max_tractive_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        let available_w =
            self.battery.max_discharge_power_w(self.window.max) - self.electrical.accessory_w;
        self.force_within_power(speed_mps, r_w, available_w)
    }

    /// Full load within what the usable window can supply over `duration_s`.
    fn sustained_tractive_force_n(&self, speed_mps: f64, r_w: f64, duration_s: f64) -> f64 {
        let available_w =
            self.window.sustained_power_w(&self.battery, duration_s) - self.electrical.accessory_w;
        self.force_within_power(speed_mps, r_w, available_w)
    }

    fn speed_limit_mps(&self, r_w: f64) -> f64 {
        self.motor.max_speed_radps() * r_w / self.reduction.ratio(0)
    }
}

impl Electric {
    /// Full-load tractive force with at most `electrical_w` for the motor, N.
    fn force_within_power(&self, speed_mps: f64, r_w: f64, electrical_w: f64) -> f64 {
        let speed = self.reduction.input_speed_radps(0, speed_mps, r_w);
        if speed > self.motor.max_speed_radps() || electrical_w <= 0.0 {
            return 0.0;
        }
        let line = self.motor.speed_line(speed);
        // At standstill any positive power allows the full envelope torque.
        let torque = if speed > 0.0 {
            line.max_torque_nm
                .min(line.torque_for_power_nm(electrical_w))
        } else {
            line.max_torque_nm
        };
        self.reduction.wheel_force_n(0, torque.max(0.0), r_w)
    }
}
