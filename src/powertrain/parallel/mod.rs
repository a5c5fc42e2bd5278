//! Parallel P2 plug-in hybrid (MODEL.md §14): engine – clutch – motor –
//! stepped gearbox – final drive, electrical accessory load on the battery.
//!
//! Modes per step: electric (clutch open, engine off, no fuel), hybrid (clutch
//! closed, engine at the gearbox input speed ≥ idle, torque split between
//! engine and motor), regenerative braking (clutch open) and standstill
//! (engine off). How propulsion steps are served is the energy management's
//! choice ([`crate::powertrain::control`]); this module provides the
//! operating points and their limits, and runs cycles.
//!
//! At a fixed input speed both Willans models are affine in torque (the
//! motor with a kink at zero torque), and the battery's chemical power is a
//! convex function of its terminal power ([`PackState::chemical_w`]), which is
//! what makes a few candidates per gear enough for ECMS.

use crate::components::battery::{Battery, BatteryStep, CellPack, PackElectrical};
use crate::components::engine::{Engine, SpeedPoint, WillansEngine};
use crate::components::motor::{Motor, MotorSpeedLine, WillansMotor};
use crate::components::transmission::{Gearbox, Transmission};
use crate::powertrain::control::{
    ChargeDepleting, ControlSettings, Controller, Ecms, Minimiser, Strategy, Thermostat,
};
use crate::powertrain::{ElectricalSettings, SocWindow};
use crate::sim::performance::Traction;

mod run;

pub use run::{CycleRun, HybridTotals};

/// Hybrid settings (`[hybrid]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridSettings {
    /// Whether the pack is charged from the grid (charge-depleting runs).
    pub plug_in: bool,
    /// Charge-sustaining SOC target, fraction.
    pub cs_soc_target: f64,
    /// Fuel energy charged per engine start, J.
    pub start_fuel_j: f64,
}

/// Engine, clutch, motor at the gearbox input, gearbox, battery.
#[derive(Debug, Clone, PartialEq)]
pub struct Parallel {
    /// The engine.
    pub engine: WillansEngine,
    /// The motor at the gearbox input.
    pub motor: WillansMotor,
    /// The stepped gearbox (overall ratios incl. final drive).
    pub gearbox: Gearbox,
    /// The pack.
    pub battery: CellPack,
    /// Usable SOC window.
    pub window: SocWindow,
    /// Accessories, regeneration, charger.
    pub electrical: ElectricalSettings,
    /// Clutch launch speed of the engine in full-load runs, rad/s.
    pub launch_speed_radps: f64,
    /// Hybrid settings.
    pub hybrid: HybridSettings,
    /// Charge-sustaining strategy and its parameters.
    pub control: ControlSettings,
}

/// The battery at the start of a step: what the solvers need to price power.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackState {
    /// Open-circuit voltage, V.
    pub v_oc: f64,
    /// Discharge resistance, Ω.
    pub r_discharge_ohm: f64,
    /// Charge resistance, Ω.
    pub r_charge_ohm: f64,
    /// Largest discharge terminal power this step (limits and window), W.
    pub max_discharge_w: f64,
    /// Largest charge terminal power magnitude this step, W.
    pub max_charge_w: f64,
}

impl PackState {
    /// The pack's OCV and resistances.
    #[inline]
    pub fn electrical(&self) -> PackElectrical {
        PackElectrical {
            v_oc: self.v_oc,
            r_charge_ohm: self.r_charge_ohm,
            r_discharge_ohm: self.r_discharge_ohm,
        }
    }

    /// Chemical power V_oc·I for terminal power `terminal_w` (> 0 discharge), W.
    #[inline]
    pub fn chemical_w(&self, terminal_w: f64) -> f64 {
        let r = if terminal_w >= 0.0 {
            self.r_discharge_ohm
        } else {
            self.r_charge_ohm
        };
        let root = (self.v_oc * self.v_oc - 4.0 * r * terminal_w)
            .max(0.0)
            .sqrt();
        self.v_oc * 2.0 * terminal_w / (self.v_oc + root)
    }

    /// Terminal powers (discharge side, charge side) at which the marginal
    /// chemical power d(chem)/dP equals `slope` (> 0), W.
    #[inline]
    pub fn terminal_w_at_marginal(&self, slope: f64) -> [f64; 2] {
        let factor = self.v_oc * self.v_oc * (1.0 - 1.0 / (slope * slope)) / 4.0;
        [factor / self.r_discharge_ohm, factor / self.r_charge_ohm]
    }
}

/// How a step is served.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Motor only, clutch open, engine off.
    Electric,
    /// Clutch closed, engine and motor share the torque.
    Hybrid,
    /// Braking: regeneration and friction, engine off.
    Regen,
    /// At rest, engine off.
    #[default]
    Standstill,
}

/// One step's operating point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HybridStep {
    /// Mode.
    pub mode: Mode,
    /// Gear index (0 = first).
    pub gear: usize,
    /// Gearbox input speed, rad/s.
    pub input_speed_radps: f64,
    /// Engine speed (0 when off), rad/s.
    pub engine_speed_radps: f64,
    /// Engine brake torque, N·m.
    pub engine_torque_nm: f64,
    /// Fuel power, W.
    pub fuel_w: f64,
    /// Motor shaft torque, N·m (< 0 generating).
    pub motor_torque_nm: f64,
    /// Motor electrical power, W (< 0 charging).
    pub motor_electrical_w: f64,
    /// Battery terminal power asked for (motor + accessories), W.
    pub terminal_w: f64,
    /// The battery's step (filled in by the cycle runner).
    pub battery: BatteryStep,
    /// Friction-brake power, W.
    pub friction_w: f64,
    /// Wheel power demanded but not delivered, W.
    pub deficit_w: f64,
    /// The controller's equivalence factor (0 when not applicable).
    pub equivalence_factor: f64,
}

impl HybridStep {
    /// Whether the engine runs (and burns fuel) in this step.
    pub fn engine_on(&self) -> bool {
        self.mode == Mode::Hybrid
    }
}

/// A step's demand as the controller sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// Wheel force, N.
    pub force_n: f64,
    /// Evaluation speed, m/s.
    pub speed_mps: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
}

/// One gear at one step: speeds, the torque asked at the gearbox input and
/// the machines' lines (`None` when outside their speed ranges).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearState {
    /// Gear index.
    pub gear: usize,
    /// Input speed, rad/s.
    pub speed_radps: f64,
    /// Torque asked at the gearbox input, N·m.
    pub input_torque_nm: f64,
    /// The motor at this speed (`None` above its maximum speed).
    pub motor: Option<MotorSpeedLine>,
    /// The engine at this speed (`None` outside idle..redline).
    pub engine: Option<SpeedPoint>,
}

impl Parallel {
    /// Mass of the battery pack, kg.
    pub fn battery_mass_kg(&self) -> f64 {
        self.battery.mass_kg()
    }

    /// The battery's state at `soc` for a step of `dt_s`.
    #[inline]
    pub fn pack_state(&self, soc: f64, dt_s: f64) -> PackState {
        let state = self.battery.electrical_state(soc);
        let (max_discharge_w, max_charge_w) =
            self.battery
                .window_limits_with(&state, soc, self.window.min, self.window.max, dt_s);
        PackState {
            v_oc: state.v_oc,
            r_discharge_ohm: state.r_discharge_ohm,
            r_charge_ohm: state.r_charge_ohm,
            max_discharge_w,
            max_charge_w,
        }
    }

    /// Gear `gear` for `demand`.
    #[inline]
    pub fn gear_state(&self, gear: usize, demand: &Demand) -> GearState {
        let r_w = demand.wheel_radius_m;
        let speed = self.gearbox.input_speed_radps(gear, demand.speed_mps, r_w);
        let engine_ok =
            speed >= self.engine.idle_speed_radps() && speed <= self.engine.max_speed_radps();
        GearState {
            gear,
            speed_radps: speed,
            input_torque_nm: self.gearbox.input_torque_nm(gear, demand.force_n, r_w),
            motor: (speed <= self.motor.max_speed_radps()).then(|| self.motor.speed_line(speed)),
            engine: engine_ok.then(|| self.engine.speed_point(speed)),
        }
    }

    /// The range of motor torque the motor envelope and the battery allow
    /// at this speed, N·m.
    #[inline]
    pub fn motor_torque_range(&self, line: &MotorSpeedLine, pack: &PackState) -> (f64, f64) {
        let acc = self.electrical.accessory_w;
        let hi = line
            .torque_for_power_nm(pack.max_discharge_w - acc)
            .min(line.max_torque_nm);
        let lo = line
            .torque_for_power_nm(-pack.max_charge_w - acc)
            .max(-line.max_torque_nm);
        (lo, hi)
    }

    /// The motor alone serving the gear's input torque, or `None` beyond its limits.
    #[inline]
    pub fn electric(&self, gs: &GearState, pack: &PackState) -> Option<HybridStep> {
        let line = gs.motor?;
        let (lo, hi) = self.motor_torque_range(&line, pack);
        let torque = gs.input_torque_nm;
        (torque >= lo && torque <= hi).then(|| self.point(Mode::Electric, gs, &line, 0.0, torque))
    }

    /// The engine torques for which a hybrid split in this gear is feasible.
    #[inline]
    pub fn engine_torque_range(&self, gs: &GearState, pack: &PackState) -> Option<(f64, f64)> {
        let (line, engine) = (gs.motor?, gs.engine?);
        let (motor_lo, motor_hi) = self.motor_torque_range(&line, pack);
        let lo = (gs.input_torque_nm - motor_hi).max(0.0);
        let hi = (gs.input_torque_nm - motor_lo).min(engine.max_torque_nm);
        (lo <= hi).then_some((lo, hi))
    }

    /// The hybrid split with engine torque `engine_nm` in this gear (the
    /// caller keeps it within [`Parallel::engine_torque_range`]).
    #[inline]
    pub fn hybrid(&self, gs: &GearState, engine_nm: f64) -> Option<HybridStep> {
        let (line, engine) = (gs.motor?, gs.engine?);
        let mut step = self.point(
            Mode::Hybrid,
            gs,
            &line,
            engine_nm,
            gs.input_torque_nm - engine_nm,
        );
        step.engine_speed_radps = gs.speed_radps;
        step.fuel_w = engine.fuel_power_w(engine_nm);
        Some(step)
    }

    #[inline]
    fn point(
        &self,
        mode: Mode,
        gs: &GearState,
        line: &MotorSpeedLine,
        engine_nm: f64,
        motor_nm: f64,
    ) -> HybridStep {
        let motor_w = line.electrical_power_w(motor_nm);
        HybridStep {
            mode,
            gear: gs.gear,
            input_speed_radps: gs.speed_radps,
            engine_torque_nm: engine_nm,
            motor_torque_nm: motor_nm,
            motor_electrical_w: motor_w,
            terminal_w: motor_w + self.electrical.accessory_w,
            ..HybridStep::default()
        }
    }

    /// Regenerative braking: the gear that returns the most charge, the rest
    /// to the friction brakes. `wheel_w` is the (negative) braking power.
    pub fn regen(&self, demand: &Demand, pack: &PackState, wheel_w: f64) -> HybridStep {
        let regen = Demand {
            force_n: if wheel_w < 0.0 {
                demand.force_n * self.electrical.regen_share
            } else {
                0.0
            },
            ..*demand
        };
        let mut best = self.standstill();
        best.mode = Mode::Regen;
        for gear in 0..self.gearbox.gear_count() {
            let gs = self.gear_state(gear, &regen);
            let Some(line) = gs.motor else { continue };
            let (lo, _) = self.motor_torque_range(&line, pack);
            let torque = gs.input_torque_nm.clamp(lo, 0.0);
            let step = self.point(Mode::Regen, &gs, &line, 0.0, torque);
            if step.terminal_w < best.terminal_w {
                best = step;
            }
        }
        let motor_wheel_w =
            best.motor_torque_nm * best.input_speed_radps / self.gearbox.efficiency();
        best.friction_w = (motor_wheel_w - wheel_w).max(0.0);
        best
    }

    /// At rest: engine off, accessories from the battery.
    pub fn standstill(&self) -> HybridStep {
        HybridStep {
            terminal_w: self.electrical.accessory_w,
            ..HybridStep::default()
        }
    }

    /// Full load of both machines in the gear with the most wheel power: the
    /// trace-miss fallback, its deficit measured at the wheel.
    pub fn full_assist(&self, demand: &Demand, pack: &PackState) -> HybridStep {
        let demand_w = demand.force_n * demand.speed_mps;
        let mut best = HybridStep {
            mode: Mode::Electric,
            deficit_w: demand_w,
            terminal_w: self.electrical.accessory_w,
            ..HybridStep::default()
        };
        let mut best_wheel_w = f64::NEG_INFINITY;
        for gear in 0..self.gearbox.gear_count() {
            let gs = self.gear_state(gear, demand);
            let Some(line) = gs.motor else { continue };
            let motor_nm = self.motor_torque_range(&line, pack).1.max(0.0);
            let engine_nm = gs.engine.map_or(0.0, |e| e.max_torque_nm);
            let wheel_w = (motor_nm + engine_nm) * gs.speed_radps * self.gearbox.efficiency();
            if wheel_w > best_wheel_w {
                best_wheel_w = wheel_w;
                let mode = if engine_nm > 0.0 {
                    Mode::Hybrid
                } else {
                    Mode::Electric
                };
                best = self.point(mode, &gs, &line, engine_nm, motor_nm);
                if let Some(engine) = gs.engine {
                    best.engine_speed_radps = gs.speed_radps;
                    best.fuel_w = engine.fuel_power_w(engine_nm);
                }
                best.deficit_w = (demand_w - wheel_w).max(0.0);
            }
        }
        best
    }
}

impl Traction for Parallel {
    /// Both machines at full load in the best gear (engine slipping at
    /// ω_launch in first gear below it; motor within the battery's discharge
    /// limit at the top of the window).
    fn max_tractive_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        let battery_w =
            self.battery.max_discharge_power_w(self.window.max) - self.electrical.accessory_w;
        self.full_load_force_n(speed_mps, r_w, battery_w)
    }

    /// The engine's full load plus what the usable window supplies over `duration_s`.
    fn sustained_tractive_force_n(&self, speed_mps: f64, r_w: f64, duration_s: f64) -> f64 {
        let battery_w = self.window.sustained_power_w(&self.battery, duration_s);
        self.full_load_force_n(speed_mps, r_w, battery_w - self.electrical.accessory_w)
    }

    fn speed_limit_mps(&self, r_w: f64) -> f64 {
        let top = self.gearbox.gear_count() - 1;
        let limit = self.motor.max_speed_radps();
        limit * r_w / self.gearbox.ratio(top)
    }
}

impl Parallel {
    fn full_load_force_n(&self, speed_mps: f64, r_w: f64, motor_electrical_w: f64) -> f64 {
        (0..self.gearbox.gear_count())
            .map(|gear| {
                let lock = self.gearbox.input_speed_radps(gear, speed_mps, r_w);
                if lock > self.motor.max_speed_radps() {
                    return 0.0;
                }
                let line = self.motor.speed_line(lock);
                let motor_nm = if lock > 0.0 && motor_electrical_w > 0.0 {
                    line.max_torque_nm
                        .min(line.torque_for_power_nm(motor_electrical_w))
                } else {
                    line.max_torque_nm * f64::from(motor_electrical_w > 0.0)
                };
                let engine_speed = if gear == 0 {
                    lock.max(self.launch_speed_radps)
                } else {
                    lock
                };
                let engine_nm = self.engine.max_torque_nm(engine_speed);
                self.gearbox
                    .wheel_force_n(gear, motor_nm.max(0.0) + engine_nm, r_w)
            })
            .fold(0.0, f64::max)
    }
}

/// The charge-sustaining controller of a [`Parallel`], as configured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CsController {
    /// ECMS.
    Ecms(Ecms),
    /// Thermostat.
    Thermostat(Thermostat),
}

impl Controller for CsController {
    #[inline]
    fn propulsion(
        &mut self,
        pt: &Parallel,
        demand: &Demand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep> {
        match self {
            CsController::Ecms(c) => c.propulsion(pt, demand, pack, soc),
            CsController::Thermostat(c) => c.propulsion(pt, demand, pack, soc),
        }
    }
}

impl Parallel {
    /// The configured charge-sustaining controller with base equivalence
    /// factor `factor` (ECMS's s₀; the thermostat's gear-choice factor).
    pub fn cs_controller(&self, factor: f64, minimiser: Minimiser) -> CsController {
        let target = self.hybrid.cs_soc_target;
        match self.control.strategy {
            Strategy::Ecms => CsController::Ecms(Ecms {
                base_factor: factor,
                soc_gain: self.control.soc_gain,
                soc_target: target,
                minimiser,
            }),
            Strategy::Thermostat => CsController::Thermostat(Thermostat {
                soc_target: target,
                band: self.control.thermostat_band,
                charge_w: self.control.thermostat_charge_w,
                equivalence_factor: factor,
                engine_on: false,
            }),
        }
    }

    /// The charge-depleting controller.
    pub fn cd_controller(&self) -> ChargeDepleting {
        ChargeDepleting
    }
}
