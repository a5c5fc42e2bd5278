//! A whole vehicle: glider, powertrain, fuel, test procedure, requirements
//! and simulation settings, with its mass breakdown (docs/model.md §8).
//!
//! [`VehicleBuilder`] assembles one in code and derives the masses as the
//! vehicle-file loader does (test mass = glider + powertrain components +
//! full tank when counted + declared extra); `config` builds vehicles from
//! files through it. A vehicle is generic over its powertrain `P`
//! ([`AnyPowertrain`] for vehicles from files); a glider alone has none.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::components::fuel::Fuel;
use crate::components::transmission::Shift;
use crate::components::Glider;
use crate::error::Result;
use crate::kinematics::Scheme;
use crate::powertrain::{AnyPowertrain, Control, ConventionalControl, Pass, Powertrain};
use crate::procedure::Procedure;
use crate::requirement::{ecocar_requirements, EcocarTargets, Requirement};
use crate::units::{MPS_PER_MPH, RADPS_PER_RPM};

/// The built-in EcoCAR glider file (also shipped as `vehicles/glider.toml`).
pub const ECOCAR_GLIDER_TOML: &str = include_str!("../vehicles/glider.toml");

/// `[simulation]`: how cycles are discretised and the powertrain is run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// Discretisation scheme (docs/model.md §2).
    pub scheme: Scheme,
    /// Simulation step, s: finer than a cycle's own step resamples it; by
    /// default every cycle runs at its own step.
    pub dt_s: Option<f64>,
    /// Gear-choice strategy over cycles.
    pub shift: Shift,
    /// Fuel the idling engine at standstill (and accessories while braking).
    pub idle_fuel: bool,
    /// Cut fuel while braking.
    pub fuel_cutoff: bool,
    /// Drivability floor in gears above first, rpm.
    pub min_rpm_in_gear_rpm: f64,
    /// Euler step of the wide-open-throttle runs, s.
    pub wot_dt_s: f64,
    /// How depletion runs (range test, charge depletion) treat their passes.
    pub depletion: Depletion,
}

/// How a depletion run — the BEV range test, a plug-in hybrid's
/// charge-depleting run — treats its passes (`[simulation] depletion`,
/// docs/model.md §13).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Depletion {
    /// Passes alike to a simulated one (same demand, the battery within its
    /// limits) follow from the battery alone; the last passes are simulated.
    #[default]
    Skip,
    /// Every pass is simulated.
    Exact,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            scheme: Scheme::Midpoint,
            dt_s: None,
            shift: Shift::Economy,
            idle_fuel: true,
            fuel_cutoff: true,
            min_rpm_in_gear_rpm: 1200.0,
            wot_dt_s: 0.01,
            depletion: Depletion::Skip,
        }
    }
}

impl Simulation {
    /// The control settings of a conventional car simulated with these
    /// settings (shift strategy, idle fuel, fuel cut-off, drivability floor).
    pub fn conventional_control(&self) -> ConventionalControl {
        ConventionalControl {
            shift: self.shift,
            idle_fuel: self.idle_fuel,
            fuel_cutoff: self.fuel_cutoff,
            min_in_gear_radps: self.min_rpm_in_gear_rpm * RADPS_PER_RPM,
        }
    }
}

/// Settings of the performance tests (docs/model.md §9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerformanceTest {
    /// Euler step, s.
    pub dt_s: f64,
    /// Give up accelerating after this long, s.
    pub max_time_s: f64,
    /// Speed of the gradeability test (60 mph), m/s.
    pub gradeability_speed_mps: f64,
    /// Speed of the sustained-grade test, m/s.
    pub grade_speed_mps: f64,
    /// Duration of the sustained-grade test, s.
    pub sustained_duration_s: f64,
}

impl Default for PerformanceTest {
    fn default() -> Self {
        PerformanceTest {
            dt_s: 0.01,
            max_time_s: 120.0,
            gradeability_speed_mps: 60.0 * MPS_PER_MPH,
            grade_speed_mps: 60.0 * MPS_PER_MPH,
            sustained_duration_s: 20.0 * 60.0,
        }
    }
}

/// Mass breakdown (docs/model.md §8), kg; absent components are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct MassBreakdown {
    /// Test mass: the sum of everything below.
    pub test: f64,
    /// Glider incl. two occupants.
    pub glider: f64,
    /// Engine.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub engine: Option<f64>,
    /// Transmission.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transmission: Option<f64>,
    /// Full fuel tank (when counted in the test mass).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel: Option<f64>,
    /// Traction motor(s) with inverter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor: Option<f64>,
    /// Battery pack.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery: Option<f64>,
    /// Declared extra mass.
    pub extra: f64,
}

/// A validated vehicle with powertrain `P`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle<P = AnyPowertrain> {
    /// Display name.
    pub name: String,
    /// Free-text description.
    pub description: Option<String>,
    /// Body, chassis and occupants.
    pub glider: Glider,
    /// Simulation settings.
    pub simulation: Simulation,
    /// The powertrain (`None`: a glider for the "at the wheels" analysis).
    pub powertrain: Option<P>,
    /// Fuel and tank.
    pub fuel: Fuel,
    /// The test procedure.
    pub procedure: Procedure,
    /// Requirements checked against the weighted results.
    pub requirements: Vec<Requirement>,
    /// Settings of the performance tests.
    pub performance_test: PerformanceTest,
    /// Mass breakdown.
    pub mass: MassBreakdown,
    /// WTW GHG of grid electricity at the wall, g CO2e/kWh.
    pub grid_ghg_g_per_kwh: f64,
    /// Notes from loading (e.g. an inferred powertrain kind).
    pub notes: Vec<String>,
}

/// Assembles a [`Vehicle`], deriving its mass breakdown.
#[derive(Debug, Clone)]
pub struct VehicleBuilder<P> {
    vehicle: Vehicle<P>,
    extra_mass_kg: f64,
}

impl<P: Powertrain> VehicleBuilder<P> {
    /// The powertrain.
    pub fn powertrain(mut self, powertrain: P) -> Self {
        self.vehicle.powertrain = Some(powertrain);
        self
    }

    /// A description.
    pub fn description(mut self, description: impl Into<String>) -> Self {
        self.vehicle.description = Some(description.into());
        self
    }

    /// Simulation settings (default: midpoint, economy shift, idle fuel,
    /// fuel cut-off, 1200 rpm floor, 0.01 s WOT step).
    pub fn simulation(mut self, simulation: Simulation) -> Self {
        self.vehicle.performance_test.dt_s = simulation.wot_dt_s;
        self.vehicle.simulation = simulation;
        self
    }

    /// Fuel and tank (default: E10, study values).
    pub fn fuel(mut self, fuel: Fuel) -> Self {
        self.vehicle.fuel = fuel;
        self
    }

    /// The test procedure (default: the EcoCAR 4-cycle).
    pub fn procedure(mut self, procedure: Procedure) -> Self {
        self.vehicle.procedure = procedure;
        self
    }

    /// The requirements (default: the EcoCAR six).
    pub fn requirements(mut self, requirements: Vec<Requirement>) -> Self {
        self.vehicle.requirements = requirements;
        self
    }

    /// Speed and duration of the sustained-grade test.
    pub fn sustained_grade_test(mut self, speed_mps: f64, duration_s: f64) -> Self {
        self.vehicle.performance_test.grade_speed_mps = speed_mps;
        self.vehicle.performance_test.sustained_duration_s = duration_s;
        self
    }

    /// Declared extra mass, kg.
    pub fn extra_mass_kg(mut self, extra_mass_kg: f64) -> Self {
        self.extra_mass_kg = extra_mass_kg;
        self
    }

    /// WTW GHG of grid electricity at the wall, g CO2e/kWh (default 489).
    pub fn grid_ghg_g_per_kwh(mut self, grid_ghg_g_per_kwh: f64) -> Self {
        self.vehicle.grid_ghg_g_per_kwh = grid_ghg_g_per_kwh;
        self
    }

    /// A note to report with the vehicle.
    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.vehicle.notes.push(note.into());
        self
    }

    /// The vehicle, with its mass breakdown (docs/model.md §8).
    pub fn build(mut self) -> Vehicle<P> {
        self.vehicle.mass = mass_breakdown(
            &self.vehicle.glider,
            self.vehicle.powertrain.as_ref(),
            &self.vehicle.fuel,
            self.extra_mass_kg,
        );
        self.vehicle
    }
}

fn mass_breakdown<P: Powertrain>(
    glider: &Glider,
    powertrain: Option<&P>,
    fuel: &Fuel,
    extra_kg: f64,
) -> MassBreakdown {
    let mut mass = MassBreakdown {
        glider: glider.mass_kg,
        extra: extra_kg,
        ..MassBreakdown::default()
    };
    if let Some(p) = powertrain.map(|p| p.masses()) {
        mass.engine = p.engine_kg;
        mass.transmission = p.transmission_kg;
        mass.motor = p.motor_kg;
        mass.battery = p.battery_kg;
        mass.fuel = (p.fuel_tank && fuel.fuel_in_test_mass).then(|| fuel.tank_mass_kg());
    }
    let components = [
        mass.engine,
        mass.transmission,
        mass.fuel,
        mass.motor,
        mass.battery,
    ];
    mass.test = mass.glider + mass.extra + components.iter().flatten().sum::<f64>();
    mass
}

impl<P: Powertrain> Vehicle<P> {
    /// A builder for a vehicle named `name` on `glider`, with the defaults
    /// of a vehicle file that gives only a `[glider]`.
    pub fn builder(name: impl Into<String>, glider: Glider) -> VehicleBuilder<P> {
        VehicleBuilder {
            vehicle: Vehicle {
                name: name.into(),
                description: None,
                glider,
                simulation: Simulation::default(),
                powertrain: None,
                fuel: Fuel::default(),
                procedure: Procedure::ecocar(),
                requirements: ecocar_requirements(&EcocarTargets::default()),
                performance_test: PerformanceTest::default(),
                mass: MassBreakdown::default(),
                grid_ghg_g_per_kwh: 489.0,
                notes: Vec::new(),
            },
            extra_mass_kg: 0.0,
        }
    }

    /// A pass of this vehicle over a whole cycle at test mass from
    /// `soc_start` under `control` ([`Pass::new`]).
    pub fn pass(&self, soc_start: f64, control: Control) -> Pass {
        Pass::new(
            self.test_mass_kg(),
            self.glider.wheel_radius_m,
            soc_start,
            control,
        )
    }

    /// Test mass (docs/model.md §8), kg.
    pub fn test_mass_kg(&self) -> f64 {
        self.mass.test
    }

    /// Warnings about the vehicle as built: load notes, and a test mass
    /// above GVWR.
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = self.notes.clone();
        if self.mass.test > self.glider.gvwr_kg {
            warnings.push(format!(
                "test mass {:.1} kg exceeds the GVWR of {:.1} kg",
                self.mass.test, self.glider.gvwr_kg
            ));
        }
        warnings
    }

    /// Overrides the discretisation scheme.
    pub fn with_scheme(mut self, scheme: Scheme) -> Self {
        self.simulation.scheme = scheme;
        self
    }
}

impl Vehicle {
    /// Loads and validates a vehicle file (following `extends`); see
    /// [`crate::config::load_vehicle`].
    pub fn from_file(path: &Path) -> Result<Self> {
        crate::config::load_vehicle(path)
    }

    /// The EcoCAR glider with the study's values (ρ = 1.26 kg/m³, r_w = 0.348 m).
    pub fn ecocar_glider() -> Self {
        let table =
            crate::config::parse_table(ECOCAR_GLIDER_TOML).expect("embedded glider.toml parses");
        crate::config::vehicle_from_table("glider", table).expect("embedded glider.toml is valid")
    }
}

impl std::str::FromStr for Vehicle {
    type Err = crate::Error;

    /// A vehicle from TOML text (no `extends`; file paths in it must be absolute).
    fn from_str(text: &str) -> Result<Self> {
        crate::config::vehicle_from_text(text)
    }
}

/// A vehicle file shipped in `vehicles/`, loaded, for unit tests.
#[cfg(test)]
pub(crate) fn shipped(file: &str) -> Vehicle {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(file);
    Vehicle::from_file(&path).unwrap()
}
