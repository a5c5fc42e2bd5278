//! Label metrics (docs/model.md §10): the figures a standard procedure's
//! label states ([`crate::sim::label`]), one metric per figure and label
//! column, named `<stem>_<column>_<unit>` (`mpg_unadjusted_city`,
//! `co2_low_g_per_km`).

use super::{name_on, Capabilities, MetricRef, Needs, Source};
use crate::procedure::{LabelSource, LabelStyle, Procedure};
use crate::sim::evaluate::VehicleReport;
use crate::sim::label::LabelFigures;

/// A label metric: one of the figures a procedure's label states (see
/// [`crate::sim::label`]), named `<stem>_<column>_<unit>` for each column.
#[derive(Debug, Clone, Copy)]
pub struct LabelMetric {
    /// The quantity, without unit (`mpg_unadjusted`, `co2`).
    pub stem: &'static str,
    /// The unit suffix (`g_per_km`; empty for a dimensionless figure).
    pub unit: &'static str,
    /// The labels that state it.
    pub style: LabelStyle,
    /// Which vehicles have it.
    pub needs: Needs,
    /// Its value in one column's figures.
    pub value: fn(&LabelFigures) -> Option<f64>,
}

impl LabelMetric {
    /// The metric's name in label column `column`.
    pub fn name_on(&self, column: &str) -> String {
        name_on(self.stem, column, self.unit)
    }
}

/// Every label metric.
pub const LABEL_METRICS: &[LabelMetric] = &[
    LabelMetric {
        stem: "mpg_unadjusted",
        unit: "",
        style: LabelStyle::Epa,
        needs: Needs::Engine,
        value: |f| f.mpg_unadjusted,
    },
    LabelMetric {
        stem: "mpge_unadjusted",
        unit: "",
        style: LabelStyle::Epa,
        needs: Needs::Pack,
        value: |f| f.mpge_unadjusted,
    },
    LabelMetric {
        stem: "cs_mpg_unadjusted",
        unit: "",
        style: LabelStyle::Epa,
        needs: Needs::Hybrid,
        value: |f| f.cs_mpg_unadjusted,
    },
    LabelMetric {
        stem: "fuel",
        unit: "l_per_100km",
        style: LabelStyle::Eu,
        needs: Needs::Engine,
        value: |f| f.fuel_l_per_100km,
    },
    LabelMetric {
        stem: "co2",
        unit: "g_per_km",
        style: LabelStyle::Eu,
        needs: Needs::Engine,
        value: |f| f.co2_g_per_km,
    },
    LabelMetric {
        stem: "electricity_ac",
        unit: "kwh_per_100km",
        style: LabelStyle::Eu,
        needs: Needs::Battery,
        value: |f| f.electricity_ac_kwh_per_100km,
    },
    LabelMetric {
        stem: "cd_fuel",
        unit: "l_per_100km",
        style: LabelStyle::Eu,
        needs: Needs::Hybrid,
        value: |f| f.cd_fuel_l_per_100km,
    },
    LabelMetric {
        stem: "cd_co2",
        unit: "g_per_km",
        style: LabelStyle::Eu,
        needs: Needs::Hybrid,
        value: |f| f.cd_co2_g_per_km,
    },
    LabelMetric {
        stem: "cd_electricity_ac",
        unit: "kwh_per_100km",
        style: LabelStyle::Eu,
        needs: Needs::Hybrid,
        value: |f| f.cd_electricity_ac_kwh_per_100km,
    },
    LabelMetric {
        stem: "cs_fuel",
        unit: "l_per_100km",
        style: LabelStyle::Eu,
        needs: Needs::Hybrid,
        value: |f| f.cs_fuel_l_per_100km,
    },
    LabelMetric {
        stem: "cs_co2",
        unit: "g_per_km",
        style: LabelStyle::Eu,
        needs: Needs::Hybrid,
        value: |f| f.cs_co2_g_per_km,
    },
];

/// The label metrics a vehicle with `caps` has under `procedure`, column by
/// column (a hybrid's balanced CS result has no phases).
pub(super) fn metrics(caps: Capabilities, procedure: &Procedure) -> Vec<MetricRef> {
    let Some(label) = &procedure.label else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (column, c) in label.columns.iter().enumerate() {
        if caps.hybrid && matches!(c.source, LabelSource::Phase { .. }) {
            continue;
        }
        out.extend(
            LABEL_METRICS
                .iter()
                .enumerate()
                .filter(|(_, m)| m.style == label.style && m.needs.met_by(caps))
                .map(|(metric, m)| MetricRef {
                    name: m.name_on(&c.label),
                    source: Source::Label {
                        metric,
                        column,
                        from: c.source,
                    },
                }),
        );
    }
    out
}

/// The value of label metric `metric` in label column `column` of `report`.
pub(super) fn value(metric: usize, column: usize, report: &VehicleReport) -> Option<f64> {
    report
        .label
        .as_ref()
        .and_then(|l| l.columns.get(column))
        .and_then(|(_, f)| (LABEL_METRICS[metric].value)(f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::tests::{names, KINDS};
    use crate::metrics::{available, columns};

    #[test]
    fn label_metrics_are_columns_of_the_presets_that_state_them() {
        let [conventional, electric, hybrid] = KINDS;
        let epa = names(columns(conventional, &Procedure::epa_combined()));
        let tail: Vec<&str> = epa.iter().rev().take(3).rev().map(String::as_str).collect();
        assert_eq!(
            tail,
            [
                "mpg_unadjusted_city",
                "mpg_unadjusted_highway",
                "mpg_unadjusted_combined"
            ]
        );
        let ev = names(columns(electric, &Procedure::epa_combined()));
        assert!(ev.contains(&"mpge_unadjusted_combined".to_string()));
        assert!(!ev.iter().any(|n| n.starts_with("mpg_unadjusted")));
        let wltp = names(columns(electric, &Procedure::wltp()));
        assert!(wltp.contains(&"electricity_ac_extra_high_kwh_per_100km".to_string()));
        // A hybrid's balanced CS result has no phases: combined only.
        let phev = names(columns(hybrid, &Procedure::wltp()));
        assert!(phev.contains(&"cs_co2_combined_g_per_km".to_string()));
        assert!(!phev.iter().any(|n| n.contains("_low_")), "{phev:?}");
        let ecocar = names(available(conventional, &Procedure::ecocar()));
        assert!(!ecocar
            .iter()
            .any(|n| n.contains("unadjusted") || n.starts_with("co2")));
    }
}
