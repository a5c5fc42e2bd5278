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
use crate::error::{require_at_least, require_non_negative, require_positive, Error, Result};
use crate::kinematics::Scheme;
use crate::metrics::{Fuel, Requirements};
use crate::powertrain::control::{ControlSettings, Strategy};
use crate::powertrain::parallel::{HybridSettings, Parallel};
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
        }
    }
}

impl Simulation {
    fn validate(&self) -> Result<()> {
        if let Some(dt_s) = self.dt_s {
            require_positive("simulation.dt_s", dt_s)?;
        }
        require_at_least("simulation.wot_dt_s", self.wot_dt_s, 1e-4)?; // ≤ 1.2e6 Euler steps per run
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
    hybrid: HybridSpec,
    #[serde(default)]
    requirements: Requirements,
    /// Declared extra mass, kg.
    #[serde(default)]
    extra_mass_kg: f64,
    /// Read by the sweep, not by the vehicle.
    #[serde(rename = "sweep")]
    _sweep: Option<toml::Value>,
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

/// `[hybrid]`: test procedure and energy management of a parallel hybrid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HybridSpec {
    /// Charged from the grid: run the charge-depleting test.
    pub plug_in: bool,
    /// Charge-sustaining SOC target, fraction.
    pub cs_soc_target: f64,
    /// Charge-sustaining strategy.
    pub strategy: Strategy,
    /// ECMS base equivalence factor s₀ (fuel W per chemical W).
    pub equivalence_factor: f64,
    /// ECMS SOC feedback gain: s = s₀ + gain·(target − SOC).
    pub soc_gain: f64,
    /// Fuel energy charged per engine start, J.
    pub start_fuel_j: f64,
    /// Thermostat half band, fraction of SOC.
    pub thermostat_band: f64,
    /// Thermostat charging power while on, W.
    pub thermostat_charge_w: f64,
}

impl Default for HybridSpec {
    fn default() -> Self {
        HybridSpec {
            plug_in: true,
            cs_soc_target: 0.30,
            strategy: Strategy::Ecms,
            equivalence_factor: 2.5,
            soc_gain: 5.0,
            start_fuel_j: 0.0,
            thermostat_band: 0.03,
            thermostat_charge_w: 10_000.0,
        }
    }
}

impl HybridSpec {
    fn settings(&self, window: SocWindow) -> Result<(HybridSettings, ControlSettings)> {
        if !(self.cs_soc_target > window.min && self.cs_soc_target < window.max) {
            return Err(Error::invalid(
                "hybrid.cs_soc_target",
                format!(
                    "must lie inside the SOC window ({}, {}), got {}",
                    window.min, window.max, self.cs_soc_target
                ),
            ));
        }
        require_positive("hybrid.equivalence_factor", self.equivalence_factor)?;
        require_non_negative("hybrid.soc_gain", self.soc_gain)?;
        require_non_negative("hybrid.start_fuel_j", self.start_fuel_j)?;
        require_positive("hybrid.thermostat_band", self.thermostat_band)?;
        require_non_negative("hybrid.thermostat_charge_w", self.thermostat_charge_w)?;
        let hybrid = HybridSettings {
            plug_in: self.plug_in,
            cs_soc_target: self.cs_soc_target,
            start_fuel_j: self.start_fuel_j,
        };
        let control = ControlSettings {
            strategy: self.strategy,
            equivalence_factor: self.equivalence_factor,
            soc_gain: self.soc_gain,
            thermostat_band: self.thermostat_band,
            thermostat_charge_w: self.thermostat_charge_w,
        };
        Ok((hybrid, control))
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
        Self::from_table(&config::file_stem(path), table)
            .map_err(|e| e.in_file(path.display().to_string()))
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

    /// Overrides a hybrid's charge-sustaining strategy; an error for other
    /// powertrains.
    pub fn with_strategy(mut self, strategy: Strategy) -> Result<Self> {
        match &mut self.powertrain {
            Powertrain::Parallel(p) => {
                p.control.strategy = strategy;
                Ok(self)
            }
            _ => Err(Error::invalid(
                "hybrid.strategy",
                "only a hybrid (engine + motor) has an energy-management strategy",
            )),
        }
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
            requirement_power_kw: RequirementPowers::evaluate(
                &self.glider,
                mass_kg,
                scheme,
                dt_s.unwrap_or(1.0),
            )?,
            cycles,
        })
    }
}

fn build_powertrain(spec: &VehicleSpec) -> Result<Powertrain> {
    match (&spec.engine, &spec.motor, &spec.transmission) {
        (None, None, None) => Ok(Powertrain::Glider),
        (Some(engine), None, Some(transmission)) => build_conventional(spec, engine, transmission),
        (None, Some(motor), Some(transmission)) => build_electric(spec, motor, transmission),
        (Some(engine), Some(motor), Some(transmission)) => {
            build_parallel(spec, engine, motor, transmission)
        }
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
    let reduction = transmission.build()?;
    if reduction.gear_count() != 1 {
        return Err(Error::invalid(
            "transmission",
            "an electric vehicle needs a single reduction (`ratio`), not `gears`",
        ));
    }
    let (battery, window) = battery_of(spec)?;
    Ok(Powertrain::Electric(Box::new(Electric {
        motor: motor.build()?,
        reduction,
        battery,
        window,
        electrical: spec.electrical.settings()?,
    })))
}

fn battery_of(spec: &VehicleSpec) -> Result<(crate::components::battery::CellPack, SocWindow)> {
    let battery = spec.battery.as_ref().ok_or_else(|| {
        Error::invalid("battery", "a vehicle with a motor needs a [battery] table")
    })?;
    let window = SocWindow {
        min: battery.soc_min,
        max: battery.soc_max,
    };
    Ok((battery.build(Path::new("."))?, window))
}

fn build_parallel(
    spec: &VehicleSpec,
    engine_spec: &EngineSpec,
    motor: &MotorSpec,
    transmission: &TransmissionSpec,
) -> Result<Powertrain> {
    let engine = engine_spec.build()?;
    if engine_spec.accessory_w != 0.0 {
        return Err(Error::invalid(
            "engine.accessory_w",
            "a hybrid's accessories are electrical: use [electrical] accessory_w",
        ));
    }
    let (battery, window) = battery_of(spec)?;
    let (hybrid, control) = spec.hybrid.settings(window)?;
    Ok(Powertrain::Parallel(Box::new(Parallel {
        launch_speed_radps: engine_spec.launch_speed_radps(&engine)?,
        engine,
        motor: motor.build()?,
        gearbox: transmission.build()?,
        battery,
        window,
        electrical: spec.electrical.settings()?,
        hybrid,
        control,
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
        Powertrain::Parallel(p) => {
            mass.engine = Some(p.engine.mass_kg());
            mass.motor = Some(p.motor.mass_kg());
            mass.transmission = Some(p.gearbox.mass_kg());
            mass.battery = Some(p.battery.mass_kg());
            mass.fuel = fuel.fuel_in_test_mass.then(|| fuel.tank_mass_kg());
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
