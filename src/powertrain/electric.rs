//! Battery-electric powertrain (docs/model.md §13): motor → single reduction →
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

use super::{
    run_steps, wot_battery_w, AtFullLoad, CycleTotals, Machine, Mode, Pass, Powertrain,
    PowertrainMasses, StepOutcome, StepRecord, StepServer, Stop, Storage, TraceColumns, Traction,
    TractionVisitor, WheelDemand, WithinPower,
};
use crate::components::battery::{Battery, BatteryModel, PackState, SocWindow};
use crate::components::motor::{
    full_load_torque_nm, Motor, MotorAtSpeed, MotorModel, MotorVisitor,
};
use crate::components::transmission::{Gearbox, Transmission};
use crate::components::{CycleForces, MotorMap};
use crate::kinematics::{Step, StepKind};
use crate::table::SegmentCursor;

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

/// Motor, single reduction, battery pack, generic over the motor model `M`,
/// the battery model `B` and the reduction `T`.
#[derive(Debug, Clone, PartialEq)]
pub struct Electric<M = MotorModel, B = BatteryModel, T = Gearbox> {
    /// The traction machine.
    pub motor: M,
    /// The single reduction (one gear).
    pub reduction: T,
    /// The pack.
    pub battery: B,
    /// Usable SOC window.
    pub window: SocWindow,
    /// Accessories, regeneration, charger.
    pub electrical: ElectricalSettings,
}

impl<M, B, T> Electric<M, B, T> {
    /// `motor` through the single reduction `reduction`, fed by `battery`
    /// within `window`.
    pub fn new(
        motor: M,
        reduction: T,
        battery: B,
        window: SocWindow,
        electrical: ElectricalSettings,
    ) -> Self {
        Electric {
            motor,
            reduction,
            battery,
            window,
            electrical,
        }
    }
}

impl<M: Motor, B: Battery, T: Transmission> Electric<M, B, T> {
    /// Serves one step's `demand` from state of charge `soc` within
    /// `window`, the battery's table search from `soc_cell`.
    #[inline]
    fn serve_step(
        &self,
        kind: StepKind,
        step: &Step,
        demand: &WheelDemand,
        soc: f64,
        window: SocWindow,
        soc_cell: &mut SegmentCursor,
    ) -> StepOutcome {
        let (force_n, r_w) = (demand.force_n, demand.wheel_radius_m);
        let speed = self.reduction.input_speed_radps(0, step.speed_mps, r_w);
        let pack = self
            .battery
            .pack_state_from(soc, window, step.dt_s, soc_cell);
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
        let mut served = self.electric_point(speed, torque_nm, &pack, soc, step.dt_s);
        served.over_speed = over_speed && kind != StepKind::Standstill;
        let delivered_w =
            self.reduction.wheel_force_n(0, served.motor_torque_nm, r_w) * step.speed_mps;
        let torque_reduced = over_speed || served.motor_torque_nm != torque_nm;
        match kind {
            StepKind::Propulsion if torque_reduced => {
                served.deficit_w = (wheel_w - delivered_w).max(0.0)
            }
            StepKind::Propulsion => {}
            StepKind::Braking => served.losses.friction_w = (delivered_w - wheel_w).max(0.0),
            StepKind::Standstill => {}
        }
        served.mode = match kind {
            StepKind::Propulsion => Mode::Electric,
            StepKind::Braking if served.motor_torque_nm < 0.0 => Mode::Regen,
            _ => Mode::Standstill,
        };
        served.wheel_w = delivered_w;
        served.losses.driveline_w = served.motor_torque_nm * served.motor_speed_radps - delivered_w;
        served.losses.motor_w =
            served.motor_electrical_w - served.motor_torque_nm * served.motor_speed_radps;
        served.losses.accessory_w = self.electrical.accessory_w;
        served
    }

    /// The motor at `speed` asked for `torque_nm`, clamped to its envelope and
    /// to the battery's limits after the accessory load.
    #[inline]
    fn electric_point(
        &self,
        speed: f64,
        torque_nm: f64,
        pack: &PackState,
        soc: f64,
        dt_s: f64,
    ) -> StepOutcome {
        let (max_dis_w, max_chg_w) = (pack.max_discharge_w, pack.max_charge_w);
        let acc_w = self.electrical.accessory_w;
        let (mut torque, mut motor_w) = (0.0, 0.0);
        // Whether the battery's limits cut the torque asked: the step is
        // battery-limited whatever the rounding of the cut torque's power.
        let mut cut = false;
        if speed > 0.0 && speed <= self.motor.max_speed_radps() {
            let line = self.motor.at_speed(speed);
            torque = torque_nm.clamp(-line.max_torque_nm(), line.max_torque_nm());
            motor_w = line.electrical_power_w(torque);
            if motor_w + acc_w > max_dis_w {
                cut = true;
                torque = line
                    .torque_for_power_nm(max_dis_w - acc_w)
                    .max(0.0)
                    .min(torque);
                motor_w = line.electrical_power_w(torque);
            } else if motor_w + acc_w < -max_chg_w {
                cut = true;
                torque = line
                    .torque_for_power_nm(-max_chg_w - acc_w)
                    .min(0.0)
                    .max(torque);
                motor_w = line.electrical_power_w(torque);
            }
        }
        let asked_w = motor_w + acc_w;
        let terminal_w = asked_w.min(max_dis_w).max(-max_chg_w);
        let battery = self
            .battery
            .step_with(&pack.electrical, soc, terminal_w, dt_s);
        StepOutcome {
            motor_speed_radps: speed,
            motor_torque_nm: torque,
            motor_electrical_w: motor_w,
            battery_limited: cut || battery.limited || terminal_w < asked_w,
            battery_share: if asked_w > 0.0 {
                terminal_w / asked_w
            } else {
                1.0
            },
            battery,
            ..StepOutcome::default()
        }
    }
}

/// One pass of an [`Electric`] within a SOC window.
struct Server<'a, P> {
    pt: &'a P,
    window: SocWindow,
    /// The SOC's cell in the battery's tables at the last step.
    soc_cell: SegmentCursor,
}

/// A pass over `forces` within `window`, run with the motor as its
/// concrete model.
struct ConcretePass<'a, M, B, T, O> {
    pt: &'a Electric<M, B, T>,
    window: SocWindow,
    forces: &'a CycleForces,
    pass: &'a Pass,
    observe: O,
}

impl<M, B: Battery, T: Transmission, O: FnMut(&StepRecord<'_>)> MotorVisitor
    for ConcretePass<'_, M, B, T, O>
{
    type Output = CycleTotals;

    fn visit<X: Motor>(self, motor: &X) -> CycleTotals {
        let pt = self.pt;
        let concrete = Electric {
            motor,
            reduction: &pt.reduction,
            battery: &pt.battery,
            window: pt.window,
            electrical: pt.electrical,
        };
        let mut server = Server {
            pt: &concrete,
            window: self.window,
            soc_cell: SegmentCursor::default(),
        };
        run_steps(&mut server, self.forces, self.pass, 0.0, self.observe)
    }
}

impl<M: Motor, B: Battery, T: Transmission> StepServer for Server<'_, Electric<M, B, T>> {
    #[inline]
    fn serve(
        &mut self,
        step: &Step,
        kind: StepKind,
        demand: &WheelDemand,
        soc: f64,
    ) -> StepOutcome {
        self.pt
            .serve_step(kind, step, demand, soc, self.window, &mut self.soc_cell)
    }
}

impl<M: Motor, B: Battery, T: Transmission> Powertrain for Electric<M, B, T> {
    fn run_pass<O: FnMut(&StepRecord<'_>)>(
        &self,
        forces: &CycleForces,
        pass: &Pass,
        observe: O,
    ) -> CycleTotals {
        // In a range test the bottom of the window ends the pass (the runner
        // interpolates the crossing) instead of cutting the motor's power.
        let window = match pass.stop {
            Stop::Range { .. } => SocWindow {
                min: f64::NEG_INFINITY,
                ..self.window
            },
            _ => self.window,
        };
        self.motor.visit(ConcretePass {
            pt: self,
            window,
            forces,
            pass,
            observe,
        })
    }

    fn masses(&self) -> PowertrainMasses {
        PowertrainMasses {
            motor_kg: Some(self.motor.mass_kg()),
            transmission_kg: Some(self.reduction.mass_kg()),
            battery_kg: Some(self.battery.mass_kg()),
            ..PowertrainMasses::default()
        }
    }

    fn gear_count(&self) -> usize {
        1
    }

    fn has_engine(&self) -> bool {
        false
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

    fn machines(&self) -> Vec<Machine<'_>> {
        vec![Machine {
            role: "motor",
            map: Box::new(MotorMap(&self.motor)),
        }]
    }

    fn trace_columns(&self) -> TraceColumns {
        TraceColumns {
            motor: true,
            battery: true,
            ..TraceColumns::default()
        }
    }
}

impl<M: Motor, B: Battery, T: Transmission> Traction for Electric<M, B, T> {
    /// Motor envelope within the battery's discharge limit at the top of the
    /// window (after the accessory load), through the reduction.
    fn max_tractive_force_n(&self, speed_mps: f64, r_w: f64) -> f64 {
        let battery_w = wot_battery_w(&self.battery, self.window, self.electrical.accessory_w);
        self.force_within_power(speed_mps, r_w, battery_w, false)
    }

    /// Full load within what the usable window can supply over `duration_s`.
    fn sustained_tractive_force_n(&self, speed_mps: f64, r_w: f64, duration_s: f64) -> f64 {
        let available_w =
            self.window.sustained_power_w(&self.battery, duration_s) - self.electrical.accessory_w;
        self.force_within_power(speed_mps, r_w, available_w, false)
    }

    fn speed_limit_mps(&self, r_w: f64) -> f64 {
        self.motor.max_speed_radps() * r_w / self.reduction.ratio(0)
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

/// The motor envelope within the battery power.
impl<M: Motor, B: Battery, T: Transmission> WithinPower for Electric<M, B, T> {
    fn force_within_n(&self, speed_mps: f64, r_w: f64, battery_w: f64, covered: bool) -> f64 {
        self.force_within_power(speed_mps, r_w, battery_w, covered)
    }
}

impl<M: Motor, B: Battery, T: Transmission> Electric<M, B, T> {
    /// Full-load tractive force with at most `electrical_w` for the motor
    /// (`covered`: which covers its envelope), N.
    #[inline]
    fn force_within_power(
        &self,
        speed_mps: f64,
        r_w: f64,
        electrical_w: f64,
        covered: bool,
    ) -> f64 {
        let speed = self.reduction.input_speed_radps(0, speed_mps, r_w);
        let torque = full_load_torque_nm(&self.motor, speed, electrical_w, covered);
        self.reduction.wheel_force_n(0, torque, r_w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertrain::AnyPowertrain;

    /// A torque whose electrical power the battery cannot deliver is cut to
    /// the limit and the step is battery-limited, whatever the rounding of
    /// the cut torque's power; a torque well within is served as asked.
    #[test]
    fn a_torque_the_battery_cannot_feed_is_cut_and_flagged() {
        let car = crate::vehicle::shipped("bev_6to1.toml");
        let Some(AnyPowertrain::Electric(bev)) = &car.powertrain else {
            panic!("bev_6to1.toml is electric");
        };
        let (mut cut, mut within) = (0, 0);
        for i in 0..2000 {
            // Just above the window's bottom, which limits the discharge.
            let soc = bev.window.min + 1e-6 * f64::from(1 + i % 97);
            let speed = 20.0 + 0.37 * f64::from(i % 1500);
            if speed > bev.motor.max_speed_radps() {
                continue;
            }
            let pack = bev.battery.pack_state(soc, bev.window, 1.0);
            let line = bev.motor.at_speed(speed);
            let limit_nm =
                line.torque_for_power_nm(pack.max_discharge_w - bev.electrical.accessory_w);
            for (torque_nm, limited) in [(1.02 * limit_nm, true), (0.5 * limit_nm, false)] {
                if torque_nm > line.max_torque_nm() || limit_nm <= 0.0 {
                    continue;
                }
                let step = bev.electric_point(speed, torque_nm, &pack, soc, 1.0);
                assert_eq!(
                    step.battery_limited, limited,
                    "{speed} rad/s, {torque_nm} N·m"
                );
                assert!(step.motor_torque_nm <= torque_nm);
                if limited {
                    cut += 1;
                } else {
                    within += 1;
                    assert_eq!(step.motor_torque_nm, torque_nm);
                }
            }
        }
        assert!(cut > 500 && within > 500, "{cut} cut, {within} within");
    }
}
