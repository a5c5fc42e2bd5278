//! Design sweeps (MODEL.md §17): a `[sweep]` table in a vehicle file turns
//! it into a grid of designs, each a whole vehicle rebuilt from the base
//! file with the swept fields overridden, evaluated over the shared 4-cycle
//! and kept when it is on the Pareto front of the feasible designs.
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
//! [`grid`] parses the axes and numbers the designs, [`metrics`] names what
//! can be minimised, [`pareto`] filters fronts, [`run`] evaluates a shard in
//! parallel and [`output`] writes and merges the CSV rows.
//!
//! ```no_run
//! use pevsize::sweep::{Shard, Sweep};
//!
//! let sweep = Sweep::from_file("vehicles/hrv.toml".as_ref()).unwrap();
//! let outcome = sweep.run(Shard::WHOLE, &(), None).unwrap();
//! println!("{} designs on the front", outcome.front.len());
//! ```

pub mod grid;
pub mod metrics;
pub mod output;
pub mod pareto;
pub mod run;

use std::path::Path;

use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::config;
use crate::error::{Error, Result};
use crate::kinematics::Scheme;
use crate::metrics::REQUIREMENT_NAMES;
use crate::sim::PreparedCycle;
use crate::vehicle::Vehicle;

pub use grid::{Axis, AxisValues, Grid, Shard};
pub use metrics::{Metric, METRICS};
pub use output::{DesignRow, FailureCount, FrontKind, Summary};
pub use run::{Observer, Outcome};

/// Key of the sweep table in a vehicle file.
pub const SWEEP_KEY: &str = "sweep";

/// The `[sweep]` table, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    axes: Vec<grid::AxisSpec>,
    objectives: Vec<String>,
    constraints: Option<Vec<String>>,
    /// A design missing more of a cycle's wheel energy than this, %, cannot
    /// follow the cycle (a counted failure).
    #[serde(default = "default_max_trace_miss_pct")]
    max_trace_miss_pct: f64,
}

fn default_max_trace_miss_pct() -> f64 {
    DEFAULT_MAX_TRACE_MISS_PCT
}

/// Default share of a cycle's wheel energy a feasible design may miss, %.
pub const DEFAULT_MAX_TRACE_MISS_PCT: f64 = 5.0;

/// A sweep ready to run: the base vehicle table, the grid, the metrics and
/// objectives, and the 4-cycle prepared once for every design.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The base vehicle's name (every design's name).
    name: String,
    base: toml::Table,
    paths: Vec<Vec<String>>,
    /// The design grid.
    pub grid: Grid,
    /// The metrics of this vehicle, in column order.
    pub metrics: Vec<Metric>,
    objectives: Vec<usize>,
    /// Requirement names a feasible design must pass.
    pub constraints: Vec<String>,
    /// Largest share of a cycle's wheel energy a design may miss, %.
    pub max_trace_miss_pct: f64,
    cycles: SharedCycles,
    grid_hash: String,
}

/// The 4-cycle prepared for one scheme and step.
#[derive(Debug, Clone)]
struct SharedCycles {
    scheme: Scheme,
    dt_s: Option<f64>,
    cycles: Vec<PreparedCycle>,
}

impl SharedCycles {
    fn of(vehicle: &Vehicle) -> Result<Self> {
        Ok(SharedCycles {
            scheme: vehicle.simulation.scheme,
            dt_s: vehicle.simulation.dt_s,
            cycles: vehicle.four_cycle()?,
        })
    }
}

impl Sweep {
    /// Loads a vehicle file (following `extends`) and its `[sweep]` table.
    pub fn from_file(path: &Path) -> Result<Self> {
        let table = config::load_table(path)?;
        Self::from_table(&config::file_stem(path), table)
            .map_err(|e| e.in_file(path.display().to_string()))
    }

    /// Builds a sweep from a merged vehicle table (paths resolved, as from
    /// [`config::load_table`]); `name` is the vehicle's default name.
    pub fn from_table(name: &str, mut table: toml::Table) -> Result<Self> {
        let spec = take_spec(&mut table)?;
        inline_cell_files(&mut table)?;
        let base_vehicle = Vehicle::from_table(name, table.clone())?;
        let grid = parse_grid(&spec.axes, &table)?;
        let metrics = metrics::available(&table);
        let objectives = metrics::objective_indices(&metrics, &spec.objectives)?;
        let constraints = spec
            .constraints
            .unwrap_or_else(|| REQUIREMENT_NAMES.map(String::from).to_vec());
        metrics::check_constraints(&constraints)?;
        crate::error::require_non_negative("sweep.max_trace_miss_pct", spec.max_trace_miss_pct)?;
        let cycles = SharedCycles::of(&base_vehicle)?;
        let mut sweep = Sweep {
            name: base_vehicle.name.clone(),
            paths: grid.axes.iter().map(|a| split_path(&a.path)).collect(),
            base: table,
            grid,
            metrics,
            objectives,
            constraints,
            max_trace_miss_pct: spec.max_trace_miss_pct,
            cycles,
            grid_hash: String::new(),
        };
        sweep.check_axis_types()?;
        sweep.grid_hash = sweep.hash()?;
        Ok(sweep)
    }

    /// Stable hash (SHA-256, hex) of the base vehicle table, the grid, the
    /// objectives and the constraints: shards of one grid share it.
    pub fn grid_hash(&self) -> &str {
        &self.grid_hash
    }

    /// Names of the objectives, in order.
    pub fn objective_names(&self) -> Vec<String> {
        self.objectives
            .iter()
            .map(|&i| self.metrics[i].name.to_string())
            .collect()
    }

    /// The vehicle table of design `design_id`: the base with the overrides.
    pub fn design_table(&self, design_id: u64) -> toml::Table {
        let mut table = self.base.clone();
        for ((axis, path), index) in self
            .grid
            .axes
            .iter()
            .zip(&self.paths)
            .zip(self.grid.indices(design_id))
        {
            set_field(&mut table, path, axis.toml_value(index));
        }
        table
    }

    /// The vehicle of design `design_id`.
    pub fn design(&self, design_id: u64) -> Result<Vehicle> {
        Vehicle::from_table(&self.name, self.design_table(design_id))
    }

    /// An axis whose type does not fit its field (a string field, a real
    /// value on an integer field absent from the file, a misspelt key) is
    /// an error of the sweep, not a failed design: design 0 shows it.
    fn check_axis_types(&self) -> Result<()> {
        if self.grid.size() == 0 {
            return Ok(());
        }
        match self.design(0) {
            Err(Error::Invalid { field, message })
                if self.grid.axes.iter().any(|a| a.path == field)
                    && (message.starts_with("unknown field")
                        || message.starts_with("invalid type")) =>
            {
                Err(Error::invalid(format!("sweep.axes.{field}"), message))
            }
            _ => Ok(()),
        }
    }

    fn hash(&self) -> Result<String> {
        let base_text = toml::to_string(&self.base)
            .map_err(|e| Error::invalid("sweep", format!("cannot hash the vehicle: {e}")))?;
        let text = format!(
            "pevsize sweep grid v1\n{base_text}\n[grid]\n{}objectives = {:?}\nconstraints = {:?}\nmax_trace_miss_pct = {}\n",
            self.grid.canonical(),
            self.objective_names(),
            self.constraints,
            self.max_trace_miss_pct
        );
        let digest = Sha256::digest(text.as_bytes());
        Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
    }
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

/// Replaces cell-file paths by the files' tables, so that no design reads a
/// file (and the grid hash covers the cell's contents, not its path).
fn inline_cell_files(table: &mut toml::Table) -> Result<()> {
    let Some(toml::Value::Table(battery)) = table.get_mut("battery") else {
        return Ok(());
    };
    let Some(toml::Value::String(path)) = battery.get("cell") else {
        return Ok(());
    };
    let text = config::read_text_for("battery.cell", "cell file", Path::new(path))?;
    let cell = config::parse_table(&text)
        .map_err(|e| Error::invalid("battery.cell", format!("cell file {path}: {e}")))?;
    battery.insert("cell".into(), toml::Value::Table(cell));
    Ok(())
}

fn parse_grid(specs: &[grid::AxisSpec], table: &toml::Table) -> Result<Grid> {
    if specs.is_empty() {
        return Err(Error::invalid("sweep.axes", "name at least one axis"));
    }
    let integer = specs
        .iter()
        .map(|a| is_integer_axis(table, a))
        .collect::<Result<Vec<_>>>()?;
    let paths: Vec<&String> = specs.iter().map(|a| &a.path).collect();
    reject_repeats("sweep.axes", &paths)?;
    Grid::parse(specs, &integer)
}

fn split_path(path: &str) -> Vec<String> {
    path.split('.').map(String::from).collect()
}

/// Whether the axis is an integer one: the field's TOML type in the vehicle
/// file, or (for a field left at its default) the type of the values given.
fn is_integer_axis(table: &toml::Table, axis: &grid::AxisSpec) -> Result<bool> {
    let field = format!("sweep.axes.{}", axis.path);
    let parts = split_path(&axis.path);
    let Some((leaf, parents)) = parts
        .split_last()
        .filter(|_| parts.iter().all(|p| !p.is_empty()))
    else {
        return Err(Error::invalid(field, "is not a dotted field path"));
    };
    let mut node = table;
    for (depth, part) in parents.iter().enumerate() {
        node = match node.get(part) {
            Some(toml::Value::Table(t)) => t,
            _ => {
                let prefix = parts[..=depth].join(".");
                return Err(Error::invalid(
                    field,
                    format!("unknown path: the vehicle has no [{prefix}] table"),
                ));
            }
        };
    }
    match node.get(leaf) {
        Some(toml::Value::Integer(_)) => Ok(true),
        Some(toml::Value::Float(_)) => Ok(false),
        Some(other) => Err(Error::invalid(
            field,
            format!("is not a numeric field (it is a {})", other.type_str()),
        )),
        None => Ok(axis.written_as_integers()),
    }
}

fn set_field(table: &mut toml::Table, path: &[String], value: toml::Value) {
    let Some((leaf, parents)) = path.split_last() else {
        return;
    };
    let mut node = table;
    for part in parents {
        match node.get_mut(part) {
            Some(toml::Value::Table(t)) => node = t,
            _ => return,
        }
    }
    node.insert(leaf.clone(), value);
}

/// Rejects a list that names the same thing twice, naming the first value
/// met again. Sorts a copy of the indices (n log n, not n²); the values are
/// finite numbers or strings, so `partial_cmp` is a total order on them.
fn reject_repeats<T: std::fmt::Display + PartialOrd>(field: &str, values: &[T]) -> Result<()> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    // Stable: equal values stay in list order, so w[1] is a repeat.
    order.sort_by(|&a, &b| {
        values[a]
            .partial_cmp(&values[b])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let first_repeat = order
        .windows(2)
        .filter(|w| values[w[0]] == values[w[1]])
        .map(|w| w[1])
        .min();
    match first_repeat {
        Some(i) => Err(Error::invalid(
            field,
            format!("`{}` is listed twice", values[i]),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        static COMPARISONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    /// A number that counts how often it is compared.
    #[derive(Debug)]
    struct Counted(i64);

    impl PartialEq for Counted {
        fn eq(&self, other: &Self) -> bool {
            COMPARISONS.with(|c| c.set(c.get() + 1));
            self.0 == other.0
        }
    }

    impl PartialOrd for Counted {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            COMPARISONS.with(|c| c.set(c.get() + 1));
            self.0.partial_cmp(&other.0)
        }
    }

    impl std::fmt::Display for Counted {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            self.0.fmt(f)
        }
    }

    #[test]
    fn the_repeat_check_is_not_quadratic() {
        let n = 4096;
        let values: Vec<Counted> = (0..n).rev().map(Counted).collect();
        COMPARISONS.with(|c| c.set(0));
        assert!(reject_repeats("f", &values).is_ok());
        let comparisons = COMPARISONS.with(|c| c.get());
        // n log2 n is 49 152; checking each value against those before it,
        // n²/2, is 8 386 560.
        assert!(comparisons < 8 * 49_152, "{comparisons} comparisons");
    }

    #[test]
    fn repeats_are_found_in_n_log_n_and_the_first_is_named() {
        let err = reject_repeats("f", &[3, 1, 2, 1, 3])
            .unwrap_err()
            .to_string();
        assert_eq!(err, "f: `1` is listed twice");
        let err = reject_repeats("f", &[0.5, -0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert_eq!(err, "f: `0` is listed twice");
        let many: Vec<i64> = (0..200_000).map(|i| (i * 7919) % 200_003).collect();
        assert!(reject_repeats("f", &many).is_ok());
    }
}
