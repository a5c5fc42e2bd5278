//! Charge-depleting control: electric whenever the motor and battery can
//! meet the demand (in the configuration drawing the least battery power),
//! else the engine joins with the motor at its limit (in the configuration
//! burning the least fuel).

use super::{best_electric, engine_assist, Controller, HybridStep, SplitOffer};
use crate::components::battery::PackState;
use crate::powertrain::WheelDemand;

/// The charge-depleting strategy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChargeDepleting;

impl Controller for ChargeDepleting {
    fn propulsion<O: SplitOffer>(
        &mut self,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
        _soc: f64,
    ) -> Option<HybridStep> {
        best_electric(offer, demand, pack).or_else(|| engine_assist(offer, demand, pack))
    }
}
