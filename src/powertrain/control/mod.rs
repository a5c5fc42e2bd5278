//! Energy management of the parallel hybrid: how a propulsion step is split
//! between engine and motor. Strategies sit behind [`Controller`] so they
//! can be swapped and compared:
//!
//! * [`ChargeDepleting`]: electric whenever motor and battery can meet the
//!   demand, engine assist otherwise;
//! * [`Ecms`]: equivalent-consumption minimisation H = P_f + s·P_chem over
//!   gear and torque split, s adapted to the SOC error (Paganelli et al.,
//!   2002; Guzzella & Sciarretta, *Vehicle Propulsion Systems*, §7.3), with
//!   the few-candidates minimiser of MODEL.md §14 or a fine grid (the test
//!   oracle);
//! * [`Thermostat`]: engine on/off by an SOC band, the baseline.

mod charge_depleting;
mod ecms;
mod thermostat;

pub use charge_depleting::ChargeDepleting;
pub use ecms::{Ecms, Minimiser};
pub use thermostat::Thermostat;

use serde::Deserialize;

use crate::components::transmission::Transmission;
use crate::powertrain::parallel::{Demand, GearState, HybridStep, PackState, Parallel};

/// A propulsion-step policy of the parallel hybrid.
pub trait Controller {
    /// The operating point for a propulsion step from `soc`, or `None` when no
    /// split can meet the demand (the runner then falls back to full load).
    fn propulsion(
        &mut self,
        pt: &Parallel,
        demand: &Demand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep>;
}

/// The charge-sustaining strategy named in `[hybrid] strategy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Equivalent-consumption minimisation.
    #[default]
    Ecms,
    /// Engine on/off by SOC band.
    Thermostat,
}

impl std::str::FromStr for Strategy {
    type Err = crate::Error;

    fn from_str(text: &str) -> crate::Result<Self> {
        match text {
            "ecms" => Ok(Strategy::Ecms),
            "thermostat" => Ok(Strategy::Thermostat),
            other => Err(crate::Error::invalid(
                "hybrid.strategy",
                format!("unknown strategy `{other}` (expected ecms or thermostat)"),
            )),
        }
    }
}

/// Parameters of the charge-sustaining strategies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSettings {
    /// The strategy.
    pub strategy: Strategy,
    /// ECMS base equivalence factor s₀ (fuel W per chemical W).
    pub equivalence_factor: f64,
    /// ECMS SOC feedback: s = s₀ + gain·(target − SOC).
    pub soc_gain: f64,
    /// Thermostat half band around the target, fraction of SOC.
    pub thermostat_band: f64,
    /// Thermostat charging power while the engine is on, W.
    pub thermostat_charge_w: f64,
}

/// Keeps `step` in `best` when its `cost` is lower (ties: the first kept).
#[inline]
pub(crate) fn cheapest(best: &mut Option<(f64, HybridStep)>, cost: f64, step: HybridStep) {
    if best.is_none_or(|(c, _)| cost < c) {
        *best = Some((cost, step));
    }
}

/// The cheapest of each gear's `option` (cost, step) over every gear (ties:
/// the lower gear).
#[inline]
pub(crate) fn best_over_gears(
    pt: &Parallel,
    demand: &Demand,
    mut option: impl FnMut(&GearState) -> Option<(f64, HybridStep)>,
) -> Option<HybridStep> {
    let mut best = None;
    for gear in 0..pt.gearbox.gear_count() {
        if let Some((cost, step)) = option(&pt.gear_state(gear, demand)) {
            cheapest(&mut best, cost, step);
        }
    }
    best.map(|(_, s)| s)
}

/// The electric option with the least battery power.
#[inline]
pub(crate) fn best_electric(
    pt: &Parallel,
    demand: &Demand,
    pack: &PackState,
) -> Option<HybridStep> {
    best_over_gears(pt, demand, |gs| {
        pt.electric(gs, pack).map(|s| (s.terminal_w, s))
    })
}

/// Engine assist: in each gear the motor gives what it can and the engine
/// the rest; the gear with the least fuel.
#[inline]
pub(crate) fn engine_assist(
    pt: &Parallel,
    demand: &Demand,
    pack: &PackState,
) -> Option<HybridStep> {
    best_over_gears(pt, demand, |gs| {
        let (lo, _) = pt.engine_torque_range(gs, pack)?;
        pt.hybrid(gs, lo).map(|s| (s.fuel_w, s))
    })
}
