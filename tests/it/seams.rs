//! The architecture's seams (issue 10): a toy engine model and a toy
//! powertrain, written here in test code only, run through a cycle, the
//! performance tests and `DesignProblem::evaluate` — the generic (trait)
//! path, which the model enums files load are closed to.

use pevsize::components::engine::{Engine, EngineAtSpeed};
use pevsize::components::transmission::{Gearbox, Shift};
use pevsize::components::Glider;
use pevsize::kinematics::{Step, StepKind};
use pevsize::powertrain::{
    run_steps, Control, Conventional, ConventionalControl, CycleTotals, Machine, Mode, Pass,
    Powertrain, PowertrainMasses, StepOutcome, StepRecord, StepServer, Storage, TraceColumns,
    Traction, WheelDemand,
};
use pevsize::sweep::{DesignProblem, DesignSpace, Goals};
use pevsize::units::RADPS_PER_RPM;
use pevsize::{Result, Vehicle};

use crate::common::assert_rel;

/// An engine of constant efficiency η up to a constant full-load torque.
#[derive(Debug, Clone, PartialEq)]
struct ConstantEfficiencyEngine {
    efficiency: f64,
    max_torque_nm: f64,
}

#[derive(Debug, Clone, Copy)]
struct AtSpeed {
    speed_radps: f64,
    max_torque_nm: f64,
    efficiency: f64,
}

impl EngineAtSpeed for AtSpeed {
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }
    fn fuel_power_w(&self, torque_nm: f64) -> f64 {
        (torque_nm * self.speed_radps).max(0.0) / self.efficiency
    }
}

impl Engine for ConstantEfficiencyEngine {
    type AtSpeed<'a> = AtSpeed;

    fn at_speed(&self, speed_radps: f64) -> AtSpeed {
        let running = (self.idle_speed_radps()..=self.max_speed_radps()).contains(&speed_radps);
        AtSpeed {
            speed_radps,
            max_torque_nm: if running { self.max_torque_nm } else { 0.0 },
            efficiency: self.efficiency,
        }
    }
    fn idle_speed_radps(&self) -> f64 {
        800.0 * RADPS_PER_RPM
    }
    fn max_speed_radps(&self) -> f64 {
        6000.0 * RADPS_PER_RPM
    }
    fn mass_kg(&self) -> f64 {
        100.0
    }
}

fn glider() -> Glider {
    Vehicle::ecocar_glider().glider
}

fn toy_conventional(efficiency: f64) -> Conventional<ConstantEfficiencyEngine> {
    let engine = ConstantEfficiencyEngine {
        efficiency,
        max_torque_nm: 200.0,
    };
    Conventional {
        launch_speed_radps: engine.peaks().torque_speed_radps,
        engine,
        gearbox: Gearbox::stepped(&[3.6, 1.9, 1.4, 1.0, 0.8], 4.1, 1.0, 0.95, 60.0).unwrap(),
        accessory_w: 0.0,
        control: ConventionalControl {
            shift: Shift::Economy,
            idle_fuel: false,
            fuel_cutoff: true,
            min_in_gear_radps: 1200.0 * RADPS_PER_RPM,
        },
    }
}

fn pass_of<P: Powertrain>(car: &Vehicle<P>) -> Pass {
    car.pass(0.0, Control::Default)
}

#[test]
fn a_toy_engine_model_drives_the_conventional_powertrain() {
    let car = Vehicle::builder("toy engine", glider())
        .powertrain(toy_conventional(0.3))
        .build();
    assert_rel(
        "test mass",
        car.test_mass_kg(),
        1500.0 + 100.0 + 60.0 + 37.85 * 0.746,
        1e-12,
    );
    let pt = car.powertrain.as_ref().unwrap();
    let cycle = pevsize::procedure::PreparedCycle::standard(
        pevsize::StandardCycle::Hwfet,
        car.simulation.scheme,
        None,
    )
    .unwrap();
    let forces = pevsize::components::CycleForces::new(cycle.kinematics, &car.glider);
    let t = pt.run_pass(&forces, &pass_of(&car), |_| {});
    // Constant efficiency, no idle fuel, no accessories: fuel = shaft work / η.
    assert_rel("fuel over shaft work", t.fuel_j * 0.3, t.shaft_j, 1e-12);
    let balance = t.wheel_j + t.driveline_loss_j + t.slip_j;
    assert_rel("shaft work reaches the wheels", t.shaft_j, balance, 1e-9);
    let report = pevsize::evaluate(&car).unwrap();
    assert!(report.weighted.as_ref().unwrap().energy_wh_per_km > 0.0);
    let perf = pevsize::sim::evaluate::performance(&car, pt);
    assert!(
        perf.accel_0_60_mph_s.is_some() && perf.top_speed_kph > 100.0,
        "{perf:?}"
    );
}

/// Designs of the toy-engine car over the engine's efficiency.
struct EfficiencySpace;

impl DesignSpace for EfficiencySpace {
    type Powertrain = Conventional<ConstantEfficiencyEngine>;

    fn parameter_names(&self) -> Vec<String> {
        vec!["efficiency".into()]
    }

    fn build(&self, x: &[f64]) -> Result<Vehicle<Self::Powertrain>> {
        Ok(Vehicle::builder("toy engine", glider())
            .powertrain(toy_conventional(x[0]))
            .build())
    }
}

#[test]
fn a_design_problem_evaluates_the_toy_engine() {
    let goals = Goals {
        objectives: vec!["energy_wh_per_km".into()],
        constraints: Some(Vec::new()),
        max_trace_miss_pct: 5.0,
    };
    let base = EfficiencySpace.build(&[0.3]).unwrap();
    let problem = DesignProblem::new(EfficiencySpace, &base, goals).unwrap();
    let energy = |efficiency: f64| {
        let evaluation = problem.evaluate(&[efficiency]);
        assert!(evaluation.failure.is_none(), "{evaluation:?}");
        evaluation.metrics[problem.objectives[0]].unwrap()
    };
    // The shaft work does not depend on a constant efficiency: the fuel
    // energy goes as its inverse.
    assert_rel(
        "energy × efficiency",
        energy(0.25) * 0.25,
        energy(0.35) * 0.35,
        1e-9,
    );
}

/// A toy powertrain: a constant-force, constant-efficiency drive at the wheels.
#[derive(Debug, Clone)]
struct WheelDrive {
    efficiency: f64,
    max_force_n: f64,
}

impl Traction for WheelDrive {
    fn max_tractive_force_n(&self, _speed_mps: f64, _r_w: f64) -> f64 {
        self.max_force_n
    }
    fn speed_limit_mps(&self, _r_w: f64) -> f64 {
        50.0
    }
}

impl StepServer for &WheelDrive {
    fn serve(&mut self, _: &Step, kind: StepKind, demand: &WheelDemand, _: f64) -> StepOutcome {
        let wheel_w = match kind {
            StepKind::Propulsion => demand.power_w().min(self.max_force_n * demand.speed_mps),
            _ => 0.0,
        };
        StepOutcome {
            mode: Mode::Engine,
            fuel_w: wheel_w / self.efficiency,
            engine_shaft_w: wheel_w,
            wheel_w,
            deficit_w: if kind == StepKind::Propulsion {
                demand.power_w() - wheel_w
            } else {
                0.0
            },
            battery_share: 1.0,
            ..StepOutcome::default()
        }
    }
}

impl Powertrain for WheelDrive {
    fn run_pass<O: FnMut(&StepRecord<'_>)>(
        &self,
        forces: &pevsize::components::CycleForces,
        pass: &Pass,
        observe: O,
    ) -> CycleTotals {
        run_steps(&mut &*self, forces, pass, 0.0, observe)
    }
    fn masses(&self) -> PowertrainMasses {
        PowertrainMasses {
            engine_kg: Some(self.max_force_n / 50.0),
            fuel_tank: true,
            ..PowertrainMasses::default()
        }
    }
    fn gear_count(&self) -> usize {
        1
    }
    fn has_engine(&self) -> bool {
        true
    }
    fn storage(&self) -> Option<Storage> {
        None
    }
    fn machines(&self) -> Vec<Machine<'_>> {
        Vec::new()
    }
    fn trace_columns(&self) -> TraceColumns {
        TraceColumns::default()
    }
}

/// Designs of the toy drive over its maximum force.
struct ForceSpace;

impl DesignSpace for ForceSpace {
    type Powertrain = WheelDrive;

    fn parameter_names(&self) -> Vec<String> {
        vec!["max_force_n".into()]
    }

    fn build(&self, x: &[f64]) -> Result<Vehicle<WheelDrive>> {
        Ok(Vehicle::builder("toy drive", glider())
            .powertrain(WheelDrive {
                efficiency: 0.25,
                max_force_n: x[0],
            })
            .build())
    }
}

#[test]
fn a_toy_powertrain_runs_cycles_performance_and_a_design_problem() {
    let strong_car = ForceSpace.build(&[20_000.0]).unwrap();
    let report = pevsize::evaluate(&strong_car).unwrap();
    let wheels = pevsize::sim::wheels::wheels_report(&strong_car).unwrap();
    for ((_, cycle), (_, at_wheels)) in report.cycles.iter().zip(&wheels.cycles) {
        let fuel = cycle.fuel.as_ref().unwrap().fuel_wh_per_km;
        assert_rel(
            "fuel = wheel propulsion / η",
            fuel * 0.25,
            at_wheels.propulsion_wh_per_km,
            1e-9,
        );
    }
    let goals = Goals {
        objectives: vec!["energy_wh_per_km".into(), "accel_0_60_mph_s".into()],
        constraints: Some(vec!["accel_0_60_mph_s".into()]),
        max_trace_miss_pct: 5.0,
    };
    let base = ForceSpace.build(&[6000.0]).unwrap();
    let problem = DesignProblem::new(ForceSpace, &base, goals).unwrap();
    let strong = problem.evaluate(&[6000.0]);
    assert!(strong.feasible, "{strong:?}");
    let weak = problem.evaluate(&[1500.0]);
    assert!(!weak.feasible, "{weak:?}");
    let accel = problem.objectives[1];
    assert!(strong.metrics[accel].unwrap() < weak.metrics[accel].unwrap_or(f64::INFINITY));
    assert!(weak.violation.unwrap() > 0.0);
}

/// Designs that panic for negative forces (a stand-in for any defect).
struct PanickySpace;

impl DesignSpace for PanickySpace {
    type Powertrain = WheelDrive;

    fn parameter_names(&self) -> Vec<String> {
        vec!["max_force_n".into()]
    }

    fn build(&self, x: &[f64]) -> Result<Vehicle<WheelDrive>> {
        assert!(x[0] >= 0.0, "a negative force of {} N", x[0]);
        ForceSpace.build(x)
    }
}

#[test]
fn a_design_whose_evaluation_panics_is_a_counted_failure() {
    // Issue 9 #10: the last line of defence, catch_unwind at the design
    // boundary.
    let base = ForceSpace.build(&[6000.0]).unwrap();
    let goals = Goals {
        objectives: vec!["energy_wh_per_km".into()],
        constraints: None,
        max_trace_miss_pct: 5.0,
    };
    let problem = DesignProblem::new(PanickySpace, &base, goals).unwrap();
    let failed = problem.evaluate(&[-1.0]);
    let failure = failed.failure.expect("a failure");
    assert_eq!(failure.reason, "evaluation panicked");
    assert!(
        failure.message.contains("a negative force of -1 N"),
        "{failure:?}"
    );
    assert!(!failed.feasible && failed.metrics.iter().all(Option::is_none));
    assert!(problem.evaluate(&[6000.0]).failure.is_none());
}

/// Forces a full-load view gives at road speeds 0 to 60 m/s: the best, the
/// sustained and per gear (six gears at most).
struct Forces {
    wheel_radius_m: f64,
}

impl pevsize::powertrain::TractionVisitor for Forces {
    type Output = Vec<Option<f64>>;

    fn visit<T: Traction>(self, traction: &T) -> Vec<Option<f64>> {
        let r_w = self.wheel_radius_m;
        let mut forces = Vec::new();
        for tenth in 0..=600 {
            let v = f64::from(tenth) / 10.0;
            forces.push(Some(traction.max_tractive_force_n(v, r_w)));
            forces.push(Some(traction.sustained_tractive_force_n(v, r_w, 1200.0)));
            forces.extend((0..6).map(|gear| traction.max_tractive_force_in_gear_n(gear, v, r_w)));
        }
        forces.push(Some(traction.speed_limit_mps(r_w)));
        forces
    }
}

/// The full-load view a wide-open-throttle test runs on computes the
/// battery's part once — and where that covers the motor's envelope, as on
/// the shipped BEVs, takes the envelope without the motor's losses — and
/// gives the powertrain's own forces to the bit.
#[test]
fn the_full_load_view_gives_the_powertrains_forces_to_the_bit() {
    for file in ["bev.toml", "bev_6to1.toml"] {
        let car = Vehicle::from_file(&crate::common::vehicle(file)).unwrap();
        let Some(pevsize::powertrain::AnyPowertrain::Electric(bev)) = &car.powertrain else {
            panic!("{file} is electric");
        };
        let battery_w = pevsize::components::battery::Battery::max_discharge_power_w(
            &bev.battery,
            bev.window.max,
        ) - bev.electrical.accessory_w;
        assert!(
            pevsize::components::motor::covers_envelope(&bev.motor, battery_w),
            "{file}"
        );
    }
    for file in ["hrv.toml", "bev.toml", "bev_6to1.toml", "phev.toml"] {
        let car = Vehicle::from_file(&crate::common::vehicle(file)).unwrap();
        let pt = car.powertrain.as_ref().unwrap();
        let forces = Forces {
            wheel_radius_m: car.glider.wheel_radius_m,
        };
        let own = pevsize::powertrain::TractionVisitor::visit(forces, pt);
        let viewed = pt.visit_full_load(Forces {
            wheel_radius_m: car.glider.wheel_radius_m,
        });
        assert!(own.iter().flatten().any(|f| *f > 0.0), "{file}");
        assert_eq!(
            own.iter().map(|f| f.map(f64::to_bits)).collect::<Vec<_>>(),
            viewed
                .iter()
                .map(|f| f.map(f64::to_bits))
                .collect::<Vec<_>>(),
            "{file}"
        );
    }
}
