//! Design requirements (docs/model.md §15): bounds on named metrics, checked with
//! a margin. The EcoCAR vehicle targets are the default set
//! ([`ecocar_requirements`]); any metric of the registry (`metrics`) can be
//! bounded.

use serde::Serialize;

/// Whether a requirement is an upper or a lower bound, strict or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The value must stay below the target.
    Below,
    /// The value must exceed the target.
    Above,
    /// The value must be at least the target.
    AtLeast,
    /// The value must be at most the target.
    AtMost,
}

/// A bound on a named metric.
#[derive(Debug, Clone, PartialEq)]
pub struct Requirement {
    /// The requirement's name (reports, `req_<name>` columns, constraints).
    pub name: String,
    /// The metric it bounds (a name of the metric registry).
    pub metric: String,
    /// The kind of bound.
    pub bound: Bound,
    /// The target, in the metric's unit.
    pub target: f64,
}

impl Requirement {
    /// A requirement named after its metric.
    pub fn new(metric: &str, bound: Bound, target: f64) -> Self {
        Requirement {
            name: metric.to_string(),
            metric: metric.to_string(),
            bound,
            target,
        }
    }

    /// Checks a value of the metric (`None`: never reached).
    pub fn check(&self, value: Option<f64>) -> RequirementCheck {
        RequirementCheck::new(value, self.target, self.bound)
    }
}

/// The EcoCAR targets (docs/model.md §15), each a number in the metric's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcocarTargets {
    /// Weighted (UF-weighted for a PHEV) energy, below, Wh/km.
    pub energy_wh_per_km: f64,
    /// Weighted WTW GHG, below, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Range, above, km.
    pub range_km: f64,
    /// Top speed, above, km/h.
    pub top_speed_kph: f64,
    /// 0–60 mph, below, s.
    pub accel_0_60_mph_s: f64,
    /// Sustained grade at GVWR, at least, %.
    pub sustained_grade_pct: f64,
}

impl Default for EcocarTargets {
    fn default() -> Self {
        EcocarTargets {
            energy_wh_per_km: 370.0,
            ghg_g_per_km: 120.0,
            range_km: 320.0,
            top_speed_kph: 135.0,
            accel_0_60_mph_s: 11.0,
            sustained_grade_pct: 3.5,
        }
    }
}

/// The names of the EcoCAR requirements, in report order.
pub const ECOCAR_REQUIREMENTS: [&str; 6] = [
    "energy_wh_per_km",
    "ghg_g_per_km",
    "range_km",
    "top_speed_kph",
    "accel_0_60_mph_s",
    "sustained_grade_pct",
];

/// The six EcoCAR requirements at `targets`, in [`ECOCAR_REQUIREMENTS`] order.
pub fn ecocar_requirements(targets: &EcocarTargets) -> Vec<Requirement> {
    vec![
        Requirement::new("energy_wh_per_km", Bound::Below, targets.energy_wh_per_km),
        Requirement::new("ghg_g_per_km", Bound::Below, targets.ghg_g_per_km),
        Requirement::new("range_km", Bound::Above, targets.range_km),
        Requirement::new("top_speed_kph", Bound::Above, targets.top_speed_kph),
        Requirement::new("accel_0_60_mph_s", Bound::Below, targets.accel_0_60_mph_s),
        Requirement {
            name: "sustained_grade_pct".into(),
            metric: "sustained_grade_gvwr_pct".into(),
            bound: Bound::AtLeast,
            target: targets.sustained_grade_pct,
        },
    ]
}

/// One requirement's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct RequirementCheck {
    /// The value reached (`None` when it could not be reached at all).
    pub value: Option<f64>,
    /// The target.
    pub target: f64,
    /// Distance to the target on the passing side (negative: failing), in
    /// the value's unit.
    pub margin: Option<f64>,
    /// Whether the requirement is met.
    pub pass: bool,
    /// The kind of bound.
    pub bound: Bound,
    /// Cycles the value comes from that the design did not follow (it then
    /// fails whatever the value).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_followed: Vec<String>,
}

impl RequirementCheck {
    /// Checks `value` against `target` under `bound`.
    pub fn new(value: Option<f64>, target: f64, bound: Bound) -> Self {
        let margin = value.map(|v| match bound {
            Bound::Below | Bound::AtMost => target - v,
            Bound::Above | Bound::AtLeast => v - target,
        });
        let pass = match (margin, bound) {
            (Some(m), Bound::AtLeast | Bound::AtMost) => m >= 0.0,
            (Some(m), _) => m > 0.0,
            (None, _) => false,
        };
        RequirementCheck {
            value,
            target,
            margin,
            pass,
            bound,
            not_followed: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requirement_bounds_and_margins() {
        let below = RequirementCheck::new(Some(9.0), 11.0, Bound::Below);
        assert!(below.pass && below.margin == Some(2.0));
        assert!(!RequirementCheck::new(Some(11.0), 11.0, Bound::Below).pass);
        assert!(RequirementCheck::new(Some(11.0), 11.0, Bound::AtMost).pass);
        assert!(RequirementCheck::new(Some(3.5), 3.5, Bound::AtLeast).pass);
        assert!(!RequirementCheck::new(None, 11.0, Bound::Below).pass);
    }

    #[test]
    fn ecocar_set_is_named_in_order() {
        let names: Vec<String> = ecocar_requirements(&EcocarTargets::default())
            .into_iter()
            .map(|r| r.name)
            .collect();
        assert_eq!(names, ECOCAR_REQUIREMENTS);
    }
}
