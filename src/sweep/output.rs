//! What a sweep writes: one CSV row per design, the run summary, and the
//! merge of shard outputs.
//!
//! Columns, in order: `design_id`; every swept field under its dotted path;
//! every metric of the vehicle (names with units, [`super::METRICS`]);
//! `req_<requirement>` = `pass`/`fail` for every requirement of MODEL.md
//! §15; `total_violation` — Σ over the constraints of the shortfall over
//! |target| (0 when all pass, `inf` when a value is never reached);
//! `feasible`; `failure` — why a design could not be evaluated (only in
//! `all.csv`). Numbers are Rust's shortest round-trip form, so the same
//! design prints the same bytes whatever the threads or shards, and parses
//! back to the same value. A missing value is an empty cell.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::pareto::{objective_key, Candidate};
use super::run::Tally;
use super::shards::{self, cell_number, quoted, Coverage};
use super::{Shard, Sweep};
use crate::error::{Error, Result};
use crate::metrics::REQUIREMENT_NAMES;

/// Name of the design-id column.
pub const DESIGN_ID: &str = "design_id";
/// Name of the total-violation column.
pub const TOTAL_VIOLATION: &str = "total_violation";
/// Name of the feasibility column.
pub const FEASIBLE: &str = "feasible";
/// Name of the failure-reason column.
pub const FAILURE: &str = "failure";

/// One design: its CSV record and what the Pareto filter needs.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRow {
    /// The design's id.
    pub design_id: u64,
    /// Objective keys (see [`objective_key`]).
    pub objectives: Vec<f64>,
    /// Total normalised constraint violation (0 when feasible).
    pub violation: f64,
    /// Whether every constraint passes.
    pub feasible: bool,
    /// The CSV fields, in [`header`] order.
    pub record: Vec<String>,
}

impl Candidate for DesignRow {
    fn design_id(&self) -> u64 {
        self.design_id
    }

    fn objectives(&self) -> &[f64] {
        &self.objectives
    }
}

/// The CSV header of a sweep's rows.
pub fn header(sweep: &Sweep) -> Vec<String> {
    let mut columns = vec![DESIGN_ID.to_string()];
    columns.extend(sweep.grid.axes.iter().map(|a| a.path.clone()));
    columns.extend(sweep.metrics.iter().map(|m| m.name.to_string()));
    columns.extend(REQUIREMENT_NAMES.iter().map(|r| format!("req_{r}")));
    columns.extend([TOTAL_VIOLATION, FEASIBLE, FAILURE].map(String::from));
    columns
}

/// A number as CSV text: shortest round-trip form, empty when missing.
pub fn number_text(value: Option<f64>) -> String {
    value.map_or_else(String::new, |v| v.to_string())
}

/// Where the front columns are in a header.
#[derive(Debug, Clone)]
pub struct Columns {
    width: usize,
    design_id: usize,
    objectives: Vec<(usize, String)>,
    violation: usize,
    feasible: usize,
    /// Every numeric column but `design_id`: swept fields and metrics.
    numbers: Vec<(usize, String)>,
}

impl Columns {
    /// Finds the columns the front needs in `header`.
    pub fn find(header: &[String], objectives: &[String]) -> Result<Self> {
        let at = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| Error::invalid("front.csv", format!("has no `{name}` column")))
        };
        let numbers = header
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, h)| {
                !h.starts_with("req_")
                    && ![TOTAL_VIOLATION, FEASIBLE, FAILURE].contains(&h.as_str())
            })
            .map(|(i, h)| (i, h.clone()))
            .collect();
        Ok(Columns {
            width: header.len(),
            design_id: at(DESIGN_ID)?,
            objectives: objectives
                .iter()
                .map(|o| Ok((at(o)?, o.clone())))
                .collect::<Result<_>>()?,
            violation: at(TOTAL_VIOLATION)?,
            feasible: at(FEASIBLE)?,
            numbers,
        })
    }

    /// The design of a CSV record read back from a front file. Every
    /// number must be empty or finite (`total_violation` may be `inf`), and
    /// `feasible` `true` or `false`.
    pub fn row(&self, record: Vec<String>) -> Result<DesignRow> {
        if record.len() != self.width {
            return Err(Error::invalid(
                "front.csv",
                format!(
                    "a row has {} fields, the header {}",
                    record.len(),
                    self.width
                ),
            ));
        }
        let text = |i: usize| record[i].as_str();
        let design_id = text(self.design_id).parse().map_err(|_| {
            Error::invalid(
                "front.csv",
                format!(
                    "design_id {} is not a design number",
                    quoted(text(self.design_id))
                ),
            )
        })?;
        let bad = |column: &str, problem: String| {
            Error::invalid(format!("front.csv: design {design_id}: {column}"), problem)
        };
        for (i, name) in &self.numbers {
            cell_number(text(*i), false).map_err(|p| bad(name, p))?;
        }
        let objectives = self
            .objectives
            .iter()
            .map(|(i, name)| {
                let value = cell_number(text(*i), false).map_err(|p| bad(name, p))?;
                Ok(objective_key(value))
            })
            .collect::<Result<_>>()?;
        let violation =
            cell_number(text(self.violation), true).map_err(|p| bad(TOTAL_VIOLATION, p))?;
        let feasible = match text(self.feasible) {
            "true" => true,
            "false" => false,
            other => {
                return Err(bad(
                    FEASIBLE,
                    format!("{} is neither true nor false", quoted(other)),
                ))
            }
        };
        Ok(DesignRow {
            design_id,
            objectives,
            violation: objective_key(violation),
            feasible,
            record,
        })
    }
}

/// Which designs the front holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrontKind {
    /// The Pareto front of the feasible designs.
    Feasible,
    /// No design is feasible: the front of the designs with the smallest
    /// total normalised violation (flagged).
    LeastViolation,
    /// No design could be evaluated.
    Empty,
}

/// Designs that failed for one reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureCount {
    /// How many.
    pub designs: u64,
    /// The first of them.
    pub first_design_id: u64,
    /// Its error message.
    pub first_message: String,
}

impl FailureCount {
    /// Adds the failures of `other` (the same reason).
    pub fn merge(&mut self, other: FailureCount) {
        self.designs += other.designs;
        if other.first_design_id < self.first_design_id {
            self.first_design_id = other.first_design_id;
            self.first_message = other.first_message;
        }
    }
}

/// The run summary (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Vehicle name.
    pub vehicle: String,
    /// Hash of the grid and base vehicle ([`Sweep::grid_hash`]).
    pub grid_hash: String,
    /// The shard evaluated (0/1 for a whole grid or a merge).
    pub shard: Shard,
    /// Number of shards merged into this summary (0: a run).
    pub merged_shards: u64,
    /// Designs in the whole grid.
    pub grid_designs: u64,
    /// Designs evaluated (this shard's range).
    pub designs_evaluated: u64,
    /// Designs that pass every constraint.
    pub designs_feasible: u64,
    /// Designs that could not be built or cannot follow a cycle.
    pub designs_failed: u64,
    /// Designs on the written front.
    pub designs_on_front: u64,
    /// What the front holds.
    pub front: FrontKind,
    /// The smallest total violation, when no design is feasible.
    pub least_violation: Option<f64>,
    /// Failed designs by reason.
    pub failures: BTreeMap<String, FailureCount>,
    /// Objective metric names (minimised).
    pub objectives: Vec<String>,
    /// Requirement names used as constraints.
    pub constraints: Vec<String>,
    /// Wall time of a run, s (`None` for a merge: its shards ran apart).
    pub wall_time_s: Option<f64>,
    /// Designs evaluated per second of a run's wall time (`None` for a
    /// merge).
    pub designs_per_s: Option<f64>,
    /// Processor time, CPU-seconds: a run's wall time × its worker threads,
    /// summed over the shards of a merge.
    pub cpu_time_s: f64,
}

/// One shard's output, read back for a merge.
#[derive(Debug, Clone)]
pub struct ShardFront {
    /// Where it came from (for messages).
    pub source: String,
    /// Its summary.
    pub summary: Summary,
    /// Its front rows.
    pub rows: Vec<DesignRow>,
}

/// The front of the union of all N shards of one grid, with a summary whose
/// counts (and CPU time) are the shards' sums. Fails unless every shard
/// 0..N of the same grid hash is given exactly once, each with a front
/// consistent with its summary.
pub fn merge(parts: Vec<ShardFront>) -> Result<(Vec<DesignRow>, Summary)> {
    check_shards(&parts)?;
    let first = parts[0].summary.clone();
    let merged_shards = parts.len() as u64;
    let (mut tally, mut cpu_time_s) = (Tally::new(false), 0.0);
    for part in parts {
        cpu_time_s += part.summary.cpu_time_s;
        tally = tally.merge(Tally::from_shard(part.summary, part.rows));
    }
    let (front, mut summary) = tally.finish(first, None, cpu_time_s);
    summary.merged_shards = merged_shards;
    Ok((front, summary))
}

fn check_shards(parts: &[ShardFront]) -> Result<()> {
    let coverage = Coverage::of(parts)?;
    if !coverage.is_complete() {
        return Err(Error::invalid("shard", coverage.to_string()));
    }
    parts.iter().try_for_each(shards::check_rows)
}
