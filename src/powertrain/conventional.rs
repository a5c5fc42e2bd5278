//! Conventional powertrain over a cycle (docs/model.md §6, §7): engine, clutch,
//! stepped gearbox, mechanical accessory load.
//!
//! * Propulsion: engine torque T_in + P_acc/ω_e in the gear the shift
//!   strategy picks; first gear may slip at launch (clutch rule of §6); a step
//!   no gear can serve is a trace miss at full load in the gear with the most
//!   full-load wheel power, its deficit measured at the wheel.
//! * Braking with v̄ > 0: friction brakes; with fuel cut-off the accessory load
//!   is taken from the braking power reaching the engine, |P|·η_dr, and any
//!   remainder is supplied by the fuelled engine in the strategy's gear.
//! * Standstill: idle fuel with accessories (when `idle_fuel`).
//!
//! With `idle_fuel = false` (the report's assumption) every non-propulsion
//! step costs nothing. Nothing here allocates or builds errors per step.

use super::{
    run_steps, CycleTotals, EnvelopeParts, FullLoadEnvelope, Machine, Mode, Pass, Powertrain,
    PowertrainMasses, StepLosses, StepOutcome, StepRecord, StepServer, Storage, TraceColumns,
    Traction, TractionVisitor, WheelDemand,
};
use crate::components::engine::{Engine, EngineAtSpeed, EngineModel, EngineVisitor};
use crate::components::transmission::{Gearbox, Shift, Transmission};
use crate::components::{CycleForces, EngineMap};
use crate::kinematics::{Step, StepKind};

/// Relative width of the bracket the launch speed is found to.
const LAUNCH_WIDTH: f64 = 4.0 * f64::EPSILON;
/// Steps of the launch-speed search between bisections.
const BISECT_EVERY: usize = 4;
/// Most steps of the launch-speed search: enough bisections alone to take
/// any bracket to [`LAUNCH_WIDTH`].
const LAUNCH_STEPS: usize = 64 * BISECT_EVERY;

/// Control settings of a conventional car (`[simulation]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConventionalControl {
    /// Gear-choice strategy.
    pub shift: Shift,
    /// Fuel the engine at standstill (and for accessories while braking).
    pub idle_fuel: bool,
    /// Cut fuel while braking, taking accessories from the braking power.
    pub fuel_cutoff: bool,
    /// Drivability floor in gears above first, rad/s.
    pub min_in_gear_radps: f64,
}

/// Engine + gearbox + accessory load, generic over the engine model `E` and
/// the transmission `T`.
#[derive(Debug, Clone, PartialEq)]
pub struct Conventional<E = EngineModel, T = Gearbox> {
    /// The engine.
    pub engine: E,
    /// The stepped gearbox (overall ratios include the final drive).
    pub gearbox: T,
    /// Mechanical accessory load, W.
    pub accessory_w: f64,
    /// Clutch launch speed ω_launch, rad/s.
    pub launch_speed_radps: f64,
    /// Control settings.
    pub control: ConventionalControl,
}

/// How the engine serves one step (converted to a [`StepOutcome`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct EngineStep {
    /// Gear index (0 = first), for steps with the engine coupled.
    pub gear: usize,
    /// Engine speed, rad/s (0 when off or unfuelled).
    pub speed_radps: f64,
    /// Engine brake torque incl. accessories, N·m.
    pub torque_nm: f64,
    /// Fuel power, W.
    pub fuel_w: f64,
    /// Torque delivered through the clutch to the gearbox, N·m.
    pub clutch_torque_nm: f64,
    /// Clutch slip loss, W.
    pub slip_w: f64,
    /// Wheel power demanded but not delivered (trace miss), W.
    pub deficit_w: f64,
    /// Accessory power the engine supplied while fuelled, W.
    pub accessory_w: f64,
    /// Served at full load because no gear could deliver the demand.
    pub full_load: bool,
}

impl EngineStep {
    /// Fuelled shaft power incl. accessories and slip, W.
    fn shaft_w(&self) -> f64 {
        if self.fuel_w > 0.0 {
            self.torque_nm * self.speed_radps
        } else {
            0.0
        }
    }
}

/// The clutch launch speed ω_launch of an engine unless one is given: its
/// peak-torque speed, rad/s (docs/model.md §5, §6).
pub fn default_launch_speed_radps(engine: &impl Engine) -> f64 {
    engine.peak_torque().speed_radps
}

impl<E: Engine, T> Conventional<E, T> {
    /// `engine` through `gearbox` driving a mechanical accessory load of
    /// `accessory_w` (W), launching at the engine's peak-torque speed
    /// ([`default_launch_speed_radps`]).
    pub fn new(engine: E, gearbox: T, accessory_w: f64, control: ConventionalControl) -> Self {
        Conventional {
            launch_speed_radps: default_launch_speed_radps(&engine),
            engine,
            gearbox,
            accessory_w,
            control,
        }
    }

    /// The same powertrain launching at `launch_speed_radps`, rad/s.
    pub fn with_launch_speed_radps(self, launch_speed_radps: f64) -> Self {
        Conventional {
            launch_speed_radps,
            ..self
        }
    }
}

impl<E: Engine, T: Transmission> Conventional<E, T> {
    /// The lowest engine speed of a locked gear above first, rad/s: idle,
    /// or the drivability floor with `floor`.
    fn locked_floor_radps(&self, floor: bool) -> f64 {
        let idle = self.engine.idle_speed_radps();
        if floor {
            idle.max(self.control.min_in_gear_radps)
        } else {
            idle
        }
    }

    /// Engine speed and point at which first gear delivers clutch torque
    /// `clutch_nm` plus `accessory_w` at lock-up speed `lock_radps`: the
    /// lowest speed in [max(ω_idle, ω_lock), max(ω_launch, ω_lock)] with
    /// enough torque, to [`LAUNCH_WIDTH`] of it.
    ///
    /// Regula falsi with the Illinois halving on the bracket [a, b], a short
    /// of torque and b not, with a bisection every [`BISECT_EVERY`] steps:
    /// about ten model evaluations where bisection took sixty, one waiting
    /// on the last.
    fn launch_point(
        &self,
        clutch_nm: f64,
        accessory_w: f64,
        lock_radps: f64,
    ) -> Option<E::AtSpeed<'_>> {
        let lo = self.engine.idle_speed_radps().max(lock_radps);
        let hi = self.launch_speed_radps.max(lock_radps);
        if lo > self.engine.max_speed_radps() {
            return None;
        }
        let surplus = |p: &E::AtSpeed<'_>| torque_surplus_nm(p, clutch_nm, accessory_w);
        let low_point = self.engine.at_speed(lo);
        if surplus(&low_point) >= 0.0 {
            return Some(low_point);
        }
        let high_point = self.engine.at_speed(hi);
        if hi <= lo || surplus(&high_point) < 0.0 {
            return None;
        }
        let (mut a, mut surplus_a) = (lo, surplus(&low_point));
        let (mut b, mut surplus_b, mut point_b) = (hi, surplus(&high_point), high_point);
        let mut enough_last = None;
        for step in 0..LAUNCH_STEPS {
            if b - a <= LAUNCH_WIDTH * b {
                break;
            }
            let falsi = b - surplus_b * (b - a) / (surplus_b - surplus_a);
            let x = if step % BISECT_EVERY == BISECT_EVERY - 1 || !(falsi > a && falsi < b) {
                0.5 * (a + b)
            } else {
                falsi
            };
            let point = self.engine.at_speed(x);
            let surplus_x = surplus(&point);
            let enough = surplus_x >= 0.0;
            if enough {
                (b, surplus_b, point_b) = (x, surplus_x, point);
            } else {
                (a, surplus_a) = (x, surplus_x);
            }
            // The same end replaced twice: the other end's weight halves.
            if enough_last == Some(enough) {
                if enough {
                    surplus_a *= 0.5;
                } else {
                    surplus_b *= 0.5;
                }
            }
            enough_last = Some(enough);
        }
        Some(point_b)
    }

    /// The cheapest way to serve wheel force `force_n` (≥ 0) plus accessory
    /// power `accessory_w` among `gears` (ties: the lower gear), or `None` when
    /// no gear can deliver it.
    ///
    /// The gears are priced from the highest down (speeds upwards), and a
    /// gear that [`Engine::fuel_exceeds`] the best fuel so far is not
    /// evaluated: it could not be chosen. Where the engine's fuel is
    /// [quasi-convex in speed](Engine::fuel_quasiconvex_in_speed), no lower
    /// gear could be either, first gear slipping included, and the pricing
    /// stops there.
    ///
    /// Inlined: returned through memory, the step's fields were stored one
    /// by one and loaded in pairs, and the loads waited on a failed store
    /// forward (about a sixth of a design point's time).
    #[inline(always)]
    fn drive(
        &self,
        gears: std::ops::Range<usize>,
        force_n: f64,
        accessory_w: f64,
        speed_mps: f64,
        r_w: f64,
        floor: bool,
    ) -> Option<EngineStep> {
        let mut best: Option<EngineStep> = None;
        let locked = gears.start.max(1)..gears.end;
        let scales = GearScales::new(
            force_n,
            accessory_w,
            speed_mps,
            r_w,
            self.gearbox.efficiency(),
        );
        let min_radps = self.locked_floor_radps(floor);
        let max_radps = self.engine.max_speed_radps();
        let stop_at_dearer = self.engine.fuel_quasiconvex_in_speed();
        let mut stopped = false;
        for gear in locked.rev() {
            let lock = self.gearbox.ratio(gear) * scales.wheel_speed_radps;
            if !(lock >= min_radps && lock <= max_radps) {
                continue;
            }
            let inverse_ratio = self.gearbox.inverse_ratio(gear);
            let clutch_nm = scales.clutch_nm_per_ratio * inverse_ratio;
            let accessory_nm = scales.accessory_nm_per_ratio * inverse_ratio;
            let brake_w = (clutch_nm + accessory_nm) * lock;
            if best.is_some_and(|b| self.engine.fuel_exceeds(lock, brake_w, b.fuel_w)) {
                if stop_at_dearer {
                    stopped = true;
                    break;
                }
                continue;
            }
            let point = self.engine.at_speed(lock);
            if point.max_torque_nm() - clutch_nm - accessory_nm < 0.0 {
                continue;
            }
            let torque_nm = clutch_nm + accessory_nm;
            keep_cheaper(
                &mut best,
                EngineStep {
                    gear,
                    speed_radps: lock,
                    torque_nm,
                    fuel_w: point.fuel_power_w(torque_nm),
                    clutch_torque_nm: clutch_nm,
                    accessory_w,
                    ..EngineStep::default()
                },
            );
        }
        // First gear turns the engine faster still, at a brake power no
        // lower (it slips): past a stop it cannot be cheaper either.
        if gears.start == 0 && !stopped {
            if let Some(step) = self.launch_gear_step(force_n, accessory_w, speed_mps, r_w) {
                keep_cheaper(&mut best, step);
            }
        }
        best
    }

    /// First gear serving wheel force `force_n` plus `accessory_w` at
    /// `speed_mps`, slipping at launch (or `None` when it cannot).
    fn launch_gear_step(
        &self,
        force_n: f64,
        accessory_w: f64,
        speed_mps: f64,
        r_w: f64,
    ) -> Option<EngineStep> {
        let lock = self.gearbox.input_speed_radps(0, speed_mps, r_w);
        let clutch_nm = self.gearbox.input_torque_nm(0, force_n, r_w);
        let point = self.launch_point(clutch_nm, accessory_w, lock)?;
        if torque_surplus_nm(&point, clutch_nm, accessory_w) < 0.0 {
            return None;
        }
        let torque_nm = clutch_nm + accessory_w / point.speed_radps();
        Some(EngineStep {
            gear: 0,
            speed_radps: point.speed_radps(),
            torque_nm,
            fuel_w: point.fuel_power_w(torque_nm),
            clutch_torque_nm: clutch_nm,
            slip_w: clutch_nm * (point.speed_radps() - lock),
            accessory_w,
            ..EngineStep::default()
        })
    }

    /// The engine at full load in `gear` at road speed `speed_mps` (first
    /// gear slipping at ω_launch below it), or `None` outside idle..redline.
    #[inline]
    fn full_load(&self, gear: usize, speed_mps: f64, r_w: f64) -> Option<FullLoad<E::AtSpeed<'_>>> {
        let lock = self.gearbox.input_speed_radps(gear, speed_mps, r_w);
        let speed = if gear == 0 {
            lock.max(self.launch_speed_radps)
        } else {
            lock
        };
        // Outside idle..redline the engine has no full-load torque: skip the
        // model (exactly what evaluating it would give).
        if !(speed >= self.engine.idle_speed_radps() && speed <= self.engine.max_speed_radps()) {
            return None;
        }
        let point = self.engine.at_speed(speed);
        (point.max_torque_nm() > 0.0).then(|| FullLoad {
            lock,
            point,
            clutch_nm: point.max_torque_nm() - self.accessory_w / speed,
        })
    }

    /// Full-load tractive force in `gear` at road speed `speed_mps`, N: the
    /// engine's full-load torque after the accessory load through the
    /// gearbox (first gear slipping at ω_launch below it), 0 outside
    /// idle..redline.
    #[inline(always)]
    fn full_load_force_n(&self, gear: usize, speed_mps: f64, r_w: f64) -> f64 {
        let lock = self.gearbox.input_speed_radps(gear, speed_mps, r_w);
        let speed = if gear == 0 {
            lock.max(self.launch_speed_radps)
        } else {
            lock
        };
        let max_torque_nm = self.engine.max_torque_nm(speed);
        if max_torque_nm > 0.0 {
            let clutch_nm = max_torque_nm - self.accessory_w / speed;
            self.gearbox.wheel_force_n(gear, clutch_nm, r_w)
        } else {
            0.0
        }
    }

    /// The best gear's full-load force at `speed_mps`, N: the maximum of
    /// [`Conventional::full_load_force_n`] over the gears, with two
    /// divisions per call instead of three per gear, and no gear evaluated
    /// whose peak-torque force cannot beat the best so far (nor any after
    /// it: their ratios are lower).
    #[inline(always)]
    fn best_full_load_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        let bound_nm = self.engine.peak_torque().torque_nm * (1.0 + 1e-9);
        let (inv_r, inv_v) = (1.0 / r_w, 1.0 / speed_mps);
        let eta = self.gearbox.efficiency();
        let mut best: f64 = 0.0;
        for gear in 0..self.gearbox.gear_count() {
            let ratio = self.gearbox.ratio(gear);
            let force_per_nm = ratio * eta * inv_r;
            // The ratios fall gear by gear, and this bound with them.
            if bound_nm * force_per_nm <= best {
                break;
            }
            let lock = ratio * speed_mps * inv_r;
            let slipping = gear == 0 && lock < self.launch_speed_radps;
            let speed = if slipping {
                self.launch_speed_radps
            } else {
                lock
            };
            let max_torque_nm = self.engine.max_torque_nm(speed);
            if max_torque_nm > 0.0 {
                let accessory_nm = if slipping {
                    self.accessory_w / speed
                } else {
                    self.accessory_w * self.gearbox.inverse_ratio(gear) * r_w * inv_v
                };
                // `max` without its NaN handling (best is never NaN): one
                // instruction on the step's critical path.
                let force_n = (max_torque_nm - accessory_nm) * force_per_nm;
                if force_n > best {
                    best = force_n;
                }
            }
        }
        best
    }

    /// Full load in the gear with the most full-load wheel power (trace miss).
    fn full_load_fallback(&self, demand_w: f64, speed_mps: f64, r_w: f64) -> EngineStep {
        let mut best = EngineStep {
            deficit_w: demand_w,
            gear: self.gearbox.gear_count() - 1,
            full_load: true,
            ..EngineStep::default()
        };
        let mut best_wheel_w = 0.0;
        for gear in 0..self.gearbox.gear_count() {
            let Some(FullLoad {
                lock,
                point,
                clutch_nm,
            }) = self.full_load(gear, speed_mps, r_w)
            else {
                continue;
            };
            let speed = point.speed_radps();
            let wheel_w = clutch_nm * lock * self.gearbox.efficiency();
            if wheel_w > best_wheel_w {
                best_wheel_w = wheel_w;
                best = EngineStep {
                    gear,
                    speed_radps: speed,
                    torque_nm: point.max_torque_nm(),
                    fuel_w: point.fuel_power_w(point.max_torque_nm()),
                    clutch_torque_nm: clutch_nm,
                    slip_w: clutch_nm * (speed - lock),
                    deficit_w: (demand_w - wheel_w).max(0.0),
                    accessory_w: self.accessory_w,
                    full_load: true,
                };
            }
        }
        best
    }

    /// Serves a propulsion step of wheel force `force_n` at `speed_mps`.
    fn propulsion(&self, force_n: f64, speed_mps: f64, r_w: f64) -> EngineStep {
        let served = match self.control.shift {
            Shift::Economy => self.drive(
                0..self.gearbox.gear_count(),
                force_n,
                self.accessory_w,
                speed_mps,
                r_w,
                true,
            ),
            Shift::Lowest => {
                let gear = self.report_gear(speed_mps, r_w);
                self.drive(
                    gear..gear + 1,
                    force_n,
                    self.accessory_w,
                    speed_mps,
                    r_w,
                    false,
                )
            }
        };
        // The drivability floor yields to the demand before the trace does.
        let floorless = || match self.control.shift {
            Shift::Economy => self.drive(
                0..self.gearbox.gear_count(),
                force_n,
                self.accessory_w,
                speed_mps,
                r_w,
                false,
            ),
            Shift::Lowest => None,
        };
        served
            .or_else(floorless)
            .unwrap_or_else(|| self.full_load_fallback(force_n * speed_mps, speed_mps, r_w))
    }

    /// The EcoCAR report's gear: the lowest that reaches `speed_mps` below redline.
    fn report_gear(&self, speed_mps: f64, r_w: f64) -> usize {
        self.gearbox
            .lowest_gear_for_speed(speed_mps, self.engine.max_speed_radps(), r_w)
    }

    /// Serves a braking step whose wheel power is `wheel_power_w` (≤ 0 in
    /// `midpoint`; a `backward` braking step may have P > 0, from which no
    /// accessory power can be recovered).
    fn braking(&self, wheel_power_w: f64, speed_mps: f64, r_w: f64) -> EngineStep {
        if !self.control.idle_fuel {
            return EngineStep::default();
        }
        let recovered_w = if self.control.fuel_cutoff {
            ((-wheel_power_w).max(0.0) * self.gearbox.efficiency()).min(self.accessory_w)
        } else {
            0.0
        };
        let load_w = self.accessory_w - recovered_w;
        if load_w <= 0.0 {
            return EngineStep::default();
        }
        // The accessory remainder alone, coupled in the strategy's gear at that
        // gear's speed (first gear: at least idle, the clutch slipping).
        let served = match self.control.shift {
            Shift::Economy => self.drive(
                0..self.gearbox.gear_count(),
                0.0,
                load_w,
                speed_mps,
                r_w,
                true,
            ),
            Shift::Lowest => {
                let gear = self.report_gear(speed_mps, r_w);
                self.drive(gear..gear + 1, 0.0, load_w, speed_mps, r_w, false)
            }
        };
        served.unwrap_or_else(|| self.idle(load_w))
    }

    /// Idling with accessories (or nothing without idle fuel).
    fn standstill(&self) -> EngineStep {
        if self.control.idle_fuel {
            self.idle(self.accessory_w)
        } else {
            EngineStep::default()
        }
    }

    /// Idling with an accessory load `accessory_w`.
    fn idle(&self, accessory_w: f64) -> EngineStep {
        let speed = self.engine.idle_speed_radps();
        let torque_nm = accessory_w / speed;
        EngineStep {
            speed_radps: speed,
            torque_nm,
            fuel_w: self.engine.fuel_power_w(speed, torque_nm),
            accessory_w,
            ..EngineStep::default()
        }
    }

    /// Serves one step given its kind and wheel force.
    #[inline]
    fn serve_engine(&self, kind: StepKind, step: &Step, force_n: f64, r_w: f64) -> EngineStep {
        match kind {
            StepKind::Propulsion => self.propulsion(force_n, step.speed_mps, r_w),
            StepKind::Braking => self.braking(force_n * step.speed_mps, step.speed_mps, r_w),
            StepKind::Standstill => self.standstill(),
        }
    }

    /// The common outcome of an engine step.
    #[inline]
    fn outcome(&self, kind: StepKind, demand: &WheelDemand, e: &EngineStep) -> StepOutcome {
        let fuelled = e.fuel_w > 0.0;
        let propulsion = kind == StepKind::Propulsion;
        let wheel_w = if propulsion {
            demand.power_w() - e.deficit_w
        } else {
            0.0
        };
        StepOutcome {
            mode: if propulsion {
                Mode::Engine
            } else {
                Mode::Standstill
            },
            gear: (propulsion || (fuelled && kind == StepKind::Braking)).then_some(e.gear),
            engine_speed_radps: e.speed_radps,
            engine_torque_nm: e.torque_nm,
            fuel_w: e.fuel_w,
            engine_shaft_w: e.shaft_w(),
            wheel_w,
            deficit_w: e.deficit_w,
            full_load: e.full_load,
            losses: StepLosses {
                driveline_w: wheel_w * (1.0 / self.gearbox.efficiency() - 1.0),
                slip_w: e.slip_w,
                accessory_w: if fuelled { e.accessory_w } else { 0.0 },
                ..StepLosses::default()
            },
            battery_share: 1.0,
            ..StepOutcome::default()
        }
    }
}

impl<E: Engine, T: Transmission> StepServer for &Conventional<E, T> {
    #[inline(always)]
    fn serve(
        &mut self,
        step: &Step,
        kind: StepKind,
        demand: &WheelDemand,
        _soc: f64,
    ) -> StepOutcome {
        let served = self.serve_engine(kind, step, demand.force_n, demand.wheel_radius_m);
        self.outcome(kind, demand, &served)
    }
}

impl<E: Engine, T: Transmission> Powertrain for Conventional<E, T> {
    fn run_pass<O: FnMut(&StepRecord<'_>)>(
        &self,
        forces: &CycleForces,
        pass: &Pass,
        observe: O,
    ) -> CycleTotals {
        self.engine.visit(ConcretePass {
            pt: self,
            forces,
            pass,
            observe,
        })
    }

    fn masses(&self) -> PowertrainMasses {
        PowertrainMasses {
            engine_kg: Some(self.engine.mass_kg()),
            transmission_kg: Some(self.gearbox.mass_kg()),
            fuel_tank: true,
            ..PowertrainMasses::default()
        }
    }

    fn gear_count(&self) -> usize {
        self.gearbox.gear_count()
    }

    fn has_engine(&self) -> bool {
        true
    }

    fn storage(&self) -> Option<Storage> {
        None
    }

    fn machines(&self) -> Vec<Machine<'_>> {
        vec![Machine {
            role: "engine",
            map: Box::new(EngineMap(&self.engine)),
        }]
    }

    fn trace_columns(&self) -> TraceColumns {
        TraceColumns {
            engine: true,
            slip: true,
            ..TraceColumns::default()
        }
    }
}

/// Full-load torque left after clutch torque `clutch_nm` and accessory
/// power `accessory_w` at the engine's speed, N·m: ≥ 0 when it can deliver
/// them. The one predicate of the launch solver and the gear choice.
#[inline]
fn torque_surplus_nm(point: &impl EngineAtSpeed, clutch_nm: f64, accessory_w: f64) -> f64 {
    point.max_torque_nm() - clutch_nm - accessory_w / point.speed_radps()
}

/// A pass over `forces` run with the engine as its concrete model.
struct ConcretePass<'a, E, T, O> {
    pt: &'a Conventional<E, T>,
    forces: &'a CycleForces,
    pass: &'a Pass,
    observe: O,
}

impl<E, T: Transmission, O: FnMut(&StepRecord<'_>)> EngineVisitor for ConcretePass<'_, E, T, O> {
    type Output = CycleTotals;

    fn visit<X: Engine>(self, engine: &X) -> CycleTotals {
        let concrete = self.pt.with_engine(engine);
        run_steps(&mut &concrete, self.forces, self.pass, 0.0, self.observe)
    }
}

/// A wide-open-throttle visitor handed the powertrain with its engine as
/// its concrete model.
struct ConcreteFullLoad<'a, E, T, V> {
    pt: &'a Conventional<E, T>,
    visitor: V,
}

impl<E, T: Transmission, V: TractionVisitor> EngineVisitor for ConcreteFullLoad<'_, E, T, V> {
    type Output = V::Output;

    fn visit<X: Engine>(self, engine: &X) -> V::Output {
        self.visitor.visit(&self.pt.with_engine(engine))
    }
}

impl<E, T> Conventional<E, T> {
    /// This powertrain with `engine` (its engine's concrete model) in place
    /// of its engine, borrowing the rest.
    fn with_engine<'a, X>(&'a self, engine: &'a X) -> Conventional<&'a X, &'a T> {
        Conventional {
            engine,
            gearbox: &self.gearbox,
            accessory_w: self.accessory_w,
            launch_speed_radps: self.launch_speed_radps,
            control: self.control,
        }
    }
}

/// Keeps `candidate` when it needs no more fuel than `best`: the gears are
/// visited from the highest down, so on a tie the lower gear wins.
#[inline(always)]
fn keep_cheaper(best: &mut Option<EngineStep>, candidate: EngineStep) {
    if best.is_none_or(|b| candidate.fuel_w <= b.fuel_w) {
        *best = Some(candidate);
    }
}

/// A step's demand scaled for the locked gears: the gearbox input speed,
/// clutch torque and accessory torque of a gear are these times its ratio
/// or inverse ratio (three divisions per step instead of three per gear).
struct GearScales {
    /// Wheel speed v/r_w, rad/s.
    wheel_speed_radps: f64,
    /// Clutch torque times the ratio, N·m: F·r_w/η driving, F·r_w·η driven.
    clutch_nm_per_ratio: f64,
    /// Accessory torque times the ratio, N·m: P_acc·r_w/v.
    accessory_nm_per_ratio: f64,
}

impl GearScales {
    #[inline(always)]
    fn new(force_n: f64, accessory_w: f64, speed_mps: f64, r_w: f64, efficiency: f64) -> Self {
        let wheel_torque_nm = force_n * r_w;
        let wheel_speed_radps = speed_mps / r_w;
        GearScales {
            wheel_speed_radps,
            clutch_nm_per_ratio: if force_n > 0.0 {
                wheel_torque_nm / efficiency
            } else {
                wheel_torque_nm * efficiency
            },
            accessory_nm_per_ratio: accessory_w / wheel_speed_radps,
        }
    }
}

/// The engine at full load in one gear.
struct FullLoad<P> {
    /// Lock-up (gearbox input) speed, rad/s.
    lock: f64,
    /// The engine at its speed (which may exceed `lock` while slipping).
    point: P,
    /// Torque through the clutch after the accessory load, N·m.
    clutch_nm: f64,
}

impl<E: Engine, T: Transmission> Traction for Conventional<E, T> {
    /// Best gear at full load ((T_max(ω_e) − P_acc/ω_e)·G·η/r_w, no floor);
    /// with `lowest` shift, the report's gear. First gear slips at ω_launch
    /// while its lock-up speed is below it.
    #[inline(always)]
    fn max_tractive_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        match self.control.shift {
            Shift::Economy => self.best_full_load_force_n(speed_mps, r_w),
            Shift::Lowest => {
                self.full_load_force_n(self.report_gear(speed_mps, r_w), speed_mps, r_w)
            }
        }
    }

    fn speed_limit_mps(&self, r_w: f64) -> f64 {
        let top = self.gearbox.gear_count() - 1;
        self.engine.max_speed_radps() * r_w / self.gearbox.ratio(top)
    }

    fn max_tractive_force_in_gear_n(&self, gear: usize, speed_mps: f64, r_w: f64) -> Option<f64> {
        (gear < self.gearbox.gear_count()).then(|| self.full_load_force_n(gear, speed_mps, r_w))
    }

    /// With `economy` shift and an engine whose full load is a polynomial.
    fn full_load_envelope(&self, r_w: f64, scale: f64) -> Option<FullLoadEnvelope> {
        if self.control.shift != Shift::Economy {
            return None;
        }
        let launch = self.launch_speed_radps;
        let parts = EnvelopeParts {
            full_load: self.engine.full_load_polynomial()?,
            speeds_radps: (
                self.engine.idle_speed_radps(),
                self.engine.max_speed_radps(),
            ),
            peak_torque_nm: self.engine.peak_torque().torque_nm,
            launch_speed_radps: launch,
            launch_torque_nm: self.engine.max_torque_nm(launch),
            accessory_w: self.accessory_w,
            efficiency: self.gearbox.efficiency(),
            wheel_radius_m: r_w,
        };
        let ratios = (0..self.gearbox.gear_count()).map(|gear| self.gearbox.ratio(gear));
        FullLoadEnvelope::new(&parts, ratios, scale)
    }

    /// The powertrain with its engine as the concrete model (dispatched
    /// once per test, not at every step).
    fn visit_full_load<V: TractionVisitor>(&self, visitor: V) -> V::Output {
        self.engine.visit(ConcreteFullLoad { pt: self, visitor })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertrain::AnyPowertrain;

    /// The launch speed is the lowest in its bracket with enough torque: it
    /// delivers, and a speed 8 ε below it does not, on every
    /// shipped engine across launch torques and lock-up speeds.
    #[test]
    fn the_launch_speed_is_the_lowest_that_delivers() {
        let mut searched = 0;
        for file in ["hrv.toml", "hrv_l13a.toml", "hrv_r16a.toml", "hrv_map.toml"] {
            let car = crate::vehicle::shipped(file);
            let Some(AnyPowertrain::Conventional(c)) = &car.powertrain else {
                panic!("{file} is conventional");
            };
            let idle = c.engine.idle_speed_radps();
            let peak_nm = c.engine.peak_torque().torque_nm;
            for i in 0..400 {
                let clutch_nm = peak_nm * f64::from(i % 97) / 96.0;
                let lock_radps = idle * f64::from(i % 7) / 5.0;
                let accessory_w = c.accessory_w * f64::from(i % 3) / 2.0;
                let Some(point) = c.launch_point(clutch_nm, accessory_w, lock_radps) else {
                    continue;
                };
                let speed = point.speed_radps();
                assert!(
                    torque_surplus_nm(&point, clutch_nm, accessory_w) >= 0.0,
                    "{file}: {clutch_nm} N·m at {speed} rad/s"
                );
                let lo = idle.max(lock_radps);
                let below = speed * (1.0 - 8.0 * f64::EPSILON);
                if below > lo {
                    searched += 1;
                    let short = c.engine.at_speed(below);
                    assert!(
                        torque_surplus_nm(&short, clutch_nm, accessory_w) < 0.0,
                        "{file}: {clutch_nm} N·m, {below} rad/s delivers too"
                    );
                }
            }
        }
        assert!(searched > 100, "{searched} launches searched");
    }
}
