//! Charge-depleting control: electric whenever the motor and battery can
//! meet the demand (in the gear drawing the least battery power), else the
//! engine joins with the motor at its limit (in the gear burning the least fuel).

use super::{best_electric, engine_assist, Controller};
use crate::powertrain::parallel::{Demand, HybridStep, PackState, Parallel};

/// The charge-depleting strategy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChargeDepleting;

impl Controller for ChargeDepleting {
    fn propulsion(
        &mut self,
        pt: &Parallel,
        demand: &Demand,
        pack: &PackState,
        _soc: f64,
    ) -> Option<HybridStep> {
        best_electric(pt, demand, pack).or_else(|| engine_assist(pt, demand, pack))
    }
}
