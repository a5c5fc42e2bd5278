//! A whole vehicle: glider, powertrain, fuel, requirements and simulation
//! settings, built from a validated vehicle file (MODEL.md §8 for masses).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::components::battery::{Battery, BatterySpec};
use crate::components::engine::{Engine, EngineSpec};
use crate::components::motor::{Motor, MotorSpec};
use crate::components::transmission::{Shift, Transmission, TransmissionSpec};
use crate::components::{CycleForces, Glider};
use crate::config;
use crate::error::{require_non_negative, require_positive, Error, Result};
use crate::kinematics::Scheme;
use crate::metrics::{Fuel, Requirements};
use crate::powertrain::{
    Conventional, ConventionalControl, Electric, ElectricalSettings, Powertrain, SocWindow,
};
use crate::sim::performance::PerformanceTest;
use crate::sim::wheels::{RequirementPowers, WheelEnergy, WheelsReport};
use crate::sim::PreparedCycle;
use crate::units::{MPS_PER_MPH, RADPS_PER_RPM};

/// The built-in EcoCAR glider file (also shipped as `vehicles/glider.toml`).
pub const ECOCAR_GLIDER_TOML: &str = include_str!("../vehicles/glider.toml");

/// `[simulation]`: how cycles are discretised and the powertrain is run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// Discretisation scheme (MODEL.md §2).
    pub scheme: Scheme,
    /// Simulation step, s; finer than the cycle's step resamples it.
    pub dt_s: f64,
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
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            scheme: Scheme::Midpoint,
            dt_s: 1.0,
            shift: Shift::Economy,
            idle_fuel: true,
            fuel_cutoff: true,
            min_rpm_in_gear_rpm: 1200.0,
            wot_dt_s: 0.01,
        }
    }
}

impl Simulation {
    fn validate(&self) -> Result<()> {
        require_positive("simulation.dt_s", self.dt_s)?;
        require_positive("simulation.wot_dt_s", self.wot_dt_s)?;
        require_non_negative("simulation.min_rpm_in_gear_rpm", self.min_rpm_in_gear_rpm)
    }
}

/// The vehicle file's tables, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleSpec {
    name: Option<String>,
    description: Option<String>,
    glider: Glider,
    #[serde(default)]
    simulation: Simulation,
    engine: Option<EngineSpec>,
    transmission: Option<TransmissionSpec>,
    fuel: Option<Fuel>,
    motor: Option<MotorSpec>,
    battery: Option<BatterySpec>,
    #[serde(default)]
    electrical: ElectricalSpec,
    #[serde(default)]
    requirements: Requirements,
    /// Declared extra mass, kg.
    #[serde(default)]
    extra_mass_kg: f64,
    /// Read by the sweep, not by the vehicle.
    #[allow(dead_code)]
    sweep: Option<toml::Value>,
}

/// `[electrical]`: the electrical side of an electrified vehicle.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElectricalSpec {
    /// Electrical accessory load on the battery, W.
    pub accessory_w: f64,
    /// Wall-to-battery charger efficiency.
    pub charger_efficiency: f64,
    /// Share of the braking force offered to regeneration.
    pub regen_share: f64,
    /// WTW GHG of grid electricity at the wall, g CO2e/kWh.
    pub grid_ghg_g_per_kwh: f64,
}

impl Default for ElectricalSpec {
    fn default() -> Self {
        ElectricalSpec {
            accessory_w: 0.0,
            charger_efficiency: 0.90,
            regen_share: 1.0,
            grid_ghg_g_per_kwh: 489.0,
        }
    }
}

impl ElectricalSpec {
    fn settings(&self) -> Result<ElectricalSettings> {
        require_non_negative("electrical.accessory_w", self.accessory_w)?;
        require_non_negative("electrical.grid_ghg_g_per_kwh", self.grid_ghg_g_per_kwh)?;
        if !(self.charger_efficiency > 0.0 && self.charger_efficiency <= 1.0) {
            return Err(Error::invalid(
                "electrical.charger_efficiency",
                format!("must be in (0, 1], got {}", self.charger_efficiency),
            ));
        }
        if !(0.0..=1.0).contains(&self.regen_share) {
            return Err(Error::invalid(
                "electrical.regen_share",
                format!("must be in [0, 1], got {}", self.regen_share),
            ));
        }
        Ok(ElectricalSettings {
            accessory_w: self.accessory_w,
            regen_share: self.regen_share,
            charger_efficiency: self.charger_efficiency,
        })
    }
}

/// Mass breakdown (MODEL.md §8), kg; absent components are `None`.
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

/// A validated vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Display name (the file's `name`, else its file stem).
    pub name: String,
    /// Free-text description from the file.
    pub description: Option<String>,
    /// Body, chassis and occupants.
    pub glider: Glider,
    /// Simulation settings.
    pub simulation: Simulation,
    /// The powertrain.
    pub powertrain: Powertrain,
    /// Fuel and tank.
    pub fuel: Fuel,
    /// Requirement targets.
    pub requirements: Requirements,
    /// Mass breakdown.
    pub mass: MassBreakdown,
    /// WTW GHG of grid electricity at the wall, g CO2e/kWh.
    pub grid_ghg_g_per_kwh: f64,
}

impl Vehicle {
    /// Loads and validates a vehicle file (following `extends`).
    pub fn from_file(path: &Path) -> Result<Self> {
        let table = config::load_table(path)?;
        let stem = path
            .file_stem()
            .map_or_else(|| "vehicle".into(), |s| s.to_string_lossy().into_owned());
        Self::from_table(&stem, table).map_err(|e| e.in_file(path.display().to_string()))
    }

    /// Builds a vehicle from an already merged table (file paths in it, such
    /// as `battery.cell`, already resolved); `default_name` is used when the
    /// table has no `name`.
    pub fn from_table(default_name: &str, table: toml::Table) -> Result<Self> {
        let spec: VehicleSpec = config::from_table(table)?;
        spec.glider.validate()?;
        spec.simulation.validate()?;
        spec.requirements.validate()?;
        require_non_negative("extra_mass_kg", spec.extra_mass_kg)?;
        let fuel = spec.fuel.clone().unwrap_or_default();
        fuel.validate()?;
        let powertrain = build_powertrain(&spec)?;
        let mass = mass_breakdown(&spec, &powertrain, &fuel);
        let grid_ghg_g_per_kwh = spec.electrical.grid_ghg_g_per_kwh;
        Ok(Vehicle {
            name: spec.name.unwrap_or_else(|| default_name.to_string()),
            description: spec.description,
            glider: spec.glider,
            simulation: spec.simulation,
            powertrain,
            fuel,
            requirements: spec.requirements,
            mass,
            grid_ghg_g_per_kwh,
        })
    }

    /// The EcoCAR glider with the study's values (ρ = 1.26 kg/m³, r_w = 0.348 m).
    pub fn ecocar_glider() -> Self {
        let table = config::parse_table(ECOCAR_GLIDER_TOML).expect("embedded glider.toml parses");
        Self::from_table("glider", table).expect("embedded glider.toml is valid")
    }

    /// Test mass (MODEL.md §8), kg.
    pub fn test_mass_kg(&self) -> f64 {
        self.mass.test
    }

    /// Warnings about the vehicle as built (test mass above GVWR).
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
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

    /// Settings of the wide-open-throttle tests.
    pub fn performance_test(&self) -> PerformanceTest {
        PerformanceTest {
            dt_s: self.simulation.wot_dt_s,
            grade_speed_mps: self.requirements.sustained_grade_speed_mph * MPS_PER_MPH,
            sustained_duration_s: self.requirements.sustained_grade_duration_min * 60.0,
            ..PerformanceTest::default()
        }
    }

    /// The 4-cycle prepared with this vehicle's scheme and step.
    pub fn four_cycle(&self) -> Result<Vec<PreparedCycle>> {
        PreparedCycle::four_cycle(self.simulation.scheme, self.simulation.dt_s)
    }

    /// The §4 "at the wheels" analysis at test mass over the 4-cycle.
    pub fn wheels_report(&self) -> Result<WheelsReport> {
        let mass_kg = self.test_mass_kg();
        let cycles: Vec<(String, WheelEnergy)> = self
            .four_cycle()?
            .into_iter()
            .map(|c| {
                let forces = CycleForces::new(c.kinematics, &self.glider);
                (c.name, WheelEnergy::of_cycle(&forces, mass_kg))
            })
            .collect();
        let columns: Vec<WheelEnergy> = cycles.iter().map(|(_, e)| *e).collect();
        let weights: Vec<f64> = crate::cycle::FOUR_CYCLE.iter().map(|(_, w)| *w).collect();
        let (scheme, dt_s) = (self.simulation.scheme, self.simulation.dt_s);
        Ok(WheelsReport {
            scheme,
            weighted: WheelEnergy::weighted(&columns, &weights),
            max: WheelEnergy::max(&columns),
            requirement_power_kw: RequirementPowers::evaluate(&self.glider, mass_kg, scheme, dt_s)?,
            cycles,
        })
    }
}

fn build_powertrain(spec: &VehicleSpec) -> Result<Powertrain> {
    match (&spec.engine, &spec.motor, &spec.transmission) {
        (None, None, None) => Ok(Powertrain::Glider),
        (Some(engine), None, Some(transmission)) => build_conventional(spec, engine, transmission),
        (None, Some(motor), Some(transmission)) => build_electric(spec, motor, transmission),
        (Some(_), Some(_), _) => Err(Error::invalid(
            "motor",
            "engine + motor (parallel hybrid) is not supported yet",
        )),
        (_, _, None) => Err(Error::invalid(
            "transmission",
            "an engine or motor needs a [transmission] table",
        )),
        (None, None, Some(_)) => Err(Error::invalid(
            "transmission",
            "a [transmission] needs an [engine] or a [motor]",
        )),
    }
}

fn build_conventional(
    spec: &VehicleSpec,
    engine_spec: &EngineSpec,
    transmission: &TransmissionSpec,
) -> Result<Powertrain> {
    let engine = engine_spec.build()?;
    let gearbox = transmission.build()?;
    require_non_negative("engine.accessory_w", engine_spec.accessory_w)?;
    Ok(Powertrain::Conventional(Box::new(Conventional {
        launch_speed_radps: engine_spec.launch_speed_radps(&engine)?,
        engine,
        gearbox,
        accessory_w: engine_spec.accessory_w,
        control: ConventionalControl {
            shift: spec.simulation.shift,
            idle_fuel: spec.simulation.idle_fuel,
            fuel_cutoff: spec.simulation.fuel_cutoff,
            min_in_gear_radps: spec.simulation.min_rpm_in_gear_rpm * RADPS_PER_RPM,
        },
    })))
}

fn build_electric(
    spec: &VehicleSpec,
    motor: &MotorSpec,
    transmission: &TransmissionSpec,
) -> Result<Powertrain> {
    let battery_spec = spec
        .battery
        .as_ref()
        .ok_or_else(|| Error::invalid("battery", "an electric vehicle needs a [battery] table"))?;
    let reduction = transmission.build()?;
    if reduction.gear_count() != 1 {
        return Err(Error::invalid(
            "transmission",
            "an electric vehicle needs a single reduction (`ratio`), not `gears`",
        ));
    }
    Ok(Powertrain::Electric(Box::new(Electric {
        motor: motor.build()?,
        reduction,
        battery: battery_spec.build(Path::new("."))?,
        window: SocWindow {
            min: battery_spec.soc_min,
            max: battery_spec.soc_max,
        },
        electrical: spec.electrical.settings()?,
    })))
}

fn mass_breakdown(spec: &VehicleSpec, powertrain: &Powertrain, fuel: &Fuel) -> MassBreakdown {
    let mut mass = MassBreakdown {
        glider: spec.glider.mass_kg,
        extra: spec.extra_mass_kg,
        ..MassBreakdown::default()
    };
    match powertrain {
        Powertrain::Conventional(c) => {
            mass.engine = Some(c.engine.mass_kg());
            mass.transmission = Some(c.gearbox.mass_kg());
            mass.fuel = fuel.fuel_in_test_mass.then(|| fuel.tank_mass_kg());
        }
        Powertrain::Electric(e) => {
            mass.motor = Some(e.motor.mass_kg());
            mass.transmission = Some(e.reduction.mass_kg());
            mass.battery = Some(e.battery.mass_kg());
        }
        Powertrain::Glider => {}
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

impl std::str::FromStr for Vehicle {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        Self::from_table("vehicle", config::parse_table(text)?)
    }
}
