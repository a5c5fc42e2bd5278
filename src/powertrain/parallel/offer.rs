//! What the parallel hybrid offers its energy management at a propulsion
//! step ([`SplitOffer`]): per gear the input speed and torque and the
//! machines at that speed, the motor's torque range within the battery's
//! limits, the electric point and the feasible engine-torque splits.
//!
//! The gears' speeds and the machines at them depend on the step's road
//! speed alone, not on the battery: passes over one cycle may compute them
//! once ([`GearSpeed`], in step-major order) and share them.

use super::Parallel;
use crate::components::battery::{Battery, PackState};
use crate::components::engine::{Engine, EngineAtSpeed, FuelLine};
use crate::components::motor::{Motor, MotorAtSpeed, MotorLines};
use crate::components::transmission::Transmission;
use crate::components::CycleForces;
use crate::powertrain::control::{HybridStep, SplitConfig, SplitOffer};
use crate::powertrain::{Mode, WheelDemand};

/// One gear at one step: speeds, the torque asked at the gearbox input, the
/// machines at that speed and the motor's torque range this step (a gear
/// whose input speed the motor cannot run at has no state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearState<EA, MA> {
    /// Gear index.
    pub gear: usize,
    /// Input speed, rad/s.
    pub speed_radps: f64,
    /// Torque asked at the gearbox input, N·m.
    pub input_torque_nm: f64,
    /// The motor at this speed.
    pub motor: MA,
    /// The motor torques the envelope and the battery allow this step
    /// (lowest, highest), N·m.
    pub motor_range_nm: (f64, f64),
    /// The engine at this speed (`None` outside idle..redline).
    pub engine: Option<EA>,
}

impl<EA: EngineAtSpeed, MA: MotorAtSpeed> SplitConfig for GearState<EA, MA> {
    #[inline]
    fn index(&self) -> usize {
        self.gear
    }

    #[inline]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline]
    fn input_torque_nm(&self) -> f64 {
        self.input_torque_nm
    }

    #[inline]
    fn motor_torque_for_power_nm(&self, power_w: f64) -> f64 {
        self.motor.torque_for_power_nm(power_w)
    }

    #[inline]
    fn lines(&self) -> Option<(FuelLine, MotorLines)> {
        Some((self.engine?.fuel_line()?, self.motor.lines()?))
    }
}

/// One gear at one road speed: the input speed and the machines at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GearSpeed<EA, MA> {
    /// Input speed, rad/s.
    pub speed_radps: f64,
    /// The motor at this speed.
    pub motor: MA,
    /// The engine at this speed (`None` outside idle..redline).
    pub engine: Option<EA>,
}

/// Gears of steps of a cycle at one wheel radius, step-major, of a
/// powertrain with engine `E` and motor `M` borrowed for `'a` (`None`: the
/// motor cannot run at the gear's input speed).
pub(crate) type Gears<'a, E, M> =
    [Option<GearSpeed<<E as Engine>::AtSpeed<'a>, <M as Motor>::AtSpeed<'a>>>];

/// [`Gears`] of every step of a cycle, owned.
pub(super) type CycleGears<'a, E, M> =
    Vec<Option<GearSpeed<<E as Engine>::AtSpeed<'a>, <M as Motor>::AtSpeed<'a>>>>;

/// The parallel hybrid at one step, as its energy management sees it: the
/// powertrain and, when a pass shares them, the step's [`GearSpeed`]s.
pub(crate) struct StepOffer<'a, 'g, E: Engine, M: Motor, B, T> {
    pt: &'a Parallel<E, M, B, T>,
    gears: Option<&'g Gears<'a, E, M>>,
}

impl<'a, 'g, E: Engine, M: Motor, B: Battery, T: Transmission> StepOffer<'a, 'g, E, M, B, T> {
    /// The step offer of `pt` with the step's `gears` (one per gear), or
    /// computing them when `None`.
    #[inline(always)]
    pub(crate) fn new(pt: &'a Parallel<E, M, B, T>, gears: Option<&'g Gears<'a, E, M>>) -> Self {
        StepOffer { pt, gears }
    }

    /// Gear `gear` for `demand` with the pack in state `pack` (`None` when
    /// its input speed is above the motor's maximum).
    #[inline(always)]
    pub(super) fn config(
        &self,
        gear: usize,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> Option<GearState<E::AtSpeed<'a>, M::AtSpeed<'a>>> {
        let pt = self.pt;
        let r_w = demand.wheel_radius_m;
        let at = match self.gears {
            Some(gears) => gears[gear]?,
            None => pt.gear_speed(gear, demand.speed_mps, r_w)?,
        };
        Some(GearState {
            gear,
            speed_radps: at.speed_radps,
            input_torque_nm: pt.gearbox.input_torque_nm(gear, demand.force_n, r_w),
            motor: at.motor,
            motor_range_nm: pt.motor_torque_range(&at.motor, pack),
            engine: at.engine,
        })
    }
}

impl<E: Engine, M: Motor, B: Battery, T: Transmission> Parallel<E, M, B, T> {
    /// Gear `gear` at road speed `speed_mps` on wheels of radius `r_w` (m),
    /// or `None` when its input speed is above the motor's maximum.
    #[inline(always)]
    pub(super) fn gear_speed(
        &self,
        gear: usize,
        speed_mps: f64,
        r_w: f64,
    ) -> Option<GearSpeed<E::AtSpeed<'_>, M::AtSpeed<'_>>> {
        let speed = self.gearbox.input_speed_radps(gear, speed_mps, r_w);
        let motor_ok = speed <= self.motor.max_speed_radps();
        let motor = motor_ok.then(|| self.motor.at_speed(speed))?;
        let engine_ok =
            speed >= self.engine.idle_speed_radps() && speed <= self.engine.max_speed_radps();
        Some(GearSpeed {
            speed_radps: speed,
            motor,
            engine: engine_ok.then(|| self.engine.at_speed(speed)),
        })
    }

    /// Every gear at every step of `forces` on wheels of radius `r_w` (m).
    pub(super) fn cycle_gears(&self, forces: &CycleForces, r_w: f64) -> CycleGears<'_, E, M> {
        let steps = forces.kinematics().steps();
        let gear_count = self.gearbox.gear_count();
        let mut gears = Vec::with_capacity(steps.len() * gear_count);
        for step in steps {
            gears.extend((0..gear_count).map(|gear| self.gear_speed(gear, step.speed_mps, r_w)));
        }
        gears
    }

    /// The range of motor torque the motor envelope and the battery allow
    /// at this speed, N·m.
    #[inline]
    fn motor_torque_range(&self, line: &impl MotorAtSpeed, pack: &PackState) -> (f64, f64) {
        let acc = self.electrical.accessory_w;
        let hi = line
            .torque_for_power_nm(pack.max_discharge_w - acc)
            .min(line.max_torque_nm());
        let lo = line
            .torque_for_power_nm(-pack.max_charge_w - acc)
            .max(-line.max_torque_nm());
        (lo, hi)
    }

    /// The operating point with engine torque `engine_nm` and motor torque
    /// `motor_nm` in gear state `gs` (fuel and engine speed left to the caller).
    #[inline]
    pub(super) fn point<EA>(
        &self,
        mode: Mode,
        gs: &GearState<EA, impl MotorAtSpeed>,
        engine_nm: f64,
        motor_nm: f64,
    ) -> HybridStep {
        let motor_w = gs.motor.electrical_power_w(motor_nm);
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
}

impl<'p, E: Engine, M: Motor, B: Battery, T: Transmission> SplitOffer
    for StepOffer<'p, '_, E, M, B, T>
{
    type Config<'a>
        = GearState<E::AtSpeed<'p>, M::AtSpeed<'p>>
    where
        Self: 'a;

    #[inline]
    fn config_count(&self) -> usize {
        self.pt.gearbox.gear_count()
    }

    #[inline(always)]
    fn config(
        &self,
        index: usize,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> Option<Self::Config<'_>> {
        StepOffer::config(self, index, demand, pack)
    }

    /// The motor alone serving the gear's input torque.
    #[inline]
    fn electric<'a>(&'a self, gs: &Self::Config<'a>) -> Option<HybridStep> {
        let (lo, hi) = gs.motor_range_nm;
        let torque = gs.input_torque_nm;
        (torque >= lo && torque <= hi).then(|| self.pt.point(Mode::Electric, gs, 0.0, torque))
    }

    #[inline]
    fn engine_torque_range<'a>(&'a self, gs: &Self::Config<'a>) -> Option<(f64, f64)> {
        let engine = gs.engine?;
        let (motor_lo, motor_hi) = gs.motor_range_nm;
        let lo = (gs.input_torque_nm - motor_hi).max(0.0);
        let hi = (gs.input_torque_nm - motor_lo).min(engine.max_torque_nm());
        (lo <= hi).then_some((lo, hi))
    }

    #[inline(always)]
    fn split<'a>(&'a self, gs: &Self::Config<'a>, engine_nm: f64) -> Option<HybridStep> {
        let engine = gs.engine?;
        let mut step = self
            .pt
            .point(Mode::Hybrid, gs, engine_nm, gs.input_torque_nm - engine_nm);
        step.engine_speed_radps = gs.speed_radps;
        step.fuel_w = engine.fuel_power_w(engine_nm);
        Some(step)
    }

    #[inline]
    fn accessory_w(&self) -> f64 {
        self.pt.electrical.accessory_w
    }
}
