//! Test procedures as data (MODEL.md §1, §10): the cycles a vehicle is
//! driven over and the weights that combine their per-distance results.
//!
//! A procedure is a list of cycles (standard ones or files) with weights on
//! per-distance quantities (Wh/km, g/km, L/100 km; a per-volume figure such
//! as mpg is derived from the weighted consumption, and a weighted range is
//! 1/Σ(w_c/range_c)). The EcoCAR 4-cycle ([`Procedure::ecocar`]) is the
//! default. [`Procedure::prepare`] turns the cycles once into shared
//! kinematics ([`PreparedCycle`]) for a scheme and step.

use std::sync::Arc;

use crate::cycle::{DriveCycle, StandardCycle, FOUR_CYCLE};
use crate::error::{Error, Result};
use crate::kinematics::{Kinematics, Scheme};

/// One cycle of a procedure and its weight.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcedureCycle {
    /// The cycle (shared; its name names the results).
    pub cycle: Arc<DriveCycle>,
    /// Weight on per-distance quantities (0: reported, not weighted).
    pub weight: f64,
}

/// A test procedure: cycles with weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Procedure {
    /// Its name (`ecocar`, or `custom` for a list written in a file).
    pub name: String,
    /// The cycles, in report order.
    pub cycles: Vec<ProcedureCycle>,
    /// The cycle whose per-cycle ranges (electric and charge-depleting) a
    /// sweep reports as columns.
    pub range_cycle: String,
}

/// Names of the procedure presets.
pub const PRESETS: [&str; 1] = ["ecocar"];

impl Procedure {
    /// The EcoCAR 4-cycle: udds505 0.29, hwfet 0.12, us06_city 0.14,
    /// us06_highway 0.45 (city = 0.67·udds505 + 0.33·us06_city, highway =
    /// 0.22·hwfet + 0.78·us06_highway, combined = 0.43·city + 0.57·highway).
    pub fn ecocar() -> Self {
        Procedure {
            name: "ecocar".into(),
            cycles: FOUR_CYCLE
                .iter()
                .map(|&(cycle, weight)| ProcedureCycle {
                    cycle: Arc::new(cycle.cycle()),
                    weight,
                })
                .collect(),
            range_cycle: StandardCycle::Udds505.name().into(),
        }
    }

    /// A preset by name (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "ecocar" => Ok(Self::ecocar()),
            other => Err(Error::invalid(
                "procedure.preset",
                format!("unknown preset `{other}` (presets: {})", PRESETS.join(", ")),
            )),
        }
    }

    /// One cycle, unweighted (reported without weighted figures).
    pub fn single(cycle: DriveCycle) -> Self {
        let range_cycle = cycle.name().to_string();
        Procedure {
            name: "single".into(),
            cycles: vec![ProcedureCycle {
                cycle: Arc::new(cycle),
                weight: 0.0,
            }],
            range_cycle,
        }
    }

    /// A procedure of `cycles` with their weights; `range_cycle` defaults to
    /// the first cycle. Cycle names must be unique, weights finite and ≥ 0.
    pub fn custom(cycles: Vec<ProcedureCycle>, range_cycle: Option<String>) -> Result<Self> {
        if cycles.is_empty() {
            return Err(Error::invalid(
                "procedure.cycles",
                "name at least one cycle",
            ));
        }
        for (i, c) in cycles.iter().enumerate() {
            if !(c.weight.is_finite() && c.weight >= 0.0) {
                return Err(Error::invalid(
                    format!("procedure.cycles[{i}].weight"),
                    format!("must be zero or positive, got {}", c.weight),
                ));
            }
            if cycles[..i].iter().any(|o| o.cycle.name() == c.cycle.name()) {
                return Err(Error::invalid(
                    format!("procedure.cycles[{i}].cycle"),
                    format!("`{}` is listed twice", c.cycle.name()),
                ));
            }
        }
        let range_cycle = range_cycle.unwrap_or_else(|| cycles[0].cycle.name().to_string());
        if !cycles.iter().any(|c| c.cycle.name() == range_cycle) {
            return Err(Error::invalid(
                "procedure.range_cycle",
                format!("`{range_cycle}` is not one of the procedure's cycles"),
            ));
        }
        Ok(Procedure {
            name: "custom".into(),
            cycles,
            range_cycle,
        })
    }

    /// Whether every cycle carries a weight (the weighted figures and the
    /// requirement checks exist).
    pub fn is_weighted(&self) -> bool {
        !self.cycles.is_empty() && self.cycles.iter().all(|c| c.weight > 0.0)
    }

    /// The cycles prepared under `scheme`, resampled to `dt_s` when given.
    pub fn prepare(&self, scheme: Scheme, dt_s: Option<f64>) -> Result<Vec<PreparedCycle>> {
        self.cycles
            .iter()
            .map(|c| PreparedCycle::new(&c.cycle, c.weight, scheme, dt_s))
            .collect()
    }
}

/// A cycle prepared for simulation: its name, its weight in the procedure
/// and its shared kinematics.
#[derive(Debug, Clone)]
pub struct PreparedCycle {
    /// The cycle's report name.
    pub name: String,
    /// Weight on per-distance quantities, 0 when not weighted.
    pub weight: f64,
    /// Per-step kinematics, shared.
    pub kinematics: Arc<Kinematics>,
}

impl PreparedCycle {
    /// Prepares `cycle` under `scheme`, resampled to `dt_s` when given (it
    /// must not be coarser than the cycle's own step).
    pub fn new(cycle: &DriveCycle, weight: f64, scheme: Scheme, dt_s: Option<f64>) -> Result<Self> {
        let kinematics = match dt_s {
            Some(dt_s) => Kinematics::new(&cycle.resampled(dt_s)?, scheme),
            None => Kinematics::new(cycle, scheme),
        };
        Ok(PreparedCycle {
            name: cycle.name().to_string(),
            weight,
            kinematics: Arc::new(kinematics),
        })
    }

    /// A standard cycle by name, unweighted.
    pub fn standard(cycle: StandardCycle, scheme: Scheme, dt_s: Option<f64>) -> Result<Self> {
        Self::new(&cycle.cycle(), 0.0, scheme, dt_s)
    }
}

/// Σ w·x over (weight, value) pairs.
pub fn weighted_sum(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    pairs.into_iter().map(|(w, x)| w * x).sum()
}

/// The weighted range 1/Σ(w_c/range_c), km.
pub fn weighted_range(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    1.0 / pairs.into_iter().map(|(w, range)| w / range).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ecocar_is_the_four_cycle_and_weighted() {
        let p = Procedure::ecocar();
        let names: Vec<&str> = p.cycles.iter().map(|c| c.cycle.name()).collect();
        assert_eq!(names, ["udds505", "hwfet", "us06_city", "us06_highway"]);
        assert!(p.is_weighted());
        assert_eq!(p.range_cycle, "udds505");
        assert!(!Procedure::single(StandardCycle::Udds.cycle()).is_weighted());
    }

    #[test]
    fn custom_procedures_are_checked() {
        let c = |s: StandardCycle, weight| ProcedureCycle {
            cycle: Arc::new(s.cycle()),
            weight,
        };
        let ok = Procedure::custom(
            vec![c(StandardCycle::Udds, 0.55), c(StandardCycle::Hwfet, 0.45)],
            None,
        )
        .unwrap();
        assert_eq!(ok.range_cycle, "udds");
        let twice = Procedure::custom(
            vec![c(StandardCycle::Udds, 0.5), c(StandardCycle::Udds, 0.5)],
            None,
        );
        assert!(twice.unwrap_err().to_string().contains("listed twice"));
        let negative = Procedure::custom(vec![c(StandardCycle::Udds, -1.0)], None);
        assert!(negative
            .unwrap_err()
            .to_string()
            .starts_with("procedure.cycles[0].weight"));
        let unknown = Procedure::custom(vec![c(StandardCycle::Udds, 1.0)], Some("x".into()));
        assert!(unknown.is_err());
        assert!(Procedure::preset("wltp9").is_err());
    }
}
