//! The flat, named metrics of one design (the CSV columns and the names
//! `objectives` choose from), derived from its typed [`VehicleReport`].
//!
//! [`METRICS`] is the one list: a new metric (say a utility-factor-weighted
//! figure of a plug-in hybrid) is one more entry. Every name carries its unit.

use crate::error::{Error, Result};
use crate::sim::evaluate::{VehicleReport, WeightedElectric, WeightedFuel, WeightedHybrid};

/// What a vehicle needs for a metric to exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Needs {
    /// Every vehicle.
    Always,
    /// A conventional vehicle: an `[engine]` and no `[motor]` (fuel figures).
    Engine,
    /// A battery-electric vehicle: a `[battery]` and no `[engine]`.
    Battery,
    /// A hybrid: an `[engine]` and a `[motor]` (UF-weighted figures).
    Hybrid,
}

impl Needs {
    /// Whether a vehicle file with these top-level tables has the metric.
    pub fn met_by(self, table: &toml::Table) -> bool {
        match self {
            Needs::Always => true,
            Needs::Engine => table.contains_key("engine") && !table.contains_key("motor"),
            Needs::Battery => table.contains_key("battery") && !table.contains_key("engine"),
            Needs::Hybrid => table.contains_key("engine") && table.contains_key("motor"),
        }
    }
}

/// A named metric: its column name (with unit), what it needs, and how to
/// read it from a report (`None`: not reached, such as a 0–60 mph time of a
/// car that never gets to 60 mph).
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// Column and objective name, with its unit.
    pub name: &'static str,
    /// Which vehicles have it.
    pub needs: Needs,
    /// Its value in a report.
    pub value: fn(&VehicleReport) -> Option<f64>,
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

/// A hybrid figure of the first cycle (udds505 in the 4-cycle).
fn first_hybrid_cycle(
    r: &VehicleReport,
    get: fn(&crate::sim::hybrid::HybridCycleReport) -> f64,
) -> Option<f64> {
    r.cycles
        .first()
        .and_then(|(_, c)| c.hybrid.as_ref())
        .map(get)
}

fn cycle_sum(r: &VehicleReport, get: fn(&crate::sim::evaluate::CycleReport) -> f64) -> f64 {
    r.cycles.iter().map(|(_, c)| get(c)).sum()
}

/// Every metric, in CSV column order.
pub const METRICS: &[Metric] = &[
    Metric {
        name: "energy_wh_per_km",
        needs: Needs::Always,
        value: |r| r.weighted.as_ref().map(|w| w.energy_wh_per_km),
    },
    Metric {
        name: "ghg_g_per_km",
        needs: Needs::Always,
        value: |r| r.weighted.as_ref().map(|w| w.ghg_g_per_km),
    },
    Metric {
        name: "range_km",
        needs: Needs::Always,
        value: |r| r.weighted.as_ref().map(|w| w.range_km),
    },
    Metric {
        name: "test_mass_kg",
        needs: Needs::Always,
        value: |r| Some(r.mass_kg.test),
    },
    Metric {
        name: "accel_0_60_mph_s",
        needs: Needs::Always,
        value: |r| r.performance.accel_0_60_mph_s,
    },
    Metric {
        name: "accel_0_100_kph_s",
        needs: Needs::Always,
        value: |r| r.performance.accel_0_100_kph_s,
    },
    Metric {
        name: "passing_50_70_mph_s",
        needs: Needs::Always,
        value: |r| r.performance.passing_50_70_mph_s,
    },
    Metric {
        name: "top_speed_kph",
        needs: Needs::Always,
        value: |r| Some(r.performance.top_speed_kph),
    },
    Metric {
        name: "gradeability_60mph_pct",
        needs: Needs::Always,
        value: |r| Some(r.performance.gradeability_60mph_pct),
    },
    Metric {
        name: "sustained_grade_gvwr_pct",
        needs: Needs::Always,
        value: |r| Some(r.performance.sustained_grade_gvwr_pct),
    },
    Metric {
        name: "fuel_wh_per_km",
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.fuel_wh_per_km),
    },
    Metric {
        name: "fuel_l_per_100km",
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.fuel_l_per_100km),
    },
    Metric {
        name: "mpg",
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.mpg),
    },
    Metric {
        name: "engine_mean_efficiency",
        needs: Needs::Engine,
        value: |r| weighted_fuel(r).map(|f| f.engine_mean_efficiency),
    },
    Metric {
        name: "electricity_dc_wh_per_km",
        needs: Needs::Battery,
        value: |r| weighted_electric(r).map(|e| e.electricity_dc_wh_per_km),
    },
    Metric {
        name: "electricity_ac_wh_per_km",
        needs: Needs::Battery,
        value: |r| weighted_electric(r).map(|e| e.electricity_ac_wh_per_km),
    },
    Metric {
        name: "uf_fuel_wh_per_km",
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.uf_fuel_wh_per_km),
    },
    Metric {
        name: "uf_electricity_dc_wh_per_km",
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.uf_electricity_dc_wh_per_km),
    },
    Metric {
        name: "uf_electricity_ac_wh_per_km",
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.uf_electricity_ac_wh_per_km),
    },
    Metric {
        name: "cs_fuel_wh_per_km",
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.cs_fuel_wh_per_km),
    },
    Metric {
        name: "cs_mpg",
        needs: Needs::Hybrid,
        value: |r| weighted_hybrid(r).map(|h| h.cs_mpg),
    },
    Metric {
        name: "electric_range_udds505_km",
        needs: Needs::Hybrid,
        value: |r| first_hybrid_cycle(r, |h| h.electric_range_km),
    },
    Metric {
        name: "cd_range_udds505_km",
        needs: Needs::Hybrid,
        value: |r| first_hybrid_cycle(r, |h| h.cd_range_km),
    },
    Metric {
        name: "trace_miss_steps",
        needs: Needs::Always,
        value: |r| Some(cycle_sum(r, |c| c.trace_miss_steps as f64)),
    },
    Metric {
        name: "trace_miss_energy_wh",
        needs: Needs::Always,
        value: |r| Some(cycle_sum(r, |c| c.trace_miss_energy_wh)),
    },
];

/// The metrics a vehicle file with top-level tables `table` has.
pub fn available(table: &toml::Table) -> Vec<Metric> {
    METRICS
        .iter()
        .filter(|m| m.needs.met_by(table))
        .copied()
        .collect()
}

/// Positions in `metrics` of the named objectives; an unknown or
/// unavailable name is an error listing the valid ones.
pub fn objective_indices(metrics: &[Metric], names: &[String]) -> Result<Vec<usize>> {
    if names.is_empty() {
        return Err(Error::invalid(
            "sweep.objectives",
            "name at least one metric to minimise",
        ));
    }
    let valid = || {
        metrics
            .iter()
            .map(|m| m.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let indices: Vec<usize> = names
        .iter()
        .map(|name| {
            metrics.iter().position(|m| m.name == name).ok_or_else(|| {
                Error::invalid(
                    "sweep.objectives",
                    format!("unknown metric `{name}` (this vehicle has: {})", valid()),
                )
            })
        })
        .collect::<Result<_>>()?;
    reject_repeats("sweep.objectives", names)?;
    Ok(indices)
}

/// Checks constraint names against the requirement names.
pub fn check_constraints(names: &[String]) -> Result<()> {
    use crate::metrics::REQUIREMENT_NAMES;
    if let Some(bad) = names
        .iter()
        .find(|n| !REQUIREMENT_NAMES.contains(&n.as_str()))
    {
        return Err(Error::invalid(
            "sweep.constraints",
            format!(
                "unknown requirement `{bad}` (requirements: {})",
                REQUIREMENT_NAMES.join(", ")
            ),
        ));
    }
    reject_repeats("sweep.constraints", names)
}

fn reject_repeats(field: &str, names: &[String]) -> Result<()> {
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(Error::invalid(field, format!("`{name}` is listed twice")));
        }
    }
    Ok(())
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
    }

    #[test]
    fn objectives_must_be_available_metrics() {
        let table: toml::Table = toml::from_str("[engine]\n").unwrap();
        let metrics = available(&table);
        assert!(metrics.iter().all(|m| m.needs != Needs::Battery));
        let ok = objective_indices(&metrics, &["energy_wh_per_km".into(), "mpg".into()]);
        assert_eq!(ok.unwrap().len(), 2);
        let err = objective_indices(&metrics, &["electricity_ac_wh_per_km".into()]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("sweep.objectives: unknown metric"),
            "{text}"
        );
        assert!(text.contains("test_mass_kg"), "{text}");
        assert!(check_constraints(&["range_km".into()]).is_ok());
        assert!(check_constraints(&["range".into()]).is_err());
    }
}
