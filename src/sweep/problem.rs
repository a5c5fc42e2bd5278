//! A design problem, separate from its solver: a parametrised family of
//! vehicles ([`DesignSpace`]), the shared prepared cycles of its test
//! procedure, the metrics to report, the objectives (all minimised), the
//! requirements and the constraints. [`DesignProblem::evaluate`] takes the
//! parameter values of one design and returns its [`Evaluation`]; the grid
//! sweep is one solver driving it, an optimiser can be another.
//!
//! A design fails — a counted condition, never an abort — when it cannot be
//! built, when it needs a machine beyond its speed limit on a cycle, when it
//! misses more than `max_trace_miss_pct` of a cycle's wheel energy, or when
//! its evaluation panics.

use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::config::parameters::Parameter;
use crate::config::vehicle::VehicleSpec;
use crate::error::{Error, Result};
use crate::metrics::{self, Capabilities, MetricRef};
use crate::powertrain::{AnyPowertrain, Powertrain};
use crate::procedure::{PreparedCycle, Procedure};
use crate::requirement::Requirement;
use crate::sim::evaluate::VehicleReport;
use crate::vehicle::Vehicle;

/// A parametrised family of vehicles.
pub trait DesignSpace: Sync {
    /// The powertrain of its vehicles.
    type Powertrain: Powertrain;

    /// The parameters' names (dotted paths for vehicle files), in order.
    fn parameter_names(&self) -> Vec<String>;

    /// The vehicle of the design with parameter values `x`.
    fn build(&self, x: &[f64]) -> Result<Vehicle<Self::Powertrain>>;
}

/// The designs of a vehicle file: its typed spec with the swept fields set.
#[derive(Debug, Clone)]
pub struct FileDesignSpace {
    name: String,
    base: VehicleSpec,
    procedure: Procedure,
    parameters: Vec<Parameter>,
    extra_requirements: Vec<Requirement>,
}

impl FileDesignSpace {
    /// The designs of `base` (its cell inline, no `[sweep]`) varying
    /// `parameters`; `name` names every vehicle; `procedure` is the base's,
    /// built once; `extra_requirements` are added to every design's.
    pub fn new(
        name: String,
        base: VehicleSpec,
        procedure: Procedure,
        parameters: Vec<Parameter>,
        extra_requirements: Vec<Requirement>,
    ) -> Self {
        FileDesignSpace {
            name,
            base: VehicleSpec {
                procedure: None,
                ..base
            },
            procedure,
            parameters,
            extra_requirements,
        }
    }
}

impl DesignSpace for FileDesignSpace {
    type Powertrain = AnyPowertrain;

    fn parameter_names(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.path.to_string()).collect()
    }

    fn build(&self, x: &[f64]) -> Result<Vehicle> {
        let mut spec = self.base.clone();
        for (parameter, &value) in self.parameters.iter().zip(x) {
            parameter.set(&mut spec, value)?;
        }
        let mut vehicle = spec.build(&self.name, None)?;
        vehicle.procedure = self.procedure.clone();
        vehicle
            .requirements
            .extend(self.extra_requirements.iter().cloned());
        Ok(vehicle)
    }
}

/// Why a design has no place on the front.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Failure {
    /// The reason, shared by designs failing alike (the key of the counts).
    pub reason: String,
    /// The full message of this design's failure.
    pub message: String,
    /// Whether the design could be evaluated at all.
    pub evaluated: bool,
}

/// The outcome of one design.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Evaluation {
    /// The problem's metrics, in order (`None`: not reached or not evaluated).
    pub metrics: Vec<Option<f64>>,
    /// Pass (`Some(true)`), fail, or not checked, per requirement.
    pub requirements: Vec<Option<bool>>,
    /// Σ over the constraints of the shortfall over |target| (∞ for a value
    /// never reached); `None` when the requirements were not checked.
    pub violation: Option<f64>,
    /// Whether the design is evaluated, followed every cycle and meets
    /// every constraint.
    pub feasible: bool,
    /// Why it failed, if it did.
    pub failure: Option<Failure>,
}

/// The prepared cycles shared by every design with the base's settings.
#[derive(Debug, Clone)]
struct SharedCycles {
    scheme: crate::kinematics::Scheme,
    dt_s: Option<f64>,
    cycles: Vec<PreparedCycle>,
}

/// A design problem over a [`DesignSpace`].
#[derive(Debug, Clone)]
pub struct DesignProblem<S> {
    /// The family of designs.
    pub space: S,
    /// The metrics every evaluation reports, in column order.
    pub metrics: Vec<MetricRef>,
    /// Positions in `metrics` of the objectives, all minimised.
    pub objectives: Vec<usize>,
    /// Names of the requirements every design is checked against.
    pub requirements: Vec<String>,
    /// Names of the requirements a feasible design must pass.
    pub constraints: Vec<String>,
    /// Largest share of a cycle's wheel energy a design may miss, %.
    pub max_trace_miss_pct: f64,
    caps: Capabilities,
    procedure: Procedure,
    shared: SharedCycles,
}

/// What a problem is asked to minimise and respect.
#[derive(Debug, Clone, Default)]
pub struct Goals {
    /// Metric names to minimise.
    pub objectives: Vec<String>,
    /// Requirement names to respect (`None`: every requirement).
    pub constraints: Option<Vec<String>>,
    /// Largest share of a cycle's wheel energy a design may miss, %.
    pub max_trace_miss_pct: f64,
}

impl<S: DesignSpace> DesignProblem<S> {
    /// The problem of `space` with the metrics, requirements and cycles of
    /// its vehicle `base` (a design of the space), and `goals`; errors name
    /// `sweep.objectives` or `sweep.constraints`.
    pub fn new(space: S, base: &Vehicle<S::Powertrain>, goals: Goals) -> Result<Self> {
        let pt = base.powertrain.as_ref().ok_or_else(|| {
            Error::invalid(
                "powertrain",
                "a design problem needs vehicles with a powertrain",
            )
        })?;
        let caps = Capabilities::of(pt);
        let procedure = base.procedure.clone();
        let mut columns = metrics::columns(caps, &procedure);
        let objectives = objective_indices(&mut columns, &goals.objectives, caps, &procedure)?;
        let requirements: Vec<String> = base.requirements.iter().map(|r| r.name.clone()).collect();
        let constraints = goals.constraints.unwrap_or_else(|| requirements.clone());
        check_constraints(&constraints, &requirements)?;
        crate::error::require_non_negative("sweep.max_trace_miss_pct", goals.max_trace_miss_pct)?;
        let sim = &base.simulation;
        let shared = SharedCycles {
            scheme: sim.scheme,
            dt_s: sim.dt_s,
            cycles: procedure.prepare(sim.scheme, sim.dt_s)?,
        };
        Ok(DesignProblem {
            space,
            metrics: columns,
            objectives,
            requirements,
            constraints,
            max_trace_miss_pct: goals.max_trace_miss_pct,
            caps,
            procedure,
            shared,
        })
    }

    /// Names of the objectives, in order.
    pub fn objective_names(&self) -> Vec<String> {
        self.objectives
            .iter()
            .map(|&i| self.metrics[i].name.clone())
            .collect()
    }

    /// Evaluates the design with parameter values `x`.
    pub fn evaluate(&self, x: &[f64]) -> Evaluation {
        let outcome = catch_unwind(AssertUnwindSafe(|| self.report(x)));
        match outcome {
            Ok(Ok(report)) => self.judge(&report),
            Ok(Err(e)) => self.failed(failure_reason(&e), e.to_string()),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown cause".into());
                self.failed(
                    "evaluation panicked".into(),
                    format!("evaluation panicked: {what}"),
                )
            }
        }
    }

    fn failed(&self, reason: String, message: String) -> Evaluation {
        Evaluation {
            metrics: vec![None; self.metrics.len()],
            requirements: vec![None; self.requirements.len()],
            violation: None,
            feasible: false,
            failure: Some(Failure {
                reason,
                message,
                evaluated: false,
            }),
        }
    }

    /// The design's report over the shared cycles (or its own, when a
    /// parameter changed the scheme or step).
    fn report(&self, x: &[f64]) -> Result<VehicleReport> {
        let vehicle = self.space.build(x)?;
        let (shared, sim) = (&self.shared, &vehicle.simulation);
        if sim.scheme == shared.scheme && sim.dt_s == shared.dt_s {
            metrics::evaluate_on(&vehicle, &shared.cycles)
        } else {
            metrics::evaluate(&vehicle)
        }
    }

    fn judge(&self, report: &VehicleReport) -> Evaluation {
        let failure = self.cannot_follow(report).map(|reason| Failure {
            message: reason.clone(),
            reason,
            evaluated: true,
        });
        let checks = report.requirements.as_ref();
        let requirements = self
            .requirements
            .iter()
            .map(|name| {
                checks
                    .and_then(|c| c.iter().find(|(n, _)| n == name))
                    .map(|(_, c)| c.pass)
            })
            .collect();
        let violation = checks.map(|c| self.violation(c));
        let passes = checks.is_some_and(|c| {
            c.iter()
                .filter(|(name, _)| self.constraints.contains(name))
                .all(|(_, c)| c.pass)
        });
        Evaluation {
            metrics: self.metrics.iter().map(|m| m.value(report)).collect(),
            requirements,
            violation,
            feasible: failure.is_none() && passes,
            failure,
        }
    }

    /// Why a design cannot follow the cycles, if it cannot.
    fn cannot_follow(&self, report: &VehicleReport) -> Option<String> {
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
        if !undrivable.is_empty() {
            Some(format!("not drivable: {}", undrivable.join(", ")))
        } else if !missed.is_empty() {
            let limit = self.max_trace_miss_pct;
            Some(format!(
                "misses over {limit} % of the wheel energy: {}",
                missed.join(", ")
            ))
        } else {
            None
        }
    }

    /// Σ over the constraints of the shortfall over |target| (a value never
    /// reached counts as +∞).
    fn violation(&self, checks: &[(String, crate::requirement::RequirementCheck)]) -> f64 {
        checks
            .iter()
            .filter(|(name, _)| self.constraints.contains(name))
            .map(|(_, c)| match (c.pass, c.margin) {
                (true, _) => 0.0,
                (false, Some(margin)) => (-margin).max(0.0) / c.target.abs().max(f64::MIN_POSITIVE),
                (false, None) => f64::INFINITY,
            })
            .sum()
    }

    /// The capabilities of the problem's vehicles.
    pub fn capabilities(&self) -> Capabilities {
        self.caps
    }

    /// The procedure every design is evaluated over.
    pub fn procedure(&self) -> &Procedure {
        &self.procedure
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

/// Positions of the named objectives in `columns`, adding a named metric
/// that is no default column; an unknown or unavailable name is an error.
fn objective_indices(
    columns: &mut Vec<MetricRef>,
    names: &[String],
    caps: Capabilities,
    procedure: &Procedure,
) -> Result<Vec<usize>> {
    if names.is_empty() {
        return Err(Error::invalid(
            "sweep.objectives",
            "name at least one metric to minimise",
        ));
    }
    reject_repeats("sweep.objectives", names)?;
    let mut indices = Vec::with_capacity(names.len());
    for name in names {
        if let Some(i) = columns.iter().position(|m| &m.name == name) {
            indices.push(i);
            continue;
        }
        let metric = metrics::resolve(name, caps, procedure).ok_or_else(|| {
            let vehicle_level: Vec<String> = columns.iter().map(|m| m.name.clone()).collect();
            let example = metrics::available(caps, procedure)
                .into_iter()
                .find(|m| !vehicle_level.contains(&m.name))
                .map_or(String::new(), |m| format!("; per cycle, e.g. {}", m.name));
            Error::invalid(
                "sweep.objectives",
                format!(
                    "unknown metric `{name}` (this vehicle has: {}{example})",
                    vehicle_level.join(", ")
                ),
            )
        })?;
        columns.push(metric);
        indices.push(columns.len() - 1);
    }
    Ok(indices)
}

/// Checks constraint names against the requirement names.
fn check_constraints(names: &[String], requirements: &[String]) -> Result<()> {
    if let Some(bad) = names.iter().find(|n| !requirements.contains(n)) {
        return Err(Error::invalid(
            "sweep.constraints",
            format!(
                "unknown requirement `{bad}` (requirements: {})",
                requirements.join(", ")
            ),
        ));
    }
    reject_repeats("sweep.constraints", names)
}

/// Rejects a list that names the same thing twice, naming the first value
/// met again. Sorts a copy of the indices (n log n, not n²); the values are
/// finite numbers or strings, so `partial_cmp` is a total order on them.
pub(super) fn reject_repeats<T: std::fmt::Display + PartialOrd>(
    field: &str,
    values: &[T],
) -> Result<()> {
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
