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
pub fn number_text(value: Option<f64>) -> String {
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
    /// back exactly (they were written in shortest round-trip form).
    pub fn row(&self, record: &csv::StringRecord) -> Result<DesignRow> {
        let bad = |what: &str| {
            Error::invalid(
                "front.csv",
                format!("bad {what} in row {:?}", record.iter().collect::<Vec<_>>()),
            )
        };
        if record.len() != self.header().len() {
            return Err(bad("number of fields"));
        }
        let field = |i: usize| record.get(i).unwrap_or("");
        let number = |i: usize| -> Result<Option<f64>> {
            match field(i) {
                "" => Ok(None),
                text => text
                    .parse()
                    .map(Some)
                    .map_err(|_| bad(&format!("number `{text}`"))),
            }
        };
        let design_id = field(0).parse().map_err(|_| bad(DESIGN_ID))?;
        let (p, m, r) = (
            self.parameters.len(),
            self.metrics.len(),
            self.requirements.len(),
        );
        let values = (1..=p)
            .map(|i| number(i)?.ok_or_else(|| bad("parameter value")))
            .collect::<Result<_>>()?;
        let metrics = (1 + p..1 + p + m).map(number).collect::<Result<_>>()?;
        let requirements = (1 + p + m..1 + p + m + r)
            .map(|i| match field(i) {
                "pass" => Ok(Some(true)),
                "fail" => Ok(Some(false)),
                "" => Ok(None),
                _ => Err(bad("requirement outcome")),
            })
            .collect::<Result<_>>()?;
        let tail = 1 + p + m + r;
        let feasible = match field(tail + 1) {
            "true" => true,
            "false" => false,
            _ => return Err(bad(FEASIBLE)),
        };
        let failure = (!field(tail + 2).is_empty()).then(|| Failure {
            reason: field(tail + 2).to_string(),
            message: String::new(),
            evaluated: true,
        });
        let evaluation = Evaluation {
            metrics,
            requirements,
            violation: number(tail)?,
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
    /// The columns of the rows.
    pub layout: Layout,
    /// Requirement names used as constraints.
    pub constraints: Vec<String>,
    /// Wall time, s (summed over the shards of a merge).
    pub wall_time_s: f64,
    /// Designs evaluated per second of wall time.
    pub designs_per_s: f64,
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
/// counts (and wall time) are the shards' sums. Fails unless every shard
/// 0..N of the same grid hash is given exactly once.
pub fn merge(parts: Vec<ShardFront>) -> Result<(Vec<DesignRow>, Summary)> {
    let first = parts
        .first()
        .ok_or_else(|| Error::invalid("shards", "no shard outputs given"))?
        .summary
        .clone();
    check_shards(&parts, &first)?;
    let merged_shards = parts.len() as u64;
    let (mut tally, mut wall_time_s) = (Tally::new(false), 0.0);
    for part in parts {
        wall_time_s += part.summary.wall_time_s;
        tally = tally.merge(Tally::from_shard(part.summary, part.rows));
    }
    let (front, mut summary) = tally.finish(first, wall_time_s);
    summary.merged_shards = merged_shards;
    Ok((front, summary))
}

fn check_shards(parts: &[ShardFront], first: &Summary) -> Result<()> {
    let count = first.shard.count;
    let mut seen: Vec<Option<&str>> = vec![None; count as usize];
    for part in parts {
        let s = &part.summary;
        if s.grid_hash != first.grid_hash {
            return Err(Error::invalid(
                "grid_hash",
                format!(
                    "{} is a shard of another grid ({}) than {} ({})",
                    part.source, s.grid_hash, parts[0].source, first.grid_hash
                ),
            ));
        }
        if s.shard.count != count || s.shard.index >= count {
            return Err(Error::invalid(
                "shard",
                format!("{} is shard {}, not one of {count}", part.source, s.shard),
            ));
        }
        let slot = &mut seen[s.shard.index as usize];
        if let Some(other) = slot.replace(&part.source) {
            return Err(Error::invalid(
                "shard",
                format!(
                    "shard {} is given twice: {other} and {}",
                    s.shard, part.source
                ),
            ));
        }
    }
    match seen.iter().position(Option::is_none) {
        Some(missing) => Err(Error::invalid(
            "shard",
            format!("shard {missing}/{count} is missing"),
        )),
        None => Ok(()),
    }
}
