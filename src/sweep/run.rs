//! Evaluating a shard of the grid in parallel (rayon on the current thread
//! pool): each design is rebuilt from the base table with its overrides and
//! evaluated over the shared 4-cycle; per-thread tallies (counts, failures
//! by reason, a running Pareto front) are folded and merged, so memory is
//! bounded by the front, not the grid. Designs go in chunks of
//! [`CHUNK_DESIGNS`] so that every design's row can be streamed in
//! design_id order (`all.csv`) and a cancellation is seen promptly.

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;

use super::output::{number_text, DesignRow, FailureCount, FrontKind, Summary};
use super::pareto::{objective_key, FrontBuilder};
use super::{Shard, Sweep};
use crate::error::{Error, Result};
use crate::metrics::{RequirementCheck, REQUIREMENT_NAMES};
use crate::sim::evaluate::VehicleReport;
use crate::vehicle::Vehicle;

/// Designs per chunk between two streaming points.
pub const CHUNK_DESIGNS: u64 = 4096;

/// Watches a running sweep: progress and cancellation. Called from worker
/// threads; the library never prints.
pub trait Observer: Sync {
    /// One more design is done.
    fn design_done(&self) {}
    /// Whether to stop (checked before every design).
    fn cancelled(&self) -> bool {
        false
    }
}

/// No progress, never cancelled.
impl Observer for () {}

/// A receiver of every design's row, in design_id order (`all.csv`).
pub type RowSink<'a> = &'a mut dyn FnMut(&DesignRow) -> Result<()>;

/// The result of a run: the front (sorted by design_id) and the summary.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Front rows, sorted by design_id.
    pub front: Vec<DesignRow>,
    /// Counts, failures, timing.
    pub summary: Summary,
}

/// Why a design has no place on the front.
type Failure = (String, String);

impl Sweep {
    /// Evaluates the designs of `shard`, sending every row to `sink` when
    /// given. Fails with [`Error::Interrupted`] when the observer cancels.
    pub fn run(
        &self,
        shard: Shard,
        observer: &impl Observer,
        mut sink: Option<RowSink<'_>>,
    ) -> Result<Outcome> {
        let start = Instant::now();
        let range = shard.range(self.grid.size());
        let keep_rows = sink.is_some();
        let mut total = Tally::new(false);
        let mut next = range.start;
        while next < range.end {
            let end = range.end.min(next.saturating_add(CHUNK_DESIGNS));
            let mut part = (next..end)
                .into_par_iter()
                .fold(
                    || Tally::new(keep_rows),
                    |tally, id| self.add_design(tally, id, observer),
                )
                .reduce(|| Tally::new(keep_rows), Tally::merge);
            if observer.cancelled() {
                return Err(Error::Interrupted);
            }
            if let Some(sink) = sink.as_mut() {
                part.rows.sort_by_key(|r| r.design_id);
                part.rows.iter().try_for_each(&mut *sink)?;
                part.rows.clear();
            }
            total = total.merge(part);
            next = end;
        }
        let first = self.summary_template(shard);
        let wall_time_s = start.elapsed().as_secs_f64();
        let cpu_time_s = wall_time_s * rayon::current_num_threads() as f64;
        let (front, summary) = total.finish(first, Some(wall_time_s), cpu_time_s);
        Ok(Outcome { front, summary })
    }

    fn add_design(&self, tally: Tally, design_id: u64, observer: &impl Observer) -> Tally {
        if observer.cancelled() {
            return tally;
        }
        let (row, failure) = self.evaluate_design(design_id);
        observer.design_done();
        tally.add(row, failure)
    }

    /// The row of one design, and why it failed (reason, message) if it did.
    pub fn evaluate_design(&self, design_id: u64) -> (DesignRow, Option<Failure>) {
        let report = self.design(design_id).and_then(|v| self.report(&v));
        let report = match report {
            Ok(report) => report,
            Err(e) => {
                let failure = (failure_reason(&e), e.to_string());
                return (self.row(design_id, None, Some(&failure.0)), Some(failure));
            }
        };
        let undrivable: Vec<&str> = report
            .cycles
            .iter()
            .filter(|(_, c)| !c.drivable)
            .map(|(name, _)| name.as_str())
            .collect();
        let missed: Vec<&str> = report
            .cycles
            .iter()
            .filter(|(_, c)| c.trace_miss_energy_pct > self.max_trace_miss_pct)
            .map(|(name, _)| name.as_str())
            .collect();
        let reason = if !undrivable.is_empty() {
            Some(format!("not drivable: {}", undrivable.join(", ")))
        } else if !missed.is_empty() {
            let limit = self.max_trace_miss_pct;
            Some(format!(
                "misses over {limit} % of the wheel energy: {}",
                missed.join(", ")
            ))
        } else {
            None
        };
        let failure =
            reason.map(|reason| (reason.clone(), format!("design {design_id}: {reason}")));
        let row = self.row(
            design_id,
            Some(&report),
            failure.as_ref().map(|f| f.0.as_str()),
        );
        (row, failure)
    }

    /// The design's report over the shared cycles (or its own, when an axis
    /// changed the scheme or step).
    fn report(&self, vehicle: &Vehicle) -> Result<VehicleReport> {
        let shared = &self.cycles;
        let sim = &vehicle.simulation;
        if sim.scheme == shared.scheme && sim.dt_s == shared.dt_s {
            vehicle.evaluate_on(&shared.cycles)
        } else {
            vehicle.evaluate_on(&vehicle.four_cycle()?)
        }
    }

    fn row(
        &self,
        design_id: u64,
        report: Option<&VehicleReport>,
        failure: Option<&str>,
    ) -> DesignRow {
        let mut record = vec![design_id.to_string()];
        let indices = self.grid.indices(design_id);
        record.extend(self.grid.axes.iter().zip(indices).map(|(a, i)| a.text(i)));
        let metrics: Vec<Option<f64>> = self
            .metrics
            .iter()
            .map(|m| report.and_then(|r| (m.value)(r)))
            .collect();
        record.extend(metrics.iter().map(|v| number_text(*v)));
        let checks = report.and_then(|r| r.requirements.as_ref());
        record.extend(REQUIREMENT_NAMES.iter().map(|name| {
            let pass = checks
                .and_then(|c| c.iter().find(|(n, _)| n == name))
                .map(|(_, c)| c.pass);
            pass.map_or("", |p| if p { "pass" } else { "fail" })
                .to_string()
        }));
        let violation = checks.map(|c| self.violation(c));
        let feasible = failure.is_none() && self.passes(checks);
        record.push(number_text(violation));
        record.push(feasible.to_string());
        record.push(failure.unwrap_or("").to_string());
        DesignRow {
            design_id,
            objectives: self
                .objectives
                .iter()
                .map(|&i| objective_key(metrics[i]))
                .collect(),
            violation: objective_key(violation),
            feasible,
            record,
        }
    }

    /// Σ over the constraints of the shortfall over |target| (a value never
    /// reached counts as +∞).
    fn violation(&self, checks: &[(String, RequirementCheck)]) -> f64 {
        self.constrained(checks)
            .map(|c| match (c.pass, c.margin) {
                (true, _) => 0.0,
                (false, Some(margin)) => (-margin).max(0.0) / c.target.abs().max(f64::MIN_POSITIVE),
                (false, None) => f64::INFINITY,
            })
            .sum()
    }

    fn passes(&self, checks: Option<&Vec<(String, RequirementCheck)>>) -> bool {
        checks.is_some_and(|c| self.constrained(c).all(|c| c.pass))
    }

    fn constrained<'a>(
        &'a self,
        checks: &'a [(String, RequirementCheck)],
    ) -> impl Iterator<Item = &'a RequirementCheck> + 'a {
        checks
            .iter()
            .filter(|(name, _)| self.constraints.contains(name))
            .map(|(_, c)| c)
    }

    fn summary_template(&self, shard: Shard) -> Summary {
        Summary {
            vehicle: self.name.clone(),
            grid_hash: self.grid_hash.clone(),
            shard,
            merged_shards: 0,
            grid_designs: self.grid.size(),
            designs_evaluated: 0,
            designs_feasible: 0,
            designs_failed: 0,
            designs_on_front: 0,
            front: FrontKind::Empty,
            least_violation: None,
            failures: BTreeMap::new(),
            objectives: self.objective_names(),
            constraints: self.constraints.clone(),
            wall_time_s: None,
            designs_per_s: None,
            cpu_time_s: 0.0,
        }
    }
}

/// The reason a design could not be evaluated: the field of a validation
/// error, else the message.
fn failure_reason(error: &Error) -> String {
    match error {
        Error::Invalid { field, .. } => format!("invalid {field}"),
        other => other.to_string(),
    }
}

/// Counts and fronts of a set of designs; merged across threads, chunks
/// and shards.
#[derive(Debug)]
pub(super) struct Tally {
    designs: u64,
    feasible: u64,
    failed: u64,
    failures: BTreeMap<String, FailureCount>,
    front: FrontBuilder<DesignRow>,
    /// While no design is feasible: the least total violation and the
    /// front of the designs that have it.
    least: Option<(f64, FrontBuilder<DesignRow>)>,
    keep_rows: bool,
    rows: Vec<DesignRow>,
}

impl Tally {
    pub(super) fn new(keep_rows: bool) -> Self {
        Tally {
            designs: 0,
            feasible: 0,
            failed: 0,
            failures: BTreeMap::new(),
            front: FrontBuilder::default(),
            least: None,
            keep_rows,
            rows: Vec::new(),
        }
    }

    fn add(mut self, row: DesignRow, failure: Option<Failure>) -> Self {
        self.designs += 1;
        if self.keep_rows {
            self.rows.push(row.clone());
        }
        match failure {
            Some((reason, message)) => {
                self.failed += 1;
                let count = FailureCount {
                    designs: 1,
                    first_design_id: row.design_id,
                    first_message: message,
                };
                add_failure(&mut self.failures, reason, count);
            }
            None if row.feasible => {
                self.feasible += 1;
                self.least = None;
                self.front.push(row);
            }
            None if self.feasible == 0 => self.offer_least(row.violation, [row]),
            None => {}
        }
        self
    }

    fn offer_least(&mut self, violation: f64, rows: impl IntoIterator<Item = DesignRow>) {
        let builder = match &mut self.least {
            Some((least, builder)) if *least == violation => builder,
            Some((least, _)) if *least < violation => return,
            _ => &mut self.least.insert((violation, FrontBuilder::default())).1,
        };
        rows.into_iter().for_each(|r| builder.push(r));
    }

    pub(super) fn merge(mut self, other: Tally) -> Self {
        self.designs += other.designs;
        self.feasible += other.feasible;
        self.failed += other.failed;
        for (reason, count) in other.failures {
            add_failure(&mut self.failures, reason, count);
        }
        self.front = self.front.merge(other.front);
        if self.feasible > 0 {
            self.least = None;
        } else if let Some((violation, builder)) = other.least {
            self.offer_least(violation, builder.finish());
        }
        self.rows.extend(other.rows);
        self
    }

    /// The tally of a shard's output read back (its front only).
    pub(super) fn from_shard(summary: Summary, rows: Vec<DesignRow>) -> Self {
        let mut tally = Tally::new(false);
        tally.designs = summary.designs_evaluated;
        tally.feasible = summary.designs_feasible;
        tally.failed = summary.designs_failed;
        tally.failures = summary.failures;
        match (summary.front, summary.least_violation) {
            (FrontKind::Feasible, _) => rows.into_iter().for_each(|r| tally.front.push(r)),
            (FrontKind::LeastViolation, Some(v)) => tally.offer_least(v, rows),
            _ => {}
        }
        tally
    }

    /// The front and the summary (`template` gives the fixed fields; the
    /// wall time is a run's, `None` for a merge).
    pub(super) fn finish(
        self,
        template: Summary,
        wall_time_s: Option<f64>,
        cpu_time_s: f64,
    ) -> (Vec<DesignRow>, Summary) {
        let (kind, least_violation, front) = match self.least {
            _ if self.feasible > 0 => (FrontKind::Feasible, None, self.front.finish()),
            Some((v, builder)) => (FrontKind::LeastViolation, Some(v), builder.finish()),
            None => (FrontKind::Empty, None, Vec::new()),
        };
        let summary = Summary {
            designs_evaluated: self.designs,
            designs_feasible: self.feasible,
            designs_failed: self.failed,
            designs_on_front: front.len() as u64,
            front: kind,
            least_violation,
            failures: self.failures,
            wall_time_s,
            designs_per_s: wall_time_s.map(|t| self.designs as f64 / t.max(1e-9)),
            cpu_time_s,
            ..template
        };
        (front, summary)
    }
}

fn add_failure(failures: &mut BTreeMap<String, FailureCount>, reason: String, count: FailureCount) {
    match failures.get_mut(&reason) {
        Some(existing) => existing.merge(count),
        None => {
            failures.insert(reason, count);
        }
    }
}
