//! The metric registry: every figure an evaluation reports, by name with
//! its unit (the CSV columns of a sweep, the names objectives, constraints
//! and requirements choose from), and the requirement checks (docs/model.md §15).
//!
//! Vehicle-level metrics ([`METRICS`]) are the procedure's weighted figures
//! and the performance results. Per-cycle metrics ([`CYCLE_METRICS`]) exist
//! for every cycle of the procedure and are named `<quantity>_<cycle>_<unit>`
//! (`electric_range_udds505_km`, `mpg_hwfet`). Label metrics
//! ([`LABEL_METRICS`]) exist for every column of a procedure's label and are
//! named `<quantity>_<column>_<unit>` (`mpg_unadjusted_city`,
//! `co2_low_g_per_km`); the EcoCAR procedure has none. A new metric is one
//! more entry in a list.

mod labels;

pub use labels::{LabelMetric, LABEL_METRICS};

use crate::error::Result;
use crate::powertrain::Powertrain;
use crate::procedure::{LabelSource, PreparedCycle, Procedure};
use crate::requirement::{Requirement, RequirementCheck};
use crate::sim::evaluate::{
    self, CycleReport, VehicleReport, WeightedElectric, WeightedFuel, WeightedHybrid,
};
use crate::sim::hybrid::HybridCycleReport;
use crate::vehicle::Vehicle;

/// What a powertrain has, for deciding which metrics exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    /// It burns fuel.
    pub fuel: bool,
    /// It has a pack.
    pub battery: bool,
    /// It runs the hybrid CD/CS procedure.
    pub hybrid: bool,
}

impl Capabilities {
    /// The capabilities of `powertrain`.
    pub fn of(powertrain: &impl Powertrain) -> Self {
        Capabilities {
            fuel: powertrain.has_engine(),
            battery: powertrain.storage().is_some(),
            hybrid: powertrain.hybrid().is_some(),
        }
    }
}

/// What a vehicle needs for a metric to exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Needs {
    /// Every vehicle.
    Always,
    /// An engine and no pack (fuel figures of a conventional car).
    Engine,
    /// A pack and no engine (a battery-electric vehicle).
    Battery,
    /// A pack (a battery-electric vehicle or a hybrid).
    Pack,
    /// A hybrid (UF-weighted figures).
    Hybrid,
}

impl Needs {
    /// Whether a powertrain with `caps` has the metric.
    pub fn met_by(self, caps: Capabilities) -> bool {
        match self {
            Needs::Always => true,
            Needs::Engine => caps.fuel && !caps.battery,
            Needs::Battery => caps.battery && !caps.fuel,
            Needs::Pack => caps.battery,
            Needs::Hybrid => caps.hybrid,
        }
    }
}

/// A vehicle-level metric: its name (with unit), what it needs, and how to
/// read it from a report (`None`: not reached, such as a 0–60 mph time of a
/// car that never gets to 60 mph).
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// Column and objective name, with its unit.
    pub name: &'static str,
    /// Which vehicles have it.
    pub needs: Needs,
    /// Whether it is a result of the procedure's cycles (a cycle the design
    /// cannot follow makes it fail any requirement).
    pub from_cycles: bool,
    /// Its value in a report.
    pub value: fn(&VehicleReport) -> Option<f64>,
}

/// A per-cycle metric: named `<stem>_<cycle>_<unit>` for each cycle.
#[derive(Debug, Clone, Copy)]
pub struct CycleMetric {
    /// The quantity, without unit (`electric_range`).
    pub stem: &'static str,
    /// The unit suffix (`km`; empty for a dimensionless figure).
    pub unit: &'static str,
    /// Which vehicles have it.
    pub needs: Needs,
    /// Its value in one cycle's report.
    pub value: fn(&CycleReport) -> Option<f64>,
}

impl CycleMetric {
    /// The metric's name on `cycle`.
    pub fn name_on(&self, cycle: &str) -> String {
        name_on(self.stem, cycle, self.unit)
    }
}

/// `<stem>_<on>_<unit>`, or `<stem>_<on>` without a unit.
fn name_on(stem: &str, on: &str, unit: &str) -> String {
    if unit.is_empty() {
        format!("{stem}_{on}")
    } else {
        format!("{stem}_{on}_{unit}")
    }
}

fn weighted_fuel(r: &VehicleReport) -> Option<&WeightedFuel> {
    r.weighted.as_ref().and_then(|w| w.fuel.as_ref())
}

fn weighted_electric(r: &VehicleReport) -> Option<&WeightedElectric> {
    r.weighted.as_ref().and_then(|w| w.electric.as_ref())
}

fn weighted_hybrid(r: &VehicleReport) -> Option<&WeightedHybrid> {
    r.weighted.as_ref().and_then(|w| w.hybrid.as_ref())
}

fn cycle_sum(r: &VehicleReport, get: fn(&CycleReport) -> f64) -> f64 {
    r.cycles.iter().map(|(_, c)| get(c)).sum()
}

fn hybrid_figure(c: &CycleReport, get: fn(&HybridCycleReport) -> f64) -> Option<f64> {
    c.hybrid.as_ref().map(get)
}

/// Every vehicle-level metric, in CSV column order (the per-cycle range
/// columns of a hybrid go after `cs_mpg`, see [`columns`]).
pub const METRICS: &[Metric] = &[
    Metric {
        name: "energy_wh_per_km",
        from_cycles: true,
        needs: Needs::Always,
        value: |r| r.weighted.as_ref().map(|w| w.energy_wh_per_km),
    },
    Metric {
        name: "ghg_g_per_km",
        from_cycles: true,
        needs: Needs::Always,
        value: |r| r.weighted.as_ref().map(|w| w.ghg_g_per_km),
    },
    Metric {
        name: "range_km",
        from_cycles: true,
        needs: Needs::Always,
        value: |r| r.weighted.as_ref().map(|w| w.range_km),
    },
    Metric {
        name: "test_mass_kg",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| Some(r.mass_kg.test),
    },
    Metric {
        name: "accel_0_60_mph_s",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| r.performance.accel_0_60_mph_s,
    },
    Metric {
        name: "accel_0_100_kph_s",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| r.performance.accel_0_100_kph_s,
    },
    Metric {
        name: "passing_50_70_mph_s",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| r.performance.passing_50_70_mph_s,
    },
    Metric {
        name: "top_speed_kph",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| Some(r.performance.top_speed_kph),
    },
    Metric {
        name: "gradeability_60mph_pct",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| r.performance.gradeability_60mph_pct,
    },
    Metric {
        name: "sustained_grade_gvwr_pct",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| r.performance.sustained_grade_gvwr_pct,
    },
    Metric {
        name: "fuel_wh_per_km",
        from_cycles: true,
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.fuel_wh_per_km),
    },
    Metric {
        name: "fuel_l_per_100km",
        from_cycles: true,
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.fuel_l_per_100km),
    },
    Metric {
        name: "mpg",
        from_cycles: true,
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.mpg),
    },
    Metric {
        name: "engine_mean_efficiency",
        from_cycles: true,
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.engine_mean_efficiency),
    },
    Metric {
        name: "electricity_dc_wh_per_km",
        from_cycles: true,
        needs: Needs::Battery,
        value: |r| weighted_electric(r).map(|e| e.electricity_dc_wh_per_km),
    },
    Metric {
        name: "electricity_ac_wh_per_km",
        from_cycles: true,
        needs: Needs::Battery,
        value: |r| weighted_electric(r).map(|e| e.electricity_ac_wh_per_km),
    },
    Metric {
        name: "uf_fuel_wh_per_km",
        from_cycles: true,
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.uf_fuel_wh_per_km),
    },
    Metric {
        name: "uf_electricity_dc_wh_per_km",
        from_cycles: true,
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.uf_electricity_dc_wh_per_km),
    },
    Metric {
        name: "uf_electricity_ac_wh_per_km",
        from_cycles: true,
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.uf_electricity_ac_wh_per_km),
    },
    Metric {
        name: "cs_fuel_wh_per_km",
        from_cycles: true,
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.cs_fuel_wh_per_km),
    },
    Metric {
        name: "cs_mpg",
        from_cycles: true,
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.cs_mpg),
    },
    Metric {
        name: "trace_miss_steps",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| Some(cycle_sum(r, |c| c.trace_miss_steps as f64)),
    },
    Metric {
        name: "trace_miss_energy_wh",
        from_cycles: false,
        needs: Needs::Always,
        value: |r| Some(cycle_sum(r, |c| c.trace_miss_energy_wh)),
    },
];

/// Every per-cycle metric.
pub const CYCLE_METRICS: &[CycleMetric] = &[
    CycleMetric {
        stem: "energy",
        unit: "wh_per_km",
        needs: Needs::Always,
        value: |c| Some(c.energy_wh_per_km),
    },
    CycleMetric {
        stem: "ghg",
        unit: "g_per_km",
        needs: Needs::Always,
        value: |c| Some(c.ghg_g_per_km),
    },
    CycleMetric {
        stem: "range",
        unit: "km",
        needs: Needs::Always,
        value: |c| Some(c.range_km),
    },
    CycleMetric {
        stem: "fuel",
        unit: "wh_per_km",
        needs: Needs::Engine,
        value: |c| c.fuel.as_ref().map(|f| f.fuel_wh_per_km),
    },
    CycleMetric {
        stem: "fuel",
        unit: "l_per_100km",
        needs: Needs::Engine,
        value: |c| c.fuel.as_ref().map(|f| f.fuel_l_per_100km),
    },
    CycleMetric {
        stem: "mpg",
        unit: "",
        needs: Needs::Engine,
        value: |c| c.fuel.as_ref().map(|f| f.mpg),
    },
    CycleMetric {
        stem: "electricity_dc",
        unit: "wh_per_km",
        needs: Needs::Battery,
        value: |c| c.electric.as_ref().map(|e| e.electricity_dc_wh_per_km),
    },
    CycleMetric {
        stem: "electricity_ac",
        unit: "wh_per_km",
        needs: Needs::Battery,
        value: |c| c.electric.as_ref().map(|e| e.electricity_ac_wh_per_km),
    },
    CycleMetric {
        stem: "electric_range",
        unit: "km",
        needs: Needs::Hybrid,
        value: |c| hybrid_figure(c, |h| h.electric_range_km),
    },
    CycleMetric {
        stem: "cd_range",
        unit: "km",
        needs: Needs::Hybrid,
        value: |c| hybrid_figure(c, |h| h.cd_range_km),
    },
    CycleMetric {
        stem: "cs_fuel",
        unit: "wh_per_km",
        needs: Needs::Hybrid,
        value: |c| hybrid_figure(c, |h| h.cs_fuel_wh_per_km),
    },
    CycleMetric {
        stem: "trace_miss_energy",
        unit: "pct",
        needs: Needs::Always,
        value: |c| Some(c.trace_miss_energy_pct),
    },
];

/// The per-cycle metrics a sweep shows on the procedure's range cycle.
const RANGE_CYCLE_COLUMNS: [&str; 2] = ["electric_range", "cd_range"];

/// A metric resolved for one vehicle and procedure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MetricRef {
    /// Its name, with unit.
    pub name: String,
    source: Source,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    Vehicle(usize),
    Cycle {
        metric: usize,
        cycle: usize,
    },
    Label {
        metric: usize,
        column: usize,
        from: LabelSource,
    },
}

impl MetricRef {
    /// The cycles (positions in the procedure) its value comes from.
    fn cycles(&self, count: usize) -> std::ops::Range<usize> {
        match self.source {
            Source::Vehicle(i) if METRICS[i].from_cycles => 0..count,
            Source::Vehicle(_) => 0..0,
            Source::Cycle { cycle, .. } => cycle..cycle + 1,
            Source::Label { from, .. } => match from {
                LabelSource::Cycle(cycle) | LabelSource::Phase { cycle, .. } => cycle..cycle + 1,
                LabelSource::Weighted => 0..count,
            },
        }
    }

    /// Its value in `report` (`None`: not reached, or not reported).
    pub fn value(&self, report: &VehicleReport) -> Option<f64> {
        match self.source {
            Source::Vehicle(i) => (METRICS[i].value)(report),
            Source::Cycle { metric, cycle } => report
                .cycles
                .get(cycle)
                .and_then(|(_, c)| (CYCLE_METRICS[metric].value)(c)),
            Source::Label { metric, column, .. } => labels::value(metric, column, report),
        }
    }
}

fn vehicle_metric(i: usize) -> MetricRef {
    MetricRef {
        name: METRICS[i].name.to_string(),
        source: Source::Vehicle(i),
    }
}

fn cycle_metric(metric: usize, cycle: usize, name: &str) -> MetricRef {
    MetricRef {
        name: CYCLE_METRICS[metric].name_on(name),
        source: Source::Cycle { metric, cycle },
    }
}

/// Every metric a vehicle with `caps` has under `procedure`: the
/// vehicle-level ones, the per-cycle ones cycle by cycle, then the label
/// ones column by column.
pub fn available(caps: Capabilities, procedure: &Procedure) -> Vec<MetricRef> {
    let mut all: Vec<MetricRef> = (0..METRICS.len())
        .filter(|&i| METRICS[i].needs.met_by(caps))
        .map(vehicle_metric)
        .collect();
    for (c, cycle) in procedure.cycles.iter().enumerate() {
        all.extend(
            (0..CYCLE_METRICS.len())
                .filter(|&m| CYCLE_METRICS[m].needs.met_by(caps))
                .map(|m| cycle_metric(m, c, cycle.cycle.name())),
        );
    }
    all.extend(labels::metrics(caps, procedure));
    all
}

/// The default CSV columns of a sweep: the vehicle-level metrics with, for
/// a hybrid, the electric and charge-depleting range on the procedure's
/// range cycle after `cs_mpg`, then the procedure's label metrics.
pub fn columns(caps: Capabilities, procedure: &Procedure) -> Vec<MetricRef> {
    let range_cycle = procedure
        .cycles
        .iter()
        .position(|c| c.cycle.name() == procedure.range_cycle);
    let mut out = Vec::new();
    for (i, metric) in METRICS.iter().enumerate() {
        if !metric.needs.met_by(caps) {
            continue;
        }
        out.push(vehicle_metric(i));
        if let (true, Some(cycle)) = (metric.name == "cs_mpg", range_cycle) {
            for stem in RANGE_CYCLE_COLUMNS {
                if let Some(m) = CYCLE_METRICS.iter().position(|m| m.stem == stem) {
                    out.push(cycle_metric(m, cycle, &procedure.range_cycle));
                }
            }
        }
    }
    out.extend(labels::metrics(caps, procedure));
    out
}

/// The metric named `name` for a vehicle with `caps` under `procedure`:
/// the first of [`available`] by that name, found without naming the others
/// (a sweep checks its requirements for every design).
pub fn resolve(name: &str, caps: Capabilities, procedure: &Procedure) -> Option<MetricRef> {
    if let Some(i) =
        (0..METRICS.len()).find(|&i| METRICS[i].name == name && METRICS[i].needs.met_by(caps))
    {
        return Some(vehicle_metric(i));
    }
    for (c, cycle) in procedure.cycles.iter().enumerate() {
        let on = cycle.cycle.name();
        if let Some(m) = (0..CYCLE_METRICS.len()).find(|&m| {
            let metric = &CYCLE_METRICS[m];
            metric.needs.met_by(caps) && is_name_on(name, metric.stem, on, metric.unit)
        }) {
            return Some(cycle_metric(m, c, on));
        }
    }
    labels::metrics(caps, procedure)
        .into_iter()
        .find(|m| m.name == name)
}

/// Whether `name` is [`name_on`]`(stem, on, unit)`.
fn is_name_on(name: &str, stem: &str, on: &str, unit: &str) -> bool {
    let Some(rest) = name
        .strip_prefix(stem)
        .and_then(|r| r.strip_prefix('_'))
        .and_then(|r| r.strip_prefix(on))
    else {
        return false;
    };
    if unit.is_empty() {
        rest.is_empty()
    } else {
        rest.strip_prefix('_') == Some(unit)
    }
}

pub use crate::sim::evaluate::DEFAULT_MAX_TRACE_MISS_PCT;

/// Checks `requirements` against `report`. A requirement whose metric is not
/// reported fails; so does one whose metric comes from a cycle the design
/// did not follow ([`CycleReport::followed`]) — a consumption over a cycle the car cannot
/// drive passes nothing — naming those cycles.
pub fn check_requirements(
    requirements: &[Requirement],
    caps: Capabilities,
    procedure: &Procedure,
    report: &VehicleReport,
) -> Vec<(String, RequirementCheck)> {
    requirements
        .iter()
        .map(|r| {
            let metric = resolve(&r.metric, caps, procedure);
            let mut check = r.check(metric.as_ref().and_then(|m| m.value(report)));
            if let Some(m) = &metric {
                check.not_followed = report.cycles[m.cycles(report.cycles.len())]
                    .iter()
                    .filter(|(_, c)| !c.followed())
                    .map(|(name, _)| name.clone())
                    .collect();
                check.pass &= check.not_followed.is_empty();
            }
            (r.name.clone(), check)
        })
        .collect()
}

/// Evaluates `vehicle` over its procedure, with its requirement checks.
pub fn evaluate<P: Powertrain>(vehicle: &Vehicle<P>) -> Result<VehicleReport> {
    let sim = &vehicle.simulation;
    evaluate_on(vehicle, &vehicle.procedure.prepare(sim.scheme, sim.dt_s)?)
}

/// Evaluates `vehicle` over `cycles` (prepared from its procedure, or one
/// cycle), with the requirement checks when the figures are weighted.
pub fn evaluate_on<P: Powertrain>(
    vehicle: &Vehicle<P>,
    cycles: &[PreparedCycle],
) -> Result<VehicleReport> {
    let mut report = evaluate::evaluate_on(vehicle, cycles)?;
    if let (Some(_), Some(pt)) = (&report.weighted, &vehicle.powertrain) {
        let caps = Capabilities::of(pt);
        report.requirements = Some(check_requirements(
            &vehicle.requirements,
            caps,
            &vehicle.procedure,
            &report,
        ));
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_carry_no_spaces() {
        for (i, m) in METRICS.iter().enumerate() {
            assert!(!m.name.contains(' '), "{}", m.name);
            assert!(METRICS[..i].iter().all(|o| o.name != m.name), "{}", m.name);
        }
        for (i, m) in CYCLE_METRICS.iter().enumerate() {
            let name = m.name_on("c");
            assert!(
                CYCLE_METRICS[..i].iter().all(|o| o.name_on("c") != name),
                "{name}"
            );
        }
    }

    pub(super) const KINDS: [Capabilities; 3] = [
        Capabilities {
            fuel: true,
            battery: false,
            hybrid: false,
        },
        Capabilities {
            fuel: false,
            battery: true,
            hybrid: false,
        },
        Capabilities {
            fuel: true,
            battery: true,
            hybrid: true,
        },
    ];

    pub(super) fn names(metrics: Vec<MetricRef>) -> Vec<String> {
        metrics.into_iter().map(|m| m.name).collect()
    }

    #[test]
    fn every_preset_gives_every_kind_unique_metric_names() {
        for preset in crate::procedure::PRESETS {
            let procedure = Procedure::preset(preset).unwrap();
            for caps in KINDS {
                let all = names(available(caps, &procedure));
                for (i, name) in all.iter().enumerate() {
                    assert!(!all[..i].contains(name), "{preset} {caps:?}: {name} twice");
                }
            }
        }
    }

    #[test]
    fn resolve_finds_what_available_lists() {
        for preset in crate::procedure::PRESETS {
            let procedure = Procedure::preset(preset).unwrap();
            for caps in KINDS {
                let all = available(caps, &procedure);
                for metric in &all {
                    assert_eq!(
                        resolve(&metric.name, caps, &procedure).as_ref(),
                        Some(metric)
                    );
                    for near in [format!("{}_", metric.name), metric.name[1..].to_string()] {
                        let listed = all.iter().find(|m| m.name == near);
                        assert_eq!(resolve(&near, caps, &procedure).as_ref(), listed, "{near}");
                    }
                }
            }
        }
    }

    #[test]
    fn per_cycle_names_put_the_cycle_before_the_unit() {
        let range = CYCLE_METRICS.iter().find(|m| m.stem == "electric_range");
        assert_eq!(
            range.unwrap().name_on("udds505"),
            "electric_range_udds505_km"
        );
        let mpg = CYCLE_METRICS.iter().find(|m| m.stem == "mpg").unwrap();
        assert_eq!(mpg.name_on("hwfet"), "mpg_hwfet");
    }

    #[test]
    fn hybrid_columns_show_the_range_cycle() {
        let caps = Capabilities {
            fuel: true,
            battery: true,
            hybrid: true,
        };
        let names: Vec<String> = columns(caps, &Procedure::ecocar())
            .into_iter()
            .map(|m| m.name)
            .collect();
        let at = |n: &str| names.iter().position(|x| x == n).unwrap();
        assert_eq!(at("electric_range_udds505_km"), at("cs_mpg") + 1);
        assert_eq!(at("cd_range_udds505_km"), at("cs_mpg") + 2);
        assert!(!names.contains(&"mpg".to_string()));
        let conventional = Capabilities {
            fuel: true,
            battery: false,
            hybrid: false,
        };
        assert!(resolve("mpg", conventional, &Procedure::ecocar()).is_some());
        assert!(resolve("mpg_us06_city", conventional, &Procedure::ecocar()).is_some());
        assert!(resolve(
            "electricity_ac_wh_per_km",
            conventional,
            &Procedure::ecocar()
        )
        .is_none());
    }
}
