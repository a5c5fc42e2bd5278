//! A whole vehicle: glider, powertrain, fuel, requirements and simulation
//! settings, built from a validated vehicle file.

use std::path::Path;

use serde::Deserialize;

use crate::components::{CycleForces, Glider};
use crate::config;
use crate::error::{require_positive, Error, Result};
use crate::kinematics::Scheme;
use crate::sim::wheels::{RequirementPowers, WheelEnergy, WheelsReport};
use crate::sim::PreparedCycle;

/// The built-in EcoCAR glider file (also shipped as `vehicles/glider.toml`).
pub const ECOCAR_GLIDER_TOML: &str = include_str!("../vehicles/glider.toml");

/// `[simulation]`: how cycles are discretised and run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// Discretisation scheme (MODEL.md §2).
    pub scheme: Scheme,
    /// Simulation step, s; finer than the cycle's step resamples it.
    pub dt_s: f64,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            scheme: Scheme::Midpoint,
            dt_s: 1.0,
        }
    }
}

impl Simulation {
    fn validate(&self) -> Result<()> {
        require_positive("simulation.dt_s", self.dt_s)
    }
}

/// The vehicle file's tables, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleSpec {
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    glider: Glider,
    #[serde(default)]
    simulation: Simulation,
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

    /// Builds a vehicle from an already merged table; `default_name` is used
    /// when the table has no `name`.
    pub fn from_table(default_name: &str, table: toml::Table) -> Result<Self> {
        let spec: VehicleSpec = config::from_table(table)?;
        spec.glider.validate()?;
        spec.simulation.validate()?;
        Ok(Vehicle {
            name: spec.name.unwrap_or_else(|| default_name.to_string()),
            description: spec.description,
            glider: spec.glider,
            simulation: spec.simulation,
        })
    }

    /// The EcoCAR glider with the study's values (ρ = 1.26 kg/m³, r_w = 0.348 m).
    pub fn ecocar_glider() -> Self {
        let table = config::parse_table(ECOCAR_GLIDER_TOML).expect("embedded glider.toml parses");
        Self::from_table("glider", table).expect("embedded glider.toml is valid")
    }

    /// Test mass (MODEL.md §8), kg.
    pub fn test_mass_kg(&self) -> f64 {
        self.glider.mass_kg
    }

    /// Overrides the discretisation scheme.
    pub fn with_scheme(mut self, scheme: Scheme) -> Self {
        self.simulation.scheme = scheme;
        self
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

impl std::str::FromStr for Vehicle {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        Self::from_table("vehicle", config::parse_table(text)?)
    }
}
