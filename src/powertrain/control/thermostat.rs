//! Thermostat control, the baseline: the engine switches on when the SOC
//! falls below target − band and off above target + band. While on it drives
//! and charges at a set power in the gear with the least equivalent fuel;
//! while off the car is electric, the engine assisting only when it must.

use super::{
    best_electric, best_over_gears, engine_assist, Controller, HybridStep, SplitConfig, SplitOffer,
};
use crate::components::battery::PackState;
use crate::powertrain::WheelDemand;

/// The thermostat strategy with its on/off state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thermostat {
    /// SOC target, fraction.
    pub soc_target: f64,
    /// Half band, fraction.
    pub band: f64,
    /// Charging power while on, W.
    pub charge_w: f64,
    /// Equivalence factor used to choose the gear while on.
    pub equivalence_factor: f64,
    /// Whether the engine is on.
    pub engine_on: bool,
}

impl Thermostat {
    fn while_on<O: SplitOffer>(
        &self,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> Option<HybridStep> {
        best_over_gears(offer, demand, pack, |c| {
            let (lo, hi) = offer.engine_torque_range(c)?;
            let wanted_nm = c.input_torque_nm() + self.charge_w / c.speed_radps();
            let step = offer.split(c, wanted_nm.clamp(lo, hi))?;
            let cost = step.fuel_w + self.equivalence_factor * pack.chemical_w(step.terminal_w);
            Some((cost, step))
        })
    }
}

impl Controller for Thermostat {
    fn propulsion<O: SplitOffer>(
        &mut self,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep> {
        if soc < self.soc_target - self.band {
            self.engine_on = true;
        } else if soc > self.soc_target + self.band {
            self.engine_on = false;
        }
        if self.engine_on {
            self.while_on(offer, demand, pack)
                .or_else(|| best_electric(offer, demand, pack))
        } else {
            best_electric(offer, demand, pack).or_else(|| engine_assist(offer, demand, pack))
        }
    }
}
