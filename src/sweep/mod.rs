//! Design sweeps (docs/model.md §17): a `[sweep]` table in a vehicle file turns
//! it into a design problem ([`problem::DesignProblem`]: the base vehicle's
//! typed spec with the swept fields set, its procedure's cycles prepared
//! once, objectives and constraints) and a grid that solves it: every design
//! evaluated, kept when it is on the Pareto front of the feasible designs.
//!
//! ```toml
//! [sweep]
//! objectives = ["energy_wh_per_km", "accel_0_60_mph_s"]   # minimised
//! constraints = ["top_speed_kph", "accel_0_60_mph_s"]     # default: every requirement
//! axes = [
//!   { path = "engine.displacement_l", from = 1.0, to = 2.4, step = 0.1 },
//!   { path = "transmission.final_drive", values = [3.9, 4.3, 4.705] },
//! ]
//! ```
//!
//! `constraints` name requirements of the vehicle (default: all of them) or
//! bound a metric inline (`{ metric = "mpg", min = 30.0 }`).
//!
//! [`problem`] is the design problem, [`grid`] parses the axes and numbers
//! the designs, [`pareto`] filters fronts, [`run`] is the grid solver (a
//! shard in parallel), [`bounds`] counts the front designs at each axis's
//! bounds (edge warnings), [`output`] formats, parses and merges the rows and
//! [`shards`] finds a Slurm task's shard and checks that a merge has every
//! shard.
//!
//! ```no_run
//! use pevsize::sweep::{Shard, Sweep};
//!
//! let sweep = Sweep::from_file("vehicles/hrv.toml".as_ref()).unwrap();
//! let outcome = sweep.run(Shard::WHOLE, &(), None).unwrap();
//! println!("{} designs on the front", outcome.front.len());
//! ```

pub mod bounds;
pub mod grid;
pub mod output;
pub mod pareto;
pub mod problem;
pub mod run;
pub mod shards;

use std::path::Path;

use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::config::components::CellSource;
use crate::config::parameters::{Parameter, ValueKind};
use crate::config::vehicle::VehicleSpec;
use crate::config::{self, vehicle::CheckSpec};
use crate::error::{Error, Result};
use crate::vehicle::Vehicle;

pub use bounds::{AxisBounds, Limit};
pub use grid::{Axis, AxisValues, Grid, Shard};
pub use output::{DesignRow, FailureCount, FrontKind, Summary};
pub use problem::{DesignProblem, DesignSpace, Evaluation, FileDesignSpace, Goals};
pub use run::{Observer, Outcome};

/// Key of the sweep table in a vehicle file.
pub const SWEEP_KEY: &str = "sweep";

/// The `[sweep]` table, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    axes: Vec<grid::AxisSpec>,
    objectives: Vec<String>,
    constraints: Option<Vec<ConstraintSpec>>,
    /// A design missing more of a cycle's wheel energy than this, %, cannot
    /// follow the cycle (a counted failure).
    #[serde(default = "default_max_trace_miss_pct")]
    max_trace_miss_pct: f64,
}

/// A constraint: a requirement's name, or a bound on a metric.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum ConstraintSpec {
    /// A requirement of the vehicle, by name.
    Name(String),
    /// A bound on a metric (`{ metric = "mpg", min = 30.0 }`).
    Bound(CheckSpec),
}

fn default_max_trace_miss_pct() -> f64 {
    DEFAULT_MAX_TRACE_MISS_PCT
}

pub use crate::metrics::DEFAULT_MAX_TRACE_MISS_PCT;

/// A grid sweep of a vehicle file: the design problem of its `[sweep]`
/// table and the grid that solves it.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The base vehicle's name (every design's name).
    pub name: String,
    /// The design problem.
    pub problem: DesignProblem<FileDesignSpace>,
    /// The design grid.
    pub grid: Grid,
    /// What loading the base vehicle noted: warnings that hold for every
    /// design (a kind read from the tables, …).
    pub notes: Vec<String>,
    grid_hash: String,
}

impl Sweep {
    /// Loads a vehicle file (following `extends`) and its `[sweep]` table.
    pub fn from_file(path: &Path) -> Result<Self> {
        Self::from_file_under(path, None)
    }

    /// Loads a vehicle file as [`Sweep::from_file`] does, its `[procedure]`
    /// replaced by the preset `procedure` when given (which then counts in
    /// the grid hash).
    pub fn from_file_under(path: &Path, procedure: Option<&str>) -> Result<Self> {
        let mut table = config::load_table(path)?;
        if let Some(preset) = procedure {
            let mut spec = toml::Table::new();
            spec.insert("preset".into(), toml::Value::String(preset.into()));
            table.insert("procedure".into(), toml::Value::Table(spec));
        }
        Self::from_table(&config::file_stem(path), table)
            .map_err(|e| e.in_file(path.display().to_string()))
    }

    /// Builds a sweep from a merged vehicle table (paths resolved, as from
    /// [`config::load_table`]); `name` is the vehicle's default name.
    pub fn from_table(name: &str, mut table: toml::Table) -> Result<Self> {
        let spec = take_spec(&mut table)?;
        config::inline_files(&mut table)?;
        let mut base_spec: VehicleSpec = config::from_table(table.clone())?;
        base_spec.sweep = None;
        let base_vehicle = base_spec.build(name, Some(Path::new(".")))?;
        let (grid, parameters) = parse_grid(&spec.axes, &base_spec)?;
        let (constraints, extra) = constraints(spec.constraints.as_deref())?;
        let space = FileDesignSpace::new(
            base_vehicle.name.clone(),
            base_spec,
            base_vehicle.procedure.clone(),
            parameters,
            extra.clone(),
        );
        let mut base_with_extra = base_vehicle.clone();
        base_with_extra.requirements.extend(extra);
        let goals = Goals {
            objectives: spec.objectives,
            constraints,
            max_trace_miss_pct: spec.max_trace_miss_pct,
        };
        let problem = DesignProblem::new(space, &base_with_extra, goals)?;
        let mut sweep = Sweep {
            name: base_vehicle.name,
            problem,
            grid,
            notes: base_vehicle.notes,
            grid_hash: String::new(),
        };
        sweep.grid_hash = sweep.hash(&table)?;
        Ok(sweep)
    }

    /// Stable hash (SHA-256, hex) of the base vehicle table, the grid, the
    /// objectives and the constraints: shards of one grid share it.
    pub fn grid_hash(&self) -> &str {
        &self.grid_hash
    }

    /// The parameter values of design `design_id`.
    pub fn design_values(&self, design_id: u64) -> Vec<f64> {
        self.grid.values(design_id)
    }

    /// The vehicle of design `design_id`.
    pub fn design(&self, design_id: u64) -> Result<Vehicle> {
        self.problem.space.build(&self.design_values(design_id))
    }

    fn hash(&self, base: &toml::Table) -> Result<String> {
        let base_text = toml::to_string(base)
            .map_err(|e| Error::invalid("sweep", format!("cannot hash the vehicle: {e}")))?;
        let text = format!(
            "pevsize sweep grid v1\n{base_text}\n[grid]\n{}objectives = {:?}\nconstraints = {:?}\nmax_trace_miss_pct = {}\n",
            self.grid.canonical(),
            self.problem.objective_names(),
            self.problem.constraints,
            self.problem.max_trace_miss_pct
        );
        let digest = Sha256::digest(text.as_bytes());
        Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
    }
}

/// The constraint names (`None`: all requirements) and the requirements the
/// inline bounds add.
fn constraints(
    specs: Option<&[ConstraintSpec]>,
) -> Result<(Option<Vec<String>>, Vec<crate::requirement::Requirement>)> {
    let Some(specs) = specs else {
        return Ok((None, Vec::new()));
    };
    let mut names = Vec::new();
    let mut extra = Vec::new();
    for (i, c) in specs.iter().enumerate() {
        match c {
            ConstraintSpec::Name(name) => names.push(name.clone()),
            ConstraintSpec::Bound(check) => {
                let requirement = check.requirement(&format!("sweep.constraints[{i}]"))?;
                names.push(requirement.name.clone());
                extra.push(requirement);
            }
        }
    }
    Ok((Some(names), extra))
}

fn take_spec(table: &mut toml::Table) -> Result<SweepSpec> {
    let Some(value) = table.remove(SWEEP_KEY) else {
        return Err(Error::invalid(
            SWEEP_KEY,
            "the vehicle file has no [sweep] table",
        ));
    };
    let toml::Value::Table(sweep) = value else {
        return Err(Error::invalid(SWEEP_KEY, "must be a table"));
    };
    config::from_table(sweep).map_err(|e| match e {
        Error::Invalid { field, message } if field == "file" => Error::invalid(SWEEP_KEY, message),
        Error::Invalid { field, message } => Error::invalid(format!("sweep.{field}"), message),
        other => other,
    })
}

/// The grid of the axes and the parameter each axis sets.
fn parse_grid(specs: &[grid::AxisSpec], base: &VehicleSpec) -> Result<(Grid, Vec<Parameter>)> {
    if specs.is_empty() {
        return Err(Error::invalid("sweep.axes", "name at least one axis"));
    }
    debug_assert!(base
        .battery
        .as_ref()
        .is_none_or(|b| matches!(b.cell, CellSource::Inline(_))));
    let parameters = specs
        .iter()
        .map(|spec| Parameter::resolve(&format!("sweep.axes.{}", spec.path), &spec.path, base))
        .collect::<Result<Vec<_>>>()?;
    let paths: Vec<&String> = specs.iter().map(|a| &a.path).collect();
    problem::reject_repeats("sweep.axes", &paths)?;
    let integer: Vec<bool> = parameters
        .iter()
        .map(|p| p.kind == ValueKind::Integer)
        .collect();
    let grid = Grid::parse(specs, &integer)?;
    for (axis, parameter) in grid.axes.iter().zip(&parameters) {
        if let Some(bad) = axis.float_values().find(|v| !parameter.accepts(*v)) {
            return Err(Error::invalid(
                format!("sweep.axes.{}", axis.path),
                format!("{} cannot take the value {bad}", axis.path),
            ));
        }
    }
    Ok((grid, parameters))
}
