//! Parallel P2 plug-in hybrid (docs/model.md §14): engine – clutch – motor –
//! stepped gearbox – final drive, electrical accessory load on the battery.
//!
//! Modes per step: electric (clutch open, engine off, no fuel), hybrid (clutch
//! closed, engine at the gearbox input speed ≥ idle, torque split between
//! engine and motor), regenerative braking (clutch open) and standstill
//! (engine off). How propulsion steps are served is the energy management's
//! choice ([`crate::powertrain::control`]): this module offers it the gears
//! and the feasible splits
//! ([`SplitOffer`](crate::powertrain::control::SplitOffer)), serves braking
//! and standstill, and falls back to full load of both machines when no
//! split can meet the demand (a trace miss, its deficit measured at the
//! wheel).
//!
//! At a fixed input speed both Willans models are affine in torque (the
//! motor with a kink at zero torque), and the battery's chemical power is a
//! convex function of its terminal power, which is what makes a few
//! candidates per gear enough for ECMS.

mod offer;

use offer::CycleGears;
pub use offer::GearState;
pub(crate) use offer::StepOffer;

use super::control::{
    ChargeDepleting, ControlSettings, Controller, CsController, HybridStep, Minimiser, Strategy,
};
use super::conventional::default_launch_speed_radps;
use super::{
    run_steps, wot_battery_w, AtFullLoad, Control, CsKnob, CycleTotals, ElectricalSettings,
    HybridSetup, Machine, Mode, Pass, PassRunner, PassesVisitor, Powertrain, PowertrainMasses,
    StepLosses, StepOutcome, StepRecord, StepServer, Storage, TraceColumns, Traction,
    TractionVisitor, WheelDemand, WithinPower,
};
use crate::components::battery::{Battery, BatteryModel, PackState, SocWindow};
use crate::components::engine::{Engine, EngineAtSpeed, EngineModel, EngineVisitor};
use crate::components::motor::{full_load_torque_nm, Motor, MotorModel, MotorVisitor};
use crate::components::transmission::{Gearbox, Transmission};
use crate::components::{CycleForces, EngineMap, MotorMap};
use crate::kinematics::{Step, StepKind};
use crate::table::SegmentCursor;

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

/// Engine, clutch, motor at the gearbox input, gearbox, battery; generic
/// over the engine `E`, motor `M`, battery `B` and transmission `T` models.
#[derive(Debug, Clone, PartialEq)]
pub struct Parallel<E = EngineModel, M = MotorModel, B = BatteryModel, T = Gearbox> {
    /// The engine.
    pub engine: E,
    /// The motor at the gearbox input.
    pub motor: M,
    /// The stepped gearbox (overall ratios incl. final drive).
    pub gearbox: T,
    /// The pack.
    pub battery: B,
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

impl<E: Engine, M, B, T> Parallel<E, M, B, T> {
    /// `engine` and `motor` at the input of `gearbox`, fed by `battery`
    /// within `window`, the engine launching at its peak-torque speed in
    /// full-load runs ([`default_launch_speed_radps`]).
    #[allow(clippy::too_many_arguments)] // one argument per part; none has a default
    pub fn new(
        engine: E,
        motor: M,
        gearbox: T,
        battery: B,
        window: SocWindow,
        electrical: ElectricalSettings,
        hybrid: HybridSettings,
        control: ControlSettings,
    ) -> Self {
        Parallel {
            launch_speed_radps: default_launch_speed_radps(&engine),
            engine,
            motor,
            gearbox,
            battery,
            window,
            electrical,
            hybrid,
            control,
        }
    }

    /// The same powertrain with the engine launching at
    /// `launch_speed_radps`, rad/s.
    pub fn with_launch_speed_radps(self, launch_speed_radps: f64) -> Self {
        Parallel {
            launch_speed_radps,
            ..self
        }
    }
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission> Parallel<E, M, B, T> {
    /// Regenerative braking: the gear of `offer` that returns the most
    /// charge, the rest to the friction brakes — the step's shared
    /// regeneration where the battery cannot change it.
    fn regen(
        &self,
        offer: &StepOffer<'_, '_, E, M, B, T>,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> HybridStep {
        if let Some(shared) = offer.shared_regen(demand.force_n, pack) {
            return shared;
        }
        let wheel_w = demand.power_w();
        let regen = WheelDemand {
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
            let Some(gs) = offer.config(gear, &regen, pack) else {
                continue;
            };
            let torque = gs.input_torque_nm.max(gs.motor_range_nm.0).min(0.0);
            let step = self.point(Mode::Regen, &gs, 0.0, torque);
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
    fn standstill(&self) -> HybridStep {
        HybridStep {
            terminal_w: self.electrical.accessory_w,
            ..HybridStep::default()
        }
    }

    /// Full load of both machines in the gear of `offer` with the most wheel
    /// power: the trace-miss fallback, its deficit measured at the wheel.
    fn full_assist(
        &self,
        offer: &StepOffer<'_, '_, E, M, B, T>,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> HybridStep {
        let demand_w = demand.power_w();
        let mut best = HybridStep {
            mode: Mode::Electric,
            deficit_w: demand_w,
            terminal_w: self.electrical.accessory_w,
            ..HybridStep::default()
        };
        let mut best_wheel_w = f64::NEG_INFINITY;
        for gear in 0..self.gearbox.gear_count() {
            let Some(gs) = offer.config(gear, demand, pack) else {
                continue;
            };
            let motor_nm = gs.motor_range_nm.1.max(0.0);
            let engine_nm = gs.engine.map_or(0.0, |e| e.max_torque_nm());
            let wheel_w = (motor_nm + engine_nm) * gs.speed_radps * self.gearbox.efficiency();
            if wheel_w > best_wheel_w {
                best_wheel_w = wheel_w;
                let mode = if engine_nm > 0.0 {
                    Mode::Hybrid
                } else {
                    Mode::Electric
                };
                best = self.point(mode, &gs, engine_nm, motor_nm);
                if let Some(engine) = gs.engine {
                    best.engine_speed_radps = gs.speed_radps;
                    best.fuel_w = engine.fuel_power_w(engine_nm);
                }
                best.deficit_w = (demand_w - wheel_w).max(0.0);
            }
        }
        best
    }

    /// The configured charge-sustaining controller with base equivalence
    /// factor `factor` (ECMS's s₀; the thermostat's gear-choice factor).
    pub(crate) fn cs_controller(&self, factor: f64, minimiser: Minimiser) -> CsController {
        CsController::new(&self.control, self.hybrid.cs_soc_target, factor, minimiser)
    }

    fn full_load_force_n(
        &self,
        speed_mps: f64,
        r_w: f64,
        motor_electrical_w: f64,
        covered: bool,
    ) -> f64 {
        (0..self.gearbox.gear_count())
            .map(|gear| self.gear_force_n(gear, speed_mps, r_w, motor_electrical_w, covered))
            .fold(0.0, f64::max)
    }

    /// Both machines at full load in `gear`, the motor within
    /// `motor_electrical_w` (`covered`: which covers its envelope), N.
    fn gear_force_n(
        &self,
        gear: usize,
        speed_mps: f64,
        r_w: f64,
        motor_electrical_w: f64,
        covered: bool,
    ) -> f64 {
        let lock = self.gearbox.input_speed_radps(gear, speed_mps, r_w);
        if lock > self.motor.max_speed_radps() {
            return 0.0;
        }
        let motor_nm = full_load_torque_nm(&self.motor, lock, motor_electrical_w, covered);
        let engine_speed = if gear == 0 {
            lock.max(self.launch_speed_radps)
        } else {
            lock
        };
        let engine_nm = self.engine.max_torque_nm(engine_speed);
        self.gearbox.wheel_force_n(gear, motor_nm + engine_nm, r_w)
    }
}

/// One pass of a [`Parallel`] with its controller.
struct Server<'a, 'g, E: Engine, M: Motor, B, T, C> {
    pt: &'a Parallel<E, M, B, T>,
    controller: C,
    /// The cycle's gears, when its passes share them ([`CycleGears`]).
    gears: Option<&'g CycleGears<'a, E, M>>,
    /// Index of the step served next.
    next_step: usize,
    /// The SOC's cell in the battery's tables at the last step.
    soc_cell: SegmentCursor,
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission, C: Controller> StepServer
    for Server<'_, '_, E, M, B, T, C>
{
    /// Serves one step from `soc` with the pass's controller for
    /// propulsion, the gears shared when the pass has them.
    #[inline]
    fn serve(
        &mut self,
        step: &Step,
        kind: StepKind,
        demand: &WheelDemand,
        soc: f64,
    ) -> StepOutcome {
        let offer = match self.gears {
            Some(cycle) => StepOffer::shared(self.pt, cycle, self.next_step),
            None => StepOffer::new(self.pt, None),
        };
        self.next_step += 1;
        let pt = self.pt;
        let pack = pt
            .battery
            .pack_state_from(soc, pt.window, step.dt_s, &mut self.soc_cell);
        let (served, full_load) = match kind {
            StepKind::Standstill => (pt.standstill(), false),
            StepKind::Braking => (pt.regen(&offer, demand, &pack), false),
            StepKind::Propulsion => match self.controller.propulsion(&offer, demand, &pack, soc) {
                Some(step) => (step, false),
                None => (pt.full_assist(&offer, demand, &pack), true),
            },
        };
        let battery = pt
            .battery
            .step_with(&pack.electrical, soc, served.terminal_w, step.dt_s);
        let wheel_w = match kind {
            StepKind::Standstill => 0.0,
            _ => demand.power_w() - served.deficit_w,
        };
        let input_w = (served.engine_torque_nm + served.motor_torque_nm) * served.input_speed_radps;
        StepOutcome {
            mode: served.mode,
            gear: (served.mode != Mode::Standstill).then_some(served.gear),
            engine_speed_radps: served.engine_speed_radps,
            engine_torque_nm: served.engine_torque_nm,
            fuel_w: served.fuel_w,
            engine_shaft_w: served.engine_torque_nm * served.engine_speed_radps,
            engine_on: served.engine_on(),
            motor_speed_radps: served.input_speed_radps,
            motor_torque_nm: served.motor_torque_nm,
            motor_electrical_w: served.motor_electrical_w,
            battery,
            battery_limited: battery.limited,
            battery_share: 1.0,
            wheel_w,
            deficit_w: served.deficit_w,
            over_speed: false,
            full_load,
            losses: StepLosses {
                driveline_w: input_w - (wheel_w + served.friction_w),
                slip_w: 0.0,
                friction_w: served.friction_w,
                motor_w: served.motor_electrical_w
                    - served.motor_torque_nm * served.input_speed_radps,
                accessory_w: pt.electrical.accessory_w,
            },
            equivalence_factor: served.equivalence_factor,
        }
    }
}

/// Work done with a [`Parallel`]'s engine and motor as their concrete
/// models: [`EngineFirst`] takes the engine's, then [`MotorThen`] the
/// motor's, and the work runs with both.
trait WithModels<B, T> {
    /// What the work gives.
    type Output;

    /// Does the work with `pt`, whose engine and motor are concrete.
    fn run<X: Engine, Y: Motor>(self, pt: &Parallel<&X, &Y, &B, &T>) -> Self::Output
    where
        B: Battery,
        T: Transmission;
}

/// The engine's visit for a [`WithModels`] job.
struct EngineFirst<'a, E, M, B, T, J> {
    pt: &'a Parallel<E, M, B, T>,
    job: J,
}

/// The motor's visit for a [`WithModels`] job, with the concrete engine.
struct MotorThen<'a, X, E, M, B, T, J> {
    engine: &'a X,
    pt: &'a Parallel<E, M, B, T>,
    job: J,
}

impl<E, M: Motor, B: Battery, T: Transmission, J: WithModels<B, T>> EngineVisitor
    for EngineFirst<'_, E, M, B, T, J>
{
    type Output = J::Output;

    fn visit<X: Engine>(self, engine: &X) -> J::Output {
        let (pt, job) = (self.pt, self.job);
        pt.motor.visit(MotorThen { engine, pt, job })
    }
}

impl<X: Engine, E, M, B: Battery, T: Transmission, J: WithModels<B, T>> MotorVisitor
    for MotorThen<'_, X, E, M, B, T, J>
{
    type Output = J::Output;

    fn visit<Y: Motor>(self, motor: &Y) -> J::Output {
        let pt = self.pt;
        let concrete = Parallel {
            engine: self.engine,
            motor,
            gearbox: &pt.gearbox,
            battery: &pt.battery,
            window: pt.window,
            electrical: pt.electrical,
            launch_speed_radps: pt.launch_speed_radps,
            hybrid: pt.hybrid,
            control: pt.control,
        };
        self.job.run(&concrete)
    }
}

/// One pass over `forces`, its gears computed step by step.
struct OnePass<'a, O> {
    forces: &'a CycleForces,
    pass: &'a Pass,
    observe: O,
}

impl<B, T, O: FnMut(&StepRecord<'_>)> WithModels<B, T> for OnePass<'_, O> {
    type Output = CycleTotals;

    fn run<X: Engine, Y: Motor>(self, pt: &Parallel<&X, &Y, &B, &T>) -> CycleTotals
    where
        B: Battery,
        T: Transmission,
    {
        pt.serve_pass(self.forces, self.pass, None, self.observe)
    }
}

/// Passes over `forces` for `visitor`, sharing the cycle's gears.
struct SharedPasses<'a, V> {
    forces: &'a CycleForces,
    visitor: V,
}

impl<B, T, V: PassesVisitor> WithModels<B, T> for SharedPasses<'_, V> {
    type Output = V::Output;

    fn run<X: Engine, Y: Motor>(self, pt: &Parallel<&X, &Y, &B, &T>) -> V::Output
    where
        B: Battery,
        T: Transmission,
    {
        self.visitor.visit(&mut SharedGears {
            pt,
            forces: self.forces,
            gears: None,
        })
    }
}

/// Runs passes over one cycle with its [`CycleGears`], computed for the
/// first pass and again only for a pass at another mass or on other wheels.
struct SharedGears<'a, E: Engine, M: Motor, B, T> {
    pt: &'a Parallel<E, M, B, T>,
    forces: &'a CycleForces,
    /// The mass (kg) and wheel radius (m) the gears were computed for, and
    /// the gears.
    gears: Option<((f64, f64), CycleGears<'a, E, M>)>,
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission> PassRunner for SharedGears<'_, E, M, B, T> {
    fn run<O: FnMut(&StepRecord<'_>)>(&mut self, pass: &Pass, observe: O) -> CycleTotals {
        let pt = self.pt;
        let key = (pass.mass_kg, pass.wheel_radius_m);
        if self
            .gears
            .as_ref()
            .is_none_or(|(computed, _)| *computed != key)
        {
            self.gears = Some((key, pt.cycle_gears(self.forces, key.0, key.1)));
        }
        let gears = self.gears.as_ref().map(|(_, gears)| gears);
        pt.serve_pass(self.forces, pass, gears, observe)
    }
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission> Parallel<E, M, B, T> {
    /// Runs a pass with these (concrete) component models, the gears of
    /// the cycle's steps from `gears` when given ([`CycleGears`]).
    fn serve_pass<'a, O: FnMut(&StepRecord<'_>)>(
        &'a self,
        forces: &CycleForces,
        pass: &Pass,
        gears: Option<&CycleGears<'a, E, M>>,
        observe: O,
    ) -> CycleTotals {
        match pass.control {
            Control::ChargeDepleting => {
                self.serve_with(ChargeDepleting, forces, pass, gears, observe)
            }
            Control::ChargeSustaining { factor, minimiser } => {
                let controller = self.cs_controller(factor, minimiser);
                self.serve_with(controller, forces, pass, gears, observe)
            }
            Control::Default => {
                let factor = self.control.equivalence_factor;
                let controller = self.cs_controller(factor, Minimiser::FewCandidates);
                self.serve_with(controller, forces, pass, gears, observe)
            }
        }
    }

    /// [`Parallel::serve_pass`] with `controller` for propulsion.
    fn serve_with<'a, O: FnMut(&StepRecord<'_>)>(
        &'a self,
        controller: impl Controller,
        forces: &CycleForces,
        pass: &Pass,
        gears: Option<&CycleGears<'a, E, M>>,
        observe: O,
    ) -> CycleTotals {
        let mut server = Server {
            pt: self,
            controller,
            gears,
            next_step: pass.first_step,
            soc_cell: SegmentCursor::default(),
        };
        run_steps(&mut server, forces, pass, self.hybrid.start_fuel_j, observe)
    }
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission> Powertrain for Parallel<E, M, B, T> {
    fn run_pass<O: FnMut(&StepRecord<'_>)>(
        &self,
        forces: &CycleForces,
        pass: &Pass,
        observe: O,
    ) -> CycleTotals {
        let job = OnePass {
            forces,
            pass,
            observe,
        };
        self.engine.visit(EngineFirst { pt: self, job })
    }

    fn visit_passes<V: PassesVisitor>(&self, forces: &CycleForces, visitor: V) -> V::Output {
        let job = SharedPasses { forces, visitor };
        self.engine.visit(EngineFirst { pt: self, job })
    }

    fn masses(&self) -> PowertrainMasses {
        PowertrainMasses {
            engine_kg: Some(self.engine.mass_kg()),
            transmission_kg: Some(self.gearbox.mass_kg()),
            motor_kg: Some(self.motor.mass_kg()),
            battery_kg: Some(self.battery.mass_kg()),
            fuel_tank: true,
        }
    }

    fn gear_count(&self) -> usize {
        self.gearbox.gear_count()
    }

    fn has_engine(&self) -> bool {
        true
    }

    fn storage(&self) -> Option<Storage> {
        Some(Storage {
            window: self.window,
            charger_efficiency: self.electrical.charger_efficiency,
            nominal_energy_j: self.battery.nominal_energy_j(),
        })
    }

    fn battery(&self) -> Option<&dyn Battery> {
        Some(&self.battery)
    }

    /// ECMS balances by s₀: once the SOC feedback has settled, one unit
    /// more of s₀ holds the SOC 1/gain higher, i.e. retains E_pack/gain;
    /// over the study's cycles a run gets about two thirds of the way there.
    /// The thermostat balances by the start below the target: one unit of
    /// SOC lower leaves E_pack less to deplete.
    fn hybrid(&self) -> Option<HybridSetup> {
        let s0 = self.control.equivalence_factor;
        let pack_j = self.battery.nominal_energy_j();
        let (knob, knob_step, knob_chemical_j) = match self.control.strategy {
            Strategy::Ecms => (
                CsKnob::EquivalenceFactor,
                0.25 * s0,
                pack_j / (1.5 * self.control.soc_gain),
            ),
            Strategy::Thermostat => (
                CsKnob::StartBelowTarget,
                self.control.thermostat_band.max(0.01),
                pack_j,
            ),
        };
        Some(HybridSetup {
            plug_in: self.hybrid.plug_in,
            cs_soc_target: self.hybrid.cs_soc_target,
            knob,
            base_factor: s0,
            knob_step,
            knob_chemical_j,
        })
    }

    fn machines(&self) -> Vec<Machine<'_>> {
        vec![
            Machine {
                role: "engine",
                map: Box::new(EngineMap(&self.engine)),
            },
            Machine {
                role: "motor",
                map: Box::new(MotorMap(&self.motor)),
            },
        ]
    }

    fn trace_columns(&self) -> TraceColumns {
        TraceColumns {
            engine: true,
            slip: false,
            motor: true,
            battery: true,
            hybrid: true,
        }
    }
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission> Traction for Parallel<E, M, B, T> {
    /// Both machines at full load in the best gear (engine slipping at
    /// ω_launch in first gear below it; motor within the battery's discharge
    /// limit at the top of the window).
    fn max_tractive_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        self.full_load_force_n(
            speed_mps,
            r_w,
            wot_battery_w(&self.battery, self.window, self.electrical.accessory_w),
            false,
        )
    }

    /// The engine's full load plus what the usable window supplies over `duration_s`.
    fn sustained_tractive_force_n(&self, speed_mps: f64, r_w: f64, duration_s: f64) -> f64 {
        let battery_w = self.window.sustained_power_w(&self.battery, duration_s);
        self.full_load_force_n(
            speed_mps,
            r_w,
            battery_w - self.electrical.accessory_w,
            false,
        )
    }

    fn speed_limit_mps(&self, r_w: f64) -> f64 {
        let top = self.gearbox.gear_count() - 1;
        let limit = self.motor.max_speed_radps();
        limit * r_w / self.gearbox.ratio(top)
    }

    fn max_tractive_force_in_gear_n(&self, gear: usize, speed_mps: f64, r_w: f64) -> Option<f64> {
        let battery_w = wot_battery_w(&self.battery, self.window, self.electrical.accessory_w);
        self.force_in_gear_within_n(gear, speed_mps, r_w, battery_w, false)
    }

    fn visit_full_load<V: TractionVisitor>(&self, visitor: V) -> V::Output {
        let accessory_w = self.electrical.accessory_w;
        visitor.visit(&AtFullLoad::new(
            self,
            &self.motor,
            &self.battery,
            self.window,
            accessory_w,
        ))
    }
}

/// Both machines at full load, the motor within the battery power.
impl<E: Engine, M: Motor, B: Battery, T: Transmission> WithinPower for Parallel<E, M, B, T> {
    fn force_within_n(&self, speed_mps: f64, r_w: f64, battery_w: f64, covered: bool) -> f64 {
        self.full_load_force_n(speed_mps, r_w, battery_w, covered)
    }

    fn force_in_gear_within_n(
        &self,
        gear: usize,
        speed_mps: f64,
        r_w: f64,
        battery_w: f64,
        covered: bool,
    ) -> Option<f64> {
        (gear < self.gearbox.gear_count())
            .then(|| self.gear_force_n(gear, speed_mps, r_w, battery_w, covered))
    }
}
