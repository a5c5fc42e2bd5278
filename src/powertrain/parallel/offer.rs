//! What the parallel hybrid offers its energy management at a propulsion
//! step ([`SplitOffer`]): per gear the input speed and torque and the
//! machines at that speed, the motor's torque range within the battery's
//! limits, the electric point and the feasible engine-torque splits.

use super::Parallel;
use crate::components::battery::{Battery, PackState};
use crate::components::engine::{Engine, EngineAtSpeed, FuelLine};
use crate::components::motor::{Motor, MotorAtSpeed, MotorLines};
use crate::components::transmission::Transmission;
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

impl<E: Engine, M: Motor, B: Battery, T: Transmission> Parallel<E, M, B, T> {
    /// Gear `gear` for `demand` with the pack in state `pack` (`None` when
    /// its input speed is above the motor's maximum).
    #[inline(always)]
    pub(super) fn config(
        &self,
        gear: usize,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> Option<GearState<E::AtSpeed<'_>, M::AtSpeed<'_>>> {
        let r_w = demand.wheel_radius_m;
        let speed = self.gearbox.input_speed_radps(gear, demand.speed_mps, r_w);
        let motor_ok = speed <= self.motor.max_speed_radps();
        let motor = motor_ok.then(|| self.motor.at_speed(speed))?;
        let engine_ok =
            speed >= self.engine.idle_speed_radps() && speed <= self.engine.max_speed_radps();
        Some(GearState {
            gear,
            speed_radps: speed,
            input_torque_nm: self.gearbox.input_torque_nm(gear, demand.force_n, r_w),
            motor,
            motor_range_nm: self.motor_torque_range(&motor, pack),
            engine: engine_ok.then(|| self.engine.at_speed(speed)),
        })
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

impl<E: Engine, M: Motor, B: Battery, T: Transmission> SplitOffer for Parallel<E, M, B, T> {
    type Config<'a>
        = GearState<E::AtSpeed<'a>, M::AtSpeed<'a>>
    where
        Self: 'a;

    #[inline]
    fn config_count(&self) -> usize {
        self.gearbox.gear_count()
    }

    #[inline(always)]
    fn config(
        &self,
        index: usize,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> Option<Self::Config<'_>> {
        Parallel::config(self, index, demand, pack)
    }

    /// The motor alone serving the gear's input torque.
    #[inline]
    fn electric<'a>(&'a self, gs: &Self::Config<'a>) -> Option<HybridStep> {
        let (lo, hi) = gs.motor_range_nm;
        let torque = gs.input_torque_nm;
        (torque >= lo && torque <= hi).then(|| self.point(Mode::Electric, gs, 0.0, torque))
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
        let mut step = self.point(Mode::Hybrid, gs, engine_nm, gs.input_torque_nm - engine_nm);
        step.engine_speed_radps = gs.speed_radps;
        step.fuel_w = engine.fuel_power_w(engine_nm);
        Some(step)
    }

    #[inline]
    fn accessory_w(&self) -> f64 {
        self.electrical.accessory_w
    }
}
