//! The grid solver: a shard of the grid evaluated in parallel (rayon on the
//! current thread pool), each design through [`DesignProblem::evaluate`];
//! per-thread tallies (counts, failures by reason, a running Pareto front)
//! are folded and merged, so memory is bounded by the front, not the grid.
//! Designs go in chunks of 4096 so that every design's row can be streamed
//! in design_id order (`all.csv`) and a cancellation is seen promptly.

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;

use super::bounds::{front_at_bounds, AxisBounds};
use super::output::{DesignRow, FailureCount, FrontKind, Layout, Summary};
use super::pareto::FrontBuilder;
use super::problem::DesignProblem;
use super::{Shard, Sweep};
use crate::error::{Error, Result};

/// Designs per chunk between two streaming points.
pub(crate) const CHUNK_DESIGNS: u64 = 4096;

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
        evaluate_point(&self.problem, design_id, self.design_values(design_id))
    }

    fn summary_template(&self, shard: Shard) -> Summary {
        Summary {
            vehicle: self.name.clone(),
            procedure: self.problem.procedure().name.clone(),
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
            objectives: self.problem.objective_names(),
            layout: Layout::of(self),
            constraints: self.problem.constraints.clone(),
            wall_time_s: None,
            designs_per_s: None,
            cpu_time_s: 0.0,
            front_at_bounds: self.grid.axes.iter().map(AxisBounds::of).collect(),
            command: None,
        }
    }
}

/// Evaluates design `design_id` at parameter values `values`: its row,
/// and why it failed (reason, message) if it did.
pub(crate) fn evaluate_point<S: super::DesignSpace>(
    problem: &DesignProblem<S>,
    design_id: u64,
    values: Vec<f64>,
) -> (DesignRow, Option<Failure>) {
    let evaluation = problem.evaluate(&values);
    let failure = evaluation.failure.as_ref().map(|f| {
        let message = if f.evaluated {
            format!("design {design_id}: {}", f.reason)
        } else {
            f.message.clone()
        };
        (f.reason.clone(), message)
    });
    let row = DesignRow::new(design_id, values, evaluation, &problem.objectives);
    (row, failure)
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
            None if row.feasible() => {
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
            front_at_bounds: front_at_bounds(&template.front_at_bounds, &front),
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
