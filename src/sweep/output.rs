//! What a sweep writes: one CSV row per design, the run summary, and the
//! merge of shard outputs.
//!
//! Rows hold numbers; this module alone turns them into text and back.
//! Columns, in order: `design_id`; every swept field under its dotted path;
//! every metric of the problem (names with units, `crate::metrics`);
//! `req_<requirement>` = `pass`/`fail` for every requirement of the vehicle;
//! `total_violation` — Σ over the constraints of the shortfall over
//! |target| (0 when all pass, `inf` when a value is never reached);
//! `feasible`; `failure` — why a design could not be evaluated or follow a
//! cycle. Numbers are Rust's shortest round-trip form, so the same design
//! prints the same bytes whatever the threads or shards, and parses back to
//! the same value. A missing value is an empty cell.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::bounds::AxisBounds;
use super::pareto::{objective_key, Candidate};
use super::problem::{Evaluation, Failure};
use super::run::Tally;
use super::shards::{self, cell_number, quoted, Coverage};
use super::{Shard, Sweep};
use crate::error::{Error, Result};

/// Name of the design-id column.
pub const DESIGN_ID: &str = "design_id";
/// Name of the total-violation column.
pub const TOTAL_VIOLATION: &str = "total_violation";
/// Name of the feasibility column.
pub const FEASIBLE: &str = "feasible";
/// Name of the failure-reason column.
pub const FAILURE: &str = "failure";

/// One design: its parameter values and evaluation, and what the Pareto
/// filter compares.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRow {
    /// The design's id.
    pub design_id: u64,
    /// Its parameter values, one per axis.
    pub values: Vec<f64>,
    /// Its evaluation.
    pub evaluation: Evaluation,
    /// Objective keys (see [`objective_key`]).
    pub objectives: Vec<f64>,
    /// Total normalised constraint violation key (0 when feasible).
    pub violation: f64,
}

impl DesignRow {
    /// The row of design `design_id` with parameter values `values`,
    /// evaluated as `evaluation`, for objectives at `objectives` in its
    /// metrics.
    pub fn new(
        design_id: u64,
        values: Vec<f64>,
        evaluation: Evaluation,
        objectives: &[usize],
    ) -> Self {
        DesignRow {
            design_id,
            values,
            objectives: objectives
                .iter()
                .map(|&i| objective_key(evaluation.metrics[i]))
                .collect(),
            violation: objective_key(evaluation.violation),
            evaluation,
        }
    }

    /// Whether the design is feasible.
    pub fn feasible(&self) -> bool {
        self.evaluation.feasible
    }

    /// The CSV fields, in [`Layout::header`] order.
    pub fn record(&self) -> Vec<String> {
        let e = &self.evaluation;
        let mut record = Vec::with_capacity(4 + self.values.len() + e.metrics.len());
        record.push(self.design_id.to_string());
        record.extend(self.values.iter().map(|v| v.to_string()));
        record.extend(e.metrics.iter().map(|v| number_text(*v)));
        record.extend(e.requirements.iter().map(|r| {
            match r {
                Some(true) => "pass",
                Some(false) => "fail",
                None => "",
            }
            .to_string()
        }));
        record.push(number_text(e.violation));
        record.push(e.feasible.to_string());
        record.push(
            e.failure
                .as_ref()
                .map_or(String::new(), |f| f.reason.clone()),
        );
        record
    }
}

impl Candidate for DesignRow {
    fn design_id(&self) -> u64 {
        self.design_id
    }

    fn objectives(&self) -> &[f64] {
        &self.objectives
    }
}

/// A number as CSV text: shortest round-trip form, empty when missing.
pub(crate) fn number_text(value: Option<f64>) -> String {
    value.map_or_else(String::new, |v| v.to_string())
}

/// The columns of a sweep's rows: `design_id`, the parameters, the metrics,
/// `req_<requirement>` per requirement, `total_violation`, `feasible`,
/// `failure`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    /// Parameter (axis) paths.
    pub parameters: Vec<String>,
    /// Metric names.
    pub metrics: Vec<String>,
    /// Requirement names.
    pub requirements: Vec<String>,
    /// Positions of the objectives in `metrics`.
    pub objectives: Vec<usize>,
}

impl Layout {
    /// The layout of `sweep`'s rows.
    pub fn of(sweep: &Sweep) -> Self {
        let p = &sweep.problem;
        Layout {
            parameters: sweep.grid.axes.iter().map(|a| a.path.clone()).collect(),
            metrics: p.metrics.iter().map(|m| m.name.clone()).collect(),
            requirements: p.requirements.clone(),
            objectives: p.objectives.clone(),
        }
    }

    /// The CSV header.
    pub fn header(&self) -> Vec<String> {
        let mut columns = vec![DESIGN_ID.to_string()];
        columns.extend(self.parameters.iter().cloned());
        columns.extend(self.metrics.iter().cloned());
        columns.extend(self.requirements.iter().map(|r| format!("req_{r}")));
        columns.extend([TOTAL_VIOLATION, FEASIBLE, FAILURE].map(String::from));
        columns
    }

    /// The design of a CSV record read back from a front file; numbers parse
    /// back exactly (they were written in shortest round-trip form). Every
    /// number must be empty or a number (metrics and `total_violation` may
    /// be `inf`, never NaN; parameter values finite), `req_` cells `pass`,
    /// `fail` or empty, and `feasible` `true` or `false`.
    pub fn row(&self, record: &csv::StringRecord) -> Result<DesignRow> {
        let width = self.header().len();
        if record.len() != width {
            return Err(Error::invalid(
                "front.csv",
                format!("a row has {} fields, the header {width}", record.len()),
            ));
        }
        let field = |i: usize| record.get(i).unwrap_or("");
        let design_id: u64 = field(0).parse().map_err(|_| {
            Error::invalid(
                "front.csv",
                format!("design_id {} is not a design number", quoted(field(0))),
            )
        })?;
        let bad = |column: &str, problem: String| {
            Error::invalid(format!("front.csv: design {design_id}: {column}"), problem)
        };
        let header = self.header();
        let number = |i: usize, infinite_ok: bool| {
            cell_number(field(i), infinite_ok).map_err(|p| bad(&header[i], p))
        };
        let (p, m, r) = (
            self.parameters.len(),
            self.metrics.len(),
            self.requirements.len(),
        );
        let values = (1..=p)
            .map(|i| number(i, false)?.ok_or_else(|| bad(&header[i], "is empty".into())))
            .collect::<Result<_>>()?;
        let metrics = (1 + p..1 + p + m)
            .map(|i| number(i, true))
            .collect::<Result<_>>()?;
        let requirements = (1 + p + m..1 + p + m + r)
            .map(|i| match field(i) {
                "pass" => Ok(Some(true)),
                "fail" => Ok(Some(false)),
                "" => Ok(None),
                other => Err(bad(
                    &header[i],
                    format!("{} is neither pass nor fail", quoted(other)),
                )),
            })
            .collect::<Result<_>>()?;
        let tail = 1 + p + m + r;
        let feasible = match field(tail + 1) {
            "true" => true,
            "false" => false,
            other => {
                return Err(bad(
                    FEASIBLE,
                    format!("{} is neither true nor false", quoted(other)),
                ))
            }
        };
        let failure = (!field(tail + 2).is_empty()).then(|| Failure {
            reason: field(tail + 2).to_string(),
            message: String::new(),
            evaluated: true,
        });
        let evaluation = Evaluation {
            metrics,
            requirements,
            violation: number(tail, true)?,
            feasible,
            failure,
        };
        Ok(DesignRow::new(
            design_id,
            values,
            evaluation,
            &self.objectives,
        ))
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
#[non_exhaustive]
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
#[non_exhaustive]
pub struct Summary {
    /// Vehicle name.
    pub vehicle: String,
    /// The test procedure every design was evaluated under (a preset's
    /// name, or `custom` for the file's own list).
    #[serde(default)]
    pub procedure: String,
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
    /// The columns of the rows.
    pub layout: Layout,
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
    /// Per axis, the front designs at its lowest and highest value.
    #[serde(default)]
    pub front_at_bounds: Vec<AxisBounds>,
    /// The command line that wrote this output (set by the caller).
    #[serde(default)]
    pub command: Option<String>,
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
