//! What the parallel hybrid offers its energy management at a propulsion
//! step ([`SplitOffer`]): per gear the input speed and torque and the
//! machines at that speed, the motor's torque range within the battery's
//! limits, the electric point and the feasible engine-torque splits.
//!
//! The gears' speeds, the machines at them and the torque the step's wheel
//! force asks at the gearbox input depend on the step alone, not on the
//! battery: passes over one cycle at one mass may compute them once
//! ([`GearAtStep`], in step-major order) and share them.

use super::Parallel;
use crate::components::battery::{Battery, PackElectrical, PackState};
use crate::components::engine::{Engine, EngineAtSpeed, FuelLine};
use crate::components::motor::{Motor, MotorAtSpeed, MotorLines};
use crate::components::transmission::Transmission;
use crate::components::CycleForces;
use crate::kinematics::StepKind;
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
    fn motor_electrical_w(&self, torque_nm: f64) -> f64 {
        self.motor.electrical_power_w(torque_nm)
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

/// Relative widening of [`GearAtStep::envelope_terminal_w`]: far more than
/// the rounding of the torque–power conversions it stands for.
const ENVELOPE_MARGIN: f64 = 1e-9;

/// One gear at one step of a cycle: the input speed and the machines at it,
/// the input torque the step's wheel force asks, and the terminal powers
/// beyond which the battery's limits leave the motor its own envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GearAtStep<EA, MA> {
    /// The gear at the step's road speed.
    pub at: GearSpeed<EA, MA>,
    /// The wheel force `input_torque_nm` is for, N.
    pub force_n: f64,
    /// Torque that force asks at the gearbox input, N·m.
    pub input_torque_nm: f64,
    /// Terminal power (motoring, generating) at the motor's full torque,
    /// widened by [`ENVELOPE_MARGIN`] ((+∞, −∞) for a motor without affine
    /// lines or at standstill), W: a discharge limit above the first (a
    /// charge limit below the second) leaves the motor its full torque.
    pub envelope_terminal_w: (f64, f64),
}

/// Gears of steps of a cycle at one mass and wheel radius, step-major, of
/// a powertrain with engine `E` and motor `M` borrowed for `'a` (`None`:
/// the motor cannot run at the gear's input speed, or a standstill step;
/// a braking step's gears have no engine).
pub(crate) type Gears<'a, E, M> =
    [Option<GearAtStep<<E as Engine>::AtSpeed<'a>, <M as Motor>::AtSpeed<'a>>>];

/// A braking step's regeneration as a pass at one mass and wheel radius
/// serves it wherever the battery's charge limit leaves every gear its
/// motor envelope ([`GearAtStep::envelope_terminal_w`]): regeneration asks
/// nothing else of the battery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SharedRegen {
    /// The step served.
    pub step: HybridStep,
    /// The wheel force it serves, N.
    pub force_n: f64,
    /// The charge terminal power (accessories included, W) at or below
    /// which the battery limits no gear's regeneration.
    pub charge_bound_w: f64,
}

/// What passes over one cycle at one mass and wheel radius share: every
/// gear at every step ([`Gears`], step-major) and each braking step's
/// regeneration.
pub(crate) struct CycleGears<'a, E: Engine + 'a, M: Motor + 'a> {
    /// Gears per step.
    gear_count: usize,
    /// Every gear at every step.
    gears: Vec<Option<GearAtStep<E::AtSpeed<'a>, M::AtSpeed<'a>>>>,
    /// Each step's regeneration (`None`: no braking step, or no gear).
    regen: Vec<Option<SharedRegen>>,
}

impl<'a, E: Engine, M: Motor> CycleGears<'a, E, M> {
    /// The gears and the regeneration of step `index`.
    #[inline(always)]
    pub(super) fn step(&self, index: usize) -> (&Gears<'a, E, M>, Option<&SharedRegen>) {
        let first = index * self.gear_count;
        (
            &self.gears[first..first + self.gear_count],
            self.regen[index].as_ref(),
        )
    }
}

/// The parallel hybrid at one step, as its energy management sees it: the
/// powertrain and, when a pass shares them, the step's [`GearAtStep`]s and
/// regeneration.
pub(crate) struct StepOffer<'a, 'g, E: Engine, M: Motor, B, T> {
    pt: &'a Parallel<E, M, B, T>,
    gears: Option<&'g Gears<'a, E, M>>,
    regen: Option<&'g SharedRegen>,
}

impl<'a, 'g, E: Engine, M: Motor, B: Battery, T: Transmission> StepOffer<'a, 'g, E, M, B, T> {
    /// The step offer of `pt` with the step's `gears` (one per gear), or
    /// computing them when `None`.
    #[inline(always)]
    pub(crate) fn new(pt: &'a Parallel<E, M, B, T>, gears: Option<&'g Gears<'a, E, M>>) -> Self {
        StepOffer {
            pt,
            gears,
            regen: None,
        }
    }

    /// The step offer of `pt` at step `index` of the shared `cycle`.
    #[inline(always)]
    pub(super) fn shared(
        pt: &'a Parallel<E, M, B, T>,
        cycle: &'g CycleGears<'a, E, M>,
        index: usize,
    ) -> Self {
        let (gears, regen) = cycle.step(index);
        StepOffer {
            pt,
            gears: Some(gears),
            regen,
        }
    }

    /// The step's shared regeneration for wheel force `force_n` (N) with
    /// the pack in state `pack`, when the battery cannot change it.
    #[inline(always)]
    pub(super) fn shared_regen(&self, force_n: f64, pack: &PackState) -> Option<HybridStep> {
        let regen = self.regen?;
        let charge_w = -pack.max_charge_w - self.pt.electrical.accessory_w;
        (regen.force_n == force_n && charge_w <= regen.charge_bound_w).then_some(regen.step)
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
        let input_torque_nm = |force_n| pt.gearbox.input_torque_nm(gear, force_n, r_w);
        let (at, input_torque_nm, envelope_w) = match self.gears {
            Some(gears) => {
                let g = gears[gear]?;
                let torque_nm = if g.force_n == demand.force_n {
                    g.input_torque_nm
                } else {
                    input_torque_nm(demand.force_n)
                };
                (g.at, torque_nm, g.envelope_terminal_w)
            }
            None => (
                pt.gear_speed(gear, demand.speed_mps, r_w)?,
                input_torque_nm(demand.force_n),
                NO_ENVELOPE,
            ),
        };
        Some(GearState {
            gear,
            speed_radps: at.speed_radps,
            input_torque_nm,
            motor: at.motor,
            motor_range_nm: pt.motor_torque_range(&at.motor, pack, envelope_w),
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
        self.gear_speed_with(gear, speed_mps, r_w, true)
    }

    /// [`Parallel::gear_speed`], the engine left out unless `with_engine`.
    #[inline(always)]
    fn gear_speed_with(
        &self,
        gear: usize,
        speed_mps: f64,
        r_w: f64,
        with_engine: bool,
    ) -> Option<GearSpeed<E::AtSpeed<'_>, M::AtSpeed<'_>>> {
        let speed = self.gearbox.input_speed_radps(gear, speed_mps, r_w);
        let motor_ok = speed <= self.motor.max_speed_radps();
        let motor = motor_ok.then(|| self.motor.at_speed(speed))?;
        let engine_ok = with_engine
            && speed >= self.engine.idle_speed_radps()
            && speed <= self.engine.max_speed_radps();
        Some(GearSpeed {
            speed_radps: speed,
            motor,
            engine: engine_ok.then(|| self.engine.at_speed(speed)),
        })
    }

    /// Every gear at every step of `forces` at mass `mass_kg` on wheels of
    /// radius `r_w` (m), as the step's kind asks for it: none at standstill,
    /// without the engine when braking (regeneration uses the motor alone).
    pub(super) fn cycle_gears(
        &self,
        forces: &CycleForces,
        mass_kg: f64,
        r_w: f64,
    ) -> CycleGears<'_, E, M> {
        let gear_count = self.gearbox.gear_count();
        let steps = forces.kinematics().steps().len();
        let first_at_speed = forces.kinematics().first_at_speed();
        let mut gears: Vec<Option<GearAtStep<_, _>>> = Vec::with_capacity(steps * gear_count);
        let mut regen = Vec::with_capacity(steps);
        let mut kinds = Vec::with_capacity(steps);
        for (k, (step, kind, force_n)) in forces.steps_at(mass_kg).enumerate() {
            let first = gears.len();
            // An earlier step at this speed (moving as this one does: a
            // standstill step is one at zero speed) holds its gears' speeds
            // and machines, the engine too where it propelled.
            let with_engine = kind == StepKind::Propulsion;
            let earlier = first_at_speed[k] as usize;
            let reuse = earlier < k && (kinds[earlier] == StepKind::Propulsion || !with_engine);
            kinds.push(kind);
            for gear in 0..gear_count {
                let speed = if kind == StepKind::Standstill {
                    None
                } else if reuse {
                    gears[earlier * gear_count + gear].map(|g| {
                        let engine = if with_engine { g.at.engine } else { None };
                        (GearSpeed { engine, ..g.at }, g.envelope_terminal_w)
                    })
                } else {
                    self.gear_speed_with(gear, step.speed_mps, r_w, with_engine)
                        .map(|at| (at, envelope_terminal_w(&at.motor)))
                };
                gears.push(speed.map(|(at, envelope_terminal_w)| GearAtStep {
                    at,
                    force_n,
                    input_torque_nm: self.gearbox.input_torque_nm(gear, force_n, r_w),
                    envelope_terminal_w,
                }));
            }
            let row = &gears[first..];
            regen.push((kind == StepKind::Braking).then(|| {
                let demand = WheelDemand {
                    force_n,
                    speed_mps: step.speed_mps,
                    wheel_radius_m: r_w,
                };
                let offer = StepOffer::new(self, Some(row));
                SharedRegen {
                    step: self.regen(&offer, &demand, &UNLIMITED),
                    force_n,
                    charge_bound_w: row
                        .iter()
                        .flatten()
                        .map(|g| g.envelope_terminal_w.1)
                        .fold(f64::INFINITY, f64::min),
                }
            }));
        }
        CycleGears {
            gear_count,
            gears,
            regen,
        }
    }

    /// The range of motor torque the motor envelope and the battery allow
    /// at this speed, N·m; `envelope_w` ([`GearAtStep::envelope_terminal_w`])
    /// spares the conversion of a battery limit beyond it.
    #[inline]
    fn motor_torque_range(
        &self,
        line: &impl MotorAtSpeed,
        pack: &PackState,
        (motoring_w, generating_w): (f64, f64),
    ) -> (f64, f64) {
        let acc = self.electrical.accessory_w;
        let max_nm = line.max_torque_nm();
        let (discharge_w, charge_w) = (pack.max_discharge_w - acc, -pack.max_charge_w - acc);
        let hi = if discharge_w >= motoring_w {
            max_nm
        } else {
            line.torque_for_power_nm(discharge_w).min(max_nm)
        };
        let lo = if charge_w <= generating_w {
            -max_nm
        } else {
            line.torque_for_power_nm(charge_w).max(-max_nm)
        };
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

/// A battery without power limits: what [`SharedRegen`] is computed with.
const UNLIMITED: PackState = PackState {
    electrical: PackElectrical {
        v_oc: f64::NAN,
        r_charge_ohm: f64::NAN,
        r_discharge_ohm: f64::NAN,
    },
    max_discharge_w: f64::INFINITY,
    max_charge_w: f64::INFINITY,
};

/// No envelope: every battery limit is converted.
const NO_ENVELOPE: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);

/// [`GearAtStep::envelope_terminal_w`] of the motor at one speed: the
/// electrical power at ± its full torque, widened ([`NO_ENVELOPE`] without
/// affine lines or at standstill). A motor with lines converts power to
/// torque by inverting its affine branches, monotone in power, so a power
/// beyond either end — by far more than the conversions' rounding — maps to
/// a torque beyond the envelope.
fn envelope_terminal_w(motor: &impl MotorAtSpeed) -> (f64, f64) {
    if motor.lines().is_none() || motor.speed_radps() <= 0.0 {
        return NO_ENVELOPE;
    }
    let max_nm = motor.max_torque_nm();
    let widen = |w: f64| w + ENVELOPE_MARGIN * (w.abs() + 1.0);
    (
        widen(motor.electrical_power_w(max_nm)),
        -widen(-motor.electrical_power_w(-max_nm)),
    )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::battery::PackElectrical;
    use crate::powertrain::AnyPowertrain;
    use crate::procedure::Procedure;

    fn shipped_phev() -> (crate::Vehicle, Box<Parallel>) {
        let car = crate::vehicle::shipped("phev.toml");
        let Some(AnyPowertrain::Parallel(phev)) = car.powertrain.clone() else {
            panic!("phev.toml is a parallel hybrid");
        };
        (car, phev)
    }

    /// The shipped PHEV and the forces of the first EcoCAR cycle on it.
    fn udds505() -> (
        crate::Vehicle,
        Box<Parallel>,
        crate::components::CycleForces,
    ) {
        let (car, phev) = shipped_phev();
        let cycles = Procedure::preset("ecocar")
            .unwrap()
            .prepare(car.simulation.scheme, None)
            .unwrap();
        let forces = crate::components::CycleForces::new(cycles[0].kinematics.clone(), &car.glider);
        (car, phev, forces)
    }

    /// A pack state with these terminal-power limits.
    fn limits(max_discharge_w: f64, max_charge_w: f64) -> PackState {
        PackState {
            electrical: PackElectrical {
                v_oc: 350.0,
                r_charge_ohm: 0.1,
                r_discharge_ohm: 0.1,
            },
            max_discharge_w,
            max_charge_w,
        }
    }

    #[test]
    fn the_envelope_spares_only_conversions_that_change_nothing() {
        let (car, phev) = shipped_phev();
        let acc = phev.electrical.accessory_w;
        let (mut spared, mut converted) = (0, 0);
        for (i, gear) in (1..400).flat_map(|i| (0..phev.gearbox.gear_count()).map(move |g| (i, g)))
        {
            let speed = 0.1 * f64::from(i);
            let Some(at) = phev.gear_speed(gear, speed, car.glider.wheel_radius_m) else {
                continue;
            };
            let envelope = envelope_terminal_w(&at.motor);
            let (motoring_w, generating_w) = envelope;
            let max_nm = at.motor.max_torque_nm();
            assert!(
                at.motor.torque_for_power_nm(motoring_w) >= max_nm
                    && at.motor.torque_for_power_nm(generating_w) <= -max_nm,
                "{speed} m/s in gear {gear}: {envelope:?} does not reach ±{max_nm} N·m"
            );
            for scale in [
                0.2,
                0.999_999,
                1.0 - 1e-12,
                1.0,
                1.0 + 1e-12,
                1.000_001,
                5.0,
            ] {
                let pack = limits(acc + motoring_w * scale, -(generating_w * scale) - acc);
                let with = phev.motor_torque_range(&at.motor, &pack, envelope);
                let without = phev.motor_torque_range(&at.motor, &pack, NO_ENVELOPE);
                assert_eq!(
                    with, without,
                    "{speed} m/s in gear {gear}, limits × {scale}"
                );
                if pack.max_discharge_w - acc >= motoring_w {
                    spared += 1;
                } else {
                    converted += 1;
                }
            }
        }
        assert!(
            spared > 400 && converted > 400,
            "{spared} spared, {converted} converted"
        );
    }

    #[test]
    fn a_shared_gear_is_the_gear_computed_for_its_step() {
        let (car, phev, forces) = udds505();
        let (r_w, mass_kg) = (car.glider.wheel_radius_m, car.test_mass_kg());
        let gears = phev.cycle_gears(&forces, mass_kg, r_w);
        let n = phev.gearbox.gear_count();
        let pack = phev.battery.pack_state(0.3, phev.window, 1.0);
        let mut compared = 0;
        for (k, (step, kind, force_n)) in forces.steps_at(mass_kg).enumerate() {
            // The step's own force, and another (as regeneration asks).
            for force_n in [force_n, 0.5 * force_n] {
                let demand = WheelDemand {
                    force_n,
                    speed_mps: step.speed_mps,
                    wheel_radius_m: r_w,
                };
                let shared = StepOffer::shared(&phev, &gears, k);
                let alone = StepOffer::new(&phev, None);
                for gear in 0..n {
                    let got = shared.config(gear, &demand, &pack);
                    let expected = match kind {
                        StepKind::Standstill => None,
                        StepKind::Braking => alone
                            .config(gear, &demand, &pack)
                            .map(|g| GearState { engine: None, ..g }),
                        StepKind::Propulsion => alone.config(gear, &demand, &pack),
                    };
                    assert_eq!(got, expected, "step {k} gear {gear}");
                    compared += usize::from(got.is_some());
                }
            }
        }
        assert!(compared > 2000, "{compared}");
    }

    #[test]
    fn a_shared_regeneration_is_the_one_computed_unless_the_battery_limits_it() {
        let (car, phev, forces) = udds505();
        let (r_w, mass_kg) = (car.glider.wheel_radius_m, car.test_mass_kg());
        let gears = phev.cycle_gears(&forces, mass_kg, r_w);
        let (mut shared_steps, mut limited_steps) = (0, 0);
        for (k, (step, kind, force_n)) in forces.steps_at(mass_kg).enumerate() {
            let demand = WheelDemand {
                force_n,
                speed_mps: step.speed_mps,
                wheel_radius_m: r_w,
            };
            let offer = StepOffer::shared(&phev, &gears, k);
            assert_eq!(offer.shared_regen(0.5 * force_n, &limits(1e5, 1e5)), None);
            for charge_w in [1e3, 2e4, 1e5, f64::INFINITY] {
                let pack = limits(1e5, charge_w);
                let expected = phev.regen(&StepOffer::new(&phev, None), &demand, &pack);
                match offer.shared_regen(force_n, &pack) {
                    Some(step) => {
                        assert_eq!(step, expected, "step {k}, charge limit {charge_w} W");
                        shared_steps += 1;
                    }
                    None => limited_steps += usize::from(kind == StepKind::Braking),
                }
            }
        }
        assert!(
            shared_steps > 200 && limited_steps > 100,
            "{shared_steps} shared, {limited_steps} limited"
        );
    }
}
