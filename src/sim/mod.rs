//! Simulation: cycles prepared once per scheme and step, the glider analysis,
//! and (with powertrains) cycle energy and wide-open-throttle performance.

pub mod evaluate;
pub mod hybrid;
pub mod map;
pub mod performance;
pub mod trace;
pub mod wheels;

use std::sync::Arc;

use crate::cycle::{DriveCycle, StandardCycle, FOUR_CYCLE};
use crate::error::Result;
use crate::kinematics::{Kinematics, Scheme};

/// A cycle prepared for simulation: its name, its 4-cycle weight (if it is a
/// weighted sub-cycle) and its shared kinematics.
#[derive(Debug, Clone)]
pub struct PreparedCycle {
    /// The cycle's report name.
    pub name: String,
    /// Weight on per-distance quantities in the 4-cycle, 0 when not part of it.
    pub weight: f64,
    /// Per-step kinematics, shared.
    pub kinematics: Arc<Kinematics>,
}

impl PreparedCycle {
    /// Prepares `cycle` under `scheme`, resampled to `dt_s` when given (it
    /// must not be coarser than the cycle's own step).
    pub fn new(cycle: &DriveCycle, weight: f64, scheme: Scheme, dt_s: Option<f64>) -> Result<Self> {
        let cycle = match dt_s {
            Some(dt_s) => cycle.resampled(dt_s)?,
            None => cycle.clone(),
        };
        Ok(PreparedCycle {
            name: cycle.name().to_string(),
            weight,
            kinematics: Arc::new(Kinematics::new(&cycle, scheme)),
        })
    }

    /// The four EcoCAR sub-cycles with their weights, in 4-cycle order.
    pub fn four_cycle(scheme: Scheme, dt_s: Option<f64>) -> Result<Vec<Self>> {
        FOUR_CYCLE
            .iter()
            .map(|&(cycle, weight)| Self::new(&cycle.cycle(), weight, scheme, dt_s))
            .collect()
    }

    /// A standard cycle by name, unweighted.
    pub fn standard(cycle: StandardCycle, scheme: Scheme, dt_s: Option<f64>) -> Result<Self> {
        Self::new(&cycle.cycle(), 0.0, scheme, dt_s)
    }
}
